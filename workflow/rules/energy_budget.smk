# Fig. 10: v0 = 1.0, beta = 0.9; E_k, E_s, U, E_beta, E_t vs S.
# The cases are the `energy_budget` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake energy_budget` builds this part.


rule energy_budget:
    input:
        runs('energy_budget'),
        figure_files("energy_budget"),
        recordings("energy_budget"),
