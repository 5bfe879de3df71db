"""``orthosis savable``: which crouched starts some torque history within the actuator limits can stand up."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

from orthosis_cli import artefacts, plots, shards
from orthosis_cli.config import dump_yaml, load
from orthosis_cli.control.controllers import make_controller, read_spec
from orthosis_cli.jobs import JobResult, Notify, quiet
from orthosis_cli.jobs.viability import fraction_lines
from orthosis_cli.model.io import load_model
from orthosis_cli.parallel import make_executor
from orthosis_cli.savable import store
from orthosis_cli.savable.config import SavableConfig


def run(
    model: Path,
    out: Path,
    config: Path | None = None,
    sets: Sequence[str] = (),
    model_sets: Sequence[str] = (),
    *,
    workers: int | None = None,
    dask: str | None = None,
    shard: str | None = None,
    plot: Path | None = None,
    resume: bool = False,
    overwrite: bool = False,
    notify: Notify = quiet,
    progress: Callable[[int, int], None] | None = None,
    confirm_with: Sequence[Path] = (),
) -> JobResult:
    """Solve the savable problem of every balanced start of the grid, replay each optimum, write the map.

    Parameters
    ----------
    model : Path
        The model artefact.
    out : Path
        The map to write.
    config : Path, optional
        The savable config (grid, horizon, plant, thresholds, transcription, solver, replay).
    sets, model_sets : sequence of str
        ``--set`` overrides of the config and ``--model-set`` overrides of the model.
    workers, dask : optional
        Local worker processes, or a Dask scheduler's address.
    shard : str, optional
        ``K/N``: compute only that slice of the chunks (combine the slices with ``orthosis merge``).
    plot : Path, optional
        Also draw the map.
    resume : bool
        Continue from ``OUT.partial.h5`` (the chunks an interrupted run finished are kept).
    overwrite : bool
        Replace existing outputs.
    notify : callable
        Progress lines (stderr).
    progress : callable, optional
        ``progress(done, total)`` over chunks.
    confirm_with : sequence of Path
        Controller files whose runs are further starts for the infeasible cells (each cell tries the one
        that stays viable longest there).
    """
    cfg = load(SavableConfig, config, sets)
    sh = shards.parse_shard(shard)
    m = load_model(model, model_sets)
    controllers = {str(p): make_controller(read_spec(p), m) for p in confirm_with}
    if confirm_with and sh != (1, 1):
        notify("savable: note: --confirm-with: a shard is not confirmed (a cell's neighbours may be another's)")
    prov = artefacts.Provenance.for_inputs(
        artefacts.SAVABLE_KIND, [model, config, *confirm_with], dump_yaml(cfg), model_overrides=list(model_sets)
    )
    artefacts.check_outputs(overwrite, out, plot)  # before connecting to workers or a cluster
    store.grid_starts(m, cfg)  # a grid without a balanced start is refused before any work
    if plot is not None:
        plots.require()
    part = shards.partial_path(out)
    resuming = resume and part.exists()
    if resume and not resuming:
        notify(f"savable: note: --resume: no {part} to continue; starting a fresh run")
    first: list[int] = []

    def on_progress(done: int, total: int) -> None:
        if not first:  # the store reports the chunks kept from before first
            first.append(done)
            if resuming:
                notify(f"savable: --resume: {done} of {total} chunks were already done in {part}")
        if progress is not None:
            progress(done, total)

    with make_executor(workers, dask) as ex:
        notify(f"savable: {cfg.grid.knee_points} x {cfg.grid.hip_points} cells on {ex.description}")
        res = store.run(
            m,
            cfg,
            out,
            prov,
            executor=ex,
            shard=sh,
            resume=resume,
            overwrite=overwrite,
            progress=on_progress,
            controllers=controllers,
            notify=notify,
        )
    notes = []
    if plot is not None:
        if sh == (1, 1):
            from orthosis_cli.plots.savable import savable_figure

            savable_figure(store.read_savable(out), plot)
        else:
            notes.append("note: --plot skipped for a shard; use `orthosis merge ... --plot`")
    spc = res.seconds_per_cell
    summary = {
        "out": str(out),
        "shard": f"{sh[0]}/{sh[1]}",
        "fractions": res.fractions,
        "chunks": {"total": res.chunks_total, "computed": res.chunks_run, "resumed": res.chunks_total - res.chunks_run},
        "solver_seconds_per_cell": None if math.isnan(spc) else spc,
        "confirmation": res.confirmation,
    }
    lines = [*fraction_lines(res.fractions)]
    if res.confirmation is not None:
        c = res.confirmation
        lines.append(
            f"confirmation: {c['cells']} infeasible cells solved again from {c['starts']} other starts: "
            f"{c['savable_from_neighbour']} savable from a neighbour's optimum, {c['savable_from_controller']} from a "
            f"controller's run, {c['unverified']} unverified, {c['confirmed_infeasible']} confirmed infeasible; "
            f"{c['no_other_start']} with no other start"
        )
    if not math.isnan(spc):
        lines.append(f"IPOPT {spc:.2f} s a cell (every start tried)")
    lines.append(f"wrote {out}")
    return JobResult(summary=summary, lines=lines, notes=notes)


def merge(shard_files: Sequence[Path], out: Path, plot: Path | None = None, overwrite: bool = False) -> JobResult:
    """Merge the shards of one savable map.

    Parameters
    ----------
    shard_files : sequence of Path
        Shard files written by ``savable --shard K/N``.
    out : Path
        The merged map.
    plot : Path, optional
        Also draw the merged map.
    overwrite : bool
        Replace existing outputs.
    """
    prov = artefacts.Provenance.for_inputs(artefacts.SAVABLE_KIND, list(shard_files))
    res = store.merge(shard_files, out, prov, overwrite)
    if plot is not None:
        from orthosis_cli.plots.savable import savable_figure

        savable_figure(store.read_savable(out), plot)
    return JobResult(
        summary={"out": str(out), "fractions": res.fractions}, lines=[*fraction_lines(res.fractions), f"wrote {out}"]
    )
