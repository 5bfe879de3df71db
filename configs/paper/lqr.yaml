# Linear-quadratic regulator of Eq. 25: u = -P (q - q0) - D qdot.
kind: orthosis/controller
schema_version: 1
type: linear
description: "Paper LQR gains (Eq. 25)"
linear:
  P_nm_per_rad:
    - [51.0, 39.0, 20.0]
    - [-20.0, -12.0, 19.0]
  D_nm_s_per_rad:
    - [10.0, 8.2, 4.6]
    - [-6.2, -1.2, 2.2]
