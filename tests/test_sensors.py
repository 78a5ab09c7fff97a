"""The element in Exudyn's tool chain (exudyn_twt.adapter.sensors): sensors, sensor files, PlotSensor, replay.

The rig is the two-wheel rig of examples/add_segment_to_model.py with a multi-pitch track
(pins, adaptive mesh); the loop is the M1A1 model's track loop (ground segment + five
spans, one Exudyn item). Sensor values are compared with the element's own records of
its committed solutions at the same times: they are the same floats (the sensors read the
committed solution), so the comparisons are exact up to the 16 digits written to files.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

_ROOT = Path(__file__).resolve().parents[1]
if str(_ROOT) not in sys.path:
    sys.path.insert(0, str(_ROOT))

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import exudyn as exu  # noqa: E402
import exudyn.plot as exu_plot  # noqa: E402
from exudyn.utilities import LoadSolutionFile, SetSolutionState  # noqa: E402

from conftest import load_example  # noqa: E402
from exudyn_twt.adapter.exudyn import AddTrackReplay, AddTrackSensors, validate_graphics_data  # noqa: E402
from exudyn_twt.adapter.sensors import OUTPUTS, decode_track_shape  # noqa: E402

STEP = 1e-3
END = 0.04
SENSOR_PERIOD = 2e-3      # every second step: sensors at output times, not at every step


rig = load_example("add_segment_to_model")


@pytest.fixture(scope="module")
def rig_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("rig")
    SC, mbs, h, info = rig.build_model(pitch=0.19)
    outputs = list(OUTPUTS)
    sensors = AddTrackSensors(mbs, h, outputs, storeInternal=True, fileName=str(out / "rig.txt"))
    mbs.Assemble()
    before = {o: mbs.GetSensorValues(s) for o, s in sensors.items()}      # no commit yet: NaN
    ss = rig.simulation_settings(END, STEP, out / "solution.txt")
    ss.solution.sensors.writePeriod = SENSOR_PERIOD
    ss.solution.file.writePeriod = SENSOR_PERIOD
    ss.solution.precision = 16
    mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    return {"SC": SC, "mbs": mbs, "h": h, "sensors": sensors, "out": out, "before": before,
            "hist": h.history()}


def _row_index(hist, t: float) -> int:
    i = int(np.argmin(np.abs(hist.time - t)))
    assert hist.time[i] == pytest.approx(t, abs=1e-12), f"no committed state recorded at t = {t}"
    return i


def test_sensor_values_equal_the_elements_committed_outputs(rig_run):
    mbs, h, S, hist = rig_run["mbs"], rig_run["h"], rig_run["sensors"], rig_run["hist"]
    n_rows = int(round(END / SENSOR_PERIOD)) + 1
    times = mbs.GetSensorStoredData(S["tension_max"])[:, 0]
    assert times.size == n_rows and np.allclose(times, np.arange(n_rows) * SENSOR_PERIOD, atol=1e-12)
    data = {o: mbs.GetSensorStoredData(s) for o, s in S.items()}
    for r, t in enumerate(times):
        i = _row_index(hist, t)
        tension = hist.tension[i][np.isfinite(hist.tension[i])]
        sink = hist.ground_sinkage[i][np.isfinite(hist.ground_sinkage[i])]
        press = hist.ground_pressure[i][np.isfinite(hist.ground_pressure[i])]
        expect = {
            "tension_min": [tension.min()], "tension_max": [tension.max()],
            "ground_force": hist.ground_force[i], "max_sinkage": [sink.max() if sink.size else 0.0],
            "max_pressure": [press.max() if press.size else 0.0],
            "wheel_loads": hist.forces[i][:, 1], "wheel_forces": hist.forces[i].ravel(),
        }
        for o, val in expect.items():
            np.testing.assert_allclose(data[o][r, 1:], val, rtol=1e-15, atol=0.0, err_msg=f"{o} at t = {t}")
        shape = decode_track_shape(data["track_shape"][r, 1:], t)
        nodes = hist.nodes[i][np.all(np.isfinite(hist.nodes[i]), axis=1)]
        np.testing.assert_array_equal(shape.nodes[0], nodes)
        np.testing.assert_array_equal(shape.ground[0]["pressure"], press)
    # the run was not trivial: contact, tension, load
    assert data["max_pressure"][-1, 1] > 1e4 and data["tension_max"][-1, 1] > 0.0
    assert np.all(data["wheel_loads"][-1, 1:] > 5e3)
    # every stored value came from a commit at its time; the NaN calls per sensor are the test's
    # GetSensorValues before the run and Exudyn's sizing call before the first step (not stored)
    for o, s in S.items():
        fn = mbs.sys["exudyn_twt.trackSensors"][int(s)]["function"]
        assert fn.evaluations == n_rows and fn.nan_calls == 2, o
    # before the run: no commit at the sensor's time -> NaN, never a trial solve
    assert all(np.all(np.isnan(v)) for v in rig_run["before"].values())
    # after the run: the last commit
    np.testing.assert_array_equal(mbs.GetSensorValues(S["wheel_loads"]), h.last_solution.forces[:, 1])


def test_sensor_files_are_read_by_plotsensor(rig_run):
    mbs, S, out = rig_run["mbs"], rig_run["sensors"], rig_run["out"]
    for o, s in S.items():
        path = out / f"rig_{o}.txt"
        assert path.is_file(), path
        header = [ln for ln in path.read_text().splitlines() if ln.startswith("#")]
        assert any("UserFunction" in ln for ln in header)
        file_data = np.loadtxt(path, comments="#", delimiter=",", ndmin=2)
        np.testing.assert_allclose(file_data, mbs.GetSensorStoredData(s), rtol=2e-15, atol=1e-300,
                                   equal_nan=True, err_msg=o)
    # PlotSensor from the file and from storeInternal data: the plotted curves are the data
    png = out / "pressure.png"
    plt_, fig, ax, _ = exu_plot.PlotSensor(mbs, [str(out / "rig_max_pressure.txt"), S["max_pressure"]],
                                           components=[0, 0], labels=["file", "stored"], fileName=str(png),
                                           closeAll=True)
    assert png.is_file() and png.stat().st_size > 1000
    stored = mbs.GetSensorStoredData(S["max_pressure"])
    for line in ax.get_lines()[-2:]:
        np.testing.assert_allclose(line.get_xdata(), stored[:, 0], rtol=1e-15)
        np.testing.assert_allclose(line.get_ydata(), stored[:, 1], rtol=2e-15)
    png2 = out / "wheels.png"
    exu_plot.PlotSensor(mbs, [S["wheel_loads"]] * 2, components=[0, 1], fileName=str(png2), newFigure=True)
    assert png2.is_file()
    plt_.close("all")


@pytest.mark.parametrize("from_file", [True, False], ids=["sensor file", "storeInternal"])
def test_replay_draws_the_stored_track_of_the_solution_row(rig_run, from_file):
    mbs, h, S, out, hist = rig_run["mbs"], rig_run["h"], rig_run["sensors"], rig_run["out"], rig_run["hist"]
    source = str(out / "rig_track_shape.txt") if from_file else S["track_shape"]
    replay = AddTrackReplay(mbs, h, source)
    obj = mbs.GetObject(h.object_number)
    assert obj["Vshow"] and obj["VgraphicsDataUserFunction"] != 0
    solution = LoadSolutionFile(str(out / "solution.txt"), verbose=False)
    assert solution["nRows"] == int(round(END / SENSOR_PERIOD)) + 1
    for row in (0, 7, solution["nRows"] - 1):
        SetSolutionState(mbs, solution, row, exu.ConfigurationType.Visualization, sendRedrawSignal=False)
        t = float(mbs.systemData.GetTime(exu.ConfigurationType.Visualization))
        gdata = replay.graphics_data(mbs, h.object_number)
        lines = [np.asarray(g["data"], float).reshape(-1, 3) for g in gdata if g["type"] == "Line"]
        i = _row_index(hist, t)
        nodes = hist.nodes[i][np.all(np.isfinite(hist.nodes[i]), axis=1)]
        np.testing.assert_allclose(lines[0][:, :2], nodes, rtol=0.0, atol=1e-15)   # 16 digits in the file
        # pins at the nodes, and the pressure profile (triangles) where the track loads the soil
        circles = [g for g in gdata if g["type"] == "Circle"]
        assert len(circles) == nodes.shape[0]
        assert any(g["type"] == "TriangleList" for g in gdata)
        validate_graphics_data(None, gdata)
    # a time between two rows draws the earlier row (sample and hold), never a blend
    t_mid = 0.5 * (solution["data"][3, 0] + solution["data"][4, 0])
    np.testing.assert_array_equal(replay.shape_at(t_mid).nodes[0], replay.shape_at(solution["data"][3, 0]).nodes[0])


def test_loop_sensors_on_the_vehicle_model():
    from exudyn_twt.vehicles.vehicle_model import build_vehicle_model, simulation_settings

    committed = {}

    def post_step(mbs, t):          # runs after the track loop's commit (the adapter composes it)
        sol = model.info["loop_handle"].last_solution
        committed[round(t, 9)] = (min(float(p.tension.min()) for p in sol.pieces),
                                  max(float(p.tension.max()) for p in sol.pieces),
                                  sol.forces[:, 1].copy(), sol.pieces[0].forces[:, 1].copy(),
                                  sol.pieces[0].nodes.copy(), [p.nodes.copy() for p in sol.pieces])
        return True

    model = build_vehicle_model("m1a1", "flat", settle_time=0.05, post_step=post_step)
    loop = model.info["loop_handle"]
    SL = AddTrackSensors(model.mbs, loop, ["tension_min", "tension_max", "wheel_loads", "track_shape"])
    SP = AddTrackSensors(model.mbs, model.segment, ["wheel_loads", "max_pressure"])
    model.mbs.Assemble()
    ss = simulation_settings(0.02, 2e-3)
    ss.solution.sensors.writePeriod = 2e-3
    model.mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    d = {k: model.mbs.GetSensorStoredData(s) for k, s in SL.items()}
    wp = model.mbs.GetSensorStoredData(SP["wheel_loads"])
    assert d["wheel_loads"].shape == (11, 1 + loop.n_wheels) and wp.shape == (11, 1 + 7)
    for r, t in enumerate(d["tension_min"][:, 0]):
        tmin, tmax, loads, seg_loads, seg_nodes, piece_nodes = committed[round(t, 9)]
        assert d["tension_min"][r, 1] == tmin and d["tension_max"][r, 1] == tmax
        np.testing.assert_array_equal(d["wheel_loads"][r, 1:], loads)
        np.testing.assert_array_equal(wp[r, 1:], seg_loads)
        shape = decode_track_shape(d["track_shape"][r, 1:], t)
        assert len(shape.nodes) == 6
        for a, b in zip(shape.nodes, piece_nodes):
            np.testing.assert_array_equal(a, b)
    assert d["tension_min"][-1, 1] > 1e4          # the loop is pretensioned
    assert np.all(wp[-1, 1:] > 1e4)               # seven loaded roadwheels
    replay = AddTrackReplay(model.mbs, model.segment)   # the loop's track_shape sensor
    g = replay.graphics_at(float(d["track_shape"][-1, 0]))
    validate_graphics_data(None, g)
    assert sum(1 for x in g if x["type"] == "Line") >= 6
    # pins on the ground segment's nodes only (a span's end nodes are tangent points)
    assert sum(1 for x in g if x["type"] == "Circle") == len(committed[round(float(d["track_shape"][-1, 0]), 9)][4])


def test_bad_inputs_raise_before_anything_is_added(tmp_path):
    SC, mbs, h, info = rig.build_model(pitch=None)
    n0 = mbs.systemData.NumberOfSensors()
    with pytest.raises(ValueError, match=r"unknown output name\(s\) \['bogus', 'pressure'\]"):
        AddTrackSensors(mbs, h, ["tension_max", "bogus", "pressure"])
    with pytest.raises(ValueError, match="given twice"):
        AddTrackSensors(mbs, h, ["tension_max", "tension_max"])
    with pytest.raises(ValueError, match="empty"):
        AddTrackSensors(mbs, h, [])
    with pytest.raises(ValueError, match="keep nothing"):
        AddTrackSensors(mbs, h, ["tension_max"], storeInternal=False)
    with pytest.raises(TypeError, match="handle"):
        AddTrackSensors(mbs, h.segment, ["tension_max"])
    with pytest.raises(ValueError, match="another MainSystem"):
        AddTrackSensors(exu.SystemContainer().AddSystem(), h, ["tension_max"])
    existing = tmp_path / "run_tension_max.txt"
    existing.write_text("earlier result\n")
    with pytest.raises(ValueError, match="exist already"):
        AddTrackSensors(mbs, h, ["tension_max"], fileName=str(tmp_path / "run.txt"))
    assert existing.read_text() == "earlier result\n"
    assert mbs.systemData.NumberOfSensors() == n0
    AddTrackSensors(mbs, h, ["tension_max"])
    with pytest.raises(ValueError, match=r"name\(s\) \['rigTrack_tension_max'\] exist already"):
        AddTrackSensors(mbs, h, ["tension_min", "tension_max"])
    assert mbs.systemData.NumberOfSensors() == n0 + 1
    assert set(AddTrackSensors(mbs, h, ["tension_max"], name="second")) == {"tension_max"}
    with pytest.raises(ValueError, match="no track_shape sensor"):
        AddTrackReplay(mbs, h)
    with pytest.raises(ValueError, match="not a track_shape record"):
        decode_track_shape(np.full(20, np.nan), 0.1)


def test_exudyn_evaluates_user_sensors_after_the_post_step_function():
    """What the sensors rely on (Exudyn 1.13.6): one sizing call before the first step (not
    stored), then at each output time after the post-step function of that accepted step."""
    from exudyn.itemInterface import LoadCoordinate, MarkerNodeCoordinate, MassPoint2D, NodePoint2D, \
        SensorUserFunction

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n = mbs.AddNode(NodePoint2D(referenceCoordinates=[0.0, 0.0]))
    mbs.AddObject(MassPoint2D(nodeNumber=n, mass=1.0))
    mbs.AddLoad(LoadCoordinate(markerNumber=mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n, coordinate=1)),
                               load=-1.0))
    log = []

    def post_step(mbs_, t):
        log.append(("post", round(t, 9)))
        return True

    def sensor(mbs_, t, sensorNumbers, factors, configuration):
        log.append(("sensor", round(t, 9)))
        return [float(len(log))]

    mbs.SetPostStepUserFunction(post_step)
    s = mbs.AddSensor(SensorUserFunction(sensorUserFunction=sensor, storeInternal=True))
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.timeIntegration.endTime = 0.01
    ss.timeIntegration.numberOfSteps = 10
    ss.timeIntegration.verboseMode = 0
    ss.solution.sensors.writePeriod = 0.004
    ss.solution.file.write = False
    mbs.SolveDynamic(ss)
    assert log[:3] == [("sensor", 0.0), ("post", 0.0), ("sensor", 0.0)]
    calls = [i for i, e in enumerate(log) if e[0] == "sensor"][1:]
    assert all(log[i - 1] == ("post", log[i][1]) for i in calls)
    stored = mbs.GetSensorStoredData(s)
    np.testing.assert_allclose(stored[:, 0], [0.0, 0.004, 0.008, 0.01], atol=1e-12)   # and the end time
    assert stored[0, 1] == 3.0          # the value of the call after the post-step, not the sizing call


def test_example_runs_headless_and_says_so(tmp_path, monkeypatch, capsys):
    import exudyn_twt as twt

    assert twt.exudyn.AddTrackSensors is AddTrackSensors       # lazy submodule access
    for var in ("DISPLAY", "WAYLAND_DISPLAY"):
        monkeypatch.delenv(var, raising=False)
    mod = load_example("exudyn_sensors_viewer")
    if sys.platform in ("win32", "darwin"):
        pytest.skip("a desktop platform always has a display: the example would open the viewer")
    out = tmp_path / "ex"
    assert mod.main(["--end-time", "0.02", "--out", str(out), "--view"]) == 0
    text = capsys.readouterr().out
    assert "SolutionViewer not opened (no display" in text
    assert "replay: 21 solution rows" in text
    for png in ("sensor_tension.png", "sensor_wheel_loads.png", "sensor_ground.png", "replay_frames.png"):
        assert (out / png).stat().st_size > 1000, png
    with pytest.raises(SystemExit):            # an earlier run's files are kept
        mod.main(["--end-time", "0.02", "--out", str(out)])
    capsys.readouterr()
    # a new session: the rebuilt model (no run) replays the stored files row by row
    assert mod.main(["--replay", "--out", str(out)]) == 0
    assert "replayed 21 solution rows" in capsys.readouterr().out


def test_sensors_skip_rejected_steps_of_an_adaptive_run():
    """Exudyn's adaptive steps with Newton failures (3 iterations allowed, 50 ms first step):
    the rejected trial steps leave no sensor row; every row is a committed state."""
    SC, mbs, h, info = rig.build_model(pitch=0.19)
    S = AddTrackSensors(mbs, h, ["tension_max", "wheel_forces", "track_shape"])
    mbs.Assemble()
    ss = rig.simulation_settings(0.1, 5e-2)
    ss.timeIntegration.adaptiveStep = True
    ss.timeIntegration.minimumStepSize = 1e-5
    ss.timeIntegration.newton.maxIterations = 3
    ss.timeIntegration.newton.relativeTolerance = 1e-10
    ss.solution.sensors.writePeriod = 1e-4      # smaller than any step: a row at every accepted step
    mbs.SolveDynamic(ss)
    assert h.stats.rejected_steps > 0
    hist = h.history()
    d = mbs.GetSensorStoredData(S["tension_max"])
    f = mbs.GetSensorStoredData(S["wheel_forces"])
    shapes = mbs.GetSensorStoredData(S["track_shape"])
    assert d.shape[0] == h.stats.commits == len(hist)
    np.testing.assert_array_equal(d[:, 0], hist.time)
    np.testing.assert_array_equal(d[:, 1], np.nanmax(hist.tension, axis=1))
    np.testing.assert_array_equal(f[:, 1:], hist.forces.reshape(len(hist), -1))
    for r in range(len(hist)):
        nodes = hist.nodes[r][np.all(np.isfinite(hist.nodes[r]), axis=1)]
        np.testing.assert_array_equal(decode_track_shape(shapes[r, 1:]).nodes[0], nodes)
