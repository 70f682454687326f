# profiles/slurm sized for the single-node cluster of cluster/slurm-up.sh (2 cores, 16 GB, one
# partition `cpu`, account `hab`, no GPU): the same executor, retries and rules, smaller numbers.
#   cluster/slurm-up.sh
#   snakemake --profile cluster/profile results/tables/twr50.csv --configfile .test/config.yaml
# tests/test_cluster.py checks that it sets the same keys and rules as profiles/slurm.
executor: slurm
jobs: 4
# The job's files appear on the shared (here: the same) file system at once; a real cluster's NFS
# needs profiles/slurm's 120 s.
latency-wait: 15
retries: 1
# Job states from squeue, not sacct: the executor (2.8) reads sacct's "CANCELLED by <uid>" of a
# scancel'd job as still running and waits forever; squeue says CANCELLED (it keeps
# finished jobs for MinJobAge, 300 s by default, longer than the executor's 180 s between looks).
slurm-status-command: squeue
# The executor's first look at a submitted job (sacct) after 5 s instead of 40: the tiny test's
# jobs take seconds (docs/cluster.md has the measured overheads).
slurm-init-seconds-before-status-checks: 5
rerun-incomplete: true
printshellcmds: true

default-resources:
  slurm_account: "hab"
  slurm_partition: "cpu"
  runtime: 30          # minutes
  mem_mb: 2000
  cpus_per_task: 1

# The machine's 2 cores are shared: one torch thread per job (train.torch_threads' default), so
# that the outputs equal a local `-c2` run's.
set-threads:
  train: 1
  train_tuned: 1
  tune: 1

set-resources:
  synthetic_cube:
    mem_mb: 3000
  forecast_cube:
    mem_mb: 3000
  score:
    runtime: 30
  train:
    slurm_partition: "cpu"
    runtime: 60
    mem_mb: 3000
    cpus_per_task: 1
  train_tuned:
    slurm_partition: "cpu"
    runtime: 60
    mem_mb: 3000
    cpus_per_task: 1
  tune:
    slurm_partition: "cpu"
    runtime: 60
    mem_mb: 3000
    cpus_per_task: 1
  evaluate_baseline:
    runtime: 30
    mem_mb: 2000
  evaluate_learned:
    runtime: 30
    mem_mb: 2000
