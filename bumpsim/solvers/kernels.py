"""The compiled kernels' entry points, loaded on first use (issue 11: the fixed cost of a
process and the cold compile cost; docs/performance.md §6b.1, §6d).

The Python callers (:mod:`.driver`, :mod:`.event`, :mod:`.pitch_map`, :mod:`.paper`) call the
kernels through this module; nothing here changes what a kernel computes. It keeps numba out
of the import graph until a kernel is needed, and prepares numba once per process
(:func:`prepare_numba`) before the first kernel is dispatched.

=========  ============================================  =====================================
name       kernel                                         run by
=========  ============================================  =====================================
``disc``   :func:`.dem_disc.run_disc`                     frictionless disc DEM
``body``   :func:`.dem_body.run_clump`                    rotating-body DEM (clumps, friction,
                                                          trough starts)
``event``  :func:`.event_kernel.event_kernel`             exact event solver and the pitch map
``paper``  :func:`.paper._paper_kernel`                   the paper's algorithm
=========  ============================================  =====================================

:mod:`bumpsim.precompile` (``bumpsim compile``) builds the ahead-of-time modules
(:mod:`.aot`) and warms numba's cache by running each kernel on small scenes through its real
driver (so the argument types are exactly those of a real run).
"""
from __future__ import annotations

import importlib
import sys

from . import aot

#: kernel name -> (module of bumpsim.solvers, function)
KERNELS = {
    "disc": ("dem_disc", "run_disc"),
    "body": ("dem_body", "run_clump"),
    "event": ("event_kernel", "event_kernel"),
    "paper": ("paper", "_paper_kernel"),
}

_loaded: dict = {}         #: name -> _Kernel
_jit: dict = {}            #: name -> numba dispatcher
_prepared = False
_probe = None              #: a list while compile_kernels collects the kernels' arguments


class _Probed(Exception):
    """Raised by a kernel call while its arguments are being collected (the run stops)."""


def prepare_numba() -> None:
    """Initialise numba's CPU target once, without importing ``scipy.linalg``.

    numba initialises its CPU target (imports its lowering registries) at the first compile or
    cache load of a process. One of them, ``numba.np.arraymath``, checks at import whether
    scipy's BLAS can be used (``_HAVE_BLAS = _check_blas()``, which imports
    ``scipy.linalg.cython_blas`` and with it all of ``scipy.linalg``: ~0.2 s per process,
    docs/performance.md §6b). No bumpsim kernel uses BLAS (no ``np.dot``/``np.linalg`` inside
    ``@njit``; ``pitch_map`` uses ``np.linalg`` in plain Python). Here the check runs while
    ``numba.np.linalg.ensure_blas`` is replaced by a test that scipy's ``cython_blas`` module
    *exists* (its file, found without importing scipy), so ``_HAVE_BLAS`` gets the same value
    (True when scipy is installed) and the original function is put back right after: a kernel
    compiled later in the process that does use BLAS imports scipy then, as numba always does
    when it types ``np.dot`` (it calls ``ensure_blas`` again, and links the functions with
    ``get_cython_function_address``, which imports the module). If scipy.linalg or numba's
    registries are already imported, or numba's internals differ from the expected ones, this
    does nothing special (the plain initialisation runs).
    """
    global _prepared
    if _prepared:
        return
    _prepared = True
    from numba.core.registry import cpu_target

    ctx = cpu_target.target_context
    if "numba.np.arraymath" in sys.modules or "scipy.linalg" in sys.modules:
        ctx.refresh()
        return
    import numba.np.linalg as nplinalg

    real = getattr(nplinalg, "ensure_blas", None)
    if real is None:
        ctx.refresh()
        return
    have_blas = _scipy_blas_exists()

    def ensure_blas():
        if not have_blas:
            raise ImportError("scipy 0.16+ is required for linear algebra")

    nplinalg.ensure_blas = ensure_blas
    try:
        ctx.refresh()
    finally:
        nplinalg.ensure_blas = real


def _scipy_blas_exists() -> bool:
    """Is ``scipy.linalg.cython_blas`` importable? (Its extension file exists; scipy is not
    imported.)"""
    import importlib.machinery
    import importlib.util
    from pathlib import Path

    try:
        spec = importlib.util.find_spec("scipy")
    except (ImportError, ValueError):
        return False
    if spec is None or not spec.submodule_search_locations:
        return False
    for root in spec.submodule_search_locations:
        folder = Path(root) / "linalg"
        for suffix in importlib.machinery.EXTENSION_SUFFIXES:
            if (folder / f"cython_blas{suffix}").is_file():
                return True
    return False


def jit_kernel(name: str):
    """The numba dispatcher of kernel ``name`` (:data:`KERNELS`), imported on first use."""
    fn = _jit.get(name)
    if fn is None:
        try:
            module, attr = KERNELS[name]
        except KeyError:
            raise ValueError(f"unknown kernel {name!r} (known: {', '.join(KERNELS)})") from None
        prepare_numba()
        fn = getattr(importlib.import_module(f"{__package__}.{module}"), attr)
        _jit[name] = fn
    return fn


class _Kernel:
    """Calls kernel ``name``: its ahead-of-time compiled export for the arguments' types
    (:mod:`.aot`) when one is built, else numba's JIT dispatcher."""

    def __init__(self, name: str):
        self.name = name
        self.table = aot.load(name) or {}
        self.misses = []           #: type keys that went to the JIT (for bumpsim compile)

    def __call__(self, *args):
        if _probe is not None:
            _probe.append((self.name, args))
            raise _Probed
        if self.table:
            fn = self.table.get(aot.type_key(args))
            if fn is not None:
                return fn(*args)
            self.misses.append(aot.type_key(args))
        return jit_kernel(self.name)(*args)

    def bind(self, *head):
        """``f(*tail)`` = ``self(*head, *tail)``, with the type key of ``head`` taken once (the
        pitch map's calls share their 12 profile arrays: only the scalars' key per call). The
        arrays of ``head`` must keep their dtype, shape and flags while ``f`` is used."""
        head_key = aot.type_key(head)

        def call(*tail):
            if _probe is None and self.table and head_key is not None:
                tail_key = aot.type_key(tail)
                if tail_key is not None:
                    fn = self.table.get(head_key + tail_key)
                    if fn is not None:
                        return fn(*head, *tail)
            return self(*head, *tail)

        return call


def reload(name: str) -> _Kernel:
    """Forget kernel ``name``'s callable (after an AOT build) and make it anew."""
    _loaded.pop(name, None)
    return kernel(name)


def kernel(name: str) -> _Kernel:
    """The callable of kernel ``name`` (:data:`KERNELS`): AOT module or JIT (see
    :class:`_Kernel`), made on first use."""
    fn = _loaded.get(name)
    if fn is None:
        if name not in KERNELS:
            raise ValueError(f"unknown kernel {name!r} (known: {', '.join(KERNELS)})")
        fn = _loaded[name] = _Kernel(name)
    return fn


def run_disc(*args):
    """:func:`.dem_disc.run_disc` (the frictionless disc DEM kernel)."""
    return kernel("disc")(*args)


def run_clump(*args):
    """:func:`.dem_body.run_clump` (the rotating-body DEM kernel)."""
    return kernel("body")(*args)


def event_kernel(*args):
    """:func:`.event_kernel.event_kernel` (the exact event loop)."""
    return kernel("event")(*args)


def paper_kernel(*args):
    """:func:`.paper._paper_kernel` (the paper's algorithm)."""
    return kernel("paper")(*args)


# ------------------------------------------------------------------------ argument probe
def probe(fn) -> list:
    """Run ``fn()`` with every kernel call stopped before it runs: ``[(kernel name, argument
    tuple)]`` of the first call (the run ends there). How :mod:`bumpsim.precompile` learns the
    argument types the drivers pass, without running or compiling anything."""
    global _probe
    _probe = []
    try:
        fn()
    except _Probed:
        pass
    finally:
        found, _probe = _probe, None
    return found
