r"""The viability map as a file: chunks streamed to ``OUT.partial.h5``, resume, shards and merge.

Chunks of :func:`orthosis_cli.sim.viability.run_chunk` run on any executor of
:mod:`orthosis_cli.parallel` and stream into ``OUT.partial.h5`` as they finish;
the file is renamed to ``OUT`` when every chunk of the run (or of its shard) is
done.  A shard ``K/N`` computes the chunks with ``chunk % N == K - 1``;
:func:`merge` combines shards into the same map as one run.  Everything that
must match for chunks to belong to one map is a :class:`RunIdentity`.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli import artefacts
from orthosis_cli.artefacts import VIABILITY_KIND
from orthosis_cli.config import dump_yaml
from orthosis_cli.control.controllers import Controller
from orthosis_cli.errors import ArtefactError, ConfigError, InterruptedRunError, OutputExistsError
from orthosis_cli.interrupts import deferred_interrupts
from orthosis_cli.model import Model
from orthosis_cli.model.plant import Plant
from orthosis_cli.parallel import SerialExecutor
from orthosis_cli.sim import kernel
from orthosis_cli.sim.viability import (
    CELL_DATASETS,
    NOT_DONE,
    OUTCOME_NAMES,
    ChunkTask,
    ViabilityConfig,
    engine_settings,
    initial_states,
    run_chunk,
)

Array = NDArray[Any]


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
        n = knee.size * hip.size
        return cls(
            grid_sha256=_sha(knee.tobytes() + hip.tobytes()),
            config_sha256=_sha(dump_yaml(cfg)),
            model_sha256=model.digest(),
            controller_sha256=_sha(controller_yaml),
            n_chunks=-(-n // cfg.chunk_cells),
        )

    def attrs(self) -> dict[str, Any]:
        """The identity as HDF5 root attributes."""
        return {
            "grid_sha256": self.grid_sha256,
            "config_sha256": self.config_sha256,
            "model_sha256": self.model_sha256,
            "controller_sha256": self.controller_sha256,
            "n_chunks": self.n_chunks,
        }

    @classmethod
    def from_attrs(cls, attrs: Any, path: Path) -> RunIdentity:
        """The identity recorded in a viability file; :class:`ArtefactError` if an attribute is missing.

        Parameters
        ----------
        attrs : h5py.AttributeManager or mapping
            The file's root attributes.
        path : Path
            The file, named in the error.
        """
        try:
            n_chunks = attrs["n_chunks"]
            if not artefacts.is_count(n_chunks):
                raise ArtefactError(f"{path}: damaged viability file (n_chunks {n_chunks!r:.40} is not a count)")
            return cls(
                grid_sha256=str(attrs["grid_sha256"]),
                config_sha256=str(attrs["config_sha256"]),
                model_sha256=str(attrs["model_sha256"]),
                controller_sha256=str(attrs["controller_sha256"]),
                n_chunks=int(n_chunks),
            )
        except KeyError as exc:
            raise ArtefactError(f"{path}: viability artefact lacks the {exc} attribute") from None

    def mismatch(self, other: RunIdentity) -> str | None:
        """What differs first (``grid``, ``config``, ``model``, ``controller`` or ``chunking``), None if nothing.

        Parameters
        ----------
        other : RunIdentity
            The identity to compare with.
        """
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
    """``K/N`` (1-based) -> (K, N); None -> (1, 1).

    Parameters
    ----------
    text : str, optional
        The ``--shard`` value, e.g. ``3/8``; None for an unsharded run.
    """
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
    """The chunk indices shard ``K/N`` computes: those with ``chunk % N == K - 1``, ascending.

    Parameters
    ----------
    n_chunks : int
        Number of chunks of the whole map.
    shard : (int, int)
        ``(K, N)``, 1-based, as :func:`parse_shard` returns.
    """
    k, n = shard
    return [c for c in range(n_chunks) if c % n == k - 1]


def partial_path(out: Path) -> Path:
    """Where a run streams its chunks before the rename: ``OUT.partial.h5`` next to ``out``.

    Parameters
    ----------
    out : Path
        The map's final path.
    """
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
    with h5py.File(tmp, "w", userblock_size=artefacts.USERBLOCK) as fh:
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
    artefacts.mark_open(tmp)  # appended to chunk by chunk: sealed when interrupted or finished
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
        The controller spec as YAML text, part of the :class:`RunIdentity` a resume must match.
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
    ident = RunIdentity.of(model, controller_yaml, cfg)
    if not shard_chunks(ident.n_chunks, shard):
        # an empty shard would write a map of nothing and report 0% of every outcome
        raise ConfigError(
            f"--shard {shard[0]}/{shard[1]}: this map has only {ident.n_chunks} chunks "
            f"(chunk_cells {cfg.chunk_cells}); no work for this shard"
        )
    # one run at a time on a partial file: a second --resume (or a restart) is refused, not raced
    with artefacts.exclusive(part, "computing this map"):
        return _run_locked(
            model,
            controller,
            controller_yaml,
            cfg,
            out,
            part,
            ident,
            prov,
            executor,
            shard,
            resume,
            overwrite,
            progress,
            stop_after,
        )


def _run_locked(
    model: Model,
    controller: Controller,
    controller_yaml: str,
    cfg: ViabilityConfig,
    out: Path,
    part: Path,
    ident: RunIdentity,
    prov: Any,
    executor: Any,
    shard: tuple[int, int],
    resume: bool,
    overwrite: bool,
    progress: Callable[[int, int], None] | None,
    stop_after: int | None,
) -> ViabilityRun:
    import h5py

    if part.exists() and not resume:
        if not overwrite:
            raise OutputExistsError(
                f"{part}: an interrupted run left this file; pass --resume to continue it or --overwrite to restart"
            )
        part.unlink()
    if resume and part.exists():
        with _open_partial(part) as fh:
            found = RunIdentity.from_attrs(fh.attrs, part)
            what = found.mismatch(ident)
            if what is not None:
                raise ConfigError(f"{part}: cannot resume, the {what} differs from this run's")
            if str(fh.attrs.get("shard")) != f"{shard[0]}/{shard[1]}":
                raise ConfigError(
                    f"{part}: cannot resume, it is shard {fh.attrs.get('shard')}, not {shard[0]}/{shard[1]}"
                )
            _check_shard_layout(fh, part, found, "partial file")
    else:
        _create(part, prov, ident, cfg, shard)

    knee_ax, hip_ax = cfg.grid.axes()
    nk = knee_ax.size
    n_cells = nk * hip_ax.size
    mine = shard_chunks(ident.n_chunks, shard)
    with h5py.File(part, "r") as fh:
        done = fh["chunk_done"][()]
    todo = [c for c in mine if not done[c]]
    p, ctl = kernel.pack(Plant(model, cfg.plant), controller)
    settings = engine_settings(cfg)
    C = cfg.chunk_cells

    def task(c: int) -> ChunkTask:
        idx = np.arange(c * C, min((c + 1) * C, n_cells))
        i, j = np.divmod(idx, nk)
        return ChunkTask(c, initial_states(model, knee_ax[j], hip_ax[i]), p, ctl, settings, cfg)

    tasks = [task(c) for c in todo]
    ex = executor if executor is not None else SerialExecutor()
    n_done_before = len(mine) - len(todo)
    finished = 0
    interrupted: InterruptedRunError | None = None
    if progress is not None:
        progress(n_done_before, len(mine))
    artefacts.mark_open(part)  # from here on the file changes: a kill leaves it open (unverified), never sealed stale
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
            interrupted = err
        else:
            fr = _write_fractions(fh)
            fh.attrs["complete"] = True
    artefacts.seal(part)  # closed: its chunks so far are whole, and a resume can check them
    if interrupted is not None:
        raise interrupted from None
    artefacts.publish(part, out, overwrite)
    return ViabilityRun(out=out, fractions=fr, chunks_run=finished, chunks_total=len(mine), shard=shard)


@contextlib.contextmanager
def _open_partial(part: Path) -> Iterator[Any]:
    import h5py

    artefacts.seal_state(part)  # an interrupted run sealed it; a killed one left it open
    try:
        fh = h5py.File(part, "r")
    except OSError:  # a run killed inside a write: its chunks cannot be trusted
        raise ArtefactError(
            f"{part}: damaged partial file (a run was killed while writing?); pass --overwrite to restart"
        ) from None
    try:
        yield fh
    finally:
        fh.close()


def merge(shards: Sequence[str | Path], out: str | Path, prov: Any, overwrite: bool = False) -> ViabilityRun:
    """Combine shard files of one map into one artefact, identical to an unsharded run.

    Every shard must be complete, of the same :class:`RunIdentity` and split, and together they must
    cover every chunk exactly once.

    Parameters
    ----------
    shards : sequence of str or Path
        The shard files, as ``viability --shard K/N`` wrote them.
    out : str or Path
        The merged artefact.
    prov : Provenance
        Kind and provenance of the merged file; its ``config_yaml`` is replaced by the shards' config.
    overwrite : bool
        Replace an existing ``out``.
    """

    if not shards:
        raise ConfigError("merge: no shard files given")
    paths = [Path(s) for s in shards]
    ident: RunIdentity | None = None
    meta: dict[str, Any] = {}
    config_text = ""
    parts: list[_ShardCells] = []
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
                what = ident.mismatch(found)
                if what is not None:
                    raise ConfigError(f"{sp}: shard of a different map (its {what} differs from {paths[0]})")
            try:
                k, n = parse_shard(str(fh.attrs.get("shard")))
            except ConfigError:
                raise ArtefactError(
                    f"{sp}: damaged viability shard (its shard attribute {fh.attrs.get('shard')!r:.40} is not K/N)"
                ) from None
            if n_shards is None:
                n_shards = n
            elif n != n_shards:
                raise ConfigError(f"{sp}: shard {k}/{n} does not belong to a split into {n_shards} shards")
            _check_shard_layout(fh, sp, found)
            done = fh["chunk_done"][()]
            for c in np.nonzero(done)[0]:
                if int(c) in owner:
                    raise ConfigError(f"{sp}: overlaps {owner[int(c)]} (chunk {int(c)} given twice)")
                owner[int(c)] = sp
            # each shard is read whole, once, before anything is written: a failing write (a full disk) is then
            # reported against the output and never as damage to a shard open at the time
            parts.append(_read_shard_cells(fh, meta["chunk_cells"], layout=not parts))
    assert ident is not None
    missing = sorted(set(range(ident.n_chunks)) - set(owner))
    if missing:
        miss_shards = sorted({c % (n_shards or 1) + 1 for c in missing})
        raise ConfigError(f"merge: shards missing: {', '.join(f'{k}/{n_shards}' for k in miss_shards)}")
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


def _check_shard_layout(fh: Any, path: Path, ident: RunIdentity, what: str = "viability shard") -> None:
    # the identity attributes can be intact while the datasets were damaged or edited: check the axes
    # against the identity's hash and every per-cell dataset's shape and type before any of them is used
    for name in ("knee_deg", "hip_deg", "chunk_done", "outcome", *CELL_DATASETS):
        if name not in fh or not hasattr(fh[name], "shape"):
            raise ArtefactError(f"{path}: damaged {what} (no /{name})")
    knee, hip = np.asarray(fh["knee_deg"][()], dtype=float), np.asarray(fh["hip_deg"][()], dtype=float)
    if knee.ndim != 1 or hip.ndim != 1 or _sha(knee.tobytes() + hip.tobytes()) != ident.grid_sha256:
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
                maps={k: fh[k][()] for k in CELL_DATASETS},
                fractions=fr,
                attrs={k: (v.item() if hasattr(v, "item") else v) for k, v in fh.attrs.items()},
            )
        except KeyError as exc:
            raise ArtefactError(f"{path}: viability artefact lacks {exc}") from None
