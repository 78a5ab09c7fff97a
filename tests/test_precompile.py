"""The kernels' precompilation (exudyn_twt.element.precompile): the plan is current and complete, a
first run compiles on two processes and says so, a second run compiles nothing."""
from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from exudyn_twt.element import precompile

ROOT = Path(__file__).resolve().parents[1]


def test_plan_parses_and_names_real_kernels():
    kernels = precompile.plan(three_d=True)
    names = {name for _, name, _, _ in kernels}
    assert precompile.LAST_KERNEL in names and precompile.WORKER_KERNELS <= names
    for module, name, sig, _ in kernels:
        assert hasattr(importlib.import_module(module), name), (module, name)
        assert precompile._sig_repr(precompile.parse_signature(sig)) == sig
    # callees before callers: solve_kernel after everything it calls
    order = [name for _, name, _, _ in kernels]
    assert order.index("solve_kernel") > max(order.index(n) for n in ("_evaluate", "_condense", "_predict"))
    assert [name for _, name, _, entry in kernels if entry and name == "solve_kernel"]


@pytest.mark.parametrize("text", ["(int64, bogus)", "(1, 2)", "int64", "__import__('os')"])
def test_parse_signature_refuses_what_is_not_a_signature_repr(text):
    with pytest.raises((ValueError, NameError, TypeError)):
        precompile.parse_signature(text)


_COUNT_COMPILES = """
import sys, json
from numba.core import event
compiled = []
class L(event.Listener):
    def on_start(self, ev): pass
    def on_end(self, ev):
        f = ev.data['dispatcher'].py_func
        if f.__module__.startswith('exudyn_twt'):
            compiled.append(f.__name__)
event.register('numba:compile', L())
from exudyn_twt.app import cli
rc = cli.main(sys.argv[1:])
print(json.dumps(compiled))
sys.exit(rc)
"""


def _run(args, cache: Path, tmp: Path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    res = subprocess.run([sys.executable, "-c", _COUNT_COMPILES, *args], cwd=tmp, env=env,
                         capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stderr[-3000:]
    return res, json.loads(res.stdout.strip().splitlines()[-1])


def test_cold_run_compiles_on_two_processes_then_nothing(tmp_path):
    cache = tmp_path / "numba-cache"
    cache.mkdir()
    run = ["run", "--duration", "0.02", "--no-gif", "--no-paper-snapshots", "--settle-time", "0.5"]
    res, compiled = _run(run + ["--out", str(tmp_path / "cold")], cache, tmp_path)
    summary = json.loads((tmp_path / "cold" / "summary.json").read_text())
    plan_names = [name for _, name, _, _ in precompile.plan()]
    assert summary["kernels_compiled"] == len(plan_names)
    assert 0.0 < summary["compile_time"] <= summary["build_time"]
    assert "compiling the kernels" in (tmp_path / "cold" / "summary.txt").read_text()
    # the worker's kernels came from the cache it wrote: this process did not compile them
    assert "_condense" not in compiled and "solve_kernel" in compiled
    assert "second process compiles the predictor and the condensation" in res.stderr
    # a plan that missed a kernel of the run would show here as an extra compilation
    assert set(compiled) <= set(plan_names) - precompile.WORKER_KERNELS

    res, compiled = _run(run + ["--out", str(tmp_path / "warm")], cache, tmp_path)
    assert compiled == []
    summary = json.loads((tmp_path / "warm" / "summary.json").read_text())
    assert summary["compile_time"] == 0.0 and summary["kernels_compiled"] == 0
    assert "compiling the kernels" not in (tmp_path / "warm" / "summary.txt").read_text()
    assert "compiling the kernels" not in res.stderr

    # a 3D vehicle's first run compiles the plan's 3D kernels (with the status line), and only those
    run3 = ["run", "--vehicle", "m1a1_3d", "--duration", "0.02", "--no-gif", "--no-paper-snapshots",
            "--settle-time", "0.5"]
    res, compiled = _run(run3 + ["--out", str(tmp_path / "cold3d")], cache, tmp_path)
    names_3d = {name for _, name, _, _ in precompile.plan(three_d=True)[len(plan_names):]}
    assert names_3d and set(compiled) == names_3d
    assert json.loads((tmp_path / "cold3d" / "summary.json").read_text())["kernels_compiled"] == len(compiled)
    assert "compiling the kernels" in res.stderr
    res, compiled = _run(run3 + ["--out", str(tmp_path / "warm3d")], cache, tmp_path)
    assert compiled == [] and "compiling the kernels" not in res.stderr

    res, compiled = _run(["precompile"], cache, tmp_path)
    assert compiled == [] and "compiled already" in res.stdout
