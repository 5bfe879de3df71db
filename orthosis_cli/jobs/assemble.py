"""``orthosis assemble``: Eq. 11, the model from the three parameter sets."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from orthosis_cli import artefacts
from orthosis_cli.config import dump_yaml, load
from orthosis_cli.errors import ModelError
from orthosis_cli.identify.assemble import assemble
from orthosis_cli.identify.params import AnkleParams, AssembleConfig, ShankParams, ThighTorsoParams, read_params
from orthosis_cli.jobs import JobResult, naming
from orthosis_cli.model.io import PHI_NAMES, save_model


def run(
    shank: Path,
    thigh_torso: Path,
    ankle: Path,
    out: Path,
    config: Path | None = None,
    sets: Sequence[str] = (),
    overwrite: bool = False,
    *,
    name: str = "",
    description: str = "",
) -> JobResult:
    """Combine shank, thigh-torso and ankle parameters into the triple-pendulum model (Eq. 11, Table 6).

    Parameters
    ----------
    shank, thigh_torso, ankle : Path
        The three parameter sets (identify outputs, or Tables 3-5 as YAML).
    out : Path
        The model artefact to write (``.h5`` or ``.yaml``).
    config : Path, optional
        The assemble config (link lengths, assumptions).
    sets : sequence of str
        ``--set`` overrides of the config.
    overwrite : bool
        Replace an existing output.
    name, description : str
        The model's name and description; non-empty values replace the config's.
    """
    cfg = load(AssembleConfig, config, sets)
    cfg = replace(cfg, name=name or cfg.name, description=description or cfg.description)
    artefacts.check_outputs(overwrite, out, out_formats=("hdf5", "yaml"))
    sh, tt, an = (
        read_params(ShankParams, shank),
        read_params(ThighTorsoParams, thigh_torso),
        read_params(AnkleParams, ankle),
    )
    # the parts are each valid; together they may make no plant: name the files that go together
    parts = ", ".join(str(p) for p in (shank, thigh_torso, ankle, config) if p is not None)
    with naming(f"{parts}: the assembled model", ModelError):
        model = assemble(sh, tt, an, cfg)
    prov = artefacts.Provenance.for_inputs(artefacts.MODEL_KIND, [shank, thigh_torso, ankle, config], dump_yaml(cfg))
    save_model(model, out, prov, overwrite)
    phi = model.phi_full.tolist()
    lines = [f"{name:>6} = {v: .5g}" for name, v in zip(PHI_NAMES, phi, strict=True)] + [f"wrote {out}"]
    summary = {
        "out": str(out),
        "name": model.name,
        "description": model.params.description,
        "phi": dict(zip(PHI_NAMES, phi, strict=True)),
        "model_sha256": model.digest(),
    }
    return JobResult(summary=summary, lines=lines)
