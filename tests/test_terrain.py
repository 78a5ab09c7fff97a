"""Tests of exudyn_twt.terramechanics.terrain: the piecewise-linear terrain contract."""
from __future__ import annotations

import numpy as np
import pytest

from exudyn_twt.terramechanics.terrain import Terrain

RNG = np.random.default_rng(1234)
XS = np.array([-2.0, -0.5, 0.0, 1.0, 1.3, 4.0])
ZS = np.array([0.1, 0.1, -0.2, 0.4, 0.35, 1.0])


@pytest.fixture
def terrain() -> Terrain:
    return Terrain.from_points(XS, ZS)


def query_points() -> np.ndarray:
    """Random points inside and outside, plus every breakpoint exactly."""
    return np.concatenate([RNG.uniform(-5.0, 7.0, 500), XS, [-1e6, 1e6]])


def test_height_matches_np_interp(terrain):
    # np.interp is an independent implementation of the same piecewise-linear
    # interpolant with constant extension; agree to rounding (atol 1e-14 m).
    X = query_points()
    np.testing.assert_allclose(terrain.height(X), np.interp(X, XS, ZS), rtol=0, atol=1e-14)


def test_height_at_breakpoints_is_exact(terrain):
    assert np.array_equal(terrain.height(XS), ZS)


def test_slope_matches_finite_differences_away_from_breakpoints(terrain):
    # Right-sided difference of np.interp over 1e-7 m: exact on a linear piece
    # (rounding ~ 1e-16/1e-7), points closer than 1e-6 m to a breakpoint dropped.
    X = RNG.uniform(-5.0, 7.0, 500)
    X = X[np.min(np.abs(X[:, None] - XS[None, :]), axis=1) > 1e-6]
    h = 1e-7
    fd = (np.interp(X + h, XS, ZS) - np.interp(X, XS, ZS)) / h
    np.testing.assert_allclose(terrain.slope(X), fd, rtol=0, atol=1e-7)


def test_slope_at_breakpoint_is_slope_to_the_right(terrain):
    right = np.append(np.diff(ZS) / np.diff(XS), 0.0)
    np.testing.assert_array_equal(terrain.slope(XS), right)
    assert terrain.slope(XS[0] - 1e-9) == 0.0


def test_piece_index_contract(terrain):
    X = query_points()
    idx = terrain.piece_index(X)
    np.testing.assert_array_equal(idx, np.searchsorted(XS, X, side="right"))
    assert idx.min() == 0 and idx.max() == len(XS)
    assert terrain.piece_index(XS[0]) == 1  # a breakpoint belongs to the piece on its right
    assert terrain.piece_index(XS[-1]) == len(XS)
    assert terrain.piece_index(XS[0] - 1.0) == 0


def test_piece_slope_and_intercept_reproduce_height(terrain):
    K = len(XS)
    assert terrain.piece_slope.shape == (K + 1,) and terrain.piece_intercept.shape == (K + 1,)
    assert terrain.piece_slope[0] == 0.0 and terrain.piece_slope[K] == 0.0
    assert terrain.piece_intercept[0] == ZS[0] and terrain.piece_intercept[K] == ZS[-1]
    X = query_points()
    idx = terrain.piece_index(X)
    lin = terrain.piece_intercept[idx] + terrain.piece_slope[idx] * X
    # intercept form loses a few ulps of |slope * X|: atol 1e-12 m for |X| <= 7 m;
    # the extensions are exact.
    far = np.abs(X) > 100
    np.testing.assert_allclose(lin[~far], np.interp(X[~far], XS, ZS), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(lin[far], np.interp(X[far], XS, ZS))
    # every interior piece hits its two end heights (continuity of the pieces)
    for i in range(1, K):
        a, b = XS[i - 1], XS[i]
        line = lambda x: terrain.piece_intercept[i] + terrain.piece_slope[i] * x  # noqa: E731
        assert line(a) == pytest.approx(ZS[i - 1], abs=1e-13)
        assert line(b) == pytest.approx(ZS[i], abs=1e-13)


def test_arrays_are_read_only(terrain):
    for arr in (terrain.x, terrain.z, terrain.piece_slope, terrain.piece_intercept):
        with pytest.raises(ValueError):
            arr[0] = 1.0


def test_scalar_in_float_out(terrain):
    assert type(terrain.height(0.5)) is float
    assert type(terrain.slope(0.5)) is float
    assert type(terrain.piece_index(0.5)) is int
    assert terrain.height(np.array([0.5])).shape == (1,)
    assert terrain.height(np.zeros((2, 3))).shape == (2, 3)


def test_flat():
    t = Terrain.flat(0.3)
    assert len(t.x) == 1 and t.z[0] == 0.3
    X = np.array([-10.0, 0.0, 10.0])
    np.testing.assert_array_equal(t.height(X), 0.3)
    np.testing.assert_array_equal(t.slope(X), 0.0)
    np.testing.assert_array_equal(t.piece_index(X), [0, 1, 1])
    np.testing.assert_array_equal(t.piece_slope, [0.0, 0.0])
    np.testing.assert_array_equal(t.piece_intercept, [0.3, 0.3])
    assert Terrain.flat().height(5.0) == 0.0


@pytest.mark.parametrize(
    "x, z, match",
    [
        ([0.0, 1.0], [0.0], "same length"),
        ([], [], "at least one"),
        ([0.0, 1.0, 1.0, 2.0], [0, 0, 0, 0], r"x\[2\] = 1.0"),
        ([0.0, 2.0, 1.0], [0, 0, 0], r"x\[2\] = 1.0"),
        ([0.0, np.nan], [0, 0], r"x\[1\] = nan"),
        ([0.0, 1.0], [0.0, np.inf], r"z\[1\] = inf"),
        ([[0.0, 1.0]], [[0.0, 1.0]], "1-D"),
    ],
)
def test_from_points_validation(x, z, match):
    with pytest.raises(ValueError, match=match):
        Terrain.from_points(x, z)


def test_from_points_copies_input():
    x = np.array([0.0, 1.0])
    t = Terrain.from_points(x, [0.0, 1.0])
    x[1] = 5.0
    assert t.x[1] == 1.0


def test_trapezoid_geometry():
    start, h, r, top, base = 2.0, 0.3, 0.6, 1.5, -0.1
    t = Terrain.trapezoid(start, h, r, top, base=base)
    np.testing.assert_allclose(t.x, [2.0, 2.6, 4.1, 4.7], rtol=1e-15)
    np.testing.assert_array_equal(t.z, [base, base + h, base + h, base])
    np.testing.assert_allclose(t.slope(np.array([1.0, 2.3, 3.0, 4.4, 5.0])),
                               [0.0, h / r, 0.0, -h / r, 0.0], rtol=1e-14)
    # bump area above the base = h (r + top) (trapezoid), exact for linear pieces
    area = np.trapezoid(t.z - base, t.x) if hasattr(np, "trapezoid") else np.trapz(t.z - base, t.x)
    assert area == pytest.approx(h * (r + top), rel=1e-14)
    assert t.height(0.0) == base and t.height(100.0) == base
    assert t.height(start + r + top / 2) == pytest.approx(base + h, abs=1e-15)


def test_trapezoid_triangle_and_ditch():
    tri = Terrain.trapezoid(0.0, 0.2, 1.0, 0.0)
    np.testing.assert_array_equal(tri.x, [0.0, 1.0, 2.0])
    ditch = Terrain.trapezoid(0.0, -0.2, 1.0, 1.0)
    assert ditch.height(1.5) == pytest.approx(-0.2)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(ramp_length=0.0), "ramp_length"),
        (dict(ramp_length=-1.0), "ramp_length"),
        (dict(top_length=-0.5), "top_length"),
        (dict(height=np.nan), "height"),
        (dict(start="here"), "start"),
    ],
)
def test_trapezoid_validation(kwargs, match):
    args = dict(start=0.0, height=0.1, ramp_length=1.0, top_length=1.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        Terrain.trapezoid(**args)


def test_csv_round_trip_is_exact(tmp_path):
    x = np.sort(RNG.uniform(-10, 10, 50))
    z = RNG.normal(size=50) * np.pi
    t = Terrain.from_points(x, z)
    f = tmp_path / "profile.csv"
    t.to_csv(f)
    t2 = Terrain.from_csv(f)
    assert t2 == t
    np.testing.assert_array_equal(t2.x, x)
    np.testing.assert_array_equal(t2.z, z)


def test_csv_by_header_name_with_comments(tmp_path):
    f = tmp_path / "course.csv"
    f.write_text("# a test course\n\n z , note, X \n0.0, start, 0  # comment\n"
                 "0.5,top,1.5\n# skipped\n0.0 ,end,3.0\n")
    t = Terrain.from_csv(f)
    np.testing.assert_array_equal(t.x, [0.0, 1.5, 3.0])
    np.testing.assert_array_equal(t.z, [0.0, 0.5, 0.0])


def test_csv_missing_column(tmp_path):
    f = tmp_path / "bad_columns.csv"
    f.write_text("x,y\n0,0\n1,1\n")
    with pytest.raises(ValueError) as err:
        Terrain.from_csv(f)
    msg = str(err.value)
    assert "bad_columns.csv" in msg and "'z'" in msg and "'y'" in msg and "'x'" in msg


@pytest.mark.parametrize(
    "body, match",
    [
        ("x,z\n0,0\n1,abc\n", r"line 3.*'abc'"),
        ("x,z\n0,0\n1\n", r"line 3.*'z'"),
        ("x,z\n0,0\n0,1\n", r"line 3.*strictly increasing"),
        ("x,z\n0,0\n1,nan\n", r"line 3.*not finite"),
        ("# only a comment\n", "no header"),
        ("x,z\n", "no data rows"),
    ],
)
def test_csv_bad_content_names_line(tmp_path, body, match):
    f = tmp_path / "bad.csv"
    f.write_text(body)
    with pytest.raises(ValueError, match=match) as err:
        Terrain.from_csv(f)
    assert "bad.csv" in str(err.value)


def test_csv_missing_file(tmp_path):
    with pytest.raises(ValueError, match="nothere.csv"):
        Terrain.from_csv(tmp_path / "nothere.csv")


def test_repr_is_short(terrain):
    r = repr(terrain)
    assert r.startswith("Terrain(") and "K=6" in r and len(r) < 80
    assert "flat" in repr(Terrain.flat())
