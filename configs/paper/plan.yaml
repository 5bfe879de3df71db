# orthosis plan: the optimal stand-up from ONE start and the time-varying LQR gains that track it.
# The problem is savable's (configs/paper/savable.yaml): the same horizon, plant, thresholds, torque
# limit, collocation, solver limits and replay, so a start that savable calls savable has a plan at
# the loosest margin level below. See docs/plan.md.
duration_s: 3.0             # the plan's horizon, s; after it the upright LQR takes over (a 5 s plan
                            #   arrives at the end of robustness's 5 s judgement: 3 s leaves 2 s of the
                            #   upright LQR before it, and scored 60% there against 51%; docs/plan.md)
plant:                      # Fig. 8's plant: foot stiffness, damping, smoothed Coulomb friction, bias
  ankle_stiffness: true
  ankle_damping: true
  viscous: true
  coulomb: true
  bias: true
  torque_limit_nm: null     # the limit is a constraint of the plan (below) and the law's saturation
thresholds:
  settle_band_deg: 2.0      # the plan ends with every joint within this of upright (less its margin)
  hyperextension_deg: 2.0   # the knee stays below this (less its margin)
  destabilised_deg: 95.0
torque_limit_nm: 17.2       # the actuators' peak torque (Sect. 2): the plan's bound (less its margin)
                            #   and the tracking law's saturation
speed_limit_deg_s: 480.0    # the knee's and hip's speed bound at every collocation point, checked between them
                            #   by the replay: the actuators' 480 deg/s (Sect. 2), where the rig faults (SPEED)
collocation:                # Radau on savable's graded mesh: 5 ms intervals first, growing to 5 s
  intervals: 40
  degree: 4
  scheme: radau
  first_interval_s: 0.005
  refine_rounds: 2          # an optimum the replay rejects: its failing intervals halved, solved again (up to twice)
solver:                     # IPOPT (with MUMPS), as CasADi ships it
  max_iter: 3000
  tol: 1.0e-6
  constraint_tol: 1.0e-6
  margin_max_iter: 1000     # every level but the last stops here (levels with no optimum took 609-3000
                            # iterations, 21-215 s; at 1000 the coarse map's library is the unlimited one
                            # bit for bit, at 300 one plan changed); null: max_iter for every level
replay:                     # each interval re-run on the compiled RK4, judged on the exact thresholds
  dt_s: 0.001
  angle_tol_deg: 0.05
  zmp_tol_m: 0.001
  defect_deg: 0.1
  speed_defect_deg_s: 10.0
  speed_tol_deg_s: 1.0      # over the speed limit
# Back-off margins, tried in this order, each level no larger than the one before (tight first). A
# least-effort optimum rides its constraints (knee at the threshold, ZMP at the heel, the end state at
# the band's edge, the torque at the limit) and a tracked copy spills over; the margins give the
# feedback that room. The first level whose optimum IPOPT finds and the replay confirms is the plan;
# where none does, the next (looser) level is tried. The last level is savable's own problem.
margins:
  - knee_deg: 1.0           # knee kept 1 deg below the hyperextension threshold (at most +1 deg)
    zmp_m: 0.025            # ZMP kept 25 mm inside the heel and the toe (at 10 mm a torque or sensor
                            #   noise pushed the tracked ZMP 1-3 mm past the heel early in the rise)
    band_deg: 1.5           # the plan ends within 0.5 deg of upright
    torque_nm: 2.0          # the plan's torques within 15.2 Nm: 2 Nm left for the feedback
  - knee_deg: 0.5
    zmp_m: 0.015
    band_deg: 1.0
    torque_nm: 1.0
  - knee_deg: 0.2
    zmp_m: 0.008
    band_deg: 0.5
    torque_nm: 0.5
  - knee_deg: 0.1           # savable's back-off (solver.backoff_* there), no torque margin
    zmp_m: 0.002
    band_deg: 0.1
    torque_nm: 0.0
  - knee_deg: 0.0           # the exact thresholds
    zmp_m: 0.0
    band_deg: 0.0
    torque_nm: 0.0
# Time-varying LQR about the plan: u = sat(u_ref(t) + K(t) (x_ref(t) - x)), K = R^-1 B^T P with the
# Riccati ODE integrated backwards from the upright LQR's cost-to-go (the continuous ARE at upright).
tvlqr:
  # state error [q1, q2, q3 (rad), qd1, qd2, qd3 (rad/s)] about the reference: 1 deg of error costs
  # as much as 0.55 Nm of correction, and 1 deg/s of speed error as much as 0.14 deg of angle error
  # (chosen on the robustness benchmark, docs/plan.md: 200 and 2 scored 49%, these 60%)
  Q:
    - [1000.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    - [0.0, 1000.0, 0.0, 0.0, 0.0, 0.0]
    - [0.0, 0.0, 1000.0, 0.0, 0.0, 0.0]
    - [0.0, 0.0, 0.0, 20.0, 0.0, 0.0]
    - [0.0, 0.0, 0.0, 0.0, 20.0, 0.0]
    - [0.0, 0.0, 0.0, 0.0, 0.0, 20.0]
  R:                        # torque correction [knee, hip], Nm
    - [1.0, 0.0]
    - [0.0, 1.0]
  terminal_Q: null          # the upright LQR's weights: null = Q and R above
  terminal_R: null
  terminal_friction_mode: viscous   # the upright linearisation's friction, as synthesize's LQR (viscous|smoothed|paper)
  knot_dt_s: 0.001          # the stored tables' spacing, s (3001 knots over 3 s); linear in t between.
                            #   A plan's first 5 ms interval can swing a torque by 25 Nm (knee -7.5, hip
                            #   -10 deg): 5 ms knots missed the speeds' curve within it by 5-10 deg/s, and
                            #   the feedback on that error pushed the ZMP 1.9 mm past the plan's (docs/plan.md)
  riccati_method: LSODA     # scipy solve_ivp's method for the backward sweep
  rtol: 1.0e-10
  atol: 1.0e-10
# The tracking law run on the plan's own plant from its start (numpy RK4), reported and stored
check:
  duration_s: 5.0           # the horizon and 2 s of the upright LQR
  dt_s: 0.001
