# Inputs of Eq. 11 besides the three parameter sets, and the assumptions the
# assembled model carries (same as configs/paper/model.yaml).
links:
  shank_length_m: 0.300     # L1
  thigh_length_m: 0.301
  trunk_length_m: 0.472
assumptions:
  shank_mass_kg: 1.0
  thigh_torso_mass_kg: 9.47 # m2 + m3, measured
  supported_mass_kg: null
  ankle_height_m: 0.05
  support_heel_m: -0.035
  support_toe_m: 0.110
  ankle_damping_threshold_rad: 0.0
  ankle_damping_switch_width_rad: 0.002
  sign_smoothing_rad_per_s: 0.05
  balanced_ankle_range_deg: [-30.0, 30.0]
  gravity_m_per_s2: 9.81
