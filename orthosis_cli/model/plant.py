r"""The plant of Fig. 8: pendulum + prosthetic foot + non-nominal terms, driven at knee and hip.

This is the reference dynamics path of the project:


.. math::

    M(q)\ddot q + h(q, \dot q) + G(q) = [u_1(q_1), u_2, u_3]^\top - F(q, \dot q)

with the foot torque :math:`u_1 = -M_a`, the actuator torques :math:`u_2, u_3`
(optionally saturated) and the non-nominal terms :math:`F` of Eq. 12 acting
against the motion.  Each term can be switched off.

The compiled engine (:mod:`orthosis_cli.sim.kernel`, C) carries a copy of these equations because
a viability cell on it costs about 1/350 of ``solve_ivp`` on a scalar Python right-hand side
(``benchmarks/bench_viability.py``);
``simulate``'s RK4, ``viability``, ``robustness``, the designs and the rig's device step that copy.
``tests/test_integrate.py`` pins it to :meth:`Plant.accel` at random states for every plant option.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli.config import NO_LIMIT, non_negative, positive
from orthosis_cli.model.friction import FrictionTerms
from orthosis_cli.model.model import Model
from orthosis_cli.model.pendulum import as_array, solve3

Array = NDArray[Any]


@dataclass(frozen=True)
class KneeStop:
    r"""A mechanical stop of the knee (off by default; the paper's model has none).

    Beyond ``angle_deg`` (knee from straight, hyperextension positive) a one-sided spring-damper pushes back:
    :math:`\tau = -\max(0, k\,(q_2 - q_s) + c\,\dot q_2)`.  Pediatric orthoses carry such a stop; it tests
    whether the paper's simulation had one (hypothesis (b) of the ZMP claim, docs/zmp_hypotheses.md).
    """

    enabled: bool = False
    angle_deg: float = 3.0
    stiffness_nm_per_rad: float = 2000.0
    damping_nm_s_per_rad: float = 20.0

    def __post_init__(self) -> None:
        positive(self.stiffness_nm_per_rad, "stiffness_nm_per_rad")
        non_negative(self.damping_nm_s_per_rad, "damping_nm_s_per_rad")

    def torque(self, q2: ArrayLike, qd2: ArrayLike) -> Array:
        """The stop's torque on the knee (Nm), zero when disabled or not engaged.

        Parameters
        ----------
        q2, qd2 : array_like
            Knee angle (rad, hyperextension positive) and velocity (rad/s).
        """
        q, qd = as_array(q2), as_array(qd2)
        if not self.enabled:
            return np.zeros_like(q)
        pen = q - np.radians(self.angle_deg)
        f = np.maximum(self.stiffness_nm_per_rad * pen + self.damping_nm_s_per_rad * qd, 0.0)
        return np.where(pen > 0, -f, 0.0)


@dataclass(frozen=True)
class PlantOptions:
    """Which parts of the plant are active; ``torque_limit_nm`` saturates the actuators."""

    ankle_stiffness: bool = True
    ankle_damping: bool = True
    viscous: bool = True
    coulomb: bool = True
    bias: bool = True
    #: null (or inf): no limit
    torque_limit_nm: float | None = field(default=None, metadata=NO_LIMIT)
    knee_stop: KneeStop = field(default_factory=KneeStop)

    def __post_init__(self) -> None:
        if self.torque_limit_nm is not None:
            positive(self.torque_limit_nm, "torque_limit_nm")

    @property
    def friction_terms(self) -> FrictionTerms:
        """The non-nominal terms these options switch on."""
        return FrictionTerms(
            ankle_damping=self.ankle_damping, viscous=self.viscous, coulomb=self.coulomb, bias=self.bias
        )

    @classmethod
    def frictionless(cls) -> PlantOptions:
        """Options with every non-nominal term off; the foot's stiffness stays on and nothing saturates."""
        return cls(ankle_damping=False, viscous=False, coulomb=False, bias=False)


class Plant:
    """Forward dynamics of the orthosis-dummy system for given actuator torques."""

    def __init__(self, model: Model, options: PlantOptions = PlantOptions()) -> None:
        self.model = model
        self.options = options
        self._terms = options.friction_terms

    def actuator_torques(self, u_act: ArrayLike) -> Array:
        """Actuator torques after saturation at ``torque_limit_nm``, Nm, shape (..., 2).

        Parameters
        ----------
        u_act : array_like
            Commanded knee and hip torques [u_2, u_3], Nm, shape (..., 2).
        """
        u = as_array(u_act)
        lim = self.options.torque_limit_nm
        return np.clip(u, -lim, lim) if lim is not None else u

    def ankle_torque(self, q: ArrayLike) -> Array:
        """Torque of the foot's stiffness on the shank (Nm); zero when switched off.

        Parameters
        ----------
        q : array_like
            Joint angles, rad, shape (..., 3); only q_1 is used.
        """
        q1 = as_array(q)[..., 0]
        if not self.options.ankle_stiffness:
            return np.zeros_like(q1)
        return self.model.ankle_torque(q1)

    def friction(self, q: ArrayLike, qd: ArrayLike) -> Array:
        """The active non-nominal torques F of Eq. 12, in their smooth forms, Nm, shape (..., 3).

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3).
        """
        return self.model.nonnominal_torque(q, qd, self._terms, smooth=True)

    def applied_torques(self, q: ArrayLike, qd: ArrayLike, u_act: ArrayLike) -> Array:
        """[u_1, u_2, u_3]: foot torque and (saturated) actuator torques, Nm, shape (..., 3).

        Parameters
        ----------
        q : array_like
            Joint angles, rad, shape (..., 3).
        qd : array_like
            Joint velocities, rad/s, shape (..., 3); not used (the torques depend on q only).
        u_act : array_like
            Commanded knee and hip torques [u_2, u_3], Nm, shape (..., 2).
        """
        u = self.actuator_torques(u_act)
        u1 = self.ankle_torque(q)
        return np.concatenate([u1[..., None], u], axis=-1)

    def rhs(self, q: ArrayLike, qd: ArrayLike, u_act: ArrayLike) -> Array:
        r"""Right-hand side :math:`u - F - h - G` of :math:`M\ddot q = \ldots`, shape (..., 3).

        Exposed so that fixtures which hold some joints (the rig's identification
        set-ups) solve only the free rows of the same equations.

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3).
        u_act : array_like
            Commanded knee and hip torques [u_2, u_3], Nm, shape (..., 2).
        """
        m = self.model
        r = self.applied_torques(q, qd, u_act) - self.friction(q, qd) - m.coriolis(q, qd) - m.gravity(q)
        if self.options.knee_stop.enabled:
            qa, qda = as_array(q), as_array(qd)
            r = r.copy()
            r[..., 1] += self.options.knee_stop.torque(qa[..., 1], qda[..., 1])
        return r

    def accel(self, q: ArrayLike, qd: ArrayLike, u_act: ArrayLike) -> Array:
        """Joint accelerations (rad/s^2, shape (..., 3)) for state (q, qd) and actuator torques [u_2, u_3].

        Parameters
        ----------
        q, qd : array_like
            Joint angles (rad) and velocities (rad/s), shape (..., 3).
        u_act : array_like
            Commanded knee and hip torques [u_2, u_3], Nm, shape (..., 2).
        """
        return solve3(self.model.mass_matrix(q), self.rhs(q, qd, u_act))
