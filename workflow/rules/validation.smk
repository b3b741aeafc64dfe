# Fig. 7: v0 in {0.3, 0.5, 1.0}, beta = 0.5, DEM and the exact rigid model (event).
# The cases are the `validation` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake validation` builds this part.


rule validation:
    input:
        summary('validation'),
        figure_files("validation"),
        recordings("validation"),
