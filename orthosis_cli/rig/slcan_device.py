"""``orthosis rig-serve``: the device as its own process, behind an emulated USB-CAN adapter.

The process opens a pseudo-terminal and speaks the SLCAN (Lawicel) ASCII
protocol on its master side, as a CANable or similar adapter does on its USB
serial port.  The host opens the slave path with python-can's ``slcan``
interface (pyserial underneath), exactly as it would open a real adapter::

    O\\r  open channel        C\\r  close channel      Sn\\r  bitrate code
    V\\r  version (V1013)     N\\r  serial (NORTH)     F\\r  status flags (F00)
    tiiildd..\\r  standard frame in either direction (the only frames used)

Every command is acknowledged with ``\\r``; unknown ones with BEL (``\\a``).
:class:`PtyAdapterBus` presents the adapter's CAN side to :class:`Device` as an
ordinary python-can bus, so the device code is the same as in-process.
"""

from __future__ import annotations

import contextlib
import os
import select
import tty
from typing import Any

import can

OK = b"\r"
ERROR = b"\a"


class PtyAdapterBus(can.BusABC):
    """The CAN side of an emulated SLCAN adapter on a pseudo-terminal."""

    def __init__(self, channel: Any = None, **kwargs: Any) -> None:
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo, no line discipline: pyserial configures the rest
        self.pty_path = os.ttyname(self._slave)
        self._buf = bytearray()
        self.is_open = False
        self.channel_info = f"slcan emulator on {self.pty_path}"
        super().__init__(channel=self.pty_path, **kwargs)

    def fileno(self) -> int:
        """The pseudo-terminal's master file descriptor."""
        return self._master

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Put a frame on the serial side as an SLCAN ``t`` line; lost while the channel is closed or nobody reads.

        Parameters
        ----------
        msg : can.Message
            A standard-ID frame.
        timeout : float, optional
            Unused; part of python-can's interface.
        """
        if not self.is_open:
            return  # a closed adapter puts nothing on USB
        line = f"t{msg.arbitration_id:03X}{len(msg.data):d}{bytes(msg.data).hex().upper()}\r".encode()
        # nobody on the serial side: the frame is lost, as on an unplugged cable
        with contextlib.suppress(OSError):
            os.write(self._master, line)

    def _handle(self, line: bytes) -> can.Message | None:
        if not line:
            return None
        c = chr(line[0])
        reply = OK
        msg = None
        if c == "O" or c == "L":
            self.is_open = True
        elif c == "C":
            self.is_open = False
        elif c in "Ss":
            pass
        elif c == "V":
            reply = b"V1013\r"
        elif c == "N":
            reply = b"NORTH\r"
        elif c == "F":
            reply = b"F00\r"
        elif c == "t" and len(line) >= 5:
            try:
                dlc = int(line[4:5])
                data = bytes.fromhex(line[5 : 5 + 2 * dlc].decode())
                msg = can.Message(arbitration_id=int(line[1:4], 16), data=data, is_extended_id=False)
            except ValueError:
                reply = ERROR
        else:
            reply = ERROR
        if reply is not OK or c not in "t":
            with contextlib.suppress(OSError):
                os.write(self._master, reply)
        return msg

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        while True:
            idx = self._buf.find(b"\r")
            if idx >= 0:
                line = bytes(self._buf[:idx])
                del self._buf[: idx + 1]
                msg = self._handle(line)
                if msg is not None:
                    return msg, False
                continue
            r, _, _ = select.select([self._master], [], [], timeout)
            if not r:
                return None, False
            try:
                chunk = os.read(self._master, 4096)
            except OSError:
                return None, False
            self._buf.extend(chunk)
            timeout = 0.0 if timeout is not None else None

    def shutdown(self) -> None:
        """Shut the bus down and close both ends of the pseudo-terminal."""
        super().shutdown()
        for fd in (self._master, self._slave):
            with contextlib.suppress(OSError):
                os.close(fd)
