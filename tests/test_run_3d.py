"""`twt run --vehicle m1a1_3d` (issue deliverable 4): the 3D M1A1 through the run of the 2D one.

- the 3D run writes the 2D run's files; timeseries.csv has the 2D columns (summed over the
  sides, under the 2D names), then per-side, roll, yaw, yaw-rate, lateral-position and
  turning-radius columns, each with its unit;
- straight on flat ground with the 2D model's soil law on each side (``--lumped-soil-width``)
  the summed columns are the 2D run's: to 1e-6 of each column's range, the bound of
  spec three-d.md Sec. 4 check 1 (tests/test_vehicle_3d.py measures the models apart at
  1e-10 .. 3e-9; the CSV's 9 digits add 5e-10); the two sides equal each other, roll, yaw
  and lateral position are round-off, the turning radius ``inf``;
- summary.json says ``model`` (``"3d"``, ``"2d"``) and gives ``roll_max``, ``yaw_rate_max``,
  ``lateral_drift``;
- bad options for the 3D run are one-line errors before any work; Ctrl-C keeps what was computed.
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from exudyn_twt.app import cli
from exudyn_twt.runs import run as run_module
from exudyn_twt.runs.run_3d import STRAIGHT_RADIUS, turning_radius

SHORT = ["--course", "flat", "--duration", "0.5", "--settle-time", "0.3", "--quiet"]


def _one_error_line(err: str) -> str:
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("twt: error: ") and "Traceback" not in err, err
    return lines[0]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The 3D run (lumped soil width, one time snapshot, the GIF) and the 2D run, same settings."""
    base = tmp_path_factory.mktemp("run3d")
    out3, out2 = base / "3d", base / "2d"
    assert cli.main(["run", "--vehicle", "m1a1_3d", "--lumped-soil-width", "--out", str(out3), *SHORT,
                     "--no-paper-snapshots", "--snapshots", "0.5"]) == 0
    assert cli.main(["run", "--out", str(out2), *SHORT, "--no-gif", "--no-paper-snapshots"]) == 0
    return {k: (out, run_module.read_timeseries(out / "timeseries.csv"), json.loads((out / "summary.json").read_text()))
            for k, out in (("3d", out3), ("2d", out2))}


def test_the_3d_run_writes_the_2d_files_and_its_own_columns(runs):
    out, d, s = runs["3d"]
    for name in ("timeseries.csv", "pressure.npz", "wheels.npz", *run_module.FIGURE_FILES, "track.gif",
                 "snapshot_t00.50.png", "summary.json", "summary.txt"):
        assert (out / name).stat().st_size > 0, name
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header == run_module.CSV_COLUMNS_3D
    assert header[:len(run_module.CSV_COLUMNS)] == run_module.CSV_COLUMNS          # the 2D columns first
    for name in ("Fz_station4_left_N", "Fz_station1_right_N", "tension_max_left_N", "sprocket_torque_right_N_m",
                 "max_pressure_left_Pa", "roll_rad", "yaw_rad", "yaw_rate_rad_s", "lateral_position_m",
                 "turning_radius_m"):
        assert name in header, name
    assert list(d) == run_module.SAMPLE_COLUMNS_3D and d["t"].size == s["samples"] == 126
    with np.load(out / "wheels.npz") as w:
        assert w["q_left"].shape == w["q_right"].shape == (126, 7, 3)
    with np.load(out / "pressure.npz") as p:
        assert p["pressure_left"].shape == p["pressure_right"].shape and p["t"].size == p["pressure_left"].shape[0]
    assert s["drawn_side"].startswith("both") and s["snapshots"][0]["name"] == "snapshot_t00.50"
    # the snapshot draws both sides (left above right); straight on flat ground their pressures agree
    snap = s["snapshots"][0]
    left, right = snap["peak_pressure_kpa_left"], snap["peak_pressure_kpa_right"]
    assert left > 10.0 and right == pytest.approx(left, rel=1e-9)
    assert snap["peak_pressure_kpa"] == max(left, right)


def test_straight_on_flat_the_summed_columns_are_the_2d_run(runs):
    _, d3, s3 = runs["3d"]
    _, d2, s2 = runs["2d"]
    assert np.array_equal(d3["t"], d2["t"])
    assert d2["speed"][-1] > 0.02                              # it drove
    worst = {}
    for c in run_module.SAMPLE_COLUMNS:
        scale = max(float(np.max(np.abs(d2[c]))), 1e-12)
        worst[c] = float(np.max(np.abs(d3[c] - d2[c]))) / scale
    assert max(worst.values()) < 1e-6, worst
    for key in ("max_speed", "distance", "wheel4_peak_force", "tension_min", "tension_max", "max_sinkage"):
        assert s3[key] == pytest.approx(s2[key], rel=1e-6), key
    assert s3["static_tension"] == s2["static_tension"]


def test_at_the_physical_track_width_the_3d_run_differs_by_bekkers_kc_over_b(runs, tmp_path):
    # each side's own width b: k_c / b instead of the lumped k_c / (2 b), a stiffer soil
    # (LETE sand: k_c = 102 kN/m^(n+1) against k_phi = 5301 kN/m^(n+2)), so less sinkage;
    # measured 0.80 % less peak sinkage, 0.85 % more peak pressure, 0.08 % on the 4th-wheel load
    from exudyn_twt.runs.run import VehicleRun
    r = VehicleRun("m1a1_3d", "flat", duration=0.5, settle_time=0.3, out=tmp_path / "physical", progress=False,
                   gif=False, figures=False, paper_snapshots=False)
    assert r.run()["status"] == "ok" and r.summary["lumped_soil_width"] is False
    d = r.samples()
    _, d2, _ = runs["2d"]
    sink = float(np.max(d["max_sinkage"]) / np.max(d2["max_sinkage"]) - 1.0)
    assert -0.03 < sink < -1e-3, sink
    assert np.max(np.abs(d["Fz_station4"] - d2["Fz_station4"])) < 0.03 * np.max(d2["Fz_station4"])


def test_straight_the_sides_are_equal_and_add_up(runs):
    _, d, _ = runs["3d"]
    for k in range(1, 8):
        left, right = d[f"Fz_station{k}_left"], d[f"Fz_station{k}_right"]
        assert np.max(np.abs(left - right)) <= 1e-8 * np.max(np.abs(left)), k
        assert np.max(np.abs(left + right - d[f"Fz_station{k}"])) <= 1e-8 * np.max(np.abs(left)), k
    assert np.max(np.abs(d["sprocket_torque_left"] + d["sprocket_torque_right"] - d["sprocket_torque"])) <= 1e-6
    assert np.array_equal(np.maximum(d["max_pressure_left"], d["max_pressure_right"]), d["max_pressure"])
    # the lumped pair's tension: each side carries half (its half EA and pretension)
    assert np.max(np.abs(d["tension_max_left"] + d["tension_max_right"] - d["tension_max"])) <= \
        1e-8 * np.max(d["tension_max"])


def test_straight_there_is_no_roll_yaw_or_drift(runs):
    _, d, s = runs["3d"]
    assert np.max(np.abs(d["roll"])) < 1e-12 and np.max(np.abs(d["yaw"])) < 1e-12
    assert np.max(np.abs(d["yaw_rate"])) < 1e-10 and np.max(np.abs(d["lateral_position"])) < 1e-12
    assert np.all(np.isinf(d["turning_radius"]))               # straight: written as inf, parsed back
    assert s["model"] == "3d" and runs["2d"][2]["model"] == "2d"
    assert s["roll_max"] == float(np.max(np.abs(d["roll"]))) < 1e-12
    assert s["yaw_rate_max"] == float(np.max(np.abs(d["yaw_rate"]))) < 1e-10
    assert s["lateral_drift"] == float(d["lateral_position"][-1] - d["lateral_position"][0])
    assert abs(s["lateral_drift"]) < 1e-12 and s["lumped_soil_width"] is True
    assert "hull motion (3D)" in (runs["3d"][0] / "summary.txt").read_text()


def test_turning_radius_is_signed_and_inf_when_straight():
    assert turning_radius(5.0, 0.5) == pytest.approx(10.0)
    assert turning_radius(5.0, -0.25) == pytest.approx(-20.0)        # turning right
    assert turning_radius(0.0, 0.3) == 0.0                          # a pivot turn
    assert turning_radius(5.0, 1e-15) == math.inf and turning_radius(0.0, 0.0) == math.inf
    assert turning_radius(5.0, 4.9 / STRAIGHT_RADIUS) == math.inf
    assert math.isfinite(turning_radius(5.0, 5.1 / STRAIGHT_RADIUS))


def test_the_drive_options_keep_the_vehicle_3d():
    from exudyn_twt.vehicles.vehicle import SpeedController, load_vehicle
    from exudyn_twt.vehicles.vehicle_3d import Vehicle3D
    v = load_vehicle("m1a1_3d")
    fast = run_module._drive_variant(v, "speed", 1.0)
    assert isinstance(fast, Vehicle3D) and isinstance(fast.drive, SpeedController)
    scaled = run_module._drive_variant(v, "file", 1.5)
    assert isinstance(scaled, Vehicle3D) and scaled.drive.torque[-1] == pytest.approx(1.5 * v.drive.torque[-1])
    assert scaled.hull_3d == v.hull_3d and scaled.steering == v.steering


@pytest.mark.parametrize("args, says", [
    (["--vehicle", "m1a1_3d", "--soil-memory"], "--soil-memory: the 3D model (M1A1 3D) has no soil memory yet"),
    (["--lumped-soil-width"], "--lumped-soil-width applies to a 3D vehicle"),
    (["--vehicle", "m1a1_3d", "--lumped-soil-width", "--soil", "LETE sand (Reece)"], "is not a Bekker soil"),
    (["--vehicle", "m1a1_3d", "--duration", "0"], "--duration"),
    (["--vehicle", "m1a1_3d", "--course", "nosuch"], "for the 3D vehicle also twist or a height-field CSV"),
    (["--course", "twist"], "--course twist: a 3D terrain (height field) needs a 3D vehicle"),
    (["--vehicle", "m1a1_3d", "--course", "HOLED_GRID"], "no row for the node (x_m, y_m) = (1.0, 1.0)"),
    (["--course", "HOLED_GRID"], "a 3D terrain (height field) needs a 3D vehicle"),
])
def test_a_bad_option_for_the_3d_run_is_one_line_and_writes_nothing(tmp_path, capsys, args, says):
    out = tmp_path / "r"
    grid = tmp_path / "holed.csv"                     # a height field with a node missing
    grid.write_text("x_m,y_m,z_m\n0,0,0\n1,0,0\n0,1,0\n")
    args = [str(grid) if a == "HOLED_GRID" else a for a in args]
    assert cli.main(["run", "--out", str(out), *args]) == 2
    assert says in _one_error_line(capsys.readouterr().err)
    assert not out.exists()


def test_ctrl_c_keeps_the_3d_rows_and_writes_readable_files(tmp_path):
    out = tmp_path / "stopped"
    cmd = [sys.executable, "-m", "exudyn_twt", "run", "--vehicle", "m1a1_3d", "--course", "flat", "--out", str(out),
           "--duration", "20", "--settle-time", "0.02", "--sample-interval", "0.002", "--no-gif"]
    # its own process group, as a terminal's Ctrl-C reaches the foreground job
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
                         start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    csv_path = out / "timeseries.csv"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and p.poll() is None:
        if csv_path.exists() and len(csv_path.read_text().splitlines()) > 6:
            break
        time.sleep(0.05)
    assert p.poll() is None, p.communicate()
    os.killpg(p.pid, signal.SIGINT)
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 130, stderr
    assert "Traceback" not in stderr and "Exudyn solver failed" not in stdout + stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["model"] == "3d" and 0 < s["simulated_time"] < 20
    d = run_module.read_timeseries(csv_path)
    assert list(d) == run_module.SAMPLE_COLUMNS_3D and d["t"].size == s["samples"] > 6
    with np.load(out / "wheels.npz") as w:
        assert w["t"].size == s["samples"] and w["q_left"].shape == (s["samples"], 7, 3)
    with np.load(out / "pressure.npz") as pz:
        assert pz["t"].size >= 1
    for name in run_module.FIGURE_FILES:
        assert (out / name).stat().st_size > 0, name
    assert not [q.name for q in out.iterdir() if ".partial" in q.name]


def test_the_3d_run_takes_the_twist_course_by_name(tmp_path):
    """``--course twist``: the height field under the 3D vehicle (each side its own profile)."""
    out = tmp_path / "twist"
    assert cli.main(["run", "--vehicle", "m1a1_3d", "--course", "twist", "--out", str(out), "--duration", "0.3",
                     "--settle-time", "0.3", "--quiet", "--no-gif", "--no-paper-snapshots"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "ok" and s["model"] == "3d" and s["course"] == "twist"
