# Figs. 21-23: one run per scene file matching clumps.scenes (config switch experiments.clumps).
# The cases are the `clumps` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake clumps` builds this part.


rule figures_clumps:
    """All figures of this experiment, drawn in one process (`bumpsim figure`)."""
    input:
        figure_inputs("clumps"),
    output:
        **figure_outputs("clumps"),
    params:
        args=figure_args("clumps"),
        cli=BUMPSIM,
    log:
        f"{LOG}/figures/clumps.log",
    benchmark:
        f"{BENCH}/figures/clumps.tsv"
    conda:
        ENV
    shell:
        "{params.cli} figure {params.args} > {log} 2>&1"


rule clumps:
    input:
        summary('clumps'),
        figure_files("clumps"),
        recordings("clumps"),
