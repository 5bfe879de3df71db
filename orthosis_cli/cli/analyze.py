"""``orthosis analyze``: the closed-loop linearisation about upright (Sect. 3.1, Appendix 2)."""

from __future__ import annotations

from orthosis_cli.cli.options import (
    ConfigOpt,
    ControllerOpt,
    DebugOpt,
    JsonOpt,
    ModelOpt,
    SetOpt,
    cli_errors,
    finish,
    overrides,
)


def main(
    model: ModelOpt,
    controller: ControllerOpt,
    config: ConfigOpt = None,
    set_: SetOpt = None,
    json_: JsonOpt = False,
    debug: DebugOpt = False,
) -> None:
    """State matrix, eigenvalues, P and D (Eq. 20), objective J (Eq. 18-19) and stability."""
    with cli_errors(debug):
        from orthosis_cli.jobs import analyze

        finish(analyze.run(model, controller, config, overrides(set_)), json_)
