# Fig. 10: v0 = 1.0, beta = 0.9; E_k, E_s, U, E_beta, E_t vs S.
# The cases are the `energy_budget` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake energy_budget` builds this part.


rule figures_energy_budget:
    """All figures of this experiment, drawn in one process (`bumpsim figure`)."""
    input:
        figure_inputs("energy_budget"),
    output:
        **figure_outputs("energy_budget"),
    params:
        args=figure_args("energy_budget"),
        cli=BUMPSIM,
    log:
        f"{LOG}/figures/energy_budget.log",
    benchmark:
        f"{BENCH}/figures/energy_budget.tsv"
    conda:
        ENV
    shell:
        "{params.cli} figure {params.args} > {log} 2>&1"


rule energy_budget:
    input:
        runs('energy_budget'),
        figure_files("energy_budget"),
        recordings("energy_budget"),
