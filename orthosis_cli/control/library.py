r"""A plan library (``type: library``): track the plans of the nearest planned starts from the actual start.

A plan is made for one start (``orthosis plan``).  A library holds the plans of many starts
(``orthosis plan --library SAVABLE.h5``: one per savable cell of a savable map) and, for a run from
any start, makes its law from them by ``pick``:

* ``blend`` (the default): the plans' starts are triangulated (Delaunay) in knee and hip, deg; a
  start inside a triangle tracks the blend of the three plans at its corners, every table weighted by
  the start's barycentric coordinates, so the reference leaves from the run's own knee and hip; a
  start outside every triangle, or on a plan's own start, tracks that nearest plan alone;
* ``nearest``: the plan whose start is nearest in the metric

.. math::

    d = \sqrt{(\Delta q_2)^2 + (\Delta q_3)^2}\quad\text{(knee and hip, deg)},

the two angles a crouch is given by (the ankle balances, Eq. 21).  Either is tracked as
:class:`~orthosis_cli.control.tracking.TrackingLaw` does, time 0 being the start of the run.  Ties
go to the plan listed first.  Every plan of a library shares its knots, upright gain and torque
limit.  The choice is made once per run, where the start is known: per cell in ``viability`` and
``robustness`` (each cell packs the law it made into the compiled engine), at the initial state
in ``simulate``, and from the measured start while the device is ready on the rig (which may also
plan a start no plan is near: ``plan_on_rig``).  A controller file names the library::

    type: library
    library:
      library: library.h5     # relative to this file
      torque_limit_nm: 17.2   # optional: the library's own limit by default
      pick: blend             # or nearest

and a library artefact itself is a controller too (``--controller library.h5``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli import artefacts
from orthosis_cli.config import non_negative, positive, require
from orthosis_cli.control import (
    kinds,
    tracking,  # as a module: tracking imports controllers, which imports this
)
from orthosis_cli.control.controllers import ControllerSpec, StaticLaw
from orthosis_cli.errors import ArtefactError, ConfigError
from orthosis_cli.model import Model

Array = NDArray[Any]

#: the metric a library picks its plan by, in words (stored with every library)
METRIC = "euclidean distance of (knee, hip) in deg"
#: how a run's law is made from the library's plans
PICKS = ("nearest", "blend")


@dataclass(frozen=True)
class RigPlanParams:
    """``library.plan_on_rig``: plan from the measured start on the rig when no plan's start is near it.

    ``run-rig`` reads the start while the device is ready; when the nearest plan's start is more than
    ``beyond_deg`` from it (in :data:`METRIC`), it plans that start (``orthosis plan``'s search, with
    the plan config ``config``: a file relative to the controller file, or ``paper:plan``), in a
    process of its own that is stopped after ``time_limit_s``.  No plan in time leaves the device
    disabled (exit 6).
    """

    beyond_deg: float = 3.0
    config: str = "paper:plan"
    time_limit_s: float = 60.0

    def __post_init__(self) -> None:
        non_negative(self.beyond_deg, "plan_on_rig.beyond_deg")
        positive(self.time_limit_s, "plan_on_rig.time_limit_s")


@dataclass(frozen=True)
class LibraryParams:
    """The ``library`` section of a controller file."""

    library: str
    torque_limit_nm: float | None = None
    pick: str = "blend"
    plan_on_rig: RigPlanParams | None = None

    def __post_init__(self) -> None:
        if self.torque_limit_nm is not None:
            positive(self.torque_limit_nm, "torque_limit_nm")
        require(self.pick in PICKS, "pick", f"expected one of {', '.join(PICKS)}, got {self.pick!r}")


@dataclass(frozen=True)
class PlanLibrary:
    """The plans of a library, stacked: plan ``i`` starts at ``starts_deg[i]`` (ankle, knee, hip from upright)."""

    starts_deg: Array
    t: Array
    x_ref: Array
    u_ref: Array
    K: Array
    K_upright: Array
    torque_limit_nm: float
    model_sha256: str
    source: str
    margin_level: Array

    @property
    def n_plans(self) -> int:
        """How many plans the library holds."""
        return int(self.starts_deg.shape[0])

    def tables(self, i: int) -> tracking.PlanTables:
        """Plan ``i`` as the tracking law's tables.

        Parameters
        ----------
        i : int
            The plan's index.
        """
        return tracking.PlanTables(
            self.t,
            self.x_ref[i],
            self.u_ref[i],
            self.K[i],
            self.K_upright,
            self.torque_limit_nm,
            self.model_sha256,
            f"{self.source}[{i}]",
        )


def write_library(
    path: str | Path,
    prov: artefacts.Provenance,
    lib: PlanLibrary,
    extra: dict[str, Array] | None = None,
    overwrite: bool = False,
) -> None:
    """Write a library as an ``orthosis/plan-library`` artefact (atomically, sealed).

    Parameters
    ----------
    path : str or Path
        The output.
    prov : Provenance
        Its kind and provenance.
    lib : PlanLibrary
        The plans.
    extra : dict of ndarray, optional
        More datasets (the figures of each plan and of the starts that have none).
    overwrite : bool
        Replace an existing file.
    """
    with artefacts.write_h5(path, prov, overwrite) as fh:
        fh.attrs["model_sha256"] = lib.model_sha256
        fh.attrs["torque_limit_nm"] = lib.torque_limit_nm
        fh.attrs["metric"] = METRIC
        fh.attrs["n_plans"] = lib.n_plans
        fh["starts_deg"] = lib.starts_deg
        fh["starts_deg"].attrs["units"] = "deg from upright: [ankle, knee, hip] of each plan's start"
        fh["t"] = lib.t
        fh["t"].attrs["units"] = "s (the knots every plan shares)"
        fh.create_dataset("x_ref", data=lib.x_ref, compression="gzip")
        fh.create_dataset("u_ref", data=lib.u_ref, compression="gzip")
        fh.create_dataset("K", data=lib.K, compression="gzip")
        fh["margin_level"] = lib.margin_level
        fh["margin_level"].attrs["meaning"] = "the 1-based margin level of each plan (configs/paper/plan.yaml)"
        fh.create_group("upright")["K"] = lib.K_upright
        for name, value in (extra or {}).items():
            fh[name] = value


def read_library(path: str | Path) -> PlanLibrary:
    """Read an ``orthosis/plan-library`` artefact; its layout checked (exit 3 when damaged).

    Parameters
    ----------
    path : str or Path
        The library.
    """
    p = Path(path)
    names = ("starts_deg", "t", "x_ref", "u_ref", "K", "upright/K", "margin_level")
    with artefacts.open_h5(p, artefacts.PLAN_LIBRARY_KIND) as fh:
        for name in names:
            if name not in fh or not hasattr(fh[name], "shape"):
                raise ArtefactError(f"{p}: plan library has no /{name} dataset")
        starts, t, x_ref, u_ref, K, K_up = (np.asarray(fh[k][()], dtype=float) for k in names[:-1])
        level = np.asarray(fh["margin_level"][()])
        limit = fh.attrs.get("torque_limit_nm")
        digest = fh.attrs.get("model_sha256")
    n = starts.shape[0] if starts.ndim == 2 else -1
    nk = t.shape[0] if t.ndim == 1 else -1
    if n < 1 or nk < 2:
        raise ArtefactError(f"{p}: expected at least one plan of at least 2 knots, got {starts.shape}, {t.shape}")
    arrays = {"starts_deg": starts, "x_ref": x_ref, "u_ref": u_ref, "K": K, "upright/K": K_up, "margin_level": level}
    shapes = {
        "starts_deg": (n, 3),
        "x_ref": (n, nk, 6),
        "u_ref": (n, nk, 2),
        "K": (n, nk, 2, 6),
        "upright/K": (2, 6),
        "margin_level": (n,),
    }
    limit_nm = tracking.check_tables(p, t, arrays, shapes, limit)
    return PlanLibrary(starts, t, x_ref, u_ref, K, K_up, limit_nm, str(digest or ""), str(p), level)


class LibraryLaw(StaticLaw):
    """The plan of the nearest start, tracked: :meth:`for_start` gives the law of one run.

    Parameters
    ----------
    lib : PlanLibrary
        The plans.
    torque_limit_nm : float
        The saturation of each command, Nm.
    """

    name = "library"

    def __init__(
        self, lib: PlanLibrary, torque_limit_nm: float, pick: str = "blend", plan_on_rig: RigPlanParams | None = None
    ) -> None:
        self.lib = lib
        self.torque_limit_nm = float(torque_limit_nm)
        self.pick = pick
        self.plan_on_rig = plan_on_rig
        self.laws = [tracking.TrackingLaw(lib.tables(i), torque_limit_nm) for i in range(lib.n_plans)]
        self._mesh: Any = None
        kh = lib.starts_deg[:, 1:3]
        # a blend needs a triangle; with fewer than three starts not on one line every run tracks the nearest
        if pick == "blend" and lib.n_plans >= 3 and np.linalg.matrix_rank(kh[1:] - kh[0]) == 2:
            from scipy.spatial import Delaunay

            self._mesh = Delaunay(kh)

    @property
    def horizon_s(self) -> float:
        """The plans' last knot, s: the upright LQR takes over after it."""
        return float(self.lib.t[-1])

    def choose(self, x0: ArrayLike) -> Array:
        """The index of the plan each start (..., 6) tracks: the nearest in :data:`METRIC` (first on a tie).

        A start without a balanced ankle (NaN) gets plan 0; it is not run.

        Parameters
        ----------
        x0 : array_like
            Initial states ``[q1, q2, q3, qd1, qd2, qd3]`` (rad, rad/s).
        """
        x = np.asarray(x0, dtype=float)
        kh = np.degrees(x[..., 1:3])
        d = np.linalg.norm(kh[..., None, :] - self.lib.starts_deg[:, 1:3], axis=-1)
        return np.where(np.isnan(d).any(axis=-1), 0, np.argmin(np.nan_to_num(d, nan=np.inf), axis=-1))

    def distance_deg(self, x0: ArrayLike) -> Array:
        """How far each start is from the start of the plan it tracks, in :data:`METRIC`.

        Parameters
        ----------
        x0 : array_like
            Initial states (..., 6).
        """
        x = np.asarray(x0, dtype=float)
        i = self.choose(x)
        return np.asarray(np.linalg.norm(np.degrees(x[..., 1:3]) - self.lib.starts_deg[i, 1:3], axis=-1))

    def weights(self, x0: ArrayLike) -> tuple[Array, Array]:
        """The plans each start (n, 6) blends and their weights, ``(idx, w)``, both (n, 3).

        With ``pick: nearest``, and for a start outside the triangles of the plans' starts, the nearest
        plan with weight 1 (and two unused slots of weight 0).  Otherwise the three plans at the corners
        of the triangle (Delaunay, in knee and hip) that holds the start, weighted by the start's
        barycentric coordinates: the blend's reference starts at the run's knee and hip.

        Parameters
        ----------
        x0 : array_like
            Initial states (n, 6).
        """
        x = np.asarray(x0, dtype=float).reshape(-1, 6)
        near = np.asarray(self.choose(x)).reshape(-1)
        idx = np.stack([near, near, near], axis=-1)
        w = np.zeros(idx.shape)
        w[:, 0] = 1.0
        if self._mesh is None:
            return idx, w
        kh = np.degrees(x[:, 1:3])
        ok = np.isfinite(kh).all(axis=-1)
        simplex = np.full(x.shape[0], -1)
        simplex[ok] = self._mesh.find_simplex(kh[ok])
        inside = simplex >= 0
        T = self._mesh.transform[simplex[inside]]
        b = np.einsum("nij,nj->ni", T[:, :2], kh[inside] - T[:, 2])
        idx[inside] = self._mesh.simplices[simplex[inside]]
        w[inside] = np.column_stack([b, 1.0 - b.sum(axis=-1)])
        # on a plan's own start (to rounding) the run tracks that plan, not a blend equal to it
        own = w.max(axis=-1) >= 1.0 - 1e-9
        corner = idx[own, np.argmax(w[own], axis=-1)]
        idx[own] = corner[:, None]
        w[own] = [1.0, 0.0, 0.0]
        return idx, w

    def _law(self, idx: Array, w: Array) -> tracking.TrackingLaw:
        """Plan ``idx[0]``'s law when it has all the weight, else the weighted sum of the plans' tables."""
        if w[0] == 1.0:
            return self.laws[int(idx[0])]
        lib = self.lib
        x_ref, u_ref, K = (np.tensordot(w, a[idx], axes=1) for a in (lib.x_ref, lib.u_ref, lib.K))
        return tracking.TrackingLaw.of(lib.t, x_ref, u_ref, K, lib.K_upright, self.torque_limit_nm)

    def describe(self, x0: ArrayLike) -> str:
        """How the law of a run from ``x0`` (6,) is made, in words (the rig's ``plan/picked`` event).

        Parameters
        ----------
        x0 : array_like
            The run's initial state.
        """
        x = np.asarray(x0, dtype=float).reshape(1, 6)
        idx, w = (a[0] for a in self.weights(x))
        near = f"the plan of the nearest start, {float(self.distance_deg(x)[0]):.2f} deg away"
        if w[0] == 1.0:
            outside = self._mesh is not None and int(self._mesh.find_simplex(np.degrees(x[:, 1:3]))[0]) < 0
            return near + (" (outside the plans' triangles)" if outside else "")
        corners = ", ".join(
            f"({self.lib.starts_deg[i, 1]:.2f}, {self.lib.starts_deg[i, 2]:.2f}) x {wi:.3f}"
            for i, wi in zip(idx, w, strict=True)
        )
        return f"a blend of the plans of three starts (knee, hip deg, weight): {corners}"

    def for_start(self, x0: ArrayLike) -> tracking.TrackingLaw:
        """The tracking law of a run from ``x0`` (6,).

        Parameters
        ----------
        x0 : array_like
            The run's initial state.
        """
        idx, w = self.weights(np.asarray(x0, dtype=float).reshape(1, 6))
        return self._law(idx[0], w[0])

    def torques(self, q: ArrayLike, qd: ArrayLike, z: ArrayLike | None = None, t: ArrayLike | None = None) -> Array:
        """Not defined without a start: a library picks its plan per run (:meth:`for_start`).

        Parameters
        ----------
        q, qd : array_like
            Joint angles and velocities.
        z : array_like, optional
            Not used.
        t : array_like, optional
            Not used.
        """
        raise ConfigError(
            f"{self.lib.source}: a plan library picks its plan from a run's start; this command runs it without "
            "one (simulate, viability, robustness and run-rig take it)"
        )

    def signals(self, q: ArrayLike, qd: ArrayLike) -> dict[str, Array]:
        """No internal quantities: an empty mapping.

        Parameters
        ----------
        q, qd : array_like
            Not used.
        """
        return {}

    def jacobians(self) -> tuple[Array, Array]:
        """P and D of the upright LQR every plan ends in (what ``analyze`` linearises)."""
        K = self.lib.K_upright
        return -K[:, :3], -K[:, 3:]

    def pack(self, c: Array, layout: Mapping[str, int]) -> None:
        """Not one vector: the compiled engine takes the plan each start picks (``for_starts``).

        Parameters
        ----------
        c : ndarray
            The engine's controller vector.
        layout : mapping
            Its offsets and codes.
        """
        raise ConfigError(f"{self.lib.source}: a plan library packs one plan per start, not one law for all")

    def for_starts(self, X0: ArrayLike) -> tuple[Sequence[tracking.TrackingLaw], Array]:
        """The laws the starts ``X0`` (n, 6) use, each once, and each start's index into them.

        Parameters
        ----------
        X0 : array_like
            Initial states (n, 6).
        """
        idx, w = self.weights(X0)
        # one law per distinct (plans, weights): a nearest pick shares its plan's law among its starts
        key = np.concatenate([idx.astype(float), w], axis=-1)
        _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
        laws = [self._law(idx[i], w[i]) for i in first]
        return laws, inverse.reshape(-1).astype(np.int64)


def _make(spec: ControllerSpec, model: Model) -> LibraryLaw:
    params: LibraryParams = spec.params
    lib = read_library(params.library)
    remedy = "build it again with orthosis plan --library on this model"
    tracking.refuse_other_model(lib.model_sha256, model, params.library, "a plan library", remedy)
    limit = lib.torque_limit_nm if params.torque_limit_nm is None else params.torque_limit_nm
    return LibraryLaw(lib, limit, params.pick, params.plan_on_rig)


def _resolve(params: LibraryParams, base: Path) -> LibraryParams:
    path = Path(params.library)
    if not path.is_absolute():
        params = replace(params, library=str(base / path))
    rig = params.plan_on_rig
    if rig is not None and ":" not in rig.config and not Path(rig.config).is_absolute():
        params = replace(params, plan_on_rig=replace(rig, config=str(base / rig.config)))
    return params


KIND = kinds.register(
    kinds.ControllerKind(
        "library",
        _make,
        section="library",
        params=LibraryParams,
        summary="a plan library: the plan of the nearest planned start, tracked from the actual start",
        resolve=_resolve,
        artefacts=(artefacts.PLAN_LIBRARY_KIND,),
        from_artefact=lambda path: LibraryParams(library=str(path)),
    )
)
