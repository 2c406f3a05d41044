# The paper's case: Biegert, Vowinckel, Hua & Meiburg, "Stress balance for a viscous flow with a
# single rolling particle". Solver units: rho_f = 1, Ly = 1, u_ref = 1 (so D_p = 0.5, mu_f = 0.1).
name: paper
description: heavy sphere (rho_p/rho_f = 2.1) rolling on the bottom wall of laminar Poiseuille flow
domain: {size_in_diameters: [2, 2, 2]}
grid: {cells_per_diameter: 24}
fluid: {density: 1.0}
driving: {re_ref: 10}
gravity: {shields: 0.05}          # docs/methods.md §1: theta = sigma_ref / ((rho_p - rho_f) |g| D_p)
initial: {flow: laminar}
particles:
  - diameter: 0.5
    density_ratio: 2.1
    position_in_diameters: [1.0, 0.5, 1.0]   # resting on the wall, centred in x and z
    velocity: fluid
    angular_velocity: fluid
    motion: free
ibm: {forcing: auto, forcing_loops: 2, inner_fluid: integrated, marker_retraction: 0.3}   # auto: cg here (rho_p/rho_f >= 1.5)
# Markers retracted by 0.3 h [B12], as the near-wall validation chose (docs/validation_near_wall.md:
# c_r at delta/a = 1 +8.1 % on the surface, 0.0 % retracted, at 24 cells per diameter); the
# tangential lubrication's resolved gaps (collisions.tangential_range) are fitted with them.
time: {t_end: 2.5, unit: t_ref, cfl: 0.5}
output: {snapshots: [], checkpoint_every: 100}
budgets: {enabled: true, window_steps: 1}
