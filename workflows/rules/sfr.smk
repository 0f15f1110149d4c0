# SH03: effective EOS (with the threshold), Kennicutt relation of self-gravitating sheets,
# a multiphase parcel relaxing to the quasi-static solution, and a plot of each.
SFR = config["sfr"]
SFR_KINDS = ["eos", "kennicutt", "evolve"]


rule sfr_all:
    input:
        expand(f"{RESULTS}/sfr/{{kind}}.nc", kind=SFR_KINDS),
        expand(f"{RESULTS}/sfr/{{kind}}.png", kind=SFR_KINDS),


rule sfr_dataset:
    output:
        f"{RESULTS}/sfr/{{kind}}.nc",
    wildcard_constraints:
        kind="|".join(SFR_KINDS),
    log:
        f"{RESULTS}/logs/sfr_{{kind}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/sfr_{{kind}}.tsv"
    shell:
        "hydrotools sfr {wildcards.kind} --config {SFR[config]} -o {output} --force > {log} 2>&1"


rule sfr_plot:
    input:
        f"{RESULTS}/sfr/{{kind}}.nc",
    output:
        f"{RESULTS}/sfr/{{kind}}.png",
    log:
        f"{RESULTS}/logs/sfr_plot_{{kind}}.log",
    shell:
        "hydrotools sfr plot {input} -o {output} --force > {log} 2>&1"
