# The mobile-bed study (issue 17), merged over config/config.yaml:
#   snakemake -c2 --configfile config/bed.yaml
# One run per Shields number of the clear channel. bed.vary = driving: every run keeps the bed
# scene's gravity and viscosity (one Galileo number, Ga = 0.91) and scales its driving, so theta
# alone changes; times are in the scene's t_ref. Each run is a bed of `count` grains at
# `cells_per_diameter`, averaged over window_start <= t <= t_end. Cost on one core of the 2-core
# machine: about 1 s per step at this size (dt_max = 0.005 of the bed scene: 2400 steps to 12
# t_ref), so 40-50 min per run with two runs side by side; on a cluster use the SLURM profile
# (workflow/profiles/slurm: simulate jobs of the bed take `bed.threads` CPUs and
# `bed.runtime_minutes`). Session 9's study (bed.vary = gravity, shields 0.2 / 0.4 / 1.2, 10 t_ref)
# is in its closing note.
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
