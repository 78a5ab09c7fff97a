"""Bending (kink springs): closed form of a pretensioned beam-string, derivatives, limits."""
from __future__ import annotations

import math

import numpy as np
import pytest

import exudyn_twt as twt
from conftest import RADIUS, fd_jacobians, seven_wheel_states
from exudyn_twt.terramechanics.terrain import Terrain


def beam_string(elements: int, EI: float, tension: float = 3e4, w: float = 300.0, span: float = 4.0):
    """Two equal wheels at equal height, no ground: the band hangs clamped to the rim
    tangents at A and B. Returns mid-span deflection (element) and the closed form
    for the same horizontal tension H (small-slope theory of a tensioned beam with
    clamped ends under a uniform load w: y = -w l^2 / 8H + w l / (2 H k) tanh(k l / 4),
    k = sqrt(H / EI))."""
    r = 0.3
    q = np.array([[0.0, r, 0.0], [span, r, 0.0]])
    track = twt.Track(EA=1e8, mass_per_length=w / 9.81, width=0.5, bending_stiffness=EI)
    seg = twt.TrackSegment([twt.Wheel(r, 1e8)] * 2, track, q, elements=elements, pretension=tension)
    sol = seg.solve(q)
    d = np.diff(sol.nodes, axis=0)
    H = float(np.mean(sol.tension * d[:, 0] / np.hypot(d[:, 0], d[:, 1])))
    k = math.sqrt(H / EI)
    closed = -w * span ** 2 / (8 * H) + w * span / (2 * H * k) * math.tanh(k * span / 4)
    return float(sol.nodes[elements // 2, 1]), closed, -w * span ** 2 / (8 * H)


@pytest.mark.parametrize("EI", [3e3, 3e4, 3e5])
def test_beam_string_matches_closed_form_and_converges_at_second_order(EI):
    errs = []
    for n in (20, 40, 160):
        y, closed, string = beam_string(n, EI)
        errs.append(abs(y - closed) / abs(closed))
    # measured: 2e-2 (20), 4.4e-3 (40), 2e-4 .. 3e-4 (160); the floor of ~3e-4 is the
    # small-slope theory itself (the pure string differs from w l^2 / 8H by 3.2e-4 too)
    assert errs[2] < 1.5e-3
    assert errs[0] / errs[1] > 3.5               # second order: 4.0 .. 4.4 measured
    assert abs(closed - string) > 0.2 * abs(string)   # bending carries a real part of the load


def test_tiny_bending_stiffness_gives_back_the_string():
    q = seven_wheel_states()
    terrain = Terrain.trapezoid(1.3, 0.04, 0.4, 1.0)
    out = []
    for EI in (0.0, 1e-6):
        track = twt.Track(EA=2e7, mass_per_length=100.0, width=1.27, bending_stiffness=EI)
        seg = twt.TrackSegment([twt.Wheel(RADIUS, 2e8)] * 7, track, q, soil="LETE sand", terrain=terrain,
                               elements=24, pretension=2e4)
        out.append(seg.solve(q))
    assert np.allclose(out[0].forces, out[1].forces, rtol=0, atol=1e-6 * np.abs(out[0].forces).max())


@pytest.mark.parametrize("pitch,adaptive,kw", [(None, False, {"bending_stiffness": 200.0}),
                                               (0.19, True, {"pin_stiffness": 2000.0}),
                                               (0.19, False, {"pin_stiffness": 2000.0})])
def test_jacobian_and_damping_with_bending_match_finite_differences(pitch, adaptive, kw):
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=1.27, pitch=pitch, **kw)
    q0 = seven_wheel_states()
    seg = twt.TrackSegment([twt.Wheel(RADIUS, 2e8)] * 7, track, q0, soil="LETE sand",
                           terrain=Terrain.trapezoid(1.3, 0.04, 0.4, 1.0), adaptive=adaptive, elements=24,
                           pretension=2e4)
    seg.commit(seg.solve(q0))
    qd = np.zeros_like(q0)
    qd[:, 0], qd[:, 2] = 2.0, -2.2 / RADIUS
    q = q0 + np.array([0.002, 0.0, -0.0022 / RADIUS])
    q[0, 1] += 0.01                 # end wheels off level: the end springs bend
    q[5, 1] += 0.003
    q[6, 1] -= 0.005
    sol = seg.solve(q, qd, 1e-3)
    assert np.abs(sol.forces[[0, -1], 2]).min() > 1e4
    J, Dm = fd_jacobians(seg, q, qd, 1e-3)
    # same accuracy of the central differences as without bending (~1e-6, see test_segment)
    assert np.abs(sol.jacobian - J).max() < 5e-6 * np.abs(sol.jacobian).max()
    assert np.abs(sol.damping - Dm).max() < 5e-6 * np.abs(sol.damping).max()
    balance = sol.forces[:, :2].sum(axis=0) - sol.ground_force - sol.weight_force
    assert np.abs(balance).max() < 1e-9 * np.abs(sol.forces).max()


def test_bending_parameters_are_validated():
    with pytest.raises(ValueError, match="bending_stiffness"):
        twt.Track(EA=2e7, mass_per_length=100.0, width=1.27, bending_stiffness=-1.0)
    with pytest.raises(ValueError, match="pin_stiffness"):
        twt.Track(EA=2e7, mass_per_length=100.0, width=1.27, pitch=0.19, pin_stiffness=float("nan"))


def test_pushed_band_buckles_as_the_clamped_elastica():
    # weightless band clamped to the rim tangents, its wheels pushed 2 % closer than its
    # length: it buckles (no flat solution); small-amplitude elastica: P = P_cr (1 + D / 2L),
    # P_cr = 4 pi^2 EI / L^2, mid-span amplitude a = sqrt(4 L D) / pi. Measured: P within
    # 0.25 %, a within 1 % (40 elements)
    r, length, EI, shortening = 0.3, 3.0, 200.0, 0.06
    q = np.array([[0.0, r, 0.0], [length, r, 0.0]])
    track = twt.Track(EA=8e7, mass_per_length=0.0, width=0.5, bending_stiffness=EI)
    seg = twt.TrackSegment([twt.Wheel(r, 1e8)] * 2, track, q, elements=40, length=length, gravity=0.0)
    q[1, 0] -= shortening
    sol = seg.solve(q)
    P_cr = 4 * math.pi ** 2 * EI / length ** 2
    thrust = -sol.tension.min()        # axial force = H cos(theta): the end thrust H where the band is level
    assert thrust == pytest.approx(P_cr * (1 + shortening / (2 * length)), rel=5e-3)
    assert np.abs(sol.nodes[:, 1]).max() == pytest.approx(math.sqrt(4 * length * shortening) / math.pi, rel=2e-2)
    assert -sol.tension.min() / track.EA < 2e-5             # it bends, it does not shorten


def test_a_compressed_saddle_is_left_for_the_buckled_minimum():
    # the straight, 2 % compressed band is an equilibrium too (a saddle: its tangent has a
    # negative eigenvalue); handed that state, the stability check walks to the buckle
    from dataclasses import replace
    r, length = 0.3, 3.0
    q = np.array([[0.0, r, 0.0], [length - 0.06, r, 0.0]])
    track = twt.Track(EA=8e7, mass_per_length=0.0, width=0.5, bending_stiffness=200.0)
    seg = twt.TrackSegment([twt.Wheel(r, 1e8)] * 2, track, np.array([[0.0, r, 0.0], [length, r, 0.0]]),
                           elements=40, length=length, gravity=0.0)
    buckled = seg.solve(q)
    straight = np.column_stack([np.linspace(0.0, length - 0.06, 41), np.zeros(41)])
    saddle = replace(buckled, nodes=straight, tension=np.full(40, -0.02 * track.EA))
    out = seg._stable(saddle, q, np.zeros_like(q), 0.0, True, None)
    assert seg.stats.saddles_left == 1
    assert out.converged and np.abs(out.nodes[:, 1]).max() > 0.2
    # the same buckle as the direct solve, or its mirror image (end torques flip sign)
    assert np.allclose(out.forces[:, :2], buckled.forces[:, :2], rtol=0, atol=1e-6 * np.abs(buckled.forces).max())
    assert np.allclose(np.abs(out.forces[:, 2]), np.abs(buckled.forces[:, 2]), rtol=1e-6)


def test_the_compiled_stability_check_agrees_with_lapack():
    # a compressed state's stability (theory.md Sec. 14) is decided inside the compiled solve
    # (block LU of the symmetric part, pivots > 0) instead of a Python re-evaluation and
    # LAPACK's Cholesky: the stiff buckle (EI 4000 N m^2, thrust 2.2e-4 EA) is stable, the
    # straight 2 %-compressed band Newton reaches from a straight start is a saddle
    r, length = 0.3, 3.0
    q0 = np.array([[0.0, r, 0.0], [length, r, 0.0]])
    q = q0 + np.array([[0.0, 0.0, 0.0], [-0.06, 0.0, 0.0]])
    track = twt.Track(EA=8e7, mass_per_length=0.0, width=0.5, bending_stiffness=4000.0)

    def make():
        return twt.TrackSegment([twt.Wheel(r, 1e8)] * 2, track, q0, elements=40, length=length, gravity=0.0)

    def lapack_says(seg, sol):
        ctx = seg._context(q, np.zeros_like(q), 0.0, seg._committed.mesh)
        ev = seg._evaluate(np.array(sol.nodes), ctx, seg._committed.shear)
        return seg._symmetric_part_is_definite(seg._stiffness_band(ev), seg._kl)

    seg = make()
    buckled = seg.solve(q)
    assert buckled.tension.min() < -1e-4 * track.EA          # compressed enough to be checked
    assert buckled._definite == 1 and lapack_says(seg, buckled)
    assert seg.stats.stability_checks == 1 and seg.stats.saddles_left == 0
    seg = make()
    seg._initial_nodes = lambda ctx, base: np.column_stack([np.linspace(ctx.A[0], ctx.B[0], 41),
                                                            np.linspace(ctx.A[1], ctx.B[1], 41)])
    straight = seg._solve_fast(q, np.zeros_like(q), 0.0, True, None)
    assert np.ptp(straight.nodes[:, 1]) == 0.0 and straight.tension.min() < -0.019 * track.EA
    assert straight._definite == 0 and not lapack_says(seg, straight)
