# Objective of Eq. 18-19 and the linearisation's friction mode.
objective:
  w_real: 10.0
  w_imag: 1.0
  p_limit_nm_per_rad: 100.0
  d_limit_nm_s_per_rad: 10.0
# viscous (default, physically sound) | smoothed | paper (reproduces Table 7)
friction_mode: viscous
