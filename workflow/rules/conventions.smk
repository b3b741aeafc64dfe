# SPEC §2: S_stop vs beta for reduced/body x full/no_tension DEM beside the rigid model;
# per v0 one DEM batch and one rigid batch.
# The cases are the `conventions` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake conventions` builds this part.


rule conventions:
    input:
        summary('conventions'),
        figure_files("conventions"),
