"""The ``orthosis/plan`` artefact (``plan.h5``): a plan's tables, how it was found, and the reader.

Layout (HDF5, sealed and written atomically by :func:`orthosis_cli.artefacts.write_h5`):

* ``/t`` (n,) s, ``/x_ref`` (n, 6) rad and rad/s, ``/u_ref`` (n, 2) Nm, ``/K`` (n, 2, 6): the
  tracking law's tables (:mod:`orthosis_cli.plan.track`), every ``tvlqr.knot_dt_s``;
* ``/upright/K`` (2, 6), ``/upright/P`` (6, 6): the upright LQR after the horizon and its cost-to-go
  (the Riccati sweep's terminal value), ``/upright/x`` (6,) the state it regulates to;
* ``/weights/Q``, ``/weights/R``, ``/weights/terminal_Q``, ``/weights/terminal_R``;
* ``/start`` (6,): the start; ``/optimum/t``, ``/x``, ``/u``: the collocation's optimum at its boundaries;
* ``/margins/levels`` (L, 4): every margin level of the config (columns ``knee_deg, zmp_m, band_deg,
  torque_nm``), with the chosen level and its margins as attributes of ``/margins``;
* ``/attempts``: per level tried, in the order tried, ``level`` (1-based), ``status`` (IPOPT's, codes
  of its ``names``), ``iterations``, ``solve_seconds``, ``replay`` (-1: no optimum to replay,
  0 failed, 1 passed), ``replay_defect_deg``, ``refine_rounds`` and ``intervals`` (the kept optimum's
  mesh: the config's, or finer after refinement);
* ``/replay``: the chosen optimum's replay figures, as attributes;
* ``/check``: the nominal tracking run's figures (JSON ``summary`` attribute).

Root attributes: the provenance, ``model_sha256`` (:meth:`Model.digest <orthosis_cli.model.model.Model.digest>`),
``start_deg`` (ankle, knee, hip from upright, JSON), ``margin_level`` (1-based: row ``margin_level - 1``
of ``/margins/levels``), ``horizon_s``,
``torque_limit_nm``.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli import artefacts
from orthosis_cli.artefacts import PLAN_KIND
from orthosis_cli.control.tracking import X_UPRIGHT, TrackingLaw
from orthosis_cli.errors import ArtefactError, ConfigError
from orthosis_cli.model import Model
from orthosis_cli.plan.config import MARGIN_FIELDS, PlanConfig
from orthosis_cli.plan.track import TrackedRun

if TYPE_CHECKING:  # the reader needs neither (nor CasADi, which they import): a controller reads plans
    from orthosis_cli.plan.trajectory import Plan
    from orthosis_cli.plan.tvlqr import TVLQR

Array = NDArray[Any]

ATTEMPT_FIELDS = ("level", "status", "iterations", "solve_seconds", "replay", "replay_defect_deg")
REPLAY_FIELDS = (
    "max_defect_deg",
    "max_speed_defect_deg_s",
    "max_knee_deg",
    "zmp_min_m",
    "zmp_max_m",
    "final_error_deg",
    "open_loop_divergence_s",
)


def write_plan(
    out: str | Path,
    prov: artefacts.Provenance,
    model: Model,
    cfg: PlanConfig,
    plan: Plan,
    gains: TVLQR,
    check: TrackedRun | None = None,
    overwrite: bool = False,
) -> Path:
    """Write ``plan.h5``.

    Parameters
    ----------
    out : str or Path
        The artefact.
    prov : Provenance
        Its kind (``orthosis/plan``), config and inputs.
    model : Model
        The model planned on (its digest is recorded).
    cfg : PlanConfig
        The config (weights, margin levels, torque limit).
    plan : Plan
        The plan: start, level, optimum, replay, attempts.
    gains : TVLQR
        Its tables.
    check : TrackedRun, optional
        The nominal tracking run, whose figures are stored.
    overwrite : bool
        Replace an existing file.
    """
    from orthosis_cli.savable.transcription import STATUS_NAMES, status_code

    Q, R, Qf, Rf = cfg.tvlqr.weights()
    level = cfg.margins[plan.level]
    start_deg = np.degrees(plan.x0[:3] - X_UPRIGHT[:3])
    with artefacts.write_h5(out, prov, overwrite) as fh:
        fh.attrs["model_sha256"] = model.digest()
        fh.attrs["start_deg"] = json.dumps([float(v) for v in start_deg])
        fh.attrs["margin_level"] = plan.level + 1
        fh.attrs["horizon_s"] = float(gains.t[-1])
        fh.attrs["torque_limit_nm"] = cfg.torque_limit_nm
        for name, data, units in (
            ("t", gains.t, "s"),
            ("x_ref", gains.x_ref, "rad, rad/s: [q1, q2, q3, qd1, qd2, qd3] of the reference at each knot"),
            ("u_ref", gains.u_ref, "N m: [u_knee, u_hip] of the reference at each knot"),
            ("K", gains.K, "N m/rad, N m s/rad: u = sat(u_ref + K (x_ref - x)), rows knee, hip"),
        ):
            fh[name] = data
            fh[name].attrs["units"] = units
        fh["t"].attrs["meaning"] = "the knots; every table is linear in t between them (plan/track.py)"
        up = fh.create_group("upright")
        up["K"] = gains.K_upright
        up["K"].attrs["meaning"] = "after the horizon: u = sat(-K (x - x_up)), x_up = /upright/x (upright at rest)"
        up["P"] = gains.P_upright
        up["P"].attrs["meaning"] = "the upright LQR's cost-to-go: the Riccati sweep's terminal value"
        up["x"] = X_UPRIGHT
        w = fh.create_group("weights")
        for name, data in (("Q", Q), ("R", R), ("terminal_Q", Qf), ("terminal_R", Rf)):
            w[name] = data
        w.attrs["terminal_friction_mode"] = cfg.tvlqr.terminal_friction_mode
        w.attrs["knot_dt_s"] = cfg.tvlqr.knot_dt_s
        fh["start"] = plan.x0
        fh["start"].attrs["units"] = "rad, rad/s"
        opt = fh.create_group("optimum")
        sol = plan.solution
        opt["t"] = sol.t
        opt["x"] = sol.x
        opt["u"] = sol.u
        opt.attrs["effort_nm2s"] = sol.effort
        opt.attrs["status"] = sol.status
        opt.attrs["peak_torque_nm"] = plan.peak_torque_nm
        mg = fh.create_group("margins")
        mg["levels"] = np.array([lv.as_tuple() for lv in cfg.margins], dtype=float)
        mg["levels"].attrs["columns"] = ",".join(MARGIN_FIELDS)
        mg.attrs["level"] = plan.level + 1
        for name, v in zip(MARGIN_FIELDS, level.as_tuple(), strict=True):
            mg.attrs[name] = v
        at = fh.create_group("attempts")
        at["level"] = np.array([a.level + 1 for a in plan.attempts], dtype=np.int64)
        at["status"] = np.array([status_code(a.status) for a in plan.attempts], dtype=np.int8)
        at["status"].attrs["names"] = json.dumps(list(STATUS_NAMES))
        at["iterations"] = np.array([a.iterations for a in plan.attempts], dtype=np.int64)
        at["solve_seconds"] = artefacts.wall_clock(np.array([a.seconds for a in plan.attempts], dtype=float))
        at["replay"] = np.array(
            [-1 if a.replay_passed is None else int(a.replay_passed) for a in plan.attempts], dtype=np.int8
        )
        at["replay"].attrs["meaning"] = "-1: no optimum to replay, 0: replay failed, 1: replay passed"
        defects = [math.nan if a.replay_defect_deg is None else a.replay_defect_deg for a in plan.attempts]
        at["replay_defect_deg"] = np.array(defects, dtype=float)
        at["replay_defect_deg"].attrs["units"] = "deg: the replay's largest interval-end angle error (NaN: no replay)"
        at["refine_rounds"] = np.array([a.refine_rounds for a in plan.attempts], dtype=np.int64)
        at["refine_rounds"].attrs["meaning"] = "rounds of mesh refinement of the attempt's kept optimum"
        at["intervals"] = np.array([a.intervals for a in plan.attempts], dtype=np.int64)
        at["intervals"].attrs["meaning"] = "the kept optimum's collocation intervals (0: no optimum)"
        rp = fh.create_group("replay")
        rp.attrs["passed"] = plan.replay.passed
        for name in REPLAY_FIELDS:
            rp.attrs[name] = float(getattr(plan.replay, name))
        if check is not None:
            ck = fh.create_group("check")
            ck.attrs["summary"] = json.dumps(check.summary())
            ck.attrs["meaning"] = "the tracking law on the plan's own plant from its start (numpy RK4)"
    return Path(out)


@dataclass
class PlanArtefact:
    """An ``orthosis/plan`` artefact in memory."""

    t: Array
    x_ref: Array
    u_ref: Array
    K: Array
    K_upright: Array
    P_upright: Array
    weights: dict[str, Array]
    start: Array
    start_deg: list[float]
    #: 1-based: the plan's margins are row ``margin_level - 1`` of ``levels``
    margin_level: int
    margins: dict[str, float]
    levels: Array
    attempts: dict[str, Array]
    replay: dict[str, Any]
    optimum: dict[str, Array]
    check: dict[str, Any] | None
    model_sha256: str
    torque_limit_nm: float
    attrs: dict[str, Any]

    @property
    def horizon_s(self) -> float:
        """The plan's horizon, s (its last knot)."""
        return float(self.t[-1])

    def law(self) -> TrackingLaw:
        """The tracking law of these tables (:mod:`orthosis_cli.plan.track`)."""
        return TrackingLaw.of(self.t, self.x_ref, self.u_ref, self.K, self.K_upright, self.torque_limit_nm)

    def require_model(self, model: Model, path: str | Path = "plan") -> None:
        """Refuse to track this plan on a model other than the one it was planned on (by digest).

        Parameters
        ----------
        model : Model
            The model about to be used.
        path : str or Path
            The plan's file, named in the error.
        """
        if model.digest() != self.model_sha256:
            raise ConfigError(
                f"{path}: planned on another model (model_sha256 {self.model_sha256[:12]}..., "
                f"this model's is {model.digest()[:12]}...); plan again for this model"
            )


_HEX64 = re.compile(r"[0-9a-f]{64}")


def read_plan(path: str | Path) -> PlanArtefact:
    """Read an ``orthosis/plan`` artefact; a damaged or edited layout is an exit-3 error.

    Parameters
    ----------
    path : str or Path
        The HDF5 file ``orthosis plan --out`` wrote.
    """
    with artefacts.open_h5(path, PLAN_KIND) as fh:
        try:
            attrs = {k: (v.item() if hasattr(v, "item") else v) for k, v in fh.attrs.items()}
            mg = fh["margins"]
            check = json.loads(str(fh["check"].attrs["summary"])) if "check" in fh else None
            p = PlanArtefact(
                t=fh["t"][()],
                x_ref=fh["x_ref"][()],
                u_ref=fh["u_ref"][()],
                K=fh["K"][()],
                K_upright=fh["upright/K"][()],
                P_upright=fh["upright/P"][()],
                weights={k: fh["weights"][k][()] for k in ("Q", "R", "terminal_Q", "terminal_R")},
                start=fh["start"][()],
                start_deg=json.loads(str(attrs["start_deg"])),
                margin_level=attrs["margin_level"],
                margins={k: mg.attrs[k] for k in MARGIN_FIELDS},
                levels=mg["levels"][()],
                attempts={k: fh["attempts"][k][()] for k in ATTEMPT_FIELDS},
                replay={k: (v.item() if hasattr(v, "item") else v) for k, v in fh["replay"].attrs.items()},
                optimum={k: fh["optimum"][k][()] for k in ("t", "x", "u")},
                check=check,
                model_sha256=attrs["model_sha256"],
                torque_limit_nm=attrs["torque_limit_nm"],
                attrs=attrs,
            )
        except KeyError as exc:
            raise ArtefactError(f"{path}: plan artefact lacks {exc}") from None
        except ValueError as exc:  # JSON text that is not JSON
            raise ArtefactError(f"{path}: damaged plan artefact ({str(exc)[:80]})") from None
    _check_layout(p, Path(path))
    return p


def _check_layout(p: PlanArtefact, path: Path) -> None:
    # the seal catches damage; an edit made on purpose (ORTHOSIS_IGNORE_SEAL) or a file of another writer
    # still must not reach a controller: every table's shape, type and finiteness is checked here
    def bad(what: str) -> ArtefactError:
        return ArtefactError(f"{path}: damaged plan artefact ({what})")

    def real(name: str, a: Any, shape: tuple[int, ...]) -> None:
        if not isinstance(a, np.ndarray) or a.dtype.kind != "f" or a.shape != shape:
            got = f"{a.shape} of {a.dtype}" if isinstance(a, np.ndarray) else type(a).__name__
            raise bad(f"/{name} has shape {got}, expected {shape} of floats")
        if not np.all(np.isfinite(a)):
            raise bad(f"/{name} holds values that are not finite")

    t = p.t
    if not isinstance(t, np.ndarray) or t.ndim != 1 or t.size < 2 or t.dtype.kind != "f":
        raise bad("/t must be a list of at least two times")
    n = t.size
    real("t", t, (n,))
    if t[0] != 0.0 or not np.all(np.diff(t) > 0):
        raise bad("/t must start at 0 and increase")
    real("x_ref", p.x_ref, (n, 6))
    real("u_ref", p.u_ref, (n, 2))
    real("K", p.K, (n, 2, 6))
    real("upright/K", p.K_upright, (2, 6))
    real("upright/P", p.P_upright, (6, 6))
    for k, shape in (("Q", (6, 6)), ("R", (2, 2)), ("terminal_Q", (6, 6)), ("terminal_R", (2, 2))):
        real(f"weights/{k}", p.weights[k], shape)
    real("start", p.start, (6,))
    lim = p.torque_limit_nm
    if isinstance(lim, bool) or not isinstance(lim, (int, float)) or not (math.isfinite(lim) and lim > 0):
        raise bad(f"its torque_limit_nm attribute {lim!r:.40} is not a positive number of Nm")
    p.torque_limit_nm = float(lim)
    if not (isinstance(p.model_sha256, str) and _HEX64.fullmatch(p.model_sha256)):
        raise bad(f"its model_sha256 attribute {p.model_sha256!r:.40} is not a SHA-256")
    levels = p.levels
    if not (isinstance(levels, np.ndarray) and levels.ndim == 2 and levels.shape[1] == len(MARGIN_FIELDS)):
        raise bad("/margins/levels must be a table of four columns")
    real("margins/levels", levels, levels.shape)
    if not artefacts.is_count(p.margin_level, 1) or int(p.margin_level) > levels.shape[0]:
        raise bad(f"its margin_level attribute {p.margin_level!r:.40} is not a level of /margins/levels")
    p.margin_level = int(p.margin_level)
    sd = p.start_deg
    if not (isinstance(sd, list) and len(sd) == 3 and all(isinstance(v, (int, float)) for v in sd)):
        raise bad("its start_deg attribute is not three angles")
    m = p.optimum
    nt = m["t"].shape[0] if m["t"].ndim == 1 else -1
    real("optimum/t", m["t"], (nt,))
    real("optimum/x", m["x"], (nt, 6))
    real("optimum/u", m["u"], (nt, 2))
