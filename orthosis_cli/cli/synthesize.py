"""``orthosis synthesize``: MBC or LQR gains by closed-loop pole placement (Sect. 3.1, 4.1)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Optional

import typer

from orthosis_cli.cli.options import (
    ConfigOpt,
    DaskOpt,
    DebugOpt,
    JsonOpt,
    ModelOpt,
    OutOpt,
    OverwriteOpt,
    SeedOpt,
    SetOpt,
    WorkersOpt,
    cli_errors,
    emit_json,
    overrides,
)
from orthosis_cli.cli.progress import ProgressBar

TypeOpt = Annotated[
    Literal["mbc", "lqr"], typer.Option("--type", "-t", help="mbc (Eq. 15, annealing) or lqr (Eq. 24, quasi-Newton).")
]
YamlOutOpt = Annotated[
    Optional[Path],
    typer.Option("--yaml-out", help="YAML copy of the chosen gains (default: --out with the suffix .yaml)."),
]


def main(
    model: ModelOpt,
    type_: TypeOpt,
    out: OutOpt,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    seed: SeedOpt = 0,
    workers: WorkersOpt = None,
    dask: DaskOpt = None,
    yaml_out: YamlOutOpt = None,
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Gains minimising Eq. 18-19 from many feasible starts; writes every start and the chosen gains."""
    with cli_errors(debug):
        from orthosis_cli.api import load_model
        from orthosis_cli.config import load
        from orthosis_cli.control.synthesis import resolve_outputs, write_result
        from orthosis_cli.design.synthesis import SynthesisConfig, synthesize
        from orthosis_cli.parallel import make_executor
        from orthosis_cli.sim.screen import describe_counts

        cfg = load(SynthesisConfig, config, overrides(set_))
        out_p, yaml_p = resolve_outputs(out, yaml_out, overwrite)
        m = load_model(model)
        with make_executor(workers, dask) as ex, ProgressBar("synthesize", {"best J": "-"}) as bar:

            def progress(done: int, total: int, best: float) -> None:
                bar.update(done, total, **{"best J": f"{best:.4g}"})

            res = synthesize(m, type_, cfg, seed=seed, executor=ex, progress=progress)
        write_result(res, out_p, yaml_p, [model, config], overwrite)
        t = res.chosen.terms
        typer.echo(
            f"synthesize {type_}: {len(res.starts)} starts ({res.n_feasible} feasible) on {res.executor}, "
            f"chosen J = {t.J:.4f} (start {res.chosen_index}, {cfg.selection}, "
            f"{'stable' if res.stable else 'UNSTABLE'}) in {res.wall_time_s:.1f} s",
            err=True,
        )
        sc = res.screen_summary()
        if sc is not None:
            ics = "; ".join(f"knee {k:g}, hip {h:g} deg" for k, h in sc["initial_conditions_deg"])
            typer.echo(
                f"screen on the nonlinear plant from {ics}: {sc['passed']} of {sc['screened']} feasible starts "
                f"pass ({describe_counts(sc['counts'])})",
                err=True,
            )
            low = sc["lowest_J"]
            typer.echo(
                f"  chosen: {', '.join(sc['chosen']['outcomes'])}"
                f"{'' if sc['chosen']['passed'] else ' (fails the screen)'}; "
                f"lowest J {low['J']:.4f} (start {low['start']}): {', '.join(low['outcomes'])}",
                err=True,
            )
        if json_:
            summary = res.summary()
            summary["out"] = str(out_p)
            summary["yaml_out"] = str(yaml_p)
            emit_json(summary)
            return
        typer.echo(f"J = {t.J:.4f}  (real {t.real_term:.4f}, imag {t.imag_term:.4f}, penalty {t.penalty:.4g})")
        for name, v in res.gains_dict().items():
            typer.echo(f"  {name} = {v}")
        typer.echo(f"wrote {out_p} and {yaml_p}")
