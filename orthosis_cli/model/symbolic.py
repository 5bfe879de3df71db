r"""The plant's dynamics on CasADi symbols: what the optimisers (``savable``, ``plan``, ``mpc``) constrain.

:func:`dynamics_function` evaluates :meth:`Plant.accel <orthosis_cli.model.plant.Plant.accel>` and the
ZMP terms of :meth:`Model.zmp <orthosis_cli.model.model.Model.zmp>` on arrays of CasADi symbols: the
same code as every numeric path of the tool, so there is no other copy of the dynamics to pin.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from orthosis_cli.model import pendulum as pend
from orthosis_cli.model.model import Model
from orthosis_cli.model.plant import Plant

Array = NDArray[Any]

# numpy's ufuncs reach the CasADi symbols inside object arrays element by element, which is what
# casadi calls its legacy numpy mode; say so, rather than have casadi 3.8 warn on first use
if hasattr(ca.GlobalOptions, "setNumpyMode"):
    ca.GlobalOptions.setNumpyMode(-1)


def symbolic(x: Any) -> Array:
    """A CasADi column as a (1, n) object array of its entries, for the numpy code of the model.

    Parameters
    ----------
    x : casadi.SX
        A column of symbols.
    """
    # a leading batch axis of 1 keeps every intermediate an object array, so numpy's stack and
    # where never meet a bare CasADi scalar
    return np.array([[x[i] for i in range(x.shape[0])]], dtype=object)


def dynamics_function(model: Model, plant: Plant) -> Any:
    """``F(x, u) -> (xdot, path)``: the plant's state derivative and the path-constraint expressions.

    ``path`` is ``[q2 + mk, n - (heel + mz) fy, n - (toe - mz) fy, fy]`` with ``n = -(tau - h fx)``
    the ZMP's numerator and ``mk``, ``mz`` the back-offs (the function's third and fourth inputs).

    Parameters
    ----------
    model : Model
        The model (its ZMP assumptions: carried mass, ankle height, support region).
    plant : Plant
        The plant whose :meth:`~orthosis_cli.model.plant.Plant.accel` gives the dynamics.
    """
    x = ca.SX.sym("x", 6)
    u = ca.SX.sym("u", 2)
    q, qd, uu = symbolic(x[:3]), symbolic(x[3:]), symbolic(u)
    acc = plant.accel(q, qd, uu)
    a = model.params.assumptions
    _, lp, _ = model.momentum(q, np.zeros_like(q))
    tau = model.momentum_rate(q, qd, acc) - lp
    dp = pend.weighted_com_acceleration(model.geometry, q, qd, acc)
    fx = dp[0, 0]
    fy = dp[0, 1] + a.supported_mass * model.g
    num = -(tau[0] - a.ankle_height_m * fx)
    xdot = ca.vertcat(x[3], x[4], x[5], *acc[0])
    # the margins shrink the region by a back-off (knee rad, ZMP m) while the bounds stay the thresholds
    mk, mz = ca.SX.sym("knee_margin"), ca.SX.sym("zmp_margin")
    path = ca.vertcat(x[1] + mk, num - (a.support_heel_m + mz) * fy, num - (a.support_toe_m - mz) * fy, fy)
    return ca.Function("orthosis_plant", [x, u, mk, mz], [xdot, path])
