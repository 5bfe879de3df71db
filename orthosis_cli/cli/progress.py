"""The one progress bar of the long commands: rich, on stderr, and silent when stderr is not a terminal.

Silent off a terminal because a Makefile's or a batch job's log is no place for
cursor movement; the commands print a final summary line either way.
"""

from __future__ import annotations

from typing import Any


class ProgressBar:
    """``with ProgressBar("chunks") as bar: bar.update(done, total)``; extra ``fields`` show as text columns."""

    def __init__(self, label: str, fields: dict[str, str] | None = None) -> None:
        from rich.console import Console

        self.label = label
        self.fields = dict(fields or {})
        self.console = Console(stderr=True)
        self._progress: Any = None
        self._task: Any = None

    def __enter__(self) -> ProgressBar:
        if self.console.is_terminal:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

            columns: list[Any] = [TextColumn(self.label), BarColumn(), MofNCompleteColumn()]
            columns += [TextColumn(f"{name} {{task.fields[{_key(name)}]}}") for name in self.fields]
            self._progress = Progress(*columns, TimeElapsedColumn(), console=self.console, transient=True)
            self._progress.__enter__()
        return self

    def update(self, done: int, total: int | None, **fields: str) -> None:
        """Show ``done`` of ``total`` and new values of the text columns (nothing off a terminal)."""
        if self._progress is None:
            return
        if self._task is None:
            self._task = self._progress.add_task(self.label, total=total, **_keyed(self.fields))
        self._progress.update(self._task, completed=done, total=total, **_keyed(fields))

    def __exit__(self, *exc: object) -> None:
        if self._progress is not None:
            self._progress.__exit__(None, None, None)


def _key(name: str) -> str:
    # str.format indexes task.fields[...] with a bare word: no spaces or quotes
    return name.replace(" ", "_")


def _keyed(fields: dict[str, str]) -> dict[str, str]:
    return {_key(k): v for k, v in fields.items()}
