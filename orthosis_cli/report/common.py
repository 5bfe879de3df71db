"""What several report sections read: JSON summaries, a viability map's shares, the starts a controller stands up."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from orthosis_cli.model import actuators
from orthosis_cli.sim.verdict import Outcome, SavableOutcome


def json_of(out: Path, name: str) -> dict[str, Any] | None:
    """The ``--json`` summary ``NAME.json`` of a results folder, None when the step did not run.

    Parameters
    ----------
    out : Path
        The results folder.
    name : str
        The summary's name without ``.json``.
    """
    f = out / f"{name}.json"
    return json.loads(f.read_text()) if f.exists() else None


def ms(v: float | None) -> str:
    """A settling time in seconds, or "not settled".

    Parameters
    ----------
    v : float, optional
        The settling time, s; None when the run did not settle.
    """
    return "not settled" if v is None else f"{v:.2f} s"


def wall_time(seconds: float | None, fmt: str = ".1f") -> str:
    """A measured wall time as the report shows it (``"12.3 s"``); ``"not recorded"`` in a reproducible run.

    The wall times come from the steps' ``--json`` summaries, which keep what each run measured; with
    ``SOURCE_DATE_EPOCH`` set the report leaves them out, so that it is the same on every run
    (:func:`orthosis_cli.artefacts.reproducible`).

    Parameters
    ----------
    seconds : float, optional
        The measured time, s; None when the summary has none.
    fmt : str
        Its format specification.
    """
    from orthosis_cli.artefacts import reproducible

    if reproducible() or seconds is None:
        return "not recorded"
    return f"{seconds:{fmt}} s"


#: the actuators' short-duration torque (Sect. 2): the limit "within the limit" means in every section
TORQUE_LIMIT_NM = actuators.PEAK_TORQUE_NM


def map_fractions(path: Path, limit: float = TORQUE_LIMIT_NM) -> dict[str, float] | None:
    """Viable share of a viability map, and viable with every peak torque within ``limit``.

    Parameters
    ----------
    path : Path
        A viability map; None is returned when it does not exist.
    limit : float
        The torque limit, N m.
    """
    if not path.exists():
        return None
    from orthosis_cli.sim.viability_store import read_map

    m = read_map(path)
    viable = m.outcome == Outcome.VIABLE
    within = viable & (m.maps["peak_torque_nm"] <= limit)
    return {"viable": float(viable.mean()), "within": float(within.mean()), "cells": float(viable.size)}


def possible(map_path: Path, savable_path: Path, limit: float = TORQUE_LIMIT_NM) -> dict[str, Any]:
    """A controller's fraction of the possible: of a savable map's savable starts, those its map stands up.

    Parameters
    ----------
    map_path : Path
        The controller's viability map, on the savable map's grid.
    savable_path : Path
        The savable map.
    limit : float
        The torque limit, N m (:func:`stood_up`).
    """
    from orthosis_cli.errors import ArtefactError
    from orthosis_cli.savable.store import read_savable
    from orthosis_cli.sim.viability_store import read_map

    saved = stood_up(map_path, limit)
    grid = read_map(map_path)
    sav = read_savable(savable_path)
    savable = sav.outcome == SavableOutcome.SAVABLE
    same = savable.shape == saved.shape and all(
        np.allclose(a, b, rtol=0, atol=1e-9) for a, b in ((grid.knee_deg, sav.knee_deg), (grid.hip_deg, sav.hip_deg))
    )
    if not same:
        raise ArtefactError(f"{map_path}: not on {savable_path}'s grid ({saved.shape} against {savable.shape})")
    lost = np.argwhere(savable & ~saved)
    return {
        "savable": int(savable.sum()),
        "stood_up": int((saved & savable).sum()),
        "possible": float((saved & savable).sum() / max(1, savable.sum())),
        "stood_up_not_savable": int((saved & ~savable).sum()),
        "lost_knee_hip_deg": [[float(sav.knee_deg[j]), float(sav.hip_deg[i])] for i, j in lost],
    }


def dominant_failure(path: Path) -> str:
    """The most frequent failure of a map's cells and where on the map it sits.

    Parameters
    ----------
    path : Path
        A viability map.
    """
    from orthosis_cli.sim.verdict import FAILURES, OUTCOME_NAMES
    from orthosis_cli.sim.viability_store import read_map

    m = read_map(path)
    codes, counts = np.unique(m.outcome[np.isin(m.outcome, FAILURES)], return_counts=True)
    if codes.size == 0:
        return "none"
    c = int(codes[np.argmax(counts)])
    K, H = np.meshgrid(m.knee_deg, m.hip_deg)
    sel = m.outcome == c
    return (
        f"{OUTCOME_NAMES[c]} ({100 * counts.max() / m.outcome.size:.0f}% of the cells; knee "
        f"{K[sel].min():.0f}..{K[sel].max():.0f} deg, median hip {np.median(H[sel]):.0f} deg)"
    )


def stood_up(path: Path, limit: float = TORQUE_LIMIT_NM) -> Any:
    """Cells of a viability map a controller stands up: viable, settled, peak torque within ``limit``.

    Parameters
    ----------
    path : Path
        A viability map.
    limit : float
        The torque limit, N m.
    """
    from orthosis_cli.sim.viability_store import read_map

    m = read_map(path)
    return (m.outcome == Outcome.VIABLE) & np.isfinite(m.maps["settling_time_s"]) & (m.maps["peak_torque_nm"] <= limit)
