"""The one progress display of the long commands, on stderr: a rich bar on a terminal, plain lines in a log.

On a terminal the bar redraws in place.  Off a terminal (a Makefile's or a batch job's log,
``2> job.err``) there is no cursor to move, so a plain line is printed instead, at a modest rate:
whenever another tenth of the work is done, or every ``interval_s`` (30 s) when the total is not
known or progress is slow.  ``--quiet`` silences both; the commands print their final summary
either way.
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO


class ProgressBar:
    """``with ProgressBar("chunks") as bar: bar.update(done, total)``; extra ``fields`` show as text columns.

    Parameters
    ----------
    label : str
        What is counted (``chunks``, ``synthesize``).
    fields : dict of str to str, optional
        Text columns and their initial values, updated through :meth:`update`.
    quiet : bool
        Show nothing (``--quiet``).
    interval_s : float
        Off a terminal: the longest time between two lines while the work goes on.
    stream : file, optional
        Where plain lines go (default: stderr).
    """

    def __init__(
        self,
        label: str,
        fields: dict[str, str] | None = None,
        *,
        quiet: bool = False,
        interval_s: float = 30.0,
        stream: TextIO | None = None,
    ) -> None:
        from rich.console import Console

        self.label = label
        self.fields = dict(fields or {})
        self.quiet = quiet
        self.interval_s = interval_s
        self.stream = stream
        self.console = Console(stderr=True)
        self._progress: Any = None
        self._task: Any = None
        self._t0 = time.monotonic()
        self._last_line = -1.0
        self._last_tenth = -1

    def __enter__(self) -> ProgressBar:
        self._t0 = time.monotonic()
        if not self.quiet and self.console.is_terminal:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

            columns: list[Any] = [TextColumn(self.label), BarColumn(), MofNCompleteColumn()]
            columns += [TextColumn(f"{name} {{task.fields[{_key(name)}]}}") for name in self.fields]
            self._progress = Progress(*columns, TimeElapsedColumn(), console=self.console, transient=True)
            self._progress.__enter__()
        return self

    def update(self, done: int, total: int | None, **fields: str) -> None:
        """Show ``done`` of ``total`` and new values of the text columns.

        Parameters
        ----------
        done : int
            Units finished so far (those kept from an earlier run included).
        total : int, optional
            Units in all; None when not known in advance.
        **fields : str
            New values of the text columns.
        """
        if self.quiet:
            return
        self.fields.update(fields)
        if self._progress is not None:
            if self._task is None:
                self._task = self._progress.add_task(self.label, total=total, **_keyed(self.fields))
            self._progress.update(self._task, completed=done, total=total, **_keyed(fields))
            return
        self._plain(done, total)

    def _plain(self, done: int, total: int | None) -> None:
        now = time.monotonic()
        tenth = int(10 * done / total) if total else -1
        due = self._last_line < 0 or now - self._last_line >= self.interval_s
        if not (due or tenth > self._last_tenth):
            return
        self._last_tenth = max(self._last_tenth, tenth)
        self._last_line = now
        count = f"{done}/{total} ({100 * done / total:.0f}%)" if total else f"{done}"
        extra = "".join(f", {name} {value}" for name, value in self.fields.items())
        line = f"{self.label}: {count}{extra}, {_elapsed(now - self._t0)} elapsed"
        out = self.stream or sys.stderr
        out.write(line + "\n")
        out.flush()

    def __exit__(self, *exc: object) -> None:
        if self._progress is not None:
            self._progress.__exit__(None, None, None)


def _elapsed(seconds: float) -> str:
    s = round(seconds)
    if s < 60:
        return f"{s} s"
    m, s = divmod(s, 60)
    if m < 60:
        return f"{m} min {s:02d} s"
    h, m = divmod(m, 60)
    return f"{h} h {m:02d} min"


def _key(name: str) -> str:
    # str.format indexes task.fields[...] with a bare word: no spaces or quotes
    return name.replace(" ", "_")


def _keyed(fields: dict[str, str]) -> dict[str, str]:
    return {_key(k): v for k, v in fields.items()}
