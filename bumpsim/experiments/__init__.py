"""Experiments of the paper (SPEC §6): batch runs, per-run metrics, sweep summaries, the
paper-vs-ours comparison table and the benchmark summary, one module each.

==================  ===========================================================================
module              owns
==================  ===========================================================================
``batch``           sweeps (``--sweep key=a,b``), case names, :func:`run_batch`
``metrics``         per-run metrics of a result (:func:`run_metrics`), metric/parameter names
``summary``         summary Datasets (dimension ``run``): :func:`summarize`, concatenation
``comparison``      the paper-vs-ours table: :func:`compare`, :func:`write_comparison`
``benchmarks``      Snakemake benchmark TSVs into one table: :func:`collect_benchmarks`
``progress``        progress bars (tqdm, line-per-update outside a terminal)
``incline``         the incline tables and paper rows (SPEC §9, issue 12): friction law,
                    independence, trapping, phase boundaries, random spacing
==================  ===========================================================================

Everything here works on result files (:mod:`bumpsim.result`); nothing here is physics. The
workflow calls it through the CLI: ``bumpsim batch``, ``bumpsim summarize``, ``bumpsim compare``,
``bumpsim benchmarks``. The names below are the package's interface (CLI, workflow, tests).
"""
from __future__ import annotations

from .batch import case_name, expand_sweeps, parse_sweep, run_batch
from .benchmarks import collect_benchmarks
from .comparison import Check, compare, write_comparison
from .metrics import (FIRST_DISCS, METRICS, PARAMETER_ATTRS, PARAMETERS, RAGGED, REST_TOL,
                      STATUS_FLAGS, head_on_angle, per_disc_loss, run_metrics, run_record,
                      trough_x)
from .progress import progress
from .summary import concat_summaries, summarize, summary_dataset

__all__ = ["parse_sweep", "expand_sweeps", "case_name", "run_batch", "run_metrics", "run_record",
           "summarize", "summary_dataset", "concat_summaries", "compare", "write_comparison",
           "Check", "collect_benchmarks", "trough_x", "head_on_angle", "per_disc_loss", "progress", "PARAMETERS",
           "PARAMETER_ATTRS", "METRICS", "RAGGED", "STATUS_FLAGS", "FIRST_DISCS", "REST_TOL"]
