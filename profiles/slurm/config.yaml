# Slurm profile (snakemake-executor-plugin-slurm): `snakemake --profile profiles/slurm`.
# Every non-local job is one sbatch job; the cheap runs are already chunked (rule batch runs
# tens of mixed surfaces or a whole beta sweep per job), so the per-job overhead stays small.
# Adjust the account/partition to your site (or set them with --default-resources).
executor: slurm
jobs: 100
latency-wait: 60
retries: 1
printshellcmds: true
default-resources:
  slurm_account: "your_account"
  slurm_partition: "short"
  runtime: 10          # minutes per job (a batch of 25 mixed surfaces takes ~10 s)
  mem_mb: 1000
  cpus_per_task: 1
set-resources:
  batch:
    runtime: 20
