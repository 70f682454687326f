# Run the same workflow on a SLURM cluster (snakemake-executor-plugin-slurm, the `slurm` extra):
#   pip install -c constraints.txt -e '.[slurm]'
#   snakemake --profile profiles/slurm results/tables/twr50.csv --configfile config/paper.yaml
# (targets before --configfile, which takes every following word as a file)
# Check it first without a cluster: add -n (a dry run lists every job with its resources).
# Set your account and partitions below (or with --default-resources on the command line).
# The downloads, tables and figures are `localrules` (Snakefile): they run on the submitting host.
executor: slurm
jobs: 64
latency-wait: 120
retries: 1
# Job states from squeue, not sacct: the executor (2.8) reads sacct's "CANCELLED by <uid>" of a
# scancel'd job as still running and waits forever; squeue says CANCELLED (it keeps
# finished jobs for MinJobAge, 300 s by default, longer than the executor's 180 s between looks).
slurm-status-command: squeue
rerun-incomplete: true
printshellcmds: true

default-resources:
  slurm_account: "CHANGE-ME"
  slurm_partition: "cpu"
  runtime: 60          # minutes
  mem_mb: 8000
  cpus_per_task: 1

# Only the rules whose code uses its threads: training and tuning set torch's threads from them
# (workflow/scripts/train_month.py, train_tune.py). Every other rule is single-threaded.
set-threads:
  train: 16
  train_tuned: 16
  tune: 16

set-resources:
  synthetic_cube:
    mem_mb: 16000
  forecast_cube:
    mem_mb: 16000
  score:
    runtime: 60
  # Training at the paper's scale (150 M steps): one GPU per month and seed. The train rule itself
  # asks for `gpu=1` when train.device is not cpu (the plugin submits it as --gpus=1; `gpu` and a
  # gpu `gres` are mutually exclusive, so no gres here); tune gets the same resource from here.
  train:
    slurm_partition: "gpu"
    runtime: 2880
    mem_mb: 64000
    cpus_per_task: 16
  train_tuned:
    slurm_partition: "gpu"
    runtime: 2880
    mem_mb: 64000
    cpus_per_task: 16
  tune:
    slurm_partition: "gpu"
    gpu: 1
    runtime: 2880
    mem_mb: 64000
    cpus_per_task: 16
  # 5 000 episodes per month (config/paper.yaml); the oracle plans, so it is the slowest policy.
  evaluate_baseline:
    runtime: 240
    mem_mb: 16000
  evaluate_learned:
    runtime: 240
    mem_mb: 16000
