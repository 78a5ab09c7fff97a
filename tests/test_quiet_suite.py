"""The suite's output is the test runner's only (issue 15, item 11): no test prints."""
from __future__ import annotations

import ast
from pathlib import Path

TESTS = Path(__file__).resolve().parent


def _printing_calls(path: Path) -> list[str]:
    """``print(...)`` calls and ``capsys/capfd.disabled()`` blocks in a test module's code
    (code given to a subprocess as a string does not count)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if not isinstance(node, ast.Call):
            continue
        f = node.func
        if isinstance(f, ast.Name) and f.id == "print":
            found.append(f"{path.name}:{node.lineno}: print()")
        elif isinstance(f, ast.Attribute) and f.attr == "disabled":
            found.append(f"{path.name}:{node.lineno}: .disabled()")
    return found


def test_no_test_module_prints_past_the_capture():
    found = [hit for p in sorted(TESTS.glob("*.py")) for hit in _printing_calls(p)]
    assert not found, found
