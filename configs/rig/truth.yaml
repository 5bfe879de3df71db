# Ground truth of the virtual orthosis (orthosis run-rig / rig-serve --truth).
# The model is the paper's identified one (configs/paper/model.yaml); the rest
# are sensor and non-ideality settings, each switchable off. ideal: true switches
# every non-ideality off at once (sensors exact, no chatter, no extra friction,
# no torque-speed fade). Values equal the built-in defaults.

ideal: false

legs:
  # the right leg's Phi_1..Phi_6 and Phi_7..Phi_14 scaled (the IMU is on the left shank)
  right_phi_scale: 1.0
  right_friction_scale: 1.0
  # rigid: the legs share the pelvis and torso (one pendulum, the legs' mean torque); independent:
  # two pendulums, the right ankle unobserved by the single IMU
  coupling: rigid

sensors:
  enabled: true
  angle_bits: 14                 # magnetic absolute angle sensors (knee, hip)
  angle_noise_rad: 0.0
  transmission_ratio: 40.6       # Sect. 2: Hall velocity scaled by the transmission
  hall_edges_per_motor_rev: 48   # assumption: 8 pole pairs x 6 Hall states
  hall_timeout_s: 0.05           # slower than one edge per 50 ms reads zero (~3.7 deg/s at the joint)
  hall_timer_tick_s: 1.0e-6
  gyro_noise_rad_per_s: 0.005
  gyro_bias_rad_per_s: 0.01
  accel_noise_m_per_s2: 0.02
  accel_bias_m_per_s2: [0.05, -0.03]
  # IMU distance from the ankle along the shank. 0: it sees gravity only; larger
  # values add the shank's linear acceleration to the tilt (a real error source).
  imu_offset_m: 0.0
  # A fault, not a non-ideality (ideal: true leaves it on): one angle sensor reports its last
  # value over [from_s, to_s), s from the first ENABLE; the joint's Hall velocity keeps reading.
  # e.g. {joint: knee, leg: left, from_s: 10.0, to_s: 10.5}; null: none.
  stuck: null

# Lab instruments of the identification fixtures: recorded with the datasets, never
# on the bus; their noise gives fit residuals of the order of the paper's (RMS 0.13 Nm
# for the ankle, 0.291 / 0.262 Nm for knee / hip).
instruments:
  enabled: true
  load_cell_noise_nm: 0.12       # ankle-load: uncertainty of each applied moment (one draw per point)
  torque_noise_nm: [0.28, 0.25]  # thigh-torso: recorded [knee, hip] torque, white per sample

# The identification datasets (make datasets) are recorded with chatter and the extra
# friction off and a calibrated accelerometer: --set truth.chatter.enabled=false
# --set truth.extra_friction.enabled=false --set truth.sensors.accel_bias_m_per_s2=[0.0,0.0].
# The paper added the friction after identification (Sect. 5) and the chatter appeared
# under closed-loop control; an accelerometer bias tilts every IMU angle by a constant
# (0.003 rad here) that Eq. 8 cannot tell from its angles theta_p, theta_d, theta_0.
chatter:                         # Sect. 5: ~43 Hz motor chatter at low speed
  enabled: true
  frequency_hz: 43.0
  amplitude_nm: 2.0
  low_speed_rad_per_s: 0.3
  min_command_nm: 1.0

extra_friction:                  # the paper's conclusion: Coulomb friction underestimated
  enabled: true
  knee_coulomb_nm: 0.5
  hip_coulomb_nm: 0.5

motor:                           # 48 V torque-speed line: available torque in the direction of
  speed_limit: true              # motion = stall x (1 - speed / no-load speed)
  no_load_speed_deg_per_s: 480.0 # Sect. 2: 480 deg/s
  stall_torque_nm: 34.4          # assumption: twice the peak rating (the fade bites above 240 deg/s)

fixture:
  shank_mass_moment_kg_m: 0.00415   # Table 4 (foot-shank fixture)
  shank_inertia_kg_m2: 0.00452      # Table 4
  upside_down_shank_angle_deg: -90.0  # Sect. 2.5 frame: shank grounded, thigh hanging

# clamped: a ZMP exit is recorded; free: it ends the run as balance lost
feet: clamped

model:
  links:                      # Table 1
    shank_length_m: 0.300
    thigh_length_m: 0.301
    trunk_length_m: 0.472

  inertial:                   # Table 6, Phi_1..Phi_6 (Eq. 1)
    phi1_kg_m: 2.8450
    phi2_kg_m2: 0.8568
    phi3_kg_m: 2.5714
    phi4_kg_m2: 0.7428
    phi5_kg_m: 1.1799
    phi6_kg_m2: 0.3299

  friction:                   # Table 6, Phi_7..Phi_14 (Eq. 9, 10, 12)
    ankle_plantar_damping_nm_s_per_rad: 0.0176   # d_ap
    ankle_dorsi_damping_nm_s_per_rad: 0.0266     # d_ad
    knee_viscous_nm_s_per_rad: 0.2652            # d_k
    hip_viscous_nm_s_per_rad: 0.2228             # d_h
    knee_coulomb_nm: 0.6882                      # c_k
    hip_coulomb_nm: 0.6038                       # c_h
    knee_bias_nm: 0.1615                         # b_k
    hip_bias_nm: -0.3126                         # b_h

  ankle_stiffness:            # Table 3 (Eq. 8)
    k_p_nm_per_rad: 57.1
    k_d_nm_per_rad: 109.0
    theta_p_rad: -0.0593
    theta_d_rad: -0.0978
    theta_0_rad: -0.0665
    beta_rad: 0.0103

  assumptions:                # not given by the paper: chosen, documented, configurable
    # Shank mass m_1. Only the ZMP uses it (through the total mass); the
    # dynamics need only Phi. About 1 kg for a pediatric dummy shank + orthosis.
    shank_mass_kg: 1.0
    # Measured thigh-torso mass m_2 + m_3 (Sect. 2.6, used in Eq. 11).
    thigh_torso_mass_kg: 9.47
    # Mass the feet carry in the ZMP denominator. null = the pendulum's own
    # mass (shank + thigh-torso = 10.47 kg). The paper's "ZMP stays inside" claim
    # needs about 23 kg (an 8-year-old's whole body); see the README.
    supported_mass_kg: null
    # Ankle axis above the ground (prosthetic foot), for the ZMP (Eq. 5).
    ankle_height_m: 0.05
    # Support region along the walking direction, anterior positive, about the ankle.
    support_heel_m: -0.035
    support_toe_m: 0.110
    # Ankle damping switch q_r (Eq. 9), relative to upright: the paper found it
    # "manually"; Table 7 implies it sits at upright.
    ankle_damping_threshold_rad: 0.0
    # Sigmoid width used to blend d_ap/d_ad in simulation.
    ankle_damping_switch_width_rad: 0.002
    # sgn(v) ~ 2 S_w(v) - 1 with w = 0.05 rad/s (Sect. 2.5).
    sign_smoothing_rad_per_s: 0.05
    # A balanced initial condition (Eq. 21) is admissible only if its ankle
    # angle lies in this range about upright (a prosthetic foot's travel).
    balanced_ankle_range_deg: [-30.0, 30.0]
    gravity_m_per_s2: 9.81
