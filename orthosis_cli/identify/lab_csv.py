"""A lab's own CSV files: its column names, its units and its delimiter, mapped onto the identify layouts.

Each experiment reads a few *quantities* (``t``, ``angle``, ``moment``...).  By default a quantity
is the column of its canonical name (``t_s``, ``angle_rad``, ``moment_nm``...), in SI units.  A
lab's export rarely looks like that, so a :class:`CsvLayout` says:

* ``columns``: which column holds each quantity (``t: Time``, ``angle: Angle [deg]``);
* ``units``: the unit each column is in: time ``s`` or ``ms``, angles ``rad`` or ``deg``,
  moments and torques ``Nm``, ``Nmm`` or ``mNm``;
* ``delimiter``: ``auto`` (detected from the header: comma, semicolon, tab) or the character.

With a semicolon or tab delimiter, a decimal comma (``0,25``) is read as a decimal point, as the
spreadsheets of many locales write it.  Every value is converted to SI on reading; the checks of
:mod:`orthosis_cli.identify.data` run on the converted values.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.config import FieldError
from orthosis_cli.errors import ConfigError, DataError, InputNotFoundError

Array = NDArray[Any]

#: per experiment: quantity -> canonical column name, and which quantities are required
QUANTITIES: dict[str, dict[str, str]] = {
    "ankle-load": {"moment": "moment_nm", "angle": "angle_rad", "direction": "direction"},
    "shank-release": {"trial": "trial", "t": "t_s", "angle": "angle_rad", "release_time": "release_time_s"},
    "thigh-torso-excitation": {
        "t": "t_s",
        "thigh": "thigh_rad",
        "hip": "hip_rad",
        "knee_torque": "knee_torque_nm",
        "hip_torque": "hip_torque_nm",
    },
}
OPTIONAL = {"direction", "release_time"}
#: what each quantity measures, and so which units it may be declared in
KIND = {
    "t": "time",
    "release_time": "time",
    "angle": "angle",
    "thigh": "angle",
    "hip": "angle",
    "moment": "torque",
    "knee_torque": "torque",
    "hip_torque": "torque",
    "trial": "label",
    "direction": "label",
}
#: unit -> factor to SI, per kind
UNITS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "ms": 1e-3},
    "angle": {"rad": 1.0, "deg": math.pi / 180.0},
    "torque": {"Nm": 1.0, "Nmm": 1e-3, "mNm": 1e-3},
    "label": {},
}
DELIMITERS = {"auto": None, ",": ",", ";": ";", "tab": "\t", "\t": "\t", "space": " ", " ": " "}


def check_delimiter(value: str) -> None:
    """Refuse a ``delimiter`` the reader does not know, naming the key.

    Parameters
    ----------
    value : str
        The config's ``delimiter``.
    """
    if value not in DELIMITERS:
        raise FieldError("delimiter", f"expected one of auto, ',', ';', tab, space, got {value!r}")


@dataclass(frozen=True)
class CsvColumns:
    """The CSV column holding each quantity (null: its canonical name, e.g. ``t_s``)."""

    t: str | None = None
    angle: str | None = None
    moment: str | None = None
    direction: str | None = None
    trial: str | None = None
    release_time: str | None = None
    thigh: str | None = None
    hip: str | None = None
    knee_torque: str | None = None
    hip_torque: str | None = None


@dataclass(frozen=True)
class CsvUnits:
    """The unit of each quantity's column (null: SI, as the canonical names say)."""

    t: str | None = None
    angle: str | None = None
    moment: str | None = None
    direction: str | None = None
    trial: str | None = None
    release_time: str | None = None
    thigh: str | None = None
    hip: str | None = None
    knee_torque: str | None = None
    hip_torque: str | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            unit = getattr(self, f.name)
            if unit is None:
                continue
            allowed = UNITS[KIND[f.name]]
            if not allowed:
                raise FieldError(f.name, f"{f.name} is a label and has no unit, got {unit!r}")
            if unit not in allowed:
                raise FieldError(f.name, f"expected one of {', '.join(allowed)} for a {KIND[f.name]}, got {unit!r}")


@dataclass(frozen=True)
class CsvLayout:
    """How a lab's CSV is laid out: column names, units and delimiter (see the module docstring)."""

    columns: CsvColumns = CsvColumns()
    units: CsvUnits = CsvUnits()
    delimiter: str = "auto"

    def __post_init__(self) -> None:
        check_delimiter(self.delimiter)

    @classmethod
    def of(cls, cfg: Any) -> CsvLayout:
        """The layout an identify config declares (its ``columns``, ``units`` and ``delimiter``).

        Parameters
        ----------
        cfg : dataclass
            An identify command's config.
        """
        return cls(cfg.columns, cfg.units, cfg.delimiter)

    def with_options(self, columns: str | None, units: str | None, delimiter: str | None) -> CsvLayout:
        """This layout with the command line's ``--columns``, ``--units`` and ``--delimiter`` on top.

        Parameters
        ----------
        columns : str, optional
            ``quantity=Column,...`` (e.g. ``t=Time,angle=Angle``).
        units : str, optional
            ``quantity=unit,...`` (e.g. ``t=ms,angle=deg``).
        delimiter : str, optional
            ``auto``, ``,``, ``;``, ``tab`` or ``space``.
        """
        out = self
        if columns:
            out = replace(out, columns=replace(out.columns, **_pairs("--columns", columns)))
        if units:
            try:
                out = replace(out, units=replace(out.units, **_pairs("--units", units)))
            except FieldError as exc:
                raise ConfigError(f"--units {exc.key}: {exc.message}") from None
        if delimiter is not None:
            if delimiter not in DELIMITERS:
                raise ConfigError(f"--delimiter {delimiter!r}: expected one of auto, ',', ';', tab, space")
            out = replace(out, delimiter=delimiter)
        return out

    @property
    def customised(self) -> bool:
        """Whether anything differs from the canonical layout."""
        return self != CsvLayout()


def _pairs(option: str, text: str) -> dict[str, str]:
    names = [f.name for f in fields(CsvColumns)]
    out: dict[str, str] = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key or not value:
            raise ConfigError(
                f"{option} {text!r}: expected quantity=value pairs separated by commas (t=Time,angle=Angle)"
            )
        if key not in names:
            raise ConfigError(f"{option} {key}: unknown quantity (expected one of: {', '.join(names)})")
        out[key] = value
    return out


def _shown(header: list[str], width: int = 120) -> str:
    # a header that is really a data row, or a whole line read with the wrong delimiter: one short line still
    text = ",".join(header)
    return text if len(text) <= width else text[: width - 3] + f"... ({len(header)} fields)"


def read_csv(path: Path, experiment: str, layout: CsvLayout | None = None) -> dict[str, Array]:
    """Read an identify CSV into SI arrays keyed by the canonical column names (``t_s``, ``angle_rad``...).

    Parameters
    ----------
    path : Path
        The CSV file.
    experiment : str
        ``ankle-load``, ``shank-release`` or ``thigh-torso-excitation``.
    layout : CsvLayout, optional
        The lab's column names, units and delimiter (default: canonical names, SI, detected delimiter).
    """
    lay = layout or CsvLayout()
    quantities = QUANTITIES[experiment]
    for f in fields(CsvColumns):
        if f.name not in quantities and (getattr(lay.columns, f.name) or getattr(lay.units, f.name)):
            raise ConfigError(
                f"{path}: column map: {f.name} is not read by {experiment} (it reads {', '.join(quantities)})"
            )
    if not path.exists():
        raise InputNotFoundError(f"{path}: file not found")
    try:
        text = path.read_text(encoding="utf-8-sig")  # a spreadsheet's byte-order mark is not part of the header
    except UnicodeDecodeError:
        raise DataError(f"{path}: not a text file; expected CSV") from None
    lines = text.splitlines()
    first = next((line for line in lines if line.strip()), "")
    wanted_names = {q: getattr(lay.columns, q) or canon for q, canon in quantities.items()}
    required = [q for q in quantities if q not in OPTIONAL]
    if not first:
        need = ",".join(wanted_names[q] for q in required)
        raise DataError(f"{path}: empty CSV file (a header row {need} is required)")
    delim = DELIMITERS[lay.delimiter] or _detect(first)
    rows = list(csv.reader(lines, delimiter=delim, skipinitialspace=delim == " "))
    rows = [r for r in rows if any(cell.strip() for cell in r)]
    header = [h.strip() for h in rows[0]]
    index: dict[str, int] = {}
    for q, name in wanted_names.items():
        i = _find(header, name)
        if i is None:
            if q in OPTIONAL:
                continue
            how = f"'{name}'" + (
                f" (--columns {q}=...)" if getattr(lay.columns, q) is None else " (from the column map)"
            )
            raise DataError(
                f"{path}: missing column {how}; {experiment} CSV needs "
                f"{','.join(wanted_names[r] for r in required)}; found {_shown(header)}"
                + (f" (read with delimiter {delim!r})" if len(header) == 1 else "")
            )
        index[q] = i
    decimal_comma = delim != ","
    cols: dict[str, list[float]] = {q: [] for q in index}
    for lineno, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise DataError(f"{path}: line {lineno} has {len(row)} fields, the header has {len(header)}")
        for q, i in index.items():
            cell = row[i].strip()
            try:
                cols[q].append(float(cell))
            except ValueError:
                if decimal_comma and cell.count(",") == 1 and "." not in cell:
                    try:
                        cols[q].append(float(cell.replace(",", ".")))
                        continue
                    except ValueError:
                        pass
                raise DataError(f"{path}: line {lineno}, column '{header[i]}': '{cell}' is not a number") from None
    out: dict[str, Array] = {}
    for q, values in cols.items():
        unit = getattr(lay.units, q)
        factor = UNITS[KIND[q]][unit] if unit is not None else 1.0
        out[quantities[q]] = np.asarray(values, dtype=float) * factor
    return out


def _detect(header: str) -> str:
    # the header row decides: the candidate that splits it into the most fields
    counts = {d: header.count(d) for d in (",", ";", "\t")}
    best = max(counts, key=lambda d: counts[d])
    return best if counts[best] > 0 else ","


def _find(header: list[str], name: str) -> int | None:
    if name in header:
        return header.index(name)
    folded = [h.casefold() for h in header]
    return folded.index(name.casefold()) if name.casefold() in folded else None


#: sample rates a rig's recording can plausibly have, Hz, and the longest plausible recording, s
PLAUSIBLE_RATE_HZ = (20.0, 100_000.0)
MAX_DURATION_S = 3600.0


def check_time_scale(src: str, name: str, t: Array) -> None:
    """Refuse sample times whose rate or duration no rig records: the usual sign of milliseconds given as seconds.

    Parameters
    ----------
    src : str
        The file the data came from; it starts the error message.
    name : str
        What is checked, for the error message.
    t : ndarray
        Sample times in seconds (after any declared unit), strictly increasing, shape (N,).
    """
    if t.size < 2:
        return
    rate = 1.0 / float(np.median(np.diff(t)))
    duration = float(t[-1] - t[0])
    lo, hi = PLAUSIBLE_RATE_HZ
    if rate < lo:
        raise DataError(
            f"{src}: {name} samples at {rate:.3g} Hz, far below any plausible rig rate ({lo:g} Hz to {hi:g} Hz): "
            "time must be seconds (milliseconds given? declare them with --units t=ms or units: {t: ms})"
        )
    if rate > hi:
        raise DataError(
            f"{src}: {name} samples at {rate:.3g} Hz, far above any plausible rig rate ({lo:g} Hz to {hi:g} Hz): "
            "time must be seconds (seconds declared as milliseconds, or microseconds given?)"
        )
    if duration > MAX_DURATION_S:
        raise DataError(
            f"{src}: {name} lasts {duration / 3600:.3g} h, longer than any identification recording: "
            "time must be seconds (milliseconds given? declare them with --units t=ms)"
        )
