# Simulator: the speed benchmark (by hand or `snakemake results/benchmarks/sim.csv`, never
# part of `all`) and a Figure 1 view of one random-policy episode per month. See docs/simulator.md.


rule benchmark:
    """Simulator and wind-lookup speed (hab bench) on the first month's cubes; never part of `all`."""
    input:
        synthetic=f"results/winds/synthetic/{MONTHS[0]}.zarr",
        forecast=f"results/winds/forecast/{MONTHS[0]}.zarr",
    output:
        "results/benchmarks/sim.csv",
    params:
        month=MONTHS[0],
        hab=HAB_CMD,
    log:
        "logs/sim/benchmark.log",
    threads: 1
    conda:
        "../envs/hab.yaml"
    resources:
        runtime=20,
    shell:
        "{params.hab} bench --month {params.month} --results results --out {output} > {log} 2>&1"


rule simulate_figure:
    """One episode of a baseline policy drawn as the paper's Figure 1 view."""
    input:
        synthetic="results/winds/synthetic/{month}.zarr",
        forecast="results/winds/forecast/{month}.zarr",
    output:
        "results/figures/simulate_{month}_{policy}.png",
    wildcard_constraints:
        policy="random|stay|greedy",
    params:
        seed=CFG.seed,
        hab=HAB_CMD,
    log:
        "logs/sim/simulate_{month}_{policy}.log",
    threads: 1
    conda:
        "../envs/hab.yaml"
    shell:
        "{params.hab} simulate --month {wildcards.month} --policy {wildcards.policy} --seed {params.seed} "
        "--results results --out {output} > {log} 2>&1"
