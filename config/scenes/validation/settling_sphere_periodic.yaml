# Issue 3, validation case 2 of sessions 1-2, superseded by the tall box of settling_sphere.yaml:
# here the sphere settles into its own wake every 6 D_p and the walls in y make the reference
# velocity and the box correction ambiguous (docs/validation_ibm.md, case 2). Kept for the record.
# Solver units: rho_f = 1, D_p = 1, rho_p/rho_f = 2, nu = 0.2. Gravity along -x (periodic); the walls
# at y = 0 and ly are 3 D_p from the sphere centre (the 6 D_p box). gravity.compensate adds the
# uniform upward body force (rho_p - rho_f) V_p |g| / V_box, so that the net external force vanishes.
# |g| is chosen so that the Schiller-Naumann terminal velocity is exactly 1 (Re_t = U D/nu = 5):
# (rho_p - rho_f) g pi D^3/6 = C_D(Re) rho_f U^2/2 pi D^2/4, C_D = 24/Re (1 + 0.15 Re^0.687),
# g = 3 C_D(5) U^2 / (4 D (rho_p/rho_f - 1)) = 5.2314965.
# Measured: the slip velocity <u_f> - u_p (x velocity averaged over the fluid outside the particle,
# minus the particle's), the convention of periodic boxes; the fluid's mean velocity drifts downward
# (about -0.09 here). The approach is slow: the plane-averaged channel profile set up by the
# compensating force and the sphere's drag relaxes on ly^2/(pi^2 nu) = 18 time units.
# Domain sweep: --set domain.size_in_diameters=[8,8,8] --set particles.0.position_in_diameters=[4,4,4].
name: settling_sphere_periodic
description: >
  sphere (rho_p/rho_f = 2, inner fluid integrated) settling along the periodic x direction of a
  6 D_p box with walls in y and gravity compensation, Re_t = 5 (Schiller-Naumann)
domain: {size_in_diameters: [6, 6, 6]}
grid: {cells_per_diameter: 16}
fluid: {density: 1.0, viscosity: 0.2}
gravity: {vector: [-5.2314965, 0.0, 0.0], compensate: true}
initial: {flow: rest}
particles:
  - diameter: 1.0
    density_ratio: 2.0
    position_in_diameters: [3.0, 3.0, 3.0]
    velocity: [0.0, 0.0, 0.0]
    angular_velocity: [0.0, 0.0, 0.0]
    motion: free
ibm: {forcing_loops: 2, inner_fluid: integrated}
time: {t_end: 90.0, cfl: 0.5}
output: {history_every: 20}
validation:
  - quantity: "slip_velocity = <u_f>_x - particles[0].velocity_x at t_end (<u_f>: mean over the fluid outside the particle)"
    value: 1.0
    source: >
      Schiller & Naumann, Z. Ver. Dtsch. Ing. 77:318 (1933): C_D = 24/Re (1 + 0.15 Re^0.687),
      Re < 800 (see Clift, Grace & Weber, Bubbles, Drops, and Particles, 1978, chapter 5)
    note: >
      A record without a tolerance (status "measured"): the box correction of this set-up is not
      trustworthy (the sphere settles into its own wake every 6 D_p; the walls in y make the
      reference velocity ambiguous), so the slip velocity cannot be held against the unbounded
      value; the tall box of settling_sphere.yaml is the validation. The table measures it from
      run.h5 (rollsphere.measures.slip_velocity): 0.960 at 16 cells per diameter with the
      converged forcing (0.979 with session 1's loops).
