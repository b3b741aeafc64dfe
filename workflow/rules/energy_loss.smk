# Fig. 9: v0 = 0.5, six betas; dE at the primary collision and per base disc (eq. 39).
# The cases are the `energy_loss` table of common.smk; the runs go through the shared rules of
# simulate.smk. `snakemake energy_loss` builds this part.


rule figures_energy_loss:
    """All figures of this experiment, drawn in one process (`bumpsim figure`)."""
    input:
        figure_inputs("energy_loss"),
    output:
        **figure_outputs("energy_loss"),
    params:
        args=figure_args("energy_loss"),
        cli=BUMPSIM,
    log:
        f"{LOG}/figures/energy_loss.log",
    benchmark:
        f"{BENCH}/figures/energy_loss.tsv"
    conda:
        ENV
    shell:
        "{params.cli} figure {params.args} > {log} 2>&1"


rule energy_loss:
    input:
        summary('energy_loss'),
        figure_files("energy_loss"),
        recordings("energy_loss"),
