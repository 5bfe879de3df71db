"""``orthosis assemble``: Eq. 11, the model from the three parameter sets."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from orthosis_cli.cli.options import (
    ConfigOpt,
    DebugOpt,
    JsonOpt,
    OutOpt,
    OverwriteOpt,
    SetOpt,
    cli_errors,
    emit_json,
    overrides,
)


def main(
    shank: Annotated[Path, typer.Option("--shank", help="Shank parameters (identify-shank output or Table 4 YAML).")],
    thigh_torso: Annotated[
        Path,
        typer.Option("--thigh-torso", help="Thigh-torso parameters (identify-thigh-torso output or Table 5 YAML)."),
    ],
    ankle: Annotated[Path, typer.Option("--ankle", help="Ankle stiffness (identify-ankle output or Table 3 YAML).")],
    out: OutOpt,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Combine shank, thigh-torso and ankle parameters into the triple-pendulum model (Eq. 11, Table 6)."""
    with cli_errors(debug):
        from orthosis_cli import api, artefacts
        from orthosis_cli.config import dump_yaml, load
        from orthosis_cli.identify.assemble import assemble
        from orthosis_cli.identify.params import (
            AnkleParams,
            AssembleConfig,
            ShankParams,
            ThighTorsoParams,
            read_params,
        )

        cfg = load(AssembleConfig, config, overrides(set_))
        artefacts.check_outputs(overwrite, out, out_formats=("hdf5", "yaml"))
        model = assemble(
            read_params(ShankParams, shank),
            read_params(ThighTorsoParams, thigh_torso),
            read_params(AnkleParams, ankle),
            cfg,
        )
        prov = artefacts.Provenance.for_inputs(
            artefacts.MODEL_KIND, [shank, thigh_torso, ankle, config], dump_yaml(cfg)
        )
        api.save_model(model, out, prov, overwrite)
        phi = model.phi_full.tolist()
        if json_:
            emit_json(
                {"out": str(out), "phi": dict(zip(api.PHI_NAMES, phi, strict=True)), "model_sha256": model.digest()}
            )
        else:
            for name, v in zip(api.PHI_NAMES, phi, strict=True):
                typer.echo(f"{name:>6} = {v: .5g}")
            typer.echo(f"wrote {out}")
