# Figs. 12-14: the r-bar x eta table (44 uniform rows), v0 = 1.0, beta = 0.9;
# one batch job per r-bar sweeping eta.
# The cases are the `gap_sweep` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake gap_sweep` builds this part.


rule gap_sweep:
    input:
        summary('gap_sweep'),
        figure_files("gap_sweep"),
