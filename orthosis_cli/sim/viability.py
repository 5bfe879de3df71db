r"""Region of viability (Sect. 4.2): a grid of balanced initial conditions, each simulated and classified.

Every cell starts at rest from knee and hip angles on a grid, with the ankle
solved for balance (Eq. 21), and is simulated with the compiled closed loop of
:func:`orthosis_cli.sim.kernel.run_cells`.  Outcome codes:

=====  =======================  =====================================================
code   name                     meaning
=====  =======================  =====================================================
0      viable                   neither failure below
1      knee_hyperextension      knee beyond the hyperextension threshold (2 deg)
2      zmp_exit                 ZMP outside the support region (-35..110 mm) at some time
3      both                     1 and 2
4      destabilised             a joint beyond 95 deg from upright
5      no_balanced_ic           Eq. 21 has no admissible ankle angle
=====  =======================  =====================================================

The grid is cut into chunks of ``chunk_cells`` cells (row-major over hip, then
knee).  Chunks run on any executor of :mod:`orthosis_cli.parallel` and stream
into ``OUT.partial.h5`` as they finish; the file is renamed to ``OUT`` when every
chunk of the run (or of its shard) is done.  A shard ``K/N`` computes the chunks
with ``chunk % N == K - 1``; :func:`merge` combines shards into the same map as
one run.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.config import FieldError, dump_yaml, positive, require
from orthosis_cli.control.controllers import Controller
from orthosis_cli.errors import ArtefactError, ConfigError, InterruptedRunError, OutputExistsError
from orthosis_cli.interrupts import deferred_interrupts
from orthosis_cli.model import Model
from orthosis_cli.model.plant import Plant, PlantOptions
from orthosis_cli.sim import integrate, kernel
from orthosis_cli.sim.metrics import MetricThresholds

Array = NDArray[Any]

VIABILITY_KIND = "orthosis/viability"
OUTCOME_NAMES = ("viable", "knee_hyperextension", "zmp_exit", "both", "destabilised", "no_balanced_ic")
VIABLE, HYPER, ZMP_EXIT, BOTH, DESTABILISED, NO_IC = range(6)
NOT_DONE = -1
#: per-cell datasets besides /outcome
CELL_DATASETS = ("peak_torque_nm", "settling_time_s", "ankle_deg", "zmp_min_m", "zmp_max_m")


@dataclass(frozen=True)
class GridConfig:
    """Knee (x axis) and hip (y axis) ranges in degrees relative to upright, inclusive, and point counts."""

    knee_deg: tuple[float, float] = (-30.0, 0.0)
    hip_deg: tuple[float, float] = (-20.0, 60.0)
    knee_points: int = 13
    hip_points: int = 33

    def __post_init__(self) -> None:
        for name in ("knee_deg", "hip_deg"):
            lo, hi = getattr(self, name)
            require(lo <= hi, name, f"expected [low, high] with low <= high, got {[lo, hi]}")
        require(self.knee_points >= 1, "knee_points", f"must be at least 1, got {self.knee_points}")
        require(self.hip_points >= 1, "hip_points", f"must be at least 1, got {self.hip_points}")

    def axes(self) -> tuple[Array, Array]:
        """(knee_deg, hip_deg) grid axes."""
        return np.linspace(*self.knee_deg, self.knee_points), np.linspace(*self.hip_deg, self.hip_points)


@dataclass(frozen=True)
class EngineConfig:
    """Fixed-step RK4 of the compiled loop; metrics sampled at every step.

    Early stopping (see :func:`~orthosis_cli.sim.kernel.run_cells`) ends a
    cell once it has destabilised or come to rest inside the settling band.
    """

    dt_s: float = 1e-3
    early_stop: bool = True
    rest_speed_deg_s: float = 0.05
    rest_margin_deg: float = 0.5
    rest_torque_margin_nm: float = 0.1

    def __post_init__(self) -> None:
        positive(self.dt_s, "dt_s")
        positive(self.rest_speed_deg_s, "rest_speed_deg_s")
        positive(self.rest_margin_deg, "rest_margin_deg")
        positive(self.rest_torque_margin_nm, "rest_torque_margin_nm")


@dataclass(frozen=True)
class ViabilityConfig:
    """Body of ``configs/paper/viability.yaml``."""

    grid: GridConfig = field(default_factory=GridConfig)
    duration_s: float = 5.0
    plant: PlantOptions = field(default_factory=PlantOptions)
    thresholds: MetricThresholds = field(default_factory=MetricThresholds)
    engine: EngineConfig = field(default_factory=EngineConfig)
    chunk_cells: int = 64

    def __post_init__(self) -> None:
        positive(self.duration_s, "duration_s")
        n = self.duration_s / self.engine.dt_s
        if abs(n - round(n)) > 1e-6:
            raise FieldError("duration_s", f"must be a whole number of steps engine.dt_s={self.engine.dt_s:g}")
        require(self.chunk_cells >= 1, "chunk_cells", f"must be at least 1, got {self.chunk_cells}")

    @property
    def n_steps(self) -> int:
        return round(self.duration_s / self.engine.dt_s)


# -- cells --------------------------------------------------------------------------------------


def initial_states(model: Model, knee_deg: Array, hip_deg: Array) -> Array:
    """Balanced initial states at rest for flat arrays of knee/hip angles, (n, 6); NaN rows: none."""
    knee = np.radians(np.asarray(knee_deg, dtype=float))
    hip = np.radians(np.asarray(hip_deg, dtype=float))
    q1 = model.balanced_ankle_or_nan(knee, hip)
    X = np.zeros((knee.size, 6))
    X[:, 0], X[:, 1], X[:, 2] = q1, knee, hip
    return X


def kernel_args(cfg: ViabilityConfig) -> tuple[Any, ...]:
    """The scalar arguments of :func:`~orthosis_cli.sim.kernel.run_cells` after ``X0, p``."""
    th = cfg.thresholds
    e = cfg.engine
    return (
        e.dt_s,
        cfg.n_steps,
        math.radians(th.settle_band_deg),
        math.radians(th.destabilised_deg),
        math.radians(th.hyperextension_deg),
        e.early_stop,
        math.radians(e.rest_speed_deg_s),
        math.radians(e.rest_margin_deg),
        e.rest_torque_margin_nm,
    )


def classify(raw: Array, X0: Array, cfg: ViabilityConfig) -> dict[str, Array]:
    """Outcome codes and per-cell maps from :func:`run_cells` rows (NaN rows of X0: no balanced IC)."""
    n = X0.shape[0]
    th = cfg.thresholds
    ok = ~np.isnan(X0[:, 0])
    outcome = np.full(n, NO_IC, dtype=np.int8)
    res: dict[str, Array] = {k: np.full(n, np.nan) for k in CELL_DATASETS}
    res["ankle_deg"] = np.degrees(X0[:, 0] - math.pi / 2)
    if raw.shape[0]:
        r = raw
        hyper = np.maximum(np.degrees(r[:, 2]), 0.0) >= th.hyperextension_deg
        zmp_exit = r[:, 6] > 0
        destab = np.degrees(r[:, 3]) > th.destabilised_deg
        code = np.where(hyper & zmp_exit, BOTH, np.where(hyper, HYPER, np.where(zmp_exit, ZMP_EXIT, VIABLE)))
        code = np.where(destab, DESTABILISED, code)
        outcome[ok] = code.astype(np.int8)
        res["peak_torque_nm"][ok] = np.maximum(r[:, 0], r[:, 1])
        settle_idx = r[:, 7] + 1
        res["settling_time_s"][ok] = np.where(
            (settle_idx <= cfg.n_steps) & ~destab, settle_idx * cfg.engine.dt_s, np.nan
        )
        res["zmp_min_m"][ok] = r[:, 4]
        res["zmp_max_m"][ok] = r[:, 5]
    res["outcome"] = outcome
    return res


def run_chunk(task: tuple[int, Array, Array, tuple[Any, ...], ViabilityConfig]) -> tuple[int, dict[str, Array]]:
    """One chunk: (chunk id, initial states, packed loop, kernel args, config) -> classified cells."""
    chunk, X0, p, args, cfg = task
    ok = ~np.isnan(X0[:, 0])
    raw = kernel.run_cells(np.ascontiguousarray(X0[ok]), p, *args)
    return chunk, classify(raw, X0, cfg)


def compute_cells(model: Model, controller: Controller, cfg: ViabilityConfig, knee_deg: Array, hip_deg: Array) -> Any:
    """Classify arbitrary cells in memory (flat knee/hip arrays, deg): the engine without files."""
    X0 = initial_states(model, knee_deg, hip_deg)
    p = kernel.pack(Plant(model, cfg.plant), controller)
    return run_chunk((0, X0, p, kernel_args(cfg), cfg))[1]


def reference_cells(
    model: Model,
    controller: Controller,
    cfg: ViabilityConfig,
    knee_deg: Array,
    hip_deg: Array,
    *,
    method: str = "DOP853",
    rtol: float = 1e-10,
    atol: float = 1e-10,
    compiled_rhs: bool = True,
) -> dict[str, Array]:
    """Per-cell adaptive integration (scipy ``solve_ivp``) over the full horizon, no early stop.

    The trajectory is sampled at the engine's sample times, and the metrics are
    computed by :func:`orthosis_cli.sim.metrics.compute` on the numpy path's
    torques and ZMP.  ``compiled_rhs`` integrates the compiled right-hand side
    (pinned to ``Plant.accel`` + ``controller.torques``) for speed; otherwise the
    numpy path itself.
    """
    from scipy.integrate import solve_ivp

    from orthosis_cli.sim.metrics import compute

    X0 = initial_states(model, knee_deg, hip_deg)
    plant = Plant(model, cfg.plant)
    loop = integrate.ClosedLoop(plant, controller)
    p = kernel.pack(plant, controller)
    t = np.arange(cfg.n_steps + 1) * cfg.engine.dt_s
    a = model.params.assumptions
    rows = []

    def compiled(_t: float, x: Array) -> Array:
        return np.asarray(kernel.rhs_single(x, p))

    f: Callable[[float, Array], Array] = compiled if compiled_rhs else loop.rhs
    for x0 in X0[~np.isnan(X0[:, 0])]:
        sol = solve_ivp(f, (0.0, float(t[-1])), x0, method=method, t_eval=t, rtol=rtol, atol=atol)
        X = sol.y.T
        out = loop.outputs(X)
        m = compute(t, X[:, :3], out["u"][:, 1:], out["zmp"], (a.support_heel_m, a.support_toe_m), cfg.thresholds)
        dev = np.abs(X[:, :3] - np.array([math.pi / 2, 0.0, 0.0])).max(axis=-1)
        outside = np.nonzero(dev > math.radians(cfg.thresholds.settle_band_deg))[0]
        inside = (out["zmp"] >= a.support_heel_m) & (out["zmp"] <= a.support_toe_m)
        rows.append(
            [
                m["peak_torque_knee_nm"],
                m["peak_torque_hip_nm"],
                X[:, 1].max(),
                dev.max(),
                m["zmp_min_m"],
                m["zmp_max_m"],
                float(np.count_nonzero(~inside)),
                float(outside[-1]) if outside.size else -1.0,
                float(len(t)),
                float(cfg.n_steps),
            ]
        )
    raw = np.array(rows, dtype=float).reshape(-1, 10)
    return classify(raw, X0, cfg)


# -- identity of a run ----------------------------------------------------------------------------


def _sha(text: str | bytes) -> str:
    return hashlib.sha256(text.encode() if isinstance(text, str) else text).hexdigest()


@dataclass(frozen=True)
class RunIdentity:
    """What must match for chunks to belong to the same map."""

    grid_sha256: str
    config_sha256: str
    model_sha256: str
    controller_sha256: str
    n_chunks: int

    @classmethod
    def of(cls, model: Model, controller_yaml: str, cfg: ViabilityConfig) -> RunIdentity:
        knee, hip = cfg.grid.axes()
        n = knee.size * hip.size
        return cls(
            grid_sha256=_sha(knee.tobytes() + hip.tobytes()),
            config_sha256=_sha(dump_yaml(cfg)),
            model_sha256=model.digest(),
            controller_sha256=_sha(controller_yaml),
            n_chunks=-(-n // cfg.chunk_cells),
        )

    def attrs(self) -> dict[str, Any]:
        return {
            "grid_sha256": self.grid_sha256,
            "config_sha256": self.config_sha256,
            "model_sha256": self.model_sha256,
            "controller_sha256": self.controller_sha256,
            "n_chunks": self.n_chunks,
        }

    @classmethod
    def from_attrs(cls, attrs: Any, path: Path) -> RunIdentity:
        try:
            return cls(
                grid_sha256=str(attrs["grid_sha256"]),
                config_sha256=str(attrs["config_sha256"]),
                model_sha256=str(attrs["model_sha256"]),
                controller_sha256=str(attrs["controller_sha256"]),
                n_chunks=int(attrs["n_chunks"]),
            )
        except KeyError as exc:
            raise ArtefactError(f"{path}: viability artefact lacks the {exc} attribute") from None

    def mismatch(self, other: RunIdentity) -> str | None:
        for name, what in (
            ("grid_sha256", "grid"),
            ("config_sha256", "config"),
            ("model_sha256", "model"),
            ("controller_sha256", "controller"),
            ("n_chunks", "chunking"),
        ):
            if getattr(self, name) != getattr(other, name):
                return what
        return None


def parse_shard(text: str | None) -> tuple[int, int]:
    """``K/N`` (1-based) -> (K, N); None -> (1, 1)."""
    if text is None:
        return 1, 1
    k, sep, n = text.partition("/")
    try:
        kk, nn = int(k), int(n)
    except ValueError:
        kk, nn = 0, 0
    if not sep or nn < 1 or not 1 <= kk <= nn:
        raise ConfigError(f"--shard {text!r}: expected K/N with 1 <= K <= N (e.g. 3/8)")
    return kk, nn


def shard_chunks(n_chunks: int, shard: tuple[int, int]) -> list[int]:
    k, n = shard
    return [c for c in range(n_chunks) if c % n == k - 1]


def partial_path(out: Path) -> Path:
    return out.with_name(out.stem + ".partial" + out.suffix)


# -- the file --------------------------------------------------------------------------------------


def _write_flat(ds: Any, start: int, values: Array, nk: int) -> None:
    """Write flat cells [start, start + len) of a (n_hip, n_knee) dataset, row segment by row segment."""
    pos = 0
    c = start
    while pos < values.size:
        i, j = divmod(c, nk)
        m = min(nk - j, values.size - pos)
        ds[i, j : j + m] = values[pos : pos + m]
        pos += m
        c += m


def _create(path: Path, prov: Any, ident: RunIdentity, cfg: ViabilityConfig, shard: tuple[int, int]) -> None:
    import h5py

    knee, hip = cfg.grid.axes()
    tmp = path.with_name("." + path.name + ".tmp")
    with h5py.File(tmp, "w") as fh:
        for k, v in prov.as_attrs().items():
            fh.attrs[k] = v
        for k, v in ident.attrs().items():
            fh.attrs[k] = v
        fh.attrs["chunk_cells"] = cfg.chunk_cells
        fh.attrs["shard"] = f"{shard[0]}/{shard[1]}"
        fh.attrs["complete"] = False
        fh["knee_deg"] = knee
        fh["hip_deg"] = hip
        shape = (hip.size, knee.size)
        # chunked storage: each write touches a few rows
        rows = max(1, min(hip.size, -(-cfg.chunk_cells // knee.size)))
        o = fh.create_dataset("outcome", shape=shape, dtype=np.int8, fillvalue=NOT_DONE, chunks=(rows, knee.size))
        o.attrs["names"] = json.dumps(list(OUTCOME_NAMES))
        o.attrs["layout"] = "outcome[i, j] is the cell at hip_deg[i], knee_deg[j]"
        for name in CELL_DATASETS:
            fh.create_dataset(name, shape=shape, dtype=np.float64, fillvalue=np.nan, chunks=(rows, knee.size))
        fh.create_dataset("chunk_done", shape=(ident.n_chunks,), dtype=bool, fillvalue=False)
    os.replace(tmp, path)


def _write_fractions(fh: Any) -> dict[str, float]:
    outcome = fh["outcome"][()]
    n = outcome.size
    fr = {name: float(np.count_nonzero(outcome == code)) / n for code, name in enumerate(OUTCOME_NAMES)}
    grp = fh.require_group("fractions")
    for k, v in fr.items():
        grp.attrs[k] = v
    grp.attrs["n_cells"] = n
    return fr


@dataclass
class ViabilityRun:
    """Summary of a finished run (or shard)."""

    out: Path
    fractions: dict[str, float]
    chunks_run: int
    chunks_total: int
    shard: tuple[int, int]


def run(
    model: Model,
    controller: Controller,
    cfg: ViabilityConfig,
    out: str | Path,
    prov: Any,
    *,
    controller_yaml: str,
    executor: Any = None,
    shard: tuple[int, int] = (1, 1),
    resume: bool = False,
    overwrite: bool = False,
    progress: Callable[[int, int], None] | None = None,
    stop_after: int | None = None,
) -> ViabilityRun:
    """Compute the map (or one shard of it) into ``out``, chunk by chunk through ``OUT.partial.h5``.

    ``stop_after`` stops (as Ctrl-C does) after that many chunks finished in
    this call, raising :class:`InterruptedRunError`; it makes interruption
    deterministic for tests.
    """
    import h5py

    from orthosis_cli.parallel import SerialExecutor

    out = Path(out)
    part = partial_path(out)
    if out.exists() and not overwrite:
        raise OutputExistsError(f"{out}: output exists (pass --overwrite to replace it)")
    if not out.parent.exists():
        raise ConfigError(f"{out}: output folder {out.parent} does not exist")
    ident = RunIdentity.of(model, controller_yaml, cfg)
    if part.exists() and not resume:
        if not overwrite:
            raise OutputExistsError(
                f"{part}: an interrupted run left this file; pass --resume to continue it or --overwrite to restart"
            )
        part.unlink()
    if resume and part.exists():
        with h5py.File(part, "r") as fh:
            found = RunIdentity.from_attrs(fh.attrs, part)
            what = found.mismatch(ident)
            if what is not None:
                raise ConfigError(f"{part}: cannot resume, the {what} differs from this run's")
            if str(fh.attrs.get("shard")) != f"{shard[0]}/{shard[1]}":
                raise ConfigError(
                    f"{part}: cannot resume, it is shard {fh.attrs.get('shard')}, not {shard[0]}/{shard[1]}"
                )
    else:
        _create(part, prov, ident, cfg, shard)

    knee_ax, hip_ax = cfg.grid.axes()
    nk = knee_ax.size
    n_cells = nk * hip_ax.size
    mine = shard_chunks(ident.n_chunks, shard)
    with h5py.File(part, "r") as fh:
        done = fh["chunk_done"][()]
    todo = [c for c in mine if not done[c]]
    p = kernel.pack(Plant(model, cfg.plant), controller)
    args = kernel_args(cfg)
    C = cfg.chunk_cells

    def task(c: int) -> tuple[int, Array, Array, tuple[Any, ...], ViabilityConfig]:
        idx = np.arange(c * C, min((c + 1) * C, n_cells))
        i, j = np.divmod(idx, nk)
        return c, initial_states(model, knee_ax[j], hip_ax[i]), p, args, cfg

    tasks = [task(c) for c in todo]
    ex = executor if executor is not None else SerialExecutor()
    n_done_before = len(mine) - len(todo)
    finished = 0
    if progress is not None:
        progress(n_done_before, len(mine))
    with h5py.File(part, "r+") as fh, deferred_interrupts() as stop:
        try:
            for _, (c, cells) in ex.imap_unordered(run_chunk, tasks):
                start = c * C
                for name in ("outcome", *CELL_DATASETS):
                    _write_flat(fh[name], start, cells[name], nk)
                fh["chunk_done"][c] = True
                fh.flush()
                finished += 1
                if progress is not None:
                    progress(n_done_before + finished, len(mine))
                if stop_after is not None and finished >= stop_after and finished < len(todo):
                    raise KeyboardInterrupt
                if finished < len(todo):
                    stop.check()  # Ctrl-C / SIGTERM: stop between chunks, every finished chunk kept
        except KeyboardInterrupt:
            kept = n_done_before + finished
            err = InterruptedRunError(
                f"interrupted: {kept} of {len(mine)} chunks kept in {part}; rerun with --resume to continue"
            )
            err.exit_code = stop.exit_code
            raise err from None
        fr = _write_fractions(fh)
        fh.attrs["complete"] = True
    if out.exists() and overwrite:
        out.unlink()
    os.replace(part, out)
    return ViabilityRun(out=out, fractions=fr, chunks_run=finished, chunks_total=len(mine), shard=shard)


def merge(shards: Sequence[str | Path], out: str | Path, prov: Any, overwrite: bool = False) -> ViabilityRun:
    """Combine shard files of one map into one artefact, identical to an unsharded run."""
    import h5py

    from orthosis_cli import artefacts

    if not shards:
        raise ConfigError("merge: no shard files given")
    paths = [Path(s) for s in shards]
    ident: RunIdentity | None = None
    meta: dict[str, Any] = {}
    config_text = ""
    owner: dict[int, Path] = {}
    n_shards = None
    for sp in paths:
        with artefacts.open_h5(sp, VIABILITY_KIND) as fh:
            if not bool(fh.attrs.get("complete", False)):
                raise ArtefactError(f"{sp}: shard is not complete (finish it with --resume first)")
            found = RunIdentity.from_attrs(fh.attrs, sp)
            if ident is None:
                ident = found
                config_text = str(fh.attrs.get("config", ""))
                meta = {"chunk_cells": int(fh.attrs["chunk_cells"])}
            else:
                what = ident.mismatch(found)
                if what is not None:
                    raise ConfigError(f"{sp}: shard of a different map (its {what} differs from {paths[0]})")
            k, n = parse_shard(str(fh.attrs.get("shard")))
            if n_shards is None:
                n_shards = n
            elif n != n_shards:
                raise ConfigError(f"{sp}: shard {k}/{n} does not belong to a split into {n_shards} shards")
            done = fh["chunk_done"][()]
            for c in np.nonzero(done)[0]:
                if int(c) in owner:
                    raise ConfigError(f"{sp}: overlaps {owner[int(c)]} (chunk {int(c)} given twice)")
                owner[int(c)] = sp
    assert ident is not None
    missing = sorted(set(range(ident.n_chunks)) - set(owner))
    if missing:
        miss_shards = sorted({c % (n_shards or 1) + 1 for c in missing})
        raise ConfigError(f"merge: shards missing: {', '.join(f'{k}/{n_shards}' for k in miss_shards)}")
    prov.config_yaml = config_text
    outp = Path(out)
    with artefacts.write_h5(outp, prov, overwrite) as dst:
        for key, val in ident.attrs().items():
            dst.attrs[key] = val
        dst.attrs["chunk_cells"] = meta["chunk_cells"]
        dst.attrs["shard"] = "1/1"
        first = True
        for sp in paths:
            with h5py.File(sp, "r") as src:
                if first:
                    for name in ("knee_deg", "hip_deg"):
                        dst[name] = src[name][()]
                    for name in ("outcome", *CELL_DATASETS):
                        s = src[name]
                        d = dst.create_dataset(
                            name, shape=s.shape, dtype=s.dtype, fillvalue=s.fillvalue, chunks=s.chunks
                        )
                        for ak, av in s.attrs.items():
                            d.attrs[ak] = av
                    dst.create_dataset("chunk_done", shape=(ident.n_chunks,), dtype=bool, fillvalue=False)
                    first = False
                nk = src["knee_deg"].shape[0]
                n_cells = nk * src["hip_deg"].shape[0]
                C = meta["chunk_cells"]
                flat = {name: src[name] for name in ("outcome", *CELL_DATASETS)}
                for c in np.nonzero(src["chunk_done"][()])[0]:
                    start, stop = int(c) * C, min((int(c) + 1) * C, n_cells)
                    for name, ds in flat.items():
                        vals = _read_flat(ds, start, stop, nk)
                        _write_flat(dst[name], start, vals, nk)
                    dst["chunk_done"][int(c)] = True
        fr = _write_fractions(dst)
        dst.attrs["complete"] = True
    return ViabilityRun(out=outp, fractions=fr, chunks_run=0, chunks_total=ident.n_chunks, shard=(1, 1))


def _read_flat(ds: Any, start: int, stop: int, nk: int) -> Array:
    parts = []
    c = start
    while c < stop:
        i, j = divmod(c, nk)
        m = min(nk - j, stop - c)
        parts.append(ds[i, j : j + m])
        c += m
    return np.concatenate(parts)


@dataclass
class ViabilityMap:
    """A viability artefact in memory."""

    knee_deg: Array
    hip_deg: Array
    outcome: Array
    maps: dict[str, Array]
    fractions: dict[str, float]
    attrs: dict[str, Any]


def read_map(path: str | Path) -> ViabilityMap:
    from orthosis_cli import artefacts

    with artefacts.open_h5(path, VIABILITY_KIND) as fh:
        try:
            fr = {k: float(v) for k, v in fh["fractions"].attrs.items() if k in OUTCOME_NAMES}
            return ViabilityMap(
                knee_deg=fh["knee_deg"][()],
                hip_deg=fh["hip_deg"][()],
                outcome=fh["outcome"][()],
                maps={k: fh[k][()] for k in CELL_DATASETS},
                fractions=fr,
                attrs={k: (v.item() if hasattr(v, "item") else v) for k, v in fh.attrs.items()},
            )
        except KeyError as exc:
            raise ArtefactError(f"{path}: viability artefact lacks {exc}") from None


def _register() -> None:
    from orthosis_cli.api import register

    register(VIABILITY_KIND)(read_map)


_register()
