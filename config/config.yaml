# The default study of rollsphere (`snakemake -c2`): the paper's case, its convergence in space and
# time, run time against error, a density sweep and a stability stress test (docs/methods.md §9).
# Every key is explained in config/README.md and checked against workflow/schemas/config.schema.yaml.
results: results            # runs, tables, figures, logs and benchmarks go here
threads: 1                  # numba/FFTW threads per simulation job (with -c2 two jobs run side by side)

paper:                      # the paper's case (figures 1b, 3a-d, 4); every sweep varies one of its parameters
  scene: config/scenes/paper.yaml
  cells_per_diameter: 24
  cfl: 0.5
  density_ratio: 2.1
  reference_density_ratio: 2.1   # gravity.shields fixes |g| at this density ratio, in every run
  overrides: []                  # extra `--set key.path=value` for every run of the studies

sweeps:                     # each sweep varies one parameter of the paper run (config/README.md)
  space:                    # resolution sweep at paper.cfl; order from the three finest levels
    study: convergence
    vary: cells_per_diameter
    levels: [12, 16, 24, 32, 48]
    threads_at: {48: 2}     # the 48 level as one two-thread job (464 s with two threads in the default study, session 7)
    caption: Resolution sweep at the paper's CFL number.
  time:                     # CFL sweep at 24 cells per diameter; order from the three smallest CFL
    study: convergence
    vary: cfl
    levels: [0.5, 0.25, 0.125]
    at: {cells_per_diameter: 24}
    caption: CFL sweep; the level size is the mean step t_end/steps.
  density:                  # density sweep at fixed |g|
    study: density
    vary: density_ratio
    levels: [1.5, 2.1, 2.65, 5, 8]
    at: {cells_per_diameter: 16}
    caption: The Shields number fixes the magnitude of gravity at paper.reference_density_ratio.

stability:                  # short runs; unstable = blow-up (non-finite or |u| > 10 u_ref)
  cells_per_diameter: 12
  steps: 150
  cfl: [0.25, 0.5, 1, 1.5]
  density_ratios: [0.3, 0.5, 1, 1.2, 2.1, 8]
  inner_fluid: [integrated, rigid]
  position_in_diameters: [1, 1, 1]   # the channel centre, away from both walls
  gravity: false                     # no gravity: rho_p/rho_f <= 1 would float the sphere
  overrides: []

convergence:
  quantities: [u_p, omega_p, F_hx, F_cx, F_hx_film, F_cx_contact, tau_bottom, tau_bottom_film, tau_top, u_bulk,
               u_slip, rolling_ratio]

validation:                 # `snakemake validation -c2`
  scenes: config/scenes/validation
  include_in_all: false
  overrides: []

report:
  auto: true                # write the report after a successful run of the default target
  file: report.html
