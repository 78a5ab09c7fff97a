"""The history drift of the predictor (docs/theory.md Sec. 9): a step's first solve starts from
the committed nodes moved by the part of the last step's motion that the sensitivities did not
foresee (the shear history, the soil damping's reference, extrapolated to the next step).

It only changes where Newton starts: the converged solutions agree to the solver tolerance
with and without it, and Newton needs fewer iterations (the numbers of bench_segment.py)."""
from __future__ import annotations

import numpy as np
import pytest

import exudyn_twt as twt
from exudyn_twt.element import _fast
from exudyn_twt.element.core.history import MeshHistory
from exudyn_twt.terramechanics.terrain import Terrain

RADIUS = 0.3175
SPACING = 0.72


def rolling_segment(pitch, elements):
    """bench_segment.py's case: seven wheels on LETE sand over a gentle bump, 5 m/s, 0.2 % slip."""
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=1.27, pitch=pitch)
    q = np.column_stack([np.arange(7) * SPACING, np.full(7, RADIUS - 0.012), np.zeros(7)])
    seg = twt.TrackSegment([twt.Wheel(RADIUS, 2e8) for _ in range(7)], track, q, elements=elements,
                           pretension=5e4, soil="LETE sand", terrain=Terrain.trapezoid(2.0, 0.02, 1.0, 1.0))
    qd = np.zeros_like(q)
    qd[:, 0] = 5.0
    qd[:, 2] = -5.0 / (RADIUS * 0.998)
    return seg, q, qd


def roll(seg, q, qd, steps, dt=1e-3):
    """Newton iterations of each step's solve and the last solution."""
    seg.commit(seg.solve(q))
    its = []
    for _ in range(steps):
        q = q + qd * dt
        sol = seg.solve(q, qd, dt)
        its.append(sol.iterations)
        seg.commit(sol)
    return np.array(its), sol


def test_the_drift_kernel_is_its_formula():
    rng = np.random.default_rng(3)
    m, N = 9, 4
    nodes, nodes_c = rng.normal(size=(m, 2)), rng.normal(size=(m, 2))
    Sq, Sd = rng.normal(size=(2 * (m - 2), 3 * N)), rng.normal(size=(2 * (m - 2), 3 * N))
    q, q_c, qd, qd_c = (rng.normal(size=(N, 3)) for _ in range(4))
    want = nodes[1:-1] - nodes_c[1:-1] - (Sq @ (q - q_c).ravel() + Sd @ (qd - qd_c).ravel()).reshape(-1, 2)
    drift, start = _fast.history_drift(nodes, nodes_c, Sq, Sd, q, q_c, qd, qd_c, np.empty((0, 2)))
    np.testing.assert_allclose(drift, want, rtol=0, atol=1e-13)
    np.testing.assert_allclose(start[1:-1], nodes[1:-1] + want, rtol=0, atol=1e-13)
    assert np.array_equal(start[[0, -1]], nodes[[0, -1]])          # the ends are the wheels'
    prev = rng.normal(size=(m - 2, 2))
    drift2, start2 = _fast.history_drift(nodes, nodes_c, Sq, Sd, q, q_c, qd, qd_c, prev)
    assert np.array_equal(drift2, drift)
    np.testing.assert_allclose(start2[1:-1], nodes[1:-1] + 2.0 * want - prev, rtol=0, atol=1e-13)


@pytest.mark.parametrize("pitch,elements,with_drift,without", [(0.16, 24, 2.6, 3.2), (None, 150, 2.2, 2.9)],
                         ids=["pitch24", "band150"])
def test_fewer_newton_iterations_and_the_same_solutions(monkeypatch, pitch, elements, with_drift, without):
    """Mean Newton iterations per step over 120 rolling steps (bench_segment.py's case:
    measured 2.38 / 2.02 with the drift, 3.34 / 3.09 without), and the wheel forces of the
    two runs equal to 1e-8 of the largest: both converge to 1e-10 of the force scale."""
    its_on, sol_on = roll(*rolling_segment(pitch, elements), steps=120)
    monkeypatch.setattr(MeshHistory, "history_predictor", False)
    its_off, sol_off = roll(*rolling_segment(pitch, elements), steps=120)
    assert its_on[20:].mean() <= with_drift, its_on[20:].mean()
    assert its_off[20:].mean() >= without, its_off[20:].mean()
    scale = np.abs(sol_off.forces).max()
    assert np.abs(sol_on.forces - sol_off.forces).max() <= 1e-8 * scale
    assert np.abs(sol_on.nodes - sol_off.nodes).max() <= 1e-9


def test_the_drift_is_used_only_for_a_step_of_the_committed_length():
    seg, q, qd = rolling_segment(None, 40)
    seg.commit(seg.solve(q))
    for _ in range(3):
        q = q + qd * 1e-3
        seg.commit(seg.solve(q, qd, 1e-3))
    cm = seg._committed
    assert cm.drift is not None and cm.start is not None and cm.dt == 1e-3
    q1 = q + qd * 1e-3
    assert seg._base(q1, None, 1e-3).nodes is cm.start
    assert seg._base(q1, None, 5e-4).nodes is cm.nodes           # a halved step: the plain predictor
    assert seg._base(q1).nodes is cm.nodes
    # a static commit (dt = 0) makes no drift, nor does the first step after it
    seg.commit(seg.solve(q1))
    assert seg._committed.drift is None
    seg.commit(seg.solve(q1 + qd * 1e-3, qd, 1e-3))
    assert seg._committed.drift is None


def test_no_drift_across_a_re_mesh():
    """A pitch re-mesh changes the nodes: the commit after it makes no drift (the two node sets
    do not correspond); the steps between re-meshes make one."""
    seg, q, qd = rolling_segment(0.16, 24)
    seg.commit(seg.solve(q))
    seen_topology_change = made = 0
    for _ in range(80):
        q = q + qd * 1e-3
        before = seg._committed
        seg.commit(seg.solve(q, qd, 1e-3))
        if not before.same_topology:
            seen_topology_change += 1
            assert seg._committed.drift is None
        made += seg._committed.drift is not None
    assert seen_topology_change >= 3 and made >= 60
