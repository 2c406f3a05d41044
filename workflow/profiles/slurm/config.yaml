# SLURM profile (snakemake-executor-plugin-slurm):
#   snakemake --workflow-profile workflow/profiles/slurm --executor slurm
# Set your account and partition below (or on the command line:
#   --default-resources slurm_account=ACC slurm_partition=PART).
# runtime is in minutes, mem_mb in MB; threads become --cpus-per-task. The table and plot rules
# of the studies are local rules (they run where snakemake runs, in seconds); the compile warm-up
# (rule warm: numba's cache is in the repository, shared by the nodes), the runs, budgets,
# paper figures and stability cases are submitted. On a cluster without accounting (no slurmdbd)
# add --slurm-status-command squeue (tests/test_slurm.py runs this profile on a one-node cluster).
jobs: 100
latency-wait: 60
retries: 1
rerun-incomplete: true
printshellcmds: true

default-resources:
  slurm_account: ""          # your account (empty: the cluster's default)
  slurm_partition: ""        # your partition (empty: the cluster's default)
  runtime: 10
  mem_mb: 2000

set-threads:
  simulate: 1                # numba threads of each run (rollsphere run --threads): one thread per
                             # job is the faster way through a sweep, and gives the local results
                             # bitwise; raise it with --set-threads simulate=N (a job asking more CPUs
                             # than a node has pends for ever)
  stability_cases: 1

set-resources:
  simulate:
    runtime: 120             # 32 cells per diameter at CFL 0.5: ~1 min on one core; 48: ~4 min
    mem_mb: 8000
  budgets: &budgets
    runtime: 15
    mem_mb: 4000
  budgets_fluid_only: *budgets   # the budgets of a run without particles
  figures: &figures
    runtime: 15
    mem_mb: 4000
  figures_fluid_only: *figures
  stability_cases:
    runtime: 30
    mem_mb: 2000
  density_sweep:
    mem_mb: 4000
