"""Tests of exudyn_twt.terramechanics.soils: the Bekker / Janosi-Hanamoto law and the soil registry."""
from __future__ import annotations

import math

import numpy as np
import pytest

from exudyn_twt.terramechanics import soils
from exudyn_twt.terramechanics.soils import BekkerSoil, SoilLaw

WIDTH = 0.635  # m, the M1-type track width of the Wong example


def sand(**kw) -> BekkerSoil:
    """LETE-sand-like soil (n < 1, regularised) with explicit numbers."""
    args = dict(n=0.79, kc=102e3, kphi=5301e3, cohesion=1.3e3,
                friction_angle=math.radians(31.1), shear_modulus=0.012)
    args.update(kw)
    return BekkerSoil(**args)


def plain_bekker(soil: BekkerSoil, delta: float, width: float) -> float:
    """Independent scalar Bekker law (no regularisation)."""
    return (soil.kc / width + soil.kphi) * delta**soil.n if delta > 0 else 0.0


def central_fd(f, x: np.ndarray, h: float) -> np.ndarray:
    return (f(x + h) - f(x - h)) / (2.0 * h)


# --------------------------------------------------------------------- pressure
def test_is_a_soil_law():
    assert isinstance(sand(), SoilLaw)
    assert isinstance(soils.get("LETE sand"), SoilLaw)


@pytest.mark.parametrize("n", [0.13, 0.5, 0.79, 1.0, 1.1, 1.6])
def test_pressure_equals_bekker_above_onset(n):
    # Beyond delta_0 the law is plain Bekker: equal up to rounding (rtol 1e-13).
    s = sand(n=n)
    d = np.array([s.onset_sinkage, 0.005, 0.02, 0.1, 0.3])
    p, _ = s.pressure(d, WIDTH)
    ref = np.array([plain_bekker(s, v, WIDTH) for v in d])
    np.testing.assert_allclose(p, ref, rtol=1e-13)


@pytest.mark.parametrize("n", [0.13, 0.79, 1.0, 1.6])
def test_pressure_zero_without_contact(n):
    s = sand(n=n)
    p, dp = s.pressure(np.array([-1.0, -1e-9, 0.0]), WIDTH)
    assert np.all(p == 0.0) and np.all(dp == 0.0)


@pytest.mark.parametrize("n", [1.0, 1.1, 1.6])
def test_no_regularisation_for_n_at_least_one(n):
    # For n >= 1 the plain law is used below delta_0 too (exact up to rounding).
    s = sand(n=n)
    d = np.linspace(1e-5, s.onset_sinkage, 7)
    p, dp = s.pressure(d, WIDTH)
    k = s.kc / WIDTH + s.kphi
    np.testing.assert_allclose(p, k * d**n, rtol=1e-13)
    np.testing.assert_allclose(dp, n * k * d ** (n - 1), rtol=1e-13)


@pytest.mark.parametrize("n", [0.13, 0.5, 0.79])
def test_regularised_branch_is_c1_at_onset(n):
    # Value and slope of the quadratic at delta_0 must equal Bekker's: evaluate just
    # below delta_0 (eps = 1e-12 m, so the O(eps) change is < 1e-8 relative).
    s = sand(n=n)
    d0 = s.onset_sinkage
    eps = 1e-12
    p_lo, dp_lo = s.pressure(np.array([d0 - eps]), WIDTH)
    p0 = plain_bekker(s, d0, WIDTH)
    slope0 = n * p0 / d0
    assert p_lo[0] == pytest.approx(p0, rel=1e-8)
    assert dp_lo[0] == pytest.approx(slope0, rel=1e-8)
    # and the documented coefficients: slope at 0+ is (2 - n) P0 / d0
    _, dp_0 = s.pressure(np.array([1e-15]), WIDTH)
    assert dp_0[0] == pytest.approx((2 - n) * p0 / d0, rel=1e-9)


@pytest.mark.parametrize("n", [0.13, 0.5, 0.79])
def test_regularised_branch_is_increasing_and_bounded(n):
    s = sand(n=n)
    d = np.linspace(1e-9, s.onset_sinkage, 201)
    p, dp = s.pressure(d, WIDTH)
    assert np.all(dp > 0.0)
    assert np.all(np.diff(p) > 0.0)
    assert p[-1] == pytest.approx(plain_bekker(s, s.onset_sinkage, WIDTH), rel=1e-12)


@pytest.mark.parametrize("n", [0.13, 0.79, 1.0, 1.1, 1.6])
def test_pressure_slope_vs_finite_differences(n):
    # Central differences with h = 1e-9 m: truncation O(h^2 p''') and, across the
    # C1 joint at delta_0, O(h * jump(p'')) ~ 1e-9/2e-3 relative; rounding
    # ~ 1e-16 p / h ~ 1e-7 relative. Tolerance rtol 2e-5.
    s = sand(n=n)
    d0 = s.onset_sinkage
    d = np.array([1e-5, 0.3 * d0, 0.9 * d0, d0 - 3e-10, d0, d0 + 3e-10, 1.5 * d0,
                  0.01, 0.05, 0.2])
    _, dp = s.pressure(d, WIDTH)
    fd = central_fd(lambda x: s.pressure(x, WIDTH)[0], d, 1e-9)
    np.testing.assert_allclose(dp, fd, rtol=2e-5)


def test_pressure_width_dependence_and_broadcast_shape():
    s = sand()
    d = np.full((2, 3), 0.05)
    p1, _ = s.pressure(d, 0.5)
    p2, _ = s.pressure(d, 1.0)
    assert p1.shape == (2, 3)
    # (kc/b + kphi) ratio, exact up to rounding
    np.testing.assert_allclose(p1 / p2, (s.kc / 0.5 + s.kphi) / (s.kc + s.kphi), rtol=1e-14)


def test_pressure_propagates_nan():
    p, dp = sand().pressure(np.array([np.nan, 0.01]), WIDTH)
    assert np.isnan(p[0]) and np.isnan(dp[0]) and p[1] > 0


@pytest.mark.parametrize("width", [0.0, -1.0, np.nan, np.inf, "wide"])
def test_bad_width(width):
    with pytest.raises(ValueError, match="width"):
        sand().pressure(np.array([0.01]), width)


# ------------------------------------------------------------------------ shear
def shear_reference(s: BekkerSoil, p: float, j: float, d: float) -> float:
    """Independent scalar Janosi-Hanamoto law with the smoothstep cohesion ramp."""
    x = min(max(d / s.onset_sinkage, 0.0), 1.0)
    h = 3 * x * x - 2 * x**3
    j = float(j)
    sg = (j > 0) - (j < 0)
    return -sg * (s.cohesion * h + p * math.tan(s.friction_angle)) * (
        1 - math.exp(-abs(j) / s.shear_modulus))


GRID_P = np.array([0.0, 1e3, 5e4, 3e5])
GRID_J = np.array([-0.2, -0.01, -1e-4, 0.0, 1e-4, 0.003, 0.05])
GRID_D = np.array([-1e-3, 0.0, 1e-4, 1e-3, 1.999e-3, 2e-3, 2.001e-3, 0.05])


def test_shear_stress_vs_independent_formula():
    # Same formula written independently with scalar math: rtol 1e-12.
    s = sand()
    P, J, D = np.meshgrid(GRID_P, GRID_J, GRID_D, indexing="ij")
    tau = s.shear_stress(P, J, D)[0]
    ref = np.vectorize(lambda p, j, d: shear_reference(s, p, j, d))(P, J, D)
    np.testing.assert_allclose(tau, ref, rtol=1e-12, atol=1e-9)


def test_shear_opposes_shear_displacement():
    s = sand()
    tau = s.shear_stress(np.array([1e4, 1e4]), np.array([0.01, -0.01]), np.array([0.05, 0.05]))[0]
    assert tau[0] < 0 < tau[1]
    assert tau[0] == -tau[1]


def test_shear_saturates_at_mohr_coulomb():
    # |j| >> K: tau -> -(c + p tan phi) (exp(-100) negligible)
    s = sand()
    tau = s.shear_stress(np.array([2e4]), np.array([100 * s.shear_modulus]), np.array([0.05]))[0]
    assert tau[0] == pytest.approx(-(s.cohesion + 2e4 * math.tan(s.friction_angle)), rel=1e-14)


def test_shear_derivatives_vs_finite_differences():
    # Central differences: h_p = 1 Pa (tau is linear in p: exact up to rounding),
    # h_j = 1e-9 m (K = 0.012 m: truncation ~ (h/K)^2, and at j = 0 the one-sided
    # curvature gives an error h/(2K) ~ 4e-8 relative), h_d = 1e-9 m (ramp length
    # 2e-3 m). Tolerance rtol 1e-5 plus atol 1e-6 of the stress scale for zeros.
    s = sand()
    P, J, D = np.meshgrid(GRID_P, GRID_J, GRID_D, indexing="ij")
    _, dtp, dtj, dtd = s.shear_stress(P, J, D)
    f = lambda p, j, d: s.shear_stress(p, j, d)[0]  # noqa: E731
    fd_p = (f(P + 1.0, J, D) - f(P - 1.0, J, D)) / 2.0
    fd_j = (f(P, J + 1e-9, D) - f(P, J - 1e-9, D)) / 2e-9
    fd_d = (f(P, J, D + 1e-9) - f(P, J, D - 1e-9)) / 2e-9
    np.testing.assert_allclose(dtp, fd_p, rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(dtj, fd_j, rtol=1e-5, atol=1e-6 * 3e5 / s.shear_modulus)
    np.testing.assert_allclose(dtd, fd_d, rtol=1e-5, atol=1e-6 * s.cohesion / s.onset_sinkage)


def test_shear_slope_at_zero_displacement_is_strength_over_k():
    s = sand()
    p, d = np.array([5e4]), np.array([0.05])
    _, _, dtj, _ = s.shear_stress(p, np.array([0.0]), d)
    strength = s.cohesion + 5e4 * math.tan(s.friction_angle)
    assert dtj[0] == pytest.approx(-strength / s.shear_modulus, rel=1e-14)


def test_cohesion_ramp_is_continuous_at_onset_and_at_contact():
    # tau is C0 in sinkage at 0 and at delta_0 (the ramp is smoothstep: C1 too).
    s = sand(friction_angle=0.0)  # cohesion only
    j = np.array([0.05])
    eps = 1e-12
    t = lambda d: s.shear_stress(np.array([0.0]), j, np.array([d]))  # noqa: E731
    assert abs(t(eps)[0][0]) < 1e-6
    assert t(-eps)[0][0] == 0.0
    d0 = s.onset_sinkage
    assert t(d0 - eps)[0][0] == pytest.approx(t(d0 + eps)[0][0], rel=1e-8)
    # the ramp slope vanishes at delta_0 from below (scale c/delta_0 = 6.5e5 Pa/m)
    assert abs(t(d0 - eps)[3][0]) < 1e-6 * s.cohesion / d0 and t(d0 + eps)[3][0] == 0.0


def test_shear_broadcasts():
    s = sand()
    out = s.shear_stress(np.ones((3, 1)) * 1e4, np.linspace(-0.01, 0.01, 4), 0.05)
    assert all(a.shape == (3, 4) for a in out)


# ------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "key, value",
    [("n", 0.0), ("n", -0.5), ("kc", -1.0), ("kphi", -1.0), ("cohesion", -1.0),
     ("friction_angle", -0.1), ("friction_angle", math.pi / 2), ("shear_modulus", 0.0),
     ("onset_sinkage", 0.0), ("onset_sinkage", -1e-3), ("n", math.nan),
     ("kphi", math.inf), ("cohesion", "soft")],
)
def test_bad_parameter_names_key_and_value(key, value):
    with pytest.raises(ValueError) as err:
        sand(**{key: value})
    assert key in str(err.value) and repr(value) in str(err.value)


def test_kc_and_kphi_not_both_zero():
    with pytest.raises(ValueError, match="kc and kphi"):
        sand(kc=0.0, kphi=0.0)
    sand(kc=0.0)  # one of them zero is fine
    sand(kphi=0.0)


def test_uncertain_must_name_parameters():
    with pytest.raises(ValueError, match="'K'"):
        sand(uncertain=("K",))
    assert sand(uncertain=["shear_modulus"]).uncertain == ("shear_modulus",)


def test_with_onset_returns_validated_copy():
    s = sand()
    s2 = s.with_onset(5e-3)
    assert s2.onset_sinkage == 5e-3 and s.onset_sinkage == 2e-3
    assert s2.kphi == s.kphi and s2.name == s.name     # (not a shipped soil's name)
    with pytest.raises(ValueError, match="onset_sinkage"):
        s.with_onset(0.0)
    with pytest.raises(Exception):
        s.n = 2.0  # frozen


def test_scaled_multiplies_and_names_the_change():
    lete = soils.get("LETE sand")
    soft = lete.scaled(kphi=0.5, cohesion=2)
    assert soft.kphi == 0.5 * lete.kphi and soft.cohesion == 2 * lete.cohesion and soft.n == lete.n
    assert soft.name == "LETE sand (kphi x 0.5, cohesion x 2)"
    assert lete.scaled(kc=1.5, name="my sand").name == "my sand"
    assert lete.scaled(unload_Au=2).unload_Au == 2 * lete.unload_Au
    with pytest.raises(ValueError, match="'kphii'.*known: n, kc, kphi"):
        lete.scaled(kphii=2)
    with pytest.raises(ValueError, match="factor for kc must be a finite number >= 0, got -1"):
        lete.scaled(kc=-1)
    with pytest.raises(ValueError, match="n must be > 0"):
        lete.scaled(n=0)
    with pytest.raises(ValueError, match="has no unload_k0"):
        sand().scaled(unload_k0=2)


def test_a_changed_shipped_soil_does_not_keep_the_shipped_name():
    import dataclasses
    lete = soils.get("LETE sand")
    assert dataclasses.replace(lete, kphi=1.1 * lete.kphi).name == "LETE sand (modified)"
    assert dataclasses.replace(lete, unload_k0=None, unload_Au=None).name == "LETE sand (modified)"
    assert lete.with_onset(5e-3).name == "LETE sand (modified)"
    assert sand(name="lete_sand").name == "LETE sand (modified)"     # as get() matches names
    assert dataclasses.replace(lete).name == "LETE sand"               # the same numbers: the same soil
    assert dataclasses.replace(lete, source="my notes").name == "LETE sand"
    assert sand(name="my sand").name == "my sand" and sand().name == "custom"
    assert soils.get("LETE sand").name == "LETE sand"


def test_onset_changes_only_the_first_millimetres():
    # Smaller delta_0 moves the regularised law towards Bekker; beyond delta_0 equal.
    s = soils.get("LETE sand")
    d = np.array([5e-4, 1.5e-3, 3e-3, 0.01])
    p_big = s.pressure(d, WIDTH)[0]
    p_small = s.with_onset(1e-4).pressure(d, WIDTH)[0]
    ref = np.array([plain_bekker(s, v, WIDTH) for v in d])
    np.testing.assert_allclose(p_small, ref, rtol=1e-13)
    np.testing.assert_allclose(p_big[2:], ref[2:], rtol=1e-13)
    assert np.all(np.abs(p_big[:2] - ref[:2]) > 0)


# --------------------------------------------------------------------- registry
SPEC_TABLE = {
    # name: n, kc, kphi, c, phi_deg, K
    "LETE sand": (0.79, 102e3, 5301e3, 1.3e3, 31.1, 0.012),
    "dry sand": (1.1, 0.99e3, 1528.43e3, 1.04e3, 28.0, 0.025),
    "sandy loam": (0.7, 5.27e3, 1515.04e3, 1.72e3, 29.0, 0.025),
    "clayey soil": (0.5, 13.19e3, 692.15e3, 4.14e3, 13.0, 0.006),
    "heavy clay": (0.13, 12.70e3, 1555.95e3, 68.95e3, 34.0, 0.01),
    "snow": (1.6, 4.37e3, 196.72e3, 1.03e3, 19.7, 0.04),
}


def test_registry_names():
    assert sorted(soils.names()) == sorted([*SPEC_TABLE, "LETE sand (Reece)"])


@pytest.mark.parametrize("name", list(SPEC_TABLE))
def test_registry_values_match_spec_table(name):
    n, kc, kphi, c, phi, K = SPEC_TABLE[name]
    s = soils.get(name)
    assert s.name == name
    assert (s.n, s.kc, s.kphi, s.cohesion, s.shear_modulus) == pytest.approx(
        (n, kc, kphi, c, K), rel=1e-12)
    assert s.friction_angle == pytest.approx(math.radians(phi), rel=1e-12)
    assert s.friction_angle_deg == pytest.approx(phi, rel=1e-12)
    assert "Wong" in s.source
    assert s.onset_sinkage == 2e-3


@pytest.mark.parametrize("name", list(SPEC_TABLE))
def test_registry_marks_uncertain_shear_modulus(name):
    s = soils.get(name)
    assert ("shear_modulus" in s.uncertain) == (name != "LETE sand")
    if name == "LETE sand":
        assert "Chrono" in s.source


@pytest.mark.parametrize("alias", ["LETE sand", "lete_sand", "lete-sand", "LETE SAND",
                                   "  Lete  Sand ", "letesand"])
def test_registry_is_case_and_separator_insensitive(alias):
    assert soils.get(alias) == soils.get("LETE sand")


def test_unknown_soil_lists_known_names():
    with pytest.raises(ValueError) as err:
        soils.get("moon dust")
    msg = str(err.value)
    assert "moon dust" in msg
    for name in SPEC_TABLE:
        assert name in msg


def test_get_rejects_non_string():
    with pytest.raises(TypeError):
        soils.get(3)


GOOD = """name = "test soil"
n = 0.8
kc = 1.0e3
kphi = 1.0e6
cohesion = 1.0e3
friction_angle_deg = 30.0
shear_modulus = 0.02
source = "made up"
uncertain = ["kc", "friction_angle_deg"]
"""


def test_load_user_file(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text(GOOD + "onset_sinkage = 0.001\n")
    s = soils.load(f)
    assert s.name == "test soil" and s.onset_sinkage == 1e-3
    assert s.friction_angle == pytest.approx(math.pi / 6, rel=1e-14)
    assert s.uncertain == ("kc", "friction_angle")


def test_load_friction_angle_in_radians(tmp_path):
    f = tmp_path / "rad.toml"
    f.write_text(GOOD.replace("friction_angle_deg = 30.0", "friction_angle = 0.5"))
    assert soils.load(f).friction_angle == 0.5


@pytest.mark.parametrize(
    "edit, key, value",
    [
        (("n = 0.8", "n = -0.8"), "'n'", "-0.8"),
        (("kc = 1.0e3", 'kc = "soft"'), "'kc'", "soft"),
        (("shear_modulus = 0.02", "shear_modulus = 0.0"), "shear_modulus", "0.0"),
        (("friction_angle_deg = 30.0", "friction_angle_deg = 95.0"), "friction_angle_deg", "95.0"),
        (("cohesion = 1.0e3", "cohesion = nan"), "'cohesion'", "nan"),
        (("cohesion = 1.0e3", "cohesionn = 1.0e3"), "cohesionn", "1000.0"),
        (("cohesion = 1.0e3\n", ""), "'cohesion'", "missing"),
        (('uncertain = ["kc", "friction_angle_deg"]', 'uncertain = ["K"]'), "uncertain", "'K'"),
        (("uncertain", "uncertain = 3 #"), "uncertain", "3"),
        (("friction_angle_deg = 30.0", "friction_angle_deg = 30.0\nfriction_angle = 0.5"),
         "friction_angle", "exactly one"),
        (("n = 0.8", "n = = 0.8"), "TOML", "line"),
        (("name = \"test soil\"", "name = 5"), "'name'", "5"),
    ],
)
def test_bad_file_errors_name_file_key_and_value(tmp_path, edit, key, value):
    f = tmp_path / "broken_soil.toml"
    text = GOOD.replace(*edit)
    assert text != GOOD
    f.write_text(text)
    with pytest.raises(ValueError) as err:
        soils.load(f)
    msg = str(err.value)
    assert "broken_soil.toml" in msg and key in msg and value in msg


def test_missing_file_is_value_error(tmp_path):
    with pytest.raises(ValueError, match="nofile.toml"):
        soils.load(tmp_path / "nofile.toml")


def test_registry_reads_models_dir_and_detects_clashes(tmp_path, monkeypatch):
    (tmp_path / "soils").mkdir()
    (tmp_path / "soils" / "a.toml").write_text(GOOD)
    monkeypatch.setenv("EXUDYN_TWT_MODELS", str(tmp_path))
    assert soils.names() == ["test soil"]
    assert soils.get("Test_Soil").kphi == 1e6
    assert soils.get("a").name == "test soil"  # the file stem works too
    (tmp_path / "soils" / "b.toml").write_text(GOOD.replace("test soil", "TEST-SOIL"))
    with pytest.raises(ValueError) as err:
        soils.get("test soil")
    assert "a.toml" in str(err.value) and "b.toml" in str(err.value)
