# Fig. 9: v0 = 0.5, six betas; dE at the primary collision and per base disc (eq. 39).
# The cases are the `energy_loss` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake energy_loss` builds this part.


rule energy_loss:
    input:
        summary('energy_loss'),
        figure_files("energy_loss"),
        recordings("energy_loss"),
