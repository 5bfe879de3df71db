# Table 5: thigh-torso model (Eq. 10).
kind: orthosis/thigh-torso-params
schema_version: 1
thigh_mass_moment_kg_m: 2.5714     # m2 x2 + m3 L2
thigh_inertia_kg_m2: 0.7428        # I2 + m2 x2^2 + m3 L2^2
trunk_mass_moment_kg_m: 1.1799     # m3 x3
trunk_inertia_kg_m2: 0.3299        # I3 + m3 x3^2
knee_viscous_nm_s_per_rad: 0.2652
hip_viscous_nm_s_per_rad: 0.2228
knee_coulomb_nm: 0.6882
hip_coulomb_nm: 0.6038
knee_bias_nm: 0.1615
hip_bias_nm: -0.3126
