# orthosis synthesize --objective viability --type mbc: an MBC (Eq. 15) designed on the nonlinear,
# torque-limited plant, beyond the paper's pole placement (docs/synthesis.md, "Viability design").
objective: viability
# The design set: the balanced cells of the default viability grid (configs/paper/viability.yaml)
# and the crouch of Sect. 4.1, which must count (a penalty otherwise).
grid:
  knee_deg: [-30.0, 0.0]
  hip_deg: [-20.0, 60.0]
  knee_points: 13
  hip_points: 33
include_crouch: true
crouch_knee_deg: -23.6
crouch_hip_deg: 54.0
duration_s: 5.0
plant:
  ankle_stiffness: true
  ankle_damping: true
  viscous: true
  coulomb: true
  bias: true
  torque_limit_nm: null
thresholds:
  settle_band_deg: 2.0
  hyperextension_deg: 2.0
  destabilised_deg: 95.0
engine:
  dt_s: 0.001
  early_stop: true
  rest_speed_deg_s: 0.05
  rest_margin_deg: 0.5
  rest_torque_margin_nm: 0.1
# A cell counts when it is viable, needs at most the actuators' short-duration torque (Sect. 2) and
# ends inside the settling band. penalty: the plant is not saturated, a cell above the limit does not
# count; saturation: the plant saturates at the limit instead.
torque_limit_nm: 17.2
torque_limit: penalty
require_settled: true
# score = counted fraction + margin * mean cell margin - penalties (crouch, unstable upright, gain limits)
weights:
  margin: 0.2
  crouch: 1.0
  stability: 1.0
  gain_limits: 1.0
  knee_scale_deg: 2.0
  zmp_scale_m: 0.02
  torque_scale_nm: 5.0
linear_stability: true          # the linearised loop at upright must be stable
pole_placement:                 # J of Eq. 18-19 for the report
  w_real: 10.0
  w_imag: 1.0
  p_limit_nm_per_rad: 100.0     # the gain limits of Eq. 19 (D: the hardware's chatter, Sect. 5)
  d_limit_nm_s_per_rad: 10.0
friction_mode: viscous
mbc_bounds: [-100.0, 100.0]
linear_p_limit_nm_per_rad: 100.0
linear_d_limit_nm_s_per_rad: 10.0
lqr_range: 3.0
start:                          # the paper's gains (Eq. 22); --start replaces them
  kind: controller
  controller: mbc.yaml
cma:                            # pycma in unit coordinates; IPOP doubles the population per restart
  popsize: 16
  sigma0: 0.25
  max_generations: 40
  max_evaluations: 4000
  restarts: 1
  bipop: false
  tolfun: 0.0001
held_out:                       # judged again on a grid twice as fine, offset by half its spacing
  enabled: true
  resolution: 2
pareto:                         # re-designed at each torque limit, from the design above
  enabled: true
  torque_limits_nm: [12.0, 14.5, 20.0]
  max_generations: 12
robust:                         # draws > 0: design for the expected counted fraction over models drawn
  draws: 0                      # as robustness criterion 2 draws them (the model's standard errors, else
  relative_std: 0.05            # relative_std of each parameter); each candidate then costs draws runs
  seed: 0
