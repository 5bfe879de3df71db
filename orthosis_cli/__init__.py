"""orthosis-cli: identify, control, simulate and run a powered orthosis.

Reproduces Laubscher, Farris & Sawicki (2020), *Angular momentum-based control of
an underactuated orthotic system for crouch-to-stand motion*.
"""

from __future__ import annotations

from typing import Any

from orthosis_cli._version import __version__

__all__ = ["__version__", "load"]


def load(path: Any) -> Any:
    """Load any orthosis-cli artefact and return its typed object.

    The object type follows the artefact's ``kind`` (a :class:`~orthosis_cli.model.Model`
    for ``orthosis/model``, a controller for ``orthosis/controller``, ...).

    Parameters
    ----------
    path : str or Path
        An artefact written by this tool, or a hand-written YAML with a ``kind``.
    """
    from orthosis_cli.api import load as _load

    return _load(path)
