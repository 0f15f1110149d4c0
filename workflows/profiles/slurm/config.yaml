# Snakemake 8+ profile for a SLURM cluster (needs snakemake-executor-plugin-slurm, a pyproject
# dependency): snakemake -s workflows/Snakefile --profile workflows/profiles/slurm --configfile CONFIG.yaml
# Each job is one sbatch submission with the resources below (runtime in minutes); threads
# become --cpus-per-task and the SPH and cooling rules pass them to numba as NUMBA_NUM_THREADS.
executor: slurm
jobs: 100                  # jobs queued at once
latency-wait: 60           # seconds to wait for outputs on a shared file system
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true
retries: 1
default-resources:
  mem_mb: 2000
  runtime: 15              # minutes
  # slurm_account: ACCOUNT
  # slurm_partition: PARTITION
set-threads:
  cooling_table: 4
  sph_run: 8
  sod_sweep_run: 4
  box_run: 4
  compare_sod: 4
set-resources:
  cooling_table:
    mem_mb: 4000
    runtime: 30
  sph_run:
    mem_mb: 16000
    runtime: 240
  sod_sweep_run:
    mem_mb: 4000
    runtime: 60
  box_run:
    mem_mb: 8000
    runtime: 120
  compare_sod:
    mem_mb: 4000
    runtime: 60
  sfr_kennicutt_t0:
    mem_mb: 2000
    runtime: 30
