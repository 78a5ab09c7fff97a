"""How a track element sits in a user's Exudyn model (exudyn_twt.adapter.model_checks, add_ground_track):
wheel nodes checked against q_ref at registration, end wheels nothing holds warned about at the
first step, and the one-call ground track of examples/trolley.py.
"""
from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

_HERE = Path(__file__).resolve().parent
_ROOT = _HERE.parent
for _p in (str(_ROOT), str(_HERE)):
    if _p not in sys.path:
        sys.path.insert(0, _p)

import exudyn as exu  # noqa: E402
import exudyn.graphics as exu_graphics  # noqa: E402
from exudyn.itemInterface import (  # noqa: E402
    CartesianSpringDamper, CoordinateConstraint, LoadMassProportional, LoadTorqueVector, MarkerBodyMass,
    MarkerBodyPosition, MarkerBodyRigid, MarkerNodeCoordinate, NodeRigidBody2D, ObjectGround, RigidBody2D,
    VRigidBody2D,
)

import exudyn_twt as twt  # noqa: E402
from conftest import load_example  # noqa: E402
from exudyn_twt.adapter.exudyn import (  # noqa: E402
    AddTrackReplay, AddTrackSensors, add_ground_track, add_track_loop, add_track_segment, validate_graphics_data,
)

R = 0.3
Z0 = R - 0.01            # wheel centres: 1 cm into the sand
XS = (0.0, 0.8, 1.6, 2.4)
TRACK = twt.Track(EA=2e7, mass_per_length=50.0, width=0.5)
WHEEL = twt.Wheel(R, 2e8)


trolley = load_example("trolley")


def wheel_nodes(mbs, xs=XS, z=Z0, *, drawn_radius=R, initial=None):
    """Wheel nodes with bodies (drawn as circles of ``drawn_radius``; None: not drawn), no connections."""
    nodes = []
    for i, x in enumerate(xs):
        kw = {} if initial is None else {"initialCoordinates": list(initial[i])}
        n = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[x, z, 0.0], **kw))
        gfx = [] if drawn_radius is None else [exu_graphics.Circle([0, 0, 0], drawn_radius, color=[0, 0, 0, 1])]
        mbs.AddObject(RigidBody2D(nodeNumber=n, mass=80.0, inertia=3.6, visualization=VRigidBody2D(graphicsData=gfx)))
        nodes.append(n)
    return nodes


def segment(q_ref, wheel=WHEEL, **kw):
    return twt.TrackSegment([wheel] * len(q_ref), TRACK, q_ref, soil="LETE sand", terrain=twt.Terrain.flat(),
                            pretension=1e4, **kw)


def states(xs=XS, z=Z0):
    return np.array([[x, z, 0.0] for x in xs])


def new_mbs():
    SC = exu.SystemContainer()
    return SC, SC.AddSystem()


# ---------------------------------------------------------------------------
# wheel nodes against q_ref
# ---------------------------------------------------------------------------

def test_reversed_shuffled_and_mismatched_wheel_nodes_are_refused():
    SC, mbs = new_mbs()
    nodes = wheel_nodes(mbs)
    seg = segment(states())
    cases = {
        "reversed": (nodes[::-1], r"wheel_nodes\[0\] = node 3 starts at \(X, Z\) = \(2\.4, 0\.29\) m but the "
                                  r"segment's q_ref\[0\] is \(0, 0\.29\) m, 2\.4 m apart"),
        "shuffled": ([nodes[0], nodes[2], nodes[1], nodes[3]],
                     r"wheel_nodes\[1\] = node 2 starts at \(X, Z\) = \(1\.6, 0\.29\) m but the segment's q_ref\[1\] "
                     r"is \(0\.8, 0\.29\) m"),
    }
    for label, (order, message) in cases.items():
        with pytest.raises(ValueError, match=message) as err:
            add_track_segment(mbs, seg, order)
        assert "\n" not in str(err.value) and "A to B (X increasing)" in str(err.value), label
    # nodes of another vehicle, 1 m further on
    with pytest.raises(ValueError, match=r"wheel_nodes\[0\] = node 0 starts at .* q_ref\[0\] is \(1, 0\.29\) m, 1 m"):
        add_track_segment(mbs, segment(states(np.add(XS, 1.0))), nodes)
    # a wheel drawn with another radius than the segment's Wheel
    with pytest.raises(ValueError, match=r"node 0 is drawn as a wheel of radius 0\.3 m but the segment's wheel 0 "
                                         r"has radius 0\.35 m"):
        add_track_segment(mbs, segment(states(), wheel=twt.Wheel(0.35, 2e8)), nodes)
    assert mbs.systemData.NumberOfObjects() == len(XS)          # nothing was added
    add_track_segment(mbs, segment(states(), wheel=twt.Wheel(0.35, 2e8)), nodes, check_nodes=False)
    assert mbs.systemData.NumberOfObjects() == len(XS) + 1


def test_wheel_nodes_near_q_ref_register():
    # round-off and an initial sinkage of a few cm are fine; the start is reference + initial coordinates
    SC, mbs = new_mbs()
    nodes = wheel_nodes(mbs, drawn_radius=R * 1.04)
    q = states() + np.array([1e-12, -0.03, 0.2])               # phi is not compared
    add_track_segment(mbs, segment(q), nodes)
    SC, mbs = new_mbs()
    at_origin = wheel_nodes(mbs, xs=(0.0,) * 4, z=0.0, drawn_radius=None, initial=states())
    handle = add_track_segment(mbs, segment(states()), at_origin)
    assert np.allclose(handle.reference, 0.0)


def test_loop_pieces_are_checked_against_their_own_nodes():
    SC, mbs = new_mbs()
    ground = wheel_nodes(mbs, xs=(0.0, 1.0))
    idler = wheel_nodes(mbs, xs=(1.6,), z=0.6)[0]
    seg = segment(states((0.0, 1.0)))
    span = twt.TrackSpan(WHEEL, WHEEL, TRACK, [[1.0, Z0, 0.0], [1.6, 0.6, 0.0]])
    with pytest.raises(ValueError, match=r"add_track_loop: piece 'front' wheel 0 = node 2 starts at \(X, Z\) = "
                                         r"\(1\.6, 0\.6\) m but piece 'front''s q_ref\[0\] is \(1, 0\.29\) m"):
        add_track_loop(mbs, [(seg, ground, "ground"), (span, [idler, ground[1]], "front")])
    add_track_loop(mbs, [(seg, ground, "ground"), (span, [ground[1], idler], "front")])


# ---------------------------------------------------------------------------
# end wheels nothing holds: one warning at the first step
# ---------------------------------------------------------------------------

def two_wheel_rig(*, hold_x=True, couple=False, torque_on_a=False):
    """Two wheels on spring-dampers to ground (x only if hold_x), a band segment between them."""
    SC, mbs = new_mbs()
    nodes = wheel_nodes(mbs, xs=(0.0, 1.5))
    gnd = mbs.AddObject(ObjectGround())
    for n, body in zip(nodes, (0, 1)):
        x = mbs.GetNodeParameter(n, "referenceCoordinates")[0]
        m_g = mbs.AddMarker(MarkerBodyPosition(bodyNumber=gnd, localPosition=[x, Z0, 0.0]))
        m_w = mbs.AddMarker(MarkerBodyPosition(bodyNumber=body, localPosition=[0.0, 0.0, 0.0]))
        kx = 1e7 if hold_x else 0.0
        mbs.AddObject(CartesianSpringDamper(markerNumbers=[m_g, m_w], stiffness=[kx, 1e6, 0.0],
                                            damping=[1e4 if hold_x else 0.0, 2e4, 0.0]))
        mbs.AddLoad(LoadMassProportional(markerNumber=mbs.AddMarker(MarkerBodyMass(bodyNumber=body)),
                                         loadVector=[0.0, -9.81, 0.0]))
    if couple:
        m = [mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n, coordinate=2)) for n in nodes]
        mbs.AddObject(CoordinateConstraint(markerNumbers=m))
    if torque_on_a:
        mbs.AddLoad(LoadTorqueVector(markerNumber=mbs.AddMarker(MarkerBodyRigid(bodyNumber=0)),
                                     loadVector=[0.0, 0.0, -100.0]))
    h = add_track_segment(mbs, segment(states((0.0, 1.5))), nodes, name="rig")
    mbs.Assemble()
    return mbs, h, nodes


def solve(mbs, end_time, step=1e-3):
    mbs.SolveDynamic(trolley.simulation_settings(end_time, step), solverType=exu.DynamicSolverType.GeneralizedAlpha)


def test_free_end_rotations_warn_once_at_the_first_step():
    mbs, h, nodes = two_wheel_rig()
    with pytest.warns(RuntimeWarning) as record:
        solve(mbs, 0.005)
    mine = [w for w in record if "exudyn_twt" in str(w.message)]
    assert len(mine) == 1
    msg = str(mine[0].message)
    assert "'rig'" in msg and "rotation of end wheel node(s) 0, 1" in msg and "CoordinateConstraint" in msg
    assert "\n" not in msg and " X of " not in msg
    mbs, h, nodes = two_wheel_rig(torque_on_a=True)          # a torque holds A only
    with pytest.warns(RuntimeWarning, match=r"rotation of end wheel node\(s\) 1: "):
        solve(mbs, 0.002)
    mbs, h, nodes = two_wheel_rig(couple=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        solve(mbs, 0.005)
    assert h.stats.commits == 6


def test_unheld_wheel_x_warns_and_the_track_loses_its_pretension():
    # what docs/user-guide.md says about wheels whose X nothing holds: a warning, then the
    # tension pulls them inwards until the track is slack (here the soil's shear stops them
    # after about a mm and they rock on it); the solves converge, nothing raises
    mbs, h, nodes = two_wheel_rig(hold_x=False, couple=True)
    with pytest.warns(RuntimeWarning, match=r"X of end wheel node\(s\) 0, 1: the tension pulls them inwards"):
        solve(mbs, 0.2)
    hist = h.history()
    peak = np.nanmax(hist.tension, axis=1)
    assert peak[0] > 1e4 and np.median(peak[hist.time > 0.02]) < 0.0          # slack (buckled) most of the time
    assert np.all(hist.residual < 1e-8)


def test_the_vehicle_loop_holds_its_wheels():
    from exudyn_twt.adapter.model_checks import end_wheels
    loop = twt.element.segment.TrackSpan(WHEEL, WHEEL, TRACK, [[0, 0, 0], [1, 0, 0]])
    assert end_wheels(loop) == [0, 1]
    from exudyn_twt.element.loop import TrackLoop
    seg = segment(states((0.0, 1.0)))
    spans = [twt.TrackSpan(WHEEL, WHEEL, TRACK, q) for q in ([[1, Z0, 0], [1.6, 0.6, 0]], [[1.6, 0.6, 0], [0, Z0, 0]])]
    closed = TrackLoop([(seg, [0, 1]), (spans[0], [1, 2]), (spans[1], [2, 0])])
    open_chain = TrackLoop([(seg, [0, 1]), (spans[0], [1, 2])])
    assert end_wheels(closed) == [] and end_wheels(open_chain) == [0, 2]


# ---------------------------------------------------------------------------
# add_ground_track
# ---------------------------------------------------------------------------

def test_add_ground_track_builds_q_ref_from_the_nodes():
    SC, mbs = new_mbs()
    init = [[0.0, 0.0, 0.1], [0.01, -0.005, 0.0], [0.0, 0.0, 0.0], [0.0, 0.002, -0.1]]
    nodes = wheel_nodes(mbs, initial=init)
    h = add_ground_track(mbs, nodes, wheels=WHEEL, track=TRACK, pretension=1e4, inertia=True, record_interval=0.01,
                         name="mine")
    assert np.array_equal(h.segment.q_ref, states() + np.array(init))
    assert h.segment.inertia and h.recorder.interval == 0.01 and h.name == h.segment.name == "mine"
    assert h.segment.soil.name == "LETE sand" and h.segment.terrain == twt.Terrain.flat()
    assert h.end_rotation_constraint is None
    with pytest.raises(ValueError, match=r"ordered A to B, X increasing: wheel_nodes\[1\] = node 2 starts at X = 1\.6 m, "
                                         r"not after wheel_nodes\[0\] = node 3 at X = 2\.4 m"):
        add_ground_track(mbs, nodes[::-1], wheels=WHEEL, track=TRACK)
    with pytest.raises(TypeError, match=r"unknown option\(s\) 'pretention'; TrackSegment options: .*inertia"):
        add_ground_track(mbs, nodes, wheels=WHEEL, track=TRACK, pretention=1e4)
    with pytest.raises(ValueError, match="3 wheels for 4 wheel nodes"):
        add_ground_track(mbs, nodes, wheels=[WHEEL] * 3, track=TRACK)


def test_couple_end_rotations_turns_the_end_wheels_at_equal_rim_speed():
    SC, mbs = new_mbs()
    nodes = wheel_nodes(mbs, xs=(0.0, 1.5), drawn_radius=None)
    small = twt.Wheel(0.25, 2e8)
    h = add_ground_track(mbs, nodes, wheels=[WHEEL, small], track=TRACK, couple_end_rotations=True)
    con = mbs.GetObject(h.end_rotation_constraint)
    assert con["objectType"] == "ConnectorCoordinate" and con["factor1"] == pytest.approx(0.25 / R)
    torque = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=2))
    from exudyn.itemInterface import LoadCoordinate
    mbs.AddLoad(LoadCoordinate(markerNumber=torque, load=-50.0))
    mbs.Assemble()
    with pytest.warns(RuntimeWarning, match="X of end wheel") as record:    # (free wheels: nothing holds X)
        solve(mbs, 0.01)
    assert not any("rotation" in str(w.message) for w in record)
    w = [mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates_t)[2] for n in nodes]
    assert abs(w[0]) > 0.01 and w[0] * R == pytest.approx(w[1] * 0.25, rel=1e-9)


def test_trolley_track_in_three_statements_with_sensors_and_replay(tmp_path):
    import inspect
    body = inspect.getsource(trolley.build_model)
    part = body.split("# the track: three statements")[1].split("mbs.Assemble()")[0]
    assert len([ln for ln in part.splitlines() if ln.strip() and not ln.startswith(" " * 8)]) == 3
    SC, mbs, h, info = trolley.build_model(drive_start=0.02)
    S = AddTrackSensors(mbs, h, ["tension_max", "wheel_loads", "track_shape"], storeInternal=True)
    mbs.Assemble()
    ss = trolley.simulation_settings(0.05, solution_file=tmp_path / "sol.txt")
    ss.solution.sensors.writePeriod = 1e-3
    with warnings.catch_warnings():
        warnings.simplefilter("error")              # the coupled end wheels are held: no warning
        mbs.SolveDynamic(ss)
    data = mbs.GetSensorStoredData(S["tension_max"])
    assert data[-1, 1] == pytest.approx(np.nanmax(h.last_solution.tension))
    assert np.allclose(mbs.GetSensorStoredData(S["wheel_loads"])[-1, 1:], h.last_solution.forces[:, 1])
    replay = AddTrackReplay(mbs, h)
    gd = replay.graphics_at(0.03)
    assert gd and {"Line", "Circle"} <= {d["type"] for d in gd}
    validate_graphics_data(None, gd)


def test_coupled_end_wheels_keep_the_pretension_free_ones_unwind():
    # the trolley (examples/trolley.py), driven from 0.05 s: coupled end wheels keep the track
    # tensioned (measured 18.9 kN at 0.15 s); with the front wheel's rotation free (it warns)
    # the track has unwound to 3.1 kN
    def tension(couple):
        SC, mbs, h, info = trolley.build_model(couple_end_rotations=couple, drive_start=0.05)
        with warnings.catch_warnings(record=True) as record:
            warnings.simplefilter("always")
            solve(mbs, 0.15)
        warned = any(f"rotation of end wheel node(s) {info['wheel_nodes'][-1]}:" in str(w.message) for w in record)
        return np.nanmax(h.history().tension[-1]), warned
    (held, warned_held), (free, warned_free) = tension(True), tension(False)
    assert held > 1e4 and free < 0.3 * held
    assert warned_free and not warned_held


def test_trolley_example_runs_headless(tmp_path, capsys):
    hist = trolley.main(["--end-time", "0.02", "--solution-file", str(tmp_path / "trolley.txt")])
    out = capsys.readouterr().out
    assert "carrier speed" in out and "track tension [kN]" in out
    assert len(hist.time) == 21 and np.all(np.isfinite(hist.forces))
