"""The budget tables of a run (one list for the package and the workflow, importable without numba
or matplotlib): the fluid-phase ones always, the particle-phase ones only with particles."""
FLUID_TABLES = ("eq10_step", "eq10_instantaneous")
PARTICLE_TABLES = ("eq15_step", "eq16", "eq15_instantaneous", "eq16_instantaneous", "checks",
                   # the mixture balance closed inside the layer (issue 15, analysis/mixture.py)
                   "mixture_local", "mixture_checks", "mixture_local_instantaneous", "mixture_local_surface",
                   "paper_gap_parts", "mixture_width_sweep", "particle_load_y",
                   "mixture_wall_normal")
TABLES = FLUID_TABLES + PARTICLE_TABLES
