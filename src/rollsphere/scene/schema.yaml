$schema: "https://json-schema.org/draft/2020-12/schema"
title: rollsphere scene
description: >
  One file describes one simulation. Lengths, velocities and times are in solver units unless a key
  says otherwise; the paper's units (Re_ref, rho_p/rho_f, D_p/Ly, cells per diameter, t/t_ref) are
  accepted by the keys named after them.
type: object
additionalProperties: false
required: [domain, grid, time]
properties:
  name: {type: string, default: scene}
  validation:
    description: >
      published reference values of a validation scene (ignored by the solver; read by the
      workflow's validation target): a list of {quantity, value, tolerance, source}
    type: array
    default: []
    items:
      type: object
      additionalProperties: false
      required: [quantity, value, source]
      properties:
        quantity: {type: string}
        value: {type: number}
        tolerance: {type: number, minimum: 0}
        relative: {type: boolean, default: true}
        source: {type: string}
        note: {type: string}
  description: {type: string, default: ""}
  domain:
    type: object
    additionalProperties: false
    description: "Box [lx, ly, lz]; x and z periodic, walls at y = 0 and y = ly. Give exactly one key."
    properties:
      size:
        description: "[lx, ly, lz] in length units"
        type: array
        items: {type: number, exclusiveMinimum: 0}
        minItems: 3
        maxItems: 3
      size_in_diameters:
        description: "[lx, ly, lz] in units of the first particle's diameter (needs particles[0].diameter)"
        type: array
        items: {type: number, exclusiveMinimum: 0}
        minItems: 3
        maxItems: 3
  grid:
    type: object
    additionalProperties: false
    description: "Give exactly one of cells and cells_per_diameter."
    properties:
      cells:
        type: array
        items: {type: integer, minimum: 4, maximum: 2048}
        minItems: 3
        maxItems: 3
      cells_per_diameter:
        description: "D_p / h of the first particle; equal spacing in x, y and z"
        type: number
        minimum: 6
        maximum: 256
  fluid:
    type: object
    additionalProperties: false
    default: {}
    properties:
      density: {type: number, exclusiveMinimum: 0, default: 1.0}
      viscosity:
        description: "dynamic viscosity mu_f; omit when driving.re_ref is given"
        type: number
        exclusiveMinimum: 0
  driving:
    type: object
    additionalProperties: false
    default: {}
    description: >
      re_ref: the bulk Reynolds number rho u_ref ly / mu of plane Poiseuille flow with u_ref = 1;
      it sets mu = rho ly / re_ref and f_b,x = 12 mu / ly^2. body_force: force per unit volume.
    properties:
      re_ref: {type: number, exclusiveMinimum: 0, maximum: 10000}
      body_force:
        type: array
        items: {type: number}
        minItems: 3
        maxItems: 3
      hold_bulk_velocity:
        description: >
          hold the domain means of u and w (fluid and particles) at those of the undisturbed
          laminar profile after every sub-step, by a uniform pressure gradient (constant flow
          rate): a body in a laterally unbounded channel carries no net flux, and its force is
          taken to infinity by the pressure, not by a mean flow (without it the periodic images
          drive a mean flow); for the near-wall validation scenes; not with budgets.enabled
        type: boolean
        default: false
  walls:
    type: object
    additionalProperties: false
    default: {}
    properties:
      bottom_velocity:
        description: "(u, w) of the wall at y = 0"
        type: array
        items: {type: number}
        minItems: 2
        maxItems: 2
        default: [0.0, 0.0]
      top_velocity:
        description: "(u, w) of the wall at y = ly"
        type: array
        items: {type: number}
        minItems: 2
        maxItems: 2
        default: [0.0, 0.0]
  gravity:
    type: object
    additionalProperties: false
    default: {}
    description: "Give at most one of vector and shields (none: no gravity)."
    properties:
      vector:
        type: array
        items: {type: number}
        minItems: 3
        maxItems: 3
      shields:
        description: >
          theta = sigma_ref / ((rho_p - rho_f) |g| D_p) at the reference density ratio, with
          sigma_ref = f_b,x ly / 2 and D_p of the first particle; g points in -y.
        type: number
        exclusiveMinimum: 0
      reference_density_ratio:
        description: "rho_p/rho_f used with shields (default: the first particle's)"
        type: number
        exclusiveMinimum: 1
      compensate:
        description: >
          add the uniform body force -sum_p (rho_p - rho_f) V_p g / (lx ly lz) to the fluid, so that
          the net external force on fluid and particles vanishes (settling in a periodic box)
        type: boolean
        default: false
  initial:
    type: object
    additionalProperties: false
    default: {}
    properties:
      flow:
        description: "rest, or laminar: the exact steady profile of the driving and the walls"
        enum: [rest, laminar]
        default: laminar
  particles:
    type: array
    default: []
    maxItems: 100000
    items:
      type: object
      additionalProperties: false
      properties:
        diameter: {type: number, exclusiveMinimum: 0}
        diameter_over_height: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
        density: {type: number, exclusiveMinimum: 0}
        density_ratio: {type: number, exclusiveMinimum: 0, maximum: 1000}
        position:
          type: array
          items: {type: number}
          minItems: 3
          maxItems: 3
        position_in_diameters:
          type: array
          items: {type: number}
          minItems: 3
          maxItems: 3
        velocity:
          description: "[u, v, w], or 'fluid': the average of the initial flow over the particle"
          oneOf:
            - {const: fluid}
            - {type: array, items: {type: number}, minItems: 3, maxItems: 3}
          default: fluid
        angular_velocity:
          description: "[ox, oy, oz], or 'fluid': half the particle-averaged vorticity of the initial flow"
          oneOf:
            - {const: fluid}
            - {type: array, items: {type: number}, minItems: 3, maxItems: 3}
          default: fluid
        motion:
          enum: [free, fixed, prescribed]
          default: free
  bed:
    description: "a bed of mobile spheres, built at the start of the run by settling them under gravity with the collision model (docs/methods.md §12); its grains follow the explicit particles"
    type: object
    additionalProperties: false
    required: [count]
    properties:
      count: {description: "number of spheres", type: integer, minimum: 1, maximum: 100000}
      diameter: {description: "mean diameter (the grid's cells_per_diameter and size_in_diameters use it when there is no explicit particle)", type: number, exclusiveMinimum: 0}
      diameter_over_height: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      diameter_spread:
        description: "relative half-width of the uniform distribution of diameters: D in [D (1 - s), D (1 + s)]"
        type: number
        minimum: 0
        maximum: 0.5
        default: 0
      density: {type: number, exclusiveMinimum: 0}
      density_ratio: {type: number, exclusiveMinimum: 0, maximum: 1000}
      fixed_bottom_layer:
        description: "the grains whose gap to the bottom wall is below 0.1 of their radius after settling are fixed (wall roughness)"
        type: boolean
        default: false
      seed: {description: "seed of the random loose placement (the bed is a function of the scene)", type: integer, minimum: 0, maximum: 4294967295, default: 0}
      settle:
        type: object
        additionalProperties: false
        default: {}
        properties:
          medium:
            description: "dry: the collision model alone; still_fluid: plus the Stokes drag of each grain in still fluid (a model, not resolved; it damps the settling)"
            enum: [dry, still_fluid]
            default: still_fluid
          loose_fraction:
            description: "solid volume fraction of the random loose column the grains start from"
            type: number
            exclusiveMinimum: 0
            maximum: 0.3
            default: 0.2
          max_time:
            description: "longest settling time, in free-fall times sqrt(D / g')"
            type: number
            exclusiveMinimum: 0
            maximum: 100000
            default: 400
          rest_speed:
            description: "settled when every grain moves slower than this, in units of sqrt(g' D)"
            type: number
            exclusiveMinimum: 0
            maximum: 1
            default: 0.001
  ibm:
    type: object
    additionalProperties: false
    default: {}
    properties:
      forcing_loops:
        description: "extra direct-forcing loops (multi-direct forcing), on the stage given by loop_stage"
        type: integer
        minimum: 0
        maximum: 50
        default: 2
      forcing:
        description: "cg: the marker system solved to cg_tolerance on u~ by a Krylov method (conjugate residuals; forcing_loops and loop_stage then unused); loops: multi-direct forcing with forcing_loops extra loops [U05]; auto: cg if every free particle has rho_p/rho_f >= 1.5, else loops"
        enum: [auto, cg, loops]
        default: auto
      cg_tolerance:
        description: "cg: stop when the rms marker mismatch |U_l - U_d| is this fraction of the rms rigid-body speed |U_d| (of the fluid speed at the markers for a body at rest)"
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 1.0e-3
      cg_max_iterations: {type: integer, minimum: 1, maximum: 500, default: 100}
      loop_stage:
        description: "where the extra loops act: predictor (on u~, before the Helmholtz solve, so the viscous term sees the whole forcing) or helmholtz (on u*, after it; docs/methods.md §3)"
        enum: [predictor, helmholtz]
        default: predictor
      inner_fluid:
        enum: [integrated, rigid]
        default: integrated
      wall_clearance:
        description: "markers closer than this many h to a wall are switched off ([KF12]: 1.5, where the 3-point support just stops short of the wall rows); below 1.5 the supports of the nearer markers are clipped at the wall and renormalised (docs/methods.md §4)"
        type: number
        minimum: 0
        maximum: 1.5
        default: 1.5
      marker_retraction:
        description: "markers on a sphere of radius R_p - marker_retraction h instead of on the surface (Breugem, J. Comput. Phys. 231, 2012, retracts by 0.3 h): the forcing band of the kernel makes the sphere look larger by a fraction of h; 0 (docs/methods.md §4) keeps them on the surface"
        type: number
        minimum: 0
        maximum: 0.5
        default: 0.0
  collisions:
    type: object
    additionalProperties: false
    default: {}
    properties:
      enabled: {type: boolean, default: true}
      e_dry: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.97}
      poisson_ratio: {type: number, minimum: 0, exclusiveMaximum: 0.5, default: 0.22}
      mu_s: {description: "static friction coefficient (1000: no slip)", type: number, minimum: 0, maximum: 1000, default: 0.8}
      mu_k: {description: "kinetic friction coefficient, at most mu_s", type: number, minimum: 0, maximum: 1000, default: 0.15}
      zeta_min: {description: "roughness, in units of R_p", type: number, exclusiveMinimum: 0, maximum: 0.5, default: 3.0e-3}
      lubrication_range: {description: "in grid spacings: the range of the normal lubrication [B17]", type: number, minimum: 0, maximum: 10, default: 2.0}
      tangential_lubrication:
        description: "paper Eq. 4 F_lt: the log-singular Stokes resistance to sliding and rolling near contact (sphere-wall [GCB67a], sphere-sphere [JO84]) for the part of the film the grid does not resolve, force and torque, below tangential_range (docs/methods.md §6)"
        type: boolean
        default: true
      tangential_range:
        description: "the resolved gaps of the tangential lubrication, below which the grid is taken not to resolve the film's resistance: zeta_res = gap h (R_p/h)^(1 - exponent), one for the force row (resistance to sliding) and one for the torque row (to rotating); a number x means zeta_res = x h for both (exponent 1). Fitted to the resolved contact resistance at 16-48 cells per diameter (docs/validation_near_wall.md)"
        default: {}
        oneOf:
          - {type: number, minimum: 0, maximum: 10}
          - type: object
            additionalProperties: false
            properties:
              force:
                type: object
                additionalProperties: false
                default: {}
                properties:
                  gap: {description: "zeta_res / h at h = R_p", type: number, minimum: 0, maximum: 10, default: 0.265}
                  exponent: {description: "zeta_res grows like h^exponent", type: number, minimum: 0, maximum: 1, default: 0.653}
              torque:
                type: object
                additionalProperties: false
                default: {}
                properties:
                  gap: {description: "zeta_res / h at h = R_p", type: number, minimum: 0, maximum: 10, default: 0.162}
                  exponent: {description: "zeta_res grows like h^exponent", type: number, minimum: 0, maximum: 1, default: 0.547}
      lubrication_stability:
        description: "the normal and the tangential lubrication limited to what the particle sub-steps integrate stably: each grain's coefficients scaled by (1 - exp(-x))/x, x = 2 delta sum_j c_j / m_p for the normal films (delta the longest sub-step, c_j = 6 pi mu_f R_eff^2 / max(zeta, zeta_min)) and x = 2 delta times the films' translation and rotation rates for the tangential ones; 1 where the films' viscous times are resolved (docs/methods.md §12). Beds need it: their grains rest within lubrication range of several neighbours"
        type: boolean
        default: false
      contact_steps: {description: "T_c / dt", type: number, minimum: 1, maximum: 1000, default: 10}
      st_crit: {type: number, minimum: 0, default: 5.0}
      substeps:
        type: array
        items: {type: integer, minimum: 1, maximum: 1000}
        minItems: 3
        maxItems: 3
        default: [8, 2, 5]
  time:
    type: object
    additionalProperties: false
    required: [t_end]
    properties:
      t_end: {type: number, exclusiveMinimum: 0}
      unit:
        description: "solver, or t_ref = ly / u_ref (needs an x body force or re_ref)"
        enum: [solver, t_ref]
        default: solver
      cfl: {description: "advective CFL number (instead of dt); at most sqrt(3), the RK3 limit", type: number, exclusiveMinimum: 0, maximum: 1.7320508075688772, default: 0.5}
      dt: {description: "fixed time step (instead of cfl)", type: number, exclusiveMinimum: 0}
      dt_max: {type: number, exclusiveMinimum: 0}
      startup:
        description: "graded start (in time.unit): until t = startup, dt <= dt_s sqrt(t/startup) + dt_s^2/(4 startup), with dt_s the CFL step, so that the impulsive start of a particle is resolved at first order (0: off)"
        type: number
        minimum: 0
        default: 0
  output:
    type: object
    additionalProperties: false
    default: {}
    properties:
      snapshots:
        description: "times (in time.unit) at which the fields are stored"
        type: array
        items: {type: number, minimum: 0}
        default: []
      checkpoint_every:
        description: "steps between checkpoints (0: none)"
        type: integer
        minimum: 0
        default: 0
      history_every:
        description: "steps between particle-history records"
        type: integer
        minimum: 1
        default: 1
      history_particles:
        description: "particles whose forces and torques the history records: all, or a list of their indices (the position, velocity, angular velocity and wall contact of every particle are always recorded; a bed's measures need them)"
        oneOf:
          - {const: all}
          - {type: array, items: {type: integer, minimum: 0}, uniqueItems: true}
        default: all
  budgets:
    type: object
    additionalProperties: false
    default: {}
    properties:
      enabled: {type: boolean, default: false}
      window_steps:
        description: "steps before t_end over which the step-integrated budget terms are accumulated"
        type: integer
        minimum: 1
        default: 1
      average_from:
        description: "time (in time.unit) from which the steps are summed into one record: the step-integrated budgets are then time averages over [average_from, t_end] (a statistically steady window of any length, at the memory of one step)"
        type: number
        minimum: 0
      kernel_width:
        description: "coarse-graining width w in units of R_p"
        type: number
        exclusiveMinimum: 0
        default: 1.0
  limits:
    type: object
    additionalProperties: false
    default: {}
    properties:
      max_velocity:
        description: "blow-up bound on |u_i| in units of u_ref (or solver units without a reference)"
        type: number
        exclusiveMinimum: 0
        default: 10.0
  numerics:
    type: object
    additionalProperties: false
    default: {}
    properties:
      fft:
        enum: [auto, pyfftw, scipy]
        default: auto
