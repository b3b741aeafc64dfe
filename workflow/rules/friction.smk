# Issue 13 / SPEC §9.2: Coulomb friction and rolling on the validation scene at several mu
# (S_stop, the shares of the travel spent rolling / sliding / in flight, the dissipation split
# E_beta vs E_mu). The cases are the `friction` table of common.smk; the runs go through the
# shared rules of simulate.smk (rule simulate_friction). `snakemake friction` builds this part.


rule friction:
    input:
        summary("friction"),
        figure_files("friction"),
        recordings("friction"),
