"""Terrain in 3D (`terramechanics.height_field`): the bilinear grid is exact on planes and at its
nodes, its CSV round trip and every CSV error, the twist course's sides, the planar profile along
a line against direct evaluation of the field, and a 2D course under both tracks
(`UniformField`) giving back the course itself."""
import math

import numpy as np
import pytest

from exudyn_twt.terramechanics import courses
from exudyn_twt.terramechanics.height_field import (CSV_COLUMNS, Field, HeightField, TwistCourse,
                                                    UniformField, get_height_field, height_field_names,
                                                    twist_course)
from exudyn_twt.terramechanics.terrain import Terrain

EPS = np.finfo(float).eps


def _grid(rng, nx=9, ny=6):
    x = np.cumsum(rng.uniform(0.2, 1.5, nx)) - 3.0
    y = np.cumsum(rng.uniform(0.2, 1.0, ny)) - 2.0
    return x, y


def test_bilinear_is_exact_on_a_plane():
    """z = a + b x + c y is reproduced to machine precision (a few roundings of |z|-sized terms:
    the bound 8 eps max|z| holds with margin), and its gradient is (b, c) to 8 eps max(|b|, |c|)
    relative to the cell size."""
    rng = np.random.default_rng(0)
    x, y = _grid(rng)
    a, b, c = 0.3, -0.07, 0.12
    X, Y = np.meshgrid(x, y)
    field = HeightField(x, y, a + b * X + c * Y)
    px = rng.uniform(x[0], x[-1], 5000)
    py = rng.uniform(y[0], y[-1], 5000)
    want = a + b * px + c * py
    scale = np.max(np.abs(field.z))
    assert np.max(np.abs(field.height(px, py) - want)) < 8 * EPS * scale
    gx, gy = field.gradient(px, py)
    cell = np.min(np.diff(x))
    assert np.max(np.abs(gx - b)) < 8 * EPS * scale / cell and np.max(np.abs(gy - c)) < 8 * EPS * scale / cell


def test_nodes_are_exact_and_outside_is_constant():
    rng = np.random.default_rng(1)
    x, y = _grid(rng)
    z = rng.uniform(-0.2, 0.2, (y.size, x.size))
    field = HeightField(x, y, z)
    X, Y = np.meshgrid(x, y)
    assert np.array_equal(field.height(X, Y), z)          # bitwise at every node, the last ones too
    # a cell midpoint is the mean of its four corners
    assert field.height(0.5 * (x[2] + x[3]), 0.5 * (y[1] + y[2])) == pytest.approx(
        0.25 * (z[1, 2] + z[1, 3] + z[2, 2] + z[2, 3]), abs=4 * EPS)
    # outside: the clamped edge value, gradient 0 across the edge
    assert field.height(x[0] - 5.0, y[3]) == z[3, 0]
    assert field.height(x[-1] + 1.0, y[-1] + 1.0) == z[-1, -1]
    gx, gy = field.gradient(x[0] - 5.0, 0.5 * (y[1] + y[2]))
    assert gx == 0.0 and gy == pytest.approx((z[2, 0] - z[1, 0]) / (y[2] - y[1]), rel=1e-14)
    # scalar in, float out; broadcasting
    assert isinstance(field.height(0.1, 0.2), float)
    assert field.height(x[:4, None], y[None, :3]).shape == (4, 3)
    assert math.isnan(field.height(math.nan, 0.0))


def test_the_gradient_is_the_bilinear_derivative():
    """Central differences with h = 1e-6 m inside cells (the field is bilinear: along x at fixed y
    it is linear, so the difference is exact up to rounding eps |z| / h ~ 1e-11)."""
    rng = np.random.default_rng(2)
    x, y = _grid(rng)
    field = HeightField(x, y, rng.uniform(-0.2, 0.2, (y.size, x.size)))
    px = rng.uniform(x[0] + 0.01, x[-1] - 0.01, 500)
    py = rng.uniform(y[0] + 0.01, y[-1] - 0.01, 500)
    h = 1e-6
    gx, gy = field.gradient(px, py)
    fx = (field.height(px + h, py) - field.height(px - h, py)) / (2 * h)
    fy = (field.height(px, py + h) - field.height(px, py - h)) / (2 * h)
    near = np.min(np.abs(px[:, None] - x[None, :]), axis=1) < 2 * h
    near |= np.min(np.abs(py[:, None] - y[None, :]), axis=1) < 2 * h
    assert np.max(np.abs((gx - fx)[~near])) < 1e-9 and np.max(np.abs((gy - fy)[~near])) < 1e-9


@pytest.mark.parametrize("kwargs, match", [
    (dict(x=[0.0], y=[0.0, 1.0], z=[[0.0], [0.0]]), r"x must be .* at least 2"),
    (dict(x=[0.0, 1.0, 1.0], y=[0.0, 1.0], z=np.zeros((2, 3))), r"x\[2\] = 1.0 is not greater than x\[1\]"),
    (dict(x=[0.0, 1.0], y=[0.0, math.inf], z=np.zeros((2, 2))), r"y\[1\] = inf is not finite"),
    (dict(x=[0.0, 1.0, 2.0], y=[0.0, 1.0], z=np.zeros((3, 2))), r"shape \(ny, nx\) = \(2, 3\).*got \(3, 2\)"),
    (dict(x=[0.0, 1.0], y=[0.0, 1.0], z=[[0.0, 0.0], [math.nan, 0.0]]), r"z\[1, 0\] = nan \(at x = 0.0, y = 1.0\)"),
])
def test_grid_checks_name_the_bad_value(kwargs, match):
    with pytest.raises(ValueError, match=match):
        HeightField(**kwargs)


def test_csv_round_trip_and_any_row_order(tmp_path):
    rng = np.random.default_rng(3)
    x, y = _grid(rng, 5, 4)
    field = HeightField(x, y, rng.uniform(-1, 1, (4, 5)) / 3.0)
    path = tmp_path / "field.csv"
    field.to_csv(path)
    back = HeightField.from_csv(path)
    assert np.array_equal(back.x, field.x) and np.array_equal(back.y, field.y) and np.array_equal(back.z, field.z)
    # shuffled rows, other column order, an extra column, upper-case names, comments
    X, Y = np.meshgrid(x, y)
    rows = [f"{zv!r}, extra ,{yv!r},{xv!r}" for xv, yv, zv in zip(X.ravel().tolist(), Y.ravel().tolist(), field.z.ravel().tolist())]
    order = rng.permutation(len(rows))
    text = "# shuffled\nZ_M,note,Y_M,X_M\n" + "\n".join(rows[k] for k in order) + "\n\n"
    path.write_text(text)
    again = HeightField.from_csv(path)
    assert np.array_equal(again.z, field.z) and np.array_equal(again.x, field.x)


def _write(tmp_path, text):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, match", [
    ("x_m,z_m\n0,0\n", r"missing column 'y_m'; columns found: \['x_m', 'z_m'\]"),
    ("", r"no header line"),
    ("x_m,y_m,z_m\n", r"no data rows"),
    ("x_m,y_m,z_m\n0,0,0\n1,0\n", r"line 3: row has 2 cells, no value for column 'z_m'"),
    ("x_m,y_m,z_m\n0,0,0\n1,0,abc\n", r"line 3: column 'z_m': cannot read 'abc' as a number"),
    ("x_m,y_m,z_m\n0,0,0\n1,0,nan\n0,1,0\n1,1,0\n", r"line 3: column 'z_m': value 'nan' is not finite"),
    ("x_m,y_m,z_m\n0,0,0\n1,0,0\n0,1,0\n1,1,0\n0,0,5\n", r"line 6: node \(x_m, y_m\) = \(0.0, 0.0\) repeats line 2"),
    ("x_m,y_m,z_m\n0,0,0\n1,0,0\n0,1,0\n2,1,0\n",
     r"not a rectangular grid: 4 nodes for 3 distinct x_m x 2 distinct y_m; no row for the node \(x_m, y_m\) = \(2.0, 0.0\)"),
    ("x_m,y_m,z_m\n0,0,0\n0,1,0\n", r"at least 2 distinct x_m and 2 distinct y_m, got 1 and 2"),
])
def test_every_csv_error_names_the_row_or_value(tmp_path, text, match):
    with pytest.raises(ValueError, match=match):
        HeightField.from_csv(_write(tmp_path, text))


def test_an_unreadable_csv_says_so(tmp_path):
    with pytest.raises(ValueError, match="cannot read height-field file"):
        HeightField.from_csv(tmp_path / "missing.csv")


def test_the_twist_course_sides():
    left = Terrain([0.0, 1.0, 2.0], [0.0, 0.2, 0.0])
    right = Terrain([0.0, 3.0, 4.0], [0.0, -0.1, 0.05])
    B = 2.8
    course = TwistCourse(left, right, B)
    xq = np.linspace(-1.0, 5.0, 301)
    # on the side lines, and beyond them, the sides' own heights bitwise
    for y in (B / 2, B / 2 + 3.0):
        assert np.array_equal(course.height(xq, y), left.height(xq))
    for y in (-B / 2, -B):
        assert np.array_equal(course.height(xq, y), right.height(xq))
    # midway the mean, linear in y between
    assert np.allclose(course.height(xq, 0.0), 0.5 * (left.height(xq) + right.height(xq)), rtol=0, atol=4 * EPS)
    y = 0.3
    w = (y + B / 2) / B
    assert np.allclose(course.height(xq, y), w * left.height(xq) + (1 - w) * right.height(xq), rtol=0, atol=4 * EPS)
    gx, gy = course.gradient(0.5, y)
    assert gx == pytest.approx(w * 0.2 + (1 - w) * (-0.1 / 3.0), rel=1e-14)
    assert gy == pytest.approx((left.height(0.5) - right.height(0.5)) / B, rel=1e-14)
    assert course.gradient(0.5, B)[1] == 0.0
    with pytest.raises(ValueError, match="gauge must be > 0, got -1.0"):
        TwistCourse(left, right, -1.0)
    with pytest.raises(ValueError, match="left must be a Terrain"):
        TwistCourse([0.0], right, 1.0)


def test_the_twist_builder_alternates_sides():
    course = twist_course(height=0.1, base=2.0, spacing=4.0, count=5, start=10.0, gauge=3.0)
    B = course.gauge
    for k in range(5):
        centre = 10.0 + 4.0 * k + 1.0
        bumped, flat = (B / 2, -B / 2) if k % 2 == 0 else (-B / 2, B / 2)
        assert course.height(centre, bumped) == 0.1           # the crest is a sample
        assert course.height(centre, flat) == 0.0             # under the other side's flat
        assert course.height(centre, 0.0) == pytest.approx(0.05, abs=1e-15)
        # roll forcing sign: left bump -> the left side is higher (dz/dy > 0 with y to the left)
        assert np.sign(course.gradient(centre, 0.0)[1]) == (1 if k % 2 == 0 else -1)
    right_first = twist_course(first="right", count=2)
    assert right_first.height(11.0, -right_first.gauge / 2) == 0.1
    for kwargs, match in ((dict(spacing=2.0, base=2.0), "spacing = 2.0 m must exceed base = 2.0 m"),
                          (dict(count=0), "count must be an integer >= 1, got 0"),
                          (dict(first="up"), "first must be 'left' or 'right', got 'up'"),
                          (dict(height=-0.1), "height must be > 0, got -0.1")):
        with pytest.raises(ValueError, match=match):
            twist_course(**kwargs)


def _fields():
    rng = np.random.default_rng(5)
    x, y = _grid(rng)
    grid = HeightField(x, y, rng.uniform(-0.2, 0.2, (y.size, x.size)))
    twist = twist_course(count=3, start=1.0, gauge=2.5, run_in=2.0, run_out=3.0)
    uniform = UniformField(courses.get_course("half_round", heights=[0.2], positions=[3.0]))
    return {"grid": grid, "twist": twist, "uniform": uniform}


@pytest.mark.parametrize("kind", ["grid", "twist", "uniform"])
@pytest.mark.parametrize("origin, heading", [((0.0, 0.0), 0.0), ((-1.0, 0.4), 0.3), ((2.0, -0.5), -2.0),
                                             ((0.5, 0.1), math.pi / 2), ((1.0, 1.25), 0.0)])
def test_the_profile_along_a_line_against_direct_evaluation(kind, origin, heading):
    """At the profile's breakpoints its heights are the field's at origin + X e_x (bitwise for the
    grid and twist, which evaluate there; for the uniform field the course's own z_k, which the
    field at ox + X_k c returns up to the rounding of x_k -> X_k -> x: 16 eps (|z| + max|slope|
    max|x|), the half-round's flank chords being steep). Between them: where the field is piecewise
    linear along the line (uniform, axis-aligned) the profile is exact to the same bound; else the
    chord error of a quadratic, h^2/8 max|z''| with z'' = 2 c s z_xy for the bilinear cells and
    2 c s (z_l - z_r)'/B for the twist."""
    field = _fields()[kind]
    a, b, h = -2.0, 8.0, 0.1
    prof = field.profile_along(origin, heading, a, b, h)
    c, s = math.cos(heading), math.sin(heading)
    ox, oy = origin
    direct = field.height(ox + prof.x * c, oy + prof.x * s)
    Xq = np.linspace(a, b, 4001)
    xw = np.abs(ox) + np.abs(np.concatenate([prof.x, Xq]) * c)
    if kind == "uniform":
        slope = np.max(np.abs(field.terrain.piece_slope))
    else:
        slope = np.max(np.abs(np.concatenate(field.gradient(ox + Xq * c, oy + Xq * s))))
    rounding = 16 * EPS * (np.max(np.abs(prof.z)) + slope * np.max(xw))
    if kind == "uniform":
        assert np.max(np.abs(prof.z - direct)) <= rounding
    else:
        assert np.array_equal(prof.z, direct)
    err = np.max(np.abs(prof.height(Xq) - field.height(ox + Xq * c, oy + Xq * s)))
    linear = kind == "uniform" or c == 0.0 or s == 0.0 or abs(c) < 1e-15
    if linear:
        assert err <= rounding
    else:
        if kind == "grid":
            z = field.z
            zxy = np.max(np.abs(z[1:, 1:] - z[1:, :-1] - z[:-1, 1:] + z[:-1, :-1])
                         / (np.diff(field.y)[:, None] * np.diff(field.x)[None, :]))
        else:
            zxy = max(np.max(np.abs(t.piece_slope)) for t in (field.left, field.right)) / field.gauge
        bound = h * h / 8.0 * 2.0 * abs(c * s) * zxy
        assert err <= bound * (1 + 1e-9) + 1e-15
        # the window is sampled at the spacing, with its ends
        assert prof.x[0] == a and prof.x[-1] == b and np.max(np.diff(prof.x)) <= h * (1 + 1e-12)


def test_a_uniform_field_at_heading_zero_is_the_course_itself():
    """The straight 3D run sees bitwise the 2D course: breakpoints X_k = (x_k - 0)/cos 0 = x_k and
    the course's own heights (no re-evaluation), whatever the window and y."""
    for name, opts in (("profile4_like", {}), ("random", {"length": 50.0}), ("flat", {"height": 0.3}),
                       ("trapezoid", {})):
        course = courses.get_course(name, **opts)
        field = UniformField(course)
        for y in (0.0, 1.45, -1.45):
            prof = field.profile_along((0.0, y), 0.0, -5.0, 30.0, 0.05)
            assert prof == course and np.array_equal(prof.piece_slope, course.piece_slope)
            assert np.array_equal(prof.piece_intercept, course.piece_intercept)
        assert np.array_equal(field.height(course.x, 2.0), course.height(course.x))
    # a heading of pi runs the course backwards from the origin
    course = Terrain([0.0, 1.0, 3.0], [0.0, 0.5, 0.1])
    back = UniformField(course).profile_along((3.0, 0.0), math.pi, 0.0, 3.0, 0.1)
    X = np.linspace(0.0, 3.0, 31)
    assert np.allclose(back.height(X), course.height(3.0 - X), rtol=0, atol=1e-15)


def test_a_twist_side_line_at_heading_zero_is_that_sides_profile():
    twist = twist_course(count=4)
    half = twist.gauge / 2
    assert twist.profile_along((0.0, half), 0.0, 0.0, 40.0, 0.05) == twist.left
    assert twist.profile_along((0.0, -half), 0.0, 0.0, 40.0, 0.05) == twist.right
    # the hull centre line: both sides' breakpoints, the mean heights
    mid = twist.profile_along((0.0, 0.0), 0.0, 0.0, 40.0, 0.05)
    assert set(twist.left.x) | set(twist.right.x) == set(mid.x)


@pytest.mark.parametrize("args, match", [
    (((0.0,), 0.0, 0.0, 1.0, 0.1), r"origin_xy must be a pair"),
    (((0.0, math.nan), 0.0, 0.0, 1.0, 0.1), r"origin_xy must be a pair \(x, y\) of finite"),
    (((0.0, 0.0), math.inf, 0.0, 1.0, 0.1), r"heading_rad must be finite, got inf"),
    (((0.0, 0.0), 0.0, 1.0, 1.0, 0.1), r"x_max = 1.0 must be greater than x_min = 1.0"),
    (((0.0, 0.0), 0.0, 0.0, 1.0, 0.0), r"spacing must be > 0, got 0.0"),
    (((0.0, 0.0), 0.0, 0.0, 1e3, 1e-6), r"spacing = 1e-06 m gives 1000000001 samples"),
])
@pytest.mark.parametrize("kind", ["grid", "twist", "uniform"])
def test_profile_checks_name_the_bad_value(kind, args, match):
    with pytest.raises(ValueError, match=match):
        _fields()[kind].profile_along(*args)


def test_lookup_by_name_and_file(tmp_path):
    assert height_field_names() == ["twist"]
    twist = get_height_field("Twist", count=2, gauge=2.0)
    assert isinstance(twist, TwistCourse) and twist.gauge == 2.0
    flat = get_height_field("flat", height=0.2)
    assert isinstance(flat, UniformField) and flat.height(3.0, -1.0) == 0.2
    assert isinstance(get_height_field("profile4_like"), Field)
    grid = HeightField([0.0, 1.0], [0.0, 2.0], [[0.0, 0.1], [0.2, 0.3]])
    grid.to_csv(tmp_path / "g.csv")
    assert np.array_equal(get_height_field(str(tmp_path / "g.csv")).z, grid.z)
    Terrain([0.0, 1.0], [0.0, 0.4]).to_csv(tmp_path / "c.csv")
    assert get_height_field(tmp_path / "c.csv").terrain == Terrain([0.0, 1.0], [0.0, 0.4])
    with pytest.raises(ValueError, match="unknown course 'nowhere'.*3D name: twist"):
        get_height_field("nowhere")
    assert set(courses.course_names()) == {"profile4_like", "flat", "trapezoid", "half_round", "random"}
    assert CSV_COLUMNS == ("x_m", "y_m", "z_m")
