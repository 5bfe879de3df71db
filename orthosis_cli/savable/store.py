"""The savable map as a file: chunks streamed to ``OUT.partial.h5``, resume, shards and merge.

A run computes its chunks on any executor of :mod:`orthosis_cli.parallel`; each finished chunk is
kept in ``OUT.partial.h5`` (:mod:`orthosis_cli.shards`), so that an interrupted run continues with
``--resume``, and the artefact is written atomically when all are done.  Layout as a viability
map: ``outcome[i, j]`` is the cell at ``hip_deg[i]``, ``knee_deg[j]``, and the flat cell ``c`` is
``(i, j) = divmod(c, knee_points)``.
A shard ``K/N`` computes the chunks with ``chunk % N == K - 1`` and marks the rest not done (-1);
:func:`merge` combines the shards into the map of one run.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli import artefacts, shards
from orthosis_cli.artefacts import SAVABLE_KIND
from orthosis_cli.config import dump_yaml
from orthosis_cli.control.controllers import Controller
from orthosis_cli.errors import ArtefactError, ConfigError
from orthosis_cli.model import Model
from orthosis_cli.parallel import SerialExecutor, ordered
from orthosis_cli.savable import confirm
from orthosis_cli.savable.cells import (
    CELL_DATASETS,
    INFEASIBLE_CODE,
    NO_IC,
    NOT_DONE,
    OUTCOME_NAMES,
    SAVABLE,
    ChunkTask,
    run_chunk,
)
from orthosis_cli.savable.config import SavableConfig
from orthosis_cli.savable.transcription import STATUS_NAMES
from orthosis_cli.sim.viability import initial_states

Array = NDArray[Any]

#: units of the per-cell maps (``units`` attribute of each dataset)
UNITS = {
    "effort_nm2s": "N^2 m^2 s (integral of u_knee^2 + u_hip^2)",
    "peak_torque_nm": "N m",
    "iterations": "IPOPT iterations, every start tried",
    "solve_seconds": "s of IPOPT, every start tried",
    "replay_defect_deg": "deg",
    "replay_knee_deg": "deg (positive: extension)",
    "replay_zmp_min_m": "m from the ankle, anterior-positive",
    "replay_zmp_max_m": "m from the ankle, anterior-positive",
    "replay_speed_deg_s": "deg/s (the knee's and hip's largest)",
    "open_loop_divergence_s": "s (inf: never)",
}
#: the outcomes that count as neither savable nor not savable
UNDECIDED_NAMES = ("undecided", "unverified")


#: the digests of a savable run's identity, in the order a mismatch is reported
IDENTITY_NAMES = ("grid_sha256", "config_sha256", "model_sha256")
#: the per-cell datasets of the partial file, flat over the cells (c = i_hip * knee_points + j_knee)
FLAT_DATASETS = ("outcome", "solver_status", *CELL_DATASETS, "x", "u")


def identity(model: Model, cfg: SavableConfig) -> shards.Identity:
    """What must match for chunks and shards to belong to one map: SHA-256 of the grid, config and model.

    Parameters
    ----------
    model : Model
        The model.
    cfg : SavableConfig
        The config; its grid and ``chunk_cells`` fix the chunks.
    """
    knee, hip = cfg.grid.axes()
    return shards.Identity.of(
        shards.n_chunks(knee.size * hip.size, cfg.chunk_cells),
        grid_sha256=shards.sha256(knee.tobytes() + hip.tobytes()),
        config_sha256=shards.sha256(dump_yaml(cfg)),
        model_sha256=model.digest(),
    )


def fractions(outcome: Array) -> dict[str, float]:
    """Share of the computed cells by outcome name (a shard's cells of other shards are not counted).

    Parameters
    ----------
    outcome : ndarray
        Outcome codes, any shape; -1 marks a cell another shard computes.
    """
    n = max(int(np.count_nonzero(outcome != NOT_DONE)), 1)
    return {name: float(np.count_nonzero(outcome == code)) / n for code, name in enumerate(OUTCOME_NAMES) if name}


def grid_starts(model: Model, cfg: SavableConfig) -> Array:
    """Every cell's balanced start at rest, flat (c = i_hip * knee_points + j_knee), (n, 6).

    Raises :class:`ConfigError` when no cell of the grid has a balanced initial condition.

    Parameters
    ----------
    model : Model
        The model (Eq. 21's balance).
    cfg : SavableConfig
        The grid.
    """
    knee, hip = cfg.grid.axes()
    H, K = np.meshgrid(hip, knee, indexing="ij")
    X0 = initial_states(model, K.ravel(), H.ravel())
    if np.all(np.isnan(X0[:, 0])):
        g = cfg.grid
        raise ConfigError(
            f"grid: no cell has a balanced initial condition (knee {list(g.knee_deg)}, hip {list(g.hip_deg)} deg)"
        )
    return X0


@dataclass
class SavableRun:
    """Summary of a finished run (or shard)."""

    out: Path
    fractions: dict[str, float]
    chunks_run: int
    chunks_total: int
    shard: tuple[int, int]
    seconds_per_cell: float
    #: what confirming the infeasible cells found (:func:`orthosis_cli.savable.confirm.apply`); None: not confirmed
    confirmation: dict[str, int] | None = None


def run(
    model: Model,
    cfg: SavableConfig,
    out: str | Path,
    prov: artefacts.Provenance,
    *,
    executor: Any = None,
    shard: tuple[int, int] = (1, 1),
    resume: bool = False,
    overwrite: bool = False,
    progress: Callable[[int, int], None] | None = None,
    stop_after: int | None = None,
    controllers: dict[str, Controller] | None = None,
    notify: Callable[[str], None] | None = None,
) -> SavableRun:
    """Solve every balanced start of the grid (or of one shard) and write the map.

    The chunks stream into ``OUT.partial.h5`` (:mod:`orthosis_cli.shards`): an interrupted run keeps
    every finished chunk there, and ``resume`` continues it.  When every chunk is done, a whole map
    (not a shard: a cell's neighbours may be another's) has its infeasible cells confirmed
    (:mod:`orthosis_cli.savable.confirm`) unless ``confirm.neighbours`` is off and no controller is
    given; an interruption there keeps the chunks, and a resume confirms again.  Then the artefact
    is written and the partial file removed.

    Parameters
    ----------
    model : Model
        The plant model.
    cfg : SavableConfig
        Grid, horizon, plant, thresholds, transcription, solver and replay.
    out : str or Path
        The artefact to write.
    prov : Provenance
        Its kind and provenance.
    executor : Executor, optional
        Where the chunks run (in this process when omitted).
    shard : (int, int)
        ``(K, N)``: compute only the chunks with ``chunk % N == K - 1``.
    resume : bool
        Continue an existing ``OUT.partial.h5`` of the same run and shard.
    overwrite : bool
        Replace an existing ``out``, and discard an existing partial file unless resuming.
    progress : callable, optional
        ``progress(done, total)`` after each chunk, those kept from before included.
    stop_after : int, optional
        Interrupt (as Ctrl-C does) after this many chunks finished in this call.
    controllers : dict, optional
        Controllers by label whose runs are starts for confirming the infeasible cells.
    notify : callable, optional
        A line on the confirmation's progress.
    """
    outp = Path(out)
    artefacts.check_output(outp, overwrite)  # before any cell is solved
    part = shards.partial_path(outp)
    knee, hip = cfg.grid.axes()
    nk = knee.size
    X0 = grid_starts(model, cfg)
    ident = identity(model, cfg)
    C = cfg.chunk_cells
    chunks = shards.mine(ident.n_chunks, shard, "map", f" (chunk_cells {C})")
    n = X0.shape[0]
    npts = cfg.collocation.intervals + 1

    def write(fh: Any, c: int, res: dict[str, Array]) -> None:
        for k, v in res.items():
            fh[k][c * C : c * C + v.shape[0]] = v

    def finish(fh: Any) -> dict[str, Array]:
        return {k: fh[k][()] for k in FLAT_DATASETS}

    with artefacts.exclusive(part, "computing this map"):
        shards.prepare(
            part,
            ident,
            shard,
            IDENTITY_NAMES,
            "savable",
            resume=resume,
            overwrite=overwrite,
            create=lambda path: _create_partial(path, prov, ident, shard, n, npts),
            check=lambda fh, path, found: _check_partial(fh, path, n, npts),
        )
        flat, finished = shards.stream(
            part,
            chunks,
            lambda c: ChunkTask(c, X0[c * C : (c + 1) * C], model, cfg),
            run_chunk,
            write,
            finish,
            executor=executor,
            progress=progress,
            stop_after=stop_after,
        )
        confirmation = None
        if shard == (1, 1) and (cfg.confirm.neighbours or controllers):
            todo = confirm.tasks(model, cfg, X0, flat, (hip.size, nk), np.asarray(cfg.mesh), controllers or {})
            if notify is not None:
                n_inf = int(np.count_nonzero(flat["outcome"] == INFEASIBLE_CODE))
                notify(
                    f"savable: confirming {len(todo)} of {n_inf} infeasible cells from "
                    f"{sum(len(t.starts) for t in todo)} other starts"
                )
            ex = executor if executor is not None else SerialExecutor()
            done = [r for _, r in ordered(ex.imap_unordered(confirm.confirm_cell, todo), len(todo))]
            confirmation = confirm.apply(flat, list(zip(todo, done, strict=True)), np.asarray(cfg.mesh))
        outcome = flat["outcome"].reshape(hip.size, nk)
        fr = fractions(outcome)
        with artefacts.write_h5(outp, prov, overwrite) as fh:
            for key, val in ident.attrs().items():
                fh.attrs[key] = val
            fh.attrs["chunk_cells"] = C
            fh.attrs["shard"] = shards.label(shard)
            fh.attrs["chunks_done"] = json.dumps(sorted(chunks))
            _write_maps(fh, knee, hip, flat, np.asarray(cfg.mesh))
            fh.attrs["confirmed"] = confirmation is not None
            if confirmation is not None:
                cd = fh.create_dataset("confirmation", data=flat["confirmation"].reshape(hip.size, nk))
                cd.attrs["names"] = json.dumps(list(confirm.CONFIRMATION_NAMES))
                cd.attrs["meaning"] = "what solving each infeasible cell again from other starts found"
                fh.attrs["confirmation_counts"] = json.dumps(confirmation)
            grp = fh.create_group("fractions")
            for k, v in fr.items():
                grp.attrs[k] = v
            grp.attrs["n_cells"] = outcome.size
        part.unlink()
    computed = (flat["outcome"] != NOT_DONE) & (flat["outcome"] != NO_IC)
    solved = int(np.count_nonzero(computed))
    seconds = float(np.nansum(flat["solve_seconds"][computed]))
    return SavableRun(
        out=outp,
        fractions=fr,
        chunks_run=finished,
        chunks_total=len(chunks),
        shard=shard,
        seconds_per_cell=seconds / solved if solved else float("nan"),
        confirmation=confirmation,
    )


def _create_partial(
    path: Path, prov: artefacts.Provenance, ident: shards.Identity, shard: tuple[int, int], n: int, npts: int
) -> None:
    def datasets(fh: Any) -> None:
        fh.create_dataset("outcome", shape=(n,), dtype=np.int8, fillvalue=NOT_DONE)
        fh.create_dataset("solver_status", shape=(n,), dtype=np.int8, fillvalue=-1)
        for name in CELL_DATASETS:
            fh.create_dataset(name, shape=(n,), dtype=np.float64, fillvalue=np.nan)
        fh.create_dataset("x", shape=(n, npts, 6), dtype=np.float64, fillvalue=np.nan)
        fh.create_dataset("u", shape=(n, npts, 2), dtype=np.float64, fillvalue=np.nan)

    shards.create_partial(path, prov, ident, shard, datasets)


def _check_partial(fh: Any, path: Path, n: int, npts: int) -> None:
    shapes: dict[str, tuple[int, ...]] = {"outcome": (n,), "solver_status": (n,), **{k: (n,) for k in CELL_DATASETS}}
    shapes |= {"x": (n, npts, 6), "u": (n, npts, 2)}
    for name, shape in shapes.items():
        if name not in fh or getattr(fh[name], "shape", None) != shape:
            raise ArtefactError(f"{path}: damaged partial file (/{name} is not of shape {shape})")
    if not np.isin(fh["outcome"][()], [NOT_DONE, *range(len(OUTCOME_NAMES))]).all():
        raise ArtefactError(f"{path}: damaged partial file (/outcome holds codes that are no outcome)")


def _write_maps(fh: Any, knee: Array, hip: Array, flat: dict[str, Array], t: Array) -> None:
    shape = (hip.size, knee.size)
    fh["knee_deg"] = knee
    fh["knee_deg"].attrs["units"] = "deg from upright (flexion negative)"
    fh["hip_deg"] = hip
    fh["hip_deg"].attrs["units"] = "deg from upright (flexion positive)"
    o = fh.create_dataset("outcome", data=flat["outcome"].reshape(shape))
    o.attrs["names"] = json.dumps(list(OUTCOME_NAMES))
    o.attrs["layout"] = "outcome[i, j] is the cell at hip_deg[i], knee_deg[j]; -1: not computed (another shard)"
    s = fh.create_dataset("solver_status", data=flat["solver_status"].reshape(shape))
    s.attrs["names"] = json.dumps(list(STATUS_NAMES))
    s.attrs["meaning"] = "IPOPT's return status of the start kept (the confirmed one for a savable cell)"
    for name in CELL_DATASETS:
        values = artefacts.wall_clock(flat[name]) if name == "solve_seconds" else flat[name]
        d = fh.create_dataset(name, data=values.reshape(shape))
        d.attrs["units"] = UNITS[name]
    g = fh.create_group("trajectories")
    g["t"] = t
    g["t"].attrs["units"] = "s (the collocation's interval boundaries)"
    g.create_dataset("x", data=flat["x"].reshape(*shape, *flat["x"].shape[1:]), compression="gzip")
    g["x"].attrs["units"] = "rad, rad/s: [q1, q2, q3, qd1, qd2, qd3] of each savable cell (NaN otherwise)"
    g.create_dataset("u", data=flat["u"].reshape(*shape, *flat["u"].shape[1:]), compression="gzip")
    g["u"].attrs["units"] = "N m: [u_knee, u_hip], linear between the boundaries"


@dataclass
class SavableMap:
    """A savable artefact in memory."""

    knee_deg: Array
    hip_deg: Array
    outcome: Array
    solver_status: Array
    maps: dict[str, Array]
    fractions: dict[str, float]
    t: Array
    x: Array
    u: Array
    attrs: dict[str, Any]
    #: what confirming the infeasible cells found, per cell (:data:`~orthosis_cli.savable.confirm.CONFIRMATION_NAMES`);
    #: None: the map was not confirmed (a shard, a merge of shards, or a map of an earlier version)
    confirmation: Array | None = None

    @property
    def complete(self) -> bool:
        """Every cell computed (no shard left out)."""
        return bool(np.all(self.outcome != NOT_DONE))

    def savable(self) -> Array:
        """Boolean map of the savable cells."""
        return np.asarray(self.outcome == SAVABLE)


def read_savable(path: str | Path) -> SavableMap:
    """Read an ``orthosis/savable`` artefact.

    Parameters
    ----------
    path : str or Path
        The HDF5 file that ``orthosis savable --out`` or ``orthosis merge`` wrote.
    """
    with artefacts.open_h5(path, SAVABLE_KIND) as fh:
        try:
            m = SavableMap(
                knee_deg=fh["knee_deg"][()],
                hip_deg=fh["hip_deg"][()],
                outcome=fh["outcome"][()],
                solver_status=fh["solver_status"][()],
                # a map of an earlier version has no replay speeds: NaN
                maps={
                    k: fh[k][()] if k in fh or k != "replay_speed_deg_s" else np.full(fh["outcome"].shape, np.nan)
                    for k in CELL_DATASETS
                },
                fractions={k: float(v) for k, v in fh["fractions"].attrs.items() if k in OUTCOME_NAMES},
                t=fh["trajectories/t"][()],
                x=fh["trajectories/x"][()],
                u=fh["trajectories/u"][()],
                attrs={k: (v.item() if hasattr(v, "item") else v) for k, v in fh.attrs.items()},
                confirmation=fh["confirmation"][()] if "confirmation" in fh else None,
            )
        except KeyError as exc:
            raise ArtefactError(f"{path}: savable artefact lacks {exc}") from None
    _check_layout(m, Path(path))
    return m


def _check_layout(m: SavableMap, path: Path) -> None:
    # the attributes can be intact while the datasets were damaged or edited: check shapes, types and the
    # chunk bookkeeping before any cell is used
    def bad(what: str) -> ArtefactError:
        return ArtefactError(f"{path}: damaged savable artefact ({what})")

    if m.knee_deg.ndim != 1 or m.hip_deg.ndim != 1 or m.knee_deg.dtype.kind != "f" or m.hip_deg.dtype.kind != "f":
        raise bad("/knee_deg and /hip_deg must be lists of angles")
    shape = (m.hip_deg.size, m.knee_deg.size)
    for name, a, kind in (
        ("outcome", m.outcome, "i"),
        ("solver_status", m.solver_status, "i"),
        *((k, v, "f") for k, v in m.maps.items()),
    ):
        if a.shape != shape or a.dtype.kind != kind:
            raise bad(f"/{name} has shape {a.shape} of {a.dtype}, expected {shape}")
    if not np.isin(m.outcome, [NOT_DONE, *range(len(OUTCOME_NAMES))]).all():
        raise bad("/outcome holds codes that are no outcome")
    nt = m.t.shape[0] if m.t.ndim == 1 else -1
    for name, a in (("x", m.x), ("u", m.u)):
        if a.ndim != 4 or a.shape[:3] != (*shape, nt) or a.dtype.kind != "f":
            raise bad(f"/trajectories/{name} has shape {a.shape}, expected {shape} x {nt} boundaries")
    counts = {}
    for key in ("n_chunks", "chunk_cells"):
        v = m.attrs.get(key)
        if not artefacts.is_count(v):
            raise bad(f"its {key} attribute {v!r:.40} is not a count")
        counts[key] = int(v)
    try:
        done = json.loads(str(m.attrs.get("chunks_done")))
    except ValueError:
        done = None
    if not isinstance(done, list) or not all(isinstance(c, int) and 0 <= c < counts["n_chunks"] for c in done):
        raise bad(f"its chunks_done attribute is not a list of chunks of 0..{counts['n_chunks'] - 1}")


def merge(
    shard_files: Sequence[str | Path], out: str | Path, prov: artefacts.Provenance, overwrite: bool = False
) -> SavableRun:
    """Combine the shard files of one savable map into the map of one run.

    Parameters
    ----------
    shard_files : sequence of str or Path
        The shard files, as ``savable --shard K/N`` wrote them.
    out : str or Path
        The merged artefact.
    prov : Provenance
        Kind and provenance of the merged file; its ``config_yaml`` is replaced by the shards'.
    overwrite : bool
        Replace an existing ``out``.
    """
    if not shard_files:
        raise ConfigError("merge: no shard files given")
    paths = [Path(s) for s in shard_files]
    maps = [read_savable(p) for p in paths]
    first = maps[0]
    first_ident = shards.Identity.from_attrs(first.attrs, paths[0], IDENTITY_NAMES, "savable")
    cover = shards.Cover(first_ident.n_chunks)
    for p, m in zip(paths, maps, strict=True):
        shards.check_same(
            first_ident, shards.Identity.from_attrs(m.attrs, p, IDENTITY_NAMES, "savable"), p, paths[0], "map"
        )
        if m.attrs.get("chunk_cells") != first.attrs.get("chunk_cells"):
            raise ConfigError(f"{p}: shard of a different map (its chunking differs from {paths[0]})")
        try:
            sh = shards.parse_shard(str(m.attrs.get("shard")))
        except ConfigError:
            raise ArtefactError(f"{p}: damaged savable shard (its shard attribute is not K/N)") from None
        cover.add(p, json.loads(str(m.attrs["chunks_done"])), sh)
    cover.check()
    keys = (*IDENTITY_NAMES, "n_chunks", "chunk_cells")
    n_chunks = first_ident.n_chunks
    shape = first.outcome.shape
    flat: dict[str, Array] = {
        "outcome": first.outcome.ravel().copy(),
        "solver_status": first.solver_status.ravel().copy(),
        "x": first.x.reshape(-1, *first.x.shape[2:]).copy(),
        "u": first.u.reshape(-1, *first.u.shape[2:]).copy(),
        **{k: v.ravel().copy() for k, v in first.maps.items()},
    }
    for m in maps[1:]:
        sel = m.outcome.ravel() != NOT_DONE
        flat["outcome"][sel] = m.outcome.ravel()[sel]
        flat["solver_status"][sel] = m.solver_status.ravel()[sel]
        flat["x"][sel] = m.x.reshape(-1, *m.x.shape[2:])[sel]
        flat["u"][sel] = m.u.reshape(-1, *m.u.shape[2:])[sel]
        for k in CELL_DATASETS:
            flat[k][sel] = m.maps[k].ravel()[sel]
    prov.config_yaml = str(first.attrs.get("config", ""))
    outp = Path(out)
    outcome = flat["outcome"].reshape(shape)
    fr = fractions(outcome)
    with artefacts.write_h5(outp, prov, overwrite) as fh:
        for k in keys:
            fh.attrs[k] = first.attrs[k]
        fh.attrs["shard"] = "1/1"
        fh.attrs["chunks_done"] = json.dumps(list(range(n_chunks)))
        _write_maps(fh, first.knee_deg, first.hip_deg, flat, first.t)
        grp = fh.create_group("fractions")
        for k, v in fr.items():
            grp.attrs[k] = v
        grp.attrs["n_cells"] = outcome.size
    solved = np.count_nonzero((outcome != NO_IC) & (outcome != NOT_DONE))
    secs = float(np.nansum(flat["solve_seconds"]))
    return SavableRun(outp, fr, 0, n_chunks, (1, 1), secs / solved if solved else float("nan"))
