"""``orthosis recover-gains``: the MBC gains behind Appendix 2's eigenvalues, inside Eq. 22's rounding."""

from __future__ import annotations

from orthosis_cli.cli.options import (
    ConfigOpt,
    DebugOpt,
    JsonOpt,
    ModelOpt,
    OptOutOpt,
    OverwriteOpt,
    SetOpt,
    cli_errors,
    finish,
    overrides,
)


def main(
    model: ModelOpt,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    out: OptOutOpt = None,
    overwrite: OverwriteOpt = False,
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """Place printed eigenvalues with gains inside the printed gains' rounding; test Eq. 25 for LQR weights."""
    with cli_errors(debug):
        from orthosis_cli.jobs import recover

        finish(recover.run(model, config, overrides(set_), out, overwrite), json_)
