"""The package's layout by domain (docs/architecture.md): each sub-package imports only the
ones below it, no module imports another that imports it back at import time, and the
physics (element/, terramechanics/, support/) imports no Exudyn; the old flat module paths
are deprecated aliases of the new modules (the same objects)."""
from __future__ import annotations

import ast
import importlib
import os
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import exudyn_twt

PACKAGE = Path(exudyn_twt.__file__).resolve().parent

LAYERS = ("support", "terramechanics", "element", "adapter", "vehicles", "runs", "studies", "app")
"""The sub-packages from the bottom up: each may import those before it, never one after it."""

EXUDYN_FREE = ("support", "terramechanics", "element")


def _modules() -> dict[str, Path]:
    """Every module of the package by dotted name, the deprecated shims left out."""
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
        name = ".".join(parts)
        if name.count(".") == 1 and name.rsplit(".", 1)[1] in exudyn_twt._DEPRECATED_PATHS:
            continue
        found[name] = path
    return found


MODULES = _modules()


def _imports(path: Path, top_level_only: bool = False) -> set[str]:
    """The modules ``path`` imports (absolute names; ``from a import b`` counts as ``a.b`` if
    that is a module, else ``a``), inside functions too unless ``top_level_only``."""
    tree = ast.parse(path.read_text())
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    found = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path}: relative import (the package imports by absolute path)"
            for alias in node.names:
                full = f"{node.module}.{alias.name}"
                found.add(full if full in MODULES else node.module)
    return found


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 2 and parts[0] == "exudyn_twt" else None


def test_every_module_is_in_a_sub_package():
    loose = [m for m in MODULES if m.count(".") == 1 and m.split(".")[1] not in LAYERS + ("__main__",)]
    assert loose == [], f"modules outside the sub-packages (give each its domain's folder): {loose}"
    assert {m.split(".")[1] for m in MODULES if m.count(".") >= 1} - {"__main__"} == set(LAYERS)


def test_sub_packages_import_only_those_below():
    upward = []
    for module, path in MODULES.items():
        own = _layer(module)
        if own is None:
            continue
        for target in _imports(path):
            theirs = _layer(target)
            if theirs is not None and LAYERS.index(theirs) > LAYERS.index(own):
                upward.append(f"{module} imports {target}")
    assert upward == [], "imports against the layering " + " < ".join(LAYERS) + ":\n" + "\n".join(upward)


def test_no_module_imports_one_that_imports_it_back():
    graph = {m: {t for t in _imports(p, top_level_only=True) if t in MODULES} for m, p in MODULES.items()}
    cycles = []
    for start in graph:                  # a path from start's imports back to start
        seen, todo = set(), list(graph[start])
        while todo:
            m = todo.pop()
            if m == start:
                cycles.append(start)
                break
            if m not in seen:
                seen.add(m)
                todo.extend(graph[m])
    assert cycles == [], f"modules in an import circle (module level): {sorted(cycles)}"


@pytest.mark.parametrize("layer", EXUDYN_FREE)
def test_physics_imports_no_exudyn(layer):
    users = [f"{m} imports {t}" for m, p in MODULES.items() if _layer(m) == layer
             for t in _imports(p) if t == "exudyn" or t.startswith("exudyn.")]
    assert users == []


def _import_old_path(name: str):
    """Import the deprecated path ``name`` afresh (its cached entry set aside): the module it
    gives and the DeprecationWarnings raised; the cached entry is put back afterwards."""
    saved = sys.modules.pop(name, None)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            module = importlib.import_module(name)
        cached = sys.modules[name]
    finally:
        if saved is not None:
            sys.modules[name] = saved
    return module, cached, [w for w in caught if issubclass(w.category, DeprecationWarning)]


@pytest.mark.parametrize("old", sorted(exudyn_twt._DEPRECATED_PATHS))
def test_an_old_path_is_the_new_module_with_one_warning(old):
    new = exudyn_twt._DEPRECATED_PATHS[old]
    assert (PACKAGE / f"{old}.py").is_file()
    module, cached, warned = _import_old_path(f"exudyn_twt.{old}")
    assert module is importlib.import_module(new) and cached is module
    assert [str(w.message) for w in warned] == [f"exudyn_twt.{old} is deprecated: import {new}"]


def _python(*args: str) -> subprocess.CompletedProcess:
    """``python args`` on this copy of the package (its folder first on the path)."""
    path = os.pathsep.join([str(PACKAGE.parent), os.environ.get("PYTHONPATH", "")])
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, env={**os.environ, "PYTHONPATH": path})


def test_python_m_of_an_old_path_runs_the_new_module_with_a_warning():
    out = _python("-W", "default", "-m", "exudyn_twt.cli", "--help")
    assert out.returncode == 0 and "usage: twt" in out.stdout
    assert "DeprecationWarning: python -m exudyn_twt.cli is deprecated: python -m exudyn_twt.app.cli" in out.stderr


def test_the_warning_names_the_importing_line():
    out = _python("-W", "default", "-c", "import exudyn_twt.soils")
    assert out.returncode == 0
    assert "<string>:1: DeprecationWarning: exudyn_twt.soils is deprecated: import exudyn_twt.terramechanics.soils" \
        in out.stderr


def test_monkeypatching_through_an_old_path_reaches_the_new_module(monkeypatch):
    from exudyn_twt.element import segment
    old, _, _ = _import_old_path("exudyn_twt.segment")
    monkeypatch.setattr(old, "FAST_PATH", False)
    assert segment.FAST_PATH is False


def test_nothing_but_the_shims_names_an_old_path():
    """The package, the tests, examples and benchmarks import the new paths (a test run shows
    no DeprecationWarning: tests/test_quiet_suite.py)."""
    root = PACKAGE.parent
    old = {f"exudyn_twt.{m}" for m in exudyn_twt._DEPRECATED_PATHS}
    users = []
    for folder in ("exudyn_twt", "tests", "examples", "benchmarks"):
        for path in sorted((root / folder).rglob("*.py")):
            if path.parent == PACKAGE and path.stem in exudyn_twt._DEPRECATED_PATHS:
                continue
            for node in ast.walk(ast.parse(path.read_text())):
                names = []
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.module:
                    names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
                users += [f"{path.relative_to(root)}: {n}" for n in names if n in old]
    assert users == []
