# SPH validation runs at laptop sizes: each configured problem is run, its last snapshot
# compared with the exact solution (JSON figures and a profile plot).
SPH = config["sph"]


def run_config(name):
    import yaml

    with open(SPH["runs"][name]) as f:
        return yaml.safe_load(f)


def last_snapshot(name):
    n = run_config(name).get("n_snapshots", 4)
    return f"{RESULTS}/sph/{name}/snapshot_{n - 1:03d}.hdf5"


rule sph_all:
    input:
        expand(f"{RESULTS}/sph/{{problem}}_compare.json", problem=list(SPH["runs"])),
        expand(f"{RESULTS}/sph/{{problem}}_compare.png", problem=list(SPH["runs"])),


rule sph_run:
    output:
        diagnostics=f"{RESULTS}/sph/{{problem}}/diagnostics.nc",
    params:
        config=lambda wc: SPH["runs"][wc.problem],
        out=lambda wc: f"{RESULTS}/sph/{wc.problem}",
    log:
        f"{RESULTS}/logs/sph_run_{{problem}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/sph_run_{{problem}}.tsv"
    threads: 2
    shell:
        "NUMBA_NUM_THREADS={threads} hydrotools sph run {params.config} -o {params.out} --force > {log} 2>&1"


rule sph_compare:
    input:
        f"{RESULTS}/sph/{{problem}}/diagnostics.nc",
    output:
        json=f"{RESULTS}/sph/{{problem}}_compare.json",
        png=f"{RESULTS}/sph/{{problem}}_compare.png",
    params:
        snapshot=lambda wc: last_snapshot(wc.problem),
        kind=lambda wc: run_config(wc.problem).get("problem", "sod"),
    log:
        f"{RESULTS}/logs/sph_compare_{{problem}}.log",
    shell:
        "hydrotools sph compare {params.snapshot} --problem {params.kind} --json "
        "-o {output.png} --force > {output.json} 2> {log}"
