# Issue 3, validation case 2: a sphere settling in quiescent fluid, in a tall box.
# Solver units: rho_f = 1, D_p = 1, rho_p/rho_f = 2, nu = 0.2. Gravity along -y, towards the bottom
# wall; x and z periodic with period L = 6 D_p (a square array of spheres, one per cell), the walls
# 22 D_p apart. |g| is chosen so that the Schiller-Naumann terminal velocity is exactly 1
# (Re_t = U D/nu = 5): (rho_p - rho_f) g pi D^3/6 = C_D(Re) rho_f U^2/2 pi D^2/4,
# C_D = 24/Re (1 + 0.15 Re^0.687), so g = 3 C_D(5) U^2 / (4 D (rho_p/rho_f - 1)) = 5.2314965.
# The sphere starts at rest 18 D_p above the bottom wall and is terminal from t = 10 on (it then
# moves less than 1e-4 U per time unit); at t_end = 14 it is 6.6 D_p above the wall, whose effect
# is below that (the velocity is the same at 12 and at 6.6 D_p). Unlike a periodic settling
# direction, the fluid is at rest far above and below the sphere, the walls' frame is the fluid's,
# and the sphere does not settle into its own wake.
# Domain effect: each x-z plane carries no net volume flux, so the fluid dragged down with the
# sphere (the wake's flux F_D/(rho_f U)) returns upward through the rest of the L x L cell: the
# sphere is hindered by about c/L^p. Measured at 16 cells per diameter with L = 4, 6, 8 D_p
# (0.7988, 0.8817, 0.9093): p = 2.14, U_inf = 0.942, U(6 D_p)/U_inf = 0.936 (0.931 with p = 2
# fixed); 8 cells per diameter with L = 4, 6, 8, 10 gives p = 2.13 and 0.928, the retracted markers
# at 16 cells per diameter with L = 4, 6 give 0.935-0.940 (docs/validation_ibm.md): 0.936 +- 0.005.
# Resolution (L = 6 D_p): 0.8300 / 0.8649 / 0.8817 at 8 / 12 / 16 cells per diameter, order 1.1,
# extrapolated 0.926, i.e. 0.926 / 0.936 = 0.989 of Schiller-Naumann box-corrected.
# About 7 min on one core (96 x 352 x 96 cells, 430 steps).
name: settling_sphere
description: >
  sphere (rho_p/rho_f = 2, inner fluid integrated, markers on the surface) settling from rest
  towards the bottom wall of a tall box (6 x 22 x 6 D_p, x and z periodic), Re_t = 5
  (Schiller-Naumann)
domain: {size_in_diameters: [6, 22, 6]}
grid: {cells_per_diameter: 16}
fluid: {density: 1.0, viscosity: 0.2}
gravity: {vector: [0.0, -5.2314965, 0.0]}
initial: {flow: rest}
particles:
  - diameter: 1.0
    density_ratio: 2.0
    position_in_diameters: [3.0, 18.0, 3.0]
    velocity: [0.0, 0.0, 0.0]
    angular_velocity: [0.0, 0.0, 0.0]
    motion: free
time: {t_end: 14.0, cfl: 0.5}
output: {history_every: 10}
validation:
  - quantity: "settling velocity over the box factor = -particles[0].velocity_y / 0.936 at t_end"
    value: 1.0
    tolerance: 0.05
    source: >
      Schiller & Naumann, Z. Ver. Dtsch. Ing. 77:318 (1933): C_D = 24/Re (1 + 0.15 Re^0.687),
      Re < 800 (see Clift, Grace & Weber, Bubbles, Drops, and Particles, 1978, chapter 5);
      the box factor 0.936 +- 0.005 = U(L = 6 D_p)/U(L -> infinity), measured here at 16 cells
      per diameter with L = 4, 6, 8 D_p (fit U_inf - c L^-p)
    note: >
      Measured 0.8817 at 16 cells per diameter, box-corrected 0.942 (-5.8 %): the direct forcing
      with the markers on the surface makes the sphere's drag too large by an amount that falls
      as h^1.1; with ibm.marker_retraction = 0.3 (Breugem 2012) see settling_sphere_retracted.
  - quantity: "abs(particles[0].velocity_x) at t_end"
    value: 0.0
    tolerance: 0.001
    relative: false
    source: "symmetry: a sphere in a symmetric cell settles straight down (also velocity_z)"
