# Run the same workflow on a SLURM cluster:
#   pip install -e '.[slurm]'          # snakemake-executor-plugin-slurm
#   snakemake --profile profiles/slurm --configfile config/paper.yaml results/tables/twr50.csv
# Set your account and partitions below (or with --default-resources on the command line).
executor: slurm
jobs: 64
latency-wait: 120
retries: 1
rerun-incomplete: true
printshellcmds: true

default-resources:
  slurm_account: "CHANGE-ME"
  slurm_partition: "cpu"
  runtime: 60          # minutes
  mem_mb: 8000
  cpus_per_task: 1

set-threads:
  train: 16
  tune: 16
  evaluate: 4

set-resources:
  # Downloads are light on CPU but slow: ERA5 requests queue at the CDS for hours.
  era5:
    runtime: 720
  soundings:
    runtime: 240
  synthetic_cube:
    mem_mb: 16000
  # Training at the paper's scale (150 M steps): one GPU per month.
  train:
    slurm_partition: "gpu"
    gres: "gpu:1"
    runtime: 2880
    mem_mb: 64000
    cpus_per_task: 16
  tune:
    slurm_partition: "gpu"
    gres: "gpu:1"
    runtime: 2880
    mem_mb: 64000
    cpus_per_task: 16
  evaluate:
    runtime: 240
    mem_mb: 16000
    cpus_per_task: 4
