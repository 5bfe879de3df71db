r"""The rig's identification experiments as a library: record one, and what it should give.

:func:`record` runs one identification experiment on the virtual rig
(in-process, lock-step, exactly the code path of ``run-rig``) and returns the
dataset as the identify commands read it.  The noise sweep and the tests use it
with scaled noise (:func:`scale_noise`) and shortened experiments.

:func:`truth_ankle`, :func:`truth_shank` and :func:`truth_thigh_torso` are the
parameters (Tables 3-5) that identification should recover from a rig dataset:

* the ankle: Table 3 of the device's model;
* the shank: the foot-shank fixture's Table 4 values (``fixture`` in the truth),
  with the model's ankle dampings;
* the thigh-torso: :math:`\Phi_3..\Phi_6` and the friction and bias of the model,
  plus the extra Coulomb friction when it is switched on.
"""

from __future__ import annotations

import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Union

from orthosis_cli.identify.data import AnkleData, ShankData, ThighTorsoData, read_ankle, read_shank, read_thigh_torso
from orthosis_cli.identify.params import AnkleParams, ShankParams, ThighTorsoParams
from orthosis_cli.model import Model
from orthosis_cli.rig.config import RigConfig, Truth
from orthosis_cli.rig.fixtures import leg_params
from orthosis_cli.rig.run import RigRunSpec, run_rig

Dataset = Union[AnkleData, ShankData, ThighTorsoData]
IDENTIFICATION_EXPERIMENTS = ("ankle-load", "shank-release", "thigh-torso-excitation")


#: the ``run-rig --set`` overrides of the identification datasets (``make datasets``)
IDENTIFICATION_SETS = (
    "truth.chatter.enabled=false",
    "truth.extra_friction.enabled=false",
    "truth.sensors.accel_bias_m_per_s2=[0.0,0.0]",
)


def identification_truth(truth: Truth) -> Truth:
    r"""The truth the identification datasets are recorded with (:data:`IDENTIFICATION_SETS`).

    * no chatter and no extra Coulomb friction: the paper added the friction
      after identification (Sect. 5) and saw the chatter under closed-loop control;
    * a calibrated accelerometer (zero bias): a bias tilts every IMU angle by a
      constant (0.003 rad for the default bias) that Eq. 8 cannot tell from
      :math:`\theta_p, \theta_d, \theta_0`.

    Parameters
    ----------
    truth : Truth
        The device's ground truth to start from.
    """
    return replace(
        truth,
        chatter=replace(truth.chatter, enabled=False),
        extra_friction=replace(truth.extra_friction, enabled=False),
        sensors=replace(truth.sensors, accel_bias_m_per_s2=(0.0, 0.0)),
    )


def scale_noise(truth: Truth, scale: float) -> Truth:
    """Every random noise level of the sensors and instruments multiplied by ``scale`` (biases kept).

    Parameters
    ----------
    truth : Truth
        The device's ground truth.
    scale : float
        Factor on the angle, gyro, accelerometer, load-cell and torque noise (0: noiseless).
    """
    s, i = truth.sensors, truth.instruments
    return replace(
        truth,
        sensors=replace(
            s,
            angle_noise_rad=scale * s.angle_noise_rad,
            gyro_noise_rad_per_s=scale * s.gyro_noise_rad_per_s,
            accel_noise_m_per_s2=scale * s.accel_noise_m_per_s2,
        ),
        instruments=replace(
            i,
            load_cell_noise_nm=scale * i.load_cell_noise_nm,
            torque_noise_nm=(scale * i.torque_noise_nm[0], scale * i.torque_noise_nm[1]),
        ),
    )


def record(model: Model, experiment: str, cfg: RigConfig, truth: Truth) -> Dataset:
    """Run one identification experiment on the virtual rig; the dataset as ``identify-*`` reads it.

    Parameters
    ----------
    model : Model
        The host's model, and the device's unless ``truth`` has its own.
    experiment : str
        ``ankle-load``, ``shank-release`` or ``thigh-torso-excitation`` (anything else raises ValueError).
    cfg : RigConfig
        The rig config; no CAN trace is written.
    truth : Truth
        The device's ground truth.
    """
    if experiment not in IDENTIFICATION_EXPERIMENTS:
        raise ValueError(f"not an identification experiment: {experiment!r}")
    cfg = replace(cfg, trace="none")
    with tempfile.TemporaryDirectory(prefix="orthosis-rig-") as d:
        out = Path(d) / "dataset.h5"
        run_rig(model, None, RigRunSpec(experiment), cfg, truth, out)  # type: ignore[arg-type]
        if experiment == "ankle-load":
            return read_ankle(out)
        if experiment == "shank-release":
            return read_shank(out)
        return read_thigh_torso(out)


def _device_model(model: Model, truth: Truth) -> Model:
    left, _ = leg_params(truth, truth.model or model.params)
    return Model(left)


def truth_ankle(model: Model, truth: Truth) -> AnkleParams:
    """Table 3 of the device.

    Parameters
    ----------
    model : Model
        The host's model; the device steps it unless ``truth`` has its own.
    truth : Truth
        The device's ground truth.
    """
    a = _device_model(model, truth).params.ankle_stiffness
    return AnkleParams(*a.as_tuple(), description="truth (Table 3 of the rig's model)")


def truth_shank(model: Model, truth: Truth) -> ShankParams:
    """Table 4 of the foot-shank fixture, with the ankle dampings of the device's model.

    Parameters
    ----------
    model : Model
        The host's model; the device steps it unless ``truth`` has its own.
    truth : Truth
        The device's ground truth; ``fixture`` gives the shank.
    """
    p = _device_model(model, truth).params
    return ShankParams(
        mass_moment_kg_m=truth.fixture.shank_mass_moment_kg_m,
        inertia_kg_m2=truth.fixture.shank_inertia_kg_m2,
        plantar_damping_nm_s_per_rad=p.friction.ankle_plantar_damping_nm_s_per_rad,
        dorsi_damping_nm_s_per_rad=p.friction.ankle_dorsi_damping_nm_s_per_rad,
        damping_threshold_rad=p.assumptions.ankle_damping_threshold_rad,
        description="truth (the rig's foot-shank fixture)",
    )


def truth_thigh_torso(model: Model, truth: Truth) -> ThighTorsoParams:
    """Table 5 of the device (with the extra Coulomb friction, when it is on).

    Parameters
    ----------
    model : Model
        The host's model; the device steps it unless ``truth`` has its own.
    truth : Truth
        The device's ground truth.
    """
    p = _device_model(model, truth.effective()).params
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
        description="truth (Table 5 of the rig's model)",
    )
