"""The compiled fast path (`exudyn_twt.element._fast`) against the Python reference path.

Every case runs two identical segments side by side, one with ``fast=True`` and one with
``fast=False`` (the reference), through the same sequence of solves and commits, and
compares forces, Jacobian, damping, nodes, tensions, ground samples and the committed
state to 1e-9 of each quantity's largest entry.
"""
from __future__ import annotations

import numpy as np
import pytest
from numba import njit

import exudyn_twt as twt
from exudyn_twt.element import _fast
from exudyn_twt.terramechanics import soils
from exudyn_twt.terramechanics.terrain import Terrain

from conftest import RADIUS, fd_jacobians, seven_wheel_states

RTOL = 1e-9


def pair(pitch=0.19, adaptive=True, elements=24, bending=True, inertia=False, terrain="trapezoid",
         soil="LETE sand", fast=(True, False), **kw):
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=1.27, pitch=pitch,
                      **({} if bending else {"bending_stiffness": 0.0, "pin_stiffness": 0.0}))
    wheels = [twt.Wheel(RADIUS, 2e8) for _ in range(7)]
    ter = Terrain.trapezoid(1.3, 0.04, 0.4, 1.0) if terrain == "trapezoid" else Terrain.flat()
    make = lambda fast: twt.TrackSegment(wheels, track, seven_wheel_states(), soil=soil, terrain=ter,
                                         adaptive=adaptive, elements=elements, pretension=2e4, inertia=inertia,
                                         fast=fast, **kw)
    return make(fast[0]), make(fast[1])


def close(a, b, what, rtol=RTOL):
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    assert a.shape == b.shape, what
    if b.size == 0:
        return
    scale = max(np.abs(b).max(), 1e-300)
    err = np.abs(a - b).max() / scale
    assert err <= rtol, f"{what}: relative difference {err:.2e}"
    return err


def compare(a, b, jacobian=True):
    close(a.forces, b.forces, "forces")
    if jacobian:
        close(a.jacobian, b.jacobian, "jacobian")
        close(a.damping, b.damping, "damping", rtol=RTOL * max(1.0, 1e3 / max(np.abs(b.damping).max(), 1e-300)))
    close(a.nodes, b.nodes, "nodes")
    close(a.s, b.s, "s")
    close(a.tension, b.tension, "tension")
    close(a.ground_force, b.ground_force, "ground force")
    close(a.wheel_contact_forces, b.wheel_contact_forces, "wheel contact forces")
    assert a.length == pytest.approx(b.length, rel=1e-14)
    ga, gb = a.ground, b.ground
    assert np.array_equal(ga.element, gb.element)
    for k in ("x", "z", "sinkage", "pressure", "shear", "shear_displacement", "weight"):
        close(ga[k], gb[k], f"ground {k}")
    assert a.converged and b.converged


def compare_committed(fast, ref):
    cf, cr = fast._committed, ref._committed
    close(cf.nodes, cr.nodes, "committed nodes")
    sf, sr = cf.shear, cr.shear
    assert sf.first == sr.first
    close(sf.values, sr.values, "committed shear field", rtol=1e-8)
    if cr.velocities is not None:
        close(cf.velocities, cr.velocities, "committed velocities", rtol=1e-7)
    if cr.mesh.adaptive:
        assert np.array_equal(cf.mesh.pins, cr.mesh.pins)


def roll(fast, ref, steps, dt=1e-3, speed=2.0, slip=0.05, heave=0.0, check_every=1):
    q = seven_wheel_states()
    for seg in (fast, ref):
        seg.commit(seg.solve(q))
    qd = np.zeros_like(q)
    qd[:, 0] = speed
    qd[:, 2] = -speed / (RADIUS * (1.0 - slip))
    for k in range(steps):
        qd[:, 1] = heave * np.cos(0.05 * k + np.arange(7))
        q = q + qd * dt
        a = fast.solve(q, qd, dt)
        b = ref.solve(q, qd, dt)
        if k % check_every == 0 or k == steps - 1:
            compare(a, b)
        fast.commit(a)
        ref.commit(b)
        if k % check_every == 0:
            compare_committed(fast, ref)
    return a, b


MESHES = [(None, False, 24), (0.19, True, 0), (0.19, False, 0)]
MESH_IDS = ["band", "adaptive pitch", "fixed pitch"]


@pytest.mark.parametrize("pitch,adaptive,elements", MESHES, ids=MESH_IDS)
@pytest.mark.parametrize("bending", [True, False], ids=["bending", "string"])
@pytest.mark.parametrize("terrain", ["trapezoid", "flat"])
def test_rolling_sequence_matches_the_reference(pitch, adaptive, elements, bending, terrain):
    fast, ref = pair(pitch, adaptive, elements or 24, bending=bending, terrain=terrain)
    roll(fast, ref, 120, heave=0.05, check_every=3)
    assert fast.stats.fast >= 100 and fast.stats.reference <= 2          # (a cold first solve may fall back)
    assert ref.stats.fast == 0


@pytest.mark.parametrize("pitch,adaptive,elements", MESHES, ids=MESH_IDS)
def test_rolling_with_inertia_matches_the_reference(pitch, adaptive, elements):
    fast, ref = pair(pitch, adaptive, elements or 24, inertia=True)
    roll(fast, ref, 100, heave=0.1, check_every=2)
    assert fast.stats.fast >= 90


def test_strong_slip_and_band_150_match_the_reference():
    fast, ref = pair(None, False, 150)
    roll(fast, ref, 30, slip=0.5, speed=3.0, check_every=5)


def test_static_and_cold_solves_match_the_reference():
    for pitch, adaptive, elements in MESHES:
        fast, ref = pair(pitch, adaptive, elements or 24)
        q = seven_wheel_states()
        compare(fast.solve(q), ref.solve(q))
        assert fast.stats.fast == 1


def test_fast_jacobian_and_damping_match_finite_differences():
    fast, _ = pair(0.19, True, 24)
    q0 = seven_wheel_states()
    fast.commit(fast.solve(q0))
    qd = np.zeros_like(q0)
    qd[:, 0], qd[:, 2] = 2.0, -2.2 / RADIUS
    qd[2, 1] = 0.3
    q = q0 + np.array([0.002, 0.0, -0.0022 / RADIUS])
    q[5, 1] += 0.003
    sol = fast.solve(q, qd, 1e-3)
    J, Dm = fd_jacobians(fast, q, qd, 1e-3)
    assert fast.stats.reference == 0
    assert np.abs(sol.jacobian - J).max() < 5e-6 * np.abs(sol.jacobian).max()
    assert np.abs(sol.damping - Dm).max() < 5e-6 * max(np.abs(sol.damping).max(), 1.0)
    assert np.abs(sol.damping).max() > 1e3


def test_fast_jacobian_with_inertia_matches_finite_differences():
    fast, _ = pair(None, False, 20, inertia=True)
    q = seven_wheel_states()
    fast.commit(fast.solve(q))
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 1.0, -1.05 / RADIUS
    for _ in range(3):
        q = q + qd * 1e-3
        fast.commit(fast.solve(q, qd, 1e-3))
    q = q + qd * 1e-3
    q[3, 1] -= 0.002
    sol = fast.solve(q, qd, 1e-3)
    J, Dm = fd_jacobians(fast, q, qd, 1e-3)
    assert fast.stats.reference == 0
    assert np.abs(sol.jacobian - J).max() < 5e-6 * np.abs(sol.jacobian).max()
    assert np.abs(sol.damping - Dm).max() < 5e-6 * max(np.abs(sol.damping).max(), 1.0)


@pytest.mark.parametrize("fast_path", [True, False], ids=["fast", "reference"])
def test_forces_only_solve(fast_path):
    seg, ref = pair()
    seg = seg if fast_path else ref
    q = seven_wheel_states()
    seg.commit(seg.solve(q))
    q = q + np.array([0.001, -0.001, -0.001 / RADIUS])
    a = seg.solve(q, jacobian=False)
    assert a.jacobian is None and a.damping is None
    b = seg.solve(q)
    assert np.allclose(a.forces, b.forces, rtol=0, atol=1e-9 * np.abs(b.forces).max())
    seg.commit(a)                                   # a forces-only solution can be committed
    seg.solve(q + 1e-4)


def test_warm_start_from_the_last_trial():
    seg, _ = pair(warm_start=True)
    cold, _ = pair(warm_start=False)
    q = seven_wheel_states()
    for s in (seg, cold):
        s.commit(s.solve(q))
    q1 = q + np.array([0.004, 0.0, -0.004 / RADIUS])
    a = seg.solve(q1)
    b = seg.solve(q1 + 1e-6)            # next to the trial: starts there, not at the committed state
    c = cold.solve(q1 + 1e-6)
    assert b.iterations < c.iterations
    assert np.allclose(b.forces, c.forces, rtol=0, atol=1e-8 * np.abs(c.forces).max())
    again = seg.solve(q1 + 1e-6)        # repeating the last call repeats its result
    assert np.array_equal(again.forces, b.forces) and np.array_equal(again.jacobian, b.jacobian)
    assert a.converged


def test_other_soil_laws_use_the_reference_path(monkeypatch):
    from exudyn_twt.element.core import compiled
    monkeypatch.setattr(compiled, "_WARNED_SOILS", set())
    sand = soils.get("LETE sand")

    class Wrapped:                   # a custom SoilLaw (same numbers, not a BekkerSoil)
        name = "wrapped"
        onset_sinkage = sand.onset_sinkage

        def pressure(self, sinkage, width):
            return sand.pressure(sinkage, width)

        def shear_stress(self, p, j, sinkage):
            return sand.shear_stress(p, j, sinkage)

    with pytest.warns(RuntimeWarning, match="'wrapped' .* no compiled form"):
        fast, ref = pair(soil=Wrapped())
    q = seven_wheel_states()
    sol = fast.solve(q)
    assert fast.stats.fast == 0 and fast.stats.reference == 1
    compare(sol, pair()[1].solve(q))


def test_a_failed_fast_newton_continues_compiled_as_the_reference_path_does():
    # one Newton iteration is not enough here: both paths then run the pseudo-time
    # continuation from the same start (docs/theory.md Sec. 14), the compiled one without
    # handing over, and the two agree to the comparison's 1e-9 (the same steps; only the LU
    # differs: block LU without pivoting against LAPACK's)
    fast, ref = pair(max_iterations=1)
    q = seven_wheel_states()
    a = fast.solve(q)
    b = ref.solve(q)
    assert a.converged and fast.stats.fallbacks == {} and fast.stats.continuations == 1
    assert fast.stats.fast == 1 and fast.stats.reference == 0
    assert a.iterations == b.iterations > 1                 # Newton's one, then the continuation's solves
    compare(a, b)
    # a solve Newton converges alone is not counted
    fast.max_iterations = 60
    fast.solve(q)
    assert fast.stats.continuations == 1


def test_a_continuation_from_a_rut_with_soil_memory_runs_compiled():
    # the memory's reload and rut branches, with the memory window check after the
    # continuation (`_fast.memory_end_forces`); against the reference path's continuation
    from test_soil_memory import seeded_memory, three_wheels
    a_seg, q = three_wheels(seeded_memory(settled=0.6))
    b_seg = three_wheels(seeded_memory(settled=0.6), fast=False)[0]
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 2.0, -2.2 / RADIUS
    for seg in (a_seg, b_seg):
        seg.max_iterations = 1
    a, b = a_seg.solve(q, qd, 1e-3), b_seg.solve(q, qd, 1e-3)
    assert a_seg.stats.continuations == 1 and a_seg.stats.fallbacks == {} and a_seg.stats.reference == 0
    compare(a, b)


def test_without_a_continuation_budget_a_failed_newton_raises():
    # continuation_steps = 0: neither path may continue, and the solve says so (no silent
    # garbage); the compiled path's hand-over is counted
    fast, ref = pair(max_iterations=1, continuation_steps=0)
    q = seven_wheel_states()
    for seg in (fast, ref):
        with pytest.raises(twt.TrackSolveError, match="did not converge"):
            seg.solve(q)
    assert fast.stats.fallbacks == {"newton": 1} and fast.stats.continuations == 0


def test_every_fallback_status_has_a_name():
    # segment.stats.fallbacks is keyed by names, one per status code of the compiled solve
    # that hands over to the reference path (FAIL_WORK only grows the work arrays)
    from exudyn_twt.element.core.compiled import FALLBACK_REASONS
    codes = {getattr(_fast, k) for k in dir(_fast) if k.startswith("FAIL_") and k != "FAIL_WORK"}
    assert set(FALLBACK_REASONS) == codes
    assert len(set(FALLBACK_REASONS.values())) == len(codes)
    assert all(isinstance(v, str) and v.isidentifier() for v in FALLBACK_REASONS.values())


def test_fast_path_can_be_switched_off_for_the_module(monkeypatch):
    from exudyn_twt.element import segment
    monkeypatch.setattr(segment, "FAST_PATH", False)
    seg, _ = pair(fast=(None, None))
    seg.solve(seven_wheel_states())
    assert seg.stats.fast == 0 and seg.stats.reference == 1


def test_compiled_free_span_matches_its_reference():
    track = twt.Track(EA=8e7, mass_per_length=190.0, width=1.27, pitch=0.19)
    q = np.array([[3.1, 0.5, 0.0], [1.0, 0.75, 0.0]])
    span = twt.TrackSpan(twt.Wheel(0.32, 3e8), twt.Wheel(0.12, 3e8), track, q, pretension=4e4)
    for dq in (np.zeros((2, 3)), np.array([[0.01, -0.02, 0.3], [0.0, 0.01, -0.2]]),
               np.array([[0.0, 0.0, -0.01], [0.0, 0.0, 0.0]])):          # the last one slack
        a, b = span.solve(q + dq), span._solve_reference(q + dq)
        for k in ("forces", "jacobian", "damping", "nodes", "s", "tension", "weight_force", "ground_force"):
            close(getattr(a, k), getattr(b, k), k, rtol=1e-13)
        assert a.length == b.length
        span.commit(a)
    with pytest.raises(ValueError, match="not finite"):
        span.solve(np.array([[np.nan, 0.5, 0.0], [1.0, 0.75, 0.0]]))


def test_a_fast_solution_owns_its_arrays():
    """A solution's arrays (made when first read) are not overwritten by later solves."""
    fast, ref = pair()
    q = seven_wheel_states()
    for seg in (fast, ref):
        seg.commit(seg.solve(q))
    q1 = q + np.array([0.002, -0.001, -0.002 / RADIUS])
    a = fast.solve(q1)                               # no field read yet
    fast.solve(q1 + 0.003)
    fast.solve(q1 - 0.002, jacobian=False)
    compare(a, ref.solve(q1))
    b = fast.solve(q1)
    assert b.forces is not a.forces and not np.shares_memory(b.jacobian, a.jacobian)
    fast.commit(a)                                   # an older trial of the same step commits
    ref.commit(ref.solve(q1))
    compare_committed(fast, ref)


def test_one_compiled_signature_of_the_solve_kernel():
    """Cold, warm, forces-only solves and a base made by the reference path all call the same
    compiled specialisation (a second one would double the first-call compile time)."""
    fast, _ = pair()
    q = seven_wheel_states()
    fast._fast_ok = False                            # the cold solve on the reference path
    fast.commit(fast.solve(q))
    fast._fast_ok = True
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 1.0, -1.0 / RADIUS
    for k in range(3):
        q = q + qd * 1e-3
        fast.solve(q, qd, 1e-3, jacobian=(k != 1))
        fast.commit(fast.solve(q, qd, 1e-3))
    assert fast.stats.reference == 1 and fast.stats.fast >= 6
    assert len(_fast.solve_kernel.signatures) == 1


def test_output_arrays_are_reused_once_nothing_references_them():
    from exudyn_twt.element import segment
    fast, ref = pair()
    q = seven_wheel_states()
    fast.commit(fast.solve(q))
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 1.0, -1.0 / RADIUS
    buffers, kept = set(), []
    for k in range(12):
        q = q + qd * 1e-3
        sol = fast.solve(q, qd, 1e-3)
        buffers.add(id(sol._out))
        if k == 3:
            kept.append((sol, sol.forces.copy(), sol.jacobian.copy()))   # held by the caller: never reused
        fast.commit(sol)
    assert len(buffers) <= segment._POOL_SIZE
    sol, forces, jac = kept[0]
    assert np.array_equal(sol.forces, forces) and np.array_equal(sol.jacobian, jac)


@njit(cache=True)
def _interp(x, xp, fp):
    return _fast._interp(x, xp, fp)       # a kernel without a Python entry (no_cpython_wrapper)


def test_scalar_interp_is_numpys_interp_to_the_bit():
    """`_fast._interp` (the predictor's re-mesh interpolation) against np.interp on
    non-decreasing sample points with repeats, outside, on and between them, and NaN."""
    rng = np.random.default_rng(7)
    for _ in range(300):
        n = int(rng.integers(2, 10))
        xp = np.sort(np.round(rng.uniform(0.0, 3.0, n), 1))      # rounding makes repeats
        fp = rng.normal(size=n)
        for x in np.concatenate([rng.uniform(-1.0, 4.0, 6), xp, [np.nan, -np.inf, np.inf]]):
            want = np.interp(x, xp, fp)
            got = _interp(x, xp, fp)
            assert got == want or (np.isnan(got) and np.isnan(want)), (x, xp, fp, got, want)


@pytest.mark.parametrize("fast", [True, False])
def test_a_forces_only_solve_across_a_re_mesh_leaves_no_misfit_predictor(fast):
    # after a commit that moved the pins, a forces-only solve (jacobian=False) keeps its base's
    # sensitivities, which belong to the old mesh; the next full solve must not predict from
    # them (the reference path raised "operands could not be broadcast" at the first re-mesh)
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=1.27, pitch=0.19)
    q = seven_wheel_states()
    seg = twt.TrackSegment([twt.Wheel(RADIUS, 2e8) for _ in range(7)], track, q, soil="LETE sand",
                           terrain=Terrain.trapezoid(1.3, 0.04, 0.4, 1.0), pretension=2e4, fast=fast)
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 5.0, -5.0 / (RADIUS * 0.998)
    seg.commit(seg.solve(q))
    remeshed = 0
    for _ in range(60):
        q = q + qd * 1e-3
        seg.solve(q + 1e-4, qd, 1e-3, jacobian=False)
        sol = seg.solve(q, qd, 1e-3)
        assert sol.converged
        before = seg._committed.mesh
        seg.commit(sol)
        remeshed += seg._committed.mesh is not before and not seg._committed.same_topology
    assert remeshed >= 2


FIELDS = ("forces", "jacobian", "damping", "nodes", "s", "tension", "ground_force", "wheel_contact_forces")


@pytest.mark.parametrize("pitch", [0.19, None])
def test_the_prepared_entry_gives_the_solution_of_solve_bit_for_bit(pitch):
    """`TrackSegment._solve_prepared` (the Exudyn adapter's and the loop's entry) against the
    public `solve`: two identical segments rolled through the same steps (a forces-only trial
    solve, then a full solve that is committed), every field bitwise equal, also the cold first
    solve and the committed shear field."""
    checked, prepared = pair(pitch=pitch, elements=30, fast=(True, True))
    q = seven_wheel_states()
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 2.0, -2.0 / (RADIUS * 0.99)
    dt = 1e-3
    for step in range(12):
        trial = q + qd * dt + 1e-4 * np.sin(np.arange(q.size) + step).reshape(q.shape)
        q = q + qd * dt
        a0 = checked.solve(trial, qd, dt, jacobian=False)
        b0 = prepared._solve_prepared(trial.copy(), qd.copy(), dt, False)
        a, b = checked.solve(q, qd, dt), prepared._solve_prepared(q.copy(), qd.copy(), dt, True)
        for x, y, jac in ((a0, b0, False), (a, b, True)):
            for name in FIELDS:
                if jac or name not in ("jacobian", "damping"):
                    assert np.array_equal(getattr(x, name), getattr(y, name)), (step, name)
            assert (x.iterations, x.residual) == (y.iterations, y.residual)
        assert b0.jacobian is None and b.jacobian is not None
        checked.commit(a)
        prepared.commit(b)
        assert np.array_equal(checked.shear_field.values, prepared.shear_field.values)
    assert checked.stats == prepared.stats and prepared.stats.fast == 24


def test_the_prepared_entry_refuses_a_state_that_is_not_finite_as_solve_does():
    seg, _ = pair(fast=(True, True))
    q = seven_wheel_states()
    seg.commit(seg.solve(q))
    bad = q.copy()
    bad[2, 1] = np.nan
    with pytest.raises(ValueError) as checked:
        seg.solve(bad, np.zeros_like(q), 1e-3)
    with pytest.raises(ValueError) as prepared:
        seg._solve_prepared(bad, np.zeros_like(q), 1e-3, True)
    assert str(prepared.value) == str(checked.value) and "q[2, 1] is not finite" in str(checked.value)
    qd = np.zeros_like(q)
    qd[4, 2] = np.inf
    with pytest.raises(ValueError, match=r"qdot\[4, 2\] is not finite"):
        seg._solve_prepared(q.copy(), qd, 1e-3, True)


def test_the_segment_keeps_its_own_reference_state():
    # a caller that advances the array it gave as q_ref in place changes neither path's
    # reference (the wheels' reference spins enter both): the two paths still agree
    from test_soil_memory import three_wheels
    forces = {}
    for fast in (True, False):
        seg, q = three_wheels(None, fast=fast)
        assert seg.q_ref is not q
        qd = np.zeros_like(q)
        qd[:, 0], qd[:, 2] = 2.0, -2.0 / RADIUS
        q[:, 2] += 2e-3
        forces[fast] = seg.solve(q, qd, 1e-3).forces.copy()
    close(forces[True], forces[False], "forces")
