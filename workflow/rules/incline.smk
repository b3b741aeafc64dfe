# SPEC §9 / issue 12: inclined bumpy lines — the regimes of motion (trapped, steady,
# accelerating), v-bar(theta) for both DEM damping-mass conventions and the exact event solver,
# the friction law mu_eff = tan(theta) vs v-bar beside the horizontal runs' law, independence of
# the material and of the start, trapping distances, the theta x R/r phase diagram and random
# spacing (docs/incline.md). The batches are the `incline` table of common.smk (rule batch of
# simulate.smk); the steady and accelerating runs of the recording go through rule simulate_incline.
# `snakemake incline` builds this part.


rule incline:
    input:
        summary("incline"),
        f"{RES}/incline/incline.md",
        figure_files("incline"),
        recordings("incline"),
