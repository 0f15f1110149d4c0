# SH03: effective EOS (with the threshold), Kennicutt relation of self-gravitating sheets,
# a multiphase parcel relaxing to the quasi-static solution, and a plot of each; a sweep of
# the star formation timescale t0* (a wildcard) over the Kennicutt relation with one plot.
SFR = config["sfr"]
SFR_KINDS = ["eos", "kennicutt", "evolve"]
T0_STAR = [f"{t:g}" for t in SFR["t0_star_Gyr"]]


rule sfr_all:
    input:
        expand(f"{RESULTS}/sfr/{{kind}}.nc", kind=SFR_KINDS),
        expand(f"{RESULTS}/sfr/{{kind}}.png", kind=SFR_KINDS),
        f"{RESULTS}/sfr/kennicutt_t0_sweep.json",
        f"{RESULTS}/sfr/kennicutt_t0_sweep.png",


rule sfr_dataset:
    input:
        config=SFR["config"],
    output:
        f"{RESULTS}/sfr/{{kind}}.nc",
    wildcard_constraints:
        kind="|".join(SFR_KINDS),
    log:
        f"{RESULTS}/logs/sfr_{{kind}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/sfr_{{kind}}.tsv"
    shell:
        "hydrotools sfr {wildcards.kind} --config {input.config} -o {output} --force > {log} 2>&1"


rule sfr_plot:
    input:
        f"{RESULTS}/sfr/{{kind}}.nc",
    output:
        f"{RESULTS}/sfr/{{kind}}.png",
    wildcard_constraints:
        kind="|".join(SFR_KINDS),
    log:
        f"{RESULTS}/logs/sfr_plot_{{kind}}.log",
    shell:
        "hydrotools sfr plot {input} -o {output} --force > {log} 2>&1"


rule sfr_kennicutt_t0:
    input:
        config=SFR["config"],
    output:
        f"{RESULTS}/sfr/kennicutt_t0/t0_{{t0}}Gyr.nc",
    wildcard_constraints:
        t0=r"[0-9.e+-]+",
    log:
        f"{RESULTS}/logs/sfr_kennicutt_t0_{{t0}}Gyr.log",
    benchmark:
        f"{RESULTS}/benchmarks/sfr_kennicutt_t0_{{t0}}Gyr.tsv"
    shell:
        "hydrotools sfr kennicutt --config {input.config} --set 'sh03.t0_star={wildcards.t0} Gyr' "
        "-o {output} --force > {log} 2>&1"


rule sfr_kennicutt_sweep:
    input:
        expand(f"{RESULTS}/sfr/kennicutt_t0/t0_{{t0}}Gyr.nc", t0=T0_STAR),
    output:
        json=f"{RESULTS}/sfr/kennicutt_t0_sweep.json",
        png=f"{RESULTS}/sfr/kennicutt_t0_sweep.png",
    log:
        f"{RESULTS}/logs/sfr_kennicutt_sweep.log",
    shell:
        "python {SCRIPTS}/kennicutt_sweep.py {input} --json {output.json} -o {output.png} "
        "> {log} 2>&1"
