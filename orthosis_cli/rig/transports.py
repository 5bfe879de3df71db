"""Open the python-can bus for a transport; host and device take the bus as an argument.

* ``virtual`` — python-can's in-process virtual bus (the device runs in the
  same process).
* ``slcan`` — a serial-line CAN adapter (Lawicel/SLCAN).  ``channel`` is the
  serial port (``/dev/ttyACM0``, or the pseudo-terminal that ``orthosis
  rig-serve`` prints).  pyserial does the I/O.
* ``socketcan`` — a Linux CAN interface (``can0``, ``vcan0``).

Opening a real adapter is exactly the same call.
"""

from __future__ import annotations

from typing import Literal

import can

from orthosis_cli.errors import RigError

Transport = Literal["virtual", "slcan", "socketcan"]
TRANSPORTS: tuple[Transport, ...] = ("virtual", "slcan", "socketcan")
DEFAULT_BITRATE = 1_000_000


def open_bus(transport: Transport, channel: str | None = None, bitrate: int = DEFAULT_BITRATE) -> can.BusABC:
    """A python-can bus for ``transport``; errors become one-line :class:`RigError`.

    Parameters
    ----------
    transport : {"virtual", "slcan", "socketcan"}
        The kind of bus.
    channel : str, optional
        The virtual channel's name (default ``orthosis-rig``), the serial port (required for
        slcan) or the CAN interface (default ``vcan0``).
    bitrate : int
        Bit/s; used by slcan only.
    """
    try:
        if transport == "virtual":
            return can.Bus(interface="virtual", channel=channel or "orthosis-rig", receive_own_messages=False)
        if transport == "slcan":
            if not channel:
                raise RigError("slcan: --channel is required (the adapter's serial port or the rig-serve pty)")
            # a real adapter needs no start-up pause here: the adapter answers at once
            return can.Bus(interface="slcan", channel=channel, bitrate=bitrate, sleep_after_open=0.0)
        if transport == "socketcan":
            return can.Bus(interface="socketcan", channel=channel or "vcan0")
    except RigError:
        raise
    except (can.CanError, OSError, ValueError) as exc:
        raise RigError(f"{transport}:{channel}: cannot open the CAN bus ({exc})") from None
    raise RigError(f"unknown transport {transport!r} (expected one of: {', '.join(TRANSPORTS)})")
