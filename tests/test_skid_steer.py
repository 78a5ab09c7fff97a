"""Skid-steering closed forms (`closed_forms`, spec three-d.md Sec. 4 checks 3-4): the pivot-turn
moment mu W L / 4 and its quadrature for a given pressure, the kinematic radius, and Wong's
steady-state theory (`skid_steer_steady_state`): straight run, pivot limit, mirror symmetry,
equilibrium of the solved state, radius against the speed ratio on LETE sand, and its limits."""
import dataclasses
import math

import numpy as np
import pytest
from scipy import integrate

from exudyn_twt.terramechanics import closed_forms as cf
from exudyn_twt.terramechanics import soils

W, L, b, B = 6.2e5, 4.56, 0.635, 2.87          # M1A1-like weight [N], contact, width, gauge [m]
SAND = soils.get("LETE sand")
MU = math.tan(SAND.friction_angle)


def test_pivot_turn_closed_form():
    assert cf.pivot_turn_resisting_moment(0.6, 1e5, 4.0) == pytest.approx(0.6 * 1e5 * 4.0 / 4.0, rel=1e-15)
    with pytest.raises(ValueError, match="contact_length must be finite and > 0, got 0.0"):
        cf.pivot_turn_resisting_moment(0.6, 1e5, 0.0)
    with pytest.raises(ValueError, match="mu must be >= 0, got -0.1"):
        cf.pivot_turn_resisting_moment(-0.1, 1e5, 4.0)


def test_pivot_quadrature_reproduces_the_uniform_closed_form_and_an_independent_integral():
    """Uniform pressure W/(2 b L): mu W L / 4 to rounding (the rule is exact for a piecewise
    linear p: 1e-14 relative). A linear pressure and different sides, cohesion included, against
    scipy.integrate.quad of the same integral (its tolerance 1e-12)."""
    x = np.linspace(-L / 2, L / 2, 7)
    p = np.full_like(x, W / (2 * b * L))
    assert cf.pivot_turn_moment_quadrature(x, p, b, MU) == pytest.approx(
        cf.pivot_turn_resisting_moment(MU, W, L), rel=1e-14)
    pl = 6e4 + 2e4 * x / L
    pr = 5e4 - 1e4 * (x / L) ** 2 * 4
    c = 800.0
    got = cf.pivot_turn_moment_quadrature(x, np.array([pl, pr]), b, MU, cohesion=c)
    ref = 0.0
    for ps in (pl, pr):
        f = lambda s, ps=ps: abs(s) * (c + MU * np.interp(s, x, ps))     # noqa: E731
        ref += b * integrate.quad(f, -L / 2, L / 2, points=list(x) + [0.0], epsabs=0, epsrel=1e-12, limit=200)[0]
    assert got == pytest.approx(ref, rel=1e-12)
    with pytest.raises(ValueError, match=r"pressure\[1\] = -1.0 is negative"):
        cf.pivot_turn_moment_quadrature([0.0, 1.0], [0.0, -1.0], b, MU)


def test_kinematic_radius():
    assert cf.kinematic_turning_radius(1.0, B) == math.inf
    assert cf.kinematic_turning_radius(-1.0, B) == 0.0
    assert cf.kinematic_turning_radius(3.0, B) == pytest.approx(B / 2 * 4 / 2, rel=1e-15)


def _solve(ratio, soil=SAND, **kw):
    kw.setdefault("outer_speed", 5.0)
    return cf.skid_steer_steady_state(soil, W, L, b, B, ratio, **kw)


def test_speed_ratio_one_is_a_straight_run_with_wongs_tractive_effort():
    st = _solve(1.0, sprocket_radius=0.33)
    assert st.radius == math.inf and st.yaw_rate == 0.0 and st.lateral_speed == 0.0
    assert st.torque == (0.0, 0.0) and st.forward_speed == 5.0
    # with a motion resistance each track slips so that its thrust is f_r W/2: Wong's uniform-pressure
    # tractive effort at that slip (independent closed form; quadrature to 1e-10)
    st = _solve(1.0, sprocket_radius=0.33, motion_resistance=0.05)
    assert st.yaw_rate == 0.0 and st.torque[0] == st.torque[1] and st.slip[0] == st.slip[1] > 0.0
    for s in (0, 1):
        assert st.force_x[s] == pytest.approx(0.05 * W / 2, rel=1e-10)
        assert st.force_x[s] == pytest.approx(cf.tractive_effort_uniform(SAND, W / 2, b, L, st.slip[s]), rel=1e-10)


def test_pivot_turn_limit_is_mu_w_l_over_4():
    """Spec check 3: the hull yaws at Omega = 2 V / B with counter-rotating sprockets (ratio -1), so
    every ground point slides purely sideways at Omega x. With c = 0 the resisting moment is
    mu W L / 4 less the two entry zones where |j| < K: |j| grows at L/B per m behind the entry, so
    each misses mu p b (L/2) K B / L, a relative deficit 2 K B / L^2 (measured: the deficit matches
    it to 1e-6 of itself at K = 1e-3 m; at K = 1e-7 m the moment is mu W L / 4 to 3e-8). The
    spec's hull-frame displacement ("hull") returns to 0 at the exit too: deficit 4 K B / L^2."""
    ref = cf.pivot_turn_resisting_moment(MU, W, L)
    sand0 = dataclasses.replace(SAND, cohesion=0.0)
    for K in (0.012, 1e-3, 1e-7):
        soil = dataclasses.replace(sand0, shear_modulus=K)
        for disp, ends in (("world", 2.0), ("hull", 4.0)):
            st = _solve(-1.0, soil, yaw_rate=2 * 5.0 / B, displacement=disp)
            deficit = ends * K * B / L ** 2
            assert 1.0 - st.resisting_moment / ref == pytest.approx(deficit, rel=1e-3)
            assert st.external_moment == pytest.approx(st.resisting_moment, rel=1e-12)
            assert abs(st.forward_speed) < 1e-12 and st.slip == pytest.approx((0.0, 0.0), abs=1e-12)
    st = _solve(-1.0, dataclasses.replace(sand0, shear_modulus=1e-7), yaw_rate=2 * 5.0 / B)
    assert st.resisting_moment == pytest.approx(ref, rel=1e-7)


def test_pivot_turn_with_the_soils_cohesion_and_a_given_pressure_matches_the_quadrature():
    """The element's form of check 3: the moment against the integral of the pressure (with the
    cohesion), the two tracks' own distributions; K = 1e-7 m leaves a deficit 2 K B/L^2 ~ 3e-8.
    Each distribution is even in x, so the hull yawing about its centre is in force balance
    (u = v = 0 solves it) and every point slides purely sideways, as the quadrature assumes; an
    uneven one would shift the turn centre (tested through the balance below)."""
    x = np.linspace(-L / 2, L / 2, 9)
    pl = 7e4 * (1 + 0.3 * (2 * x / L) ** 2)
    pr = 7e4 * (1 - 0.2 * (2 * x / L) ** 2)
    soil = dataclasses.replace(SAND, shear_modulus=1e-7)
    st = _solve(-1.0, soil, yaw_rate=2 * 5.0 / B, pressure=(x, pl, pr))
    want = cf.pivot_turn_moment_quadrature(x, np.array([pl, pr]), b, MU, cohesion=SAND.cohesion)
    assert st.resisting_moment == pytest.approx(want, rel=1e-6)
    # u = v = 0 to the solver's tolerance relative to the sliding speeds Omega L/2 (measured 1.7e-9)
    assert abs(st.lateral_speed) < 1e-8 * st.yaw_rate * L and abs(st.forward_speed) < 1e-8 * st.yaw_rate * L
    assert st.normal_load == pytest.approx((b * np.trapezoid(pl, x), b * np.trapezoid(pr, x)), rel=1e-14)


def test_shear_along_the_displacement_does_not_give_the_pivot_moment():
    """The spec's lateral law as written (stress against the accumulated j): a point entering at the
    rear slides out and back, j_y keeps one sign along each track, so with the hull-frame j the
    lateral stresses form no yaw couple (moment ~ 0, measured 2e-16 of mu W L/4); with the world
    displacement 0.81 of it. Wong's theory takes the stress against the sliding velocity."""
    ref = cf.pivot_turn_resisting_moment(MU, W, L)
    soil = dataclasses.replace(SAND, cohesion=0.0, shear_modulus=1e-5)
    hull = _solve(-1.0, soil, yaw_rate=2 * 5.0 / B, displacement="hull", shear_direction="displacement")
    world = _solve(-1.0, soil, yaw_rate=2 * 5.0 / B, shear_direction="displacement")
    assert abs(hull.resisting_moment) < 1e-9 * ref
    assert 0.7 < world.resisting_moment / ref < 0.9


def test_free_pivot_turn_balances_the_resisting_moment_with_thrust():
    """Counter-rotating sprockets alone (no outside moment): the tracks must slip to push the yaw
    moment, so the sliding tilts and the lateral moment falls below mu W L / 4 (measured 0.83)."""
    st = _solve(-1.0, sprocket_radius=0.33)
    ref = cf.pivot_turn_resisting_moment(MU, W, L)
    assert st.yaw_rate > 0.0 and abs(st.forward_speed) < 1e-9 and st.slip[0] == pytest.approx(st.slip[1], rel=1e-9)
    assert st.thrust_moment == pytest.approx(st.resisting_moment, rel=1e-9)
    assert 0.7 < st.resisting_moment / ref < 0.95


@pytest.mark.parametrize("ratio", [1.5, 2.5, -1.0])
def test_mirror_symmetry(ratio):
    left = _solve(ratio, sprocket_radius=0.33)
    right = _solve(ratio, sprocket_radius=0.33, turn="right")
    assert right.radius == pytest.approx(left.radius, rel=1e-9)
    assert right.yaw_rate == pytest.approx(-left.yaw_rate, rel=1e-9)
    assert right.lateral_speed == pytest.approx(-left.lateral_speed, rel=1e-7, abs=1e-12)
    assert right.slip[::-1] == pytest.approx(left.slip, rel=1e-9)
    assert right.torque[::-1] == pytest.approx(left.torque, rel=1e-9)
    assert right.force_y[::-1] == pytest.approx(tuple(-f for f in left.force_y), rel=1e-7, abs=1e-6)
    assert right.resisting_moment == pytest.approx(left.resisting_moment, rel=1e-9)


@pytest.mark.parametrize("kw", [{}, {"motion_resistance": 0.04}, {"mass": 6.2e5 / 9.81},
                                {"displacement": "hull"}])
def test_the_solved_state_is_in_equilibrium(kw):
    """Force and yaw balance recomputed from the returned forces, to the solver's 1e-9 of the soil's
    strength force c 2 b L + W tan phi (and that times L)."""
    st = _solve(2.0, **kw)
    scale = SAND.cohesion * 2 * b * L + W * MU
    fr = kw.get("motion_resistance", 0.0)
    ys = (B / 2, -B / 2)
    rx = [-fr * st.normal_load[s] * math.copysign(1.0, st.forward_speed - st.yaw_rate * ys[s]) for s in (0, 1)]
    m = kw.get("mass", 0.0)
    assert abs(sum(st.force_x) + sum(rx) + m * st.yaw_rate * st.lateral_speed) < 1e-9 * scale
    assert abs(sum(st.force_y) - m * st.yaw_rate * st.forward_speed) < 1e-9 * scale
    moment = st.thrust_moment - st.resisting_moment - sum(ys[s] * rx[s] for s in (0, 1))
    assert abs(moment) < 1e-9 * scale * L and st.residual < 1e-9
    if m:
        # the ground must push the hull towards the centre (+y in a left turn): more of each contact
        # lies behind the turn centre, which moves forward (measured 0.82 m, 0.017 m behind without)
        assert st.turn_centre_offset > 0.5 > abs(_solve(2.0).turn_centre_offset)


def test_radius_falls_with_the_speed_ratio_on_lete_sand():
    ratios = np.linspace(1.1, 3.0, 12)
    states = [_solve(float(k), sprocket_radius=0.33) for k in ratios]
    radii = np.array([s.radius for s in states])
    assert np.all(np.diff(radii) < 0.0)
    assert np.all(np.diff([s.yaw_rate for s in states]) > 0.0)
    # slip: the outer track slips, the inner one skids; the radius exceeds the kinematic one
    for k, s in zip(ratios, states):
        assert s.slip[1] > 0.0 > s.slip[0] and s.radius > cf.kinematic_turning_radius(float(k), B)
        assert s.torque[1] > 0.0 > s.torque[0]


def test_limits_of_the_radius():
    """The radius tends to the kinematic one where the turning resistance needs no thrust, a short
    contact (L/B -> 0: 1e-5 relative at L/B = 0.03). On firm soil (K -> 0) it tends to the Coulomb
    limit of the same theory, a fixed multiple of the kinematic radius (1.6186 for this vehicle),
    not to it: the shear, now full at any slip, still points against the sliding, and tilting it to
    give the thrusts the yaw moment needs takes longitudinal sliding of the order of the lateral."""
    for ratio in (1.5, 2.0):
        kin = cf.kinematic_turning_radius(ratio, B)
        short = cf.skid_steer_steady_state(SAND, W, 0.03 * B, b, B, ratio, outer_speed=5.0)
        assert short.radius / kin == pytest.approx(1.0, abs=1e-4)
        firm = [_solve(ratio, dataclasses.replace(SAND, shear_modulus=K)).radius / kin for K in (1e-4, 1e-5, 1e-6)]
        assert abs(firm[2] - firm[1]) < 0.2 * abs(firm[1] - firm[0]) + 1e-9
        assert firm[2] == pytest.approx(1.6186, abs=1e-3)


def test_quadrature_converges():
    a = _solve(2.0, panels=200)
    c = _solve(2.0, panels=800)
    assert a.radius == pytest.approx(c.radius, rel=1e-10)
    assert a.resisting_moment == pytest.approx(c.resisting_moment, rel=1e-10)


@pytest.mark.parametrize("kw, match", [
    (dict(speed_ratio=0.5), r"speed_ratio must satisfy \|K_s\| >= 1.*got 0.5"),
    (dict(turn="up"), r"turn must be 'left' or 'right', got 'up'"),
    (dict(displacement="ground"), r"displacement must be 'world' or 'hull'"),
    (dict(pressure=([-3.0, 0.0], [1.0, 1.0])), r"pressure samples x must lie in \[-L/2, L/2\]"),
    (dict(outer_speed=0.0), r"outer_speed must be finite and > 0, got 0.0"),
    (dict(panels=3), r"panels must be an integer >= 10, got 3"),
])
def test_bad_inputs_are_named(kw, match):
    args = dict(speed_ratio=2.0)
    args.update(kw)
    ratio = args.pop("speed_ratio")
    with pytest.raises(ValueError, match=match):
        cf.skid_steer_steady_state(SAND, W, L, b, B, ratio, **args)
