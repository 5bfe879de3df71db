"""Identification datasets: reading (HDF5 or CSV) and validation with clear errors.

Three experiments (Sect. 2.3-2.5), one layout each (see docs/identification.md):

* ``ankle-load``: settled moment-displacement pairs of the foot (Eq. 8);
* ``shank-release``: free responses of the foot-shank pendulum after a cable cut (Eq. 9);
* ``thigh-torso-excitation``: the upside-down double pendulum under excitation torques (Eq. 10).

HDF5 files are ``orthosis/dataset`` artefacts with a root attribute ``experiment``.
CSV files have a header row; their columns, units and delimiter are the canonical ones of
:data:`orthosis_cli.identify.lab_csv.QUANTITIES` or a lab's own (:class:`~orthosis_cli.identify.lab_csv.CsvLayout`).
Everything is SI once read: radians, Nm, seconds.  Every check raises
:class:`~orthosis_cli.errors.DataError` with one line naming the file and the problem.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli import artefacts
from orthosis_cli.errors import ArtefactError, DataError
from orthosis_cli.identify.lab_csv import CsvLayout, check_time_scale, read_csv

Array = NDArray[Any]

DATASET_KIND = artefacts.DATASET_KIND
EXPERIMENTS = ("ankle-load", "shank-release", "thigh-torso-excitation")


@dataclass(frozen=True)
class AnkleData:
    """Settled ankle moment (Nm) and foot angle theta (rad), with the sweep direction (+1/-1)."""

    moment: Array
    angle: Array
    direction: Array
    source: str


@dataclass(frozen=True)
class ShankTrial:
    """One free response: time (s), foot angle theta (rad), the cut time and the initial direction."""

    name: str
    t: Array
    angle: Array
    release_time: float
    direction: int


@dataclass(frozen=True)
class ShankData:
    """The release trials of a shank-release dataset and the file they came from."""

    trials: tuple[ShankTrial, ...]
    source: str


@dataclass(frozen=True)
class ThighTorsoData:
    """Time (s), [thigh from horizontal, hip] (rad) and applied [knee, hip] torque (Nm)."""

    t: Array
    q: Array
    u: Array
    source: str


# -- checks ------------------------------------------------------------------------------------


def check_finite(src: str, name: str, a: Array) -> None:
    """Reject NaN and inf, naming how many there are and where the first is.

    Parameters
    ----------
    src : str
        The file the data came from; it starts the error message.
    name : str
        What is checked, for the error message.
    a : ndarray
        The values, any shape.
    """
    bad = ~np.isfinite(a)
    if bad.any():
        idx = int(np.flatnonzero(bad.reshape(-1))[0])
        what = "NaN" if np.isnan(a.reshape(-1)[idx]) else "inf"
        raise DataError(f"{src}: {name} has {int(bad.sum())} non-finite value(s) ({what} at index {idx})")


def check_time(src: str, name: str, t: Array) -> None:
    """Reject a time vector that is not strictly increasing, naming the first offending sample.

    Parameters
    ----------
    src : str
        The file the data came from; it starts the error message.
    name : str
        What is checked, for the error message.
    t : ndarray
        Sample times, s, shape (N,).
    """
    d = np.diff(t)
    if (d <= 0).any():
        i = int(np.flatnonzero(d <= 0)[0])
        raise DataError(
            f"{src}: {name} is not strictly increasing (t[{i + 1}] = {t[i + 1]:.6g} s after t[{i}] = {t[i]:.6g} s)"
        )


def check_count(src: str, name: str, n: int, minimum: int, why: str) -> None:
    """Reject fewer than ``minimum`` samples.

    Parameters
    ----------
    src : str
        The file the data came from; it starts the error message.
    name : str
        What is checked, for the error message.
    n : int
        The number of samples there are.
    minimum : int
        The number needed.
    why : str
        What they are needed for; it ends the message (e.g. ``"for the smoothing spline"``).
    """
    if n < minimum:
        raise DataError(f"{src}: {name} has {n} samples, at least {minimum} are needed {why}")


def check_radians(src: str, name: str, a: Array, max_span_rad: float, degrees: str = "") -> None:
    """Reject angles that look like degrees: any |angle| > 2 pi, or a span wider than the experiment allows.

    Parameters
    ----------
    src : str
        The file the data came from; it starts the error message.
    name : str
        What is checked, for the error message.
    a : ndarray
        The angles, rad, any shape.
    max_span_rad : float
        The widest span (max - min) the experiment can produce, rad.
    degrees : str
        A CSV's ``--units`` pairs that declare its angle columns degrees (``angle=deg``), named in the
        error as the next step; empty for an HDF5 dataset (always radians) or a unit already declared.
    """
    peak = float(np.max(np.abs(a))) if a.size else 0.0
    span = float(np.ptp(a)) if a.size else 0.0
    why = "angles must be radians (degrees given?"
    if degrees:
        keys = ", ".join(pair.replace("=", ": ") for pair in degrees.split(","))
        why += f" declare them with --units {degrees} or units: {{{keys}}}"
    why += ")"
    if peak > 2 * math.pi:
        raise DataError(f"{src}: {name} reaches {peak:.4g}, beyond 2*pi: {why}")
    if span > max_span_rad:
        raise DataError(
            f"{src}: {name} spans {span:.4g} rad, more than max_angle_span_rad = {max_span_rad:.4g} for this "
            f"experiment: {why}"
        )


def _degrees(layout: CsvLayout | None, checked: str, *quantities: str) -> str:
    """The ``--units`` pairs declaring ``quantities`` degrees, when the CSV leaves ``checked``'s unit undeclared."""
    units = (layout or CsvLayout()).units
    if getattr(units, checked) is not None:
        return ""  # declared (and so converted): the hint would not help
    return ",".join(f"{q}=deg" for q in quantities if getattr(units, q) is None)


# -- readers -----------------------------------------------------------------------------------


def _is_csv(path: Path) -> bool:
    return path.suffix.lower() in (".csv", ".txt")


@contextlib.contextmanager
def _dataset(path: Path, experiment: str) -> Iterator[Any]:
    # inside open_h5, so that damage found while reading (a bare OSError or KeyError of h5py) is exit 3
    with artefacts.open_h5(path, DATASET_KIND) as fh:
        found = fh.attrs.get("experiment")
        found = found.decode() if isinstance(found, bytes) else found
        if found != experiment:
            raise ArtefactError(f"{path}: dataset is a '{found}' experiment, expected '{experiment}'")
        yield fh


def _h5_array(path: Path, fh: Any, name: str) -> Array:
    if name not in fh:
        raise DataError(f"{path}: missing dataset /{name}")
    return np.asarray(fh[name][()], dtype=float)


def read_ankle(
    path: str | Path, *, max_angle_span_rad: float = 1.0, min_points: int = 8, layout: CsvLayout | None = None
) -> AnkleData:
    """Read and check an ankle-load dataset (Sect. 2.3).

    Without a ``direction`` column (or dataset), the sign of each moment is taken as the sweep direction.

    Parameters
    ----------
    path : str or Path
        A CSV (``.csv``/``.txt``: see ``layout``) or an HDF5 ``ankle-load`` dataset.
    max_angle_span_rad : float
        ``angle_rad`` spanning more than this is taken for degrees, rad.
    min_points : int
        The fewest moment-angle pairs accepted.
    layout : CsvLayout, optional
        A CSV's column names, units and delimiter (default: the canonical ones).
    """
    p = Path(path)
    src = str(p)
    degrees = _degrees(layout, "angle", "angle") if _is_csv(p) else ""
    if _is_csv(p):
        cols = read_csv(p, "ankle-load", layout)
        moment, angle = cols["moment_nm"], cols["angle_rad"]
        direction = cols.get("direction", np.sign(moment))
    else:
        with _dataset(p, "ankle-load") as fh:
            moment = _h5_array(p, fh, "moment_nm")
            angle = _h5_array(p, fh, "angle_rad")
            direction = _h5_array(p, fh, "direction") if "direction" in fh else np.sign(moment)
    if moment.shape != angle.shape or moment.ndim != 1:
        raise DataError(f"{src}: moment_nm {moment.shape} and angle_rad {angle.shape} must be 1-D of equal length")
    check_finite(src, "moment_nm", moment)
    check_finite(src, "angle_rad", angle)
    check_count(src, "ankle-load", moment.size, min_points, "to fit the six parameters of Eq. 8")
    check_radians(src, "angle_rad", angle, max_angle_span_rad, degrees)
    direction = np.asarray(direction, dtype=float)
    if direction.shape != moment.shape or not np.isin(direction, (-1.0, 0.0, 1.0)).all():
        raise DataError(f"{src}: direction must be -1, 0 or +1 per load point, one per moment_nm")
    return AnkleData(moment=moment, angle=angle, direction=direction.astype(int), source=src)


def read_shank(
    path: str | Path, *, max_angle_span_rad: float = 1.0, min_samples: int = 20, layout: CsvLayout | None = None
) -> ShankData:
    """Read and check a shank-release dataset (Sect. 2.4): one or more trials.

    In a CSV the ``trial`` column groups the rows into trials; in HDF5 each subgroup of ``/trials`` is one.
    Without a release time, a trial's first sample is taken as the release.  Without a direction (always
    so for CSV), it is +1 when the first angle after the release lies above the trial's median angle, else -1.

    Parameters
    ----------
    path : str or Path
        A CSV (``.csv``/``.txt``: see ``layout``) or an HDF5 ``shank-release`` dataset.
    max_angle_span_rad : float
        A trial's ``angle_rad`` spanning more than this is taken for degrees, rad.
    min_samples : int
        The fewest samples accepted per trial.
    layout : CsvLayout, optional
        A CSV's column names, units and delimiter (default: the canonical ones).
    """
    p = Path(path)
    src = str(p)
    raw: list[tuple[str, Array, Array, float | None, int]] = []
    degrees = _degrees(layout, "angle", "angle") if _is_csv(p) else ""
    if _is_csv(p):
        cols = read_csv(p, "shank-release", layout)
        check_finite(src, "trial", cols["trial"])
        for k in np.unique(cols["trial"]):
            sel = cols["trial"] == k
            rel = cols["release_time_s"][sel][0] if "release_time_s" in cols else None
            ang = cols["angle_rad"][sel]
            raw.append((f"{int(k)}", cols["t_s"][sel], ang, rel, 0))
    else:
        with _dataset(p, "shank-release") as fh:
            if "trials" not in fh or len(fh["trials"]) == 0:
                raise DataError(f"{p}: missing group /trials (one subgroup per release trial)")
            for name in sorted(fh["trials"], key=lambda s: (len(s), s)):
                g = fh["trials"][name]
                for d in ("t_s", "angle_rad"):
                    if d not in g:
                        raise DataError(f"{p}: missing dataset /trials/{name}/{d}")
                rel = g.attrs.get("release_time_s")
                raw.append(
                    (
                        name,
                        np.asarray(g["t_s"][()], dtype=float),
                        np.asarray(g["angle_rad"][()], dtype=float),
                        float(rel) if rel is not None else None,
                        int(g.attrs.get("direction", 0)),
                    )
                )
    trials = []
    for name, t, ang, rel, direction in raw:
        # a label is the file's text: one of 300 digits (a mangled number) would fill the error line
        where = f"trial {name if len(str(name)) <= 40 else str(name)[:37] + '...'}"
        if t.shape != ang.shape or t.ndim != 1:
            raise DataError(f"{src}: {where}: t_s {t.shape} and angle_rad {ang.shape} must be 1-D of equal length")
        check_finite(src, f"{where} t_s", t)
        check_finite(src, f"{where} angle_rad", ang)
        check_count(src, where, t.size, min_samples, "for the smoothing spline")
        check_time(src, f"{where} t_s", t)
        check_time_scale(src, f"{where} t_s", t)
        check_radians(src, f"{where} angle_rad", ang, max_angle_span_rad, degrees)
        release = float(t[0]) if rel is None else rel
        if not math.isfinite(release):
            raise DataError(f"{src}: {where}: release_time_s is not finite")
        if direction == 0:
            direction = 1 if ang[t >= release][:1].mean() > np.median(ang) else -1
        trials.append(ShankTrial(name=name, t=t, angle=ang, release_time=release, direction=direction))
    return ShankData(trials=tuple(trials), source=src)


def read_thigh_torso(
    path: str | Path, *, max_angle_span_rad: float = math.pi, min_samples: int = 20, layout: CsvLayout | None = None
) -> ThighTorsoData:
    """Read and check a thigh-torso-excitation dataset (Sect. 2.5).

    Parameters
    ----------
    path : str or Path
        A CSV (``.csv``/``.txt``: see ``layout``) or an HDF5 ``thigh-torso-excitation``
        dataset (``/t_s`` (N,), ``/q_rad`` (N, 2), ``/u_nm`` (N, 2)).
    max_angle_span_rad : float
        A thigh or hip angle spanning more than this is taken for degrees, rad.
    min_samples : int
        The fewest samples accepted.
    layout : CsvLayout, optional
        A CSV's column names, units and delimiter (default: the canonical ones).
    """
    p = Path(path)
    src = str(p)
    if _is_csv(p):
        cols = read_csv(p, "thigh-torso-excitation", layout)
        t = cols["t_s"]
        q = np.stack([cols["thigh_rad"], cols["hip_rad"]], axis=-1)
        u = np.stack([cols["knee_torque_nm"], cols["hip_torque_nm"]], axis=-1)
    else:
        with _dataset(p, "thigh-torso-excitation") as fh:
            t = _h5_array(p, fh, "t_s")
            q = _h5_array(p, fh, "q_rad")
            u = _h5_array(p, fh, "u_nm")
    if t.ndim != 1 or q.shape != (t.size, 2) or u.shape != (t.size, 2):
        raise DataError(f"{src}: expected t_s (N,), q_rad (N, 2), u_nm (N, 2); got {t.shape}, {q.shape}, {u.shape}")
    check_finite(src, "t_s", t)
    check_finite(src, "q_rad", q)
    check_finite(src, "u_nm", u)
    check_count(src, "thigh-torso-excitation", t.size, min_samples, "for the smoothing spline")
    check_time(src, "t_s", t)
    check_time_scale(src, "t_s", t)
    csv = _is_csv(p)
    check_radians(
        src,
        "thigh angle (q_rad[:, 0])",
        q[:, 0],
        max_angle_span_rad,
        _degrees(layout, "thigh", "thigh", "hip") if csv else "",
    )
    check_radians(
        src,
        "hip angle (q_rad[:, 1])",
        q[:, 1],
        max_angle_span_rad,
        _degrees(layout, "hip", "thigh", "hip") if csv else "",
    )
    return ThighTorsoData(t=t, q=q, u=u, source=src)


def read_dataset(path: str | Path) -> AnkleData | ShankData | ThighTorsoData:
    """Read an ``orthosis/dataset`` artefact by its ``experiment`` attribute, with the default checks.

    Parameters
    ----------
    path : str or Path
        An HDF5 dataset written by ``run-rig`` (or by hand, in the same layout).
    """
    with artefacts.open_h5(path, DATASET_KIND) as fh:
        experiment = str(fh.attrs.get("experiment", ""))
    if experiment == "ankle-load":
        return read_ankle(path)
    if experiment == "shank-release":
        return read_shank(path)
    if experiment == "thigh-torso-excitation":
        return read_thigh_torso(path)
    raise DataError(f"{path}: experiment {experiment!r}: expected one of {', '.join(EXPERIMENTS)}")
