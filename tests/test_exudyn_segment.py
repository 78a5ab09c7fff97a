"""The real TrackSegment in Exudyn: the two-wheel rig of examples/add_segment_to_model.py.

Fixed steps (adaptiveStep = False), GeneralizedAlpha and TrapezoidalIndex2, full Newton.
The tests print nothing; the iteration counts and wall times of these rigs:
benchmarks/bench_exudyn.py.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pytest

_HERE = Path(__file__).resolve().parent
_ROOT = _HERE.parent
for _p in (str(_ROOT), str(_HERE)):
    if _p not in sys.path:
        sys.path.insert(0, _p)

import exudyn as exu  # noqa: E402

pytest.importorskip("exudyn_twt.element.segment")

import exudyn_twt as twt  # noqa: E402
from _fake_segment import WrongSign  # noqa: E402
from conftest import load_example  # noqa: E402
from exudyn_twt.adapter.exudyn import TrackElementError, validate_graphics_data  # noqa: E402

SOLVERS = [exu.DynamicSolverType.GeneralizedAlpha, exu.DynamicSolverType.TrapezoidalIndex2]
SOLVER_IDS = ["GeneralizedAlpha", "TrapezoidalIndex2"]


example = load_example("add_segment_to_model")


def run(mbs, solver, end_time, *, step=1e-3, numerical_epsilon=None, max_iterations=None, solution_file=None):
    ss = example.simulation_settings(end_time, step, solution_file)
    if numerical_epsilon is not None:
        ss.timeIntegration.newton.numericalDifferentiation.relativeEpsilon = numerical_epsilon
    if max_iterations is not None:
        ss.timeIntegration.newton.maxIterations = max_iterations
    t0 = time.perf_counter()
    mbs.SolveDynamic(ss, solverType=solver)
    wall = time.perf_counter() - t0
    it = mbs.sys["dynamicSolver"].it
    return wall, it.newtonStepsCount / ss.timeIntegration.numberOfSteps


@pytest.mark.parametrize("solver", SOLVERS, ids=SOLVER_IDS)
def test_rig_settles_to_the_standalone_static_equilibrium(solver):
    SC, mbs, h, info = example.build_model()
    _, it = run(mbs, solver, 0.3)
    hist = h.history()
    q, v = h.current_state()
    assert np.abs(v[:, :2]).max() < 2e-3 and abs(v[0, 2]) < 1e-2     # settled
    # the element's last committed forces = the standalone solve at that wheel state
    sol = h.segment.solve(q, v, 0.0)
    Fmax = np.abs(sol.forces).max()
    # (dt = 0 here: the residual creep, |v| < 2e-3 m/s over the last 1 ms step, moves the
    # shear displacement by ~1e-6 m, measured 3.3e-7 of the largest force; the soil's vertical
    # damping carries at most R |v_z| per unit area of it, R b L |v_z| in all: 6.4 N, measured
    # 0.38 N of 10.8 kN, docs/theory.md Sec. 17)
    creep = h.segment.soil.vertical_damping * np.abs(v[:, 1]).max() * h.segment.track.width * (q[-1, 0] - q[0, 0])
    assert np.allclose(hist.forces[-1], sol.forces, rtol=1e-6, atol=1e-6 * Fmax + creep)
    # ... which carry the rig (the track's own weight rests on the soil)
    W = info["supported_weight"]
    assert sol.forces[:, 1].sum() == pytest.approx(W, rel=2e-3)
    assert abs(sol.forces[:, 0].sum()) < 2e-3 * W
    assert abs(sol.forces[:, 2].sum()) < 2e-3 * W * 0.3175             # coupled wheels: no net torque
    # cache: one solve per distinct state, Jacobian from the cache, commits = steps + 1
    st = h.stats
    assert st.cache_hits >= st.jacobian_calls and st.solves == st.force_calls and st.commit_resolves == 0
    assert st.commits == 301
    assert it < 2.0


@pytest.mark.parametrize("solver", SOLVERS, ids=SOLVER_IDS)
def test_analytic_jacobian_needs_no_more_iterations_than_numerical(solver):
    T = 0.03
    SC, mbs, h, info = example.build_model()
    _, it_a = run(mbs, solver, T)
    q_a, _ = h.current_state()
    SC2, mbs2, h2, _ = example.build_model(jacobian=False)
    # relativeEpsilon 1e-6 instead of the default 1e-7: the element's forces carry the
    # internal Newton's round-off (tolerance 1e-10 relative); with 1e-7 the numerical
    # velocity derivative (through j = v dt) is noise-dominated (2.2 vs 2.0 it/step)
    _, it_n = run(mbs2, solver, T, numerical_epsilon=1e-6)
    q_n, _ = h2.current_state()
    # over this transient both take 2.0 it/step; later, at rest, the analytic Jacobian
    # needs fewer (1.3-1.4 vs 2.0, see benchmarks/bench_exudyn.py): never more
    assert it_a < 2.2
    assert it_a <= it_n + 0.1
    assert np.abs(q_a[:, 1] - q_n[:, 1]).max() < 1e-4            # same vertical response


def test_jacobian_user_function_is_minus_the_force_derivative():
    SC, mbs, h, info = example.build_model()
    run(mbs, SOLVERS[0], 0.01)
    n = 3 * h.n_wheels
    q = list(np.asarray(mbs.systemData.GetODE2Coordinates())[mbs.systemData.GetObjectLTGODE2(h.object_number)])
    v = list(np.asarray(mbs.systemData.GetODE2Coordinates_t())[mbs.systemData.GetObjectLTGODE2(h.object_number)])
    t = mbs.systemData.GetTime()
    h.reset()                                   # new time base: dt = 0 for this probe ...
    h._t_accepted = t - 1e-3                    # ... then a step of 1 ms, as in the run
    fq, fv = 0.37, 1.9e3
    Jx = h._jacobian_uf(mbs, t, h.object_number, q, v, fq, fv)
    eps_q, eps_v = 1e-7, 1e-5
    Jfd = np.zeros((n, n))
    for k in range(n):
        qp, qm, vp, vm = list(q), list(q), list(v), list(v)
        qp[k] += eps_q
        qm[k] -= eps_q
        vp[k] += eps_v
        vm[k] -= eps_v
        dFq = (h._force_uf(mbs, t, 0, qp, v) - h._force_uf(mbs, t, 0, qm, v)) / (2 * eps_q)
        dFv = (h._force_uf(mbs, t, 0, q, vp) - h._force_uf(mbs, t, 0, q, vm)) / (2 * eps_v)
        Jfd[:, k] = -(fq * dFq + fv * dFv)
    # both terms matter here (|fv * dF/dqdot| ~ |fq * dF/dq|): a wrong sign or a missing
    # velocity part fails by O(1); the tolerance allows the core's Jacobian accuracy
    # (about 1.5e-4 of the largest entry at the time of writing)
    assert np.abs(fv * np.asarray(h.segment.solve(*h.absolute(q, v), 1e-3).damping)).max() > 0.1 * np.abs(Jfd).max()
    assert np.abs(Jx - Jfd).max() < 2e-3 * np.abs(Jfd).max()


@pytest.mark.parametrize("solver", SOLVERS, ids=SOLVER_IDS)
def test_wrong_jacobian_sign_does_not_converge_properly(solver):
    # 2 ms steps: with the right sign 2 Newton iterations per step; with the wrong sign
    # Newton diverges at the first ground contact (at 1 ms the rig's masses still pull
    # it through, with 4.9 instead of 2.0 iterations per step)
    SC, mbs, h, info = example.build_model()
    _, it_ok = run(mbs, solver, 0.02, step=2e-3)
    assert it_ok < 2.5
    SC, mbs, h, info = example.build_model()
    h.segment = WrongSign(h.segment)
    failed, it_bad = False, np.inf
    try:
        _, it_bad = run(mbs, solver, 0.02, step=2e-3)
    except Exception:
        failed = True
    assert failed or it_bad > 2.0 * it_ok


def test_graphics_of_the_real_element(tmp_path):
    SC, mbs, h, info = example.build_model()
    run(mbs, SOLVERS[0], 0.02, solution_file=tmp_path / "sol.txt")
    from exudyn.utilities import LoadSolutionFile, SetSolutionState
    sol = LoadSolutionFile(str(tmp_path / "sol.txt"), verbose=False)
    SetSolutionState(mbs, sol, 10, exu.ConfigurationType.Visualization, sendRedrawSignal=False)
    gd = h.graphics_data(mbs, h.object_number)
    types = [d["type"] for d in gd]
    assert types.count("Circle") == h.history().nodes.shape[1]      # one per pin / node
    assert "Line" in types and "TriangleList" in types               # links, pressure
    validate_graphics_data(None, gd)


def test_example_runs_headless(tmp_path, capsys):
    hist = example.main(["--end-time", "0.02", "--solution-file", str(tmp_path / "ex.txt")])
    out = capsys.readouterr().out
    assert "Newton iterations per step" in out and "sum F_Z" in out
    assert len(hist.time) == 21 and np.all(np.isfinite(hist.forces))


def test_pitch_track_in_exudyn():
    SC, mbs, h, info = example.build_model(pitch=0.19)
    wall, it = run(mbs, SOLVERS[1], 0.05)
    hist = h.history()
    assert it < 2.5
    assert h.stats.commits == 51 and h.stats.commit_resolves == 0
    assert hist.nodes.shape[0] == 51 and np.all(np.isfinite(hist.forces))


@pytest.mark.skipif(not __import__("os").environ.get("DISPLAY"), reason="needs a display (e.g. xvfb-run)")
def test_renderer_calls_the_graphics_user_function(tmp_path):
    SC, mbs, h, info = example.build_model()
    calls = []
    draw = h.graphics_data

    def counting(mbs_, item):
        calls.append(item)
        return draw(mbs_, item)
    mbs.SetObjectParameter(h.object_number, "VgraphicsDataUserFunction", counting)
    SC.visualizationSettings.exportImages.saveImageFileName = str(tmp_path / "frame")
    SC.renderer.Start()
    try:
        run(mbs, SOLVERS[0], 0.1, solution_file=tmp_path / "sol.txt")
        time.sleep(0.5)
        from exudyn.utilities import LoadSolutionFile, SetSolutionState
        sol = LoadSolutionFile(str(tmp_path / "sol.txt"), verbose=False)
        n0 = len(calls)
        SetSolutionState(mbs, sol, 50, exu.ConfigurationType.Visualization)   # as SolutionViewer does
        SC.renderer.RedrawAndSaveImage()
        time.sleep(0.3)
    finally:
        SC.renderer.Stop()
    assert n0 > 0 and len(calls) > n0


def test_internal_solver_failure_is_reported_with_time_name_and_residual():
    SC, mbs, h, info = example.build_model()
    run(mbs, SOLVERS[0], 0.005)                  # a few good steps first
    h.segment.max_iterations = 0                 # then starve the internal Newton ...
    h.segment.continuation_steps = 0             # ... and its continuation
    with pytest.raises(exu.ExudynError) as info_:
        run(mbs, SOLVERS[0], 0.005)
    msg = str(info_.value)
    assert "rigTrack" in msg and "t = " in msg and "residual = " in msg
    err = h.last_error
    assert err is not None and err.name == "rigTrack" and err.residual > 0
    assert isinstance(err.__cause__, twt.TrackSolveError)


@pytest.mark.parametrize("elements", [100, 200])
def test_rig_with_fine_band_meshes_runs(elements):
    # the string stopped at t = 5 ms with 100 elements (internal residual 7e-3); with the
    # default bending stiffness the rig settles (measured 0.3 s: sum F_Z / W = 0.9991)
    SC, mbs, h, info = example.build_model(elements=elements)
    run(mbs, SOLVERS[0], 0.05)
    F = h.history().forces[-1]
    assert h.stats.commits >= 50
    assert F[:, 1].sum() == pytest.approx(info["supported_weight"], rel=0.1)


def test_an_unsolvable_trial_state_can_be_rejected_and_retried_smaller():
    # with reject_unsolved, a trial state the segment cannot solve returns NaN (never a
    # stand-in), Exudyn's Newton fails and its adaptive step control retries the step
    SC, mbs, h, info = example.build_model()
    h.reject_unsolved = True
    seg = h.segment
    solve = seg.solve
    state = {"failed": 0}

    def flaky(q, qdot=None, dt=0.0, jacobian=True):
        t = mbs.systemData.GetTime()
        if dt > 1.5e-3 and 0.02 < t < 0.03 and state["failed"] < 2:
            state["failed"] += 1
            raise twt.TrackSolveError("injected", residual=1.0)
        return solve(q, qdot, dt, jacobian=jacobian)

    seg.solve = flaky
    ss = example.simulation_settings(0.05, 2e-3)
    ss.timeIntegration.adaptiveStep = True
    mbs.SolveDynamic(ss, solverType=SOLVERS[0])
    assert state["failed"] == 2 and h.stats.unsolved_trials >= 2   # force and Jacobian calls counted
    assert h.stats.rejected_steps >= 1 and abs(mbs.systemData.GetTime() - 0.05) < 1e-9
    assert h.last_solution.converged and np.all(np.isfinite(h.last_solution.forces))


def test_without_reject_unsolved_a_failure_stops_the_run():
    SC, mbs, h, info = example.build_model()
    seg = h.segment
    solve = seg.solve

    def broken(q, qdot=None, dt=0.0, jacobian=True):
        if dt > 0.0 and mbs.systemData.GetTime() > 0.01:
            raise twt.TrackSolveError("injected", residual=1.0)
        return solve(q, qdot, dt, jacobian=jacobian)

    seg.solve = broken
    with pytest.raises(exu.ExudynError):
        mbs.SolveDynamic(example.simulation_settings(0.05, 2e-3), solverType=SOLVERS[0])
    assert h.stats.unsolved_trials == 0 and "injected" in str(h.last_error)


def test_lazy_jacobian_condenses_once_per_step_under_modified_newton():
    # with Exudyn's modified Newton (one Jacobian per step, at the first iteration's state)
    # the adapter's lazy_jacobian condenses only in each step's first solve; the run follows
    # the eager one to the internal tolerance, and every Jacobian Exudyn received is the
    # full solve's at its state
    def rig(lazy):
        SC, mbs, h, info = example.build_model()
        h.lazy_jacobian = lazy
        seg = h.segment
        calls = {True: 0, False: 0}
        solve = seg.solve

        def counting(q, qdot=None, dt=0.0, jacobian=True):
            calls[bool(jacobian)] += 1
            return solve(q, qdot, dt, jacobian=jacobian)

        seg.solve = counting
        checked = []
        jac_uf = h._jacobian_uf

        def checking(mbs_, t, item, q, q_t, f2, f2t):
            out = jac_uf(mbs_, t, item, q, q_t, f2, f2t)
            if len(checked) < 5:
                qa, va = h.absolute(q, q_t)
                full = solve(qa, va, h._step_size(t))
                checked.append(np.abs(out + f2 * full.jacobian + f2t * full.damping).max()
                               / np.abs(f2 * full.jacobian).max())
            return out

        h._jacobian_uf = checking
        mbs.SetObjectParameter(h.object_number, "jacobianUserFunction", checking)
        ss = example.simulation_settings(0.1, 1e-3, None)
        ss.timeIntegration.newton.useModifiedNewton = True
        ss.timeIntegration.newton.modifiedNewtonJacUpdatePerStep = True
        ss.timeIntegration.newton.relativeTolerance = 1e-10
        mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
        return h, calls, checked, h.current_state()[0]

    h0, eager, _, q_eager = rig(False)
    h1, lazy, checked, q_lazy = rig(True)
    steps = h1.stats.commits - 1
    assert eager[False] == 0 and eager[True] == h0.stats.solves
    assert lazy[False] > 0.5 * steps                                 # the later iterations: forces only
    assert lazy[True] <= steps + 2 + lazy[False] // 20               # about one condensation per step
    assert abs(h1.stats.force_calls - h0.stats.force_calls) <= 0.05 * h0.stats.force_calls   # Newton alike
    # (measured 3e-14; before the commit kept a shear grid point lying at B to round-off,
    # the rig's first commit could drop its history on the last bit of L: 3e-6 m here)
    assert np.allclose(q_lazy, q_eager, rtol=0, atol=1e-10)
    assert len(checked) == 5 and max(checked) < 1e-9


def test_the_adapter_takes_the_prepared_entry_and_refuses_a_bad_state_as_before():
    """The adapter calls the segment's pre-validated entry with its own arrays (no second
    check, no copy); a state that is not finite still stops with the segment's own error,
    named by the element, as through the checked `solve`."""
    SC, mbs, h, info = example.build_model()
    run(mbs, SOLVERS[0], 0.005)
    seg = h.segment
    assert h._prepared_entry(seg) is not None
    n = 3 * seg.n_wheels
    q, v = [0.0] * n, [0.0] * n
    q[4] = float("nan")
    t = h._t_accepted + 1e-3
    with pytest.raises(TrackElementError) as prepared:
        h._solve(t, q, v, 1e-3)
    qa, va = h.absolute(q, v)
    with pytest.raises(ValueError) as checked:
        seg.solve(qa, va, 1e-3)
    assert isinstance(prepared.value.__cause__, ValueError) and str(prepared.value.__cause__) == str(checked.value)
    assert "rigTrack" in str(prepared.value) and "q[1, 1] is not finite" in str(prepared.value)
    # the solution of a good state is bitwise the checked solve's
    sol = h._solve(t, [0.0] * n, v, 1e-3)
    ref = seg.solve(*h.absolute([0.0] * n, v), 1e-3)
    assert np.array_equal(sol.forces, ref.forces) and np.array_equal(sol.jacobian, ref.jacobian)
