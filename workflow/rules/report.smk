# The paper-vs-ours table, rerun recordings and the benchmark summary (the figure rules are in
# the experiment files).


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


rule record:
    """A rerun recording of all runs of a trajectory experiment (`bumpsim record`)."""
    input:
        lambda wc: runs(wc.experiment),
    output:
        f"{RES}/recordings/{{experiment}}.rrd",
    params:
        fps=C["recording"]["fps"],
        cli=BUMPSIM,
    log:
        f"{LOG}/record/{{experiment}}.log",
    benchmark:
        f"{BENCH}/record/{{experiment}}.tsv"
    conda:
        ENV
    shell:
        "CI=true {params.cli} record {input} -o {output} --fps {params.fps} > {log} 2>&1"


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
