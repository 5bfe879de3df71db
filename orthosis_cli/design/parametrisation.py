"""What a design searches over: a decision vector and the controller it stands for.

Three parametrisations, each with a box of bounds:

* ``mbc`` -- the eight gains of Eq. 15, ``(k_h0, k_h1, k_h2, k_k0, k_k1, k_k2, k_h, k_k)``;
* ``lqr`` -- the 24 log-Cholesky weight variables of Eq. 24 (:mod:`orthosis_cli.control.lqr`), the
  gain from the Riccati equation of the linearised plant per candidate;
* ``linear`` -- a direct linear state feedback ``u = -P (q - q0) - D qdot``: the 12 entries of P
  (row-major, rows knee and hip) and then of D.

CMA-ES runs in unit coordinates ``y`` in [-1, 1]^n, ``x = offset + T y``, so that one step size fits
every coordinate.  For ``linear`` and ``lqr`` that is the box scaled.  For ``mbc`` it is the
parallelepiped of the gain limits of Eq. 19 (:func:`orthosis_cli.control.sampling.mbc_proposal`): the
MBC's Jacobians P and D at upright are affine in its gains (Eq. 16), so eight of their twelve entries,
each divided by its limit (100 Nm/rad, 10 Nm s/rad), are the coordinates.  The raw gains span three
orders of magnitude (k_h1 about -0.4, k_k about 19); a unit step in these coordinates moves one entry
of P or D by a fixed share of its limit.  The other four entries can still exceed their limits; the
objective penalises that (:meth:`Parametrisation.gain_excess`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli.control.controllers import (
    MBC_GAIN_NAMES,
    Controller,
    ControllerSpec,
    LinearController,
    LinearGains,
    MBCGains,
    MomentumController,
)
from orthosis_cli.control.linearize import linear_plant
from orthosis_cli.control.lqr import N_WEIGHT_VARIABLES, lqr_gain, open_loop, vector_from_weights, weights_from_vector
from orthosis_cli.control.objective import ObjectiveConfig
from orthosis_cli.control.problems import MBCProblem
from orthosis_cli.control.sampling import mbc_proposal
from orthosis_cli.errors import ConfigError, SynthesisError
from orthosis_cli.model import Model

Array = NDArray[Any]

PARAMETRISATIONS = ("mbc", "lqr", "linear")
LINEAR_NAMES = tuple(f"P{r}{c}" for r in "kh" for c in "akh") + tuple(f"D{r}{c}" for r in "kh" for c in "akh")


@dataclass(frozen=True)
class Parametrisation:
    """A decision vector's meaning: its names, its unit coordinates, and the controller of a point.

    ``x = offset + T y`` maps unit coordinates ``y`` in [-1, 1]^n to decision vectors.  ``A`` and
    ``B`` (the open loop about upright) are set for ``lqr``; ``gain_map`` (the 12 entries of P and D
    as ``y0 + M x``, with their limits) for ``mbc``.
    """

    kind: str
    names: tuple[str, ...]
    offset: Array
    T: Array
    A: Array | None = None
    B: Array | None = None
    gain_map: tuple[Array, Array, Array] | None = None

    @property
    def n(self) -> int:
        """The number of decision variables."""
        return len(self.names)

    def to_unit(self, x: ArrayLike) -> Array:
        """The unit coordinates of a decision vector.

        Parameters
        ----------
        x : array_like
            A decision vector.
        """
        return np.asarray(np.linalg.solve(self.T, np.asarray(x, dtype=float) - self.offset))

    def from_unit(self, y: ArrayLike) -> Array:
        """The decision vector of a point in unit coordinates.

        Parameters
        ----------
        y : array_like
            Unit coordinates.
        """
        return np.asarray(self.offset + self.T @ np.asarray(y, dtype=float))

    def gain_excess(self, x: ArrayLike) -> float:
        """How far the MBC's P and D at upright exceed the gain limits of Eq. 19, as a share (0 within).

        Parameters
        ----------
        x : array_like
            A decision vector (0 for the parametrisations that cannot exceed them).
        """
        if self.gain_map is None:
            return 0.0
        y0, M, lim = self.gain_map
        return float(max(0.0, np.max(np.abs(y0 + M @ np.asarray(x, dtype=float)) / lim) - 1.0))

    def gain(self, x: ArrayLike) -> Array:
        """K (2x6) of ``u = -K [q - q0; qdot]`` for the linear parametrisations.

        Parameters
        ----------
        x : array_like
            A decision vector of ``lqr`` or ``linear``.
        """
        xa = np.asarray(x, dtype=float)
        if self.kind == "linear":
            return np.hstack([xa[:6].reshape(2, 3), xa[6:].reshape(2, 3)])
        if self.kind == "lqr":
            assert self.A is not None and self.B is not None
            Q, R = weights_from_vector(xa)
            return lqr_gain(self.A, self.B, Q, R)[0]
        raise ValueError(f"{self.kind}: not a linear parametrisation")

    def controller(self, model: Model, x: ArrayLike) -> Controller:
        """The controller a decision vector stands for (a :class:`SynthesisError` if its Riccati equation fails).

        Parameters
        ----------
        model : Model
            The controller's model (the MBC's momentum and gravity terms use it).
        x : array_like
            A decision vector.
        """
        if self.kind == "mbc":
            return MomentumController(model, MBCGains.from_array(x))
        K = self.gain(x)
        return LinearController(K[:, :3], K[:, 3:])

    def spec(self, x: ArrayLike, description: str = "") -> ControllerSpec:
        """The controller artefact of a decision vector.

        Parameters
        ----------
        x : array_like
            A decision vector.
        description : str
            The spec's description.
        """
        if self.kind == "mbc":
            return ControllerSpec(type="mbc", mbc=MBCGains.from_array(x), description=description)
        K = self.gain(x)
        gains = LinearGains(P_nm_per_rad=K[:, :3].tolist(), D_nm_s_per_rad=K[:, 3:].tolist())
        return ControllerSpec(type="linear", linear=gains, description=description)

    def point_of(self, spec: ControllerSpec, model: Model, Q: Array | None = None, R: Array | None = None) -> Array:
        """The decision vector of a controller (a design's start), clipped into the box.

        Parameters
        ----------
        spec : ControllerSpec
            An ``mbc`` controller for ``mbc``; a ``linear`` (or ``linearized-mbc``) one for ``linear``.
        model : Model
            The model (a linearised MBC's gains come from it).
        Q, R : ndarray, optional
            The LQR weights, for ``lqr`` (a gain alone does not determine them).
        """
        if self.kind == "mbc":
            if spec.type != "mbc" or spec.mbc is None:
                raise ConfigError(f"start: an mbc design starts from an mbc controller, got {spec.type!r}")
            x = spec.mbc.as_array()
        elif self.kind == "linear":
            from orthosis_cli.control.controllers import make_controller

            ctl = make_controller(spec, model)
            P, D = ctl.jacobians()
            x = np.concatenate([-P.ravel(), -D.ravel()])
        else:
            if Q is None or R is None:
                raise ConfigError(
                    "start: an lqr design starts from LQR weights (a synthesis artefact of --type lqr), "
                    "or from random points; a gain alone does not determine its weights"
                )
            x = vector_from_weights(Q, R)
        # into the unit box: a start outside it is moved onto its surface (one inside is kept as it is)
        y = self.to_unit(x)
        return x if np.all(np.abs(y) <= 1.0) else self.from_unit(np.clip(y, -1.0, 1.0))


def make_parametrisation(
    kind: str,
    model: Model,
    bounds: tuple[float, float] | None = None,
    *,
    p_limit: float = 100.0,
    d_limit: float = 10.0,
    lqr_range: float = 3.0,
    friction_mode: str = "viscous",
) -> Parametrisation:
    """The parametrisation of ``kind`` with its box.

    Parameters
    ----------
    kind : str
        ``mbc``, ``lqr`` or ``linear``.
    model : Model
        The model (``lqr`` linearises it).
    bounds : (float, float), optional
        The box of every MBC gain (default the paper's [-100, 100]); the unit coordinates are the
        gain limits' parallelepiped when it is smaller.
    p_limit, d_limit : float
        Every entry of P within ±p_limit (Nm/rad), of D within ±d_limit (Nm s/rad): the box of
        ``linear``, and the parallelepiped of ``mbc``.
    lqr_range : float
        ``lqr``: every log-Cholesky variable within ±lqr_range.
    friction_mode : str
        How friction enters the linearisation (``lqr``).
    """
    if kind == "mbc":
        limits = ObjectiveConfig(p_limit_nm_per_rad=p_limit, d_limit_nm_s_per_rad=d_limit)
        problem = MBCProblem.build(model, friction_mode, limits)
        prop = mbc_proposal(problem, bounds if bounds is not None else (-100.0, 100.0))
        return Parametrisation("mbc", MBC_GAIN_NAMES, prop.offset, prop.T, gain_map=problem.gain_map())
    if kind == "linear":
        lim = np.concatenate([np.full(6, p_limit), np.full(6, d_limit)])
        return Parametrisation("linear", LINEAR_NAMES, np.zeros(12), np.diag(lim))
    if kind == "lqr":
        A, B = open_loop(linear_plant(model, friction_mode))
        names = tuple(f"w{i}" for i in range(N_WEIGHT_VARIABLES))
        return Parametrisation(
            "lqr", names, np.zeros(N_WEIGHT_VARIABLES), np.eye(N_WEIGHT_VARIABLES) * lqr_range, A=A, B=B
        )
    raise SynthesisError(f"--type: expected one of {', '.join(PARAMETRISATIONS)}, got {kind!r}")
