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

#: public name -> submodule that defines it, imported on first access (PEP 562): ``bumpsim
#: batch`` imports ``batch`` and ``summary`` only, without the comparison table's xarray
_EXPORTS = {
    **dict.fromkeys(["parse_sweep", "expand_sweeps", "case_name", "run_batch", "batch_fields"],
                    "batch"),
    "collect_benchmarks": "benchmarks",
    **dict.fromkeys(["Check", "compare", "write_comparison"], "comparison"),
    **dict.fromkeys(["FIRST_DISCS", "METRICS", "PARAMETER_ATTRS", "PARAMETERS", "RAGGED",
                     "REST_TOL", "STATUS_FLAGS", "head_on_angle", "per_disc_loss",
                     "run_metrics", "run_record", "trough_x"], "metrics"),
    "progress": "progress",
    **dict.fromkeys(["concat_summaries", "summarize", "summary_dataset", "summary_fields"],
                    "summary"),
}

__all__ = list(_EXPORTS)


def __getattr__(name):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted([*globals(), *_EXPORTS])
