# SPEC §2: S_stop vs beta for reduced/body x full/no_tension DEM beside the rigid model;
# per v0 one DEM batch and one rigid batch.
# The cases are the `conventions` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake conventions` builds this part.


rule figures_conventions:
    """All figures of this experiment, drawn in one process (`bumpsim figure`)."""
    input:
        figure_inputs("conventions"),
    output:
        **figure_outputs("conventions"),
    params:
        args=figure_args("conventions"),
        cli=BUMPSIM,
    log:
        f"{LOG}/figures/conventions.log",
    benchmark:
        f"{BENCH}/figures/conventions.tsv"
    conda:
        ENV
    shell:
        "{params.cli} figure {params.args} > {log} 2>&1"


rule conventions:
    input:
        summary('conventions'),
        figure_files("conventions"),
