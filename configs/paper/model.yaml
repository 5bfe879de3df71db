# The orthosis-dummy model of Laubscher, Farris & Sawicki (2020).
# Units are in the key names; angles in radians unless the key says _deg.
kind: orthosis/model
schema_version: 1
description: >-
  Paper model: Table 1 link lengths, Table 6 base parameters, Table 3 ankle
  stiffness (Eq. 8 with theta_p in the plantarflexion term), plus the
  assumptions the paper does not state (see the comments below).

links:                      # Table 1
  shank_length_m: 0.300
  thigh_length_m: 0.301
  trunk_length_m: 0.472

inertial:                   # Table 6, Phi_1..Phi_6 (Eq. 1)
  phi1_kg_m: 2.8450
  phi2_kg_m2: 0.8568
  phi3_kg_m: 2.5714
  phi4_kg_m2: 0.7428
  phi5_kg_m: 1.1799
  phi6_kg_m2: 0.3299

friction:                   # Table 6, Phi_7..Phi_14 (Eq. 9, 10, 12)
  ankle_plantar_damping_nm_s_per_rad: 0.0176   # d_ap
  ankle_dorsi_damping_nm_s_per_rad: 0.0266     # d_ad
  knee_viscous_nm_s_per_rad: 0.2652            # d_k
  hip_viscous_nm_s_per_rad: 0.2228             # d_h
  knee_coulomb_nm: 0.6882                      # c_k
  hip_coulomb_nm: 0.6038                       # c_h
  knee_bias_nm: 0.1615                         # b_k
  hip_bias_nm: -0.3126                         # b_h

ankle_stiffness:            # Table 3 (Eq. 8)
  k_p_nm_per_rad: 57.1
  k_d_nm_per_rad: 109.0
  theta_p_rad: -0.0593
  theta_d_rad: -0.0978
  theta_0_rad: -0.0665
  beta_rad: 0.0103

assumptions:                # not given by the paper: chosen, documented, configurable
  # Shank mass m_1. Only the ZMP uses it (through the total mass); the
  # dynamics need only Phi. About 1 kg for a pediatric dummy shank + orthosis.
  shank_mass_kg: 1.0
  # Measured thigh-torso mass m_2 + m_3 (Sect. 2.6, used in Eq. 11).
  thigh_torso_mass_kg: 9.47
  # Mass the feet carry in the ZMP denominator. null = the pendulum's own
  # mass (shank + thigh-torso = 10.47 kg). The paper's "ZMP stays inside" claim
  # needs about 23 kg (an 8-year-old's whole body); see the README.
  supported_mass_kg: null
  # Ankle axis above the ground (prosthetic foot), for the ZMP (Eq. 5).
  ankle_height_m: 0.05
  # Support region along the walking direction, anterior positive, about the ankle.
  support_heel_m: -0.035
  support_toe_m: 0.110
  # Ankle damping switch q_r (Eq. 9), relative to upright: the paper found it
  # "manually"; Table 7 implies it sits at upright.
  ankle_damping_threshold_rad: 0.0
  # Sigmoid width used to blend d_ap/d_ad in simulation.
  ankle_damping_switch_width_rad: 0.002
  # sgn(v) ~ 2 S_w(v) - 1 with w = 0.05 rad/s (Sect. 2.5).
  sign_smoothing_rad_per_s: 0.05
  # A balanced initial condition (Eq. 21) is admissible only if its ankle
  # angle lies in this range about upright (a prosthetic foot's travel).
  balanced_ankle_range_deg: [-30.0, 30.0]
  gravity_m_per_s2: 9.81
