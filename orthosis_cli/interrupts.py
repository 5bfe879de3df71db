"""Ctrl-C (and SIGTERM) as a request that a loop takes at a safe point.

Python's default SIGINT handler raises ``KeyboardInterrupt`` wherever the main
thread happens to be, including inside a weakref callback or ``__del__``.  There
the interpreter prints "Exception ignored in: ..." and carries on, so a run could
silently ignore the user's Ctrl-C (the rig's host loop did, now and then).  A
loop that must stop reliably installs these handlers and polls the request once
per period; a second Ctrl-C still interrupts at once.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so that ``finally`` blocks and context managers run; exit code 143."""


def raise_terminated(signum: int, frame: FrameType | None) -> None:
    """A SIGTERM handler for the CLI's main thread: raise :class:`Terminated`.

    Parameters
    ----------
    signum : int
        The signal's number.
    frame : frame, optional
        The interrupted frame (unused).
    """
    raise Terminated


class StopRequest:
    """Set by a signal handler, polled by the loop it stops."""

    def __init__(self) -> None:
        self._event = threading.Event()
        self.signum: int | None = None

    def set(self, signum: int = signal.SIGINT) -> None:
        """Request a stop.

        Parameters
        ----------
        signum : int
            The signal that asked for it; it decides :attr:`exit_code`.
        """
        self.signum = signum
        self._event.set()

    def is_set(self) -> bool:
        """Whether a stop has been requested."""
        return self._event.is_set()

    @property
    def event(self) -> threading.Event:
        """The underlying event, for loops that wait on one (``Device.serve_forever``)."""
        return self._event

    def check(self) -> None:
        """Raise ``KeyboardInterrupt`` here, at the caller's safe point, if a stop was asked for."""
        if self._event.is_set():
            raise KeyboardInterrupt

    @property
    def exit_code(self) -> int:
        """The shell's convention: 128 + the signal's number (130 for Ctrl-C, 143 for SIGTERM)."""
        return 128 + int(self.signum if self.signum is not None else signal.SIGINT)


@contextmanager
def deferred_interrupts(
    signums: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM),
) -> Iterator[StopRequest]:
    """Within the block, ``signums`` set the yielded request instead of raising.

    Signal handlers can only be installed from the main thread; elsewhere the
    request is still yielded (and can be set by hand) but no handler changes.

    Parameters
    ----------
    signums : tuple of signal.Signals
        The signals to defer; the previous handlers are restored on leaving the block.
    """
    req = StopRequest()
    if threading.current_thread() is not threading.main_thread():
        yield req
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        if req.is_set() and signum == signal.SIGINT:
            raise KeyboardInterrupt  # the second Ctrl-C: the user means now
        req.set(signum)

    old = {s: signal.signal(s, handler) for s in signums}
    try:
        yield req
    finally:
        for s, h in old.items():
            signal.signal(s, h)
