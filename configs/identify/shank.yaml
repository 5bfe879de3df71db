# identify-shank (Sect. 2.4, Eq. 9).  Angles in radians, time in seconds.
# MATLAB csaps smoothing parameter, as in the paper.  With time in seconds the spline's
# half-gain frequency is (p / ((1 - p) dt))^(1/4) / (2 pi): about 75 Hz at the rig's 500 Hz, above the
# shank's ~28 Hz oscillation and its first harmonics.
smoothing_p: 0.99999999
gravity_m_per_s2: 9.81
# Dropped right after each cut (the experimenter's hand disturbs the shank), then at both ends of
# each fitted segment (the natural spline forces f'' = 0 there).
trim_after_release_s: 0.04
edge_trim_s: 0.01
# m1 x1 (kg m) held at a separately measured value (weigh the foot-shank and find its balance
# point) instead of estimated: its gravity torque is below 0.002 Nm in these trials, smaller than
# the spline's error in (I1 + m1 x1^2) qdd1, and its column g cos q1 is nearly collinear with qdd1
# for a lightly damped oscillation.  Estimating it (null) moves inertia-sized errors into m1 x1 and
# wrecks Phi_1; see docs/identification.md.  The value here is the paper's Table 4.
mass_moment_kg_m: 0.00415
# q_r - pi/2 (rad): null searches the value that minimises the residual (paper: found manually).
damping_threshold_rad: null
search_quantiles: [0.1, 0.9]
search_points: 201
max_angle_span_rad: 1.0
min_samples: 50
max_condition: 1.0e+4
