# orthosis synthesize --type mbc: Sect. 4.1's momentum-based controller synthesis.
# 100 feasible random starts in [-100, 100]^8, simulated annealing from each.
objective:                     # Eq. 18-19, the same objective analyze reports
  w_real: 10.0
  w_imag: 1.0
  p_limit_nm_per_rad: 100.0
  d_limit_nm_s_per_rad: 10.0
# how friction enters the linearisation: viscous (default) | smoothed | paper (Table 7)
friction_mode: viscous
starts: 100
bounds: [-100.0, 100.0]        # every MBC gain (k_h0 .. k_k)
sampling_budget: 200000        # most candidate points drawn to find the feasible starts
# lowest-J | lowest-J-stable-feasible (the paper hand-picked among the lowest)
selection: lowest-J
annealing:                     # scipy.optimize.dual_annealing, per start
  maxiter: 300
  initial_temp: 5230.0
  restart_temp_ratio: 2.0e-05
  visit: 2.62
  accept: -5.0
  maxfun: 10000000
  local_search: true
