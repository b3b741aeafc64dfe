"""Batch runs: cartesian sweeps of scene keys run in one process (``bumpsim batch``), each run
reduced to its metrics (:mod:`.metrics`) and collected in a summary (:mod:`.summary`)."""
from __future__ import annotations

import itertools
import re
from pathlib import Path
from typing import TYPE_CHECKING

from .metrics import run_record
from .progress import progress
from .summary import summary_fields

if TYPE_CHECKING:
    import xarray as xr


# --------------------------------------------------------------------------------- sweeps
def parse_sweep(text: str) -> tuple[str, list]:
    """``'contact.damping=0.1,0.5'`` -> ``('contact.damping', [0.1, 0.5])``;
    ``'surface.sample=0:25'`` (integers start:stop[:step]) -> ``('surface.sample', [0, …, 24])``;
    several keys swept together (one value of each per case, not their product):
    ``'surface.radius|surface.count=0.15|220,0.1|320'`` ->
    ``('surface.radius|surface.count', [(0.15, 220), (0.1, 320)])``.
    """
    from ..scene import SceneError, yaml_load

    if "=" not in text:
        raise SceneError(f"--sweep {text!r}: expected key=v1,v2,... or key=start:stop")
    key, raw = (s.strip() for s in text.split("=", 1))
    keys = key.split("|")
    m = re.fullmatch(r"(-?\d+):(-?\d+)(?::(\d+))?", raw)
    if m and len(keys) == 1:
        a, b, step = int(m[1]), int(m[2]), int(m[3] or 1)
        values = list(range(a, b, step))
    elif len(keys) == 1:
        values = [yaml_load(v) for v in raw.split(",") if v.strip()]
    else:
        values = []
        for v in (v for v in raw.split(",") if v.strip()):
            parts = v.split("|")
            if len(parts) != len(keys):
                raise SceneError(f"--sweep {text!r}: value {v!r} has {len(parts)} parts for "
                                 f"{len(keys)} keys")
            values.append(tuple(yaml_load(x) for x in parts))
    if not values:
        raise SceneError(f"--sweep {text!r}: no values")
    return key, values


def expand_sweeps(sweeps) -> list[list[tuple[str, object]]]:
    """Cartesian product of ``[(key, values), ...]`` -> list of cases ``[(key, value), ...]``;
    a joint key ``a|b`` contributes its keys with the parts of one value. A key swept twice is
    a SceneError (its cases would each set it twice, the last value winning)."""
    from ..scene import SceneError

    if not sweeps:
        return [[]]
    keys = [k for k, _ in sweeps]
    flat = [part for k in keys for part in k.split("|")]
    if twice := sorted({k for k in flat if flat.count(k) > 1}):
        raise SceneError(f"--sweep: {twice[0]} is swept more than once (give all its values in "
                         "one --sweep, or sweep keys together with key1|key2=a1|a2,...)")
    cases = []
    for combo in itertools.product(*(v for _, v in sweeps)):
        case = []
        for k, v in zip(keys, combo):
            case += list(zip(k.split("|"), v)) if "|" in k else [(k, v)]
        cases.append(case)
    return cases


def case_name(case) -> str:
    """File-name-safe case name ``key~value_key~value`` (last component of each dotted key)."""
    if not case:
        return "case"
    return "_".join(f"{k.rsplit('.', 1)[-1]}~{v}" for k, v in case)



def run_batch(scene=None, overrides=(), sweeps=(), runs_dir=None, collision_index=15,
              show_progress=True) -> xr.Dataset:
    """Run every case of the cartesian ``sweeps`` over ``scene`` + ``overrides`` in this process
    and return their summary Dataset (the Dataset of :func:`batch_fields`)."""
    from ..result import fields_dataset

    return fields_dataset(batch_fields(scene, overrides, sweeps, runs_dir, collision_index,
                                       show_progress))


def batch_fields(scene=None, overrides=(), sweeps=(), runs_dir=None, collision_index=15,
                 show_progress=True) -> tuple[dict, dict, dict]:
    """Run every case of the cartesian ``sweeps`` over ``scene`` + ``overrides`` in this process
    and return their summary as :func:`.summary.summary_fields` (one kernel load for all; a
    tqdm bar on stderr). ``bumpsim batch`` writes it with :func:`bumpsim.result.write_fields`:
    the file ``write_netcdf(run_batch(...))`` writes, without importing xarray or pandas.

    ``runs_dir``: also write each run's full result there as ``<case>.nc``.

    The scenes come from one :class:`~bumpsim.scene.SceneSweep` (the scene of
    ``load_scene(scene, [*overrides, *case])``, each swept value validated once). The metrics
    of a run are computed from its :func:`~bumpsim.result.result_fields` (read
    through :class:`~bumpsim.result.RunFields`, no Dataset), the same content its file holds
    and :func:`.summary.summarize` reads: a batch's summary equals the summary of its run
    files (tests/test_experiments.py). The YAML of the resolved scene is dumped only for a
    file that is written.
    """
    from ..result import RunFields, result_fields, write_fields
    from ..scene import SceneError, SceneSweep
    from ..solvers import simulate

    cases = expand_sweeps(list(sweeps))
    it = progress(cases, desc="batch") if show_progress else cases
    records = []
    loader = SceneSweep(scene, overrides)
    for case in it:
        name = case_name(case)
        try:
            sc = loader.load(case)
        except SceneError as exc:
            raise SceneError(f"case {name}: {exc}") from None
        fields = result_fields(sc, simulate(sc), provenance=runs_dir is not None)
        if runs_dir is not None:
            write_fields(fields, Path(runs_dir) / f"{name}.nc")
        records.append(run_record(RunFields(fields), name, collision_index, sc.config))
    return summary_fields(records, collision_index)
