# Fig. 8: v0 = 0.5, beta in {0.1, 0.9}; full run and the first 3 discs.
# The cases are the `damping` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake damping` builds this part.


rule figures_damping:
    """All figures of this experiment, drawn in one process (`bumpsim figure`)."""
    input:
        figure_inputs("damping"),
    output:
        **figure_outputs("damping"),
    params:
        args=figure_args("damping"),
        cli=BUMPSIM,
    log:
        f"{LOG}/figures/damping.log",
    benchmark:
        f"{BENCH}/figures/damping.tsv"
    conda:
        ENV
    shell:
        "{params.cli} figure {params.args} > {log} 2>&1"


rule damping:
    input:
        summary('damping'),
        figure_files("damping"),
        recordings("damping"),
