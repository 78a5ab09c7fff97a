"""Verification of the track segment against closed forms and independent computations."""
from __future__ import annotations

import math

import numpy as np
import pytest

import exudyn_twt as twt
from exudyn_twt.terramechanics import closed_forms as cf
from exudyn_twt.terramechanics.terrain import Terrain

from conftest import RADIUS, fd_jacobians, make_segment, seven_wheel_states


def hanging(elements, span=4.0, L0=4.02, EA=5e7, w=300.0, rise=0.0, r=0.3):
    track = twt.Track(EA=EA, mass_per_length=w / 9.81, width=0.6, bending_stiffness=0.0)   # the paper's string
    wheels = [twt.Wheel(r, 1e8), twt.Wheel(r, 1e8)]
    q = np.array([[0.0, r, 0.0], [span, r + rise, 0.0]])
    return twt.TrackSegment(wheels, track, q, length=L0, elements=elements), q


# ---------------------------------------------------------------- elastic catenary
def test_sag_matches_elastic_catenary_and_converges_second_order():
    exact = cf.elastic_catenary(4.0, 0.0, 4.02, 5e7, 300.0)
    errors = []
    for n in (10, 20, 40, 80):
        seg, q = hanging(n)
        sol = seg.solve(q)
        sag = -np.interp(sol.length / 2, sol.s, sol.nodes[:, 1])
        errors.append(abs(sag - exact.sag_at_midspan()))
    # node positions of linear elements under a smooth load converge as h^2
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 1.8) & (orders < 2.3)), orders
    # 80 elements: within 2e-4 of the sag (closed form 0.17471 m)
    assert errors[-1] / exact.sag_at_midspan() < 2e-4
    assert abs(exact.sag_at_midspan() - 0.17471) < 1e-5


def test_inclined_catenary_shape_and_end_forces():
    exact = cf.elastic_catenary(4.0, 0.5, 4.1, 5e7, 300.0)
    seg, q = hanging(80, L0=4.1, rise=0.5)
    sol = seg.solve(q)
    # the tangent points are the wheel bottoms, so the catenary starts at A
    xs = exact.x(sol.s) + sol.nodes[0, 0]
    zs = exact.z(sol.s) + sol.nodes[0, 1]
    assert np.max(np.hypot(sol.nodes[:, 0] - xs, sol.nodes[:, 1] - zs)) < 1e-4 * 4.0
    # the first wheel carries the horizontal tension H and the vertical reaction V
    F = sol.forces
    assert F[0, 0] == pytest.approx(exact.H, rel=1e-3)
    assert -F[0, 1] == pytest.approx(exact.V, rel=1e-3)
    # torque of the end force about the wheel centre, acting at the tangent point A
    arm = sol.nodes[0] - q[0, :2]
    assert F[0, 2] == pytest.approx(arm[0] * F[0, 1] - arm[1] * F[0, 0], rel=1e-9)
    assert np.hypot(*arm) == pytest.approx(0.3, rel=1e-12)


# ---------------------------------------------------------------- balance, invariance, determinism
def test_global_force_balance_with_terrain():
    seg = make_segment()
    sol = seg.solve(seven_wheel_states())
    total = sol.forces[:, :2].sum(axis=0)
    expected = sol.ground_force + np.array([0.0, -100.0 * 9.81 * sol.length])
    assert np.allclose(total, expected, rtol=0, atol=1e-9 * np.abs(sol.forces).max())


def rotate(q, angle, about):
    c, s = math.cos(angle), math.sin(angle)
    Rm = np.array([[c, -s], [s, c]])
    out = q.copy()
    out[:, :2] = (q[:, :2] - about) @ Rm.T + about
    out[:, 2] += angle
    return out, Rm


@pytest.mark.parametrize("pitch", [None, 0.19])
def test_frame_invariance_under_rigid_rotation(pitch):
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=1.27, pitch=pitch)
    # unequal first and last radii: without the beta terms in L (and in the pin labels) a
    # rigid rotation would change L by (r_1 - r_N) * angle
    wheels = [twt.Wheel(RADIUS, 2e8) for _ in range(6)] + [twt.Wheel(0.4, 2e8)]
    q = seven_wheel_states()
    q[3, 1] -= 0.05                     # the centre wheel presses the taut track
    seg = twt.TrackSegment(wheels, track, q, pretension=3e4, gravity=0.0, elements=24)
    base = seg.solve(q)
    for angle in (0.3, -1.1, 2.5):
        qr, Rm = rotate(q, angle, np.array([1.0, -2.0]))
        sol = seg.solve(qr)
        assert np.allclose(sol.tension, base.tension, rtol=1e-8, atol=1e-6)
        assert np.allclose(sol.forces[:, :2], base.forces[:, :2] @ Rm.T, rtol=0, atol=1e-7 * np.abs(base.forces).max())
        assert np.allclose(sol.forces[:, 2], base.forces[:, 2], rtol=0, atol=1e-7 * np.abs(base.forces).max())


def test_solve_is_repeatable_and_does_not_touch_committed_state():
    seg = make_segment()
    q = seven_wheel_states()
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 2.0, -2.2 / RADIUS
    a = seg.solve(q, qd, 1e-3)
    seg.solve(q + 0.01, qd, 1e-3)
    b = seg.solve(q, qd, 1e-3)
    assert np.array_equal(a.forces, b.forces) and np.array_equal(a.jacobian, b.jacobian)


# ---------------------------------------------------------------- derivatives
@pytest.mark.parametrize("pitch,adaptive", [(None, False), (0.19, True), (0.19, False)])
def test_jacobian_and_damping_match_finite_differences(pitch, adaptive):
    seg = make_segment(pitch=pitch, adaptive=adaptive)
    q0 = seven_wheel_states()
    seg.commit(seg.solve(q0))
    qd = np.zeros_like(q0)
    qd[:, 0], qd[:, 2] = 2.0, -2.2 / RADIUS
    qd[2, 1] = 0.3
    q = q0 + np.array([0.002, 0.0, -0.0022 / RADIUS])
    q[5, 1] += 0.003
    sol = seg.solve(q, qd, 1e-3)
    J, Dm = fd_jacobians(seg, q, qd, 1e-3)
    scale = np.abs(sol.jacobian).max()
    # central differences with h = 1e-7 m are accurate to ~1e-6 of the largest entry
    # (measured 1.0e-6 for the Jacobian, 0.4e-6 .. 1.1e-6 for the damping matrix)
    assert np.abs(sol.jacobian - J).max() < 5e-6 * scale
    assert np.abs(sol.damping - Dm).max() < 5e-6 * max(np.abs(sol.damping).max(), 1.0)
    assert np.abs(sol.damping).max() > 1e3    # the shear increment v_slip dt does act


def test_jacobian_is_that_of_the_quadrature_across_the_onset_blend(lete):
    # a lightly loaded band: the sinkage runs through the 2 mm onset blend and back to
    # zero along the elements, so the loaded parts' end points move with the nodes. The
    # Jacobian must differentiate the quadrature including those end points (before this
    # was done it was off by 1.5e-4, found in an Exudyn rig).
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=1.27)
    wheels = [twt.Wheel(RADIUS, 2e8), twt.Wheel(RADIUS, 2e8)]
    q = np.array([[0.0, RADIUS - 0.015, 0.0], [1.5, RADIUS - 0.012, 0.0]])
    seg = twt.TrackSegment(wheels, track, q, soil=lete, terrain=Terrain.flat(), elements=20, pretension=1e3)
    qd = np.array([[0.5, -0.2, -1.8], [0.5, -0.1, -1.7]])
    for _ in range(5):
        q = q + qd * 1e-3
        seg.commit(seg.solve(q, qd, 1e-3))
    sol = seg.solve(q, qd, 1e-3)
    g = sol.ground
    assert g.sinkage.min() < 2e-3 < g.sinkage.max()
    J, Dm = fd_jacobians(seg, q, qd, 1e-3, hv=1e-4)   # small damping entries: a larger velocity step
    assert np.abs(sol.jacobian - J).max() < 2e-6 * np.abs(sol.jacobian).max()
    assert np.abs(sol.damping - Dm).max() < 2e-6 * np.abs(sol.damping).max()


def test_jacobian_includes_track_wrapping_a_wheel():
    track = twt.Track(EA=1e7, mass_per_length=50.0, width=1.0)
    wheels = [twt.Wheel(0.3, 1e8), twt.Wheel(0.25, 1e8), twt.Wheel(0.3, 1e8)]
    q = np.array([[0.0, 0.3, 0.0], [0.8, 0.1, 0.0], [1.6, 0.35, 0.0]])
    seg = twt.TrackSegment(wheels, track, q, pretension=1e4, elements=30)
    sol = seg.solve(q)
    assert np.abs(sol.wheel_contact_forces[1]).max() > 1e3   # the middle wheel is wrapped
    J, _ = fd_jacobians(seg, q, np.zeros_like(q), 0.0)
    assert np.abs(sol.jacobian - J).max() < 2e-6 * np.abs(sol.jacobian).max()   # measured 3e-8


# ---------------------------------------------------------------- terramechanics
def plate_segment(soil, **kw):
    """A long, very stiff, highly tensioned segment on 11 closely spaced wheels: a plate."""
    nw, R, sp = 11, 0.2, 0.45
    x = np.arange(nw) * sp
    track = twt.Track(EA=1e10, mass_per_length=0.0, width=0.635)
    wheels = [twt.Wheel(R, 1e10) for _ in x]
    q = np.column_stack([x, np.full(nw, R - 0.05), np.zeros(nw)])
    seg = twt.TrackSegment(wheels, track, q, soil=soil, terrain=Terrain.flat(), elements=90,
                           pretension=5e6, gravity=0.0, **kw)
    return seg, q


def test_stiff_segment_sinks_as_bekker_plate(lete):
    seg, q = plate_segment(lete)
    sol = seg.solve(q)
    W = sol.forces[:, 1].sum()
    g = sol.ground
    mean_sinkage = np.sum(g.sinkage * g.weight) / np.sum(g.weight)
    z0 = cf.plate_sinkage(lete, W, 0.635, q[-1, 0] - q[0, 0])
    # residual waviness between wheels and the 2 mm onset blend: 0.5 %
    assert mean_sinkage == pytest.approx(z0, rel=5e-3)


def test_steady_slip_traction_matches_wong(lete):
    seg, q = plate_segment(lete)
    slip, v, R, dt = 0.1, 1.0, 0.2, 0.01
    qd = np.zeros_like(q)
    qd[:, 0] = v
    qd[:, 2] = -v / (R * (1.0 - slip))
    length = q[-1, 0] - q[0, 0]
    steps = int(1.2 * length / (v / (1.0 - slip)) / dt)   # material crosses the whole contact
    for _ in range(steps):
        q = q + qd * dt
        sol = seg.solve(q, qd, dt)
        seg.commit(sol)
    g = sol.ground
    x_front = sol.nodes[-1, 0] - g.x
    order = np.argsort(x_front)
    # steady state: j = -i x (the track slides backwards), away from the first grid cell
    far = (x_front > 0.5) & (x_front < length - 0.1)
    assert np.allclose(g.shear_displacement[far], -slip * x_front[far], rtol=0.02)
    wong = cf.tractive_effort(lete, (x_front[order], g.pressure[order]), 0.635, length, slip)
    # front grid cell and the cohesion ramp at the contact edges: 1 %
    assert sol.ground_force[0] == pytest.approx(wong, rel=1e-2)


def test_onset_regularisation_does_not_change_the_result(lete):
    # two wheels 3 cm deep with a bump between them: the track leaves the ground and
    # re-enters it, so part of the contact lies in the onset blend delta < delta_0
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=1.27)
    wheels = [twt.Wheel(RADIUS, 2e8), twt.Wheel(RADIUS, 2e8)]
    q = np.array([[0.0, RADIUS - 0.03, 0.0], [1.5, RADIUS - 0.03, 0.0]])
    bump = Terrain.trapezoid(0.45, 0.03, 0.2, 0.2)
    forces, blended = {}, {}
    for onset in (4e-3, 2e-3, 1e-3, 2.5e-4):
        sol = twt.TrackSegment(wheels, track, q, soil=lete.with_onset(onset), terrain=bump, elements=100,
                               pretension=2e4).solve(q)
        forces[onset] = sol.forces[:, :2]
        blended[onset] = np.mean(sol.ground.sinkage < onset)
    assert blended[2e-3] > 0.1                       # the blend is really used
    ref = forces[2.5e-4]
    diff = {o: np.abs(f - ref).max() / np.abs(ref).max() for o, f in forces.items() if o != 2.5e-4}
    # the default 2 mm changes the wheel forces by 4e-4 of the peak (measured), and the
    # change vanishes as delta_0 -> 0 (roughly linearly or faster)
    assert diff[2e-3] < 1e-3
    assert diff[4e-3] > diff[2e-3] > diff[1e-3]


# ---------------------------------------------------------------- band convergence, meshes
def test_band_20_and_100_elements_agree(lete):
    # the paper's two-wheel case (its string: no bending): a band pressed into LETE sand
    # over a trapezoid bump. With the default bending (EI = 53 N m^2) the bending boundary
    # layer at A and B, sqrt(EI / T) = 2.3 cm, is resolved only below ~1 cm elements:
    # measured 1.6 % (20 vs 100) and 0.38 % (100 vs 200)
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=1.27, bending_stiffness=0.0)
    wheels = [twt.Wheel(RADIUS, 2e8), twt.Wheel(RADIUS, 2e8)]
    q = np.array([[0.0, RADIUS - 0.03, 0.0], [1.5, RADIUS - 0.03, 0.0]])
    bump = Terrain.trapezoid(0.45, 0.03, 0.2, 0.2)
    forces = {n: twt.TrackSegment(wheels, track, q, soil=lete, terrain=bump, elements=n,
                                  pretension=2e4).solve(q).forces for n in (20, 100, 200)}
    scale = np.abs(forces[200][:, :2]).max()
    # measured: 0.45 % (20) and 0.02 % (100) of the largest wheel force from 200 elements
    assert np.abs(forces[20] - forces[100]).max() < 1e-2 * scale
    assert np.abs(forces[100] - forces[200]).max() < 1e-3 * scale


def roll(q, distance):
    out = q.copy()
    out[:, 0] += distance
    out[:, 2] -= distance / RADIUS
    return out


def test_adaptive_pins_move_with_wheel_rotation():
    seg = make_segment(terrain=Terrain.flat())
    q = seven_wheel_states()
    sol0 = seg.solve(q)
    seg.commit(sol0)
    sol1 = seg.solve(roll(q, 0.05))
    # pins are material: rolling forward by 5 cm moves them 5 cm back along s
    assert np.allclose(sol1.s[1:-1], sol0.s[1:-1] - 0.05, atol=1e-12)
    # and they stay (nearly) fixed on the ground while the wheels roll over them
    assert np.abs(sol1.nodes[5:-5, 0] - sol0.nodes[5:-5, 0]).max() < 0.01
    # re-mesh at commit: after rolling a whole pitch the pin pattern repeats
    q1 = q
    for _ in range(19):
        q1 = roll(q1, 0.01)
        seg.commit(seg.solve(q1))
    assert seg.mesh.elements in (24, 25)
    assert np.isclose(np.diff(seg.solve(q1).s)[1:-1], 0.19).all()


def test_fixed_mesh_nodes_stay_at_fixed_fractions():
    seg = make_segment(adaptive=False, terrain=Terrain.flat())
    q = seven_wheel_states()
    sol0 = seg.solve(q)
    seg.commit(sol0)
    sol1 = seg.solve(roll(q, 0.05))
    assert np.allclose(sol1.s / sol1.length, sol0.s / sol0.length, atol=1e-14)
    assert np.allclose(np.diff(sol1.s), sol1.length / 24)
    # the nodes travel with the wheels instead of staying on the ground
    assert np.allclose(sol1.nodes[5:-5, 0] - sol0.nodes[5:-5, 0], 0.05, atol=2e-3)


def test_slack_span_with_large_sag_matches_the_catenary():
    # 25 % excess length: a deep, slack span far from the small-sag regime
    exact = cf.elastic_catenary(2.0, 0.0, 2.5, 5e7, 300.0)
    seg, q = hanging(100, span=2.0, L0=2.5)
    sol = seg.solve(q)
    sag = -np.interp(sol.length / 2, sol.s, sol.nodes[:, 1])
    assert sag == pytest.approx(exact.sag_at_midspan(), rel=1e-3)
    assert sol.tension.min() > 0.0


def test_track_bridges_a_ditch(lete):
    # a 0.3 m deep ditch between two wheels: the track spans it, touching no ground there
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=1.27)
    wheels = [twt.Wheel(RADIUS, 2e8), twt.Wheel(RADIUS, 2e8)]
    q = np.array([[0.0, RADIUS - 0.03, 0.0], [2.0, RADIUS - 0.03, 0.0]])
    ditch = Terrain.from_points([0.4, 0.5, 1.5, 1.6], [0.0, -0.3, -0.3, 0.0])
    sol = twt.TrackSegment(wheels, track, q, soil=lete, terrain=ditch, elements=40, pretension=1e4).solve(q)
    g = sol.ground
    assert g.x.size and np.all((g.x < 0.5) | (g.x > 1.5))
    assert sol.tension.min() > 0.0
    total = sol.forces[:, :2].sum(axis=0)
    assert np.allclose(total, sol.ground_force + sol.weight_force, atol=1e-8 * np.abs(sol.forces).max())


def test_tension_only_law_is_c1_and_soft_in_compression():
    from exudyn_twt.element._element_laws import tension

    def _tension_law(lam, EA, eps, width):
        out = np.array([tension(float(v), EA, eps, width) for v in np.atleast_1d(lam)])
        return out[:, 0], out[:, 1]

    EA, eps, width = 1e7, 1e-3, 1e-4
    # derivative against central differences away from the two joints (-width and 0)
    lam = 1.0 + np.array([-1e-2, -1.5e-4, -5e-5, 1e-3])
    T, Tp = _tension_law(lam, EA, eps, width)
    h = 1e-9
    Tfd = (_tension_law(lam + h, EA, eps, width)[0] - _tension_law(lam - h, EA, eps, width)[0]) / (2 * h)
    assert np.allclose(Tp, Tfd, rtol=1e-6)
    # value and slope continuous at both joints (C1)
    for joint in (-width, 0.0):
        pair = 1.0 + joint + np.array([-1e-13, 1e-13])
        Tj, Tpj = _tension_law(pair, EA, eps, width)
        assert abs(Tj[1] - Tj[0]) < 1e-12 * EA and abs(Tpj[1] - Tpj[0]) < 1e-6 * EA
    assert T[-1] == pytest.approx(EA * 1e-3)
    assert Tp[0] == pytest.approx(eps * EA)
    assert np.all(_tension_law(np.linspace(0.9, 1.1, 2001), EA, eps, width)[1] >= eps * EA * (1 - 1e-12))
    # compression carries only eps*EA beyond the blend: 1 % shortening costs 6e-5 EA, not 1e-2 EA
    assert abs(T[0]) == pytest.approx(EA * (eps * (1e-2 - width) + width * (1 + eps) / 2))


# ---------------------------------------------------------------- errors
@pytest.mark.parametrize("kwargs,match", [
    (dict(EA=-1.0, mass_per_length=1.0, width=1.0), "EA"),
    (dict(EA=1.0, mass_per_length=1.0, width=0.0), "width"),
    (dict(EA=1.0, mass_per_length=-1.0, width=1.0), "mass_per_length"),
    (dict(EA=1.0, mass_per_length=1.0, width=1.0, pitch=-0.2), "pitch"),
])
def test_invalid_track_properties(kwargs, match):
    with pytest.raises(ValueError, match=match):
        twt.Track(**kwargs)


def test_invalid_wheels_and_states():
    with pytest.raises(ValueError, match="radius"):
        twt.Wheel(radius=-0.3, contact_stiffness=1e8)
    with pytest.raises(ValueError, match="contact_stiffness"):
        twt.Wheel(radius=0.3, contact_stiffness=0.0)
    q = seven_wheel_states()
    q[[2, 4]] = q[[4, 2]]
    with pytest.raises(ValueError, match=r"ordered along X.*X\[1\]|ordered along X"):
        twt.TrackSegment([twt.Wheel(RADIUS, 2e8)] * 7, twt.Track(2e7, 100, 1.27), q)
    seg = make_segment()
    bad = seven_wheel_states()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"q\[3, 1\]"):
        seg.solve(bad)
    with pytest.raises(ValueError, match="unknown soil.*LETE sand|LETE sand.*"):
        make_segment(soil="moon dust")


def test_non_convergence_is_reported_not_silent():
    seg = make_segment(max_iterations=1, continuation_steps=0)
    with pytest.raises(twt.TrackSolveError, match="did not converge.*residual"):
        seg.solve(seven_wheel_states())
    seg = make_segment(max_iterations=1, continuation_steps=3, on_failure="return")
    sol = seg.solve(seven_wheel_states())
    assert not sol.converged and sol.residual > 1e-10


def test_continuation_reaches_the_newton_solution():
    # Newton is stopped after one iteration; the pseudo-time continuation takes over and
    # must end at the same (unique, taut) equilibrium to the solver tolerance
    ref = make_segment().solve(seven_wheel_states())
    sol = make_segment(max_iterations=1).solve(seven_wheel_states())
    assert sol.converged and sol.iterations > 1
    assert np.allclose(sol.forces, ref.forces, rtol=0, atol=1e-7 * np.abs(ref.forces).max())


# ---------------------------------------------------------------- free spans
def test_free_span_tension_torques_and_jacobian():
    track = twt.Track(EA=8e7, mass_per_length=190.0, width=1.27, pitch=0.19)
    idler, roller = twt.Wheel(0.32, 3e8), twt.Wheel(0.12, 3e8)
    q = np.array([[3.1, 0.5, 0.0], [1.0, 0.75, 0.0]])          # top run, travelling backwards (-X)
    span = twt.TrackSpan(idler, roller, track, q, pretension=4e4)
    sol = span.solve(q)
    assert sol.tension[0] == pytest.approx(4e4, rel=1e-12)
    # the span pulls the two wheels towards each other along the upper tangent
    e = (sol.nodes[1] - sol.nodes[0]) / np.linalg.norm(sol.nodes[1] - sol.nodes[0])
    assert np.allclose(sol.forces[0, :2] + sol.forces[1, :2], [0.0, -190.0 * 9.81 * sol.length])
    half_weight = np.array([0.0, -190.0 * 9.81 * sol.length / 2])
    assert np.dot(sol.forces[0, :2] - half_weight, e) == pytest.approx(4e4, rel=1e-12)
    assert sol.nodes[0, 1] > q[0, 1] and sol.nodes[1, 1] > q[1, 1]          # upper side
    # turning the idler counter-clockwise feeds r * dphi of track into the span: it slackens
    q1 = q.copy()
    q1[0, 2] += 5e-4
    T1 = span.solve(q1).tension[0]
    chord = np.linalg.norm(sol.nodes[1] - sol.nodes[0])
    assert T1 == pytest.approx(8e7 * (chord / (span.length_ref + 0.32 * 5e-4) - 1.0), rel=1e-9)
    assert T1 < 4e4 - 5e3
    J, _ = fd_jacobians(span, q1, np.zeros_like(q1), 0.0)
    assert np.abs(span.solve(q1).jacobian - J).max() < 1e-6 * np.abs(J).max()


def test_cold_start_of_an_untensioned_band_sunk_into_the_sand(lete):
    # no history, no pretension, wheels 17 mm deep: found failing in an Exudyn rig when a
    # fresh segment was solved at a settled state; the first guess now starts on the surface
    track = twt.Track(EA=2e7, mass_per_length=50.0, width=0.635)
    wheels = [twt.Wheel(RADIUS, 2e8), twt.Wheel(RADIUS, 2e8)]
    q = np.array([[0.0019, 0.30058, -5.8e-4], [1.4981, 0.30057, -5.8e-4]])
    seg = twt.TrackSegment(wheels, track, q, soil=lete, terrain=Terrain.flat(), elements=20)
    sol = seg.solve(q)
    assert sol.converged and sol.iterations < 30
    assert np.allclose(sol.forces[:, :2].sum(axis=0), sol.ground_force + sol.weight_force,
                       atol=1e-8 * np.abs(sol.forces).max())


def test_free_span_closed_form_equals_the_general_one_element_solve():
    track = twt.Track(EA=8e7, mass_per_length=190.0, width=1.27)
    a, b = twt.Wheel(0.3175, 3e8), twt.Wheel(0.34, 3e8)
    q_ref = np.array([[-2.3, -0.5, 0.0], [-3.0, -0.36, 0.0]])          # rear wheel -> sprocket, upwards
    span = twt.TrackSpan(a, b, track, q_ref, pretension=6e4)
    general = twt.TrackSegment([a, b], track, q_ref, elements=1, pretension=6e4, _ordered_along_x=False)
    q = q_ref + np.array([[0.01, -0.02, -0.3], [0.003, 0.01, -0.25]])
    fast, slow = span.solve(q), general.solve(q)
    assert np.allclose(fast.forces, slow.forces, rtol=1e-12, atol=1e-9)
    assert np.allclose(fast.jacobian, slow.jacobian, rtol=1e-10, atol=1e-6)
    assert fast.tension[0] == pytest.approx(slow.tension[0], rel=1e-12)
