# A bed of mobile spheres sheared by laminar channel flow (issue 17; the case of Kidanemariam &
# Uhlmann 2014, Int. J. Multiphase Flow 67, and of Aussillous et al. 2013, J. Fluid Mech. 736).
# Solver units: rho_f = 1, Ly = 1, u_ref = 1 (the clear channel's bulk velocity). The bed is built
# at the start of the run (docs/methods.md §12): 300 grains settle in still fluid onto the bottom
# wall to a bed about 4 D high, whose bottom layer is fixed (roughness). gravity.shields is the
# Shields number of the clear channel's wall stress; the bed's own Shields number is measured from
# the fluid stress at the bed's surface (rollsphere.analysis.bed).
name: bed
description: thick bed of mobile spheres (rho_p/rho_f = 2.5) under laminar channel flow
domain: {size_in_diameters: [8, 12, 8]}
grid: {cells_per_diameter: 8}
fluid: {density: 1.0}
driving: {re_ref: 10}
gravity: {shields: 0.5}
initial: {flow: rest}
bed: {count: 300, diameter: 0.08333333333333333, density_ratio: 2.5, fixed_bottom_layer: true, seed: 1,
      settle: {loose_fraction: 0.3}}
collisions: {lubrication_stability: true}   # beds need it: grains rest within lubrication range
ibm: {forcing: auto}
# dt_max: the resting contacts' period at the contact model's stiffness floor (overlap 1e-3 R_p under
# a grain's weight) is 2 pi sqrt(1e-3 R_p / (1.5 |g|)) = 0.011 here; 30 particle sub-steps (dt/15)
# per period need dt <= 0.0054 (docs/methods.md §12: at the first step's dt of 0.023 the bed blew up)
time: {t_end: 20, unit: t_ref, cfl: 0.5, dt_max: 0.005}
# the grains' forces are in the budget ledger (Eqs. 15-16); the history keeps every grain's state
# (the bed's measures need it) and the forces of the grains listed in history_particles
output: {checkpoint_every: 200, history_every: 5, history_particles: []}
budgets: {enabled: true, window_steps: 1}
