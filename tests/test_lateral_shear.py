"""Lateral shear of the segment (spec three-d.md Sec. 3, docs/theory.md "Lateral shear"): the planar
model bitwise without it, compiled against reference path, the lateral forces against an independent
quadrature of the solution's own ground records, the exact derivatives against central differences,
the Coulomb limit, the turning track's traction loss, the mirror, and the input checks."""
from __future__ import annotations

import numpy as np
import pytest

from exudyn_twt.terramechanics import _soil_laws

from conftest import RADIUS, make_segment, seven_wheel_states

DT = 2e-3


def yaw(q, v0=0.3, rate=0.5):
    """A rigid hull's lateral velocity at the wheels: drift v0 [m/s] plus yaw rate [1/s] about wheel 4."""
    return v0 + rate * (q[:, 0] - q[3, 0])


def roll(seg, steps, lateral=yaw, bounce=1e-4):
    """Roll at 2 m/s with slip, the 4th wheel bouncing, committing each step; returns the solutions."""
    q = seven_wheel_states()
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 2.0, -2.1 / RADIUS
    sols = []
    for k in range(steps):
        q[:, 0] += qd[:, 0] * DT
        q[:, 2] += qd[:, 2] * DT
        q[3, 1] += bounce * np.sin(k)
        sol = seg.solve(q, qd, DT, lateral_velocity=None if lateral is None else lateral(q))
        sols.append(sol)
        seg.commit(sol)
    return sols, q, qd


def test_no_lateral_velocity_is_the_planar_model_bitwise():
    runs = []
    for lat in (None, lambda q: np.zeros(7)):
        seg = make_segment()
        sols, q, qd = roll(seg, 6, lateral=lat)
        assert not np.any(seg.lateral_shear_field.values)
        runs.append(sols)
    for a, b in zip(*runs):
        assert b.lateral is None and a.lateral is None
        for name in ("forces", "jacobian", "damping", "nodes", "tension", "ground_force"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
        for name in ("x", "z", "sinkage", "pressure", "shear", "shear_displacement", "weight", "element"):
            assert np.array_equal(a.ground[name], b.ground[name]), name


def test_compiled_and_reference_paths_agree_over_committed_steps():
    # measured: in-plane forces 8.5e-15, lateral forces 2.2e-15, roll moments 2.0e-15 of their largest
    runs = []
    for fast in (True, False):
        seg = make_segment(fast=fast)
        sols, q, qd = roll(seg, 10)
        assert (seg.stats.fast if fast else seg.stats.reference) == 10
        runs.append((sols, seg))
    (fa, sa), (fb, sb) = runs
    for a, b in zip(fa, fb):
        assert np.abs(a.forces - b.forces).max() < 1e-12 * np.abs(b.forces).max()
        assert np.abs(a.lateral_forces - b.lateral_forces).max() < 1e-12 * np.abs(b.lateral_forces).max()
        assert np.abs(a.lateral_moments - b.lateral_moments).max() < 1e-12 * np.abs(b.lateral_moments).max()
    # the committed lateral fields are the same and not zero (j_y has grown over 10 steps)
    ya, yb = sa.lateral_shear_field, sb.lateral_shear_field
    assert ya.first == yb.first and np.abs(ya.values).max() > 5e-3
    assert np.abs(ya.values - yb.values).max() < 1e-12 * np.abs(yb.values).max()
    # the reference path's in-plane Jacobian lacks only the wheels' X columns through v_y(X) (the
    # compiled `_fast._lateral` adds them; measured 5.0e-5 of the largest entry); damping: the same
    a, b = fa[-1], fb[-1]
    xcols = np.zeros(21, bool)
    xcols[0::3] = True
    assert np.abs(a.jacobian - b.jacobian)[:, ~xcols].max() < 1e-9 * np.abs(b.jacobian).max()
    assert np.abs(a.jacobian - b.jacobian).max() < 1e-4 * np.abs(b.jacobian).max()
    assert np.abs(a.damping - b.damping).max() < 1e-9 * np.abs(b.damping).max()


def test_lateral_forces_are_the_quadrature_and_keep_force_and_yaw_moment():
    seg = make_segment()
    sols, q, qd = roll(seg, 8)
    sol = sols[-1]
    g, la = sol.ground, sol.lateral
    dF = seg.track.width * g.weight * la.shear            # b W tau_y per ground point
    F, Mz = dF.sum(), (dF * g.x).sum()
    assert abs(sol.lateral_forces.sum() - F) < 1e-12 * np.abs(dF).sum()
    assert abs(sol.lateral_forces @ q[:, 0] - Mz) < 1e-12 * (np.abs(dF) * np.abs(g.x)).sum()
    # roll moments about the wheel centres: the force acts at the ground, below them
    assert np.sum(sol.lateral_moments) == pytest.approx(np.sum(-(g.z * dF)) + sol.lateral_forces @ q[:, 1],
                                                        rel=1e-12)
    # the shear is the resultant law at the records' (p, j_x, j_y, sinkage)
    for k in range(g.x.size):
        tx, ty = _soil_laws.resultant_shear(g.pressure[k], g.shear_displacement[k], la.shear_displacement[k],
                                            g.sinkage[k], seg.soil.cohesion, np.tan(seg.soil.friction_angle),
                                            1.0 / seg.soil.shear_modulus, seg.soil.onset_sinkage)[:2]
        assert tx == g.shear[k] and ty == la.shear[k]


def central(f, x, h):
    cols = []
    for k in range(x.size):
        e = np.zeros(x.size)
        e[k] = h
        cols.append((f(x + e.reshape(x.shape)) - f(x - e.reshape(x.shape))).ravel() / (2 * h))
    return np.array(cols).T


def test_lateral_derivatives_are_exact():
    # central differences of the solve, h = 1e-7 m for q, 1e-6 m/s for qdot, 1e-4 m/s for the lateral
    # velocity (the in-plane forces' dependence on v_y is small against them: smaller steps drown in
    # the Newton tolerance, 7e-5 at 1e-6 m/s; 1.4e-6 at 1e-4 and 1e-3). Measured: d F_y/d q 1.1e-6,
    # d F_y/d qdot 1.7e-6, d F_y/d v_y 2.3e-8 (1e-4: similar), d F/d v_y 1.4e-6, in-plane J 1.6e-6, of the largest entries
    seg = make_segment()
    sols, q, qd = roll(seg, 12)
    vl = yaw(q)
    sol = seg.solve(q, qd, DT, lateral_velocity=vl)
    la = sol.lateral

    def rel(a, b):
        return np.abs(a - b).max() / np.abs(b).max()

    Jy = central(lambda x: seg.solve(x, qd, DT, lateral_velocity=vl).lateral_forces, q, 1e-7)
    Jyd = central(lambda x: seg.solve(q, x, DT, lateral_velocity=vl).lateral_forces, qd, 1e-6)
    Dyy = central(lambda v: seg.solve(q, qd, DT, lateral_velocity=v).lateral_forces, vl, 1e-4)
    Fv = central(lambda v: seg.solve(q, qd, DT, lateral_velocity=v).forces, vl, 1e-4)
    J = central(lambda x: seg.solve(x, qd, DT, lateral_velocity=vl).forces, q, 1e-7)
    assert rel(la.jacobian, Jy) < 1e-5
    assert rel(la.qdot_jacobian, Jyd) < 1e-5
    assert rel(la.damping, Dyy) < 1e-6
    assert rel(la.coupling, Fv) < 1e-5
    assert rel(sol.jacobian, J) < 1e-5
    # every coupling is there: a missing term would fail above (each is a sizeable share)
    assert np.abs(la.coupling).max() > 1e-3 * np.abs(la.damping).max()
    assert np.abs(la.qdot_jacobian).max() > 0.05 * np.abs(la.damping).max()


def test_a_lateral_slide_reaches_the_coulomb_limit():
    # a pure slide at 0.5 m/s for 0.3 s: |j_y| ~ 0.15 m (> 5 K everywhere, K = 0.012 m), j_x ~ 0 (no longitudinal slip):
    # the lateral force is -sign(v_y) integral b (c h + p tan phi) (1 - exp(-|j|/K)) of the records
    seg = make_segment()
    q = seven_wheel_states()
    qd = np.zeros_like(q)
    for _ in range(150):
        sol = seg.solve(q, qd, DT, lateral_velocity=np.full(7, 0.5))
        seg.commit(sol)
    g, la = sol.ground, sol.lateral
    soil = seg.soil
    x = np.clip(g.sinkage / soil.onset_sinkage, 0.0, 1.0)
    strength = soil.cohesion * x * x * (3 - 2 * x) + g.pressure * np.tan(soil.friction_angle)
    jr = np.hypot(g.shear_displacement, la.shear_displacement)
    limit = -(seg.track.width * g.weight * strength * -np.expm1(-jr / soil.shear_modulus)).sum()
    assert np.all(la.shear_displacement[g.pressure > 0] > 5 * soil.shear_modulus)
    assert sol.lateral_forces.sum() == pytest.approx(limit, rel=1e-9)
    coulomb = -(seg.track.width * g.weight * strength).sum()
    assert sol.lateral_forces.sum() == pytest.approx(coulomb, rel=1e-3)    # (1 - exp) is that close to 1


def test_lateral_slip_costs_longitudinal_traction():
    runs = []
    for lat in (None, lambda q: np.full(7, 0.4)):
        seg = make_segment()
        sols, q, qd = roll(seg, 20, lateral=lat)
        runs.append(sols[-1])
    planar, turning = runs
    # the ground's longitudinal force on the track (traction) falls in magnitude with j_y
    tp = (planar.ground.weight * planar.ground.shear).sum()
    tt = (turning.ground.weight * turning.ground.shear).sum()
    assert abs(tt) < 0.9 * abs(tp)
    # and point by point: the resultant law's tau_x at (j_x, j_y) below its value at j_y = 0
    g = turning.ground
    soil = seg.soil
    args = (soil.cohesion, np.tan(soil.friction_angle), 1.0 / soil.shear_modulus, soil.onset_sinkage)
    k = int(np.argmax(np.abs(g.shear_displacement)))
    tx0 = _soil_laws.janosi_hanamoto(g.pressure[k], g.shear_displacement[k], g.sinkage[k], *args)[0]
    assert abs(g.shear[k]) < abs(tx0)


def test_mirror_flips_the_lateral_forces_and_keeps_the_plane_bitwise():
    runs = []
    for sign in (1.0, -1.0):
        seg = make_segment()
        sols, q, qd = roll(seg, 6, lateral=lambda q: sign * yaw(q))
        runs.append(sols)
    for a, b in zip(*runs):
        assert np.array_equal(a.lateral_forces, -b.lateral_forces)
        assert np.array_equal(a.lateral_damping, b.lateral_damping)
        for name in ("forces", "jacobian", "damping", "nodes"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_lateral_velocity_is_checked_before_any_work():
    seg = make_segment()
    q = seven_wheel_states()
    for bad, match in ((np.zeros(6), r"shape \(7,\)"), (np.full(7, np.nan), "finite"), (np.zeros((7, 1)), "shape"),
                       ("fast", "7 numbers")):
        with pytest.raises(ValueError, match="lateral_velocity"):
            seg.solve(q, lateral_velocity=bad)
    assert seg.stats.fast == 0 and seg.stats.reference == 0
    from exudyn_twt.terramechanics.soil_memory import SoilMemory
    mem = make_segment(soil_memory=SoilMemory())
    with pytest.raises(ValueError, match="soil memory"):
        mem.solve(q, lateral_velocity=np.ones(7))


def test_prepared_entry_checks_lateral_velocity_as_solve_does():
    """The adapter's entry (`_solve_prepared`) checks the lateral velocities in one compiled call
    (`_fast.lateral_check`): the same solutions bitwise over committed steps, and the same
    errors, as the public `solve`."""
    from exudyn_twt.element import _fast
    q = seven_wheel_states()
    assert _fast.lateral_check(np.zeros(7), q, np.zeros(0)) == _fast.LATERAL_PLANAR
    assert _fast.lateral_check(np.zeros(7), q, np.array([0.0, 1e-9])) == _fast.LATERAL_OK
    assert _fast.lateral_check(np.r_[np.zeros(6), np.inf], q, np.zeros(0)) == _fast.LATERAL_NOT_FINITE
    unsorted = q.copy()
    unsorted[[2, 3]] = unsorted[[3, 2]]
    assert _fast.lateral_check(np.ones(7), unsorted, np.zeros(0)) == _fast.LATERAL_UNSORTED
    assert _fast.lateral_check(np.ones(7), q, np.zeros(0)) == _fast.LATERAL_OK

    class Prepared:           # `roll`'s solve through the adapter's entry
        def __init__(self, seg):
            self.seg = seg

        def solve(self, q, qd, dt, lateral_velocity=None):
            return self.seg._solve_prepared(q.copy(), qd.copy(), float(dt), True,
                                            None if lateral_velocity is None else np.array(lateral_velocity))

        def commit(self, sol):
            self.seg.commit(sol)

    public, prepared = make_segment(), make_segment()
    sols_a, _, _ = roll(public, 6)
    sols_b, _, _ = roll(Prepared(prepared), 6)
    for a, b in zip(sols_a, sols_b):
        for name in ("forces", "jacobian", "damping", "lateral_forces", "lateral_moments", "lateral_damping"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.array_equal(public.lateral_shear_field.values, prepared.lateral_shear_field.values)
    seg = make_segment()
    qd = np.zeros_like(q)
    with pytest.raises(ValueError, match="lateral_velocity must be finite"):
        seg._solve_prepared(q.copy(), qd, 0.0, True, np.full(7, np.nan))
    with pytest.raises(ValueError, match="strictly ascending in X"):
        seg._solve_prepared(unsorted, qd, 0.0, True, np.ones(7))
    assert seg.stats.fast == 0 and seg.stats.reference == 0
    from exudyn_twt.terramechanics.soil_memory import SoilMemory
    with pytest.raises(ValueError, match="soil memory"):
        make_segment(soil_memory=SoilMemory())._solve_prepared(q.copy(), qd, 0.0, True, np.ones(7))


def test_reversal_law_elastic_range_then_plastic():
    """`_fast.lateral_shear_reversal` (docs/theory.md "Lateral shear", reversal): j_y + d while
    the slip goes on, or reverses within the elastic range c K; from beyond it the reverse slip
    starts at +/- c K (the plastic part is not recovered); odd in (j, d); continuous in d away from
    the elastic range's edge, where the clip is at most exp(-c) of the mobilised shear."""
    from exudyn_twt.element._fast import LATERAL_ELASTIC_RANGE as c, lateral_shear_reversal as rev
    K = 0.012
    cap = c * K
    assert rev(0.01, 0.002, K) == 0.012 and rev(-0.01, -0.002, K) == -0.012          # loading
    assert rev(0.5, 0.002, K) == 0.502                                               # loading beyond c K
    assert rev(0.02, -0.001, K) == 0.019 and rev(-0.02, 0.001, K) == -0.019          # elastic reversal
    assert rev(cap, -1e-4, K) == cap - 1e-4
    assert rev(0.5, -1e-4, K) == cap - 1e-4 and rev(-0.5, 1e-4, K) == -(cap - 1e-4)   # plastic part dropped
    assert rev(0.5, -1.0, K) == cap - 1.0                                            # sheared the other way
    assert rev(0.0, -0.003, K) == -0.003 and rev(0.3, 0.0, K) == 0.3
    # the stress right after a clip: at most exp(-c) of the full shear below the stress before it
    r_before, r_after = 1.0 - np.exp(-0.5 / K), 1.0 - np.exp(-cap / K)
    assert r_before - r_after <= np.exp(-c) * (1 + 1e-9)
