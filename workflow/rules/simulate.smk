# The three mechanisms every experiment uses: one run per job (simulate), many runs in one
# process (batch, for sweeps of cheap runs), and gathering runs into one summary (summarize).
# What each experiment runs is in the case tables of common.smk.


rule simulate:
    """One scene -> one result NetCDF (`bumpsim run`): the trajectory cases, and the mixed
    samples that are recorded (the same scene as in their batch)."""
    input:
        lambda wc: SCENE_FILES.get(wc.experiment, {}).get(wc.case, []),
    output:
        f"{RES}/{{experiment}}/runs/{{case}}.nc",
    params:
        sets=lambda wc: set_args(scene_overrides(wc)),
        cli=BUMPSIM,
    log:
        f"{LOG}/simulate/{{experiment}}/{{case}}.log",
    benchmark:
        f"{BENCH}/simulate/{{experiment}}/{{case}}.tsv"
    conda:
        ENV
    shell:
        "{params.cli} run {input} -o {output} {params.sets} > {log} 2>&1"


rule batch:
    """A sweep of scenes run in one process (`bumpsim batch`, tqdm progress in the log)."""
    output:
        f"{RES}/{{experiment}}/batches/{{case}}.nc",
    params:
        args=batch_args,
        cli=BUMPSIM,
    log:
        f"{LOG}/batch/{{experiment}}/{{case}}.log",
    benchmark:
        f"{BENCH}/batch/{{experiment}}/{{case}}.tsv"
    conda:
        ENV
    shell:
        "{params.cli} batch -o {output} {params.args} > {log} 2>&1"


rule summarize:
    """All runs (or batches) of an experiment -> results/<experiment>/summary.nc."""
    input:
        lambda wc: runs(wc.experiment) + batches(wc.experiment),
    output:
        f"{RES}/{{experiment}}/summary.nc",
    params:
        k=C["mixed"]["collision_index"],
        cli=BUMPSIM,
    log:
        f"{LOG}/summarize/{{experiment}}.log",
    benchmark:
        f"{BENCH}/summarize/{{experiment}}.tsv"
    conda:
        ENV
    shell:
        "{params.cli} summarize {input} -o {output} --collision-index {params.k} > {log} 2>&1"
