r"""The viability map as a file: chunks streamed to ``OUT.partial.h5``, resume, shards and merge.

Chunks of :func:`orthosis_cli.sim.viability.run_chunk` run on any executor of
:mod:`orthosis_cli.parallel` and stream into ``OUT.partial.h5`` as they finish;
the file is renamed to ``OUT`` when every chunk of the run (or of its shard) is
done.  A shard ``K/N`` computes the chunks with ``chunk % N == K - 1``;
:func:`merge` combines shards into the same map as one run.  Everything that
must match for chunks to belong to one map is its :func:`run_identity`; the shards,
the partial file and the merge's cover check are :mod:`orthosis_cli.shards`'.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli import artefacts, shards
from orthosis_cli.artefacts import VIABILITY_KIND
from orthosis_cli.config import dump_yaml
from orthosis_cli.control.controllers import Controller
from orthosis_cli.errors import ArtefactError, ConfigError
from orthosis_cli.model import Model
from orthosis_cli.model.actuators import SPEED_LIMIT_DEG_PER_S
from orthosis_cli.model.plant import Plant
from orthosis_cli.sim import kernel
from orthosis_cli.sim.viability import (
    CELL_DATASETS,
    NOT_DONE,
    OUTCOME_NAMES,
    VIABLE,
    ChunkTask,
    ViabilityConfig,
    engine_settings,
    initial_states,
    run_chunk,
)

Array = NDArray[Any]


# -- identity of a run ----------------------------------------------------------------------------

#: the digests of a viability run's identity, in the order a mismatch is reported
IDENTITY_NAMES = ("grid_sha256", "config_sha256", "model_sha256", "controller_sha256")
#: re-exported from :mod:`orthosis_cli.shards`, where every campaign's shards are defined
parse_shard = shards.parse_shard
shard_chunks = shards.shard_chunks
partial_path = shards.partial_path


def run_identity(model: Model, controller_yaml: str, cfg: ViabilityConfig) -> shards.Identity:
    """The identity of a run: SHA-256 of the grid axes, the config, the model and the controller.

    Parameters
    ----------
    model : Model
        The plant model (its own digest).
    controller_yaml : str
        The controller spec as YAML text, hashed as given.
    cfg : ViabilityConfig
        The map's config; its grid also fixes the number of chunks.
    """
    knee, hip = cfg.grid.axes()
    return shards.Identity.of(
        shards.n_chunks(knee.size * hip.size, cfg.chunk_cells),
        grid_sha256=shards.sha256(knee.tobytes() + hip.tobytes()),
        config_sha256=shards.sha256(dump_yaml(cfg)),
        model_sha256=model.digest(),
        controller_sha256=shards.sha256(controller_yaml),
    )


def _identity_in(attrs: Any, path: Path) -> shards.Identity:
    return shards.Identity.from_attrs(attrs, path, IDENTITY_NAMES, "viability")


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


def _create(path: Path, prov: Any, ident: shards.Identity, cfg: ViabilityConfig, shard: tuple[int, int]) -> None:
    knee, hip = cfg.grid.axes()

    def datasets(fh: Any) -> None:
        fh.attrs["chunk_cells"] = cfg.chunk_cells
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

    shards.create_partial(path, prov, ident, shard, datasets)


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

    Parameters
    ----------
    model : Model
        The plant model (and the controller's).
    controller : Controller
        The controller.
    cfg : ViabilityConfig
        Grid, horizon, plant options, thresholds, engine options and chunk size.
    out : str or Path
        The viability artefact; its folder must exist.
    prov : Provenance
        Kind and provenance, written as root attributes of a new partial file.
    controller_yaml : str
        The controller spec as YAML text, part of the :func:`run_identity` a resume must match.
    executor : Executor, optional
        Runs the chunks (:mod:`orthosis_cli.parallel`); None runs them in this process.
    shard : (int, int)
        ``(K, N)`` from :func:`parse_shard`; (1, 1) computes the whole map.
    resume : bool
        Continue an existing ``OUT.partial.h5`` of the same run and shard.
    overwrite : bool
        Replace an existing ``out``, and discard an existing partial file unless resuming.
    progress : callable, optional
        ``progress(done, total)`` over this shard's chunks, those kept from before included.
    stop_after : int, optional
        Interrupt after this many chunks finished in this call.
    """

    out = Path(out)
    part = partial_path(out)
    artefacts.check_output(out, overwrite)  # exists, folder, writable: before any chunk runs
    ident = run_identity(model, controller_yaml, cfg)
    # an empty shard would write a map of nothing and report 0% of every outcome
    mine = shards.mine(ident.n_chunks, shard, "map", f" (chunk_cells {cfg.chunk_cells})")
    knee_ax, hip_ax = cfg.grid.axes()
    nk = knee_ax.size
    n_cells = nk * hip_ax.size
    C = cfg.chunk_cells
    # one run at a time on a partial file: a second --resume (or a restart) is refused, not raced
    with artefacts.exclusive(part, "computing this map"):
        shards.prepare(
            part,
            ident,
            shard,
            IDENTITY_NAMES,
            "viability",
            resume=resume,
            overwrite=overwrite,
            create=lambda path: _create(path, prov, ident, cfg, shard),
            check=lambda fh, path, found: _check_shard_layout(fh, path, found, "partial file"),
        )
        p = kernel.pack_plant(Plant(model, cfg.plant))
        settings = engine_settings(cfg)

        def task(c: int) -> ChunkTask:
            idx = np.arange(c * C, min((c + 1) * C, n_cells))
            i, j = np.divmod(idx, nk)
            return ChunkTask.of(c, initial_states(model, knee_ax[j], hip_ax[i]), p, controller, settings, cfg)

        def write(fh: Any, c: int, cells: dict[str, Array]) -> None:
            for name in ("outcome", *CELL_DATASETS):
                _write_flat(fh[name], c * C, cells[name], nk)

        def finish(fh: Any) -> dict[str, float]:
            fr = _write_fractions(fh)
            fh.attrs["complete"] = True
            return fr

        fr, finished = shards.stream(
            part, mine, task, run_chunk, write, finish, executor=executor, progress=progress, stop_after=stop_after
        )
        artefacts.publish(part, out, overwrite)
    return ViabilityRun(out=out, fractions=fr, chunks_run=finished, chunks_total=len(mine), shard=shard)


def merge(shard_files: Sequence[str | Path], out: str | Path, prov: Any, overwrite: bool = False) -> ViabilityRun:
    """Combine shard files of one map into one artefact, identical to an unsharded run.

    Every shard must be complete, of the same :func:`run_identity` and split, and together they must
    cover every chunk exactly once.

    Parameters
    ----------
    shard_files : sequence of str or Path
        The shard files, as ``viability --shard K/N`` wrote them.
    out : str or Path
        The merged artefact.
    prov : Provenance
        Kind and provenance of the merged file; its ``config_yaml`` is replaced by the shards' config.
    overwrite : bool
        Replace an existing ``out``.
    """

    if not shard_files:
        raise ConfigError("merge: no shard files given")
    paths = [Path(s) for s in shard_files]
    ident: shards.Identity | None = None
    meta: dict[str, Any] = {}
    config_text = ""
    parts: list[_ShardCells] = []
    cover: shards.Cover | None = None
    for sp in paths:
        with artefacts.open_h5(sp, VIABILITY_KIND) as fh:
            if not bool(fh.attrs.get("complete", False)):
                raise ArtefactError(f"{sp}: shard is not complete (finish it with --resume first)")
            found = _identity_in(fh.attrs, sp)
            if ident is None:
                ident = found
                cover = shards.Cover(ident.n_chunks)
                config_text = str(fh.attrs.get("config", ""))
                try:
                    config_text.encode("utf-8")
                except UnicodeEncodeError:
                    raise ArtefactError(
                        f"{sp}: damaged viability shard (its config attribute is not UTF-8 text)"
                    ) from None
                cells = fh.attrs.get("chunk_cells")
                if not artefacts.is_count(cells):
                    raise ArtefactError(f"{sp}: damaged viability shard (chunk_cells {cells!r:.40} is not a count)")
                meta = {"chunk_cells": int(cells)}
            else:
                shards.check_same(ident, found, sp, paths[0], "map")
            try:
                sh = parse_shard(str(fh.attrs.get("shard")))
            except ConfigError:
                raise ArtefactError(
                    f"{sp}: damaged viability shard (its shard attribute {fh.attrs.get('shard')!r:.40} is not K/N)"
                ) from None
            _check_shard_layout(fh, sp, found)
            assert cover is not None
            cover.add(sp, np.nonzero(fh["chunk_done"][()])[0], sh)
            # each shard is read whole, once, before anything is written: a failing write (a full disk) is then
            # reported against the output and never as damage to a shard open at the time
            parts.append(_read_shard_cells(fh, meta["chunk_cells"], layout=not parts))
    assert ident is not None and cover is not None
    cover.check()
    prov.config_yaml = config_text
    outp = Path(out)
    C = meta["chunk_cells"]
    with artefacts.write_h5(outp, prov, overwrite) as dst:
        for key, val in ident.attrs().items():
            dst.attrs[key] = val
        dst.attrs["chunk_cells"] = C
        dst.attrs["shard"] = "1/1"
        for i, part in enumerate(parts):
            if i == 0:
                for name, axis in part.axes.items():
                    dst[name] = axis
                for name, (shape, dtype, fill, chunks, attrs) in part.layout.items():
                    d = dst.create_dataset(name, shape=shape, dtype=dtype, fillvalue=fill, chunks=chunks)
                    for ak, av in attrs.items():
                        d.attrs[ak] = av
                dst.create_dataset("chunk_done", shape=(ident.n_chunks,), dtype=bool, fillvalue=False)
            for chunk, (start, values) in part.chunks.items():
                for name, vals in values.items():
                    _write_flat(dst[name], start, vals, part.nk)
                dst["chunk_done"][chunk] = True
        fr = _write_fractions(dst)
        dst.attrs["complete"] = True
    return ViabilityRun(out=outp, fractions=fr, chunks_run=0, chunks_total=ident.n_chunks, shard=(1, 1))


@dataclass
class _ShardCells:
    """One shard's finished chunks in memory: (first cell, values per dataset) per chunk, and the layout."""

    nk: int
    chunks: dict[int, tuple[int, dict[str, Array]]]
    axes: dict[str, Array]
    layout: dict[str, tuple[tuple[int, ...], Any, Any, Any, dict[str, Any]]]


def _read_shard_cells(src: Any, chunk_cells: int, layout: bool) -> _ShardCells:
    nk = src["knee_deg"].shape[0]
    n_cells = nk * src["hip_deg"].shape[0]
    names = ("outcome", *CELL_DATASETS)
    chunks: dict[int, tuple[int, dict[str, Array]]] = {}
    for c in np.nonzero(src["chunk_done"][()])[0]:
        start, stop = int(c) * chunk_cells, min((int(c) + 1) * chunk_cells, n_cells)
        chunks[int(c)] = (start, {name: _read_flat(src[name], start, stop, nk) for name in names})
    axes: dict[str, Array] = {}
    specs: dict[str, tuple[tuple[int, ...], Any, Any, Any, dict[str, Any]]] = {}
    if layout:
        axes = {name: src[name][()] for name in ("knee_deg", "hip_deg")}
        for name in names:
            s = src[name]
            specs[name] = (s.shape, s.dtype, s.fillvalue, s.chunks, dict(s.attrs.items()))
    return _ShardCells(nk, chunks, axes, specs)


def _check_shard_layout(fh: Any, path: Path, ident: shards.Identity, what: str = "viability shard") -> None:
    # the identity attributes can be intact while the datasets were damaged or edited: check the axes
    # against the identity's hash and every per-cell dataset's shape and type before any of them is used
    for name in ("knee_deg", "hip_deg", "chunk_done", "outcome", *CELL_DATASETS):
        if name not in fh or not hasattr(fh[name], "shape"):
            raise ArtefactError(f"{path}: damaged {what} (no /{name})")
    knee, hip = np.asarray(fh["knee_deg"][()], dtype=float), np.asarray(fh["hip_deg"][()], dtype=float)
    if knee.ndim != 1 or hip.ndim != 1 or shards.sha256(knee.tobytes() + hip.tobytes()) != ident.get("grid_sha256"):
        raise ArtefactError(f"{path}: damaged {what} (/knee_deg or /hip_deg differs from its grid_sha256)")
    shape = (hip.size, knee.size)
    for name in ("outcome", *CELL_DATASETS):
        if fh[name].shape != shape:
            raise ArtefactError(f"{path}: damaged {what} (/{name} has shape {fh[name].shape}, expected {shape})")
    if fh["chunk_done"].shape != (ident.n_chunks,):
        raise ArtefactError(f"{path}: damaged {what} (/chunk_done is not {ident.n_chunks} chunks long)")
    kinds = {"outcome": "i", "chunk_done": "b", **{name: "f" for name in CELL_DATASETS}}
    for name, kind in kinds.items():
        if fh[name].dtype.kind != kind:
            raise ArtefactError(f"{path}: damaged {what} (/{name} is of type {fh[name].dtype}, not as written)")
    codes = fh["outcome"][()]
    if not np.isin(codes, [NOT_DONE, *range(len(OUTCOME_NAMES))]).all():
        raise ArtefactError(f"{path}: damaged {what} (/outcome holds codes that are no outcome)")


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
    """Read an ``orthosis/viability`` artefact.

    Parameters
    ----------
    path : str or Path
        The HDF5 file that ``orthosis viability --out`` or ``orthosis merge`` wrote.
    """
    with artefacts.open_h5(path, VIABILITY_KIND) as fh:
        try:
            fr = {k: float(v) for k, v in fh["fractions"].attrs.items() if k in OUTCOME_NAMES}
            return ViabilityMap(
                knee_deg=fh["knee_deg"][()],
                hip_deg=fh["hip_deg"][()],
                outcome=fh["outcome"][()],
                # a map of an earlier version has no peak speeds: NaN, as for a cell that did not run
                maps={
                    k: fh[k][()] if k in fh or k != "peak_speed_deg_s" else np.full(fh["outcome"].shape, np.nan)
                    for k in CELL_DATASETS
                },
                fractions=fr,
                attrs={k: (v.item() if hasattr(v, "item") else v) for k, v in fh.attrs.items()},
            )
        except KeyError as exc:
            raise ArtefactError(f"{path}: viability artefact lacks {exc}") from None


def speed_summary(vmap: ViabilityMap) -> dict[str, float | int]:
    """The map's peak knee/hip speed and how many viable cells ran faster than the actuators' limit.

    The cells a map judges ``viable`` there would stop on a device that faults at its speed limit
    (the rig's SPEED fault); ``judging.speed_limit_deg_s`` makes them failures.

    Parameters
    ----------
    vmap : ViabilityMap
        A whole map.
    """
    speed = vmap.maps["peak_speed_deg_s"]
    viable = (vmap.outcome == VIABLE) & np.isfinite(speed)
    return {
        "viable_peak_deg_s": float(speed[viable].max()) if viable.any() else math.nan,
        "limit_deg_s": SPEED_LIMIT_DEG_PER_S,
        "viable_over_limit": int(np.count_nonzero(viable & (speed > SPEED_LIMIT_DEG_PER_S))),
    }
