"""Ahead-of-time compiled kernels: the jitted kernels built into extension modules with
``numba.pycc``, so that a process that runs a kernel needs neither numba's import (~0.25 s) nor
its CPU-target initialisation (~0.3-0.5 s) (issue 11; docs/performance.md §6b).

- **What is compiled**: the kernels' own Python functions (``dispatcher.py_func``), with the
  flags their ``@njit`` options give (:func:`_jit_flags`: ``error_model="numpy"``, the
  same optimisation level), for the host CPU name *and features* numba's JIT uses, one
  export per argument signature the solvers pass (found by running the warm-up scenes of
  :mod:`.kernels`). The jitted callees are compiled through their own dispatchers (their
  options, ``inline="always"`` included) and linked in, as in a JIT compile. The machine code
  is the JIT's; ``tests/test_aot.py`` checks every kernel bitwise against the JIT on scenes
  of each code path.
- **Where**: ``$NUMBA_CACHE_DIR/bumpsim-aot/<key>/<kernel>.so`` (+ ``.json``: the signatures),
  ``key`` a hash of the kernel sources (the modules :func:`bumpsim.kernel_source_digest`
  hashes) and of this module (how they are built), the numba, llvmlite and Python versions, the platform and the CPU (``/proc/cpuinfo``
  model and flags). Any change of these selects another folder: a stale module is never
  loaded. Written to a temporary folder, then renamed (atomic; concurrent builds are safe).
- **When**: built only by ``bumpsim compile`` (never implicitly: a build takes seconds), in a
  process of its own that builds and does nothing else (:func:`prepare_build_process`).
  Without a built module, on another platform (no ``/proc/cpuinfo``), without a C compiler at
  build time, or with ``BUMPSIM_AOT=0``, the kernels run as before through numba's JIT (and
  its on-disk cache). A call whose argument types match none of the exported signatures
  (:func:`type_key`) also goes to the JIT, so results never depend on which path ran.

``numba.pycc`` is pending deprecation in numba 0.68 (numba plans a successor,
``numba.pixie``); when it goes, :func:`build` fails and the JIT path remains.
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
import platform
import sys
from pathlib import Path

import numpy as np

#: environment variable: ``0`` disables the AOT modules (JIT only)
ENV_SWITCH = "BUMPSIM_AOT"
_FOLDER = "bumpsim-aot"


# ----------------------------------------------------------------------------- type keys
def _arg_key(v):
    """A hashable description of one argument that determines numba's type of it (``typeof``):
    arrays by dtype, ndim, layout (C, F or A as numba maps it), writeability and alignment;
    scalars by the dtype numba gives them (a Python float and a ``np.float64`` are both
    float64, a Python int in the int64 range and a ``np.int64`` both int64, ``bool`` and
    ``np.bool_`` both boolean). None for anything else."""
    if isinstance(v, np.ndarray):
        fl = v.flags
        layout = "C" if fl.c_contiguous else ("F" if fl.f_contiguous else "A")
        return ("a", v.dtype.str, v.ndim, layout, bool(fl.writeable), bool(fl.aligned))
    if isinstance(v, (bool, np.bool_)):
        return ("s", "|b1")
    if isinstance(v, np.generic):
        return ("s", v.dtype.str)
    if isinstance(v, int):
        return ("s", "<i8") if -(2 ** 63) <= v < 2 ** 63 else None
    if isinstance(v, float):
        return ("s", "<f8")
    return None


#: :func:`_arg_key` of the scalar types whose key is their type alone (exact types: a subclass
#: goes through :func:`_arg_key`)
_SCALAR_KEYS = {t: _arg_key(t(0)) for t in (float, bool, np.bool_, np.float64, np.float32,
                                            np.int64, np.int32)}
_INT_KEY = _arg_key(0)
#: ``(dtype, ndim, flags.num)`` of an ``np.ndarray`` -> its :func:`_arg_key` (everything that key
#: is made of, so remembered per process; a dict lookup instead of ~1 µs of attribute reads)
_ARRAY_KEYS: dict = {}


def type_key(args) -> tuple | None:
    """:func:`_arg_key` of every argument, or None if one of them has no key.

    The same keys as ``tuple(_arg_key(v) for v in args)`` (tested), faster: the kernels'
    dispatch (:mod:`.kernels`) runs it per call, and the pitch map calls the event kernel
    thousands of times per steady state with 27 arguments (~30 µs per call before)."""
    key = []
    for v in args:
        t = type(v)
        k = _SCALAR_KEYS.get(t)
        if k is None:
            if t is int:
                k = _INT_KEY if -(2 ** 63) <= v < 2 ** 63 else None
            elif t is np.ndarray:
                a = (v.dtype, v.ndim, v.flags.num)
                k = _ARRAY_KEYS.get(a)
                if k is None:
                    k = _ARRAY_KEYS[a] = _arg_key(v)
            else:
                k = _arg_key(v)
            if k is None:
                return None
        key.append(k)
    return tuple(key)


# ----------------------------------------------------------------------------- cache key
def _cpu_id() -> str | None:
    """CPU model and flags from ``/proc/cpuinfo`` (None where there is none: no AOT)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return None
    model = flags = ""
    for line in text.splitlines():
        name, _, value = line.partition(":")
        name = name.strip()
        if name in ("model name", "cpu model") and not model:
            model = value.strip()
        elif name in ("flags", "Features") and not flags:
            flags = " ".join(sorted(value.split()))
        if model and flags:
            break
    return f"{model}|{flags}" if flags else None


@functools.cache
def cache_key() -> str | None:
    """Hash of everything the machine code depends on (module doc), or None (no AOT here)."""
    from importlib.metadata import PackageNotFoundError, version

    from .. import kernel_source_digest

    cpu = _cpu_id()
    if cpu is None:
        return None
    try:
        versions = f"numba {version('numba')} llvmlite {version('llvmlite')}"
    except PackageNotFoundError:
        return None
    own = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()
    parts = [kernel_source_digest(), own, versions, sys.version, platform.machine(),
             platform.system(), cpu]
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]


def folder() -> Path | None:
    """The folder of this machine's and these sources' AOT modules (None: no AOT here)."""
    key = cache_key()
    if key is None:
        return None
    root = os.environ.get("NUMBA_CACHE_DIR")
    if not root:
        root = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "bumpsim"
    return Path(root) / _FOLDER / key


def enabled() -> bool:
    return os.environ.get(ENV_SWITCH, "1") != "0"


# ----------------------------------------------------------------------------- loading
def load(name: str) -> dict | None:
    """``{type key: compiled function}`` of kernel ``name``'s AOT module, or None (none built
    for this key, disabled, or it does not load)."""
    if not enabled():
        return None
    where = folder()
    if where is None:
        return None
    meta_path = where / f"{name}.json"
    try:
        meta = json.loads(meta_path.read_text())
    except (OSError, ValueError):
        return None
    import importlib.util

    try:
        spec = importlib.util.spec_from_file_location(meta["module"], where / meta["file"])
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    except (ImportError, OSError, KeyError, AttributeError):
        return None
    table = {}
    for export in meta["exports"]:
        key = tuple(tuple(k) if isinstance(k, list) else k for k in export["key"])
        fn = getattr(module, export["symbol"])
        tail = tuple(export.get("defaults", ()))
        table[key] = (lambda *a, _f=fn, _t=tail: _f(*a, *_t)) if tail else fn
    return table


# ----------------------------------------------------------------------------- building
def prepare_build_process() -> None:
    """Configure numba in *this* process for AOT builds only: the process that runs
    :func:`build` (``python -m bumpsim.precompile``, started by
    :func:`bumpsim.precompile.compile_kernels`) and nothing else.

    pycc compiles a kernel's jitted callees through their JIT dispatchers and links their IR
    into the module; the JIT also gives each of them a CPython and a C entry point (wrapper
    code lowered, optimised and compiled to machine code: ~15 % of a build) and writes them to
    numba's cache. Neither is used by the module. Here the callees (everything lowered into a
    JIT library; the kernel itself is lowered into pycc's library and keeps the entry point
    the module exports) get no wrappers, and nothing is written to numba's cache (an entry
    without a CPython entry point would crash a later process that calls the function from
    Python). The callees' own code, and so the module's machine code, is unchanged (checked:
    the disassembly of the modules is the same but for the numbering of constant labels).
    numba 0.68's internals: if they differ this raises, and the build falls back to the JIT."""
    from numba.core import caching, codegen, lowering

    jit_library = codegen.JITCodeLibrary
    cpython_wrapper = lowering.Lower.create_cpython_wrapper
    cfunc_wrapper = lowering.Lower.create_cfunc_wrapper

    def create_cpython_wrapper(self, release_gil=False):
        if not isinstance(self.library, jit_library):
            return cpython_wrapper(self, release_gil)

    def create_cfunc_wrapper(self):
        if not isinstance(self.library, jit_library):
            return cfunc_wrapper(self)

    def save_overload(self, sig, data):
        return None

    lowering.Lower.create_cpython_wrapper = create_cpython_wrapper
    lowering.Lower.create_cfunc_wrapper = create_cfunc_wrapper
    caching.Cache.save_overload = save_overload


def _jit_flags(dispatcher):
    """The compiler flags numba's JIT uses for ``dispatcher`` (its ``@njit`` options)."""
    from numba.core import compiler

    flags = compiler.Flags()
    dispatcher.targetdescr.options.parse_as_flags(flags, dispatcher.targetoptions)
    return flags


#: the module name numba's C helpers (``numba/pycc/modulemixin.c`` with ``_helperlib.c``, the
#: typed-container and NRT sources) are compiled for, the same in every module (see
#: :func:`_shared_mixins`)
_MIXIN_NAME = "_bumpsim_aot"

#: gcc flags for numba's C helpers, after the interpreter's own (``-g -O3``; the last wins):
#: ~1.7 s of gcc instead of ~3.0 s, once per folder (docs/performance.md §6i.cold). The
#: kernels' machine code is LLVM's and does not change; what they call of the helpers is off
#: their loops (checked with objdump on the modules): the NRT allocation
#: (``NRT_MemInfo_alloc_aligned``: a sample buffer's growth, the contact buffers) and release
#: (``NRT_MemInfo_call_dtor``), the argument adapters of the entry points (per array argument
#: of a call), the GIL calls of an error path, and ``numba_frexp``/``numba_ldexp``
#: (``flight.hypot``: a finiteness test around libm's exact ``frexp``/``ldexp``). A call of the
#: event kernel costs ~0.2 µs more than at ``-O3``; at ``-O0`` (1.1 s of gcc) ~1.5 µs more.
_MIXIN_CFLAGS = ("-O1", "-g0")


def _shared_mixins(cc, where: Path) -> None:
    """Make ``cc`` link numba's C helper objects compiled once for the folder ``where`` instead
    of compiling them for every module (gcc, ~3 s of CPU per module: a quarter of a kernel's
    build; docs/performance.md §6d).

    The helpers depend on the module's name only through ``PYCC_MODULE_NAME``, which names
    two symbols of ``modulemixin.c`` (``pycc_init_<name>``, the function the module's
    ``PyInit_`` calls, and an unused pointer); every module here gets them as
    ``pycc_init__bumpsim_aot``, its init function pointed there (each module links its own
    copy, as it already does for the helpers' other global symbols, ``NRT_*``,
    ``numba_list_*``: extension modules are loaded ``RTLD_LOCAL``, so one module's symbols
    never bind another's). The objects live in ``where/mixins-<hash>/<source>/`` (``where`` is
    keyed on numba's and Python's versions, :func:`cache_key`; the hash covers the compiler
    command, flags, macros and sources), one folder per source file, compiled into a
    temporary folder and renamed (atomic); a lock file per source makes a second process that
    needs it at the same time (the other compile job of a workflow) wait for the first instead
    of compiling it again, and lets two processes compile different sources at once
    (:func:`build_mixins`)."""
    objects = _mixin_objects(cc, where)
    cc._init_function = f"pycc_init_{_MIXIN_NAME}"
    cc._compile_mixins = lambda _build_dir: objects()


def _mixin_objects(cc, where: Path):
    """A function ``(stems=None) -> [object path]`` that compiles (once per folder, see
    :func:`_shared_mixins`) and returns the objects of numba's C helper sources whose file stem
    is in ``stems`` (default: all)."""
    defines = [(k, _MIXIN_NAME if k == "PYCC_MODULE_NAME" else v)
               for k, v in cc._get_mixin_defines()]
    sources = [os.path.normpath(s) for s in cc._get_mixin_sources()]
    include_dirs = cc._toolchain.get_python_include_dirs()
    cflags = cc._get_extra_cflags() + list(_MIXIN_CFLAGS)
    compiler = cc._toolchain._compiler
    recipe = json.dumps([defines, sources, include_dirs, cflags,
                         getattr(compiler, "compiler_so", None)], default=str)
    base = where / f"mixins-{hashlib.sha256(recipe.encode()).hexdigest()[:12]}"

    def objects(stems=None):
        out = []
        for src in sources:
            stem = Path(src).stem
            if stems is not None and stem not in stems:
                continue
            final = base / stem
            manifest = final / "objects.json"
            if not manifest.is_file():
                base.mkdir(parents=True, exist_ok=True)
                with _folder_lock(where / f".{base.name}-{stem}.lock"):
                    if not manifest.is_file():
                        _compile_mixins(cc, base, final, [src], include_dirs, defines, cflags)
            out += [str(final / rel) for rel in json.loads(manifest.read_text())]
        return out

    return objects


def build_mixins(stems=None) -> None:
    """Compile numba's C helper sources ``stems`` (file stems, default all) for this machine's
    folder now, unless they are there; a module build compiles whatever is still missing
    (:func:`_shared_mixins`). The workflow's lighter compile job compiles
    ``modulemixin.c`` (half of the helpers' gcc time) before its kernels
    (:data:`bumpsim.precompile.MIXINS_FIRST`), so the other job, the longer one, compiles only
    the other half when it links its first module."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # NumbaPendingDeprecationWarning (module doc)
        from numba.pycc import CC

    where = folder()
    if where is None:
        raise RuntimeError("no AOT modules on this platform (no /proc/cpuinfo)")
    where.mkdir(parents=True, exist_ok=True)
    _mixin_objects(CC(_MIXIN_NAME), where)(stems)


def _compile_mixins(cc, where, final, sources, include_dirs, defines, cflags) -> None:
    import shutil
    import tempfile

    tmp = Path(tempfile.mkdtemp(prefix=".mixins-", dir=where))
    try:
        built = cc._toolchain.compile_objects(sources, str(tmp), include_dirs=include_dirs,
                                              macros=defines, extra_cflags=cflags)
        rel = [str(Path(o).resolve().relative_to(tmp.resolve())) for o in built]
        (tmp / "objects.json").write_text(json.dumps(rel))
        try:
            os.replace(tmp, final)
        except OSError:          # another process renamed its own first (no lock here)
            if not (final / "objects.json").is_file():
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


class _folder_lock:
    """An exclusive ``flock`` on ``path`` (a no-op where there is no ``fcntl``)."""

    def __init__(self, path: Path):
        self.path = path

    def __enter__(self):
        self.fh = open(self.path, "a")
        try:
            import fcntl

            fcntl.flock(self.fh, fcntl.LOCK_EX)
        except (ImportError, OSError):
            pass
        return self

    def __exit__(self, *exc):
        self.fh.close()        # releases the lock


def build(name: str, dispatcher, arg_lists, verbose=False) -> Path:
    """Build kernel ``name``'s AOT module from ``dispatcher`` with one export per distinct type
    key of ``arg_lists`` (argument tuples of real calls); returns the module's path."""
    import shutil
    import tempfile
    import warnings

    import numba
    import numba.core.codegen as codegen

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # NumbaPendingDeprecationWarning (module doc)
        import numba.pycc.compiler as pycc_compiler
        from numba.pycc import CC

    where = folder()
    if where is None:
        raise RuntimeError("no AOT modules on this platform (no /proc/cpuinfo)")
    code = dispatcher.py_func.__code__
    defaults = dispatcher.py_func.__defaults__ or ()
    exports, seen = [], set()
    for args in arg_lists:
        key = type_key(args)
        if key is None or key in seen:
            continue
        seen.add(key)
        # an export takes every parameter: the defaults of those a call leaves out are passed
        # by the loader (numba's JIT compiles them in as constants; same values)
        missing = code.co_argcount - len(args)
        if missing < 0 or missing > len(defaults):
            raise ValueError(f"kernel {name}: a call with {len(args)} arguments")
        tail = tuple(defaults[len(defaults) - missing:]) if missing else ()
        exports.append((key, tuple(numba.typeof(v) for v in args + tail), tail))
    if not exports:
        raise ValueError(f"kernel {name}: no argument signature to compile")
    module = f"_bumpsim_aot_{name}"
    where.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{name}-", dir=where))
    cc = CC(module)
    cc.output_dir = str(tmp)
    cc.target_cpu = "host"
    cc.verbose = verbose
    _shared_mixins(cc, where)
    symbols = []
    for i, (_key, sig, _tail) in enumerate(exports):
        symbols.append(f"k{i}")
        cc.export(symbols[-1], sig)(dispatcher.py_func)
    # the JIT's flags and CPU features, for the time of this build (restored below)
    flags_cls = pycc_compiler.Flags
    features = codegen.AOTCPUCodegen._customize_tm_features
    pycc_compiler.Flags = lambda: _jit_flags(dispatcher)
    codegen.AOTCPUCodegen._customize_tm_features = (
        lambda self: self._get_host_cpu_features())
    try:
        cc.compile()
    finally:
        pycc_compiler.Flags = flags_cls
        codegen.AOTCPUCodegen._customize_tm_features = features
    built = [p for p in tmp.iterdir() if p.name.startswith(module)]
    if len(built) != 1:
        shutil.rmtree(tmp, ignore_errors=True)
        raise RuntimeError(f"kernel {name}: pycc wrote {[p.name for p in tmp.iterdir()]}")
    so = where / f"{name}{''.join(built[0].suffixes)}"
    os.replace(built[0], so)
    meta = {"module": module, "file": so.name, "kernel": name,
            "exports": [{"symbol": s, "key": list(k), "defaults": list(tail),
                         "signature": str(sig)}
                        for s, (k, sig, tail) in zip(symbols, exports)],
            "numba": numba.__version__, "key": cache_key()}
    meta_tmp = tmp / f"{name}.json"
    meta_tmp.write_text(json.dumps(meta, indent=1))
    os.replace(meta_tmp, where / f"{name}.json")
    shutil.rmtree(tmp, ignore_errors=True)
    return so
