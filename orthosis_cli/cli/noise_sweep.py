"""``orthosis noise-sweep``: how the identified parameters degrade as the rig's sensor noise grows."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from orthosis_cli.cli.options import ConfigOpt, DebugOpt, JsonOpt, ModelOpt, cli_errors, finish, shipped


def main(
    model: ModelOpt,
    config: ConfigOpt = None,
    truth: Annotated[
        Optional[Path], typer.Option("--truth", callback=shipped, help="Rig truth YAML (configs/rig/truth.yaml).")
    ] = None,
    scales: Annotated[
        Optional[list[float]], typer.Option("--scale", help="A noise multiplier (repeatable; default 0.25 .. 4).")
    ] = None,
    seeds: Annotated[Optional[list[int]], typer.Option("--seed", help="A seed (repeatable; default 1, 2, 3).")] = None,
    short: Annotated[bool, typer.Option("--short", help="Shortened experiments (a few seconds each).")] = False,
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Record the three identification experiments on the rig at scaled noise, identify, and tabulate the errors."""
    with cli_errors(debug):
        from orthosis_cli.jobs import noise_sweep

        res = noise_sweep.run_job(
            model,
            config,
            truth,
            scales=scales or noise_sweep.DEFAULT_SCALES,
            seeds=seeds or noise_sweep.DEFAULT_SEEDS,
            short=short,
        )
        finish(res, json_)
