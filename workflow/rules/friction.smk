# Issue 13 / SPEC §9.2: Coulomb friction and rolling on the validation scene at several mu
# (S_stop, the shares of the travel spent rolling / sliding / in flight, the dissipation split
# E_beta vs E_mu). The cases are the `friction` table of common.smk; the runs go through the
# shared rules of simulate.smk (rule simulate_friction). `snakemake friction` builds this part.


rule figures_friction:
    """All figures of this experiment, drawn in one process (`bumpsim figure`)."""
    input:
        figure_inputs("friction"),
    output:
        **figure_outputs("friction"),
    params:
        args=figure_args("friction"),
        cli=BUMPSIM,
    log:
        f"{LOG}/figures/friction.log",
    benchmark:
        f"{BENCH}/figures/friction.tsv"
    conda:
        ENV
    shell:
        "{params.cli} figure {params.args} > {log} 2>&1"


rule friction:
    input:
        summary("friction"),
        figure_files("friction"),
        recordings("friction"),
