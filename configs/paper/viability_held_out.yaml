# orthosis viability on the held-out grid of the designs (docs/synthesis.md): the default grid of
# viability.yaml twice as fine and offset by half its spacing, so that no cell is a design cell
# (orthosis_cli.design.viability.held_out_grid; a test pins the two together).
grid:
  knee_deg: [-29.375, -0.625]
  hip_deg: [-19.375, 59.375]
  knee_points: 24           # 1.25 deg
  hip_points: 64            # 1.25 deg
duration_s: 5.0
plant:
  ankle_stiffness: true
  ankle_damping: true
  viscous: true
  coulomb: true
  bias: true
  torque_limit_nm: null
thresholds:
  settle_band_deg: 2.0
  hyperextension_deg: 2.0
  destabilised_deg: 95.0
# Compiled fixed-step RK4; metrics sampled at every step. A cell stops early once it has
# destabilised or come to rest well inside the settling band (classifications unchanged:
# see docs/simulation.md).
engine:
  dt_s: 0.001
  early_stop: true
  rest_speed_deg_s: 0.05
  rest_margin_deg: 0.5
  rest_torque_margin_nm: 0.1
chunk_cells: 64
