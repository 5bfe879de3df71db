"""Noise sweep: how the identified parameters degrade as the sensor noise grows.

Each experiment is simulated once; its measurement is then repeated with every
noise level of the generator multiplied by ``scale`` and a few seeds, and the three
identifications are run with the shipped configs (the shank on the ankle identified
from the same noise level).  The result is the relative error of every estimate
against the truth (absolute error in rad for the ankle angles).

``python -m orthosis_cli.identify.sweep --model configs/paper/model.yaml`` prints the table.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from orthosis_cli.identify import ankle, shank, synthetic, thigh_torso
from orthosis_cli.identify.data import AnkleData, ShankData, ShankTrial, ThighTorsoData
from orthosis_cli.model import Model

ANGLE_NAMES = ("theta_p_rad", "theta_d_rad", "theta_0_rad", "beta_rad")


@dataclasses.dataclass(frozen=True)
class SweepRow:
    scale: float
    seed: int
    #: parameter name -> relative error (absolute error in rad for ankle angles)
    errors: dict[str, float]
    rms: dict[str, float]


def _err(name: str, est: float, truth: float) -> float:
    return abs(est - truth) if name in ANGLE_NAMES else abs(est / truth - 1)


def run(
    model: Model,
    scales: Sequence[float],
    seeds: Sequence[int],
    *,
    configs: tuple[ankle.AnkleIdentConfig, shank.ShankIdentConfig, thigh_torso.ThighTorsoIdentConfig] | None = None,
    experiments: synthetic.SyntheticConfig = synthetic.SyntheticConfig(),
) -> list[SweepRow]:
    a_cfg, s_cfg, t_cfg = configs or (
        ankle.AnkleIdentConfig(),
        shank.ShankIdentConfig(mass_moment_kg_m=synthetic.truth_shank(model).mass_moment_kg_m),
        thigh_torso.ThighTorsoIdentConfig(smoothing_p=0.9999),
    )
    t_ank, t_sh, t_tt = synthetic.truth_ankle(model), synthetic.truth_shank(model), synthetic.truth_thigh_torso(model)
    sh_motion = synthetic.shank_motion(model, experiments.shank)
    tt_motion = synthetic.thigh_torso_motion(model, experiments.thigh_torso)
    rows = []
    for scale in scales:
        for seed in seeds:
            errors: dict[str, float] = {}
            rms: dict[str, float] = {}
            d = synthetic.ankle_load(model, experiments.ankle, seed, scale)
            a = ankle.identify(AnkleData(d["moment_nm"], d["angle_rad"], d["direction"], "sweep"), a_cfg).params
            errors.update({n: _err(n, getattr(a, n), getattr(t_ank, n)) for n in ankle.NAMES})
            rms["ankle"] = float(a.rms_nm or 0.0)
            trials = synthetic.shank_measure(experiments.shank, sh_motion, seed, scale)
            sd = ShankData(
                tuple(
                    ShankTrial(str(i), tr["t_s"], tr["angle_rad"], tr["release_time_s"], tr["direction"])
                    for i, tr in enumerate(trials)
                ),
                "sweep",
            )
            s = shank.identify(sd, a, s_cfg).params
            errors.update({n: _err(n, getattr(s, n), getattr(t_sh, n)) for n in shank.NAMES[1:]})
            rms["shank"] = float(s.rms_nm or 0.0)
            m = synthetic.thigh_torso_measure(model, experiments.thigh_torso, tt_motion, seed, scale)
            tt = thigh_torso.identify(ThighTorsoData(m["t_s"], m["q_rad"], m["u_nm"], "sweep"), t_cfg).params
            errors.update({n: _err(n, getattr(tt, n), getattr(t_tt, n)) for n in thigh_torso.NAMES})
            rms["knee"], rms["hip"] = (float(v) for v in (tt.rms_nm or [0.0, 0.0]))
            rows.append(SweepRow(scale=scale, seed=seed, errors=errors, rms=rms))
    return rows


def worst_by_scale(rows: Sequence[SweepRow]) -> dict[float, dict[str, float]]:
    """For each noise scale, the worst error over seeds of every parameter."""
    out: dict[float, dict[str, float]] = {}
    for r in rows:
        cur = out.setdefault(r.scale, {})
        for k, v in r.errors.items():
            cur[k] = max(cur.get(k, 0.0), v)
    return out


def format_table(rows: Sequence[SweepRow]) -> str:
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


def main(argv: list[str] | None = None) -> int:
    from orthosis_cli.api import load_model

    ap = argparse.ArgumentParser(prog="python -m orthosis_cli.identify.sweep", description=__doc__.split("\n")[0])
    ap.add_argument("--model", required=True, type=Path)
    ap.add_argument("--scales", type=float, nargs="+", default=[0.25, 0.5, 1.0, 2.0, 4.0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--periods", type=int, default=4, help="thigh-torso excitation periods of 30 s")
    args = ap.parse_args(argv)
    model = load_model(args.model)
    exps = synthetic.SyntheticConfig()
    exps = dataclasses.replace(exps, thigh_torso=dataclasses.replace(exps.thigh_torso, periods=args.periods))
    print(format_table(run(model, args.scales, args.seeds, experiments=exps)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
