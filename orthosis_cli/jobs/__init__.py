"""One module per command's orchestration: read inputs, check outputs, build provenance, run, write, plot.

Each ``orthosis`` verb parses its options in :mod:`orthosis_cli.cli` and makes
one call here; the call returns a :class:`JobResult`, which the command prints
(``--json`` or plain text) and turns into its exit code.  Notebooks and scripts
can call the same functions and get the same files and summaries.

Dependencies run one way: ``cli -> jobs -> design, rig, identify, sim, control
-> model -> config, artefacts, errors`` (checked by ``make lint``).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from orthosis_cli.config import FieldError
from orthosis_cli.errors import ConfigError, OrthosisError

#: a progress line for stderr
Notify = Callable[[str], None]


def quiet(_: str) -> None:
    """A :data:`Notify` that drops its message.

    Parameters
    ----------
    _ : str
        The progress line (ignored).
    """


@contextlib.contextmanager
def naming(where: str | None, *kinds: type[OrthosisError], already: Sequence[str] = ()) -> Iterator[None]:
    """Prefix errors of ``kinds`` raised inside with ``where`` (the input files they are about).

    An error found only after the inputs were combined (parts that make no plant, a start with no balance,
    a config no start survives) names the files that go together; so does a parameter out of its range that
    only the combination makes (:class:`~orthosis_cli.config.FieldError`, then a
    :class:`~orthosis_cli.errors.ConfigError`, exit 2).  A message that already names one of
    ``already`` (default: ``where``), or an option's error (``--seed: ...``), passes unchanged, as does
    everything when ``where`` is None.

    Parameters
    ----------
    where : str, optional
        The files, as the line should show them.
    *kinds : type
        The error kinds to prefix (their type and exit code are kept).
    already : sequence of str
        Names whose presence in a message means it names its file already.
    """
    try:
        yield
    except kinds as exc:
        text = str(exc)
        if where is None or text.startswith("--") or any(n in text for n in (already or [where])):
            raise
        raise type(exc)(f"{where}: {text}") from None
    except FieldError as exc:  # a parameter the files give only once combined (a scaled leg, an assembled Phi)
        if where is None:
            raise
        raise ConfigError(f"{where}: {exc.key}: {exc.message}") from None


#: key suffix -> unit, longest first: the units of plain-text summaries come from the keys' names
_UNITS = (
    ("_nm_s_per_rad", "Nm s/rad"),
    ("_nm_per_rad", "Nm/rad"),
    ("_rad_per_s", "rad/s"),
    ("_deg_s", "deg/s"),
    ("_kg_m2", "kg m^2"),
    ("_kg_m", "kg m"),
    ("_nm", "Nm"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_hz", "Hz"),
    ("_ms", "ms"),
    ("_kg", "kg"),
    ("_m", "m"),
    ("_s", "s"),
)


def value_text(key: str, value: Any) -> str:
    """A value of a summary as a person reads it: 4 significant figures and the unit its key names.

    ``None`` (and NaN) is ``-``, a boolean ``yes``/``no``; lists are shown item by item.

    Parameters
    ----------
    key : str
        The summary's key (``peak_torque_nm``); its suffix gives the unit.
    value : Any
        The value.
    """
    unit = next((u for suffix, u in _UNITS if key.lower().endswith(suffix)), "")
    text = _plain_number(value)
    return f"{text} {unit}" if unit and text != "-" else text


def _plain_number(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "-" if value != value else f"{value:.4g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_plain_number(v) for v in value) + "]"
    return str(value)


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
