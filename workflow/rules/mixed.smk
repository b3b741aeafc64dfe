# Figs. 16-19: 250 seeded mixed surfaces per gap reading, v0 = 0.5, start on disc 21;
# fanned out in chunks (rule batch), gathered into results/mixed/summary.nc.
# The cases are the `mixed` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake mixed` builds this part.


rule mixed:
    input:
        summary('mixed'),
        figure_files("mixed"),
        recordings("mixed"),
