"""``orthosis synthesize``: controller gains by pole placement (Sect. 3.1, 4.1) or designed on the nonlinear plant.

``--objective pole-placement`` (the default) minimises Eq. 18-19 on the linearised loop from many
starts and screens them on the full plant; ``--objective viability`` (or ``objective: viability`` in
the config) designs the gains on the nonlinear, torque-limited plant with CMA-ES
(:mod:`orthosis_cli.design.search`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from orthosis_cli import artefacts
from orthosis_cli.config import load, read_yaml
from orthosis_cli.control.controllers import read_spec
from orthosis_cli.control.multistart import ProgressFn
from orthosis_cli.control.synthesis import resolve_outputs, write_result
from orthosis_cli.design.artefact import write_design
from orthosis_cli.design.screen import describe_counts
from orthosis_cli.design.search import DesignConfig, design
from orthosis_cli.design.synthesis import SynthesisConfig, synthesize
from orthosis_cli.errors import ConfigError, SynthesisError
from orthosis_cli.jobs import JobResult, Notify, naming, quiet, value_text
from orthosis_cli.model.io import load_model
from orthosis_cli.parallel import make_executor

OBJECTIVES = ("pole-placement", "viability")


def objective_of(config: Path | None, objective: str | None) -> str:
    """The objective a run uses: ``--objective``, else the config file's ``objective: NAME``, else pole placement.

    Parameters
    ----------
    config : Path, optional
        The synthesize config.
    objective : str, optional
        ``--objective``.
    """
    if objective is None and config is not None:
        raw = read_yaml(config).get("objective")
        objective = raw if isinstance(raw, str) else None
    objective = objective or "pole-placement"
    if objective not in OBJECTIVES:
        where = "--objective" if config is None else f"{config}: objective (or --objective)"
        raise ConfigError(f"{where}: expected one of {', '.join(OBJECTIVES)}, got {objective!r}")
    return objective


def run(
    model: Path,
    kind: str,
    out: Path,
    config: Path | None = None,
    sets: Sequence[str] = (),
    *,
    objective: str | None = None,
    seed: int = 0,
    workers: int | None = None,
    dask: str | None = None,
    yaml_out: Path | None = None,
    start: Path | None = None,
    plot: Path | None = None,
    overwrite: bool = False,
    progress: ProgressFn | None = None,
    design_progress: Callable[[str, int, float, float], None] | None = None,
    notify: Notify = quiet,
) -> JobResult:
    """Synthesise (or design) gains and write the artefact and a YAML copy of the gains.

    Parameters
    ----------
    model : Path
        The model artefact.
    kind : str
        ``mbc`` or ``lqr`` (pole placement); ``mbc``, ``lqr`` or ``linear`` (viability design).
    out : Path
        The artefact (HDF5); the chosen gains also go to ``yaml_out``.
    config : Path, optional
        The synthesize config.
    sets : sequence of str
        ``--set`` overrides.
    objective : str, optional
        ``pole-placement`` or ``viability`` (default: the config's, else pole placement).
    seed : int
        Root seed.
    workers, dask : optional
        Local workers, or a Dask scheduler's address.
    yaml_out : Path, optional
        The YAML copy of the gains (default: ``out`` with the suffix ``.yaml``).
    start : Path, optional
        A viability design's start (gains, or a synthesis artefact with LQR weights).
    plot : Path, optional
        A viability design's Pareto front of viable fraction against torque.
    overwrite : bool
        Replace existing outputs.
    progress : callable, optional
        Pole placement: ``progress(done, total, best_J)`` after every start.
    design_progress : callable, optional
        Viability design: ``design_progress(stage, generation, best_score, sigma)``.
    notify : callable
        Progress lines (stderr).
    """
    obj = objective_of(config, objective)
    if obj == "viability":
        return _design(
            model,
            kind,
            out,
            config,
            sets,
            seed=seed,
            workers=workers,
            dask=dask,
            yaml_out=yaml_out,
            start=start,
            plot=plot,
            overwrite=overwrite,
            progress=design_progress,
        )
    if kind not in ("mbc", "lqr"):
        raise ConfigError(
            f"--type {kind!r}: pole placement synthesises mbc or lqr (linear needs --objective viability)"
        )
    if start is not None or plot is not None:
        raise ConfigError("--start and --plot belong to --objective viability")
    cfg = load(SynthesisConfig, config, sets)
    out_p, yaml_p = resolve_outputs(out, yaml_out, overwrite)
    m = load_model(model)
    # no start could be chosen under this config's rules, or its screen has a start with no balance:
    # the line names the config with its keys
    named = naming(str(config) if config is not None else None, SynthesisError, ConfigError)
    with make_executor(workers, dask) as ex, named:
        res = synthesize(m, kind, cfg, seed=seed, executor=ex, progress=progress)
    write_result(res, out_p, yaml_p, [model, config], overwrite)
    t = res.chosen.terms
    notes = [
        f"synthesize {kind}: {len(res.starts)} starts ({res.n_feasible} feasible) on {res.executor}, "
        f"chosen J = {t.J:.4f} (start {res.chosen_index}, {cfg.selection}, "
        f"{'stable' if res.stable else 'UNSTABLE'}) in {res.wall_time_s:.1f} s"
    ]
    sc = res.screen_summary()
    if sc is not None:
        ics = "; ".join(f"knee {k:g}, hip {h:g} deg" for k, h in sc["initial_conditions_deg"])
        low = sc["lowest_J"]
        notes += [
            f"screen on the nonlinear plant from {ics}: {sc['passed']} of {sc['screened']} feasible starts "
            f"pass ({describe_counts(sc['counts'])})",
            f"  {cfg.screen.describe_rule()}",
            f"  chosen: {', '.join(sc['chosen']['outcomes'])}"
            f"{'' if sc['chosen']['passed'] else ' (fails the screen)'}; "
            f"lowest J {low['J']:.4f} (start {low['start']}): {', '.join(low['outcomes'])}",
        ]
        if not sc["chosen"]["passed"]:
            # only an unscreened rule, which the user chose by name, can keep a start that fails
            notes.append(
                f"warning: the chosen gains fail the screen; kept because selection: {cfg.selection} was "
                "chosen (selection: lowest-J-screened keeps only a start that passes)"
            )
    summary = res.summary()
    summary["objective"] = "pole-placement"
    summary["out"] = str(out_p)
    summary["yaml_out"] = str(yaml_p)
    lines = [f"J = {t.J:.4f}  (real {t.real_term:.4f}, imag {t.imag_term:.4f}, penalty {t.penalty:.4g})"]
    lines += [f"  {name} = {value_text(name, v)}" for name, v in res.gains_dict().items()]
    lines.append(f"wrote {out_p} and {yaml_p}")
    return JobResult(summary=summary, lines=lines, notes=notes)


def _design(
    model: Path,
    kind: str,
    out: Path,
    config: Path | None,
    sets: Sequence[str],
    *,
    seed: int,
    workers: int | None,
    dask: str | None,
    yaml_out: Path | None,
    start: Path | None,
    plot: Path | None,
    overwrite: bool,
    progress: Callable[[str, int, float, float], None] | None,
) -> JobResult:
    cfg = load(DesignConfig, config, sets)
    out_p, yaml_p = resolve_outputs(out, yaml_out, overwrite)
    if plot is not None:
        artefacts.check_output(plot, overwrite, ("figure",), option="--plot")
        from orthosis_cli import plots

        plots.require()
    m = load_model(model)
    start_path = start
    if start_path is None and cfg.start.kind == "controller" and cfg.start.controller:
        # relative to the config file, as the user wrote it (the provenance keeps the path readable)
        base = config.parent if config is not None else Path()
        start_path = base / cfg.start.controller
    spec = weights = None
    if start_path is not None:
        if cfg.start.kind != "controller":
            from dataclasses import replace

            cfg = replace(cfg, start=replace(cfg.start, kind="controller", controller=str(start_path)))
        spec = read_spec(start_path)
        weights = _lqr_weights(start_path)
    # a crouch or grid with no balance on this model: the line names the config with its keys
    named = naming(str(config) if config is not None else None, ConfigError, SynthesisError)
    with make_executor(workers, dask, threads=True) as ex, named:
        res = design(m, kind, cfg, seed=seed, executor=ex, progress=progress, start=spec, start_weights=weights)
    write_design(res, out_p, yaml_p, [model, config, start_path], overwrite)
    if plot is not None:
        from orthosis_cli.plots.design import pareto_figure

        pareto_figure(res, plot)
    s = res.summary()
    s["out"] = str(out_p)
    s["yaml_out"] = str(yaml_p)
    held = res.held_out_map
    notes = [
        f"synthesize --objective viability {kind}: {len(res.candidates)} candidates in {len(res.history)} "
        f"generations on {res.executor}, {res.wall_time_s:.1f} s; score {res.start_score.score:.4f} at the start "
        f"-> {res.score.score:.4f}"
    ]
    d = res.design_map
    lines = [
        f"counted viable (torque <= {cfg.torque_limit_nm:g} Nm"
        + (", settled" if cfg.require_settled else "")
        + f"): design grid {100 * d.fraction:.1f}% of {d.outcome.size}"
        + (f", held-out grid {100 * held.fraction:.1f}% of {held.outcome.size}" if held is not None else ""),
        f"viable within the torque limit: design {100 * float(d.viable_within_limit.mean()):.1f}%"
        + (f", held out {100 * float(held.viable_within_limit.mean()):.1f}%" if held is not None else ""),
        f"crouch of Sect. 4.1 counts: {res.score.crouch_counts}; J (Eq. 18) = {res.J:.4g}; "
        f"linearised loop {'stable' if res.stable else 'UNSTABLE'}",
    ]
    lines += [f"  {name} = {v:.6g}" for name, v in zip(res.param.names, res.x.tolist(), strict=True)]
    lines.append(f"wrote {out_p} and {yaml_p}" + (f" and {plot}" if plot is not None else ""))
    return JobResult(summary=s, lines=lines, notes=notes)


def _lqr_weights(path: Path) -> tuple[Any, Any] | None:
    """The LQR weights of a synthesis artefact (``--type lqr``), else None."""
    if artefacts.artefact_kind(path) != artefacts.SYNTHESIS_KIND:
        return None
    from orthosis_cli.control.synthesis import read_synthesis

    syn = read_synthesis(path)
    return None if syn.Q is None else (syn.Q, syn.R)
