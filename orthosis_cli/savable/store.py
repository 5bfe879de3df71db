"""The savable map as a file: every chunk of a run (or of its shard) written at once, and merge.

A run computes its chunks on any executor of :mod:`orthosis_cli.parallel` and writes the artefact
atomically when all are done (a cell costs seconds, so a map is minutes, and an interrupted run
leaves nothing behind).  Layout as a viability map: ``outcome[i, j]`` is the cell at
``hip_deg[i]``, ``knee_deg[j]``, and the flat cell ``c`` is ``(i, j) = divmod(c, knee_points)``.
A shard ``K/N`` computes the chunks with ``chunk % N == K - 1`` and marks the rest not done (-1);
:func:`merge` combines the shards into the map of one run.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli import artefacts
from orthosis_cli.artefacts import SAVABLE_KIND
from orthosis_cli.config import dump_yaml
from orthosis_cli.errors import ArtefactError, ConfigError
from orthosis_cli.model import Model
from orthosis_cli.parallel import SerialExecutor
from orthosis_cli.savable.cells import CELL_DATASETS, NO_IC, NOT_DONE, OUTCOME_NAMES, SAVABLE, ChunkTask, run_chunk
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
    "open_loop_divergence_s": "s (inf: never)",
}
#: the outcomes that count as neither savable nor not savable
UNDECIDED_NAMES = ("undecided", "unverified")


def _sha(text: str | bytes) -> str:
    return hashlib.sha256(text.encode() if isinstance(text, str) else text).hexdigest()


def identity(model: Model, cfg: SavableConfig) -> dict[str, Any]:
    """What must match for shards to belong to one map: SHA-256 of the grid, config and model.

    Parameters
    ----------
    model : Model
        The model.
    cfg : SavableConfig
        The config; its grid and ``chunk_cells`` fix the chunks.
    """
    knee, hip = cfg.grid.axes()
    return {
        "grid_sha256": _sha(knee.tobytes() + hip.tobytes()),
        "config_sha256": _sha(dump_yaml(cfg)),
        "model_sha256": model.digest(),
        "n_chunks": -(-(knee.size * hip.size) // cfg.chunk_cells),
    }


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


def run(
    model: Model,
    cfg: SavableConfig,
    out: str | Path,
    prov: artefacts.Provenance,
    *,
    executor: Any = None,
    shard: tuple[int, int] = (1, 1),
    overwrite: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> SavableRun:
    """Solve every balanced start of the grid (or of one shard) and write the map.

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
    overwrite : bool
        Replace an existing ``out``.
    progress : callable, optional
        ``progress(done, total)`` after each chunk.
    """
    from orthosis_cli.sim.viability_store import shard_chunks

    knee, hip = cfg.grid.axes()
    nk = knee.size
    X0 = grid_starts(model, cfg)
    ident = identity(model, cfg)
    C = cfg.chunk_cells
    chunks = shard_chunks(ident["n_chunks"], shard)
    tasks = [ChunkTask(c, X0[c * C : (c + 1) * C], model, cfg) for c in chunks]
    n = X0.shape[0]
    npts = cfg.collocation.intervals + 1
    flat: dict[str, Array] = {k: np.full(n, np.nan) for k in CELL_DATASETS}
    flat["outcome"] = np.full(n, NOT_DONE, dtype=np.int8)
    flat["solver_status"] = np.full(n, -1, dtype=np.int8)
    flat["x"] = np.full((n, npts, 6), np.nan)
    flat["u"] = np.full((n, npts, 2), np.nan)
    ex = executor if executor is not None else SerialExecutor()
    seconds = 0.0
    solved = 0
    for done, (_, (c, res)) in enumerate(ex.imap_unordered(run_chunk, tasks), start=1):
        sl = slice(c * C, c * C + res["outcome"].size)
        for k, v in res.items():
            flat[k][sl] = v
        seconds += float(np.nansum(res["solve_seconds"]))
        solved += int(np.count_nonzero(res["outcome"] != NO_IC))
        if progress is not None:
            progress(done, len(tasks))
    outcome = flat["outcome"].reshape(hip.size, nk)
    fr = fractions(outcome)
    outp = Path(out)
    with artefacts.write_h5(outp, prov, overwrite) as fh:
        for key, val in ident.items():
            fh.attrs[key] = val
        fh.attrs["chunk_cells"] = C
        fh.attrs["shard"] = f"{shard[0]}/{shard[1]}"
        fh.attrs["chunks_done"] = json.dumps(sorted(chunks))
        _write_maps(fh, knee, hip, flat, np.asarray(cfg.mesh))
        grp = fh.create_group("fractions")
        for k, v in fr.items():
            grp.attrs[k] = v
        grp.attrs["n_cells"] = outcome.size
    return SavableRun(
        out=outp,
        fractions=fr,
        chunks_run=len(tasks),
        chunks_total=ident["n_chunks"],
        shard=shard,
        seconds_per_cell=seconds / solved if solved else float("nan"),
    )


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
        d = fh.create_dataset(name, data=flat[name].reshape(shape))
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
                maps={k: fh[k][()] for k in CELL_DATASETS},
                fractions={k: float(v) for k, v in fh["fractions"].attrs.items() if k in OUTCOME_NAMES},
                t=fh["trajectories/t"][()],
                x=fh["trajectories/x"][()],
                u=fh["trajectories/u"][()],
                attrs={k: (v.item() if hasattr(v, "item") else v) for k, v in fh.attrs.items()},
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
    shards: Sequence[str | Path], out: str | Path, prov: artefacts.Provenance, overwrite: bool = False
) -> SavableRun:
    """Combine the shard files of one savable map into the map of one run.

    Parameters
    ----------
    shards : sequence of str or Path
        The shard files, as ``savable --shard K/N`` wrote them.
    out : str or Path
        The merged artefact.
    prov : Provenance
        Kind and provenance of the merged file; its ``config_yaml`` is replaced by the shards'.
    overwrite : bool
        Replace an existing ``out``.
    """
    if not shards:
        raise ConfigError("merge: no shard files given")
    paths = [Path(s) for s in shards]
    maps = [read_savable(p) for p in paths]
    keys = ("grid_sha256", "config_sha256", "model_sha256", "n_chunks", "chunk_cells")
    first = maps[0]
    owner: dict[int, Path] = {}
    for p, m in zip(paths, maps, strict=True):
        for k in keys:
            if m.attrs.get(k) != first.attrs.get(k):
                raise ConfigError(f"{p}: shard of a different map (its {k.split('_')[0]} differs from {paths[0]})")
        for c in json.loads(str(m.attrs["chunks_done"])):
            if c in owner:
                raise ConfigError(f"{p}: overlaps {owner[c]} (chunk {c} given twice)")
            owner[c] = p
    n_chunks = int(first.attrs["n_chunks"])
    missing = sorted(set(range(n_chunks)) - set(owner))
    if missing:
        raise ConfigError(
            f"merge: chunks missing from the shards given: {missing[:8]}{' ...' if len(missing) > 8 else ''}"
        )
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
