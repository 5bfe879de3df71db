"""The ZMP claim of Sect. 4.2 against five hypotheses: the report section (maps from ``make reproduce``).

The paper says the ZMP criterion held in every LQR cell and failed for the MBC only with a flexed
knee and a straight or extended hip (bottom left of Fig. 11), nearly always where the knee also
hyperextended.  Each hypothesis is a viability option (docs/zmp_hypotheses.md), run for both
controllers into ``zmp_<name>_<mbc|lqr>.h5`` (the list is the results manifest's,
:mod:`orthosis_cli.report.manifest`); :func:`judge` measures the description on a pair of maps.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from orthosis_cli.report import manifest

#: the share of the MBC's ZMP-exit cells that must lie bottom left for "only there"
ONLY_THERE = 0.9


@dataclass(frozen=True)
class Verdict:
    """The paper's description measured on one hypothesis's MBC and LQR maps (shares of the cells)."""

    lqr_zmp: float
    mbc_zmp: float
    mbc_zmp_bottom_left: float
    mbc_zmp_also_hyper: float
    mbc_hyper: float
    lqr_hyper: float
    destabilised: float

    @property
    def reproduces(self) -> bool:
        """LQR never leaves the support, the MBC does and only bottom left, and nothing destabilises."""
        return (
            self.lqr_zmp == 0.0
            and self.mbc_zmp > 0.0
            and self.mbc_zmp_bottom_left >= ONLY_THERE
            and self.destabilised == 0.0
        )


def judge(mbc: Path, lqr: Path) -> Verdict:
    """Measure the description of Sect. 4.2 on an MBC and an LQR viability map.

    *Bottom left*: knee flexed beyond the middle of the grid's knee range, hip at or below 0 deg.

    Parameters
    ----------
    mbc, lqr : Path
        The two viability artefacts.
    """
    from orthosis_cli.sim.viability import BOTH, DESTABILISED, HYPER, ZMP_EXIT
    from orthosis_cli.sim.viability_store import read_map

    mm, ml = read_map(mbc), read_map(lqr)
    K, H = np.meshgrid(mm.knee_deg, mm.hip_deg)
    o = mm.outcome
    z = (o == ZMP_EXIT) | (o == BOTH)
    bl = (0.5 * (mm.knee_deg.min() + mm.knee_deg.max()) > K) & (H <= 0.0)
    nz = max(int(z.sum()), 1)
    ol = ml.outcome
    return Verdict(
        lqr_zmp=float(((ol == ZMP_EXIT) | (ol == BOTH)).mean()),
        mbc_zmp=float(z.mean()),
        mbc_zmp_bottom_left=float((z & bl).sum() / nz) if z.any() else 0.0,
        mbc_zmp_also_hyper=float((o == BOTH).sum() / nz) if z.any() else 0.0,
        mbc_hyper=float(((o == HYPER) | (o == BOTH)).mean()),
        lqr_hyper=float(((ol == HYPER) | (ol == BOTH)).mean()),
        destabilised=float(max((o == DESTABILISED).mean(), (ol == DESTABILISED).mean())),
    )


def section(out: Path) -> list[str]:
    """The report section: one row per hypothesis found in ``out`` and which reproduces Sect. 4.2.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    rows, hits, found = [], [], {}
    m = manifest.load(out)
    hypotheses = m.hypotheses()
    for name, h in hypotheses.items():
        label, sets = h.what, " ".join(h.sets)
        fm, fl = (m.path(out, "zmp_map", hypothesis=name, controller=c) for c in ("mbc", "lqr"))
        if not (fm.exists() and fl.exists()):
            continue
        v = found[name] = judge(fm, fl)
        if v.reproduces:
            hits.append(label)
        opt = f"`{sets}`" if sets else "-"
        rows.append(
            f"| {label} | {opt} | {100 * v.lqr_zmp:.1f}% | {100 * v.mbc_zmp:.1f}% | "
            f"{100 * v.mbc_zmp_bottom_left:.0f}% | "
            f"{100 * v.mbc_zmp_also_hyper:.0f}% | {100 * v.mbc_hyper:.1f}% / {100 * v.lqr_hyper:.1f}% | "
            f"{100 * v.destabilised:.1f}% | {'yes' if v.reproduces else 'no'} |"
        )
    if not rows:
        return []
    return [
        "",
        "## The ZMP claim of Sect. 4.2 against five hypotheses (`viability` options, docs/zmp_hypotheses.md)",
        "",
        "Paper: the ZMP stayed inside the support in every LQR cell; for the MBC it left only with a flexed knee "
        "and a straight or extended hip (bottom left: knee beyond the middle of the grid's range, hip at or below "
        f"0 deg), nearly all of it within the hyperextending cells; no cell destabilised. A row reproduces this when "
        f"no LQR cell leaves, some MBC cells do with at least {100 * ONLY_THERE:.0f}% of them bottom left, and none "
        "destabilises. Same model and controllers (Eq. 22, Eq. 25) as the default maps.",
        "",
        "| hypothesis | viability options | LQR cells with a ZMP exit | MBC cells with a ZMP exit | MBC exits bottom "
        "left | MBC exits also hyperextending | hyperextend MBC / LQR | destabilised | reproduces |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        *rows,
        "",
        ("Reproduces the paper's description: " + "; ".join(hits) + ".")
        if hits
        else "None of these reproduces the paper's description." + _closest(found, hypotheses),
    ]


def _closest(found: dict[str, Verdict], hypotheses: dict[str, manifest.Hypothesis]) -> str:
    """Which hypothesis comes nearest for the LQR, and whether the vertical-reaction threshold mattered."""
    stable = [n for n in found if found[n].destabilised == 0.0]
    if not stable:
        return ""
    best = min(stable, key=lambda n: found[n].lqr_zmp)
    text = (
        f" Fewest LQR exits without destabilising cells: {hypotheses[best].what} "
        f"({100 * found[best].lqr_zmp:.1f}% of the LQR cells)."
    )
    if "d" in found and "base" in found:
        removed = found["base"].lqr_zmp - found["d"].lqr_zmp
        text += (
            f" Judging the ZMP only while the feet carry more than 60 N removes {100 * removed:.1f}% of the LQR "
            "cells' exits: they happen while the feet still carry most of the weight, not where they unload."
        )
    return text
