# orthosis savable: which balanced starts of the viability grid could ANY torque history within the
# actuator limit stand up (the ceiling every controller's viability map is measured against).
# Grid, horizon, plant and thresholds are those of configs/paper/viability.yaml, so that the two maps
# describe the same cells; "settled" means what it means there: every joint within the settling band
# of upright at the end of the horizon.
grid:
  knee_deg: [-30.0, 0.0]
  hip_deg: [-20.0, 60.0]
  knee_points: 13
  hip_points: 33
duration_s: 5.0
plant:                      # Fig. 8's plant: foot stiffness, damping, smoothed Coulomb friction, bias
  ankle_stiffness: true
  ankle_damping: true
  viscous: true
  coulomb: true
  bias: true
  torque_limit_nm: null     # the limit is a constraint here (torque_limit_nm below), not a saturation
thresholds:
  settle_band_deg: 2.0
  hyperextension_deg: 2.0
  destabilised_deg: 95.0
torque_limit_nm: 17.2       # the actuators' peak torque (Sect. 2)
speed_limit_deg_s: 480.0    # the knee's and hip's speed bound at every collocation point, checked between them
                            #   by the replay: the actuators' 480 deg/s (Sect. 2), where the rig faults (SPEED)
# Direct collocation (Radau) on a graded mesh: 5 ms intervals at the start, where a crouched start
# collapses at hundreds of deg/s, growing geometrically to the horizon; torques linear in between.
collocation:
  intervals: 40
  degree: 4
  scheme: radau
  first_interval_s: 0.005
  refine_rounds: 2          # an optimum the replay rejects: its failing intervals halved, solved again (up to twice)
solver:                     # IPOPT (with MUMPS), as CasADi ships it
  max_iter: 3000
  tol: 1.0e-6
  constraint_tol: 1.0e-6
  cold_retry: true          # a warm start that finds no optimum is solved again from the cold guess
  backoff_knee_deg: 0.1     # an optimum that fails its replay is re-solved with this margin to the knee
  backoff_zmp_m: 0.002      #   threshold, to the support region's edges
  backoff_band_deg: 0.1     #   and to the final settling band
# Every optimum is re-run interval by interval on the compiled RK4 (the viability engine's step)
replay:
  dt_s: 0.001
  angle_tol_deg: 0.05
  zmp_tol_m: 0.001
  defect_deg: 0.1
  speed_defect_deg_s: 10.0
  speed_tol_deg_s: 1.0      # over the speed limit
chunk_cells: 13             # one hip row: each cell warm-starts from its knee neighbour
# A whole map's infeasible cells solved again (IPOPT's verdict is local): from each savable neighbour's
# optimum, and from the run of each --confirm-with controller that stays viable longest there
confirm:
  neighbours: true
  max_iter: 500             # IPOPT's limit for each of these solves
