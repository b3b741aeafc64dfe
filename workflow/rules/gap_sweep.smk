# Figs. 12-14: the r-bar x eta table (44 uniform rows), v0 = 1.0, beta = 0.9;
# one batch job per r-bar sweeping eta.
# The cases are the `gap_sweep` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake gap_sweep` builds this part.


rule figures_gap_sweep:
    """All figures of this experiment, drawn in one process (`bumpsim figure`)."""
    input:
        figure_inputs("gap_sweep"),
    output:
        **figure_outputs("gap_sweep"),
    params:
        args=figure_args("gap_sweep"),
        cli=BUMPSIM,
    log:
        f"{LOG}/figures/gap_sweep.log",
    benchmark:
        f"{BENCH}/figures/gap_sweep.tsv"
    conda:
        ENV
    shell:
        "{params.cli} figure {params.args} > {log} 2>&1"


rule gap_sweep:
    input:
        summary('gap_sweep'),
        figure_files("gap_sweep"),
