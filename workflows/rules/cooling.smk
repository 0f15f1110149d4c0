# Cooling tables (with and without a UV background) one per redshift, their cooling-curve plots,
# and a parcel cooling at fixed density. A redshift is a wildcard: changing one in the config
# reruns only its tables and plots (and the report that lists them). Every rule that reads a
# config file takes it as an input, so editing the file reruns what depends on it.
COOLING = config["cooling"]
REDSHIFTS = [f"{z:g}" for z in COOLING["redshifts"]]


rule cooling_all:
    input:
        expand(f"{RESULTS}/cooling/table_{{uvb}}_z{{z}}.nc", uvb=COOLING["uvb"], z=REDSHIFTS),
        expand(f"{RESULTS}/cooling/curve_{{uvb}}_z{{z}}.png", uvb=COOLING["uvb"], z=REDSHIFTS),
        expand(f"{RESULTS}/cooling/parcel_{{uvb}}.nc", uvb=COOLING["uvb"]),
        expand(f"{RESULTS}/cooling/parcel_{{uvb}}.png", uvb=COOLING["uvb"]),


wildcard_constraints:
    z=r"[0-9.e+-]+",


rule cooling_table:
    input:
        config=COOLING["config"],
    output:
        f"{RESULTS}/cooling/table_{{uvb}}_z{{z}}.nc",
    log:
        f"{RESULTS}/logs/cooling_table_{{uvb}}_z{{z}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/cooling_table_{{uvb}}_z{{z}}.tsv"
    threads: THREADS
    shell:
        "NUMBA_NUM_THREADS={threads} hydrotools cooling table --config {input.config} "
        "--uvb {wildcards.uvb} --redshift {wildcards.z} -o {output} --force > {log} 2>&1"


rule cooling_plot:
    input:
        f"{RESULTS}/cooling/table_{{uvb}}_z{{z}}.nc",
    output:
        f"{RESULTS}/cooling/curve_{{uvb}}_z{{z}}.png",
    params:
        nH=" ".join(f"--nH {n}" for n in COOLING["plot_nH"]),
    log:
        f"{RESULTS}/logs/cooling_plot_{{uvb}}_z{{z}}.log",
    shell:
        "hydrotools cooling plot {input} {params.nH} -o {output} --force > {log} 2>&1"


rule cooling_parcel:
    input:
        config=COOLING["config"],
    output:
        nc=f"{RESULTS}/cooling/parcel_{{uvb}}.nc",
        png=f"{RESULTS}/cooling/parcel_{{uvb}}.png",
    log:
        f"{RESULTS}/logs/cooling_parcel_{{uvb}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/cooling_parcel_{{uvb}}.tsv"
    shell:
        "hydrotools cooling evolve --config {input.config} --uvb {wildcards.uvb} "
        "-o {output.nc} --png {output.png} --force > {log} 2>&1"
