# Nonlinear MPC (issue 25, beyond the paper): every period_s, one real-time iteration (a Gauss-Newton
# SQP step, warm from the last solution) of the stand-up's optimal-control problem from the measured
# state, and the first interval's torque held until the next period. See docs/mpc.md.
type: mpc
description: nonlinear MPC, one real-time iteration per 10 ms (CasADi, HPIPM)
mpc:
  intervals: 25               # the horizon: 25 intervals of 20 ms, 0.5 s (the double-pendulum
  interval_s: 0.02            #   benchmark's acados MPC: N = 20, 0.5 s)
  substeps: 2                 # RK4 steps per interval in the prediction
  period_s: 0.01              # re-plan every 10 ms: every 5th period of the rig's 500 Hz, torque held between
  torque_limit_nm: 17.2       # the actuators' peak torque (Sect. 2)
  hyperextension_deg: 2.0     # the knee threshold of every map ...
  knee_margin_deg: 0.5        #   ... less this: the prediction's knee stays below 1.5 deg
  zmp_margin_m: 0.005         # the ZMP kept 5 mm inside the heel and the toe
  Q: [[1000, 0, 0, 0, 0, 0], [0, 1000, 0, 0, 0, 0], [0, 0, 1000, 0, 0, 0],
      [0, 0, 0, 20, 0, 0], [0, 0, 0, 0, 20, 0], [0, 0, 0, 0, 0, 20]]   # on x - upright, rad and rad/s
  R: [[10, 0], [0, 10]]       # on the torques, Nm; the terminal cost is the upright LQR's of Q, R. At R = 1
                              #   the rig's unmodelled friction (truth extra_friction) set off a torque
                              #   oscillation at the heel's ZMP bound and a joint-limit fault at 2.6 s;
                              #   at 10 it settled in 1.09 s (docs/mpc.md)
  terminal_friction_mode: viscous
  plant:                      # the prediction model: Fig. 8's plant
    ankle_stiffness: true
    ankle_damping: true
    viscous: true
    coulomb: true
    bias: true
  solver:
    qp: hpipm                 # stage-structured interior point (a step with daqp: 17x slower here)
    max_iter: 100             # the QP's iterations
    sqp_iterations: 1         # SQP steps a period at most: 1 is the real-time iteration (3: 35.9% of the
    sqp_step_tol: 0.05        #   default grid viable, not 30.3%, at 2.7x the median solve time; docs/mpc.md);
                              #   fewer once a step moves the torque to apply by less than this, Nm
    inf_bound: 1.0e4          # HPIPM's stand-in for an infinite bound (at 1e8 it did not converge)
    compile: true             # the linearisation compiled to C once (cached), 12x CasADi's VM
  overrun: count              # a solve longer than period_s is counted; 'fault' stops the run
  asynchronous: false         # true: solve in a process beside the rig's host, from the state predicted a
                              #   period on, the torque one period late (docs/mpc.md: the rig)
