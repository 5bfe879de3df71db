# Table 3: ankle stiffness model (Eq. 8, theta_p in the plantarflexion term).
kind: orthosis/ankle-params
schema_version: 1
k_p_nm_per_rad: 57.1
k_d_nm_per_rad: 109.0
theta_p_rad: -0.0593
theta_d_rad: -0.0978
theta_0_rad: -0.0665
beta_rad: 0.0103
