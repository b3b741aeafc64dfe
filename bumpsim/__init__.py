"""bumpsim: a disc (or clump) travelling over a row of fixed discs.

DEM (Hertz/linear spring + PFC dashpot) and exact rigid-body models of
Wang et al., *Modelling particle kinetic behaviour considering asperity contact*,
Granular Matter 21(2), 2019.

Typical use::

    import bumpsim
    scene = bumpsim.load_scene({"contact": {"damping": 0.9}})
    ds = bumpsim.run(scene)          # xarray.Dataset, SPEC §8.2 names
    bumpsim.write_netcdf(ds, "out.nc")
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

__version__ = "0.1.0"


#: modules (paths relative to the package) without jitted code whose constants the kernels
#: compile in
_KERNEL_CONSTANT_MODULES = ("trajectory.py",)


def kernel_source_digest() -> str:
    """SHA-256 of every kernel source file (any module of the package, subpackages included,
    that uses ``numba.njit``, plus :data:`_KERNEL_CONSTANT_MODULES`): the key of numba's cache
    folder (below) and of the ahead-of-time compiled kernels (``bumpsim.solvers.aot``)."""
    here = Path(__file__).parent
    digest = hashlib.sha256()
    # every module of the package *and its subpackages* (bumpsim/solvers/...): a glob of the
    # top level alone would miss the kernels and silently reuse stale machine code
    for src in sorted(here.rglob("*.py")):
        text = src.read_bytes()
        rel = src.relative_to(here).as_posix()
        # kernel modules (they define jitted functions) and the constants they compile in;
        # editing plotting or workflow code does not force a recompile
        if b"numba.njit" in text or rel in _KERNEL_CONSTANT_MODULES:
            digest.update(rel.encode())
            digest.update(text)
    return digest.hexdigest()


def _set_numba_cache_dir() -> None:
    """Key numba's on-disk cache on a hash of every kernel source file.

    numba's ``cache=True`` does not notice when a jitted callee in *another* module changes
    (STACK.md); hashing every kernel source (any module that uses ``numba.njit``, plus
    :data:`_KERNEL_CONSTANT_MODULES`) into the cache directory name makes any kernel edit start
    a fresh cache. A user-set ``NUMBA_CACHE_DIR`` is respected (and then this guard is off).
    Must run before numba is imported.
    """
    if "NUMBA_CACHE_DIR" in os.environ:
        return
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "bumpsim" / "numba"
    os.environ["NUMBA_CACHE_DIR"] = str(base / kernel_source_digest()[:16])


_set_numba_cache_dir()

#: public name -> module that defines it, imported on first access (PEP 562): ``import
#: bumpsim`` (and the CLI) stays cheap, and xarray, pandas, numba load only where used
_EXPORTS = {
    "Scene": "scene", "load_scene": "scene", "SceneError": "errors",
    "run": "api", "simulate": "api",
    "to_dataset": "result", "write_netcdf": "result", "write_result": "result",
    "restitution": "contact", "damping_for_restitution": "contact",
}

__all__ = [*_EXPORTS, "__version__"]


def __getattr__(name):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'bumpsim' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted([*globals(), *_EXPORTS])
