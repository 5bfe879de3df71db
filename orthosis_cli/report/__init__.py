"""The reproduction report: one module per section, each reading the artefacts of a results folder.

Every number printed is read from the artefacts ``make reproduce`` wrote, or computed by the model
code; none is typed in.  The paper's values appear beside them for comparison only.  What is compared,
and under which names, is the results manifest (:mod:`~orthosis_cli.report.manifest`), which the
Makefile reads too.

Modules, in the report's order:

- :mod:`~orthosis_cli.report.model`: the model, the identified model and the linearised loop;
- :mod:`~orthosis_cli.report.synthesis`: the synthesised gains;
- :mod:`~orthosis_cli.report.simulation`: the crouch-to-stand simulations (Sect. 4.1);
- :mod:`~orthosis_cli.report.viability`: the viability maps (Sect. 4.2);
- :mod:`~orthosis_cli.report.rig`: the virtual rig's runs;
- :mod:`~orthosis_cli.report.design`: the designs on the nonlinear plant beside the other controllers;
- :mod:`~orthosis_cli.report.robustness`: the robustness benchmark and its figures;
- :mod:`~orthosis_cli.report.variants`: Sect. 6's future-work controllers;
- :mod:`~orthosis_cli.report.recover`: Appendix 2's gains recovered, Eq. 25's weights;
- :mod:`~orthosis_cli.report.zmp_hypotheses`: the ZMP claim of Sect. 4.2 against five hypotheses;
- :mod:`~orthosis_cli.report.sect5`: Sect. 5 on the virtual rig;
- :mod:`~orthosis_cli.report.paper_numbers`: every number the paper prints beside its reproduction;
- :mod:`~orthosis_cli.report.savable`: the ceiling and each controller's fraction of the possible;

and :mod:`~orthosis_cli.report.common` (what several sections read), :mod:`~orthosis_cli.report.manifest`,
:mod:`~orthosis_cli.report.docnumbers` (the README's and docs' marked numbers checked against the results).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path


def sections() -> tuple[Callable[[Path], list[str]], ...]:
    """The sections in the report's order; each returns its Markdown lines (none when its artefacts are missing).

    Imported when the report is made, so that reading the manifest (the Makefile does, many times) stays quick.
    """
    from orthosis_cli.report import (
        design,
        model,
        mpc,
        paper_numbers,
        recover,
        rig,
        robustness,
        savable,
        sect5,
        simulation,
        synthesis,
        variants,
        viability,
        zmp_hypotheses,
    )

    return (
        model.section_model,
        model.section_identified,
        model.section_analyze,
        synthesis.section_synthesis,
        simulation.section_simulation,
        viability.section_viability,
        rig.section_rig,
        design.section_design,
        robustness.section_robustness,
        variants.section_variants,
        recover.section,
        zmp_hypotheses.section,
        sect5.section,
        paper_numbers.section,
        savable.section_savable,
        mpc.section_mpc,
    )


def markdown(results: Path) -> str:
    """The whole report for the artefacts in ``results`` (what ``make reproduce`` wrote).

    Parameters
    ----------
    results : Path
        The results folder.
    """
    lines = ["# orthosis-cli reproduction report", "", f"Artefacts in `{results}/`.", ""]
    for section in sections():
        lines += section(results)
    return "\n".join(lines) + "\n"
