# Figs. 16-19: 250 seeded mixed surfaces per gap reading, v0 = 0.5, start on disc 21;
# fanned out in chunks (rule batch), gathered into results/mixed/summary.nc.
# The cases are the `mixed` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake mixed` builds this part.


rule figures_mixed:
    """All figures of this experiment, drawn in one process (`bumpsim figure`)."""
    input:
        figure_inputs("mixed"),
    output:
        **figure_outputs("mixed"),
    params:
        args=figure_args("mixed"),
        cli=BUMPSIM,
    log:
        f"{LOG}/figures/mixed.log",
    benchmark:
        f"{BENCH}/figures/mixed.tsv"
    conda:
        ENV
    shell:
        "{params.cli} figure {params.args} > {log} 2>&1"


rule mixed:
    input:
        summary('mixed'),
        figure_files("mixed"),
        recordings("mixed"),
