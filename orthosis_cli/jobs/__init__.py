"""One module per command's orchestration: read inputs, check outputs, build provenance, run, write, plot.

Each ``orthosis`` verb parses its options in :mod:`orthosis_cli.cli` and makes
one call here; the call returns a :class:`JobResult`, which the command prints
(``--json`` or plain text) and turns into its exit code.  Notebooks and scripts
can call the same functions and get the same files and summaries.

Dependencies run one way: ``cli -> jobs -> design, rig, identify, sim, control
-> model -> config, artefacts, errors`` (checked by ``make lint``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

#: a progress line for stderr
Notify = Callable[[str], None]


def quiet(_: str) -> None:
    """A :data:`Notify` that drops its message.

    Parameters
    ----------
    _ : str
        The progress line (ignored).
    """


@dataclass
class JobResult:
    """What a command prints and how it exits, once its work is done.

    ``summary`` is the ``--json`` document; ``lines`` the plain-text output on
    stdout; ``notes`` go to stderr after the work (before either); a non-zero
    ``exit_code`` with ``error`` reports a run that completed, and wrote its
    output, but must not look like a success to a script (a device fault).
    """

    summary: dict[str, Any]
    lines: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    exit_code: int = 0
    error: str | None = None
