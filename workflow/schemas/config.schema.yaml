$schema: "https://json-schema.org/draft/2020-12/schema"
title: rollsphere workflow configuration
description: >
  The study the Snakemake pipeline runs (config/config.yaml; config/README.md explains every key).
  Every key has a default; unknown keys are errors.
type: object
additionalProperties: false
properties:
  results:
    description: folder (relative to the working directory) for runs, tables, figures, logs, benchmarks
    type: string
    minLength: 1
    default: results
  threads:
    description: numba and FFTW threads of each simulation job (rollsphere run --threads)
    type: integer
    minimum: 1
    maximum: 1024
    default: 1

  paper:
    description: the paper's case; every sweep varies one of its parameters
    type: object
    additionalProperties: false
    default: {}
    properties:
      scene:
        description: scene file of the paper's case
        type: string
        default: config/scenes/paper.yaml
      cells_per_diameter:
        description: resolution D_p/h of the paper run (figures 1b, 3a-d, 4)
        type: number
        minimum: 6
        maximum: 256
        default: 24
      cfl: &cfl
        description: CFL number (time.cfl)
        type: number
        exclusiveMinimum: 0
        maximum: 1.7320508075688772
        default: 0.5
      density_ratio:
        description: rho_p/rho_f of the paper run and of the sweeps that do not vary it
        type: number
        exclusiveMinimum: 1
        maximum: 1000
        default: 2.1
      reference_density_ratio:
        description: >
          density ratio at which gravity.shields fixes |g| (gravity.reference_density_ratio), the same
          in every run, so that the density sweep keeps |g| fixed
        type: number
        exclusiveMinimum: 1
        maximum: 1000
        default: 2.1
      overrides: &overrides
        description: extra scene overrides (rollsphere run --set key.path=value) for every run of the studies
        type: array
        items: {type: string, pattern: "^[^=\\s]+=.*$"}
        default: []

  sweeps:
    description: >
      the sweeps of the study: each varies one parameter of the paper run (the others at paper.* or
      at `at`) over its levels and feeds one study (convergence: observed order, Richardson
      extrapolation, run time against error; density: end state and histories); every run is the
      paper scene with --set overrides, named after its parameters (config/README.md)
    type: object
    default:
      space: {study: convergence, vary: cells_per_diameter, levels: [12, 16, 24, 32, 48], threads_at: {48: 2}}
      time: {study: convergence, vary: cfl, levels: [0.5, 0.25, 0.125], at: {cells_per_diameter: 24}}
      density: {study: density, vary: density_ratio, levels: [1.5, 2.1, 2.65, 5, 8], at: {cells_per_diameter: 16}}
    propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9]*$"}
    additionalProperties:
      description: a sweep, or null to drop one of config/config.yaml's in a variant
      if: {type: object}
      else: {type: [object, "null"]}
      then:
        type: object
        additionalProperties: false
        required: [study, vary, levels]
        properties:
          study:
            description: >
              convergence (vary cells_per_diameter: in space, or cfl: in time; at least three levels)
              or density (vary density_ratio)
            enum: [convergence, density]
          vary:
            description: the parameter of the paper run the sweep varies
            enum: [cells_per_diameter, cfl, density_ratio]
          levels:
            description: its values, one run each (a convergence order uses the three finest)
            type: array
            minItems: 1
            uniqueItems: true
          at:
            description: the other parameters, where they differ from paper.*
            type: object
            additionalProperties: false
            default: {}
            properties:
              cells_per_diameter: &cpd
                type: number
                minimum: 6
                maximum: 256
              cfl: &cfl_level {type: number, exclusiveMinimum: 0, maximum: 1.7320508075688772}
              density_ratio: &rho
                type: number
                exclusiveMinimum: 1
                maximum: 1000
          caption:
            description: a sentence the report adds to the captions of the sweep's tables and figures
            type: string
            default: ""
          threads_at:
            description: >
              threads of the simulation jobs of some levels, {level: threads} (e.g. {48: 2}); the
              other levels use `threads`; a key that is not one of the levels is ignored (so a variant
              with other levels inherits it harmlessly)
            type: object
            propertyNames: {pattern: "^[0-9]+(\\.[0-9]*)?$"}
            additionalProperties: {type: integer, minimum: 1, maximum: 256}
            default: {}
        allOf:
          - if: {required: [vary], properties: {vary: {const: cells_per_diameter}}}
            then: {properties: {levels: {items: *cpd}}}
          - if: {required: [vary], properties: {vary: {const: cfl}}}
            then: {properties: {levels: {items: *cfl_level}}}
          - if: {required: [vary], properties: {vary: {const: density_ratio}}}
            then: {properties: {levels: {items: *rho}}}
          - if: {required: [study], properties: {study: {const: convergence}}}
            then: {properties: {vary: {enum: [cells_per_diameter, cfl]}, levels: {minItems: 3}}}
          - if: {required: [study], properties: {study: {const: density}}}
            then: {properties: {vary: {const: density_ratio}}}

  stability:
    description: >
      stability stress test: short runs over CFL x density ratio x inner-fluid treatment, all cases of
      one treatment in one process; a case is unstable when it blows up (exit status 3 of rollsphere
      run: a non-finite velocity or |u| > limits.max_velocity) or its particle state becomes non-finite
    type: object
    additionalProperties: false
    default: {}
    properties:
      cells_per_diameter:
        type: number
        minimum: 6
        maximum: 256
        default: 12
      steps:
        description: time steps per case
        type: integer
        minimum: 1
        maximum: 100000
        default: 150
      cfl:
        type: array
        items: *cfl
        minItems: 1
        uniqueItems: true
        default: [0.25, 0.5, 1, 1.5]
      density_ratios:
        type: array
        items: {type: number, exclusiveMinimum: 0, maximum: 1000}
        minItems: 1
        uniqueItems: true
        default: [0.3, 0.5, 1, 1.2, 2.1, 8]
      inner_fluid:
        type: array
        items: {enum: [integrated, rigid]}
        minItems: 1
        uniqueItems: true
        default: [integrated, rigid]
      position_in_diameters:
        description: sphere centre (units of D_p); the default is the centre of the paper's box, away from the walls
        type: array
        items: {type: number}
        minItems: 3
        maxItems: 3
        default: [1, 1, 1]
      gravity:
        description: >
          keep the paper scene's gravity (true) or turn it off (false, the default: the Shields
          number needs rho_p > rho_f, and a light sphere would rise into the top wall)
        type: boolean
        default: false
      overrides:
        description: extra scene overrides (key.path=value) for every stability case, applied last
        type: array
        items: {type: string, pattern: "^[^=\\s]+=.*$"}
        default: []

  convergence:
    type: object
    additionalProperties: false
    default: {}
    properties:
      quantities:
        description: quantities of summary.json whose convergence is measured (rollsphere.studies.QUANTITIES)
        type: array
        items: {enum: [u_p, omega_p, F_hx, F_cx, F_hx_film, F_cx_contact, tau_bottom, tau_bottom_film,
                       tau_top, u_bulk, u_slip, rolling_ratio, F_ratio, sliding_fraction]}
        minItems: 1
        uniqueItems: true
        default: [u_p, omega_p, F_hx, F_cx, F_hx_film, F_cx_contact, tau_bottom, tau_bottom_film,
                  tau_top, u_bulk, u_slip, rolling_ratio]

  bed:
    description: the mobile-bed study (issue 17; config/bed.yaml turns it on)
    type: object
    additionalProperties: false
    default: {}
    properties:
      enabled:
        description: run the bed study with the default target (its runs take hours; off by default)
        type: boolean
        default: false
      scene: {description: the bed scene, type: string, default: config/scenes/bed.yaml}
      vary:
        description: >
          how the runs reach their Shields numbers: driving (the driving scaled at the bed scene's
          viscosity and gravity, so every run has the scene's Galileo number, as in Aussillous et
          al. 2013; t_end and window_start in the scene's t_ref) or gravity (gravity.shields at the
          scene's driving; the Galileo number changes with the Shields number)
        enum: [driving, gravity]
        default: driving
      shields:
        description: the clear channel's Shields numbers of the runs (the bed's own is measured)
        type: array
        items: {type: number, exclusiveMinimum: 0, maximum: 100}
        minItems: 1
        uniqueItems: true
        default: [0.3, 0.5, 0.8, 1.2]
      count: {description: grains of the bed, type: integer, minimum: 1, maximum: 100000, default: 300}
      cells_per_diameter: {type: number, minimum: 6, maximum: 64, default: 8}
      t_end: {description: run length in t_ref, type: number, exclusiveMinimum: 0, default: 20}
      window_start:
        description: start of the averaging window in t_ref (the statistically steady part)
        type: number
        minimum: 0
        default: 10
      threads: {description: threads of each bed run, type: integer, minimum: 1, maximum: 64, default: 1}
      runtime_minutes: {description: run time a bed run's cluster job may take, type: integer, minimum: 1, default: 1440}
      overrides:
        description: scene overrides (rollsphere run --set key.path=value) for every bed run
        type: array
        items: {type: string, pattern: "^[^=\\s]+=.*$"}
        default: []

  validation:
    description: the validation target (snakemake validation)
    type: object
    additionalProperties: false
    default: {}
    properties:
      scenes:
        description: folder of validation scenes (each with a validation list of published values)
        type: string
        default: config/scenes/validation
      include_in_all:
        description: also run the validation scenes with the default target (rule all)
        type: boolean
        default: false
      overrides:
        description: scene overrides (rollsphere run --set key.path=value) for every validation run
        type: array
        items: {type: string, pattern: "^[^=\\s]+=.*$"}
        default: []

  report:
    type: object
    additionalProperties: false
    default: {}
    properties:
      auto:
        description: >
          after a successful run of the default target, write the report (snakemake --report) and
          print the per-rule run times
        type: boolean
        default: true
      file:
        description: the report written after the run (relative to the working directory)
        type: string
        pattern: "\\.html$"
        default: report.html
