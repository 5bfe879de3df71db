r"""The rig's CAN protocol: the shipped DBC, read with cantools, plus end-to-end protection.

Every frame carries, in the spirit of AUTOSAR E2E profiles 1/2:

* byte 0: a CRC-8 (SAE J1850: polynomial 0x1D, initial value 0xFF, final XOR
  0xFF; check value of ``b"123456789"`` is 0x4B) over the message's 16-bit data
  ID (low byte, then high byte) followed by payload bytes 1..n;
* bits 8..11: a 4-bit rolling counter, incremented by the sender per message.

The data ID of each message is the DBC attribute ``E2EDataID``, so a
third-party tool that reads the DBC can check the frames too.  A receiver keeps
the last counter per message: a counter that repeats is rejected, a jump of
``d > 1`` means ``d - 1`` frames were lost (counted; the frame itself is accepted as long as
``d <= max_delta``, rejected beyond).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import can

from orthosis_cli.errors import RigError

DBC_NAME = "orthosis.dbc"


def dbc_path() -> Path:
    """Path of the DBC shipped with the package."""
    return Path(str(resources.files("orthosis_cli.rig").joinpath(DBC_NAME)))


def _crc_table() -> list[int]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return table


_TABLE = _crc_table()


def crc8_j1850(data: bytes | bytearray, init: int = 0xFF, xor_out: int = 0xFF) -> int:
    """CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, xorout 0xFF): ``crc8_j1850(b"123456789") == 0x4B``.

    Parameters
    ----------
    data : bytes or bytearray
        The bytes to protect.
    init, xor_out : int
        Initial value and final XOR (0xFF each for SAE J1850).
    """
    crc = init
    for b in data:
        crc = _TABLE[crc ^ b]
    return crc ^ xor_out


def e2e_crc(data_id: int, payload: bytes | bytearray) -> int:
    """The frame CRC: over the data ID (low, high byte) and payload bytes 1..n (byte 0 holds the CRC).

    Parameters
    ----------
    data_id : int
        The message's 16-bit data ID (DBC attribute ``E2EDataID``).
    payload : bytes or bytearray
        The whole frame; its byte 0 is skipped.
    """
    return crc8_j1850(bytes((data_id & 0xFF, (data_id >> 8) & 0xFF)) + bytes(payload[1:]))


class State(enum.IntEnum):
    """Device states, as the DBC's ``DeviceStatus.State`` value table."""

    BOOT = 0
    READY = 1
    ENABLED = 2
    FAULT = 3
    SAFE_OFF = 4


class Command(enum.IntEnum):
    """``DeviceControl.Command`` values."""

    NONE = 0
    ENABLE = 1
    DISABLE = 2
    RESET = 3
    ESTOP = 4


class E2EError(RigError):
    """A frame failed its end-to-end check (CRC or counter)."""

    def __init__(self, name: str, reason: str) -> None:
        super().__init__(f"{name}: {reason}")
        self.frame_name = name
        self.reason = reason


@dataclass
class Frame:
    """A decoded, checked frame."""

    name: str
    signals: dict[str, float]
    counter: int
    timestamp: float
    lost_before: int = 0  # frames of this message lost just before this one (from the counter gap)


@dataclass
class E2EStats:
    """What a receiver rejected and detected, by message name."""

    crc_errors: dict[str, int] = field(default_factory=dict)
    counter_errors: dict[str, int] = field(default_factory=dict)
    lost: dict[str, int] = field(default_factory=dict)
    accepted: dict[str, int] = field(default_factory=dict)

    @staticmethod
    def _bump(d: dict[str, int], k: str, n: int = 1) -> None:
        d[k] = d.get(k, 0) + n

    def as_dict(self) -> dict[str, Any]:
        """The counts as a JSON-ready dict of copies, by message name."""
        return {
            "crc_errors": dict(self.crc_errors),
            "counter_errors": dict(self.counter_errors),
            "lost": dict(self.lost),
            "accepted": dict(self.accepted),
        }


class Protocol:
    """Encode and decode the rig's frames from the DBC, with E2E protection.

    One instance per endpoint: it holds the sender's rolling counters and the
    receiver's last-seen counters.
    """

    def __init__(self, path: str | Path | None = None, max_delta: int = 3) -> None:
        import cantools

        p = Path(path) if path is not None else dbc_path()
        try:
            db = cantools.database.load_file(str(p))
        except (OSError, cantools.database.UnsupportedDatabaseFormatError) as exc:
            raise RigError(f"{p}: cannot load the CAN database ({exc})") from None
        if not isinstance(db, cantools.database.can.Database):
            raise RigError(f"{p}: not a CAN database")
        self.db = db
        self.max_delta = max_delta
        self._by_id = {m.frame_id: m for m in self.db.messages}
        self._by_name = {m.name: m for m in self.db.messages}
        self._data_id: dict[str, int] = {}
        for m in self.db.messages:
            attrs = m.dbc.attributes if m.dbc is not None else {}
            if "E2EDataID" not in attrs:
                raise RigError(f"{p}: message {m.name} has no E2EDataID attribute")
            self._data_id[m.name] = int(attrs["E2EDataID"].value)
        self._tx_counter: dict[str, int] = {}
        self._rx_counter: dict[str, int] = {}
        self.stats = E2EStats()

    def reset_receiver(self) -> None:
        """Forget the last counters seen (after a timeout: the next sender starts a new sequence)."""
        self._rx_counter.clear()

    def frame_id(self, name: str) -> int:
        """The CAN arbitration ID of a message of the DBC.

        Parameters
        ----------
        name : str
            The message's name (``TorqueCmdLeft``, ``DeviceStatus``, ...).
        """
        return int(self._by_name[name].frame_id)

    def data_id(self, name: str) -> int:
        """The E2E data ID of a message (its DBC attribute ``E2EDataID``).

        Parameters
        ----------
        name : str
            The message's name.
        """
        return self._data_id[name]

    def encode(self, name: str, signals: dict[str, float]) -> can.Message:
        """A protected frame: the next rolling counter and the CRC are filled in.

        Parameters
        ----------
        name : str
            The message's name in the DBC.
        signals : dict of str to float
            Physical signal values by name, in the DBC's units; a missing signal is 0, and each
            value saturates at its signal's range.  ``Crc`` and ``Counter`` are filled in here.
        """
        m = self._by_name[name]
        counter = self._tx_counter.get(name, -1) + 1 & 0x0F
        self._tx_counter[name] = counter
        values: dict[str, float] = {"Crc": 0, "Counter": counter}
        for sig in m.signals:
            if sig.name in ("Crc", "Counter"):
                continue
            v = float(signals.get(sig.name, 0.0))
            lo = sig.minimum if sig.minimum is not None else v
            hi = sig.maximum if sig.maximum is not None else v
            values[sig.name] = min(max(v, lo), hi)  # saturate at the wire range
        data = bytearray(m.encode(values, scaling=True, strict=False))
        data[0] = e2e_crc(self._data_id[name], data)
        return can.Message(arbitration_id=m.frame_id, data=bytes(data), is_extended_id=False)

    def decode(self, msg: can.Message) -> Frame | None:
        """Check and decode a frame; None for an ID not in the DBC.  Raises :class:`E2EError`.

        Extended-ID and remote frames are not the rig's and also give None.

        Parameters
        ----------
        msg : can.Message
            A frame off the bus.
        """
        m = self._by_id.get(msg.arbitration_id)
        if m is None or msg.is_extended_id or msg.is_remote_frame:
            return None
        name = m.name
        data = bytes(msg.data)
        if len(data) != m.length or data[0] != e2e_crc(self._data_id[name], data):
            E2EStats._bump(self.stats.crc_errors, name)
            raise E2EError(name, "bad CRC")
        counter = data[1] & 0x0F
        last = self._rx_counter.get(name)
        lost = 0
        if last is not None:
            delta = (counter - last) & 0x0F
            if delta == 0 or delta > self.max_delta:
                E2EStats._bump(self.stats.counter_errors, name)
                if delta:
                    E2EStats._bump(self.stats.lost, name, delta - 1)
                self._rx_counter[name] = counter  # resynchronise on the next frame
                raise E2EError(name, "repeated counter" if delta == 0 else f"counter jumped by {delta}")
            lost = delta - 1
        self._rx_counter[name] = counter
        if lost:
            E2EStats._bump(self.stats.lost, name, lost)
        E2EStats._bump(self.stats.accepted, name)
        sig: Any = m.decode(data, decode_choices=False, scaling=True)
        return Frame(
            name=name,
            signals={k: float(v) for k, v in sig.items()},
            counter=counter,
            timestamp=float(msg.timestamp),
            lost_before=lost,
        )
