"""Noise sweep: how the identified parameters degrade as the sensor noise grows.

The three identification experiments are recorded on the virtual rig
(:func:`orthosis_cli.rig.identification.record`, the ``run-rig`` code path) with
the identification truth and every random noise level of the sensors and
instruments multiplied by ``scale`` (:func:`~orthosis_cli.rig.identification.scale_noise`),
for a few seeds.  The three identifications are run with the shipped configs
(the shank on the ankle identified at the same noise level).  The result is the
error of every estimate against the rig's truth: relative, absolute in rad for
the ankle angles; NaN where the identification refused the data (too
ill-conditioned: the point where the noise breaks the fit).

The same seed draws the same standard normal numbers at every scale, so along
one seed the noise is scaled, not re-drawn.

``orthosis noise-sweep --model configs/paper/model.yaml`` prints the table
(the experiments of ``configs/rig/rig.yaml``, shortened by ``--short``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from orthosis_cli.config import load
from orthosis_cli.errors import ConfigError, DataError
from orthosis_cli.identify import ankle, shank, thigh_torso
from orthosis_cli.identify.data import AnkleData, ShankData, ThighTorsoData
from orthosis_cli.identify.params import AnkleParams
from orthosis_cli.jobs import JobResult
from orthosis_cli.model import Model
from orthosis_cli.model.io import load_model
from orthosis_cli.rig import identification as rid
from orthosis_cli.rig.config import AnkleLoadConfig, RigConfig, ShankReleaseConfig, ThighTorsoConfig, Truth

ANGLE_NAMES = ("theta_p_rad", "theta_d_rad", "theta_0_rad", "beta_rad")
DEFAULT_SCALES = (0.25, 0.5, 1.0, 2.0, 4.0)
DEFAULT_SEEDS = (1, 2, 3)


@dataclasses.dataclass(frozen=True)
class SweepRow:
    """One (scale, seed) of the sweep: every estimate's error and each fit's RMS torque residual.

    ``rms`` is keyed ``ankle``, ``shank``, ``knee`` and ``hip`` (Nm); NaN marks a fit that was refused.
    """

    scale: float
    seed: int
    #: parameter name -> relative error (absolute error in rad for ankle angles)
    errors: dict[str, float]
    rms: dict[str, float]


def _err(name: str, est: float, truth: float) -> float:
    return abs(est - truth) if name in ANGLE_NAMES else abs(est / truth - 1)


def short_experiments(cfg: RigConfig) -> RigConfig:
    """Shortened identification experiments (a few seconds each on the rig), for tests and quick sweeps.

    The thigh-torso excitation keeps about the paper's frequencies (0.375 and
    0.25 Hz: 3 and 2 cycles in one 8 s period; faster ones near the hanging
    pendulum's modes trip the speed guard); the ankle has 12 load levels per direction.

    Parameters
    ----------
    cfg : RigConfig
        The rig config whose experiments are replaced; everything else is kept.
    """
    ex = cfg.experiments
    return dataclasses.replace(
        cfg,
        experiments=dataclasses.replace(
            ex,
            ankle_load=AnkleLoadConfig(max_moment_nm=8.0, steps=12, ramp_s=0.1, hold_s=0.2, average_s=0.1),
            shank_release=dataclasses.replace(ShankReleaseConfig(), ramp_s=0.2, hold_s=0.3, record_s=0.8),
            thigh_torso_excitation=dataclasses.replace(
                ThighTorsoConfig(), period_s=8.0, periods=1, knee_cycles=3, hip_cycles=2
            ),
        ),
    )


def run(
    model: Model,
    scales: Sequence[float],
    seeds: Sequence[int],
    *,
    cfg: RigConfig,
    truth: Truth,
    configs: tuple[ankle.AnkleIdentConfig, shank.ShankIdentConfig, thigh_torso.ThighTorsoIdentConfig] | None = None,
) -> list[SweepRow]:
    """Record and identify at every (scale, seed); ``truth`` is made the identification truth first.

    Parameters
    ----------
    model : Model
        The model the rig's device stands for; with ``truth``, it gives the true parameters.
    scales : sequence of float
        Multipliers of every random noise level.
    seeds : sequence of int
        The rig seeds run at each scale.
    cfg : RigConfig
        The rig config (its experiments; the seed is replaced).
    truth : Truth
        The device's ground truth.
    configs : tuple of (AnkleIdentConfig, ShankIdentConfig, ThighTorsoIdentConfig), optional
        The identification configs; by default the defaults, with the shank's mass moment of the truth's
        fixture and thigh-torso smoothing 0.9999.
    """
    truth = rid.identification_truth(truth)
    a_cfg, s_cfg, t_cfg = configs or (
        ankle.AnkleIdentConfig(),
        shank.ShankIdentConfig(mass_moment_kg_m=truth.fixture.shank_mass_moment_kg_m),
        thigh_torso.ThighTorsoIdentConfig(smoothing_p=0.9999),
    )
    t_ank = rid.truth_ankle(model, truth)
    t_sh = rid.truth_shank(model, truth)
    t_tt = rid.truth_thigh_torso(model, truth)
    rows = []
    for scale in scales:
        tr = rid.scale_noise(truth, scale)
        for seed in seeds:
            c = dataclasses.replace(cfg, seed=seed)
            errors: dict[str, float] = {}
            rms: dict[str, float] = {}
            ad = rid.record(model, "ankle-load", c, tr)
            assert isinstance(ad, AnkleData)
            a: AnkleParams | None = None
            try:
                a = ankle.identify(ad, a_cfg).params
                errors.update({n: _err(n, getattr(a, n), getattr(t_ank, n)) for n in ankle.NAMES})
                rms["ankle"] = float(a.rms_nm or 0.0)
            except DataError:  # refused (too ill-conditioned): the noise broke this fit
                errors.update(dict.fromkeys(ankle.NAMES, math.nan))
                rms["ankle"] = math.nan
            sd = rid.record(model, "shank-release", c, tr)
            assert isinstance(sd, ShankData)
            try:
                if a is None:
                    raise DataError("no ankle model")
                s = shank.identify(sd, a, s_cfg).params
                errors.update({n: _err(n, getattr(s, n), getattr(t_sh, n)) for n in shank.NAMES[1:]})
                rms["shank"] = float(s.rms_nm or 0.0)
            except DataError:
                errors.update(dict.fromkeys(shank.NAMES[1:], math.nan))
                rms["shank"] = math.nan
            td = rid.record(model, "thigh-torso-excitation", c, tr)
            assert isinstance(td, ThighTorsoData)
            try:
                tt = thigh_torso.identify(td, t_cfg).params
                errors.update({n: _err(n, getattr(tt, n), getattr(t_tt, n)) for n in thigh_torso.NAMES})
                rms["knee"], rms["hip"] = (float(v) for v in (tt.rms_nm or [0.0, 0.0]))
            except DataError:
                errors.update(dict.fromkeys(thigh_torso.NAMES, math.nan))
                rms["knee"] = rms["hip"] = math.nan
            rows.append(SweepRow(scale=scale, seed=seed, errors=errors, rms=rms))
    return rows


def worst_by_scale(rows: Sequence[SweepRow]) -> dict[float, dict[str, float]]:
    """For each noise scale, the worst error over seeds of every parameter (NaN: a fit was refused).

    Parameters
    ----------
    rows : sequence of SweepRow
        What :func:`run` returns.
    """
    out: dict[float, dict[str, float]] = {}
    for r in rows:
        cur = out.setdefault(r.scale, {})
        for k, v in r.errors.items():
            old = cur.get(k, 0.0)
            cur[k] = math.nan if math.isnan(v) or math.isnan(old) else max(old, v)
    return out


def format_table(rows: Sequence[SweepRow]) -> str:
    """The worst error over seeds of every parameter at every scale, and the median RMS errors.

    Parameters
    ----------
    rows : sequence of SweepRow
        What :func:`run` returns.
    """
    worst = worst_by_scale(rows)
    scales = sorted(worst)
    names = list(worst[scales[0]])
    lines = ["worst error over seeds (relative; ankle angles: absolute rad)", ""]
    lines.append(f"{'parameter':30s}" + "".join(f"{'x' + format(s, 'g'):>10s}" for s in scales))
    for n in names:
        cells = "".join(f"{worst[s][n]:>10.4f}" if n in ANGLE_NAMES else f"{100 * worst[s][n]:>9.2f}%" for s in scales)
        lines.append(f"{n:30s}" + cells)
    for key in ("ankle", "shank", "knee", "hip"):
        med = [float(np.median([r.rms[key] for r in rows if r.scale == s])) for s in scales]
        lines.append(f"{'RMS ' + key + ' (Nm)':30s}" + "".join(f"{v:>10.4f}" for v in med))
    return "\n".join(lines)


def run_job(
    model: Path,
    config: Path | None = None,
    truth: Path | None = None,
    *,
    scales: Sequence[float] = DEFAULT_SCALES,
    seeds: Sequence[int] = DEFAULT_SEEDS,
    short: bool = False,
) -> JobResult:
    """The sweep as ``orthosis noise-sweep`` runs it: the worst error by scale, as a table and as JSON.

    Parameters
    ----------
    model : Path
        The model the rig's device stands for.
    config, truth : Path, optional
        The rig config and truth (defaults: the built-in ones, as shipped in configs/rig/).
    scales : sequence of float
        Noise multipliers.
    seeds : sequence of int
        Seeds per scale.
    short : bool
        Shortened experiments (:func:`short_experiments`).
    """

    if not scales or any(not (math.isfinite(s) and s >= 0) for s in scales):
        raise ConfigError(f"--scales: expected non-negative numbers, got {list(scales)}")
    m = load_model(model)
    cfg = load(RigConfig, config, [])
    tr = load(Truth, truth, [], ignore=("kind", "schema_version"))
    if short:
        cfg = short_experiments(cfg)
    rows = run(m, scales, seeds, cfg=cfg, truth=tr)
    worst = worst_by_scale(rows)
    summary = {
        "worst_error_by_scale": {format(k, "g"): v for k, v in worst.items()},
        "rows": [dataclasses.asdict(r) for r in rows],
    }
    return JobResult(summary=summary, lines=format_table(rows).split("\n"))
