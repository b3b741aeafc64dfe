# Figs. 21-23: one run per scene file matching clumps.scenes (config switch experiments.clumps).
# The cases are the `clumps` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake clumps` builds this part.


rule clumps:
    input:
        summary('clumps'),
        figure_files("clumps"),
        recordings("clumps"),
