"""The package's import structure: layers that follow the data flow, and no import cycles.

The layers (pyproject.toml, [tool.importlinter]), from the bottom: geometry,
the core (errors, parameters, simulation, metrics, reference), scenes, viz,
io, validation, report, cli. A module imports only from its own layer or
those below it, and no two modules import each other, directly or round a
loop, not even from inside a function.
"""

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "sphpy"
#: Names a module may import from the package root: the compiled core (no Python file) and the version.
FROM_ROOT = {"_core", "__version__"}


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imports(path: Path, modules) -> list[tuple[str, str, int]]:
    """(imported module, imported name or "", line) for every sphpy import in a file, at any depth."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(a.name, "", node.lineno) for a in node.names if a.name.split(".")[0] == "sphpy"]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(
                    package.split(".")[: len(package.split(".")) - node.level + 1] + ([base] if base else [])
                )
            if base.split(".")[0] != "sphpy":
                continue
            for a in node.names:
                sub = f"{base}.{a.name}"
                found.append((sub, "", node.lineno) if sub in modules else (base, a.name, node.lineno))
    return found


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {
        name: {m for m, _, _ in _imports(path, modules) if m in modules and m != "sphpy"}
        for name, path in modules.items()
    }


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module, or a module importing itself (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_module_takes_part_in_an_import_cycle():
    assert _cycles(_graph()) == []


def test_the_cycle_check_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"a"}}) == [["a"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_nothing_but_the_core_and_the_version_is_imported_from_the_package_root():
    """The root's __init__ imports every layer: a module importing from it would depend on all of them.
    (import-linter ignores imports of the root, since it sees `from sphpy import _core` as one.)"""
    modules = _modules()
    bad = [
        f"{name}:{line}: from sphpy import {what}"
        for name, path in modules.items()
        if name != "sphpy"
        for module, what, line in _imports(path, modules)
        if module == "sphpy" and what not in FROM_ROOT
    ]
    assert bad == []


def test_imports_follow_the_layers():
    """lint-imports (import-linter) keeps the contracts of pyproject.toml: the layers, and no cycles."""
    pytest.importorskip("importlinter", reason="import-linter is not installed (pip install '.[test]')")
    exe = Path(sys.executable).parent / "lint-imports"
    if not exe.exists():
        pytest.skip(f"import-linter is installed but {exe} is not there")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([str(exe), "--no-cache"], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]
    assert "0 broken" in done.stdout
