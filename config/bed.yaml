# The mobile-bed study (issue 17), merged over config/config.yaml:
#   snakemake -c2 --configfile config/bed.yaml
# One run per Shields number of the clear channel (gravity.shields of config/scenes/bed.yaml); each
# run is a bed of `count` grains at `cells_per_diameter`, averaged over window_start <= t <= t_end
# (t_ref). Cost on one core of the 2-core machine (session 9): about 0.9 s per step at this size
# (dt_max = 0.005 of the bed scene: 2000 steps to 10 t_ref), so about half an hour per run; on a
# cluster use the SLURM profile (workflow/profiles/slurm: simulate jobs of the bed take
# `bed.threads` CPUs and `bed.runtime_minutes`).
results: results/bed

sweeps: {space: null, time: null, density: null}   # the paper run and the bed study only

bed:
  enabled: true
  scene: config/scenes/bed.yaml
  vary: driving              # one Galileo number (the scene's g and mu), the driving scaled
  shields: [0.15, 0.25, 0.4, 0.6]
  count: 300
  cells_per_diameter: 8
  t_end: 12                  # in the scene's t_ref (1 solver time unit)
  window_start: 6
  threads: 1

report:
  file: results/bed/report.html
