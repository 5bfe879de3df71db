# The LQR of Eq. 25 with integral action on the actuated joints' errors (beyond the paper: Sect. 5
# saw a 1.9 deg error at rest). u = -P (q - q0) - D qdot - KI int([q2, q3]) dt, with clamping
# anti-windup: the integrators hold while either command is at 17.2 Nm, and each integral stays
# within 0.2 rad s. KI from a scan on configs/paper/model.yaml (docs/controllers.md); the augmented
# 8x8 loop is stable (orthosis analyze).
kind: orthosis/controller
schema_version: 1
type: linear
description: "LQR of Eq. 25 with integral action on the knee and hip errors"
linear:
  P_nm_per_rad:
    - [51.0, 39.0, 20.0]
    - [-20.0, -12.0, 19.0]
  D_nm_s_per_rad:
    - [10.0, 8.2, 4.6]
    - [-6.2, -1.2, 2.2]
integral:
  KI_nm_per_rad_s:
    - [3.0, 0.0]
    - [0.0, 3.0]
  state_limit_rad_s: 0.2
  torque_limit_nm: 17.2
