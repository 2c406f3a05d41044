# Near-wall validation, translation at delta/a = 0.25 (issue 13; docs/validation_near_wall.md).
# Generated from rollsphere.studies.near_wall.scene('translation', 0.25, 24, box=(4, 8, 4), t_end=6)
# (markers retracted by 0.3 h, which the near-wall runs favour and the paper scene uses; wall clearance 1.5 h).
# Steady to about 1e-3 at t = 6 (slowest viscous time ly^2/(pi^2 nu) = 6.5);
# `rollsphere near-wall DIR` gives the coefficients of the steady limit (Aitken).
# Resolution sweep: --set grid.cells_per_diameter=12 | 16 | 24.
name: near_wall_translation_0.25
domain:
  size_in_diameters:
  - 4.0
  - 8.0
  - 4.0
grid:
  cells_per_diameter: 24
fluid:
  density: 1.0
  viscosity: 1.0
walls:
  bottom_velocity:
  - -0.01
  - 0.0
  top_velocity:
  - -0.01
  - 0.0
driving:
  hold_bulk_velocity: true
initial:
  flow: laminar
particles:
- diameter: 1.0
  density_ratio: 1.0
  position_in_diameters:
  - 2.0
  - 0.625
  - 2.0
  velocity:
  - 0.0
  - 0.0
  - 0.0
  angular_velocity:
  - 0.0
  - 0.0
  - 0.0
  motion: fixed
ibm:
  wall_clearance: 1.5
  marker_retraction: 0.3
time:
  t_end: 6.0
  dt: 0.02
output:
  history_every: 10
validation:
- quantity: f_t = -particles[0].force_hydro_lubricated_x / 0.0942477796076938 at t_end
  value: 1.859113
  tolerance: 0.03
  source: Chaoui & Feuillebois, Q. J. Mech. Appl. Math. 56:381 (2003), Tables 9-13 (small-gap expansions
    for delta/a <= 0.1, Pade approximants above; they refine O'Neill, Mathematika 11:67 (1964) and Dean
    & O'Neill, Mathematika 10:13 (1963)); rollsphere.analysis.exact.sphere_wall_resistance
  note: resolved (markers retracted by 0.3 h) + tangential lubrication below the resolved gaps of collisions.tangential_range (0.63 h force, 0.50 h torque at 24 cells per diameter; force_hydro_lubricated); box error and
    resolution in docs/validation_near_wall.md
- quantity: c_t = -particles[0].torque_hydro_lubricated_z / 0.06283185307179587 at t_end
  value: 0.03956
  tolerance: 0.055773
  relative: false
  source: Chaoui & Feuillebois, Q. J. Mech. Appl. Math. 56:381 (2003), Tables 9-13 (small-gap expansions
    for delta/a <= 0.1, Pade approximants above; they refine O'Neill, Mathematika 11:67 (1964) and Dean
    & O'Neill, Mathematika 10:13 (1963)); rollsphere.analysis.exact.sphere_wall_resistance
  note: the small cross coefficient, checked to 3% of the diagonal one (f_t = 1.8591), the size that matters
    in the resistance
description: 'near-wall validation (issue 13): fixed sphere, walls at -U = -0.01: the sphere translates
  at U relative to them; gap delta/a = 0.25, creeping flow (U a/nu = 0.005), box 4 x 8 x 4 D_p with the
  flux held at that of an unbounded channel (driving.hold_bulk_velocity)'
