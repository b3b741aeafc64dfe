# SPEC §9 / issue 12: inclined bumpy lines — the regimes of motion (trapped, steady,
# accelerating), v-bar(theta) for both DEM damping-mass conventions and the exact event solver,
# the friction law mu_eff = tan(theta) vs v-bar beside the horizontal runs' law, independence of
# the material and of the start, trapping distances, the theta x R/r phase diagram and random
# spacing (docs/incline.md). The batches are the `incline` table of common.smk (rule batch of
# simulate.smk); the steady and accelerating runs of the recording go through rule simulate_incline.
# `snakemake incline` builds this part.


rule incline_report:
    """The incline tables (v-bar(theta), friction-law fits, independence spreads, trapping fit,
    phase boundaries, random spacing) from the summaries (`bumpsim incline-report`)."""
    input:
        summary=summary("incline"),
        horizontal=incline_horizontal_inputs(),
    output:
        md=report(f"{RES}/incline/incline.md", caption="../report/incline.rst",
                  category="Incline"),
        nc=f"{RES}/incline/incline_tables.nc",
    params:
        horizontal=lambda wc, input: " ".join(f"--horizontal {p}" for p in input.horizontal),
        cli=BUMPSIM,
    log:
        f"{LOG}/incline/report.log",
    benchmark:
        f"{BENCH}/incline/report.tsv"
    conda:
        ENV
    shell:
        "{params.cli} incline-report {input.summary} {params.horizontal} -o {output.md} "
        "--nc {output.nc} > {log} 2>&1"


rule figures_incline:
    """All figures of this experiment, drawn in one process (`bumpsim figure`)."""
    input:
        figure_inputs("incline"),
    output:
        **figure_outputs("incline"),
    params:
        args=figure_args("incline"),
        cli=BUMPSIM,
    log:
        f"{LOG}/figures/incline.log",
    benchmark:
        f"{BENCH}/figures/incline.tsv"
    conda:
        ENV
    shell:
        "{params.cli} figure {params.args} > {log} 2>&1"


rule incline:
    input:
        summary("incline"),
        f"{RES}/incline/incline.md",
        figure_files("incline"),
        recordings("incline"),
