# Snakemake 8+ profile for one machine: snakemake -s workflows/Snakefile --profile workflows/profiles/local
# (the `make run` settings). --cores on the command line overrides `cores`.
executor: local
cores: 2
printshellcmds: true
rerun-incomplete: true
show-failed-logs: true
default-resources:
  mem_mb: 2000
  runtime: 10              # minutes (recorded only; the local executor does not enforce it)
