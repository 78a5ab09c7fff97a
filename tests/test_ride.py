"""Flat ground behaves like flat ground (issue 17, docs/vehicle-run.md "The 19 Hz mode"): the
M1A1 on the flat course, driven by the vehicle file's torque across the speed where the
pitch-passage frequency v / pitch meets the roadwheel hop (19-20 Hz at 3.6-3.8 m/s), keeps
its 4th roadwheel on the track."""
from __future__ import annotations

import json

import numpy as np
import pytest

from exudyn_twt.runs.run import run


@pytest.fixture(scope="module")
def flat_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("flat")
    run(course="flat", duration=11.5, out=out, gif=False, figures=False, progress=False, paper_snapshots=False)
    d = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    return d, json.loads((out / "summary.json").read_text())


def test_the_fourth_wheel_stays_loaded_across_the_hop_resonance(flat_run):
    d, js = flat_run
    assert js["status"] == "ok"
    t, F, v = d["t_s"], d["Fz_station4_N"], d["speed_m_s"]
    static = np.median(F[(t > 0.5) & (t < 2.0)])
    crossing = (t > 9.0) & (v > 3.4)
    assert crossing.any() and v[crossing].max() > 3.9      # through v / pitch = 18-21 Hz
    ratio = F[t > 1.0] / static
    # issue 17's band is 0.2 .. 2.0 x static. Measured with the soil's vertical damping
    # (R = 3e4 Pa s/m): 0.52 .. 1.61 here, 0.77 .. 1.21 above 7 m/s (30 s run); without it
    # 0.00 .. 2.72, the wheel off the track in 13 % of the samples at 10-11 s
    assert ratio.min() > 0.4 and ratio.max() < 1.8
    assert np.all(F[t > 1.0] > 0.0)
