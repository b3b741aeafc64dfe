# The jobs of every experiment (the plan is in common.smk, "the job plan"): simulation jobs that
# make run and batch files, and gather jobs that turn them into summaries, figures and
# recordings. Each job is one `bumpsim chain` process: one interpreter start, one set of imports
# and numba cache loads for all its commands (issue 11: a process costs ~1-1.5 s before its
# first step, more than most runs). The process writes its own benchmark TSV (`chain
# --benchmark`, an output of the job) instead of snakemake's `benchmark:` polling.


# rule simulate_<group> (the single runs of a group of experiments: `bumpsim run --cases` per
# experiment) and batch_<experiment>_<k> (sweeps of cheap runs, `bumpsim batch`, several
# batches dealt to at most `jobs.<experiment>` jobs). Any run or batch file, or
# `snakemake --forcerun simulate_trajectories`, reruns its job.
# rule compile_<part>: the numba kernels of one part compiled into the cache before the
# simulation jobs start (`bumpsim compile --kernels`, when the installed bumpsim has it; config
# `compile`): the two parts on the two cores, cheap when the cache is warm.
for _part, _kernels in COMPILE_PARTS.items():

    rule:
        name:
            f"compile_{_part}"
        output:
            done=f"{RES}/compiled/{_part}.txt",
            bench=f"{BENCH}/compile/{_part}.tsv",
        params:
            kernels=_kernels,
            cli=BUMPSIM,
        log:
            f"{LOG}/compile/{_part}.log",
        priority: PRIORITY["compile"]
        conda:
            ENV
        shell:
            "{params.cli} chain --benchmark {output.bench} compile --kernels {params.kernels} "
            "> {output.done} 2> {log}"


for _name, _job in SIM_JOBS.items():

    rule:
        name:
            _name
        input:
            sim_inputs(_job),
            compiled(),
        output:
            sim_outputs(_job),
            bench=_job["bench"],
        params:
            command=sim_command(_job),
        log:
            _job["log"],
        priority: _job["priority"]
        conda:
            ENV
        shell:
            "{params.command} > {log} 2>&1"


# rule gather_<group>: the summaries (`bumpsim summarize`), figures (`bumpsim figure`),
# recordings (`bumpsim record --cases`) and, for the incline, the tables (`bumpsim
# incline-report`) of a group of experiments whose files are ready together.
for _name, _job in GATHER_JOBS.items():

    rule:
        name:
            _name
        input:
            _job["inputs"],
        output:
            *_job["unnamed"],
            **_job["named"],
            bench=_job["bench"],
        params:
            command=_job["command"],
        log:
            _job["log"],
        localrule: True
        conda:
            ENV
        shell:
            "{params.command} > {log} 2>&1"
