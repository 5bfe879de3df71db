# identify-shank for a lab's CSV export (datasets/shank_release_lab.csv): the shipped settings of
# configs/identify/shank.yaml, plus the file's own column names and units.  The delimiter (here ';',
# with decimal commas) is detected.
smoothing_p: 0.99999999
gravity_m_per_s2: 9.81
trim_after_release_s: 0.04
edge_trim_s: 0.01
mass_moment_kg_m: 0.00415   # held, as in shank.yaml (docs/identification.md)
damping_threshold_rad: null
search_quantiles: [0.1, 0.9]
search_points: 201
max_angle_span_rad: 1.0
min_samples: 50
max_condition: 1.0e+4
columns:                    # quantity: the CSV's column
  trial: Trial
  t: Time [ms]
  angle: Angle [deg]
  release_time: Release [ms]
units:                      # quantity: its unit (s|ms, rad|deg, Nm|Nmm|mNm)
  t: ms
  release_time: ms
  angle: deg
delimiter: auto
