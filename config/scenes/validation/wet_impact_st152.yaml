# Wet sphere-wall impact, approach St ~ 152 (docs/validation_wet_impact.md).
# Solver units: D_p = 1, rho_f = 1, approach speed about 1. The sphere starts 1.5 D_p above the wall with
# velocity -u0 in fluid at rest; g from the Froude number of the experiment. Measured by
# tests/test_validation_wet_impact.py (python tests/test_validation_wet_impact.py runs all cases).
name: wet_impact_st152
description: "replica of the St = 152 sphere-wall impact of Gondret et al. (2002) ([B17] Table 1): rho_p/rho_f = 8.342, Re = 164 and u_in/sqrt(g D) = 3.410 at u_in = 1"
domain: {size_in_diameters: [4, 5, 4]}
grid: {cells_per_diameter: 16}
fluid: {density: 1.0, viscosity: 0.006097561}
gravity: {vector: [0.0, -0.0859960552, 0.0]}
initial: {flow: rest}
particles:
  - diameter: 1.0
    density_ratio: 8.342
    position_in_diameters: [2.0, 2.0, 2.0]
    velocity: [0.0, -1.16, 0.0]
    angular_velocity: [0.0, 0.0, 0.0]
    motion: free
ibm: {forcing: loops}          # as in [B17], whose calibration of zeta_min this model takes over. With the
                              # default forcing (cg here) zeta_min = 5.7e-3 R_p matches Gondret's St = 27 case,
                              # but 4 of the 21 wet-impact entries then fail (docs/validation_wet_impact.md,
                              # "The default forcing and the calibration of zeta_min"): kept on the loops
collisions: {}                # silicate defaults of [B17]: e_dry = 0.97, zeta_min = 3e-3 R_p, St_crit = 5
time: {t_end: 5.5, cfl: 0.5}
output: {history_every: 1}
validation:
  - quantity: e_0.1D
    value: 0.84
    tolerance: 0.06
    relative: false
    source: "Gondret, Lance & Petit, Phys. Fluids 14:643 (2002), trajectory data as distributed with PARTIES (m-jalabert/PARTIES-VoF-IBM, PARTIES/testcases/Gondret_Testcase/Reference_data/gondret152_expy.dat)"
    note: "rebound speed at 0.1 D_p read from the trajectory (0.49 m/s) over the approach speed 0.59 m/s; reading uncertainty +-0.03"
  - quantity: gap_over_D_at_0.5tref
    value: 1.157
    tolerance: 0.15
    source: "Gondret, Lance & Petit, Phys. Fluids 14:643 (2002), trajectory data as distributed with PARTIES (m-jalabert/PARTIES-VoF-IBM, PARTIES/testcases/Gondret_Testcase/Reference_data/gondret152_expy.dat)"
    note: "gap / D_p half a t_ref = sqrt(D_p/g) after the contact"
  - quantity: e_0.1D
    value: 0.77
    tolerance: 0.07
    relative: false
    source: "Legendre et al. (2005, 2006) fit e/e_dry = exp(-35/St) of the data of Gondret et al. (2002) and Joseph et al. (2001), e_dry = 0.97"
    note: "e at 0.1 D_p as the experiments define it: rebound speed when the gap rises through 0.1 D_p over the approach speed when it falls through 0.5 D_p (before the wall is felt); tolerance = the fit's distance from Gondret's own St = 27 / 152 trajectories"
  - quantity: e_contact
    value: 0.97
    tolerance: 0.04
    relative: false
    source: "[B17] Sec. 3.2 and 4.5 with Ray, Kempe & Froehlich (2015): fluid forces off in contact for St > St_crit, so u_out/u_in = e_dry within about 1.5 % (minus the buoyant-weight impulse)"
    note: "u_out / u_in with u_in the approach speed the model freezes at contact start; 0.04 = 1.5 % fit error + the buoyant-weight impulse + step-end sampling"
