"""The run object (exudyn_twt.runs.run.VehicleRun): build -> solve -> outputs."""
from __future__ import annotations

import json

import numpy as np
import pytest

from exudyn_twt.runs.run import SAMPLE_COLUMNS, VehicleRun, read_timeseries


def _lines(path) -> int:
    with open(path) as fh:
        return sum(1 for _ in fh)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """1.6 s on flat ground after 0.4 s of settling, 100 samples per second; the CSV's line
    count seen from a pre-step function at run times 0.5 s and 1.3 s (during the solve;
    the run chains a model_hook's pre-step function after its own)."""
    out = tmp_path_factory.mktemp("vehicle_run") / "run"
    seen = {}

    def hook(model):
        mbs = model.mbs

        def pre_step(mbs_, t):
            tr = t - model.settle_time
            for mark in (0.5, 1.3):
                if tr >= mark and mark not in seen:
                    seen[mark] = _lines(out / "timeseries.csv")
            return True

        mbs.SetPreStepUserFunction(pre_step)

    r = VehicleRun("m1a1", "flat", duration=1.6, out=out, settle_time=0.4, sample_interval=0.01, progress=False,
                   gif=False, figures=False, model_hook=hook)
    assert not out.exists()                       # the constructor only checks the inputs
    r.build()
    assert not out.exists()                       # so does the build
    status = r.solve()
    r.write_summary()
    return r, out, seen, status


def test_summary_from_memory_equals_the_csv(short_run):
    r, out, _, status = short_run
    assert status == "ok", r.error
    d = read_timeseries(out / "timeseries.csv")
    mem = r.samples()
    assert list(mem) == list(SAMPLE_COLUMNS[:len(mem)]) == list(d)
    assert d["t"].size == len(r.rows) == r.summary["samples"] >= 160
    for c in d:
        assert np.array_equal(mem[c], d[c]), c       # the values as written, not the unrounded ones
    s = r.summary
    assert s["max_speed"] == float(np.max(d["speed"]))
    assert s["simulated_time"] == float(d["t"][-1])
    assert s["wheel4_peak_force"] == float(np.max(d["Fz_station4"]))
    assert s["tension_min"] == float(np.min(d["tension_min"]))
    on_disk = json.loads((out / "summary.json").read_text())
    assert on_disk["max_speed"] == s["max_speed"] and on_disk["samples"] == s["samples"]
    # the model build (a first run compiles the kernels there) is part of the wall time
    assert 0.0 < s["build_time"] < s["wall_time"]
    with np.load(out / "wheels.npz") as w:
        assert w["t"].size == d["t"].size
        assert np.array_equal(w["q"], np.asarray(r.wheels["q"]))


def test_rows_are_flushed_during_the_run(short_run):
    r, out, seen, _ = short_run
    total = len(r.rows)
    # at 0.5 s the buffered rows are not yet due (every 1 s of simulated time); by 1.3 s the
    # first second's ~100 rows are on disk, long before the end (160 rows)
    assert seen[0.5] == 1                          # the header only
    assert 1 + 100 <= seen[1.3] < 1 + total
    assert _lines(out / "timeseries.csv") == 1 + total
    with pytest.raises(RuntimeError, match="already solved"):
        r.solve()


def test_outputs_need_a_solve_first(tmp_path):
    r = VehicleRun("m1a1", "flat", duration=0.1, out=tmp_path / "never", progress=False)
    with pytest.raises(RuntimeError, match="solve"):
        r.write_summary()
    with pytest.raises(RuntimeError, match="solve"):
        r.write_figures()
    assert not (tmp_path / "never").exists()


def test_a_failed_run_still_writes_the_buffered_rows(tmp_path):
    # the solve fails at t = 0.35 s, before the first 1 s flush: every row computed so far
    # must reach the CSV (the final flush), the summary counting the same rows
    out = tmp_path / "failed"

    def hook(model):
        def pre_step(mbs_, t):
            if t - model.settle_time >= 0.35:
                raise RuntimeError("made-up failure")
            return True

        model.mbs.SetPreStepUserFunction(pre_step)

    r = VehicleRun("m1a1", "flat", duration=1.0, out=out, settle_time=0.2, sample_interval=0.01, progress=False,
                   gif=False, figures=False, model_hook=hook)
    assert r.solve() == "failed"
    d = read_timeseries(out / "timeseries.csv")
    assert 30 <= d["t"].size == len(r.rows) == r.summary["samples"]
    assert np.array_equal(d["speed"], r.samples()["speed"])
    assert r.summary["status"] == "failed" and r.summary["error"]
