"""Path following by pure pursuit (issue 18, deliverable 4: steering; spec three-d.md Sec. 5).

- the geometry without Exudyn (:mod:`exudyn_twt.vehicles.vehicle_3d`): the goal point on a
  straight path and past its end, the curvature against closed forms (a goal straight ahead,
  a circle path: kappa = 2 sin(alpha) / L = 1 / R with alpha = asin(L / (2 R)), both turn
  directions), the kinematic ratio K = (R + B/2) / (R - B/2) and its clip, the cross-track
  error's sign;
- the path file's checks: one line naming the file, the row and the value;
- a closed loop: the 3D M1A1 on flat LETE sand starts 1 m right of a straight target path
  and closes on it (:func:`test_closed_loop_closes_on_a_path_1_m_to_the_left`);
- ``twt run``'s steering options: bad values, two steerings, a 2D vehicle, ... are one-line
  errors (exit 2) before the results folder is touched.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from exudyn_twt.app import cli
from exudyn_twt.vehicles import vehicle_3d as v3

B = 2.90
"""The M1A1 3D's gauge [m]."""
LANE_CHANGE = Path(__file__).resolve().parents[1] / "models" / "paths" / "lane_change.csv"


def _one_error_line(err: str) -> str:
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("twt: error: ") and "Traceback" not in err, err
    return lines[0]


# ---------------------------------------------------------------------------
# (a) geometry
# ---------------------------------------------------------------------------

def test_on_a_straight_path_the_goal_is_lookahead_ahead_of_the_projection():
    path = [[0.0, 1.0], [10.0, 1.0], [30.0, 1.0]]
    # the hull at (3, 0): projection (3, 1), goal 8 m further along the path
    assert np.allclose(v3.pursuit_point(path, [3.0, 0.0], 8.0), [11.0, 1.0])
    # past the end: along the last segment's direction; before the start: along the first
    assert np.allclose(v3.pursuit_point(path, [40.0, -2.0], 5.0), [45.0, 1.0])
    assert np.allclose(v3.pursuit_point(path, [-6.0, 3.0], 2.0), [-4.0, 1.0])
    # on the path, heading along it: straight on (kappa = 0, K = 1)
    kappa, alpha = v3.pursuit_curvature([3.0, 1.0], [1.0, 0.0], v3.pursuit_point(path, [3.0, 1.0], 8.0))
    assert kappa == 0.0 and alpha == 0.0
    assert v3.ratio_of_curvature(kappa, B) == 1.0


def test_offset_from_a_straight_path_the_curvature_is_the_closed_form():
    # 1 m right of the path y = 1, heading +x, lookahead 4 m: goal (4, 1), L = sqrt(17),
    # alpha = atan(1 / 4), kappa = 2 sin(alpha) / L = 2 / 17 (left); mirrored: -2 / 17
    path = [[-10.0, 1.0], [100.0, 1.0]]
    goal = v3.pursuit_point(path, [0.0, 0.0], 4.0)
    kappa, alpha = v3.pursuit_curvature([0.0, 0.0], [1.0, 0.0], goal)
    assert np.allclose(goal, [4.0, 1.0]) and alpha == pytest.approx(math.atan(0.25), rel=1e-14)
    assert kappa == pytest.approx(2.0 / 17.0, rel=1e-14)
    mirrored = [[-10.0, -1.0], [100.0, -1.0]]
    k2, a2 = v3.pursuit_curvature([0.0, 0.0], [1.0, 0.0], v3.pursuit_point(mirrored, [0.0, 0.0], 4.0))
    assert k2 == pytest.approx(-2.0 / 17.0, rel=1e-14) and a2 == pytest.approx(-alpha, rel=1e-14)
    # the heading need not be normalised, nor along x (the whole picture turned by 30 deg)
    c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
    rot = np.array([[c, -s], [s, c]])
    k3, _ = v3.pursuit_curvature([0.0, 0.0], 3.0 * rot @ [1.0, 0.0], rot @ goal)
    assert k3 == pytest.approx(2.0 / 17.0, rel=1e-13)


@pytest.mark.parametrize("turn", [1.0, -1.0], ids=["left", "right"])
@pytest.mark.parametrize("R, L", [(50.0, 8.0), (20.0, 8.0), (10.0, 4.0)])
def test_on_a_circle_path_with_the_heading_tangent_the_curvature_is_one_over_R(turn, R, L):
    # the circle through the origin, centre (0, turn R), run counterclockwise (left) or clockwise
    # (right), sampled every 1e-3 rad: the polyline's chords stand off the circle by their sagitta
    # R dtheta^2 / 8 <= 6e-6 m and are shorter than the arc by dtheta^2 / 24, which bounds the
    # geometric agreement below (measured 5e-6 relative; 1e-4 asserted)
    th = np.arange(-300, 2500) * 1e-3
    path = np.column_stack([R * np.sin(th), turn * R * (1.0 - np.cos(th))])
    k = int(np.argmin(np.abs(th)))
    p = path[k]                                   # on a vertex (on the circle)
    heading = [math.cos(th[k]), turn * math.sin(th[k])]
    goal = v3.pursuit_point(path, p, L)
    chord = float(np.hypot(*(goal - p)))
    kappa, alpha = v3.pursuit_curvature(p, heading, goal)
    # the goal is L along the circle: chord 2 R sin(L / (2 R)); alpha = asin(chord / (2 R))
    assert chord == pytest.approx(2.0 * R * math.sin(L / (2.0 * R)), rel=1e-4)
    assert alpha == pytest.approx(turn * math.asin(chord / (2.0 * R)), rel=1e-4)
    assert kappa == pytest.approx(2.0 * math.sin(alpha) / chord, rel=1e-14)
    assert kappa == pytest.approx(turn / R, rel=1e-4)
    # its sprocket speed ratio: K = (R + B/2) / (R - B/2) left, the inverse right
    K = v3.ratio_of_curvature(kappa, B, max_ratio=10.0)
    K_left = (R + B / 2) / (R - B / 2)
    assert K == pytest.approx(K_left if turn > 0 else 1.0 / K_left, rel=1e-5)
    # exactly on the circle (the goal point on it, not on a chord): kappa = 1 / R to round-off
    g = np.array([R * math.sin(L / R), turn * R * (1.0 - math.cos(L / R))])
    k_exact, a_exact = v3.pursuit_curvature([0.0, 0.0], [1.0, 0.0], g)
    assert a_exact == pytest.approx(turn * L / (2.0 * R), rel=1e-13)
    assert k_exact == pytest.approx(turn / R, rel=1e-13)


def figure_eight_crossing():
    """A path that crosses itself at the origin: along +x from (-10, 0) to (10, 0), round to
    (0, 10), then along -y through the origin to (0, -10)."""
    a = np.column_stack((np.linspace(-10.0, 10.0, 41), np.zeros(41)))
    arc = np.linspace(-0.5 * math.pi, math.pi, 61)[1:]
    loop = np.column_stack((10.0 * np.cos(arc) + 0.0, 10.0 * np.sin(arc) + 10.0))[:-1]   # (10,0) .. (-10,10)
    b = np.column_stack((np.zeros(41), np.linspace(10.0, -10.0, 41)))
    path = np.vstack((a, loop[1:], [[-10.0, 10.0]], [[0.0, 10.0]], b[1:]))
    return path


def test_along_a_path_that_crosses_itself_the_projection_stays_on_its_stretch():
    path = figure_eight_crossing()
    d, lengths, s = v3._polyline(path)
    on_a = 10.0                                    # the first stretch's arc length at the origin
    on_b = float(s[-1]) - 10.0                     # the second's
    p = (0.2, 0.3)                                 # 0.3 m from the first stretch, 0.2 m from the second
    # the whole path's nearest point is on the second stretch ...
    assert v3.pursuit_arc(path, p) == pytest.approx(on_b - 0.3, abs=1e-9)
    # ... but coming along the first one (last step's arc 9.99 m) it stays there, and the goal
    # point is ahead on it, not on the other stretch
    assert v3.pursuit_arc(path, p, near=9.99) == pytest.approx(on_a + 0.2, abs=1e-9)
    goal = v3.pursuit_point(path, p, 3.0, near=9.99)
    assert goal == pytest.approx([3.2, 0.0], abs=1e-9)
    # and coming along the second, it stays on the second
    assert v3.pursuit_arc(path, p, near=on_b - 0.31) == pytest.approx(on_b - 0.3, abs=1e-9)
    # far from the last arc (no segment within PATH_REACH): the whole path
    assert v3.pursuit_arc(path, p, near=-1e3) == v3.pursuit_arc(path, p)


def test_the_ratio_is_the_kinematic_one_and_is_clipped():
    for R in (5.0, 12.5, 81.06, 1e4):
        assert v3.ratio_of_curvature(1.0 / R, B, 100.0) == pytest.approx((R + B / 2) / (R - B / 2), rel=1e-13)
        assert v3.ratio_of_curvature(-1.0 / R, B, 100.0) == pytest.approx((R - B / 2) / (R + B / 2), rel=1e-13)
        # the belts' mean is the speed, their difference over B the yaw rate v / R
        uL, uR = v3.belt_speeds_of(4.0, v3.ratio_of_curvature(1.0 / R, B, 100.0))
        assert 0.5 * (uL + uR) == pytest.approx(4.0, rel=1e-14)
        assert (uR - uL) / B == pytest.approx(4.0 / R, rel=1e-12)
    # clipped at max_ratio: K = 3 at R = B (K + 1) / (2 (K - 1)) = B and anything tighter,
    # including a curvature past a pivot turn (|kappa| B / 2 >= 1)
    assert v3.ratio_of_curvature(1.0 / B, B, 3.0) == pytest.approx(3.0, rel=1e-14)
    for kappa in (1.0, 2.0 / B, 50.0):
        assert v3.ratio_of_curvature(kappa, B, 3.0) == pytest.approx(3.0, rel=1e-14)
        assert v3.ratio_of_curvature(-kappa, B, 3.0) == pytest.approx(1.0 / 3.0, rel=1e-14)
    assert v3.ratio_of_curvature(0.5, B, 1.0) == 1.0                # max_ratio 1: never steer
    assert v3.ratio_of_curvature(1e-14, B) == pytest.approx(1.0, abs=1e-13)


def test_the_cross_track_error_is_signed_left_positive():
    path = [[0.0, 0.0], [10.0, 0.0], [20.0, 10.0]]
    e = v3.cross_track_error(path, [5.0, 5.0, -3.0, 30.0], [2.0, -0.5, 1.0, 20.0])
    assert np.allclose(e[:3], [2.0, -0.5, 1.0])
    assert abs(e[3]) < 1e-12                         # on the last segment's extension


def test_pure_pursuit_belt_speeds_follow_the_schedule_and_the_pose():
    st = v3.pure_pursuit_steering([[-10.0, 1.0], [100.0, 1.0]], 4.0, (0.0, 2.0), (0.0, 4.0), 2e6, B)
    assert st.follows_path and st.template == "PurePursuit" and st.max_ratio == v3.DEFAULT_MAX_RATIO
    uL, uR = st.belt_speeds(1.0, ([0.0, 0.0], [1.0, 0.0]))
    K = v3.ratio_of_curvature(2.0 / 17.0, B)
    assert (uL, uR) == pytest.approx(v3.belt_speeds_of(2.0, K), rel=1e-14) and uR > uL
    with pytest.raises(TypeError, match="needs the hull pose"):
        st.belt_speeds(1.0)
    d = st.describe()
    assert d["lookahead"] == 4.0 and d["path_points"] == 2 and d["path_length"] == 110.0


# ---------------------------------------------------------------------------
# (b) the path file
# ---------------------------------------------------------------------------

def test_the_shipped_lane_change_reads_and_is_its_generator_s_output():
    import importlib.util
    spec = importlib.util.spec_from_file_location("gen", LANE_CHANGE.with_name("generate_lane_change.py"))
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    assert LANE_CHANGE.read_text() == gen.csv_text()
    pts = v3.read_path_csv(LANE_CHANGE)
    assert pts[0, 1] == 0.0 and pts[-1, 1] == pytest.approx(4.0)
    assert v3.path_file("lane_change").resolve() == LANE_CHANGE.resolve() or \
        v3.path_file("lane_change").read_text() == LANE_CHANGE.read_text()


@pytest.mark.parametrize("text, says", [
    ("x,y\n0,0\n1,0\n", r"no column 'x_m' in the header 'x,y'"),
    ("x_m,z_m\n0,0\n1,0\n", r"no column 'y_m'"),
    ("x_m,y_m\n0,0\n1,nan\n2,0\n", r"row 2: y_m = 'nan' is not a finite number"),
    ("x_m,y_m\n0,0\n1,\n", r"row 2: y_m = '' is not a finite number"),
    ("x_m,y_m\n0,0\nabc,1\n", r"row 2: x_m = 'abc' is not a finite number"),
    ("x_m,y_m\n0,0\n", r"1 point; a path needs at least 2"),
    ("x_m,y_m\n", r"0 points; a path needs at least 2"),
    ("", r"empty"),
    ("x_m,y_m\n0,0\n5,1\n5,1\n9,2\n", r"row 3: point \(5, 1\) repeats the previous row's"),
])
def test_a_bad_path_file_is_one_line_naming_file_row_and_value(tmp_path, text, says):
    f = tmp_path / "bad_path.csv"
    f.write_text(text)
    with pytest.raises(ValueError, match=says) as info:
        v3.read_path_csv(f)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(f"path file {f}")


def test_a_missing_path_file_and_bad_numbers_are_refused(tmp_path):
    with pytest.raises(ValueError, match="cannot be read"):
        v3.read_path_csv(tmp_path / "none.csv")
    good = [[0.0, 0.0], [1.0, 0.0]]
    with pytest.raises(ValueError, match="steering.lookahead = 0.0"):
        v3.pure_pursuit_steering(good, 0.0, (0.0,), (1.0,), 1e6, B)
    with pytest.raises(ValueError, match="steering.max_ratio = 0.5"):
        v3.pure_pursuit_steering(good, 5.0, (0.0,), (1.0,), 1e6, B, max_ratio=0.5)
    with pytest.raises(ValueError, match="steering.speed"):
        v3.pure_pursuit_steering(good, 5.0, (0.0, 1.0), (1.0, -1.0), 1e6, B)
    with pytest.raises(ValueError, match="zero-length segment"):
        v3.pure_pursuit_steering([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]], 5.0, (0.0,), (1.0,), 1e6, B)


def test_a_vehicle_file_can_name_pure_pursuit(tmp_path):
    from exudyn_twt.vehicles.vehicle import load_vehicle
    src = Path(load_vehicle("m1a1_3d").source)
    text = src.read_text().split("[steering]")[0].replace('running_gear = "m1a1"',
                                                          f'running_gear = "{src.with_name("m1a1.toml")}"')
    (tmp_path / "p.csv").write_text("x_m,y_m\n0,0\n50,0\n")
    ok = tmp_path / "pp_3d.toml"
    ok.write_text(text + '[steering]\ntemplate = "PurePursuit"\npath = "p.csv"\nlookahead = 6.0\n'
                  'time = [0.0, 3.0]\nspeed = [0.0, 3.0]\ndamping = 2.0e6\n')
    v = load_vehicle(ok)
    assert isinstance(v.steering, v3.PurePursuit) and v.steering.lookahead == 6.0
    assert v.steering.max_ratio == v3.DEFAULT_MAX_RATIO and v.steering.path == ((0.0, 0.0), (50.0, 0.0))
    (tmp_path / "q.csv").write_text("x_m,y_m\n0,0\n")
    bad = tmp_path / "bad_3d.toml"
    bad.write_text(ok.read_text().replace('"p.csv"', '"q.csv"'))
    with pytest.raises(ValueError, match=r"steering.path = 'q.csv': path file .*q.csv: 1 point"):
        load_vehicle(bad)


# ---------------------------------------------------------------------------
# (c) the closed loop and the run's options
# ---------------------------------------------------------------------------

def test_closed_loop_closes_on_a_path_1_m_to_the_left(tmp_path):
    """The 3D M1A1 on flat LETE sand (0.3 s settling), target path y = 1 m, lookahead 4 m, speed
    0 -> 3 m/s over 1 s, 2.5 s: measured (2026-12-22) the cross-track error -1.000 m at t = 0,
    -0.42 m at 2.5 s (y 0.58 m at x 5.8 m, yaw 0.14 rad), the left sprocket braking and the right
    driving while it turns left; 27 s wall (34 s with the build) on the shared 2-core machine."""
    from exudyn_twt.runs.run import VehicleRun
    st = v3.pure_pursuit_steering([[-10.0, 1.0], [200.0, 1.0]], 4.0, (0.0, 1.0), (0.0, 3.0), v3.SERVO_DAMPING, B)
    r = VehicleRun("m1a1_3d", "flat", duration=2.5, settle_time=0.3, out=tmp_path / "pp", progress=False,
                   gif=False, figures=False, paper_snapshots=False, steering=st)
    s = r.run()
    assert s["status"] == "ok", s.get("error")
    d = r.samples()
    e = v3.cross_track_error(st.path, d["hull_x"], d["lateral_position"])
    assert s["path_error_initial"] == pytest.approx(-1.0, abs=1e-3) == e[0]
    assert s["path_error_final"] == e[-1] and -0.6 < e[-1] < -0.2          # closing, not yet across
    assert np.all(np.diff(e[len(e) // 4:]) > -1e-6)                        # steadily closing after the start
    assert s["path_error_max"] == pytest.approx(1.0, abs=2e-3)
    assert d["yaw"][-1] > 0.05 and d["hull_x"][-1] > 4.0                   # turned left, drove on
    assert s["steering"]["template"] == "PurePursuit" and s["steering"]["source"] == "given"
    txt = (tmp_path / "pp" / "summary.txt").read_text()
    assert "steering                 pure pursuit" in txt and "path error" in txt
    assert json.loads((tmp_path / "pp" / "summary.json").read_text())["steering"]["lookahead"] == 4.0


@pytest.mark.parametrize("args, says", [
    (["--vehicle", "m1a1_3d", "--path", "lane_change", "--speed-ratio", "2"],
     "argument --speed-ratio: not allowed with argument --path"),
    (["--vehicle", "m1a1_3d", "--torque-split", "0.1", "--speed-ratio", "2"], "not allowed with argument"),
    (["--path", "lane_change"], "--path: steering applies to a 3D vehicle; the M1A1 is a 2D"),
    (["--speed-ratio", "2"], "--speed-ratio: steering applies to a 3D vehicle"),
    (["--vehicle", "m1a1_3d", "--lookahead", "5"], "--lookahead applies to pure pursuit: give --path"),
    (["--vehicle", "m1a1_3d", "--path", "lane_change", "--lookahead", "-1"], "--lookahead must be > 0 m, got -1"),
    (["--vehicle", "m1a1_3d", "--path", "lane_change", "--lookahead", "nan"], "--lookahead must be a finite"),
    (["--vehicle", "m1a1_3d", "--path", "no_such_path.csv"], "--path: path file no_such_path.csv: cannot be read"),
    (["--vehicle", "m1a1_3d", "--speed-ratio", "0"], "--speed-ratio must be > 0"),
    (["--vehicle", "m1a1_3d", "--speed-ratio", "x"], "argument --speed-ratio: invalid float value"),
    (["--vehicle", "m1a1_3d", "--torque-split", "1.5"], "--torque-split must lie in [-1, 1]"),
    (["--vehicle", "m1a1_3d", "--path", "lane_change", "--drive", "speed"], "--drive speed: --path steers through"),
    (["--vehicle", "m1a1_3d", "--speed-ratio", "1.5", "--torque-scale", "2"], "--torque-scale: --speed-ratio"),
])
def test_a_bad_steering_option_is_one_line_and_writes_nothing(tmp_path, capsys, args, says):
    out = tmp_path / "r"
    assert cli.main(["run", "--out", str(out), *args]) == 2
    assert says in _one_error_line(capsys.readouterr().err)
    assert not out.exists()


def test_a_bad_path_file_on_the_command_line_names_the_row(tmp_path, capsys):
    f = tmp_path / "p.csv"
    f.write_text("x_m,y_m\n0,0\n1,inf\n")
    out = tmp_path / "r"
    assert cli.main(["run", "--vehicle", "m1a1_3d", "--path", str(f), "--out", str(out)]) == 2
    assert f"--path: path file {f}: row 2: y_m = 'inf' is not a finite number" in _one_error_line(
        capsys.readouterr().err)
    assert not out.exists()


def test_the_steering_options_make_the_steerings_they_say():
    from exudyn_twt.runs.run_3d import DEFAULT_LOOKAHEAD, RUN_IN_SPEED, RUN_IN_TIME, choose_steering
    from exudyn_twt.vehicles.vehicle import load_vehicle
    v = load_vehicle("m1a1_3d")
    assert choose_steering(v, None) == (v, "vehicle file")
    assert choose_steering(v, {"path": None, "lookahead": None, "speed_ratio": None, "torque_split": None}) == \
        (v, "vehicle file")
    pp, src = choose_steering(v, {"path": "lane_change"})
    assert src == "--path" and isinstance(pp.steering, v3.PurePursuit) and pp.steering.lookahead == DEFAULT_LOOKAHEAD
    assert pp.steering.speed == (0.0, RUN_IN_SPEED) and pp.steering.time == (0.0, RUN_IN_TIME)
    assert pp.steering.gauge == v.hull_3d.gauge and pp.hull_3d == v.hull_3d
    assert choose_steering(v, {"path": "lane_change", "lookahead": 5})[0].steering.lookahead == 5.0
    sr, _ = choose_steering(v, {"speed_ratio": 1.5})
    assert isinstance(sr.steering, v3.SpeedRatio) and sr.steering.belt_speeds(RUN_IN_TIME - 1.0) == \
        pytest.approx((3.0, 3.0)) and sr.steering.ratio[-1] == 1.5
    ts, _ = choose_steering(v, {"torque_split": -0.2})
    assert ts.steering.shares(0.0) == (0.5, 0.5) and ts.steering.shares(100.0) == pytest.approx((0.4, 0.6))
    # a pure-pursuit vehicle file takes --lookahead alone
    assert choose_steering(pp, {"lookahead": 3.0})[0].steering.lookahead == 3.0


def test_the_summary_records_the_steering_of_the_command_line(tmp_path):
    # a short run (0.1 s settling, 0.2 s: still in the run-in) through the command line
    out = tmp_path / "sr"
    assert cli.main(["run", "--vehicle", "m1a1_3d", "--course", "flat", "--speed-ratio", "1.5", "--duration", "0.2",
                     "--settle-time", "0.1", "--no-gif", "--no-paper-snapshots", "--quiet", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["steering"]["template"] == "SpeedRatio" and s["steering"]["source"] == "--speed-ratio"
    assert s["steering"]["ratio"] == [1.0, 1.0, 1.5] and s["steering"]["time"] == [0.0, 4.0, 5.0]
    assert "path_error_max" not in s
    assert "steering                 sprocket speed ratio K at t = [0, 4, 5] s: [1, 1, 1.5] (--speed-ratio)" in \
        (out / "summary.txt").read_text()
