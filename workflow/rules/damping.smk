# Fig. 8: v0 = 0.5, beta in {0.1, 0.9}; full run and the first 3 discs.
# The cases are the `damping` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake damping` builds this part.


rule damping:
    input:
        summary('damping'),
        figure_files("damping"),
        recordings("damping"),
