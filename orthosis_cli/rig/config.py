"""Validated configuration of the rig: the device's ground truth and how the rig is run.

Two files, two concerns:

* ``truth.yaml`` (:class:`Truth`): what the physical device *is* — the model
  parameters it steps, the leg asymmetry, the sensors, the non-idealities
  (each switchable, ``ideal: true`` switches them all off) and the feet.
* ``rig.yaml`` (:class:`RigConfig`): how it is *run* — control rate, timing
  mode, watchdog, the device's safety limits, the host (filter, chatter guard),
  fault injection, the experiments and the seed.

The dataclass defaults equal the shipped ``configs/rig/*.yaml``, which document
every value.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal, Optional

from orthosis_cli import limits
from orthosis_cli.config import FieldError, load, non_negative, positive, require, within
from orthosis_cli.model import actuators
from orthosis_cli.model.params import TORQUE_MAX_NM, ModelParams
from orthosis_cli.rig.realtime import RealtimeConfig


def _range(value: tuple[float, float], key: str) -> None:
    require(value[0] < value[1], key, f"expected [low, high] with low < high, got {list(value)}")


def _fraction(value: float, key: str) -> None:
    require(0.0 <= value <= 1.0, key, f"must be in [0, 1], got {value!r}")


# --------------------------------------------------------------------------- truth
@dataclass(frozen=True)
class StuckSensor:
    """One joint's angle sensor freezes (``sensors.stuck``): it reports its last value over ``[from_s, to_s)``.

    The times count on the device's clock from the first ENABLE (the clock of the host's
    ``faults.estop_at_s``).  Only the magnetic angle sensor on the joint freezes; the Hall
    edges come from the motor's own sensors and keep counting, which is what lets the
    device's plausibility check (``sensor_stuck_periods`` and ``sensor_stuck_edges`` of
    rig.yaml) see the fault.  A
    fault, not a non-ideality: ``ideal: true`` and ``enabled: false`` leave it on.
    """

    joint: Literal["knee", "hip"] = "knee"
    leg: Literal["left", "right"] = "left"
    from_s: float = 0.0
    to_s: float = 0.0

    def __post_init__(self) -> None:
        require(self.joint in ("knee", "hip"), "joint", f"expected knee or hip, got {self.joint!r}")
        require(self.leg in ("left", "right"), "leg", f"expected left or right, got {self.leg!r}")
        non_negative(self.from_s, "from_s")
        require(self.to_s > self.from_s, "to_s", f"must be > from_s ({self.from_s:g}), got {self.to_s!r}")


@dataclass(frozen=True)
class SensorTruth:
    """Sensor characteristics (Sect. 2): magnetic angle sensors, Hall velocity, one shank IMU; a stuck angle sensor."""

    enabled: bool = True
    angle_bits: int = 14
    angle_noise_rad: float = 0.0
    transmission_ratio: float = actuators.TRANSMISSION_RATIO
    hall_edges_per_motor_rev: int = 48
    hall_timeout_s: float = 0.05
    hall_timer_tick_s: float = 1e-6
    gyro_noise_rad_per_s: float = 0.005
    gyro_bias_rad_per_s: float = 0.01
    accel_noise_m_per_s2: float = 0.02
    accel_bias_m_per_s2: tuple[float, float] = (0.05, -0.03)
    imu_offset_m: float = 0.0
    stuck: Optional[StuckSensor] = None

    def __post_init__(self) -> None:
        require(4 <= self.angle_bits <= 24, "angle_bits", f"must be in [4, 24], got {self.angle_bits}")
        non_negative(self.angle_noise_rad, "angle_noise_rad")
        positive(self.transmission_ratio, "transmission_ratio")
        require(self.hall_edges_per_motor_rev > 0, "hall_edges_per_motor_rev", "must be > 0")
        positive(self.hall_timeout_s, "hall_timeout_s")
        positive(self.hall_timer_tick_s, "hall_timer_tick_s")
        non_negative(self.gyro_noise_rad_per_s, "gyro_noise_rad_per_s")
        non_negative(self.accel_noise_m_per_s2, "accel_noise_m_per_s2")
        non_negative(self.imu_offset_m, "imu_offset_m")


@dataclass(frozen=True)
class InstrumentTruth:
    """The identification fixtures' lab instruments, recorded with the datasets (not on the bus).

    * ``load_cell_noise_nm``: uncertainty of each applied bench moment of the
      ankle-load experiment (load cell and lever arm), one draw per load point:
      the recorded moment differs from the one the foot felt.
    * ``torque_noise_nm``: white noise of the torque recorded with the
      thigh-torso excitation [knee, hip] (the motor-current measurement), per sample.
    """

    enabled: bool = True
    load_cell_noise_nm: float = 0.12
    torque_noise_nm: tuple[float, float] = (0.28, 0.25)

    def __post_init__(self) -> None:
        non_negative(self.load_cell_noise_nm, "load_cell_noise_nm")
        for v in self.torque_noise_nm:
            non_negative(v, "torque_noise_nm")


@dataclass(frozen=True)
class ChatterTruth:
    """Motor chatter near 43 Hz (Sect. 5): a torque oscillation when a loaded motor turns slowly."""

    enabled: bool = True
    frequency_hz: float = 43.0
    amplitude_nm: float = 2.0
    low_speed_rad_per_s: float = 0.3
    min_command_nm: float = 1.0

    def __post_init__(self) -> None:
        positive(self.frequency_hz, "frequency_hz")
        non_negative(self.amplitude_nm, "amplitude_nm")
        positive(self.low_speed_rad_per_s, "low_speed_rad_per_s")
        non_negative(self.min_command_nm, "min_command_nm")


@dataclass(frozen=True)
class ExtraFriction:
    """Coulomb friction on top of the identified model (the paper's conclusion suspects it was underestimated)."""

    enabled: bool = True
    knee_coulomb_nm: float = 0.5
    hip_coulomb_nm: float = 0.5

    def __post_init__(self) -> None:
        non_negative(self.knee_coulomb_nm, "knee_coulomb_nm")
        non_negative(self.hip_coulomb_nm, "hip_coulomb_nm")


@dataclass(frozen=True)
class MotorTruth:
    """Torque-speed line of the 48 V motors (joint side).

    The torque available in the direction of motion is
    ``stall_torque_nm * (1 - |w| / no_load_speed)``: a current-controlled motor
    delivers what is asked until the supply voltage runs out, near the top speed.
    """

    speed_limit: bool = True
    no_load_speed_deg_per_s: float = 480.0
    stall_torque_nm: float = 34.4

    def __post_init__(self) -> None:
        positive(self.no_load_speed_deg_per_s, "no_load_speed_deg_per_s")
        positive(self.stall_torque_nm, "stall_torque_nm")


@dataclass(frozen=True)
class LegsTruth:
    """The two legs; the right one may differ (the IMU sits on the left shank).

    ``coupling: rigid`` (the default): the legs share the pelvis and the torso, as on the dummy, so
    they move as one triple pendulum with the two legs' parameters and torques averaged (two
    full-size pendulums glued together: M, G and friction are linear in the parameters).  Every
    sensor then reads the shared joints, and the single IMU of Sect. 5 observes both ankles.
    ``independent``: two pendulums, each on its own ankle; the right ankle is then unobserved, and a
    long run drifts by construction.
    """

    right_phi_scale: float = 1.0
    right_friction_scale: float = 1.0
    coupling: str = "rigid"

    def __post_init__(self) -> None:
        positive(self.right_phi_scale, "right_phi_scale")
        non_negative(self.right_friction_scale, "right_friction_scale")
        # factors on the left leg's parameters: beyond these the right leg is no leg, and 1e308 (or 5e-324)
        # x a parameter is no number (it used to surface mid-run as a non-finite or zero model parameter)
        require(
            1e-3 <= self.right_phi_scale <= 1e3,
            "right_phi_scale",
            f"must be in 0.001..1000 (a factor), got {self.right_phi_scale:g}",
        )
        require(
            self.right_friction_scale <= 1e3,
            "right_friction_scale",
            f"must be at most 1000 (a factor), got {self.right_friction_scale:g}",
        )
        require(
            self.coupling in ("rigid", "independent"),
            "coupling",
            f"expected rigid or independent, got {self.coupling!r}",
        )


@dataclass(frozen=True)
class FixtureTruth:
    """The identification fixtures: foot-shank on a tabletop (Table 4) and the upside-down frame."""

    shank_mass_moment_kg_m: float = 0.00415
    shank_inertia_kg_m2: float = 0.00452
    upside_down_shank_angle_deg: float = -90.0

    def __post_init__(self) -> None:
        positive(self.shank_inertia_kg_m2, "shank_inertia_kg_m2")


@dataclass(frozen=True)
class Truth:
    """The virtual device's ground truth (configs/rig/truth.yaml)."""

    model: Optional[ModelParams] = None
    ideal: bool = False
    legs: LegsTruth = field(default_factory=LegsTruth)
    sensors: SensorTruth = field(default_factory=SensorTruth)
    instruments: InstrumentTruth = field(default_factory=InstrumentTruth)
    chatter: ChatterTruth = field(default_factory=ChatterTruth)
    extra_friction: ExtraFriction = field(default_factory=ExtraFriction)
    motor: MotorTruth = field(default_factory=MotorTruth)
    fixture: FixtureTruth = field(default_factory=FixtureTruth)
    feet: Literal["clamped", "free"] = "clamped"

    def __post_init__(self) -> None:
        if self.model is not None:
            from orthosis_cli.errors import ModelError
            from orthosis_cli.model import Model

            # the device's own plant is built only when a run starts: a model with no plant (a mass matrix
            # that is not positive definite) is refused here, naming the file, not mid-run
            try:
                Model(self.model).check_plant()
            except ModelError as exc:
                raise FieldError("model", str(exc)) from None

    def effective(self) -> Truth:
        """The truth with ``ideal`` applied: every non-ideality switched off."""
        if not self.ideal:
            return self
        return replace(
            self,
            sensors=replace(self.sensors, enabled=False),
            instruments=replace(self.instruments, enabled=False),
            chatter=replace(self.chatter, enabled=False),
            extra_friction=replace(self.extra_friction, enabled=False),
            motor=replace(self.motor, speed_limit=False),
        )


# --------------------------------------------------------------------------- rig
@dataclass(frozen=True)
class SafetyLimits:
    """The device's limits, applied in one guard (:mod:`orthosis_cli.rig.safety`)."""

    torque_limit_nm: float = actuators.PEAK_TORQUE_NM
    thermal: bool = True
    continuous_torque_nm: float = actuators.CONTINUOUS_TORQUE_NM
    peak_duration_s: float = 2.0
    torque_fault_nm: float = 30.0
    speed_limit_deg_per_s: float = actuators.SPEED_LIMIT_DEG_PER_S
    ankle_deg: tuple[float, float] = (-30.0, 30.0)
    knee_deg: tuple[float, float] = (-120.0, 5.0)
    hip_deg: tuple[float, float] = (-30.0, 120.0)

    def __post_init__(self) -> None:
        # an actuator's range, not 1e308 (whose square the thermal model overflows: make fuzz found it)
        within(self.torque_limit_nm, "torque_limit_nm", 1e-3, TORQUE_MAX_NM, "Nm")
        positive(self.continuous_torque_nm, "continuous_torque_nm")
        require(
            self.continuous_torque_nm <= self.torque_limit_nm,
            "continuous_torque_nm",
            f"must not exceed torque_limit_nm ({self.torque_limit_nm})",
        )
        positive(self.peak_duration_s, "peak_duration_s")
        positive(self.torque_fault_nm, "torque_fault_nm")
        positive(self.speed_limit_deg_per_s, "speed_limit_deg_per_s")
        _range(self.ankle_deg, "ankle_deg")
        _range(self.knee_deg, "knee_deg")
        _range(self.hip_deg, "hip_deg")


@dataclass(frozen=True)
class HostConfig:
    """The controller host: complementary filter, calibration, chatter guard, timeouts."""

    complementary_alpha: float = 0.98
    calibration_s: float = 0.2
    chatter_guard: bool = True
    guard_accel_threshold_rad_per_s2: float = 400.0
    guard_scale: float = 0.3
    guard_duration_s: float = 0.05
    response_timeout_s: float = 2.0

    def __post_init__(self) -> None:
        require(0.0 < self.complementary_alpha < 1.0, "complementary_alpha", "must be in (0, 1)")
        # the rest measurement before enabling: past a minute a child does not stay still (1e308: exit 70)
        within(self.calibration_s, "calibration_s", 0.0, 60.0, "s")
        positive(self.guard_accel_threshold_rad_per_s2, "guard_accel_threshold_rad_per_s2")
        _fraction(self.guard_scale, "guard_scale")
        non_negative(self.guard_duration_s, "guard_duration_s")
        # a wait for a silent device: past a minute it is a hang to the user (a mutated 1e308 with a fault that
        # silences the device hung a make fuzz worker)
        within(self.response_timeout_s, "response_timeout_s", 1e-3, 60.0, "s")


@dataclass(frozen=True)
class FaultInjection:
    """Faults the host injects on purpose (tests, demonstrations, the soak), and its recovery from them.

    ``delay_command_fraction`` of the torque frames are held back and sent ``delay_periods``
    periods late (a busy bus queue); the device's E2E counter check decides whether a late
    frame is still accepted.  ``recover_after_s``: after the device left ``enabled`` for
    ``fault`` or ``safe-off``, the host waits this long, sends RESET and, once ``ready``,
    ENABLE with its next command, and the run goes on to ``duration_s``; None ends the run
    a few periods after the fault.
    """

    drop_command_fraction: float = 0.0
    corrupt_crc_fraction: float = 0.0
    delay_command_fraction: float = 0.0
    delay_periods: int = 2
    stop_commands_after_s: Optional[float] = None
    estop_at_s: Optional[float] = None
    recover_after_s: Optional[float] = None
    torque_offset_nm: float = 0.0

    def __post_init__(self) -> None:
        _fraction(self.drop_command_fraction, "drop_command_fraction")
        _fraction(self.corrupt_crc_fraction, "corrupt_crc_fraction")
        _fraction(self.delay_command_fraction, "delay_command_fraction")
        require(self.delay_periods >= 1, "delay_periods", f"must be >= 1, got {self.delay_periods!r}")
        if self.recover_after_s is not None:
            non_negative(self.recover_after_s, "recover_after_s")
        if self.stop_commands_after_s is not None:
            non_negative(self.stop_commands_after_s, "stop_commands_after_s")
        if self.estop_at_s is not None:
            non_negative(self.estop_at_s, "estop_at_s")


@dataclass(frozen=True)
class CrouchConfig:
    """Sect. 5: from a crouched, balanced rest to upright."""

    initial_deg: tuple[float, float, float] = (4.0, -23.6, 54.0)
    duration_s: float = 3.0

    def __post_init__(self) -> None:
        positive(self.duration_s, "duration_s")


@dataclass(frozen=True)
class AnkleLoadConfig:
    """Sect. 2.3: incremental known moments in both directions, settled IMU angle at each.

    ``steps`` levels per direction up to ``max_moment_nm``: the fit of k_d needs many
    points at the shipped load-cell noise (0.125 Nm steps, 161 points).
    """

    max_moment_nm: float = 10.0
    steps: int = 80
    ramp_s: float = 0.2
    hold_s: float = 0.4
    average_s: float = 0.2

    def __post_init__(self) -> None:
        positive(self.max_moment_nm, "max_moment_nm")
        require(self.steps >= 1, "steps", "must be >= 1")
        positive(self.ramp_s, "ramp_s")
        positive(self.hold_s, "hold_s")
        positive(self.average_s, "average_s")
        require(self.average_s <= self.hold_s, "average_s", "must not exceed hold_s")


@dataclass(frozen=True)
class ShankReleaseConfig:
    """Sect. 2.4: a cable load sets an initial angle in each direction and is cut.

    Right after the cut the experimenter's hand still touches the shank: a
    half-sine bench moment of ``disturbance_nm`` (in the release direction) for
    ``disturbance_s`` (the reason the paper trims the samples after release).
    """

    moment_nm: float = 4.0
    ramp_s: float = 0.5
    hold_s: float = 1.0
    pre_release_s: float = 0.1
    record_s: float = 1.5
    disturbance_nm: float = 0.5
    disturbance_s: float = 0.025

    def __post_init__(self) -> None:
        positive(self.moment_nm, "moment_nm")
        non_negative(self.disturbance_nm, "disturbance_nm")
        positive(self.disturbance_s, "disturbance_s")
        positive(self.ramp_s, "ramp_s")
        positive(self.hold_s, "hold_s")
        non_negative(self.pre_release_s, "pre_release_s")
        positive(self.record_s, "record_s")


@dataclass(frozen=True)
class ThighTorsoConfig:
    """Sect. 2.5: 11 and 10 sine cycles in 30 s, 6.0 and 2.5 Nm, four periods (120 s)."""

    knee_amplitude_nm: float = 6.0
    hip_amplitude_nm: float = 2.5
    knee_cycles: int = 11
    hip_cycles: int = 10
    period_s: float = 30.0
    periods: int = 4

    def __post_init__(self) -> None:
        non_negative(self.knee_amplitude_nm, "knee_amplitude_nm")
        non_negative(self.hip_amplitude_nm, "hip_amplitude_nm")
        require(self.knee_cycles >= 1 and self.hip_cycles >= 1, "knee_cycles", "cycles must be >= 1")
        positive(self.period_s, "period_s")
        require(self.periods >= 1, "periods", "must be >= 1")


@dataclass(frozen=True)
class ExperimentsConfig:
    """The four experiments' settings (``experiments`` in rig.yaml), one section each."""

    crouch_to_stand: CrouchConfig = field(default_factory=CrouchConfig)
    ankle_load: AnkleLoadConfig = field(default_factory=AnkleLoadConfig)
    shank_release: ShankReleaseConfig = field(default_factory=ShankReleaseConfig)
    thigh_torso_excitation: ThighTorsoConfig = field(default_factory=ThighTorsoConfig)


@dataclass(frozen=True)
class RigConfig:
    """How the rig runs (configs/rig/rig.yaml)."""

    control_rate_hz: float = 500.0
    substeps: int = 1
    timing: Literal["lockstep", "realtime"] = "lockstep"
    watchdog_periods: int = 25
    fault_reaction_periods: int = 1
    host_timeout_s: float = 0.25
    boot_periods: int = 5
    e2e_max_consecutive_errors: int = 5
    e2e_max_delta_counter: int = 3
    sensor_stuck_periods: int = 25
    sensor_stuck_edges: int = 4
    safety: SafetyLimits = field(default_factory=SafetyLimits)
    host: HostConfig = field(default_factory=HostConfig)
    faults: FaultInjection = field(default_factory=FaultInjection)
    experiments: ExperimentsConfig = field(default_factory=ExperimentsConfig)
    chunk_periods: int = 250
    trace: Literal["log", "asc", "none"] = "log"
    seed: int = 0
    realtime: RealtimeConfig = field(default_factory=RealtimeConfig)

    def __post_init__(self) -> None:
        positive(self.control_rate_hz, "control_rate_hz")
        # below 1 Hz no balance controller (5e-324: exit 70); a rate too high is the sample limit's to refuse
        require(self.control_rate_hz >= 1.0, "control_rate_hz", f"must be at least 1 Hz, got {self.control_rate_hz!r}")
        require(self.substeps >= 1, "substeps", "must be >= 1")
        require(self.watchdog_periods >= 1, "watchdog_periods", "must be >= 1")
        require(self.fault_reaction_periods >= 0, "fault_reaction_periods", "must be >= 0")
        within(self.host_timeout_s, "host_timeout_s", 1e-3, 60.0, "s")  # as host.response_timeout_s
        require(self.boot_periods >= 0, "boot_periods", "must be >= 0")
        require(self.e2e_max_consecutive_errors >= 1, "e2e_max_consecutive_errors", "must be >= 1")
        if not 1 <= self.e2e_max_delta_counter <= 14:
            raise FieldError("e2e_max_delta_counter", "must be in [1, 14] (4-bit counter)")
        require(self.sensor_stuck_periods >= 1, "sensor_stuck_periods", "must be >= 1")
        require(self.sensor_stuck_edges >= 2, "sensor_stuck_edges", "must be >= 2 (one edge proves no motion)")
        require(self.chunk_periods >= 1, "chunk_periods", "must be >= 1")
        crouch = self.experiments.crouch_to_stand.duration_s
        periods = crouch * self.control_rate_hz
        what = f"experiments.crouch_to_stand.duration_s {crouch:g} at control_rate_hz {self.control_rate_hz:g}"
        limits.guard("samples", periods, "control_rate_hz", what)
        limits.guard("steps", periods * self.substeps, "substeps", f"{what} x substeps {self.substeps}")

    @property
    def period_s(self) -> float:
        """The control period, s (``1 / control_rate_hz``)."""
        return 1.0 / self.control_rate_hz


#: ``--set truth.KEY=V`` goes to the truth file, every other ``--set`` to the rig config
TRUTH_PREFIX = "truth."


def load_rig_configs(
    config: Path | None, truth: Path | None, sets: Sequence[str], seed: int | None
) -> tuple[RigConfig, Truth]:
    """The rig config and the device's truth, each with its share of ``sets``; ``seed`` overrides the config's.

    Parameters
    ----------
    config : Path, optional
        The rig config (defaults when None).
    truth : Path, optional
        The device's ground truth (defaults when None).
    sets : sequence of str
        ``--set`` overrides; those starting ``truth.`` go to the truth.
    seed : int, optional
        Overrides ``seed`` of the rig config.
    """
    rig_sets = [s for s in sets if not s.startswith(TRUTH_PREFIX)]
    truth_sets = [s[len(TRUTH_PREFIX) :] for s in sets if s.startswith(TRUTH_PREFIX)]
    cfg = load(RigConfig, config, rig_sets)
    tr = load(Truth, truth, truth_sets, ignore=("kind", "schema_version"), shown_prefix=TRUTH_PREFIX)
    if seed is not None:
        cfg = replace(cfg, seed=seed)
    return cfg, tr
