"""The package layout keeps its promises (issue 10, docs/architecture.md): imports inside
``bumpsim/`` form no cycle (module-level and function-level imports alike), no module exceeds
700 lines, the kernels import nothing from the scene/IO layers, and numba's cache key covers
every jitted module, subpackages included."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "bumpsim"
MAX_LINES = 700


def module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def import_graph() -> dict[str, set[str]]:
    """``{module: {bumpsim modules it imports}}`` from the source (AST, every import statement,
    also those inside functions). ``from . import x`` counts as importing ``pkg.x`` when that
    is a module, else ``pkg``."""
    modules = {module_name(p): p for p in PKG.rglob("*.py")}
    graph = {}
    for name, path in modules.items():
        is_pkg = path.name == "__init__.py"
        base = name.split(".") if is_pkg else name.split(".")[:-1]
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    root = base[:len(base) - node.level + 1]
                    mod = ".".join(root + ([node.module] if node.module else []))
                else:
                    mod = node.module or ""
                targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in modules else mod
                           for a in node.names]
            else:
                continue
            for t in targets:
                while t and t not in modules:
                    t = t.rpartition(".")[0]
                if t and t != name and t != "bumpsim":
                    deps.add(t)
        graph[name] = deps
    return graph


def find_cycle(graph):
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state:
                c = visit(m)
                if c:
                    return c
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state:
            c = visit(n)
            if c:
                return c
    return None


def test_no_import_cycle():
    # the package __init__ re-exports the API; its edges point down only
    assert find_cycle(import_graph()) is None


@pytest.mark.parametrize("path", sorted(PKG.rglob("*.py")), ids=lambda p: module_name(p))
def test_module_size(path):
    assert len(path.read_text().splitlines()) <= MAX_LINES


def test_kernels_know_no_scene():
    """The solver modules import nothing from the scene, result, record, CLI or experiment
    layers (data flows down: scene -> solver -> Trajectory -> Dataset)."""
    upper = {"bumpsim.scene", "bumpsim.result", "bumpsim.record", "bumpsim.cli", "bumpsim.api",
             "bumpsim.plots", "bumpsim.experiments"}
    graph = import_graph()
    for name, deps in graph.items():
        if name.startswith("bumpsim.solvers"):
            bad = {d for d in deps if any(d == u or d.startswith(u + ".") for u in upper)}
            assert not bad, (name, bad)


def test_numba_cache_key_covers_subpackages(monkeypatch, tmp_path):
    """Editing a jitted module in a subpackage changes the cache directory."""
    import bumpsim

    def key():
        monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
        monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
        bumpsim._set_numba_cache_dir()
        import os
        return os.environ["NUMBA_CACHE_DIR"]

    before = key()
    src = PKG / "solvers" / "common.py"
    text = src.read_bytes()
    orig_read = Path.read_bytes

    def patched(self):
        data = orig_read(self)
        return data + b"\n# edited\n" if self == src else data

    monkeypatch.setattr(Path, "read_bytes", patched)
    assert key() != before
    monkeypatch.setattr(Path, "read_bytes", orig_read)
    assert key() == before and src.read_bytes() == text


if __name__ == "__main__":      # print the graph (docs/architecture.md)
    g = import_graph()
    for name in sorted(g):
        print(f"{name:34s} -> {', '.join(sorted(d.removeprefix('bumpsim.') for d in g[name]))}")
