r"""Integrators for the closed loop of Fig. 8: plant (Eq. 1, 8, 12) + controller (Eq. 15, 16, 25).

Two routes, one set of equations:

* :class:`ClosedLoop` is the reference right-hand side.  It calls
  :meth:`~orthosis_cli.model.plant.Plant.accel` and the controller's
  ``torques`` -- the reference dynamics path of the project -- vectorised over
  any batch of states.  :func:`rk4` steps it with numpy; ``simulate`` uses it.
* :mod:`orthosis_cli.sim.kernel` is a compiled (C) copy of the same closed
  loop for the viability engine and the rig's standing legs; it is
  pinned to this path by ``tests/test_integrate.py``.

The state is ``x = [q1, q2, q3, qd1, qd2, qd3]`` (rad, rad/s).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli.control.controllers import Controller
from orthosis_cli.model.plant import Plant

Array = NDArray[Any]


class ClosedLoop:
    """The closed loop ``xdot = [qd, Plant.accel(q, qd, controller.torques(q, qd))]``, vectorised."""

    def __init__(self, plant: Plant, controller: Controller) -> None:
        self.plant = plant
        self.controller = controller

    def torques(self, x: ArrayLike) -> Array:
        """Actuator torques [u2, u3] before saturation, (..., 2).

        Parameters
        ----------
        x : array_like
            States [q1, q2, q3, qd1, qd2, qd3] (rad, rad/s), shape (..., 6).
        """
        xa = np.asarray(x, dtype=float)
        return self.controller.torques(xa[..., :3], xa[..., 3:])

    def accel(self, x: ArrayLike) -> Array:
        """Joint accelerations qdd (rad/s^2, shape (..., 3)) under the controller's torques, saturated by the plant.

        Parameters
        ----------
        x : array_like
            States [q1, q2, q3, qd1, qd2, qd3] (rad, rad/s), shape (..., 6).
        """
        xa = np.asarray(x, dtype=float)
        q, qd = xa[..., :3], xa[..., 3:]
        return self.plant.accel(q, qd, self.controller.torques(q, qd))

    def rhs(self, t: float, x: ArrayLike) -> Array:
        """``f(t, x)`` for any batch shape (..., 6); also accepts scipy's flat (6,) state.

        Parameters
        ----------
        t : float
            Time, s; not used (the closed loop is autonomous), there for the integrators' signature.
        x : array_like
            States [q1, q2, q3, qd1, qd2, qd3] (rad, rad/s), shape (..., 6).
        """
        xa = np.asarray(x, dtype=float)
        return np.concatenate([xa[..., 3:], self.accel(xa)], axis=-1)

    def outputs(self, x: ArrayLike) -> dict[str, Array]:
        """qdd, applied torques [u1, u2, u3], ZMP and momentum L at states (..., 6).

        Keys ``qdd`` (rad/s^2), ``u`` (Nm, the foot torque and the saturated actuator torques),
        ``zmp`` (m from the ankle, anterior-positive) and ``L`` (kg m^2/s, about the ankle).

        Parameters
        ----------
        x : array_like
            States [q1, q2, q3, qd1, qd2, qd3] (rad, rad/s), shape (..., 6).
        """
        xa = np.asarray(x, dtype=float)
        q, qd = xa[..., :3], xa[..., 3:]
        u_act = self.controller.torques(q, qd)
        qdd = self.plant.accel(q, qd, u_act)
        model = self.plant.model
        L, _, _ = model.momentum(q, qd)
        return {
            "qdd": qdd,
            "u": self.plant.applied_torques(q, qd, u_act),
            "zmp": model.zmp(q, qd, qdd),
            "L": L,
        }


def rk4(f: Callable[[float, Array], Array], x0: ArrayLike, dt: float, n_steps: int, every: int = 1) -> Array:
    """Classical fixed-step RK4 of ``f`` from ``x0`` (any batch shape); returns every ``every``-th state.

    The output has shape ``(n_steps // every + 1, *x0.shape)`` and starts with ``x0``.

    Parameters
    ----------
    f : callable
        Right-hand side ``f(t, x) -> xdot``, returning an array of ``x``'s shape.
    x0 : array_like
        Initial state, any batch shape (e.g. (..., 6)).
    dt : float
        Step, s.
    n_steps : int
        Number of steps; the last state is at ``n_steps * dt``.
    every : int
        Keep every ``every``-th state (the output's sample interval in steps).
    """
    x = np.array(x0, dtype=float)
    out = np.empty((n_steps // every + 1, *x.shape))
    out[0] = x
    t = 0.0
    h2 = 0.5 * dt
    for k in range(1, n_steps + 1):
        k1 = f(t, x)
        k2 = f(t + h2, x + h2 * k1)
        k3 = f(t + h2, x + h2 * k2)
        k4 = f(t + dt, x + dt * k3)
        x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        t = k * dt
        if k % every == 0:
            out[k // every] = x
    return out
