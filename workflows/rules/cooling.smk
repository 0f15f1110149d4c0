# Cooling tables (with and without a UV background), their cooling-curve plots, and a parcel
# cooling at fixed density.
COOLING = config["cooling"]
REDSHIFT_ARGS = " ".join(f"--redshift {z}" for z in COOLING["redshifts"])


rule cooling_all:
    input:
        expand(f"{RESULTS}/cooling/table_{{uvb}}.nc", uvb=COOLING["uvb"]),
        expand(f"{RESULTS}/cooling/curve_{{uvb}}.png", uvb=COOLING["uvb"]),
        expand(f"{RESULTS}/cooling/parcel_{{uvb}}.nc", uvb=COOLING["uvb"]),


rule cooling_table:
    output:
        f"{RESULTS}/cooling/table_{{uvb}}.nc",
    params:
        redshifts=REDSHIFT_ARGS,
    log:
        f"{RESULTS}/logs/cooling_table_{{uvb}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/cooling_table_{{uvb}}.tsv"
    threads: 2
    shell:
        "NUMBA_NUM_THREADS={threads} hydrotools cooling table --config {COOLING[config]} "
        "--uvb {wildcards.uvb} {params.redshifts} -o {output} --force > {log} 2>&1"


rule cooling_plot:
    input:
        f"{RESULTS}/cooling/table_{{uvb}}.nc",
    output:
        f"{RESULTS}/cooling/curve_{{uvb}}.png",
    params:
        nH=" ".join(f"--nH {n}" for n in COOLING["plot_nH"]),
    log:
        f"{RESULTS}/logs/cooling_plot_{{uvb}}.log",
    shell:
        "hydrotools cooling plot {input} {params.nH} -o {output} --force > {log} 2>&1"


rule cooling_parcel:
    output:
        nc=f"{RESULTS}/cooling/parcel_{{uvb}}.nc",
        png=f"{RESULTS}/cooling/parcel_{{uvb}}.png",
    log:
        f"{RESULTS}/logs/cooling_parcel_{{uvb}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/cooling_parcel_{{uvb}}.tsv"
    shell:
        "hydrotools cooling evolve --config {COOLING[config]} --uvb {wildcards.uvb} "
        "-o {output.nc} --plot {output.png} --force > {log} 2>&1"
