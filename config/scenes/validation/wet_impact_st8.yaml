# Wet sphere-wall impact, approach St ~ 8 (docs/validation_wet_impact.md).
# Solver units: D_p = 1, rho_f = 1, approach speed about 1. The sphere starts 1.5 D_p above the wall with
# velocity -u0 in fluid at rest; gravity sized for a terminal speed of 1 (Schiller-Naumann). Measured by
# tests/test_validation_wet_impact.py (python tests/test_validation_wet_impact.py runs all cases).
name: wet_impact_st8
description: "sphere (rho_p/rho_f = 8) driven onto the bottom wall at an approach Stokes number of about 8 (St = rho_p u D_p / (9 mu_f), u at a gap of 0.5 D_p)"
domain: {size_in_diameters: [4, 5, 4]}
grid: {cells_per_diameter: 16}
fluid: {density: 1.0, viscosity: 0.0888888889}
gravity: {vector: [0.0, -0.4093949758, 0.0]}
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
time: {t_end: 4.5, cfl: 0.5}
output: {history_every: 1}
validation:
  - quantity: rebound_height_over_D
    value: 0.0
    tolerance: 0.01
    relative: false
    source: "Joseph, Zenit, Hunt & Rosenwinkel, J. Fluid Mech. 433:329 (2001), abstract: no rebound below St ~ 10, e -> e_dry above St ~ 500; Gondret et al. (2002): St_c ~ 10"
    note: "largest gap after the first contact, / D_p; 0.01 D_p is about 7 zeta_min: a sphere below it has not left the roughness layer"
  - quantity: e_0.1D
    value: 0.012
    tolerance: 0.02
    relative: false
    source: "Legendre et al. (2005, 2006) fit e/e_dry = exp(-35/St) of the data of Gondret et al. (2002) and Joseph et al. (2001), e_dry = 0.97"
    note: "no rebound through 0.1 D_p: e_0.1D = 0"
