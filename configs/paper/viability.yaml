# orthosis viability: region of viability over balanced initial conditions (Sect. 4.2).
# The paper does not give its grid. Figs. 11-12 plot the knee on x (flexed, negative, to the
# left) and the hip on y (extended, negative, at the bottom). This range contains the crouched
# start of Sect. 4.1 (knee -23.6, hip 54.0) and reproduces the paper's peak-torque maxima over
# the map (about 19 Nm MBC, 23 Nm LQR); a wider one (knee to -60, hip to 80) reaches 36 Nm.
grid:
  knee_deg: [-30.0, 0.0]
  hip_deg: [-20.0, 60.0]
  knee_points: 13           # 2.5 deg
  hip_points: 33            # 2.5 deg
duration_s: 5.0
plant:
  ankle_stiffness: true
  ankle_damping: true
  viscous: true
  coulomb: true
  bias: true
  torque_limit_nm: null
  # a mechanical knee stop beyond angle_deg (hyperextension positive): hypothesis (b) of the ZMP claim
  # (docs/zmp_hypotheses.md); the paper's model has none
  knee_stop: {enabled: false, angle_deg: 3.0, stiffness_nm_per_rad: 2000.0, damping_nm_s_per_rad: 20.0}
thresholds:
  settle_band_deg: 2.0
  hyperextension_deg: 2.0
  destabilised_deg: 95.0
# Compiled fixed-step RK4; metrics sampled at every step. A cell stops early once it has
# destabilised or come to rest well inside the settling band (classifications unchanged:
# see docs/simulation.md).
engine:
  dt_s: 0.001
  early_stop: true
  rest_speed_deg_s: 0.05
  rest_margin_deg: 0.5
  rest_torque_margin_nm: 0.1
chunk_cells: 64
# How failures are judged; each option is one hypothesis for the paper's ZMP claim (docs/zmp_hypotheses.md),
# none a default: (a) stop a cell at its first failure, (c) the mass the feet carry in the ZMP (null: the
# model's), (d) judge the ZMP only while the feet's vertical reaction exceeds this many newtons.
judging:
  stop_at_first_failure: false
  zmp_supported_mass_kg: null
  zmp_min_vertical_force_n: null
  speed_limit_deg_s: null        # the device's, not the paper's: 480 fails a cell whose knee or hip ran faster
                                 #   than the actuators' 480 deg/s (the rig's speed fault); every map stores
                                 #   each cell's peak speed (peak_speed_deg_s) whatever this is
