"""``orthosis viability``: the region of viability over balanced initial conditions (Sect. 4.2)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

from orthosis_cli import artefacts, plots
from orthosis_cli.config import dump_yaml, load
from orthosis_cli.control.controllers import make_controller, model_mismatch, read_spec, spec_to_mapping
from orthosis_cli.errors import ModelError
from orthosis_cli.jobs import JobResult, Notify, naming, quiet
from orthosis_cli.model import Model
from orthosis_cli.model.io import load_model
from orthosis_cli.parallel import make_executor
from orthosis_cli.plots.sim import viability_figure
from orthosis_cli.sim import viability as vb
from orthosis_cli.sim import viability_store as vs


def fraction_lines(fractions: dict[str, float]) -> list[str]:
    """``   viable   17.0 %`` for each outcome.

    Parameters
    ----------
    fractions : dict
        Share of the cells by outcome name.
    """
    return [f"{k:>20} {100 * v:6.1f} %" for k, v in fractions.items()]


def run(
    model: Path,
    controller: Path,
    out: Path,
    config: Path | None = None,
    sets: Sequence[str] = (),
    model_sets: Sequence[str] = (),
    *,
    workers: int | None = None,
    dask: str | None = None,
    shard: str | None = None,
    resume: bool = False,
    plot: Path | None = None,
    overwrite: bool = False,
    notify: Notify = quiet,
    progress: Callable[[int, int], None] | None = None,
) -> JobResult:
    """Simulate every balanced initial condition of a knee x hip grid and classify it (Figs. 11-12).

    Parameters
    ----------
    model, controller : Path
        The model and controller artefacts.
    out : Path
        The map to write (through ``OUT.partial.h5``).
    config : Path, optional
        The viability config.
    sets, model_sets : sequence of str
        ``--set`` overrides of the config and ``--model-set`` overrides of the model.
    workers, dask : optional
        Local worker processes, or a Dask scheduler's address.
    shard : str, optional
        ``K/N``: compute only that slice of the chunks.
    resume : bool
        Continue from ``OUT.partial.h5``.
    plot : Path, optional
        Also draw Fig. 11/12.
    overwrite : bool
        Replace existing outputs.
    notify : callable
        Progress lines (stderr).
    progress : callable, optional
        ``progress(done, total)`` over chunks.
    """
    cfg = load(vb.ViabilityConfig, config, sets)
    sh = vs.parse_shard(shard)
    mass = cfg.judging.zmp_supported_mass_kg
    m = load_model(model, model_sets)
    if mass is not None:  # hypothesis (c) of the ZMP claim: the mass the feet carry, as the model's own assumption
        # set here, not as a --model-set: an error of the model would name a --model-set nobody gave
        with naming(f"{config if config is not None else '--set'}: judging.zmp_supported_mass_kg", ModelError):
            m = Model(replace(m.params, assumptions=replace(m.params.assumptions, supported_mass_kg=mass)))
            m.check_plant()
    spec = read_spec(controller)
    ctl = make_controller(spec, m)
    spec_yaml = dump_yaml(spec_to_mapping(spec))
    prov = artefacts.Provenance.for_inputs(
        artefacts.VIABILITY_KIND,
        [model, controller, config],
        dump_yaml(cfg),
        model_overrides=list(model_sets),
        controller_spec=spec_to_mapping(spec),
    )
    artefacts.check_outputs(overwrite, out, plot)  # before connecting to workers or a cluster
    resuming = resume and vs.partial_path(out).exists()
    if resume and not resuming:
        notify(f"note: --resume: no {vs.partial_path(out)} to continue; starting a fresh run")
    if plot is not None:
        plots.require()
    first: list[int] = []

    def on_progress(done: int, total: int) -> None:
        if not first:  # the store reports the chunks kept from before first
            first.append(done)
            if resuming:
                notify(
                    f"--resume: {done} of {total} chunks were already done in {vs.partial_path(out)}; "
                    f"computing the other {total - done}"
                )
        if progress is not None:
            progress(done, total)

    with make_executor(workers, dask, threads=True) as ex:
        res = vs.run(
            m,
            ctl,
            cfg,
            out,
            prov,
            controller_yaml=spec_yaml,
            executor=ex,
            shard=sh,
            resume=resume,
            overwrite=overwrite,
            progress=on_progress,
        )
    notes = [w] if (w := model_mismatch(controller, m)) else []
    whole = vs.read_map(out) if sh == (1, 1) else None
    if plot is not None:
        if whole is not None:
            viability_figure(whole, plot, title=ctl.name + (f", {m.name}" if m.name else ""))
        else:
            notes.append("note: --plot skipped for a shard; use `orthosis merge ... --plot`")
    summary = {"out": str(out), "shard": f"{sh[0]}/{sh[1]}", "fractions": res.fractions}
    summary["chunks"] = {
        "total": res.chunks_total,
        "computed": res.chunks_run,
        "resumed": res.chunks_total - res.chunks_run,
    }
    lines = fraction_lines(res.fractions)
    if whole is not None:
        summary["speed"] = speed = vs.speed_summary(whole)
        lines.append(
            f"{'viable cells peak':>20} {speed['viable_peak_deg_s']:6.0f} deg/s; {speed['viable_over_limit']} of them "
            f"above the actuators' {speed['limit_deg_s']:.0f} deg/s (knee, hip)"
        )
    return JobResult(summary=summary, lines=[*lines, f"wrote {out}"], notes=notes)
