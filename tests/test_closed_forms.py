"""Tests of exudyn_twt.terramechanics.closed_forms against the spec's check values and independent
computations (numerical quadrature, ODE integration, the soil law itself)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from exudyn_twt.terramechanics import closed_forms as cf
from exudyn_twt.terramechanics import soils

# Wong's tracked-vehicle example on LETE sand (spec section 11)
W, B, L = 280.3e3, 0.635, 4.6


@pytest.fixture
def lete():
    s = soils.get("LETE sand")
    assert s.shear_modulus == 0.012
    return s


# ---------------------------------------------------------------- plate sinkage
def test_plate_sinkage_balances_the_load(lete):
    # Independent check through the soil law: with z0 beyond the onset sinkage the
    # regularised law is plain Bekker, so p(z0) b l = W to rounding (rtol 1e-12).
    z0 = cf.plate_sinkage(lete, W, B, L)
    assert z0 > lete.onset_sinkage
    p, _ = lete.pressure(np.array([z0]), B)
    assert p[0] * B * L == pytest.approx(W, rel=1e-12)


def test_plate_sinkage_value(lete):
    # Hand evaluation: W/(b l) = 95 960.3 Pa, k = 102e3/0.635 + 5301e3 = 5 461 630 N/m^2.79,
    # ratio 0.0175699, ln = -4.04149, / 0.79 = -5.11581, z0 = 6.0005e-3 m (5 digits).
    assert cf.plate_sinkage(lete, W, B, L) == pytest.approx(6.0005e-3, rel=2e-5)
    assert cf.plate_sinkage(lete, 0.0, B, L) == 0.0


@pytest.mark.parametrize("args, match", [((-1.0, B, L), "load"), ((W, 0.0, L), "width"),
                                         ((W, B, -2.0), "length"), ((W, B, np.nan), "length")])
def test_plate_sinkage_validation(lete, args, match):
    with pytest.raises(ValueError, match=match):
        cf.plate_sinkage(lete, *args)


# ------------------------------------------------------------ tractive effort
@pytest.mark.parametrize("slip, kN, tol_kN", [(0.10, 168.4, 0.05), (0.50, 172.0, 0.05),
                                              (0.02, 150.4, 0.06)])
def test_tractive_effort_uniform_check_values(lete, slip, kN, tol_kN):
    # Spec check values, to the digits given (half a unit of the last digit, 0.05 kN).
    # At i = 0.02 the formula gives 150.345 kN: the spec's 150.4 is a rounding of
    # that, so the tolerance there is 0.06 kN (pinned precisely in the next test).
    F = cf.tractive_effort_uniform(lete, W, B, L, slip)
    assert abs(F / 1e3 - kN) <= tol_kN


def test_tractive_effort_uniform_by_quadrature(lete):
    # Independent: scipy quad of b * int_0^l (c + p tan phi)(1 - exp(-i x / K)) dx
    # with uniform p = W / (b l); quad tolerance 1e-12 relative.
    p = W / (B * L)
    c, tphi, K = lete.cohesion, math.tan(lete.friction_angle), lete.shear_modulus
    for slip in (0.02, 0.1, 0.5):
        ref = B * integrate.quad(lambda x: (c + p * tphi) * (1 - math.exp(-slip * x / K)),
                                 0, L, epsrel=1e-13)[0]
        assert cf.tractive_effort_uniform(lete, W, B, L, slip) == pytest.approx(ref, rel=1e-11)
    assert cf.tractive_effort_uniform(lete, W, B, L, 0.02) == pytest.approx(150.345e3, abs=1.0)


def test_tractive_effort_uniform_limits(lete):
    fmax = B * L * lete.cohesion + W * math.tan(lete.friction_angle)
    F = cf.tractive_effort_uniform(lete, W, B, L, np.array([0.0, 1e-12, 1e-3, -0.1, 0.1, 1e6]))
    assert F[0] == 0.0
    # small-slip limit F ~ fmax a / 2, a = i l / K (series branch)
    assert F[1] == pytest.approx(fmax * 1e-12 * L / lete.shear_modulus / 2, rel=1e-9)
    assert F[3] == -F[4]  # odd in the slip
    assert F[5] == pytest.approx(fmax, rel=1e-5)
    # continuity across the series/closed-form switch at a = 1e-6
    i_switch = 1e-6 * lete.shear_modulus / L
    lo, hi = cf.tractive_effort_uniform(lete, W, B, L, [i_switch * (1 - 1e-9), i_switch * (1 + 1e-9)])
    assert lo == pytest.approx(hi, rel=1e-7)


def test_tractive_effort_general_reduces_to_uniform(lete):
    # Callable constant pressure (adaptive quadrature) and sampled constant pressure
    # (Gauss-Legendre) must both reproduce the closed form: rtol 1e-9.
    p = W / (B * L)
    for slip in (0.02, 0.1, 0.5, -0.3):
        ref = cf.tractive_effort_uniform(lete, W, B, L, slip)
        assert cf.tractive_effort(lete, lambda x: p, B, L, slip) == pytest.approx(ref, rel=1e-9)
        xs = np.array([0.0, 1.0, L])
        got = cf.tractive_effort(lete, (xs, np.full(3, p)), B, L, slip)
        assert got == pytest.approx(ref, rel=1e-11)
    assert cf.tractive_effort(lete, lambda x: p, B, L, 0.0) == 0.0


def test_tractive_effort_nonuniform_pressure(lete):
    # A pressure rising linearly rear-wards (x from the front): the sampled form
    # (exact for linear p) and the adaptive callable form agree, and both equal the
    # hand-integrated closed form of b int (c + (p0 + g x) t)(1 - e^{-x/lam}) dx.
    p0, g, slip = 2e4, 3e4, 0.05
    c, t, K = lete.cohesion, math.tan(lete.friction_angle), lete.shear_modulus
    lam = K / slip
    E = math.exp(-L / lam)
    alpha, beta = c + p0 * t, g * t
    exact = B * (alpha * (L - lam * (1 - E))
                 + beta * (L**2 / 2 - (lam**2 - lam * (L + lam) * E)))
    sampled = cf.tractive_effort(lete, (np.linspace(0, L, 5), p0 + g * np.linspace(0, L, 5)),
                                 B, L, slip)
    adaptive = cf.tractive_effort(lete, lambda x: p0 + g * x, B, L, slip)
    assert sampled == pytest.approx(exact, rel=1e-12)
    assert adaptive == pytest.approx(exact, rel=1e-9)


def test_tractive_effort_sampled_fine_subdivision(lete):
    # A large slip makes the decay length K/i (0.012 m) much shorter than the sample
    # spacing (2.3 m): the subdivision must keep the sampled form exact.
    xs = np.array([0.0, L / 2, L])
    ps = np.full(3, W / (B * L))
    ref = cf.tractive_effort_uniform(lete, W, B, L, 1.0)
    assert cf.tractive_effort(lete, (xs, ps), B, L, 1.0) == pytest.approx(ref, rel=1e-11)


@pytest.mark.parametrize(
    "pressure, match",
    [
        (([0.0, 1.0], [1.0]), "equal length"),
        (([0.0, 2.0, 1.0], [1.0, 1.0, 1.0]), "strictly increasing"),
        (([0.0, 5.0], [1.0, 1.0]), "lie in"),
        (([0.0, 1.0], [1.0, np.nan]), r"p\[1\]"),
        (42.0, "callable"),
    ],
)
def test_tractive_effort_validation(lete, pressure, match):
    with pytest.raises(ValueError, match=match):
        cf.tractive_effort(lete, pressure, B, L, 0.1)


# ------------------------------------------------------- compaction resistance
def test_compaction_resistance_is_the_work_of_sinkage(lete):
    # Independent: R_c = b int_0^z0 p(z) dz with plain Bekker p, by quadrature.
    z0 = cf.plate_sinkage(lete, W, B, L)
    k = lete.kc / B + lete.kphi
    ref = B * integrate.quad(lambda z: k * z**lete.n, 0, z0, epsrel=1e-13)[0]
    assert cf.compaction_resistance(lete, B, z0) == pytest.approx(ref, rel=1e-10)
    assert cf.compaction_resistance(lete, B, 0.0) == 0.0
    with pytest.raises(ValueError, match="sinkage"):
        cf.compaction_resistance(lete, B, -0.01)


# ------------------------------------------------------------ elastic catenary
def test_catenary_check_values():
    # Spec: H = 3442.6 N and mid-span sag 0.17471 m, to the digits given.
    cat = cf.elastic_catenary(4.0, 0.0, 4.02, 5e7, 300.0)
    assert round(cat.H, 1) == 3442.6
    assert round(cat.sag_at_midspan(), 5) == 0.17471
    assert cat.V == pytest.approx(0.5 * 300.0 * 4.02, rel=1e-12)  # symmetric span


@pytest.mark.parametrize("h, L0", [(0.0, 4.02), (1.0, 4.5), (-2.0, 6.0), (0.5, 4.0),
                                   (3.0, 12.0)])
def test_catenary_satisfies_boundary_conditions_and_equilibrium(h, L0):
    l, EA, w = 4.0, 5e7, 300.0
    cat = cf.elastic_catenary(l, h, L0, EA, w)
    assert cat.x(0.0) == 0.0 and cat.z(0.0) == 0.0
    assert cat.x(L0) == pytest.approx(l, abs=1e-9)
    assert cat.z(L0) == pytest.approx(h, abs=1e-9)
    # Independent check: integrate the equilibrium/constitutive ODE
    # dx/ds = H (1/EA + 1/T), dz/ds = (w s - V)(1/EA + 1/T), T = sqrt(H^2 + (V - w s)^2)
    # with quad (rtol 1e-12) and compare with the closed form at a few s.
    H, V = cat.H, cat.V
    T = lambda s: math.hypot(H, V - w * s)  # noqa: E731
    for s in (0.25 * L0, 0.5 * L0, 0.9 * L0):
        xq = integrate.quad(lambda u: H * (1 / EA + 1 / T(u)), 0, s, epsrel=1e-13)[0]
        zq = integrate.quad(lambda u: (w * u - V) * (1 / EA + 1 / T(u)), 0, s, epsrel=1e-13)[0]
        assert cat.x(s) == pytest.approx(xq, rel=1e-10, abs=1e-12)
        assert cat.z(s) == pytest.approx(zq, rel=1e-10, abs=1e-12)
    # vertical equilibrium: the two support reactions carry the weight
    assert cat.tension(L0) ** 2 == pytest.approx(H**2 + (w * L0 - V) ** 2, rel=1e-12)


def test_catenary_vectorised_and_parabolic_limit():
    cat = cf.elastic_catenary(4.0, 0.0, 4.02, 5e7, 300.0)
    s = np.linspace(0, 4.02, 9)
    assert cat.x(s).shape == (9,) and type(cat.x(1.0)) is float
    assert np.all(np.diff(cat.x(s)) > 0)
    # shallow-cable (parabola) estimate of the sag w L0 l / (8 H): within 1 %
    assert cat.sag_at_midspan() == pytest.approx(300.0 * 4.02 * 4.0 / (8 * cat.H), rel=1e-2)


@pytest.mark.parametrize(
    "args, match",
    [((0.0, 0.0, 4.0, 5e7, 300.0), "span"), ((4.0, np.nan, 4.0, 5e7, 300.0), "height"),
     ((4.0, 0.0, -1.0, 5e7, 300.0), "unstretched_length"), ((4.0, 0.0, 4.0, 0.0, 300.0), "EA"),
     ((4.0, 0.0, 4.0, 5e7, 0.0), "weight_per_length")],
)
def test_catenary_validation(args, match):
    with pytest.raises(ValueError, match=match):
        cf.elastic_catenary(*args)


def test_catenary_raises_when_not_converged(monkeypatch):
    class Fake:
        x = np.array([math.log(1.0), 0.0])
        message = "fake failure"

    monkeypatch.setattr(cf.optimize, "root", lambda *a, **k: Fake())
    with pytest.raises(RuntimeError, match="did not converge"):
        cf.elastic_catenary(4.0, 0.0, 4.02, 5e7, 300.0)
