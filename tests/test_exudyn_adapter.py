"""Tests of the Exudyn adapter (exudyn_twt.adapter.exudyn) against a stand-in segment.

The stand-in (tests/_fake_segment.py) has the TrackSegment API with analytic
derivatives and a committed history, so the coupling facts can be checked
independently of the physics core.
"""
from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

_HERE = Path(__file__).resolve().parent
for _p in (str(_HERE.parent), str(_HERE)):
    if _p not in sys.path:
        sys.path.insert(0, _p)

import exudyn as exu  # noqa: E402
from exudyn.itemInterface import (  # noqa: E402
    CartesianSpringDamper, LoadMassProportional, MarkerBodyMass, MarkerBodyPosition, NodePoint2D,
    NodeRigidBody2D, ObjectGround, RigidBody2D,
)

from _fake_segment import FakeSegment, WrongSign  # noqa: E402
from exudyn_twt.adapter.exudyn import (  # noqa: E402
    TrackElementError, add_track_segment, validate_graphics_data,
)

SOLVERS = [exu.DynamicSolverType.GeneralizedAlpha, exu.DynamicSolverType.TrapezoidalIndex2]
SOLVER_IDS = ["GeneralizedAlpha", "TrapezoidalIndex2"]
G = 9.81


# ---------------------------------------------------------------------------
# rig: carrier body on two vertical suspension spring-dampers over two wheels,
# a velocity-only dashpot carrier-to-ground (does not change the equilibrium)
# ---------------------------------------------------------------------------

def build_rig(make_segment, *, r=0.3, mw=50.0, mc=200.0, k=2e5, c=3e3, cg=1e4, z0=0.0,
              jacobian=True, record_interval=None, name=None):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    xw = [0.0, 1.0]
    zc = r + 0.5 + z0
    nc = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[0.5, zc, 0.0]))
    bc = mbs.AddObject(RigidBody2D(nodeNumber=nc, mass=mc, inertia=0.1 * mc))
    wheel_nodes, bodies = [], [bc]
    for x in xw:
        n = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[x, r + z0, 0.0]))
        b = mbs.AddObject(RigidBody2D(nodeNumber=n, mass=mw, inertia=0.5 * mw * r * r))
        wheel_nodes.append(n)
        bodies.append(b)
        mA = mbs.AddMarker(MarkerBodyPosition(bodyNumber=bc, localPosition=[x - 0.5, -0.5, 0.0]))
        mB = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b, localPosition=[0.0, 0.0, 0.0]))
        mbs.AddObject(CartesianSpringDamper(markerNumbers=[mA, mB], stiffness=[k, k, 0.0],
                                            damping=[c, c, 0.0]))
    gnd = mbs.AddObject(ObjectGround())
    mG = mbs.AddMarker(MarkerBodyPosition(bodyNumber=gnd, localPosition=[0.5, zc, 0.0]))
    mC = mbs.AddMarker(MarkerBodyPosition(bodyNumber=bc, localPosition=[0.0, 0.0, 0.0]))
    mbs.AddObject(CartesianSpringDamper(markerNumbers=[mG, mC], stiffness=[0.0, 0.0, 0.0],
                                        damping=[cg, cg, 0.0]))
    for b in bodies:
        m = mbs.AddMarker(MarkerBodyMass(bodyNumber=b))
        mbs.AddLoad(LoadMassProportional(markerNumber=m, loadVector=[0.0, -G, 0.0]))
    q_ref = np.array([[x, r + z0, 0.0] for x in xw])
    seg = make_segment(q_ref)
    kw = {} if name is None else {"name": name}
    h = add_track_segment(mbs, seg, wheel_nodes, jacobian=jacobian, record_interval=record_interval, **kw)
    return SC, mbs, seg, h, wheel_nodes, (mc + 2 * mw) * G


def settings(T=0.3, n=300, adaptive=False, modified_newton=False):
    ss = exu.SimulationSettings()
    ss.timeIntegration.endTime = T
    ss.timeIntegration.numberOfSteps = n
    ss.timeIntegration.verboseMode = 0
    ss.timeIntegration.adaptiveStep = adaptive
    ss.timeIntegration.newton.useModifiedNewton = modified_newton
    ss.solution.file.write = False
    return ss


def run(mbs, solver, ss):
    mbs.Assemble()
    t0 = time.perf_counter()
    mbs.SolveDynamic(ss, solverType=solver)
    wall = time.perf_counter() - t0
    it = mbs.sys["dynamicSolver"].it
    return wall, it.newtonStepsCount / ss.timeIntegration.numberOfSteps


def fake(q_ref, **kw):
    return FakeSegment(2, q_ref=q_ref, **kw)


# ---------------------------------------------------------------------------
# the stand-in itself
# ---------------------------------------------------------------------------

def test_fake_derivatives_match_finite_differences():
    seg = FakeSegment(2, L0=0.95)
    seg.j[:] = [0.004, -0.01]
    q = np.array([[0.0, 0.29, 0.1], [1.0, 0.295, -0.2]])
    v = np.array([[0.3, -0.05, -0.8], [0.2, 0.02, 0.5]])
    dt = 1e-3
    s0 = seg.solve(q, v, dt)
    e = 1e-7
    Jn = np.zeros((6, 6))
    Dn = np.zeros((6, 6))
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = e
        Jn[:, j] = (seg.solve((q.ravel() + dq).reshape(2, 3), v, dt).forces.ravel()
                    - seg.solve((q.ravel() - dq).reshape(2, 3), v, dt).forces.ravel()) / (2 * e)
        Dn[:, j] = (seg.solve(q, (v.ravel() + dq).reshape(2, 3), dt).forces.ravel()
                    - seg.solve(q, (v.ravel() - dq).reshape(2, 3), dt).forces.ravel()) / (2 * e)
    scale = np.abs(s0.jacobian).max()
    assert np.allclose(s0.jacobian, Jn, atol=1e-6 * scale)
    assert np.allclose(s0.damping, Dn, atol=1e-6 * max(1.0, np.abs(s0.damping).max()))
    assert seg.commits == 0 and np.allclose(seg.j, [0.004, -0.01])   # solve has no side effect


# ---------------------------------------------------------------------------
# coordinates, registration
# ---------------------------------------------------------------------------

class _Spy(FakeSegment):
    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.calls = []

    def solve(self, q, qdot=None, dt=0.0):
        self.calls.append((np.array(q), np.array(qdot), dt))
        return super().solve(q, qdot, dt)


def test_segment_receives_absolute_coordinates():
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ref = [[1.0, 2.0, 0.3], [2.5, 2.1, -0.2]]
    init = [[0.01, -0.02, 0.05], [0.0, 0.03, 0.1]]
    vel = [[0.5, 0.0, -1.0], [0.1, 0.2, 0.3]]
    nodes = []
    for rr, ii, vv in zip(ref, init, vel):
        n = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=rr, initialCoordinates=ii, initialVelocities=vv))
        mbs.AddObject(RigidBody2D(nodeNumber=n, mass=10.0, inertia=1.0))
        nodes.append(n)
    seg = _Spy(2, z_ground=-10.0, L0=10.0)     # no contact: free flight
    h = add_track_segment(mbs, seg, nodes)
    run(mbs, SOLVERS[0], settings(T=1e-3, n=1))
    q0, v0, dt0 = seg.calls[0]                 # initial-acceleration call at t = 0
    assert dt0 == 0.0
    assert np.allclose(q0, np.array(ref) + np.array(init))
    assert np.allclose(v0, vel)
    assert np.allclose(h.reference, ref)


def test_registration_checks():
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n0 = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[0, 0, 0]))
    n1 = mbs.AddNode(NodePoint2D(referenceCoordinates=[1, 0]))
    with pytest.raises(TypeError):
        add_track_segment(mbs, FakeSegment(2), [n0, n1])
    with pytest.raises(ValueError):
        add_track_segment(mbs, FakeSegment(2), [n0])


# ---------------------------------------------------------------------------
# the two-wheel rig: equilibrium, iterations, analytic vs numerical Jacobian
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("solver", SOLVERS, ids=SOLVER_IDS)
def test_rig_settles_to_standalone_equilibrium(solver):
    SC, mbs, seg, h, wn, W = build_rig(fake)
    ss = settings(T=0.3, n=300)
    _, it_a = run(mbs, solver, ss)
    hist = h.history()
    q, v = h.current_state()
    assert np.abs(v).max() < 5e-3                      # settled
    # the element's last committed forces are the standalone solve at the end state
    standalone = seg.solve(q, v, 0.0).forces
    assert np.allclose(hist.forces[-1], standalone, rtol=1e-10, atol=1e-8)
    # and they carry the rig: vertical track forces = total weight
    assert abs(standalone[:, 1].sum() / W - 1.0) < 2e-3
    assert abs(standalone[:, 0].sum()) < 1e-6 * W
    # bookkeeping: one solve per distinct state, Jacobian always from the cache
    st = h.stats
    assert st.jacobian_calls > 0 and st.cache_hits >= st.jacobian_calls
    assert st.solves == st.force_calls
    assert st.commit_resolves == 0
    assert st.commits == ss.timeIntegration.numberOfSteps + 1     # + the t = 0 post-step
    assert it_a < 1.6

    # the same run with Exudyn's numerical differentiation
    SC2, mbs2, seg2, h2, _, _ = build_rig(fake, jacobian=False)
    _, it_n = run(mbs2, solver, settings(T=0.3, n=300))
    assert abs(it_n - it_a) < 0.02
    assert np.allclose(h2.history().forces[-1], hist.forces[-1], rtol=1e-6, atol=1e-6 * W)
    calls_per_jac = (h2.stats.force_calls - h.stats.force_calls) / max(1, h.stats.jacobian_calls)
    assert 12.0 < calls_per_jac < 14.0        # 2 * 3N + 1 = 13 force calls per Jacobian


def test_wrong_jacobian_sign_does_not_converge_properly():
    SC, mbs, seg, h, wn, W = build_rig(fake)
    _, it_ok = run(mbs, SOLVERS[0], settings(T=0.1, n=100))
    SC, mbs, seg, h, wn, W = build_rig(lambda q: WrongSign(fake(q, k_g=2e6)))
    ss = settings(T=0.1, n=100)
    ss.timeIntegration.newton.maxIterations = 8
    failed = False
    it_bad = np.inf
    try:
        _, it_bad = run(mbs, SOLVERS[0], ss)
    except Exception:
        failed = True
    assert failed or it_bad > 2.5 * it_ok


def test_dt_is_the_step_size():
    SC, mbs, seg, h, wn, W = build_rig(fake)
    ss = settings(T=0.05, n=50)
    run(mbs, SOLVERS[0], ss)
    dts = np.array(seg.solve_log)
    hstep = 0.05 / 50
    assert np.all((np.abs(dts) < 1e-15) | (np.abs(dts - hstep) < 1e-12))
    commit_dts = np.array([c[0] for c in seg.commit_log])
    assert commit_dts[0] == 0.0 and np.allclose(commit_dts[1:], hstep, rtol=1e-9)


class _BadJacobianAbove:
    """Spoil the Jacobian for steps larger than dt_max: Newton fails, the adaptive
    solver rejects the step and retries with a smaller one."""

    def __init__(self, seg, dt_max):
        self.seg, self.dt_max, self.n_wheels = seg, dt_max, seg.n_wheels
        self.trial_dts = []

    def solve(self, q, qdot=None, dt=0.0):
        sol = self.seg.solve(q, qdot, dt)
        self.trial_dts.append(dt)
        if dt > self.dt_max:
            sol.jacobian = -200.0 * np.asarray(sol.jacobian)
            sol.damping = -200.0 * np.asarray(sol.damping)
        return sol

    def commit(self, sol):
        self.seg.commit(sol)


def test_rejected_steps_do_not_commit():
    holder = {}

    def make(q):
        holder["inner"] = fake(q, k_g=2e8)
        holder["outer"] = _BadJacobianAbove(holder["inner"], dt_max=1.5e-3)
        return holder["outer"]

    SC, mbs, seg, h, wn, W = build_rig(make, mw=2.0, mc=20.0)
    accepted = []

    def user_post(mbs, t):
        accepted.append(t)
        return True
    # set AFTER add_track_segment: the adapter must re-wrap (with a warning)
    mbs.SetPostStepUserFunction(user_post)
    ss = settings(T=0.05, n=10, adaptive=True)       # initial step 5 ms: rejected
    ss.timeIntegration.newton.maxIterations = 6
    with pytest.warns(RuntimeWarning, match="re-wrapping"):
        run(mbs, SOLVERS[0], ss)
    inner, outer = holder["inner"], holder["outer"]
    assert max(outer.trial_dts) > 1.5e-3                 # large steps were tried ...
    assert h.stats.rejected_steps > 0                    # ... and rejected
    commit_dts = np.array([c[0] for c in inner.commit_log])
    assert commit_dts.max() <= 1.5e-3 + 1e-12            # ... and never committed
    # every accepted step committed once (the t = 0 post-step belongs to initialization)
    assert inner.commits == h.stats.commits
    assert abs(commit_dts.sum() - 0.05) < 1e-9
    # the user's own post-step function still ran at every accepted step but the first
    # (it was set after add_track_segment and re-wrapped at the first step)
    assert len(accepted) >= inner.commits - 2
    assert accepted[-1] == pytest.approx(0.05)


def test_post_step_composition_and_two_segments():
    SC, mbs, seg, h, wn, W = build_rig(fake, name="left")
    calls = []

    def user_post(mbs, t):
        calls.append(t)
        return True
    # a user function set before the second segment is added ...
    mbs.SetPostStepUserFunction(user_post)
    # ... and a second (free-flying, contact-free) segment over two extra wheels
    extra = []
    for x in (3.0, 4.0):
        n = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[x, 5.0, 0.0]))
        mbs.AddObject(RigidBody2D(nodeNumber=n, mass=1.0, inertia=0.1))
        extra.append(n)
    seg2 = FakeSegment(2, z_ground=-10.0, L0=1.0)
    h2 = add_track_segment(mbs, seg2, extra, name="right")
    with warnings.catch_warnings():
        warnings.simplefilter("error")                  # no re-wrap needed
        run(mbs, SOLVERS[0], settings(T=0.02, n=20))
    assert len(calls) == 21
    assert seg.commits == 21 and seg2.commits == 21
    assert h.name == "left" and h2.name == "right"
    assert mbs.GetObject(h2.object_number)["name"] == "right"


def test_user_post_step_can_stop_simulation():
    def stop_at(mbs, t):
        return t < 0.01 - 1e-12
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    mbs.SetPostStepUserFunction(stop_at)       # set before the segment: composed, no warning
    nodes = []
    for x in (0.0, 1.0):
        n = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[x, 0.3, 0.0]))
        mbs.AddObject(RigidBody2D(nodeNumber=n, mass=10.0, inertia=1.0))
        nodes.append(n)
    seg = FakeSegment(2)
    h = add_track_segment(mbs, seg, nodes)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        run(mbs, SOLVERS[0], settings(T=0.1, n=100))
    assert h.last_solution_time == pytest.approx(0.01)
    assert seg.commits == 11


def test_solver_failure_names_element_time_and_residual():
    SC, mbs, seg, h, wn, W = build_rig(lambda q: fake(q, fail_if=lambda q: q[0, 1] < 0.2995),
                                       name="rearSpan")
    with pytest.raises(Exception) as info:
        run(mbs, SOLVERS[0], settings(T=0.1, n=100))
    msg = str(info.value)
    assert "rearSpan" in msg and "t = " in msg and "residual = 1.500e+03" in msg
    err = h.last_error
    assert isinstance(err, TrackElementError)
    assert err.name == "rearSpan" and 0.0 < err.time < 0.1 and err.residual == 1.5e3


# ---------------------------------------------------------------------------
# recorder and graphics
# ---------------------------------------------------------------------------

def test_recorder_interval_and_arrays():
    SC, mbs, seg, h, wn, W = build_rig(fake, record_interval=0.01)
    run(mbs, SOLVERS[1], settings(T=0.1, n=100))
    hist = h.history()
    assert len(hist) == 11
    assert np.allclose(hist.time, np.linspace(0.0, 0.1, 11))
    assert hist.forces.shape == (11, 2, 3)
    assert hist.tension.shape == (11, 1)
    assert hist.nodes.shape == (11, 2, 2)
    assert hist.ground_pressure.shape == (11, 2)
    assert hist.ground_force.shape == (11, 2)
    assert np.all(np.isfinite(hist.forces))
    d = hist.as_dict()
    assert set(d) >= {"time", "forces", "tension", "ground_pressure"}


def test_graphics_data_is_valid_exudyn_graphics(tmp_path):
    SC, mbs, seg, h, wn, W = build_rig(fake)
    # before any simulation: solve at the visualization state
    mbs.Assemble()
    g0 = h.graphics_data(mbs, h.object_number)
    assert isinstance(g0, list)
    validate_graphics_data(None, g0)
    ss = settings(T=0.1, n=100)
    ss.solution.file.write = True
    ss.solution.file.name = str(tmp_path / "sol.txt")
    ss.solution.file.writePeriod = 0.01
    run(mbs, SOLVERS[0], ss)
    # replay as SolutionViewer does: load a row into the visualization state
    from exudyn.utilities import LoadSolutionFile, SetSolutionState
    sol = LoadSolutionFile(str(tmp_path / "sol.txt"), verbose=False)
    SetSolutionState(mbs, sol, 5, exu.ConfigurationType.Visualization, sendRedrawSignal=False)
    gd = h.graphics_data(mbs, h.object_number)
    assert isinstance(gd, list) and gd and all(isinstance(d, dict) and "type" in d for d in gd)
    types = {d["type"] for d in gd}
    assert {"Line", "Circle", "TriangleList"} <= types
    validate_graphics_data(None, gd)     # Exudyn's C++ parser accepts it
    # the drawn pins are the recorded nodes at that time
    t5 = sol["data"][5][0]
    hist = h.history()
    i = int(np.argmin(np.abs(hist.time - t5)))
    circles = np.array([d["position"][:2] for d in gd if d["type"] == "Circle"])
    assert np.allclose(circles, hist.nodes[i], atol=1e-12)
    # the object carries the graphics user function
    vis = mbs.GetObject(h.object_number)
    assert vis.get("VgraphicsDataUserFunction", 0) != 0


def test_state_key_is_the_bitwise_state():
    """The solution cache's key (`state_key`): the same for the same coordinates as an array or
    a list, another for any other bit (a changed last bit, the other zero, another dt)."""
    from exudyn_twt.adapter.exudyn import state_key
    q = np.array([0.1, -2.0, 3.5])
    v = np.array([1.0, 0.0, -0.5])
    key = state_key(q, v, 1e-3)
    assert key == state_key(q.tolist(), v.tolist(), 1e-3) == state_key(q.copy(), v.copy(), 1e-3)
    assert key != state_key(np.nextafter(q, 1.0), v, 1e-3)
    assert key != state_key(q, v * np.array([1.0, -1.0, 1.0]), 1e-3)     # -0.0
    assert key != state_key(q, v, 2e-3)
