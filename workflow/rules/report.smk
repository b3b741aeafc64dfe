# The paper-vs-ours table, rerun recordings per case, the work-precision benchmark and the
# benchmark summary (the figure rules are in the experiment files).


rule compare:
    """Every number of SPEC §6 next to ours, with tolerance and pass/fail."""
    input:
        **compare_inputs(),
    output:
        md=f"{RES}/paper_comparison.md",
        csv=report(f"{RES}/paper_comparison.csv", caption="../report/comparison.rst",
                   category="Paper comparison"),
    params:
        inputs=lambda wc, input: " ".join(f"--input {k}={v}" for k, v in input.items()),
        cli=BUMPSIM,
    log:
        f"{LOG}/compare/paper_comparison.log",
    benchmark:
        f"{BENCH}/compare/paper_comparison.tsv"
    conda:
        ENV
    shell:
        "{params.cli} compare {params.inputs} -o {output.md} --csv {output.csv} > {log} 2>&1"


# rule record_<experiment>: the rerun recordings of one experiment's cases in one process
# (`bumpsim record --cases`), e.g. validation_v0~0.5.rrd (its DEM and event runs together, series
# named by the run files' stems), clumps_C1B2_free.rrd, mixed_sample~001.rrd (both gap readings).
for _exp in RECORDED:
    if not recordings(_exp):
        continue

    rule:
        name:
            f"record_{_exp}"
        input:
            sorted({f for n, (e, fs) in ALL_RECORDINGS.items() if e == _exp for f in fs}),
        output:
            recordings(_exp),
        params:
            cases=record_cases_arg(_exp),
            outdir=lambda wc, output: os.path.dirname(output[0]),
            fps=C["recording"]["fps"],
            cli=BUMPSIM,
        log:
            f"{LOG}/record/{_exp}.log",
        benchmark:
            f"{BENCH}/record/{_exp}.tsv"
        conda:
            ENV
        shell:
            "CI=true {params.cli} record --cases {params.cases} --outdir {params.outdir} "
            "--fps {params.fps} > {log} 2>&1"


rule work_precision:
    """Work-precision of the solvers (SPEC §7, issue 7): error against wall time for the time
    steps of config `work_precision` (bench/work_precision.py; its Markdown table beside the
    NetCDF). Config switch experiments.work_precision."""
    input:
        script=str(REPO / "bench" / "work_precision.py"),
    output:
        nc=WORK_PRECISION["nc"],
        md=WORK_PRECISION["md"],
        png=report(WORK_PRECISION["png"], category="Figures", subcategory="work_precision"),
    params:
        args=work_precision_args(),
        python=PYTHON,
    log:
        f"{LOG}/work_precision/work_precision.log",
    benchmark:
        f"{BENCH}/work_precision/work_precision.tsv"
    conda:
        ENV
    shell:
        "{params.python} {input.script} {params.args} --nc {output.nc} --png {output.png} "
        "--md {output.md} > {log} 2>&1"


rule benchmarks:
    """results/benchmarks.csv (a row per job) and benchmarks_by_rule.csv from all benchmark TSVs."""
    input:
        benchmark_files(),
    output:
        jobs=f"{RES}/benchmarks.csv",
        by_rule=f"{RES}/benchmarks_by_rule.csv",
    params:
        cli=BUMPSIM,
    log:
        f"{LOG}/benchmarks.log",
    conda:
        ENV
    shell:
        "{params.cli} benchmarks {input} -o {output.jobs} "
        "--by-rule {output.by_rule} > {log} 2>&1"
