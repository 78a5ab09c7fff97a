"""Janosi-Hanamoto shear along the resultant slip (`_soil_laws.resultant_shear`, spec three-d.md
Sec. 3): the closed form, finite-difference derivatives, the magnitude is the scalar law of |j|,
the direction opposes j, a turning track loses longitudinal traction, and at jy = 0 it is the
longitudinal law (`janosi_hanamoto`) bitwise; the law objects' `resultant_shear_stress` too."""
import math

import numpy as np
import pytest

from exudyn_twt.terramechanics import _soil_laws as laws
from exudyn_twt.terramechanics import soils

C, TAN_PHI, K, D0 = 1.3e3, math.tan(math.radians(31.1)), 0.012, 2e-3      # LETE sand
INV_K = 1.0 / K


def _random_inputs(rng, n, *, scale=K):
    p = rng.uniform(0.0, 2e5, n)
    jx = rng.standard_normal(n) * scale * 10.0 ** rng.uniform(-3, 1.5, n)
    jy = rng.standard_normal(n) * scale * 10.0 ** rng.uniform(-3, 1.5, n)
    z = rng.uniform(-1e-3, 3e-2, n)
    return p, jx, jy, z


def _closed_form(p, jx, jy, z):
    """The law written out with numpy, independently of the compiled functions."""
    x = np.clip(z / D0, 0.0, 1.0)
    strength = C * (3.0 * x ** 2 - 2.0 * x ** 3) + p * TAN_PHI
    r = np.sqrt(jx ** 2 + jy ** 2)
    mag = strength * -np.expm1(-r / K)
    return -mag * jx / r, -mag * jy / r


def test_the_closed_form_at_random_points():
    # independent evaluation: a few roundings apart (sqrt, cube of the ramp), so 1e-13 relative
    # to the local stress scale |tau| (the law is smooth away from j = 0; points have |j|/K >= 1e-4)
    p, jx, jy, z = _random_inputs(np.random.default_rng(1), 2000)
    out = laws.resultant_shear_array(p, jx, jy, z, C, TAN_PHI, INV_K, D0)
    tx, ty = _closed_form(p, jx, jy, z)
    scale = np.hypot(tx, ty) + 1e-300
    assert np.max(np.abs(out[0] - tx) / scale) < 1e-13
    assert np.max(np.abs(out[1] - ty) / scale) < 1e-13


def _fd(f, args, k, h):
    a = list(args)
    a[k] = args[k] + h
    up = np.array(f(*a))
    a[k] = args[k] - h
    down = np.array(f(*a))
    return (up - down) / (2.0 * h)


def test_derivatives_against_central_differences():
    """Central differences with step h = 1e-6 K in j (truncation (h/K)^2 ~ 1e-12, rounding
    eps K/h ~ 1e-10, both relative to the stiffness scale (c + p tan phi)/K), h = 1 Pa in p (the
    law is linear in p: exact up to rounding) and h = 1e-8 m in z (inside the ramp, truncation
    (h/d0)^2 ~ 2.5e-11): agreement to 1e-7 of the scale."""
    rng = np.random.default_rng(2)
    law = lambda *a: laws.resultant_shear(*a, C, TAN_PHI, INV_K, D0)   # noqa: E731
    worst = 0.0
    for _ in range(300):
        p, jx, jy, z = float(rng.uniform(1e3, 2e5)), *(rng.standard_normal(2) * K * 10.0 ** rng.uniform(-2, 1)), \
            float(rng.uniform(1e-5, D0 - 1e-5) if rng.random() < 0.5 else rng.uniform(D0, 0.05))
        args = (p, float(jx), float(jy), z)
        v = law(*args)
        stiff = (C + p * TAN_PHI) / K
        checks = ((0, 1.0, (v[2], v[3]), 1.0), (1, 1e-6 * K, (v[4], v[6]), stiff),
                  (2, 1e-6 * K, (v[5], v[7]), stiff), (3, 1e-8, (v[8], v[9]), C / D0 + stiff * 1e-3))
        for k, h, (ax, ay), scale in checks:
            fd = _fd(law, args, k, h)[:2]
            err = max(abs(fd[0] - ax), abs(fd[1] - ay)) / scale
            worst = max(worst, err)
            assert err < 1e-7, (args, k, fd, ax, ay)
    assert worst < 1e-7


def test_the_jacobian_at_and_near_zero_is_the_isotropic_limit():
    p, z = 5e4, 0.01
    s = C + p * TAN_PHI
    v = laws.resultant_shear(p, 0.0, 0.0, z, C, TAN_PHI, INV_K, D0)
    assert v[0] == 0.0 and v[1] == 0.0
    assert v[4] == pytest.approx(-s / K, rel=1e-15) and v[7] == pytest.approx(-s / K, rel=1e-15)
    assert v[5] == 0.0 and v[6] == 0.0
    # the series and the division meet at |j|/K = RESULTANT_SERIES_X: the tangential stiffness
    # B (dtau_y/djy at jy = 0) on either side of it agrees to a few eps
    x0 = laws.RESULTANT_SERIES_X
    below = laws.resultant_shear(p, x0 * K * (1 - 1e-12), 0.0, z, C, TAN_PHI, INV_K, D0)[7]
    above = laws.resultant_shear(p, x0 * K * (1 + 1e-12), 0.0, z, C, TAN_PHI, INV_K, D0)[7]
    exact = -s * -math.expm1(-x0) / (x0 * K)
    assert abs(below - exact) / abs(exact) < 4e-16 * 4 and abs(above - exact) / abs(exact) < 4e-16 * 4
    # central difference across j = 0 (tau is C1 there; its error is h/(2K) relative)
    h = 1e-6 * K
    for jdir in ((1.0, 0.0), (0.6, 0.8)):
        fdx = (laws.resultant_shear(p, h * jdir[0], h * jdir[1], z, C, TAN_PHI, INV_K, D0)[0]
               - laws.resultant_shear(p, -h * jdir[0], -h * jdir[1], z, C, TAN_PHI, INV_K, D0)[0]) / (2 * h)
        assert fdx == pytest.approx(jdir[0] * -s / K, rel=1e-6, abs=1e-6 * s / K)


def test_the_magnitude_is_the_scalar_law_of_the_resultant_and_the_direction_opposes_j():
    p, jx, jy, z = _random_inputs(np.random.default_rng(3), 2000)
    out = laws.resultant_shear_array(p, jx, jy, z, C, TAN_PHI, INV_K, D0)
    r = np.hypot(jx, jy)
    scalar = laws.shear_array(p, r, z, C, TAN_PHI, INV_K, D0)[0]
    mag = np.hypot(out[0], out[1])
    # |tau| = |janosi(|j|)| up to the two roundings of the direction and of hypot (4 eps)
    assert np.allclose(mag, -scalar, rtol=4 * np.finfo(float).eps, atol=0.0)
    # anti-parallel: tau . j = -|tau| |j|, and tau x j = 0, to the roundings of the direction,
    # of the products and of the two hypots (measured 2 eps and 0.9 eps; bound 4 eps)
    strong = mag > 0.0
    dot = (out[0] * jx + out[1] * jy)[strong] / (mag * r)[strong]
    cross = (out[0] * jy - out[1] * jx)[strong] / (mag * r)[strong]
    eps4 = 4 * np.finfo(float).eps
    assert np.allclose(dot, -1.0, rtol=0.0, atol=eps4) and np.max(np.abs(cross)) < eps4


def test_a_turning_track_loses_longitudinal_traction():
    """The coupling the spec asks for: at the same j_x a lateral slip lowers |tau_x|, and the
    two directions are not added independently (|tau| never exceeds the scalar law of |j|)."""
    p, z = 8e4, 0.02
    for jx in (0.2 * K, K, 5 * K):
        tx0 = laws.resultant_shear(p, jx, 0.0, z, C, TAN_PHI, INV_K, D0)[0]
        prev = abs(tx0)
        for jy in (0.1 * K, 0.5 * K, 2 * K, 10 * K):
            tx = laws.resultant_shear(p, jx, jy, z, C, TAN_PHI, INV_K, D0)[0]
            assert abs(tx) < prev
            prev = abs(tx)
    # the full mobilisation is shared: at |j| >> K the stress is the friction limit, tilted
    tx, ty = laws.resultant_shear(p, 30 * K, 40 * K, z, C, TAN_PHI, INV_K, D0)[:2]
    limit = C + p * TAN_PHI
    assert tx == pytest.approx(-0.6 * limit, rel=1e-12) and ty == pytest.approx(-0.8 * limit, rel=1e-12)


def _bitwise_inputs():
    rng = np.random.default_rng(4)
    n = 5000
    p, jx, _, z = _random_inputs(rng, n)
    jx = np.concatenate([jx, [0.0, -0.0, 5e-324, -5e-324, 1e-310, -1e-300, 1e-200, 3e-20, -1e-9, 1e-7,
                              K * laws.RESULTANT_SERIES_X, 1e3, -1e5]])
    m = jx.size - n
    p = np.concatenate([p, np.linspace(0.0, 1e5, m)])
    z = np.concatenate([z, np.linspace(-1e-3, 0.01, m)])
    return p, jx, z


@pytest.mark.parametrize("jy0", [0.0, -0.0])
def test_at_zero_lateral_slip_it_is_the_longitudinal_law_bitwise(jy0):
    p, jx, z = _bitwise_inputs()
    jy = np.full_like(jx, jy0)
    out = laws.resultant_shear_array(p, jx, jy, z, C, TAN_PHI, INV_K, D0)
    tau, t_p, t_j, t_z = laws.shear_array(p, jx, z, C, TAN_PHI, INV_K, D0)
    for got, want in ((out[0], tau), (out[2], t_p), (out[4], t_j), (out[8], t_z)):
        assert np.array_equal(got, want)
    # and no lateral stress or coupling at jy = 0
    assert np.all(out[1] == 0.0) and np.all(out[3] == 0.0) and np.all(out[5] == 0.0) and np.all(out[9] == 0.0)


@pytest.mark.parametrize("name", ["LETE sand", "clayey soil", "LETE sand (Reece)"])
def test_the_law_objects_share_the_one_law(name):
    soil = soils.get(name)
    p, jx, z = _bitwise_inputs()
    res = soil.resultant_shear_stress(p, jx, 0.0, z)
    assert isinstance(res, soils.ResultantShear) and res.tau_x.shape == p.shape
    tau, t_p, t_j, t_z = soil.shear_stress(p, jx, z)
    assert np.array_equal(res.tau_x, tau) and np.array_equal(res.dtaux_dp, t_p)
    assert np.array_equal(res.dtaux_djx, t_j) and np.array_equal(res.dtaux_dsinkage, t_z)
    # a 2-D broadcast: the compiled law elementwise with the soil's constants
    jy = np.linspace(-0.05, 0.05, 7)[:, None]
    res = soil.resultant_shear_stress(4e4, jx[:5][None, :], jy, 0.01)
    assert res.tau_y.shape == (7, 5)
    want = laws.resultant_shear(4e4, float(jx[3]), float(jy[2, 0]), 0.01, soil.cohesion, math.tan(soil.friction_angle),
                                1.0 / soil.shear_modulus, soil.onset_sinkage)
    assert tuple(float(v[2, 3]) for v in res) == want


def test_nan_propagates():
    v = laws.resultant_shear(1e4, math.nan, 0.0, 0.01, C, TAN_PHI, INV_K, D0)
    assert all(math.isnan(x) for x in (v[0], v[4]))
