# identify-thigh-torso (Sect. 2.5, Eq. 10).  Angles in radians, torques in Nm, time in seconds.
# MATLAB csaps smoothing parameter.  The paper used 0.99 at a sample rate it does not give; what
# carries over between rates is the half-gain frequency (p / ((1 - p) dt))^(1/4) / (2 pi).
# At the rig's 500 Hz, 0.99 gives 2.4 Hz: it removes the acceleration content at the velocity
# reversals (Coulomb friction) and biases d_k by about +50% on the shipped data.  0.9999 (7.5 Hz) keeps it
# while still averaging the encoder noise.  Use --set smoothing_p=0.99 for the paper's value.
smoothing_p: 0.9999
thigh_length_m: 0.301          # L2 (Table 1)
gravity_m_per_s2: 9.81
sign_smoothing_rad_per_s: 0.05 # sgn(v) ~ 2 S_0.05(v) - 1 (Sect. 2.5)
edge_trim_s: 0.5
max_angle_span_rad: 3.141592653589793
min_samples: 50
max_condition: 1.0e+4
