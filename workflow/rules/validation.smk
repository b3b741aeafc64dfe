# Fig. 7: v0 in {0.3, 0.5, 1.0}, beta = 0.5, DEM and the exact rigid model (event).
# The cases are the `validation` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake validation` builds this part.


rule figures_validation:
    """All figures of this experiment, drawn in one process (`bumpsim figure`)."""
    input:
        figure_inputs("validation"),
    output:
        **figure_outputs("validation"),
    params:
        args=figure_args("validation"),
        cli=BUMPSIM,
    log:
        f"{LOG}/figures/validation.log",
    benchmark:
        f"{BENCH}/figures/validation.tsv"
    conda:
        ENV
    shell:
        "{params.cli} figure {params.args} > {log} 2>&1"


rule validation:
    input:
        summary('validation'),
        figure_files("validation"),
        recordings("validation"),
