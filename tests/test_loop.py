"""TrackLoop: several pieces as one force element on the union of their wheels."""
from __future__ import annotations

import numpy as np
import pytest

import exudyn_twt as twt
from conftest import RADIUS, fd_jacobians, make_segment, seven_wheel_states
from exudyn_twt.element.loop import TrackLoop


def loop_of_segment_and_span():
    seg = make_segment()
    q7 = seven_wheel_states()
    idler = twt.Wheel(0.32, 3e8)
    q_idler = np.array([[q7[-1, 0] + 0.9, q7[-1, 1] + 0.25, 0.0]])
    span = twt.TrackSpan(twt.Wheel(RADIUS, 2e8), idler, seg.track, np.vstack([q7[-1:], q_idler]), pretension=2e4)
    loop = TrackLoop([(seg, range(7), "ground"), (span, [6, 7], "front span")])
    return loop, seg, span, np.vstack([q7, q_idler])


def test_loop_sums_its_pieces_on_the_union_of_wheels():
    loop, seg, span, q = loop_of_segment_and_span()
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 1.0, -1.0 / RADIUS
    sol = loop.solve(q, qd, 1e-3)
    a, b = seg.solve(q[:7], qd[:7], 1e-3), span.solve(q[6:], qd[6:], 1e-3)
    expect = np.zeros((8, 3))
    expect[:7] += a.forces
    expect[6:] += b.forces
    assert np.allclose(sol.forces, expect, rtol=1e-12, atol=1e-9)
    assert sol.jacobian.shape == (24, 24) and np.allclose(sol.jacobian[18:21, 18:21],
                                                         a.jacobian[18:21, 18:21] + b.jacobian[0:3, 0:3])
    assert sol.tension is sol.pieces[0].tension          # the ground segment's shape for recorders
    J, Dm = fd_jacobians(loop, q, qd, 1e-3)
    assert np.abs(sol.jacobian - J).max() < 5e-6 * np.abs(sol.jacobian).max()
    assert np.abs(sol.damping - Dm).max() < 5e-6 * np.abs(sol.damping).max()
    loop.commit(sol)
    assert loop.stats[0].solves > 1 and loop.stats[1].solves > 1


def test_loop_errors_name_the_piece_and_bad_layouts_are_refused():
    loop, seg, span, q = loop_of_segment_and_span()
    seg.max_iterations, seg.continuation_steps = 0, 0
    with pytest.raises(twt.TrackSolveError, match="^ground: "):
        loop.solve(q + np.array([0.0, -0.01, 0.0]))
    with pytest.raises(ValueError, match="has 7 wheels but 6 indices"):
        TrackLoop([(seg, range(6))])
    with pytest.raises(ValueError, match=r"wheel indices \[7\] belong to no piece"):
        TrackLoop([(seg, range(7)), (span, [6, 8])])


def closed_loop():
    """A 7-wheel ground segment closed by five spans over idler, two rollers and sprocket
    (the M1A1 layout: the spans' wheels are not consecutive in the union)."""
    seg = make_segment()
    q7 = seven_wheel_states()
    x0, x6, z = q7[0, 0], q7[-1, 0], q7[0, 1]
    others = np.array([[x6 + 0.6, z + 0.35, 0.0], [x6 - 1.2, z + 0.75, 0.0], [x0 + 1.5, z + 0.75, 0.0],
                       [x0 - 0.6, z + 0.45, 0.0]])
    radii = [0.32, 0.12, 0.12, 0.31]
    q = np.vstack([q7, others])
    chain = [6, 7, 8, 9, 10, 0]
    r = [RADIUS] * 7 + radii
    pieces = [(seg, range(7), "ground")]
    for a, b in zip(chain[:-1], chain[1:]):
        sp = twt.TrackSpan(twt.Wheel(r[a], 2e8), twt.Wheel(r[b], 2e8), seg.track, q[[a, b]], pretension=2e4)
        pieces.append((sp, [a, b], f"span {a}-{b}"))
    return TrackLoop(pieces), q


def test_compiled_spans_give_the_one_by_one_solution_bit_for_bit():
    loop, q = closed_loop()
    assert loop._group is not None and loop._group.members == [1, 2, 3, 4, 5]
    qd = np.zeros_like(q)
    qd[:7, 0], qd[:7, 2] = 1.0, -1.0 / RADIUS
    q1 = q + 0.004 * np.sin(np.arange(q.size)).reshape(q.shape)
    fast = loop.solve(q1, qd, 1e-3)
    group, loop._group = loop._group, None                 # every span through TrackSpan.solve
    slow = loop.solve(q1, qd, 1e-3)
    loop._group = group
    assert np.array_equal(fast.forces, slow.forces)
    assert np.array_equal(fast.jacobian, slow.jacobian) and np.array_equal(fast.damping, slow.damping)
    assert fast.tension_range() == slow.tension_range()
    for k in range(1, 6):                                  # a span's solution is built when read
        assert fast.pieces._items[k] is None
        assert np.array_equal(fast.pieces[k].forces, slow.pieces[k].forces)
        assert np.array_equal(fast.pieces[k].tension, slow.pieces[k].tension)
    lo = min(float(p.tension.min()) for p in slow.pieces)
    hi = max(float(p.tension.max()) for p in slow.pieces)
    assert fast.tension_range() == (lo, hi)
    assert loop.stats[3].solves == 2                       # counted on both paths


def test_a_replaced_span_is_solved_by_its_replacement():
    loop, q = closed_loop()
    span, idx = loop.pieces[2]
    calls = []

    class Counting:
        n_wheels = 2

        def solve(self, q, qdot=None, dt=0.0, jacobian=True):
            calls.append(1)
            return span.solve(q, qdot, dt, jacobian)

        def commit(self, sol):
            span.commit(sol)

    loop.pieces[2] = (Counting(), idx)
    sol = loop.solve(q)
    assert calls and sol._group_raw is None
    loop.commit(sol)


def test_a_span_state_the_kernel_refuses_gives_the_span_solves_error():
    loop, q = closed_loop()
    bad = q.copy()
    bad[8, :2] = bad[7, :2] + 0.01                          # idler and roller 1 overlap: no tangent
    with pytest.raises(ValueError, match="too close") as fast:
        loop.solve(bad)
    loop._group = None
    with pytest.raises(ValueError, match="too close") as slow:
        loop.solve(bad)
    assert str(fast.value) == str(slow.value)


def test_the_prepared_entry_gives_the_solution_of_solve_bit_for_bit():
    """`TrackLoop._solve_prepared` (the Exudyn adapter's entry: no copies, the segment's own
    pre-validated entry) against `solve` on two identical loops, through steps with commits."""
    (checked, q), (prepared, _) = closed_loop(), closed_loop()
    qd = np.zeros_like(q)
    qd[:7, 0], qd[:7, 2] = 1.0, -1.0 / RADIUS
    for step in range(6):
        q = q + 1e-3 * qd
        for jac in (False, True):
            a = checked.solve(q, qd, 1e-3, jacobian=jac)
            b = prepared._solve_prepared(q.copy(), qd.copy(), 1e-3, jac)
            assert np.array_equal(a.forces, b.forces) and b._group_raw is not None
            if jac:
                assert np.array_equal(a.jacobian, b.jacobian) and np.array_equal(a.damping, b.damping)
            assert a.tension_range() == b.tension_range()
            assert np.array_equal(a.pieces[0].nodes, b.pieces[0].nodes)
        checked.commit(a)
        prepared.commit(b)
    assert [s.solves for s in checked.stats] == [s.solves for s in prepared.stats]


def test_a_solve_set_on_a_piece_or_overridden_by_a_subclass_is_called():
    """The pre-validated entry is taken only for the piece's own class `solve`: a wrapper set on
    the instance (a test's counter, a user's hook) or a subclass's override is called instead."""
    from exudyn_twt.element.loop import prepared_solve

    loop, q = closed_loop()
    seg = loop.pieces[0][0]
    assert prepared_solve(seg) is not None and prepared_solve(loop) is not None
    calls = []
    solve = seg.solve

    def counting(q, qdot=None, dt=0.0, jacobian=True):
        calls.append(dt)
        return solve(q, qdot, dt, jacobian)

    seg.solve = counting
    loop._solve_prepared(q.copy(), np.zeros_like(q), 1e-3, True)
    loop.solve(q)
    assert calls == [1e-3, 0.0]

    class Wrapped(type(seg)):
        def solve(self, q, qdot=None, dt=0.0, jacobian=True):
            calls.append("subclass")
            return super().solve(q, qdot, dt, jacobian)

    assert prepared_solve(Wrapped.__new__(Wrapped)) is None
    assert prepared_solve(object()) is None


def test_loop_lateral_outputs_are_the_ground_segments_on_its_wheels():
    """`TrackLoop.solve` with lateral velocities: the union's lateral forces, moments and
    derivative blocks are the ground segment's, placed at its wheels (the free span has no
    lateral shear); a solve without the Jacobian carries no lateral matrices."""
    loop, seg, span, q = loop_of_segment_and_span()
    _, twin, _, _ = loop_of_segment_and_span()
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 1.0, -1.0 / RADIUS
    v = 0.2 + 0.4 * (q[:, 0] - q[3, 0])
    sol = loop.solve(q, qd, 1e-3, lateral_velocity=v)
    ref = twin.solve(q[:7], qd[:7], 1e-3, lateral_velocity=v[:7]).lateral
    lat = sol.lateral
    assert np.array_equal(lat.velocity, v)
    assert np.array_equal(lat.forces[:7], ref.forces) and lat.forces[7] == 0.0
    assert np.array_equal(lat.moments[:7], ref.moments) and lat.moments[7] == 0.0
    assert np.any(ref.forces != 0.0) and np.any(ref.damping != 0.0)
    for name, rows, cols in (("damping", 7, 7), ("jacobian", 7, 21), ("qdot_jacobian", 7, 21), ("coupling", 21, 7)):
        M, R = getattr(lat, name), getattr(ref, name)
        assert np.array_equal(M[:rows, :cols], R), name
        M = M.copy()
        M[:rows, :cols] = 0.0
        assert not np.any(M), name
    loop.commit(sol)
    twin.commit(twin.solve(q[:7], qd[:7], 1e-3, lateral_velocity=v[:7]))
    lat = loop.solve(q, qd, 1e-3, jacobian=False, lateral_velocity=v).lateral
    assert lat.damping is None and lat.jacobian is None and lat.qdot_jacobian is None and lat.coupling is None
    assert np.array_equal(lat.forces[:7], twin.solve(q[:7], qd[:7], 1e-3, jacobian=False,
                                                        lateral_velocity=v[:7]).lateral.forces)
