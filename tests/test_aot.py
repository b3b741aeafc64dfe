"""Ahead-of-time compiled kernels (bumpsim/solvers/aot.py, issue 11): bitwise the JIT's results,
every signature the drivers pass covered, and a run that needs no numba at all."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bumpsim import precompile
from bumpsim.solvers import aot, kernels

ROOT = Path(__file__).parents[1]

#: per kernel: scenes run to their end (rest, t_max or leaving the row) on every code path
SCENES = {
    "disc": [[], ["contact.damping=0.1", "start.vx=1.0", "surface.count=40"],
             ["contact.law=linear", "contact.dashpot=no_tension", "surface.gap_ratio=0.5"],
             ["surface.slope=2", "surface.count=60", "solver.t_max=3"],
             ["surface.kind=mixed", "surface.count=40", "contact.damping_mass=body"],
             ["solver.end=trapped", "surface.kind=mixed", "surface.count=40"]],
    "body": [["body.shape=clump", "body.clump=B", "solver.t_max=1.5"],
             ["contact.friction=0.5", "contact.shear_damping=0.3", "solver.t_max=1.5"],
             ["start.trough=3", "start.vx=0.3", "solver.t_max=1.0"],
             ["surface.clump=ring", "surface.sub_discs=5", "solver.t_max=1.0"]],
    "event": [["solver.method=event"], ["solver.method=event", "surface.kind=mixed"],
              ["solver.method=event", "surface.slope=3", "surface.count=30"],
              ("pitch_map", ["solver.method=event", "surface.slope=4", "surface.count=30"])],
    "paper": [["solver.method=paper"], ["solver.method=paper", "surface.gap_ratio=0.4"]],
}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """Every kernel's AOT module, built once into a fresh folder (numba's JIT cache stays the
    default one: the callees load from it)."""
    root = tmp_path_factory.mktemp("aot")
    old = os.environ.get("NUMBA_CACHE_DIR")
    os.environ["NUMBA_CACHE_DIR"] = str(root)
    aot.cache_key.cache_clear()
    kernels._loaded.clear()
    try:
        report = precompile.compile_kernels()
        yield root, report
    finally:
        kernels._loaded.clear()
        if old is None:
            os.environ.pop("NUMBA_CACHE_DIR", None)
        else:
            os.environ["NUMBA_CACHE_DIR"] = old


def _equal(a, b):
    if isinstance(a, tuple):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return type(a) is type(b) and (a == b or (a != a and b != b))


def test_every_warm_up_call_runs_the_aot_module(built):
    _root, report = built
    for name, r in report.items():
        assert r["error"] is None, (name, r["error"])
        assert r["aot"] and r["jit_calls"] == 0, (name, r)


def test_c_helpers_compiled_once_without_debug_info(built):
    """numba's C helpers are compiled once per folder at ``aot._MIXIN_CFLAGS`` (-O1 -g0: ~1.7 s
    of gcc instead of ~3.0 s at the interpreter's -O3 -g): one set of objects, no DWARF."""
    root, _report = built
    assert len(list(aot.folder().glob("mixins-*"))) == 1
    manifests = list(aot.folder().glob("mixins-*/*/objects.json"))     # one per source
    assert {m.parent.name for m in manifests} >= {"modulemixin", "nrt"}
    objects = [m.parent / rel for m in manifests for rel in json.loads(m.read_text())]
    assert len(objects) == len(manifests) and all(o.is_file() for o in objects)
    for o in objects:
        assert b".debug_info" not in o.read_bytes(), o


def _meaningful(name, out):
    """The DEM kernels' buffers cut to their counts: their sample and impact buffers are
    ``np.empty`` (dem_disc._SAMPLE_ROWS, dem_body), the rows past ``n_s``/``n_i`` hold whatever
    the memory held."""
    if name not in ("disc", "body"):
        return out
    samples, n_s, colls, n_c, impacts, n_i, status, steps = out[:8]
    cut = (samples[:n_s], n_s, colls[:n_c], n_c, impacts[:n_i], n_i, status, steps)
    if name == "body":
        fsamples, diag = out[8:]
        cut += (fsamples[:n_s], diag)
    return cut


@pytest.mark.parametrize("name", list(SCENES))
def test_aot_kernels_are_bitwise_the_jit(built, name):
    """Same arguments, same outputs to the last bit (samples, collisions, impacts, counters;
    of the disc kernel's buffers the rows it reports as written)."""
    table = aot.load(name)
    assert table
    calls = precompile.kernel_arguments(name, SCENES[name])
    assert len(calls) == len(SCENES[name])
    for args in calls:
        fn = table[aot.type_key(args)]
        a = _meaningful(name, fn(*args))
        b = _meaningful(name, kernels.jit_kernel(name)(*args))
        assert _equal(a, b)
    meta = json.loads((aot.folder() / f"{name}.json").read_text())
    assert meta["key"] == aot.cache_key() and len(meta["exports"]) >= 1


def test_other_argument_types_go_to_the_jit(monkeypatch):
    """A call whose types match no export is not forced through it (numba's JIT runs it)."""
    a = np.zeros(4)
    keys = {aot.type_key((a, 1, 1.0)), aot.type_key((a[::2], 1, 1.0)),
            aot.type_key((a.astype(np.int32), 1, 1.0)), aot.type_key((a, 1.0, 1.0)),
            aot.type_key((a, True, 1.0)), aot.type_key((a.reshape(2, 2), 1, 1.0))}
    ro = a.copy()
    ro.flags.writeable = False
    keys.add(aot.type_key((ro, 1, 1.0)))
    assert len(keys) == 7
    assert aot.type_key((a, object(), 1.0)) is None
    assert aot.type_key((np.float64(1.0),)) != aot.type_key((np.float32(1.0),))
    # numba types a Python float and a numpy float64 alike (and int / int64, bool / bool_)
    assert aot.type_key((np.float64(1.0), np.int64(1), np.bool_(True))) == \
        aot.type_key((1.0, 1, True))
    assert aot.type_key((np.int32(1),)) != aot.type_key((1,))
    k = kernels._Kernel.__new__(kernels._Kernel)
    k.name, k.misses = "disc", []
    k.table = {aot.type_key((a, 1, 1.0)): lambda *args: "aot"}
    monkeypatch.setattr(kernels, "jit_kernel", lambda name: (lambda *args: "jit"))
    assert k(a, 1, 1.0) == "aot"
    assert k(a[::2], 1, 1.0) == "jit" and len(k.misses) == 1


def test_a_run_with_the_aot_module_imports_no_numba(built, tmp_path):
    """`bumpsim run` of a disc and a friction scene: numba is never imported (its import and
    target initialisation are the fixed cost issue 11 cuts); the files equal the JIT's."""
    root, _ = built
    code = ("import sys, bumpsim.cli as c\n"
            "for i, sets in enumerate(([], ['contact.friction=0.3', 'solver.t_max=0.5'])):\n"
            "    args = ['run', '-q', '-o', sys.argv[1] + f'/{i}.nc']\n"
            "    c.main(args + [a for s in sets for a in ('--set', s)])\n"
            "print('numba' in sys.modules, 'scipy' in sys.modules, 'jsonschema' in sys.modules)")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(root), PYTHONPATH=str(ROOT), CI="true")
    for out, aot_on in (("aot", "1"), ("jit", "0")):
        (tmp_path / out).mkdir()
        p = subprocess.run([sys.executable, "-c", code, str(tmp_path / out)], check=True,
                           capture_output=True, text=True, cwd=tmp_path,
                           env=dict(env, BUMPSIM_AOT=aot_on))
        if aot_on == "1":
            assert p.stdout.split() == ["False", "False", "False"], p.stdout
    import netCDF4

    for i in range(2):
        with netCDF4.Dataset(tmp_path / "aot" / f"{i}.nc") as a, \
                netCDF4.Dataset(tmp_path / "jit" / f"{i}.nc") as b:
            assert set(a.variables) == set(b.variables)
            for v in a.variables:
                assert np.asarray(a[v][:]).tobytes() == np.asarray(b[v][:]).tobytes(), v


def test_compile_command(built, tmp_path):
    """`bumpsim compile` with everything built: every kernel from its AOT module, quickly; a
    bad kernel name is an input error (exit 2)."""
    root, _ = built
    env = dict(os.environ, NUMBA_CACHE_DIR=str(root), PYTHONPATH=str(ROOT), CI="true")
    cmd = [sys.executable, "-m", "bumpsim.cli", "compile"]
    p = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert len(lines) == len(kernels.KERNELS)
    assert all("AOT module, 0 warm-up call(s) through the JIT" in line for line in lines)
    p = subprocess.run(cmd + ["--kernels", "disc,nope"], env=env, capture_output=True,
                       text=True, cwd=tmp_path)
    assert p.returncode == 2 and "nope" in p.stderr


#: runs whose Python side once imported numba although the AOT modules hold their kernels: the
#: event solver and the pitch map (stop codes from event_kernel), the paper's algorithm (its
#: module made the dispatchers at import), ``solver.end: trapped`` (common.growth_limit)
NO_NUMBA_SCENES = [["solver.method=event", "surface.kind=mixed"],
                   ["solver.method=event", "surface.slope=4", "surface.count=30"],
                   ["solver.method=paper"],
                   ["solver.end=trapped", "surface.kind=mixed", "surface.count=40"]]


def test_event_paper_and_trapped_runs_import_no_numba(built, tmp_path):
    """With the AOT modules, a process of event, pitch-map, paper and trapped runs never imports
    numba (~0.25 s of each workflow job that has such runs); without them (``BUMPSIM_AOT=0``)
    the same runs go through numba's JIT; both give the same file, byte for byte."""
    root, _ = built
    code = ("import sys, bumpsim.cli as c\n"
            f"for i, sets in enumerate({NO_NUMBA_SCENES!r}):\n"
            "    args = ['run', '-q', '-o', sys.argv[1] + f'/{i}.nc']\n"
            "    c.main(args + [a for s in sets for a in ('--set', s)])\n"
            "from bumpsim.solvers import pitch_map\n"
            "print(pitch_map.steady_state(0.04, 0.01, 0.1, 0.5, 2.0) is None,\n"
            "      pitch_map.steady_state(0.04, 0.01, 0.1, 0.5, 6.0) is None)\n"
            "print('numba' in sys.modules)")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(root), PYTHONPATH=str(ROOT), CI="true")
    outs = {}
    for out, aot_on in (("aot", "1"), ("jit", "0")):
        (tmp_path / out).mkdir()
        p = subprocess.run([sys.executable, "-c", code, str(tmp_path / out)], check=True,
                           capture_output=True, text=True, cwd=tmp_path,
                           env=dict(env, BUMPSIM_AOT=aot_on))
        outs[out] = p.stdout.splitlines()
        assert outs[out][-1] == ("False" if aot_on == "1" else "True"), p.stdout
    assert outs["aot"][:-1] == outs["jit"][:-1]
    import netCDF4

    for i in range(len(NO_NUMBA_SCENES)):
        with netCDF4.Dataset(tmp_path / "aot" / f"{i}.nc") as a, \
                netCDF4.Dataset(tmp_path / "jit" / f"{i}.nc") as b:
            assert set(a.variables) == set(b.variables)
            for v in a.variables:
                assert np.asarray(a[v][:]).tobytes() == np.asarray(b[v][:]).tobytes(), (i, v)


def test_numba_free_copies_equal_the_kernel_modules():
    """The stop codes and the growth limit the Python side keeps without numba are the kernel
    modules' own (values; the limit to the bit, on random inputs)."""
    from bumpsim.solvers import common, driver, event, event_kernel

    for name in ("STOP_NONE", "STOP_EVENT_CAP", "STOP_NON_FINITE", "STOP_CREST_EQUILIBRIUM",
                 "STOP_BELOW_BASE", "STOP_NEW_DISC"):
        assert getattr(event, name) == getattr(event_kernel, name), name
    assert driver.ENERGY_GROWTH_TOL == common.ENERGY_GROWTH_TOL
    rng = np.random.default_rng(7)
    for _ in range(2000):
        e_0, w_y = rng.uniform(0, 10), rng.uniform(0, 100)
        y0, y_floor = rng.normal(size=2)
        for args in ((e_0, w_y, y0, y_floor), (np.float64(e_0), w_y, np.float64(y0), y_floor)):
            a = driver.growth_limit(*args)
            b = common.growth_limit.py_func(*args)
            assert type(a) is type(b) and a == b
            assert a == common.growth_limit(*args)


def test_fast_type_key_equals_the_plain_one():
    """:func:`aot.type_key`'s shortcuts (exact scalar types, remembered array keys) give the
    keys of :func:`aot._arg_key`, argument by argument."""
    a = np.zeros((3, 4))
    ro = np.ones(5)
    ro.flags.writeable = False

    class F(float):
        pass

    class A(np.ndarray):
        pass

    values = [1.0, 0, -3, 2 ** 63, -(2 ** 63), True, False, np.bool_(True), np.float64(2.0),
              np.float32(1.0), np.int64(3), np.int32(3), np.int16(3), np.uint64(3), F(1.0),
              a, a.T, a[:, ::2], a[0], a.astype(np.int32), a.astype(">f8"), ro,
              np.zeros(0), np.zeros((2, 0)), np.empty(3, dtype=bool), a.view(A),
              "x", None, object(), [1.0]]
    for v in values:
        for _ in range(2):                    # the second time from the remembered keys
            assert aot.type_key((v,)) == (None if aot._arg_key(v) is None
                                          else (aot._arg_key(v),)), v
    keyed = [v for v in values if aot._arg_key(v) is not None]
    assert len(keyed) == len(values) - 5
    assert aot.type_key(keyed) == tuple(aot._arg_key(v) for v in keyed)
    assert aot.type_key((1.0, "x")) is None and aot.type_key(()) == ()


def test_bound_kernel_calls(monkeypatch):
    """``_Kernel.bind``: the export of the whole argument list's key; the JIT for a key with no
    export (recorded as a miss) or an argument without a key."""
    a = np.zeros(4)
    k = kernels._Kernel.__new__(kernels._Kernel)
    k.name, k.misses = "event", []
    k.table = {aot.type_key((a, 1, 1.0)): lambda *args: ("aot", args)}
    monkeypatch.setattr(kernels, "jit_kernel", lambda name: (lambda *args: ("jit", args)))
    f = k.bind(a)
    assert f(1, 1.0) == ("aot", (a, 1, 1.0))
    assert f(1.0, 1.0)[0] == "jit" and len(k.misses) == 1
    assert f(1, "x")[0] == "jit"
    assert k.bind(a[::2])(1, 1.0)[0] == "jit"
