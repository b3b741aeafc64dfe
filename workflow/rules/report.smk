# The paper-vs-ours table, the work-precision benchmark and the benchmark summary (the
# simulation and gather jobs are in simulate.smk).


rule compare:
    """Every number of SPEC §6 next to ours, with tolerance and pass/fail."""
    input:
        **compare_inputs(),
    output:
        md=f"{RES}/paper_comparison.md",
        csv=report(f"{RES}/paper_comparison.csv", caption="../report/comparison.rst",
                   category="Paper comparison"),
        bench=f"{BENCH}/compare/paper_comparison.tsv",
    params:
        inputs=lambda wc, input: " ".join(f"--input {k}={v}" for k, v in input.items()),
        cli=BUMPSIM,
    log:
        f"{LOG}/compare/paper_comparison.log",
    conda:
        ENV
    shell:
        "{params.cli} chain --benchmark {output.bench} compare {params.inputs} -o {output.md} "
        "--csv {output.csv} > {log} 2>&1"


rule work_precision:
    """Work-precision of the solvers (SPEC §7, issue 7): error against wall time for the time
    steps of config `work_precision` (bench/work_precision.py; its Markdown table beside the
    NetCDF). Config switch experiments.work_precision."""
    input:
        compiled(),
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
    priority: work_precision_priority()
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
