# The three mechanisms every experiment uses: its single runs in one job (simulate_<exp>), sweeps
# of cheap runs in one process each (batch), and gathering runs into one summary (summarize).
# What each experiment runs is in the case tables of common.smk.


# rule simulate_<experiment>: all single runs of one experiment in one process (`bumpsim run
# --cases`: one interpreter start and one numba cache load for all of them, where a job per run
# paid ~0.5-1 s each). Any run file, or `snakemake --forcerun simulate_validation`, reruns the
# experiment's job.
for _exp in SINGLE_RUN_EXPERIMENTS:
    if not run_cases(_exp):
        continue

    rule:
        name:
            f"simulate_{_exp}"
        input:
            sorted({f for f, _ in run_cases(_exp).values() if f}),
        output:
            [f"{RES}/{_exp}/runs/{c}.nc" for c in run_cases(_exp)],
        params:
            cases=cases_arg(_exp),
            outdir=lambda wc, output: os.path.dirname(output[0]),
            cli=BUMPSIM,
        log:
            f"{LOG}/simulate/{_exp}.log",
        benchmark:
            f"{BENCH}/simulate/{_exp}.tsv"
        conda:
            ENV
        shell:
            "{params.cli} run --cases {params.cases} --outdir {params.outdir} > {log} 2>&1"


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
