# Wet sphere-wall impact, approach St ~ 16 (docs/validation_wet_impact.md).
# Solver units: D_p = 1, rho_f = 1, approach speed about 1. The sphere starts 1.5 D_p above the wall with
# velocity -u0 in fluid at rest; gravity sized for a terminal speed of 1 (Schiller-Naumann). Measured by
# tests/test_validation_wet_impact.py (python tests/test_validation_wet_impact.py runs all cases).
name: wet_impact_st16
description: "sphere (rho_p/rho_f = 8) driven onto the bottom wall at an approach Stokes number of about 16 (St = rho_p u D_p / (9 mu_f), u at a gap of 0.5 D_p)"
domain: {size_in_diameters: [4, 5, 4]}
grid: {cells_per_diameter: 16}
fluid: {density: 1.0, viscosity: 0.0444444444}
gravity: {vector: [0.0, -0.2598425467, 0.0]}
initial: {flow: rest}
particles:
  - diameter: 1.0
    density_ratio: 8.0
    position_in_diameters: [2.0, 2.0, 2.0]
    velocity: [0.0, -1.0, 0.0]
    angular_velocity: [0.0, 0.0, 0.0]
    motion: free
ibm: {forcing: loops}          # as in [B17], whose calibration of zeta_min this model takes over. With the
                              # default forcing (cg here) zeta_min = 5.7e-3 R_p matches Gondret's St = 27 case,
                              # but 4 of the 21 wet-impact entries then fail (docs/validation_wet_impact.md,
                              # "The default forcing and the calibration of zeta_min"): kept on the loops
collisions: {}                # silicate defaults of [B17]: e_dry = 0.97, zeta_min = 3e-3 R_p, St_crit = 5
time: {t_end: 5.0, cfl: 0.5}
output: {history_every: 1}
validation:
  - quantity: e_0.1D
    value: 0.109
    tolerance: 0.12
    relative: false
    source: "Legendre et al. (2005, 2006) fit e/e_dry = exp(-35/St) of the data of Gondret et al. (2002) and Joseph et al. (2001), e_dry = 0.97"
    note: "e at 0.1 D_p as the experiments define it: rebound speed when the gap rises through 0.1 D_p over the approach speed when it falls through 0.5 D_p (before the wall is felt); tolerance = the fit's distance from Gondret's own St = 27 / 152 trajectories"
  - quantity: e_contact
    value: 0.97
    tolerance: 0.04
    relative: false
    source: "[B17] Sec. 3.2 and 4.5 with Ray, Kempe & Froehlich (2015): fluid forces off in contact for St > St_crit, so u_out/u_in = e_dry within about 1.5 % (minus the buoyant-weight impulse)"
    note: "u_out / u_in with u_in the approach speed the model freezes at contact start; 0.04 = 1.5 % fit error + the buoyant-weight impulse + step-end sampling"
