"""The main job's lean paths (issue 8, item 1): what they read equals what they replace."""
from __future__ import annotations

import csv

import numpy as np
import pytest

from exudyn_twt.runs.run import _StateReader, run
from exudyn_twt.vehicles.vehicle import load_vehicle


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("short_run")
    seen = {}

    def hook(model):
        seen["model"] = model

    s = run("m1a1", "flat", duration=0.3, out=out, settle_time=0.1, sample_interval=0.01, progress=False,
            gif=False, figures=False, model_hook=hook)
    with open(out / "timeseries.csv") as f:
        rows = list(csv.reader(f))
    data = {c: np.array([float(r[i]) for r in rows[1:]]) for i, c in enumerate(rows[0])}
    return s, seen["model"], data


def test_state_reader_equals_the_models_node_states(short_run):
    s, model, _ = short_run
    assert s["status"] == "ok"
    rd = _StateReader(model)
    rd.read()
    qh, vh = rd.hull()
    ref_q, ref_v = model.hull_state()
    assert np.array_equal(qh, ref_q) and np.array_equal(vh, ref_v)
    wq, wv = rd.wheels()
    assert np.array_equal(wq, model.wheel_states())
    assert np.array_equal(wv, np.array([model.node_state(n)[1] for n in model.nodes["wheels"]]))
    assert rd.idler_x() == model.node_state(model.nodes["idler"])[0][0]
    assert np.array_equal(rd.hull_velocity(), ref_v)


def test_one_jacobian_per_step_and_the_drive_torque_of_the_profile(short_run):
    s, model, d = short_run
    it = model.mbs.sys["dynamicSolver"].it
    steps = s["steps"]
    # modified Newton with a Jacobian per step (vehicle_model.simulation_settings)
    assert it.newtonJacobiCount <= steps + 5 < 2 * steps
    # the torque cached within a step is the profile's torque at the sample's time
    drive = load_vehicle("m1a1").drive
    t = d["t_s"][d["t_s"] > 0]
    assert np.allclose(d["sprocket_torque_N_m"][d["t_s"] > 0], [drive.torque_at(x) for x in t], rtol=1e-8, atol=1e-6)


def test_the_m1a1_loop_solves_its_spans_in_one_compiled_call(short_run):
    s, model, _ = short_run
    loop = model.info["loop_handle"].segment
    assert loop._group is not None and loop._group.members == [1, 2, 3, 4, 5]
    sol = model.info["loop_handle"].last_solution
    assert sol._group_raw is not None                      # the run's last step went that way
    assert all(st.solves > 0 for st in loop.stats)
