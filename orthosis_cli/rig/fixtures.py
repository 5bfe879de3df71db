r"""The device's mechanics: two legs, or one of the identification fixtures, all on :class:`Plant`.

Every fixture steps the project's own dynamics (:meth:`Plant.rhs` and the mass
matrix of the same :class:`Model`), so there is one dynamics code path with
``simulate``.  A fixture that holds joints solves only the free rows of
:math:`M\ddot q = u - F - h - G` with the held joints at rest
(:func:`constrained_accel`):

* ``standing`` — both legs, every joint free (Sect. 5); the feet on the ground.  By default the legs
  are rigidly coupled through the pelvis and torso (``legs.coupling``), one pendulum driven by the
  legs' mean torque.
* ``foot-shank`` — the tabletop fixture of Sect. 2.3-2.4: the shank alone on
  the prosthetic foot (Eq. 9).  The model's links 2-3 are given zero mass moment
  and a vanishing inertia (1e-12 kg m²), and Table 4's shank parameters replace
  :math:`\Phi_1, \Phi_2`; only the ankle row is solved, with the bench load
  added to it.
* ``upside-down`` — the frame of Sect. 2.5 with the shank grounded: the ankle
  is held at ``upside_down_shank_angle_deg`` (-90 deg: the thigh and torso hang
  below), and only the knee and hip rows are solved.  That is the double
  pendulum of Eq. 10 with its :math:`q_1` = the thigh angle from the horizontal
  = shank angle + knee angle.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.model import Model, ModelParams
from orthosis_cli.model.params import Inertial
from orthosis_cli.model.pendulum import solve3
from orthosis_cli.model.plant import Plant, PlantOptions
from orthosis_cli.rig.config import Truth
from orthosis_cli.sim.kernel import eval_held, pack_plant, step_held

Array = NDArray[Any]

FixtureName = Literal["standing", "foot-shank", "upside-down"]
FIXTURES: tuple[FixtureName, ...] = ("standing", "foot-shank", "upside-down")
FREE_JOINTS: dict[str, tuple[int, ...]] = {"standing": (0, 1, 2), "foot-shank": (0,), "upside-down": (1, 2)}
#: inertia standing in for the absent links of the foot-shank fixture
ABSENT_INERTIA_KG_M2 = 1e-12


def leg_params(truth: Truth, base: ModelParams) -> tuple[ModelParams, ModelParams]:
    """(left, right) model parameters of the device: extra Coulomb friction and the right leg's asymmetry.

    Both are the same object when the right leg's scales are 1.

    Parameters
    ----------
    truth : Truth
        The device's ground truth; ``ideal`` is applied first.
    base : ModelParams
        The parameters both legs start from.
    """
    t = truth.effective()
    fr = base.friction
    if t.extra_friction.enabled:
        fr = replace(
            fr,
            knee_coulomb_nm=fr.knee_coulomb_nm + t.extra_friction.knee_coulomb_nm,
            hip_coulomb_nm=fr.hip_coulomb_nm + t.extra_friction.hip_coulomb_nm,
        )
    left = replace(base, friction=fr)
    s, f = t.legs.right_phi_scale, t.legs.right_friction_scale
    if s == 1.0 and f == 1.0:
        return left, left
    inertial = Inertial(*(s * v for v in base.inertial.as_tuple()))
    rf = fr.as_tuple()
    right = replace(left, inertial=inertial, friction=type(fr)(*(f * v for v in rf)))
    return left, right


def mean_params(a: ModelParams, b: ModelParams) -> ModelParams:
    """The parameters of two rigidly coupled legs, as one pendulum: the mean of each inertial and friction term.

    Parameters
    ----------
    a, b : ModelParams
        The two legs' parameters (the same links, foot and assumptions).
    """
    # x/2 + y/2: the mean of two finite parameters is finite, even at 1e308
    inertial = Inertial(*(x / 2 + y / 2 for x, y in zip(a.inertial.as_tuple(), b.inertial.as_tuple(), strict=True)))
    fr = type(a.friction)(*(x / 2 + y / 2 for x, y in zip(a.friction.as_tuple(), b.friction.as_tuple(), strict=True)))
    return replace(a, inertial=inertial, friction=fr)


def shank_only(params: ModelParams, truth: Truth) -> ModelParams:
    """The foot-shank fixture's parameters: Table 4's shank, links 2-3 absent.

    Parameters
    ----------
    params : ModelParams
        A leg's parameters; all but the inertial ones are kept.
    truth : Truth
        Its ``fixture`` gives the shank's mass moment (kg m) and inertia (kg m²).
    """
    fx = truth.fixture
    eps = ABSENT_INERTIA_KG_M2
    return replace(
        params,
        inertial=Inertial(fx.shank_mass_moment_kg_m, fx.shank_inertia_kg_m2, 0.0, eps, 0.0, eps),
    )


def constrained_accel(
    plant: Plant, q: Array, qd: Array, u_act: Array, free: tuple[int, ...], external: Array | None = None
) -> Array:
    """Accelerations with the joints not in ``free`` held at rest: solve only the free rows.

    ``external`` (..., 3) is added to the right-hand side (the bench load).

    Parameters
    ----------
    plant : Plant
        The dynamics: its right-hand side and its model's mass matrix.
    q, qd : array (..., 3)
        Joint angles (rad) and velocities (rad/s).
    u_act : array (..., 2)
        Actuator torques [knee, hip], Nm.
    free : tuple of int
        The joints that move (0 ankle, 1 knee, 2 hip); with all three the full system is solved.
    external : array (..., 3), optional
        Joint torques added to the right-hand side, Nm.
    """
    rhs = plant.rhs(q, qd, u_act)
    if external is not None:
        rhs = rhs + external
    if len(free) == 3:
        return solve3(plant.model.mass_matrix(q), rhs)
    M = plant.model.mass_matrix(q)
    idx = np.array(free)
    sub = M[..., idx[:, None], idx[None, :]]
    acc = np.zeros_like(rhs)
    acc[..., idx] = np.linalg.solve(sub, rhs[..., idx, None])[..., 0]
    return acc


class Legs:
    """Two legs (a batch of two states) stepped with fixed-step RK4."""

    def __init__(
        self, left: ModelParams, right: ModelParams, fixture: FixtureName, truth: Truth, *, compiled: bool = True
    ) -> None:
        self.fixture = fixture
        self.free = FREE_JOINTS[fixture]
        if fixture == "foot-shank":
            left, right = shank_only(left, truth), shank_only(right, truth)
        opts = PlantOptions()
        # rigidly coupled legs (standing): one pendulum with the legs' mean parameters and mean torques
        self.coupled = fixture == "standing" and truth.legs.coupling == "rigid"
        if self.coupled and left is not right:
            left = right = mean_params(left, right)
        self.models = [Model(left)] if left is right else [Model(left), Model(right)]
        self.plants = [Plant(m, opts) for m in self.models]
        self.held_angle = math.radians(truth.fixture.upside_down_shank_angle_deg)
        # Standing, every joint is free: the compiled copy of Plant (pinned to it by the tests)
        # steps both legs in microseconds instead of a millisecond, which is what lets the
        # real-time mode keep its deadlines.  The fixtures that hold joints stay on numpy.
        self._packed: Array | None = None
        if fixture == "standing" and compiled:
            self._packed = np.stack([pack_plant(self.plants[min(i, len(self.plants) - 1)]) for i in range(2)])

    @staticmethod
    def _shared(q: Array, qd: Array, u: Array) -> tuple[Array, Array, Array]:
        """Coupled legs: the left leg's state (both rows are the same) and the legs' mean torques."""
        um = np.asarray(u, dtype=float).mean(axis=0)
        return np.stack([q[0], q[0]]), np.stack([qd[0], qd[0]]), np.stack([um, um])

    def model(self, leg: int) -> Model:
        """The :class:`Model` of one leg (the same for both when the legs are symmetric).

        Parameters
        ----------
        leg : int
            0 for the left leg, 1 for the right.
        """
        return self.models[min(leg, len(self.models) - 1)]

    def accel(self, q: Array, qd: Array, u: Array, external: Array | None = None) -> Array:
        """(2, 3) accelerations for (2, 3) states and (2, 2) actuator torques.

        Parameters
        ----------
        q, qd : array (2, 3)
            Both legs' joint angles (rad) and velocities (rad/s).
        u : array (2, 2)
            Each leg's actuator torques [knee, hip], Nm.
        external : array (2, 3), optional
            Joint torques added to each leg's right-hand side (the foot-shank bench load), Nm.
        """
        if self.coupled:
            q, qd, u = self._shared(q, qd, u)
        if self._packed is not None and external is None:
            return eval_held(np.concatenate([q, qd], axis=1), self._packed, u)[:, :3]
        if len(self.plants) == 1:
            return constrained_accel(self.plants[0], q, qd, u, self.free, external)
        out = np.empty_like(q)
        for i, p in enumerate(self.plants):
            ext = None if external is None else external[i]
            out[i] = constrained_accel(p, q[i], qd[i], u[i], self.free, ext)
        return out

    def rk4(self, q: Array, qd: Array, u: Array, h: float, external: Array | None = None) -> tuple[Array, Array]:
        """One RK4 step of length ``h`` with the torque held (zero-order hold); the new (q, qd).

        Parameters
        ----------
        q, qd : array (2, 3)
            Both legs' joint angles (rad) and velocities (rad/s).
        u : array (2, 2)
            Each leg's actuator torques [knee, hip], Nm, held over the step.
        h : float
            Step length, s.
        external : array (2, 3), optional
            Joint torques added to each leg's right-hand side (the foot-shank bench load), Nm.
        """
        if self.coupled:
            q, qd, u = self._shared(q, qd, u)
        if self._packed is not None and external is None:
            xn = step_held(np.concatenate([q, qd], axis=1), self._packed, np.asarray(u, dtype=float), h)
            return xn[:, :3], xn[:, 3:]
        k1v = self.accel(q, qd, u, external)
        k1q = qd
        k2q = qd + 0.5 * h * k1v
        k2v = self.accel(q + 0.5 * h * k1q, k2q, u, external)
        k3q = qd + 0.5 * h * k2v
        k3v = self.accel(q + 0.5 * h * k2q, k3q, u, external)
        k4q = qd + h * k3v
        k4v = self.accel(q + h * k3q, k4q, u, external)
        qn = q + h / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qdn = qd + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        return qn, qdn

    def accel_and_zmp(self, q: Array, qd: Array, u: Array) -> tuple[Array, Array]:
        """(2, 3) accelerations and the (2,) ZMP they give (standing fixture), m.

        Parameters
        ----------
        q, qd : array (2, 3)
            Both legs' joint angles (rad) and velocities (rad/s).
        u : array (2, 2)
            Each leg's actuator torques [knee, hip], Nm.
        """
        if self.coupled:
            q, qd, u = self._shared(q, qd, u)
        if self._packed is not None:
            o = eval_held(np.concatenate([q, qd], axis=1), self._packed, np.asarray(u, dtype=float))
            return o[:, :3], o[:, 6].copy()
        qdd = self.accel(q, qd, u)
        return qdd, self.zmp(q, qd, qdd)

    def zmp(self, q: Array, qd: Array, qdd: Array) -> Array:
        """Anterior-positive ZMP of each leg (standing fixture), (2,) m.

        Parameters
        ----------
        q, qd, qdd : array (2, 3)
            Both legs' joint angles (rad), velocities (rad/s) and accelerations (rad/s²).
        """
        if len(self.models) == 1:
            return np.asarray(self.models[0].zmp(q, qd, qdd))
        return np.array([float(m.zmp(q[i], qd[i], qdd[i])) for i, m in enumerate(self.models)])

    def in_support(self, zmp: Array) -> Array:
        """Whether each ZMP lies in the support region, heel to toe (the left leg's model assumptions).

        Parameters
        ----------
        zmp : array (2,)
            Each leg's anterior-positive ZMP, m from the ankle.
        """
        return np.asarray(self.models[0].in_support(zmp))
