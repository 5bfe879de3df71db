"""``orthosis examples``: the shipped configs and datasets copied out for editing."""

from __future__ import annotations

from pathlib import Path

from orthosis_cli.jobs import JobResult
from orthosis_cli.resources import copy_examples, data_root


def run(dest: Path, overwrite: bool = False) -> JobResult:
    """Copy ``configs/paper``, ``configs/rig``, ``configs/identify`` and ``datasets`` into ``dest``.

    Parameters
    ----------
    dest : Path
        The folder to copy into.
    overwrite : bool
        Replace files that exist (otherwise nothing is copied when one does).
    """
    files = copy_examples(dest, overwrite)
    summary = {"dest": str(dest), "source": str(data_root()), "files": [str(f) for f in files]}
    return JobResult(summary=summary, lines=[f"copied {len(files)} files from {data_root()} into {dest}"])
