# SPH at laptop sizes: validation runs compared with their exact solutions (JSON figures and a
# profile plot), a Sod 1-D resolution sweep (a wildcard) with the L1-against-resolution plot and
# fitted order, the subgrid test boxes checked against the stand-alone models, and SPH against
# the grid solver on Sod.
SPH = config["sph"]
RUNS = SPH["runs"]
SWEEP = SPH["sod_sweep"]
BOXES = SPH["boxes"]
METHODS = config.get("compare", {})


def sets(entry):
    """`--set` options of a run entry (shell-quoted)."""
    return " ".join(f"--set '{s}'" for s in entry.get("set", []))


def run_file(entry):
    import yaml

    with open(entry["config"]) as f:
        return yaml.safe_load(f)


def last_snapshot(entry, folder):
    n = run_file(entry).get("n_snapshots", 4)
    for s in entry.get("set", []):
        key, _, value = s.partition("=")
        if key.strip() == "n_snapshots":
            n = int(value)
    return f"{folder}/snapshot_{n - 1:03d}.hdf5"


rule sph_all:
    input:
        expand(f"{RESULTS}/sph/{{name}}_compare.json", name=list(RUNS)),
        expand(f"{RESULTS}/sph/{{name}}_compare.png", name=list(RUNS)),
        f"{RESULTS}/sph/sod1d_convergence.json",
        f"{RESULTS}/sph/sod1d_convergence.png",
        expand(
            f"{RESULTS}/sph/sod1d_sweep/res{{resolution}}_compare.png",
            resolution=SWEEP["resolutions"],
        ),
        expand(f"{RESULTS}/sph/boxes/{{box}}_checks.json", box=list(BOXES)),
        expand(f"{RESULTS}/sph/boxes/{{box}}_checks.png", box=list(BOXES)),
        [f"{RESULTS}/compare/sod.json", f"{RESULTS}/compare/sod.png"] if "sod" in METHODS else [],


wildcard_constraints:
    name="|".join(RUNS) or "^$",
    box="|".join(BOXES) or "^$",
    resolution=r"\d+",


rule sph_run:
    input:
        config=lambda wc: RUNS[wc.name]["config"],
    output:
        diagnostics=f"{RESULTS}/sph/{{name}}/diagnostics.nc",
    params:
        sets=lambda wc: sets(RUNS[wc.name]),
        out=lambda wc: f"{RESULTS}/sph/{wc.name}",
    log:
        f"{RESULTS}/logs/sph_run_{{name}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/sph_run_{{name}}.tsv"
    threads: THREADS
    shell:
        "NUMBA_NUM_THREADS={threads} hydrotools sph run {input.config} {params.sets} "
        "-o {params.out} --force > {log} 2>&1"


rule sph_compare:
    input:
        f"{RESULTS}/sph/{{name}}/diagnostics.nc",
    output:
        json=f"{RESULTS}/sph/{{name}}_compare.json",
        png=f"{RESULTS}/sph/{{name}}_compare.png",
    params:
        snapshot=lambda wc: last_snapshot(RUNS[wc.name], f"{RESULTS}/sph/{wc.name}"),
        kind=lambda wc: run_file(RUNS[wc.name])["problem"],
    log:
        f"{RESULTS}/logs/sph_compare_{{name}}.log",
    shell:
        "hydrotools sph compare {params.snapshot} --problem {params.kind} --json "
        "--png {output.png} --force > {output.json} 2> {log}"


rule sod_sweep_run:
    input:
        config=SWEEP["config"],
    output:
        diagnostics=f"{RESULTS}/sph/sod1d_sweep/res{{resolution}}/diagnostics.nc",
    params:
        out=lambda wc: f"{RESULTS}/sph/sod1d_sweep/res{wc.resolution}",
    log:
        f"{RESULTS}/logs/sod_sweep_run_res{{resolution}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/sod_sweep_run_res{{resolution}}.tsv"
    threads: THREADS
    shell:
        "NUMBA_NUM_THREADS={threads} hydrotools sph run {input.config} "
        "--set resolution={wildcards.resolution} --set n_snapshots=1 "
        "-o {params.out} --force > {log} 2>&1"


rule sod_sweep_compare:
    input:
        f"{RESULTS}/sph/sod1d_sweep/res{{resolution}}/diagnostics.nc",
    output:
        json=f"{RESULTS}/sph/sod1d_sweep/res{{resolution}}_compare.json",
        png=f"{RESULTS}/sph/sod1d_sweep/res{{resolution}}_compare.png",
    params:
        snapshot=lambda wc: f"{RESULTS}/sph/sod1d_sweep/res{wc.resolution}/snapshot_000.hdf5",
    log:
        f"{RESULTS}/logs/sod_sweep_compare_res{{resolution}}.log",
    shell:
        "hydrotools sph compare {params.snapshot} --problem sod --json "
        "--png {output.png} --force > {output.json} 2> {log}"


rule sod_convergence:
    input:
        expand(
            f"{RESULTS}/sph/sod1d_sweep/res{{resolution}}_compare.json",
            resolution=SWEEP["resolutions"],
        ),
    output:
        json=f"{RESULTS}/sph/sod1d_convergence.json",
        png=f"{RESULTS}/sph/sod1d_convergence.png",
    params:
        resolutions=" ".join(f"--resolution {r}" for r in SWEEP["resolutions"]),
    log:
        f"{RESULTS}/logs/sod_convergence.log",
    shell:
        "python {SCRIPTS}/convergence.py {input} {params.resolutions} "
        "--json {output.json} -o {output.png} > {log} 2>&1"


rule box_run:
    input:
        config=lambda wc: BOXES[wc.box]["config"],
    output:
        diagnostics=f"{RESULTS}/sph/boxes/{{box}}/diagnostics.nc",
    params:
        sets=lambda wc: sets(BOXES[wc.box]),
        out=lambda wc: f"{RESULTS}/sph/boxes/{wc.box}",
    log:
        f"{RESULTS}/logs/box_run_{{box}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/box_run_{{box}}.tsv"
    threads: THREADS
    shell:
        "NUMBA_NUM_THREADS={threads} hydrotools sph run {input.config} {params.sets} "
        "-o {params.out} --force > {log} 2>&1"


rule box_check:
    input:
        f"{RESULTS}/sph/boxes/{{box}}/diagnostics.nc",
    output:
        json=f"{RESULTS}/sph/boxes/{{box}}_checks.json",
        png=f"{RESULTS}/sph/boxes/{{box}}_checks.png",
    log:
        f"{RESULTS}/logs/box_check_{{box}}.log",
    shell:
        "hydrotools sph plot-box {input} --json --png {output.png} --force "
        "> {output.json} 2> {log}"


rule compare_sod:
    output:
        json=f"{RESULTS}/compare/sod.json",
        png=f"{RESULTS}/compare/sod.png",
    params:
        grid=METHODS.get("sod", {}).get("grid_cells", 200),
        sph=METHODS.get("sod", {}).get("sph_resolution", 400),
    log:
        f"{RESULTS}/logs/compare_sod.log",
    benchmark:
        f"{RESULTS}/benchmarks/compare_sod.tsv"
    threads: THREADS
    shell:
        "NUMBA_NUM_THREADS={threads} hydrotools compare sod --methods sph,grid "
        "--grid-cells {params.grid} --sph-resolution {params.sph} --json "
        "--png {output.png} --force > {output.json} 2> {log}"
