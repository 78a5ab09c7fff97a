"""Tests of exudyn_twt.terramechanics.courses and the committed course data in models/courses."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from exudyn_twt.terramechanics import courses
from exudyn_twt.support._paths import models_dir
from exudyn_twt.terramechanics.courses import MPH
from exudyn_twt.terramechanics.terrain import Terrain

COURSES = models_dir() / "courses"
A = 11.0 / 30.0  # planning acceleration: 0 -> 11 m/s in 30 s


# ------------------------------------------------------------------ profile 4-like


def test_planning_rule():
    assert courses.AVERAGE_ACCELERATION == pytest.approx(A)
    assert courses.expected_position(30.0) == pytest.approx(0.5 * 11.0 * 30.0)
    assert courses.expected_position(2.0, accel=1.0, x_start=3.0) == pytest.approx(5.0)


def test_features_in_order_at_planned_times_and_speeds():
    f1, f2, f3, f4 = courses.profile4_like_features()
    assert [f.name for f in (f1, f2, f3, f4)] == ["first bump", "broad bump", "small bumps", "last bump"]
    # 1. first bump at low speed (CoM over its crest at 7 s)
    assert f1.centre == pytest.approx(0.5 * A * 7.0**2)
    assert f1.speed < 3.0
    # 2. broad bump, base ~ ground segment, met at 10 mph
    assert f2.centre == pytest.approx((10 * MPH) ** 2 / (2 * A))
    assert 4.0 <= f2.end - f2.start <= 5.0
    # 3. small bumps between 15 and 20 s at ~15 mph, spaced below the roadwheel spacing
    first_centre = f3.start + (f3.end - f3.start - (f3.count - 1) * f3.spacing) / 2
    assert first_centre == pytest.approx(0.5 * A * 15.0**2)
    assert first_centre + (f3.count - 1) * f3.spacing <= 0.5 * A * 20.0**2
    assert first_centre + f3.count * f3.spacing > 0.5 * A * 20.0**2  # fills the window
    assert 12.0 <= f3.speed / MPH <= 17.0
    assert f3.spacing < 0.72  # below the M1A1 roadwheel spacing: the track bridges
    # 4. last broad steep bump at 20 mph
    assert f4.centre == pytest.approx((20 * MPH) ** 2 / (2 * A))
    assert f4.height / f4.ramp >= 0.25
    assert all(b.start > a.end for a, b in zip((f1, f2, f3), (f2, f3, f4)))


def test_terrain_matches_the_features():
    t = courses.profile4_like()
    feats = courses.profile4_like_features()
    for f in feats:
        assert t.height(f.start) == 0.0 and t.height(f.end) == 0.0
    f1, f2, f3, f4 = feats
    for f in (f1, f2):
        assert t.height(f.centre) == pytest.approx(f.height, abs=1e-12)
        s = np.linspace(f.start, f.end, 201)
        exact = 0.5 * f.height * (1 - np.cos(2 * np.pi * (s - f.start) / (f.end - f.start)))
        assert np.max(np.abs(t.height(s) - exact)) < 2e-3  # sampling error of the cosine
    base = (f3.end - f3.start) - (f3.count - 1) * f3.spacing
    centres = f3.start + base / 2 + f3.spacing * np.arange(f3.count)
    np.testing.assert_allclose(t.height(centres), f3.height, atol=1e-12)
    np.testing.assert_array_equal(t.height(centres + f3.spacing / 2)[:-1], 0.0)  # flat gaps
    assert t.height(f4.centre) == pytest.approx(f4.height)
    assert t.slope(f4.start + 0.5 * f4.ramp) == pytest.approx(f4.height / f4.ramp)
    # flat elsewhere
    assert t.height(0.0) == 0.0 and t.height(0.5 * (f2.end + f3.start)) == 0.0
    assert t.z.max() == pytest.approx(f4.height) and t.z.min() == 0.0


def test_readme_documents_the_positions():
    text = (COURSES / "README.md").read_text()
    for f in courses.profile4_like_features():
        assert f"{f.start:.3f} - {f.end:.3f}" in text, f.name
        assert f"{f.time:.2f}" in text


def test_committed_csv_equals_generator(tmp_path):
    committed = Terrain.from_csv(COURSES / "profile4_like.csv")
    generated = courses.profile4_like()
    assert committed.n_points == generated.n_points
    np.testing.assert_allclose(committed.x, generated.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(committed.z, generated.z, rtol=0, atol=1e-12)
    # the script writes the same file
    out = tmp_path / "p4.csv"
    subprocess.run([sys.executable, str(COURSES / "generate_profile4_like.py"), str(out)],
                   check=True, capture_output=True)
    assert Terrain.from_csv(out) == committed
    assert courses.get_course("profile4_like") == generated


def test_profile4_options_move_features_and_bad_inputs_are_named():
    moved = courses.profile4_like_features(accel=0.4)
    assert moved[1].centre == pytest.approx((10 * MPH) ** 2 / (2 * 0.4))
    assert courses.profile4_like_features(x_start=5.0)[0].centre == pytest.approx(5.0 + 0.5 * A * 49)
    with pytest.raises(ValueError, match=r"accel must be > 0, got -1\.0"):
        courses.profile4_like(accel=-1.0)
    with pytest.raises(ValueError, match=r"small_bump_spacing must exceed small_bump_base = 0\.3.*got 0\.2"):
        courses.profile4_like(small_bump_spacing=0.2)
    with pytest.raises(ValueError, match="overlap"):
        courses.profile4_like(first_bump_time=12.0)
    with pytest.raises(ValueError, match=r"first_bump_time = 1\.0 s"):
        courses.profile4_like(first_bump_time=1.0)
    with pytest.raises(ValueError, match=r"last_bump_height must be > 0, got 0"):
        courses.profile4_like(last_bump_height=0)
    with pytest.raises(ValueError, match=r"small_bumps_window must have t_end > t_begin"):
        courses.profile4_like(small_bumps_window=(20.0, 15.0))
    with pytest.raises(ValueError, match=r"dx must be > 0, got 0\.0"):
        courses.profile4_like(dx=0.0)


# ------------------------------------------------------------------ half-rounds


@pytest.mark.parametrize("h_in", [2, 10, 30])
def test_half_round_geometry(h_in):
    h = h_in * courses.INCH
    t = courses.half_round_bumps([h], [12.0], base=0.1)
    assert t.z.max() == 0.1 + h
    assert t.height(12.0) == pytest.approx(0.1 + h, abs=1e-15)
    assert t.x[-1] - t.x[0] == pytest.approx(2 * h, rel=1e-12)
    assert t.height(12.0 - h) == 0.1 and t.height(12.0 + h) == 0.1
    np.testing.assert_allclose((t.x - 12.0) ** 2 + (t.z - 0.1) ** 2, h * h, rtol=1e-12)
    assert t.piece_slope[1] > 10.0 and t.piece_slope[-2] < -10.0  # steep flanks
    assert t.height(11.0) == 0.1 and t.height(13.0) == 0.1


def test_half_round_train_and_errors():
    t = courses.half_round_bumps([0.1, 0.3], [5.0, 6.0], segments=8)
    assert t.height(5.0) == pytest.approx(0.1) and t.height(6.0) == pytest.approx(0.3)
    assert t.height(5.35) == 0.0
    assert t.n_points == 18
    with pytest.raises(ValueError, match=r"positions\[1\] = 5\.3.*overlaps"):
        courses.half_round_bumps([0.1, 0.3], [5.0, 5.3])
    with pytest.raises(ValueError, match=r"heights\[0\] must be > 0, got -0\.1"):
        courses.half_round_bumps([-0.1], [5.0])
    with pytest.raises(ValueError, match="same length"):
        courses.half_round_bumps([0.1, 0.2], [5.0])
    with pytest.raises(ValueError, match="segments must be an even integer >= 4, got 7"):
        courses.half_round_bumps([0.1], [5.0], segments=7)
    with pytest.raises(ValueError, match=r"positions\[0\] must be a number, got 'a'"):
        courses.half_round_bumps([0.1], ["a"])


# ------------------------------------------------------------------ trapezoid


def test_trapezoid_bump():
    t = courses.trapezoid_bump(10.0, 0.3, 1.0, 2.0)
    assert t == Terrain.trapezoid(10.0, 0.3, 1.0, 2.0)
    assert t.height(12.0) == pytest.approx(0.3) and t.height(14.0) == 0.0
    with pytest.raises(ValueError, match="height must be nonzero, got 0"):
        courses.trapezoid_bump(10.0, 0, 1.0, 2.0)
    with pytest.raises(ValueError, match="ramp_length"):
        courses.trapezoid_bump(10.0, 0.3, -1.0, 2.0)


# ------------------------------------------------------------------ random


def _detrended_rms(x: np.ndarray, z: np.ndarray) -> tuple[float, np.ndarray]:
    coef = np.polyfit(x, z, 1)
    r = z - np.polyval(coef, x)
    return math.sqrt(float(np.mean(r * r))), coef


@pytest.mark.parametrize("psd", ["exponential", "gaussian", "power"])
def test_random_profile_rms_exact_and_reproducible(psd):
    t = courses.random_profile(0.0254, 150.0, seed=7, psd=psd)
    rms, coef = _detrended_rms(t.x, t.z)
    assert abs(rms - 0.0254) <= 1e-12 * 0.0254
    assert abs(coef[0]) < 1e-12 and abs(coef[1]) < 1e-12  # already detrended
    assert math.sqrt(float(np.mean(t.z**2))) == pytest.approx(0.0254, rel=1e-12)
    again = courses.random_profile(0.0254, 150.0, seed=7, psd=psd)
    assert again == t
    other = courses.random_profile(0.0254, 150.0, seed=8, psd=psd)
    assert not np.array_equal(other.z, t.z)
    np.testing.assert_allclose(np.diff(t.x), 0.05, atol=1e-9)
    assert t.x[0] == 0.0 and t.x[-1] == pytest.approx(150.0)


def test_random_profile_correlation_length():
    lc, dx = 1.0, 0.05
    t = courses.random_profile(0.02, 3000.0, seed=1, correlation_length=lc, dx=dx)
    z = t.z
    lag = int(round(lc / dx))
    rho = float(np.mean(z[:-lag] * z[lag:]) / np.mean(z * z))
    assert rho == pytest.approx(math.exp(-1.0), abs=0.08)  # exponential autocorrelation
    short = courses.random_profile(0.02, 3000.0, seed=1, correlation_length=0.2, dx=dx)
    rho_short = float(np.mean(short.z[:-lag] * short.z[lag:]) / np.mean(short.z**2))
    assert rho_short < 0.1


def test_random_profile_bad_inputs():
    with pytest.raises(ValueError, match=r"rms must be > 0, got 0\.0"):
        courses.random_profile(0.0, 100.0, 1)
    with pytest.raises(ValueError, match=r"seed must be an integer >= 0, got -1"):
        courses.random_profile(0.02, 100.0, -1)
    with pytest.raises(ValueError, match=r"seed must be an integer >= 0, got 1\.5"):
        courses.random_profile(0.02, 100.0, 1.5)
    with pytest.raises(ValueError, match=r"psd must be one of .* got 'pink'"):
        courses.random_profile(0.02, 100.0, 1, psd="pink")
    with pytest.raises(ValueError, match=r"length must exceed 20 dx"):
        courses.random_profile(0.02, 0.5, 1)
    with pytest.raises(ValueError, match=r"correlation_length must be > 0, got -2"):
        courses.random_profile(0.02, 100.0, 1, correlation_length=-2)
    with pytest.raises(ValueError, match=r"taper must be < length / 2"):
        courses.random_profile(0.02, 100.0, 1, taper=60.0)


# ------------------------------------------------------------------ CSV and registry


def test_csv_round_trip(tmp_path):
    t = courses.random_profile(0.03, 50.0, seed=3)
    path = tmp_path / "rough.csv"
    t.to_csv(path)
    assert courses.from_csv(path) == t
    assert courses.get_course(path) == t
    assert courses.get_course(str(path)) == t
    assert courses.from_csv("profile4_like.csv") == Terrain.from_csv(COURSES / "profile4_like.csv")
    header = [ln for ln in path.read_text().splitlines() if not ln.startswith("#")][0]
    assert header == "x,z"


def test_registry():
    assert set(courses.course_names()) == {"profile4_like", "flat", "trapezoid", "half_round", "random"}
    assert courses.get_course("flat") == Terrain.flat(0.0)
    assert courses.get_course("flat", height=0.5).height(3.0) == 0.5
    assert courses.get_course("Half-Round").z.max() == pytest.approx(8 * courses.INCH)
    hr = courses.get_course("half_round", heights=[0.3], positions=[7.0])
    assert hr.height(7.0) == pytest.approx(0.3)
    assert courses.get_course("trapezoid") == courses.trapezoid_bump(10.0, 0.3, 1.0, 2.0)
    r = courses.get_course("random", rms=0.05, seed=2)
    assert math.sqrt(float(np.mean(r.z**2))) == pytest.approx(0.05, rel=1e-12)
    with pytest.raises(ValueError, match="unknown course 'moon'"):
        courses.get_course("moon")
    with pytest.raises(ValueError, match=r"course 'flat': bad options \['slope'\]"):
        courses.get_course("flat", slope=1.0)
    with pytest.raises(ValueError, match="not used for a CSV course"):
        courses.get_course(COURSES / "profile4_like.csv", rms=1.0)
    with pytest.raises(ValueError, match="cannot read terrain file"):
        courses.get_course("missing_course.csv")
    with pytest.raises(ValueError, match="got 3"):
        courses.get_course(3)  # type: ignore[arg-type]
