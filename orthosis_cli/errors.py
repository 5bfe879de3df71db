"""One root error for the whole tool, and its kinds.

The CLI turns any :class:`OrthosisError` into a single ``error: ...`` line and a
non-zero exit code; ``--debug`` shows the traceback instead.  Each kind also
subclasses the builtin that a Python caller would expect, so library users can
catch ``ValueError`` or ``FileNotFoundError`` as usual.
"""

from __future__ import annotations


class OrthosisError(Exception):
    """Root of every error this package raises on purpose."""

    #: process exit code used by the CLI for this kind of error
    exit_code = 1


class ConfigError(OrthosisError, ValueError):
    """A YAML config or hand-written artefact is malformed or out of range."""

    exit_code = 2


class InputNotFoundError(ConfigError, FileNotFoundError):
    """An input file (config, artefact or dataset) does not exist: exit 2, whatever its type."""


class OutputNotWritableError(ConfigError, PermissionError):
    """An output cannot be written (read-only or immutable folder or file): exit 2, checked before any work."""


class ArtefactError(OrthosisError, ValueError):
    """An artefact is of the wrong kind, schema version, or is damaged."""

    exit_code = 3


class OutputExistsError(OrthosisError, FileExistsError):
    """An output file exists and ``--overwrite`` was not given."""

    exit_code = 4


class ModelError(OrthosisError, ValueError):
    """A model computation has no valid answer (e.g. no balanced ankle angle)."""

    exit_code = 5


class SynthesisError(OrthosisError, RuntimeError):
    """Gain synthesis could not run (no feasible start, bad bounds...)."""

    exit_code = 6


class DataError(OrthosisError, ValueError):
    """Measured data for identification is unusable."""

    exit_code = 7


class RigError(OrthosisError, RuntimeError):
    """The rig or its transport failed (device fault, bus error, timeout)."""

    exit_code = 8


class InterruptedRunError(OrthosisError):
    """The user interrupted a long job; partial results were kept."""

    exit_code = 130
