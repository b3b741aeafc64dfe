"""Compile cost of the kernels (docs/performance.md §6g.kcompile): numba's type inference of
each kernel settles in its first round (no loop variable started from a literal, so no round
re-resolves the kernel's calls with widened types and no jitted callee is compiled for a
``Literal`` argument), and the event kernel's bisections equal ``np.searchsorted``."""
from __future__ import annotations

import numpy as np
import pytest

from bumpsim import precompile
from bumpsim.solvers import kernels


def _infer(name):
    """Type-infer kernel ``name`` (numba's untyped passes and type inference, nothing lowered)
    for the argument types of its first warm-up call; the jitted callees compile or load on
    the way, as in a real compile. Returns the rounds of the kernel's own constraint
    propagation (the last one confirms) and its calls of jitted functions with a ``Literal``
    argument type."""
    import numba
    from numba.core import compiler, ir, registry, typeinfer, types
    from numba.core.compiler_lock import global_compiler_lock
    from numba.core.typed_passes import NopythonTypeInference

    class UpToTyping(compiler.CompilerBase):
        def define_pipelines(self):
            pm = compiler.DefaultPassBuilder.define_untyped_pipeline(self.state)
            pm.add_pass(NopythonTypeInference, "nopython frontend")
            pm.finalize()
            return [pm]

    dispatcher = kernels.jit_kernel(name)
    args = precompile.kernel_arguments(name)[0]
    code = dispatcher.py_func.__code__
    defaults = dispatcher.py_func.__defaults__ or ()
    missing = code.co_argcount - len(args)
    args = tuple(args) + tuple(defaults[len(defaults) - missing:] if missing else ())
    argtypes = tuple(numba.typeof(v) for v in args)
    target = registry.cpu_target
    flags = compiler.Flags()
    dispatcher.targetdescr.options.parse_as_flags(flags, dispatcher.targetoptions)
    rounds = []
    original = typeinfer.ConstraintNetwork.propagate

    def propagate(self, ti):
        if ti.func_id.func is dispatcher.py_func:
            rounds.append(1)
        return original(self, ti)

    typeinfer.ConstraintNetwork.propagate = propagate
    try:
        with global_compiler_lock:
            pipeline = UpToTyping(target.typing_context, target.target_context, None, argtypes,
                                  None, flags, {})
            try:
                pipeline.compile_extra(dispatcher.py_func)
            except Exception:
                if pipeline.state.calltypes is None:
                    raise
    finally:
        typeinfer.ConstraintNetwork.propagate = original
    res = pipeline.state
    literal_calls = [f"{inst.func.name}{sig.args}" for inst, sig in res.calltypes.items()
                     if isinstance(inst, ir.Expr) and inst.op == "call"
                     and isinstance(res.typemap[inst.func.name], types.Dispatcher)
                     and any(isinstance(a, types.Literal) for a in sig.args)]
    return len(rounds), literal_calls


@pytest.mark.parametrize("name", ["disc", "body", "event", "paper"])
def test_kernel_types_settle_in_one_round(name):
    rounds, literal_calls = _infer(name)
    assert rounds == 2, f"kernel {name}: type inference took {rounds} rounds"
    assert not literal_calls, literal_calls[:5]


def test_bisections_equal_searchsorted():
    from bumpsim.solvers.event_kernel import _search_left, _search_right

    rng = np.random.default_rng(3)
    arrays = [np.array([]), np.array([1.0]), np.array([0.0, 1.0, 1.0, 1.0, 2.0]),
              np.sort(rng.normal(size=37)), np.array([-np.inf, -1.0, 0.0, 0.0, np.inf]),
              np.array([0.0, 1.0, np.nan, np.nan])]
    for a in arrays:
        keys = list(a) + [-np.inf, np.inf, np.nan, -0.0, 0.5, 1.0, -3.0, 3.0]
        keys += list(rng.normal(size=20))
        for v in keys:
            assert _search_left(a, float(v)) == np.searchsorted(a, v, side="left"), (a, v)
            assert _search_right(a, float(v)) == np.searchsorted(a, v, side="right"), (a, v)
