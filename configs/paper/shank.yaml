# Table 4: shank model (Eq. 9).
kind: orthosis/shank-params
schema_version: 1
mass_moment_kg_m: 0.00415          # m1 x1
inertia_kg_m2: 0.00452             # I1 + m1 x1^2
plantar_damping_nm_s_per_rad: 0.0176
dorsi_damping_nm_s_per_rad: 0.0266
