# orthosis robustness: how a controller holds up when the plant is not the model (docs/simulation.md,
# "Robustness"). A task is the crouch-to-stand of Sect. 4.1 under one perturbation; it succeeds when
# viable (no knee hyperextension, the ZMP inside the feet, not destabilised) and ending within the
# settling band after duration_s. The controller always uses the nominal model.
cells: crouch                   # crouch | grid (every balanced cell of grid, a task's success its share)
knee_deg: -23.6
hip_deg: 54.0
grid:
  knee_deg: [-30.0, 0.0]
  hip_deg: [-20.0, 60.0]
  knee_points: 13
  hip_points: 33
duration_s: 5.0
plant:
  ankle_stiffness: true
  ankle_damping: true
  viscous: true
  coulomb: true
  bias: true
  torque_limit_nm: null
thresholds:
  settle_band_deg: 2.0          # the final-error band
  hyperextension_deg: 2.0
  destabilised_deg: 95.0
engine:
  dt_s: 0.001
  early_stop: true
  rest_speed_deg_s: 0.05
  rest_margin_deg: 0.5
  rest_torque_margin_nm: 0.1
criteria:
  model:                        # each parameter alone, 21 levels
    enabled: true
    levels: 21
    scale: [0.75, 1.25]         # Phi_1..Phi_6 and the foot (Table 3): times these
    ankle_damping_delta_nm_s_per_rad: [-0.01, 0.05]   # friction and bias: plus these (kept >= 0)
    viscous_delta_nm_s_per_rad: [-0.2, 0.6]
    coulomb_delta_nm: [-0.5, 1.5]   # the paper suspects its Coulomb friction was too low (Sect. 6)
    bias_delta_nm: [-0.5, 0.5]
  identified:                   # models drawn from the identified uncertainty (--ankle --shank --thigh-torso),
    enabled: true               # else the model's standard errors, else relative_std of each parameter
    draws: 200
    relative_std: 0.05
  sensor_noise:                 # Gaussian, per step, on what the controller sees; a level passes when
    enabled: true               # more than half of its repetitions succeed
    levels: 21
    repetitions: 10
    max_angle_deg: 1.0
    max_speed_deg_s: 20.0
    max_torque_nm: 5.0
  torque_noise:                 # Gaussian, per step, on the applied torques
    enabled: true
    levels: 21
    repetitions: 10
    max_angle_deg: 1.0
    max_speed_deg_s: 20.0
    max_torque_nm: 5.0
  lag:                          # u <- u + k (u_cmd - u) per step, k from 1 (none) down to k_min
    enabled: true
    levels: 21
    k_min: 0.02
  delay:                        # the controller sees the state 0 .. max_ms ago
    enabled: true
    levels: 21
    max_ms: 40.0
  pushes:                       # one torque pulse per run at a random time, amplitude (either sign), width, joint
    enabled: true
    runs: 50
    joints: [knee, hip]
    amplitude_nm: [2.0, 10.0]
    width_s: [0.02, 0.2]
    time_s: [0.2, 3.0]
  saturation:                   # the actuators saturate at their short-duration torque (Sect. 2)
    enabled: true
    torque_limit_nm: 17.2
only: []                        # run only these criteria (empty: all enabled)
map:                            # --map: P(viable) per cell of grid over draws of criterion 2
  enabled: false
  grid:
    knee_deg: [-30.0, 0.0]
    hip_deg: [-20.0, 60.0]
    knee_points: 13
    hip_points: 33
  draws: 200
chunk_rows: 512
