r"""Synthetic identification datasets from a known model (Sect. 2.3-2.5 experiments).

The three experiments of the paper are simulated with the project's own model as
the truth, then measured through simple sensor models (white noise, quantisation)
with a fixed seed.  The files follow the dataset layout that the rig writes, so
the ``identify-*`` commands cannot tell them apart from rig or lab data.

* ``ankle-load`` (Sect. 2.3): static.  For each applied moment :math:`M` the
  settled foot angle solves :math:`M = M_a(\theta) + g\,m_1x_1\cos q_1`
  (the shank's own weight is included: it is tiny, as in the paper).
* ``shank-release`` (Sect. 2.4): the foot-shank single pendulum of Eq. 9,
  :math:`(I_1 + m_1x_1^2)\ddot q_1 = -M_a(\theta) - g\,m_1x_1\cos q_1 - d(q_1)\dot q_1 + w(t)`,
  held by a cable moment and released; :math:`w` is a short pulse right after the
  cut standing in for the experimenter's hand (the reason the paper trims those samples).
* ``thigh-torso-excitation`` (Sect. 2.5): the upside-down double pendulum of
  Eq. 10 (the triple pendulum's knee and hip rows with the shank fixed; the thigh
  hangs about :math:`-\pi/2`), driven by the paper's excitation: knee 6.0 Nm at 11
  cycles per 30 s, hip 2.5 Nm at 10 cycles per 30 s starting out of phase, four
  30 s periods.  The recorded torque carries the bias :math:`b` and noise.

The truth is stored in the root attribute ``truth_yaml`` (for tests and reports
only; the identify commands never read it).  Run as
``python -m orthosis_cli.identify.synthetic --model configs/paper/model.yaml --out-dir datasets``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from orthosis_cli.config import dump_yaml, non_negative, positive, require
from orthosis_cli.identify.params import AnkleParams, ShankParams, ThighTorsoParams
from orthosis_cli.model import Model
from orthosis_cli.model.ankle import moment as ankle_moment
from orthosis_cli.model.ankle import smooth_sign
from orthosis_cli.model.friction import ankle_damping_coefficient

Array = NDArray[Any]

DATASET_KIND = "orthosis/dataset"


@dataclass(frozen=True)
class AnkleExperiment:
    """Stepwise loading in both directions; each point is the settled angle."""

    step_nm: float = 0.125
    max_dorsi_nm: float = 12.0
    max_plantar_nm: float = 8.0
    #: load-cell / lever-arm uncertainty of the applied moment
    moment_noise_nm: float = 0.12
    #: IMU noise of the settled angle
    angle_noise_rad: float = 0.0007

    def __post_init__(self) -> None:
        positive(self.step_nm, "step_nm")
        positive(self.max_dorsi_nm, "max_dorsi_nm")
        positive(self.max_plantar_nm, "max_plantar_nm")
        non_negative(self.moment_noise_nm, "moment_noise_nm")
        non_negative(self.angle_noise_rad, "angle_noise_rad")


@dataclass(frozen=True)
class ShankExperiment:
    """Cable-held initial angle, then a cut; the IMU records the free response."""

    sample_rate_hz: float = 1000.0
    #: cable moments holding the initial angle: one trial each (dorsiflexion > 0)
    hold_moments_nm: list[float] = field(default_factory=lambda: [3.0, -2.0])
    before_release_s: float = 0.2
    after_release_s: float = 2.5
    #: the experimenter's interaction at the cut: a half-sine torque pulse
    disturbance_nm: float = 0.5
    disturbance_s: float = 0.025
    #: width of the sigmoid that blends d_ap into d_ad at q_r: the real switch is sharp (Eq. 9); a
    #: narrow blend keeps the integrator's steps regular
    damping_switch_width_rad: float = 1.0e-4
    angle_noise_rad: float = 0.0001
    quantisation_rad: float = 1.0e-5

    def __post_init__(self) -> None:
        positive(self.sample_rate_hz, "sample_rate_hz")
        require(len(self.hold_moments_nm) >= 1, "hold_moments_nm", "at least one trial")
        non_negative(self.before_release_s, "before_release_s")
        positive(self.after_release_s, "after_release_s")
        non_negative(self.disturbance_nm, "disturbance_nm")
        positive(self.disturbance_s, "disturbance_s")
        positive(self.damping_switch_width_rad, "damping_switch_width_rad")
        non_negative(self.angle_noise_rad, "angle_noise_rad")
        non_negative(self.quantisation_rad, "quantisation_rad")


@dataclass(frozen=True)
class ThighTorsoExperiment:
    """Open-loop sinusoidal excitation of the upside-down thigh-torso (Fig. 6, 7)."""

    sample_rate_hz: float = 200.0
    knee_amplitude_nm: float = 6.0
    hip_amplitude_nm: float = 2.5
    knee_cycles: int = 11
    hip_cycles: int = 10
    period_s: float = 30.0
    periods: int = 4
    #: thigh angle from horizontal at which the fixture holds the shank (hanging thigh)
    hanging_thigh_rad: float = -math.pi / 2
    #: joint encoders: 17 bits per turn, plus a little electrical noise
    angle_noise_rad: float = 3.0e-5
    quantisation_rad: float = 2 * math.pi / 2**17
    #: torque sensing noise [knee, hip]
    torque_noise_nm: tuple[float, float] = (0.28, 0.25)

    def __post_init__(self) -> None:
        positive(self.sample_rate_hz, "sample_rate_hz")
        non_negative(self.knee_amplitude_nm, "knee_amplitude_nm")
        non_negative(self.hip_amplitude_nm, "hip_amplitude_nm")
        require(self.knee_cycles >= 1 and self.hip_cycles >= 1, "knee_cycles", "cycles must be >= 1")
        positive(self.period_s, "period_s")
        require(self.periods >= 1, "periods", "must be >= 1")
        non_negative(self.angle_noise_rad, "angle_noise_rad")
        non_negative(self.quantisation_rad, "quantisation_rad")
        for v in self.torque_noise_nm:
            non_negative(v, "torque_noise_nm")


@dataclass(frozen=True)
class SyntheticConfig:
    """All three experiments; ``noise_scale`` multiplies every noise level (for noise sweeps)."""

    seed: int = 6
    noise_scale: float = 1.0
    ankle: AnkleExperiment = AnkleExperiment()
    shank: ShankExperiment = ShankExperiment()
    thigh_torso: ThighTorsoExperiment = ThighTorsoExperiment()

    def __post_init__(self) -> None:
        non_negative(self.noise_scale, "noise_scale")


# -- truth ---------------------------------------------------------------------------------------


def truth_shank(model: Model) -> ShankParams:
    """Table 4 implied by the model through Eq. 11 (inverse)."""
    p = model.params
    m23 = p.assumptions.thigh_torso_mass_kg
    L1 = p.links.shank_length_m
    return ShankParams(
        mass_moment_kg_m=p.inertial.phi1_kg_m - m23 * L1,
        inertia_kg_m2=p.inertial.phi2_kg_m2 - m23 * L1**2,
        plantar_damping_nm_s_per_rad=p.friction.ankle_plantar_damping_nm_s_per_rad,
        dorsi_damping_nm_s_per_rad=p.friction.ankle_dorsi_damping_nm_s_per_rad,
        damping_threshold_rad=p.assumptions.ankle_damping_threshold_rad,
        description="truth (from the model via Eq. 11)",
    )


def truth_thigh_torso(model: Model) -> ThighTorsoParams:
    p = model.params
    fr = p.friction
    return ThighTorsoParams(
        thigh_mass_moment_kg_m=p.inertial.phi3_kg_m,
        thigh_inertia_kg_m2=p.inertial.phi4_kg_m2,
        trunk_mass_moment_kg_m=p.inertial.phi5_kg_m,
        trunk_inertia_kg_m2=p.inertial.phi6_kg_m2,
        knee_viscous_nm_s_per_rad=fr.knee_viscous_nm_s_per_rad,
        hip_viscous_nm_s_per_rad=fr.hip_viscous_nm_s_per_rad,
        knee_coulomb_nm=fr.knee_coulomb_nm,
        hip_coulomb_nm=fr.hip_coulomb_nm,
        knee_bias_nm=fr.knee_bias_nm,
        hip_bias_nm=fr.hip_bias_nm,
        description="truth (Table 6 entries of the model)",
    )


def truth_ankle(model: Model) -> AnkleParams:
    a = model.params.ankle_stiffness
    return AnkleParams(*a.as_tuple(), description="truth (Table 3 of the model)")


# -- experiments -----------------------------------------------------------------------------------


def _rng(seed: int, stream: int) -> np.random.Generator:
    return np.random.default_rng([seed, stream])


def _quantise(x: Array, step: float) -> Array:
    return np.round(x / step) * step if step > 0 else x


def _static_angle(model: Model, m1x1: float, applied_nm: float) -> float:
    """Settled foot angle under an applied moment: M = M_a(theta) + g m1x1 cos q1."""
    ank = model.ankle
    g = model.g

    def f(th: float) -> float:
        q1 = math.pi / 2 + th - ank.theta_star
        return float(ankle_moment(ank.params, th)) + g * m1x1 * math.cos(q1) - applied_nm

    return float(brentq(f, ank.theta_star - 1.0, ank.theta_star + 1.0, xtol=1e-14, rtol=1e-14))


def ankle_load(model: Model, exp: AnkleExperiment, seed: int, noise_scale: float = 1.0) -> dict[str, Array]:
    """Settled moment-angle pairs, dorsiflexion sweep (+1) then plantarflexion sweep (-1)."""
    m1x1 = truth_shank(model).mass_moment_kg_m
    dorsi = np.arange(0.0, exp.max_dorsi_nm + 1e-9, exp.step_nm)
    plantar = -np.arange(0.0, exp.max_plantar_nm + 1e-9, exp.step_nm)
    applied = np.concatenate([dorsi, plantar])
    direction = np.concatenate([np.ones(dorsi.size), -np.ones(plantar.size)]).astype(np.int8)
    theta = np.array([_static_angle(model, m1x1, float(m)) for m in applied])
    rng = _rng(seed, 1)
    moment = applied + noise_scale * exp.moment_noise_nm * rng.standard_normal(applied.size)
    angle = theta + noise_scale * exp.angle_noise_rad * rng.standard_normal(theta.size)
    return {"moment_nm": moment, "angle_rad": angle, "direction": direction}


def _shank_rhs(model: Model, sp: ShankParams, exp: ShankExperiment, release: float) -> Any:
    ank = model.ankle
    g = model.g
    fr = model.params.friction
    asm = dataclasses.replace(model.params.assumptions, ankle_damping_switch_width_rad=exp.damping_switch_width_rad)

    def rhs(t: float, x: Array) -> Array:
        q1, qd1 = x
        theta = q1 - math.pi / 2 + ank.theta_star
        d = float(ankle_damping_coefficient(fr, asm, q1))
        w = 0.0
        if release <= t < release + exp.disturbance_s:
            w = exp.disturbance_nm * math.sin(math.pi * (t - release) / exp.disturbance_s)
        torque = -float(ankle_moment(ank.params, theta)) - g * sp.mass_moment_kg_m * math.cos(q1) - d * qd1 + w
        return np.array([qd1, torque / sp.inertia_kg_m2])

    return rhs


def shank_motion(model: Model, exp: ShankExperiment) -> list[dict[str, Any]]:
    """Noise-free foot angle of each release trial; time starts at 0, the cut at ``before_release_s``."""
    sp = truth_shank(model)
    dt = 1.0 / exp.sample_rate_hz
    n_total = round((exp.before_release_s + exp.after_release_s) * exp.sample_rate_hz) + 1
    t = np.arange(n_total) * dt
    release = exp.before_release_s
    trials = []
    for hold in exp.hold_moments_nm:
        theta0 = _static_angle(model, sp.mass_moment_kg_m, hold)
        q10 = math.pi / 2 + theta0 - model.ankle.theta_star
        after = t >= release
        sol = solve_ivp(
            _shank_rhs(model, sp, exp, release),
            (release, float(t[-1])),
            [q10, 0.0],
            method="DOP853",
            t_eval=t[after],
            rtol=1e-11,
            atol=1e-13,
            max_step=exp.disturbance_s / 4,
        )
        if not sol.success:
            raise RuntimeError(f"shank simulation failed: {sol.message}")
        q1 = np.full(t.size, q10)
        q1[after] = sol.y[0]
        theta = q1 - math.pi / 2 + model.ankle.theta_star
        trials.append(
            {"t_s": t.copy(), "angle_rad": theta, "release_time_s": release, "direction": 1 if hold > 0 else -1}
        )
    return trials


def shank_measure(
    exp: ShankExperiment, motion: list[dict[str, Any]], seed: int, noise_scale: float = 1.0
) -> list[dict[str, Any]]:
    """What the IMU records of each trial: noisy, quantised angles."""
    rng = _rng(seed, 2)
    out = []
    for tr in motion:
        th = tr["angle_rad"]
        meas = _quantise(th + noise_scale * exp.angle_noise_rad * rng.standard_normal(th.size), exp.quantisation_rad)
        out.append({**tr, "angle_rad": meas})
    return out


def shank_release(model: Model, exp: ShankExperiment, seed: int, noise_scale: float = 1.0) -> list[dict[str, Any]]:
    """Simulate the release trials and measure them."""
    return shank_measure(exp, shank_motion(model, exp), seed, noise_scale)


def excitation(exp: ThighTorsoExperiment, t: Array) -> Array:
    """Applied [knee, hip] torque: two sines of 11 and 10 cycles per period, starting out of phase."""
    wk = 2 * math.pi * exp.knee_cycles / exp.period_s
    wh = 2 * math.pi * exp.hip_cycles / exp.period_s
    return np.stack([exp.knee_amplitude_nm * np.sin(wk * t), -exp.hip_amplitude_nm * np.sin(wh * t)], axis=-1)


def double_pendulum_accel(model: Model, q: Array, qd: Array, u: Array) -> Array:
    """Eq. 10's plant: the triple pendulum's knee/hip rows with the shank fixed (q = [thigh abs, hip])."""
    shank = math.pi / 2
    q3 = np.array([shank, q[0] - shank, q[1]])
    qd3 = np.array([0.0, qd[0], qd[1]])
    M = model.mass_matrix(q3)[1:, 1:]
    h = model.coriolis(q3, qd3)[1:]
    G = model.gravity(q3)[1:]
    fr = model.params.friction
    w = model.params.assumptions.sign_smoothing_rad_per_s
    # joint friction acts on the relative joint rates: knee rate = thigh rate (shank fixed), hip rate
    fric = np.array(
        [
            fr.knee_viscous_nm_s_per_rad * qd[0] + fr.knee_coulomb_nm * float(smooth_sign(qd[0], w)),
            fr.hip_viscous_nm_s_per_rad * qd[1] + fr.hip_coulomb_nm * float(smooth_sign(qd[1], w)),
        ]
    )
    return np.asarray(np.linalg.solve(M, u - h - G - fric))


def thigh_torso_motion(model: Model, exp: ThighTorsoExperiment) -> tuple[Array, Array, Array]:
    """Noise-free (t, q, u applied) of the excitation, from rest at the hanging equilibrium."""
    duration = exp.period_s * exp.periods
    n = round(duration * exp.sample_rate_hz)
    t = np.arange(n) / exp.sample_rate_hz

    def rhs(tt: float, x: Array) -> Array:
        u = excitation(exp, np.array(tt))
        return np.concatenate([x[2:], double_pendulum_accel(model, x[:2], x[2:], u)])

    sol = solve_ivp(
        rhs,
        (0.0, float(t[-1])),
        [exp.hanging_thigh_rad, 0.0, 0.0, 0.0],
        method="DOP853",
        t_eval=t,
        rtol=1e-10,
        atol=1e-12,
    )
    if not sol.success:
        raise RuntimeError(f"thigh-torso simulation failed: {sol.message}")
    return t, sol.y[:2].T, excitation(exp, t)


def thigh_torso_measure(
    model: Model,
    exp: ThighTorsoExperiment,
    motion: tuple[Array, Array, Array],
    seed: int,
    noise_scale: float = 1.0,
) -> dict[str, Array]:
    """What the sensors record of a motion: quantised noisy angles, biased noisy torques."""
    t, q, u_true = motion
    fr = model.params.friction
    rng = _rng(seed, 3)
    # Eq. 10: the measured torque carries the bias b on top of what moves the pendulum
    u_meas = u_true + np.array([fr.knee_bias_nm, fr.hip_bias_nm])
    u_meas = u_meas + noise_scale * np.asarray(exp.torque_noise_nm) * rng.standard_normal(u_meas.shape)
    q_meas = _quantise(q + noise_scale * exp.angle_noise_rad * rng.standard_normal(q.shape), exp.quantisation_rad)
    return {"t_s": t, "q_rad": q_meas, "u_nm": u_meas}


def thigh_torso_excitation(
    model: Model, exp: ThighTorsoExperiment, seed: int, noise_scale: float = 1.0
) -> dict[str, Array]:
    """Simulate the excitation and measure it."""
    return thigh_torso_measure(model, exp, thigh_torso_motion(model, exp), seed, noise_scale)


# -- files -------------------------------------------------------------------------------------------


def _write(
    path: Path, experiment: str, model_path: Path | None, cfg: SyntheticConfig, truth: Any, overwrite: bool
) -> Any:
    from orthosis_cli import artefacts

    prov = artefacts.Provenance.for_inputs(
        DATASET_KIND,
        [model_path],
        dump_yaml(cfg),
        seed=cfg.seed,
        experiment=experiment,
        truth_yaml=dump_yaml(truth),
        generator="orthosis_cli.identify.synthetic",
    )
    return artefacts.write_h5(path, prov, overwrite)


_COMP: dict[str, Any] = {"compression": "gzip", "compression_opts": 9, "shuffle": True}


def write_datasets(
    model: Model,
    cfg: SyntheticConfig,
    out_dir: str | Path,
    *,
    model_path: str | Path | None = None,
    overwrite: bool = False,
    experiments: tuple[str, ...] = ("ankle", "shank", "thigh_torso"),
) -> dict[str, Path]:
    """Write ankle_load.h5, shank_release.h5, thigh_torso_excitation.h5 into ``out_dir``."""
    out = Path(out_dir)
    mp = Path(model_path) if model_path is not None else None
    paths: dict[str, Path] = {}
    s = cfg.noise_scale
    if "ankle" in experiments:
        p = out / "ankle_load.h5"
        d = ankle_load(model, cfg.ankle, cfg.seed, s)
        with _write(p, "ankle-load", mp, cfg, truth_ankle(model), overwrite) as fh:
            for k, v in d.items():
                fh.create_dataset(k, data=v, **_COMP)
        paths["ankle"] = p
    if "shank" in experiments:
        p = out / "shank_release.h5"
        trials = shank_release(model, cfg.shank, cfg.seed, s)
        with _write(p, "shank-release", mp, cfg, truth_shank(model), overwrite) as fh:
            fh.attrs["sample_rate_hz"] = cfg.shank.sample_rate_hz
            for i, tr in enumerate(trials):
                g = fh.create_group(f"trials/{i}")
                g.create_dataset("t_s", data=tr["t_s"], **_COMP)
                g.create_dataset("angle_rad", data=tr["angle_rad"], **_COMP)
                g.attrs["release_time_s"] = tr["release_time_s"]
                g.attrs["direction"] = tr["direction"]
        paths["shank"] = p
    if "thigh_torso" in experiments:
        p = out / "thigh_torso_excitation.h5"
        d = thigh_torso_excitation(model, cfg.thigh_torso, cfg.seed, s)
        with _write(p, "thigh-torso-excitation", mp, cfg, truth_thigh_torso(model), overwrite) as fh:
            fh.attrs["sample_rate_hz"] = cfg.thigh_torso.sample_rate_hz
            for k, v in d.items():
                fh.create_dataset(k, data=v, **_COMP)
        paths["thigh_torso"] = p
    return paths


def main(argv: list[str] | None = None) -> int:
    from orthosis_cli.api import load_model
    from orthosis_cli.config import load
    from orthosis_cli.errors import OrthosisError

    ap = argparse.ArgumentParser(prog="python -m orthosis_cli.identify.synthetic", description=__doc__.split("\n")[0])
    ap.add_argument("--model", required=True, type=Path, help="truth model (YAML or HDF5)")
    ap.add_argument("--out-dir", required=True, type=Path)
    ap.add_argument("--config", type=Path, default=None, help="SyntheticConfig YAML (defaults if omitted)")
    ap.add_argument("--set", dest="set_", action="append", default=[], help="dotted.key=value override")
    ap.add_argument("--seed", type=int, default=None)
    ap.add_argument("--overwrite", action="store_true")
    args = ap.parse_args(argv)
    try:
        overrides = list(args.set_) + ([f"seed={args.seed}"] if args.seed is not None else [])
        cfg = load(SyntheticConfig, args.config, overrides)
        model = load_model(args.model)
        paths = write_datasets(model, cfg, args.out_dir, model_path=args.model, overwrite=args.overwrite)
    except OrthosisError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    for p in paths.values():
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
