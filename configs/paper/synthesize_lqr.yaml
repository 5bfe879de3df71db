# orthosis synthesize --type lqr: Sect. 4.1's LQR synthesis (Eq. 24-25).
# 24 log-Cholesky weight variables (Q 6x6, R 2x2), Riccati gain, quasi-Newton from each start.
objective:                     # Eq. 18-19, the same objective analyze reports
  w_real: 10.0
  w_imag: 1.0
  p_limit_nm_per_rad: 100.0
  d_limit_nm_s_per_rad: 10.0
friction_mode: viscous         # viscous (default) | smoothed | paper (Table 7)
starts: 100
sampling_budget: 200000        # most weight vectors drawn to find the feasible starts
selection: lowest-J            # lowest-J | lowest-J-stable-feasible
lqr:
  method: BFGS                 # BFGS | L-BFGS-B
  maxiter: 200
  gtol: 1.0e-05
  eps: 1.0e-06                 # finite-difference step of the gradient
  start_range: 3.0             # starts uniform in [-3, 3]^24 (diagonal factors in [e^-3, e^3])
