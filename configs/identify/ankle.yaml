# identify-ankle (Sect. 2.3, Eq. 8).  Angles in radians, moments in Nm.
# Points whose |moment| exceeds this fraction of the sweep's peak seed the straight-line fits
# that give the initial guess (k_p, theta_p and k_d, theta_d); the rest is the transition.
linear_fraction: 0.5
# A sweep wider than this is taken for degrees (the prosthetic foot travels a few tenths of a rad).
max_angle_span_rad: 1.0
min_points: 12
min_points_per_side: 3
# Refuse a fit whose Jacobian, with unit-norm columns, is worse conditioned than this.
max_condition: 1.0e+4
