# orthosis simulate: crouch-to-stand from the balanced, crouched start of Sect. 4.1.
# Angles relative to upright (deg): knee flexion and ankle plantarflexion are negative,
# hip flexion positive. ankle_deg: null solves Eq. 21 for balance (about +3.98 deg here).
initial:
  knee_deg: -23.6
  hip_deg: 54.0
  ankle_deg: null
  velocities_deg_s: [0.0, 0.0, 0.0]
duration_s: 5.0
# The plant of Fig. 8; each non-nominal term of Eq. 12 can be switched off.
plant:
  ankle_stiffness: true     # u1 = -M_a (Eq. 8)
  ankle_damping: true       # d_ap / d_ad about q_r
  viscous: true             # knee/hip d_k, d_h
  coulomb: true             # c_k, c_h with sgn ~ 2 S_0.05 - 1
  bias: true                # b_k, b_h
  torque_limit_nm: null     # actuator saturation (e.g. 17.2 for the paper's short-duration limit)
# rk4: fixed step dt_s (the viability engine's scheme); RK45/DOP853/LSODA/Radau/BDF: scipy
# solve_ivp with rtol/atol. Metrics are computed on the samples.
integrator:
  method: rk4
  dt_s: 0.001
  rtol: 1.0e-8
  atol: 1.0e-10
  sample_rate_hz: 1000.0
thresholds:
  settle_band_deg: 2.0      # settled: every joint within this of upright and staying
  hyperextension_deg: 2.0   # knee beyond +2 deg fails (Sect. 4.2)
  destabilised_deg: 95.0
