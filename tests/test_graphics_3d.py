"""Exudyn's 3D renderer draws each track side in its own plane (spec three-d.md Sec. 5).

- the planar drawing mapped by a side's plane frame equals the hand-mapped plane
  coordinates p = O + X e_x + Z e_z + z e_y (outward) at a yawed, offset plane, and rotates
  with the hull (1e-12);
- the planar drawing itself is unchanged (bit for bit: a digest of the drawing of a fixed
  state, taken with the code before the 3D drawing existed);
- the 3D rig's left and right drawings lie at y = +/- (gauge/2 + z) in the hull frame and
  Exudyn's parser accepts them; the 3D M1A1 built with graphics draws both tracks, without
  graphics has no graphics user function;
- the replay (and the recorder's drawing) draws each record in the plane stored with it,
  which follows the hull's heading stored at that time, not the current plane.
"""
from __future__ import annotations

import hashlib
import json
import math

import numpy as np
import pytest

import exudyn as exu
from exudyn.itemInterface import LoadTorqueVector, MarkerNodeRigid, SensorNode
from exudyn.rigidBodyUtilities import RotationMatrix2EulerParameters, RotationMatrixY, RotationMatrixZ

from exudyn_twt.adapter.exudyn import AddTrackReplay, AddTrackSensors, validate_graphics_data
from exudyn_twt.adapter.graphics import PIN_POLYGON_POINTS, GraphicsOptions, PlaneFrame, _graphics_from_snapshot
from exudyn_twt.adapter.three_d import _Frame

from conftest import load_example

EZ = np.array([0.0, 0.0, 1.0])


def fixed_state():
    """A track state of dyadic numbers (no libm in the input): 9 nodes, 13 ground samples."""
    s = np.arange(9) / 8.0
    nodes = np.column_stack([-1.0 + 2.5 * s, 0.125 + 0.0625 * s * (1.0 - s)])
    gx = -0.875 + np.arange(13) * 0.1875
    gsink = 0.015625 + 0.0078125 * (np.arange(13) % 3)
    gpress = np.maximum(0.0, 4.0e4 - 1.0e3 * (np.arange(13) - 6.0) ** 2)
    gz = 0.109375 + 0.03125 * gx
    return nodes, gx, gsink, gpress, gz


def _canon(gd) -> str:
    rows = [{k: (v if isinstance(v, (str, int, float)) else np.asarray(v).tolist()) for k, v in sorted(g.items())}
            for g in gd]
    return json.dumps(rows, sort_keys=True)


def _points(g) -> np.ndarray:
    key = "points" if g["type"] == "TriangleList" else "data"
    return np.asarray(g[key], dtype=float).reshape(-1, 3)


PLANAR_DIGEST = "c35a3153fe56b9ed258bfca07da912e271f4261951f5a80768e96de693a2bad4"
"""sha256 of the drawings of `fixed_state` by `_graphics_from_snapshot` as of commit deb8d5e (before
the 3D drawing), the same options as below."""


def test_planar_drawing_unchanged():
    """The planar drawing (no frame) of a fixed state: the same dicts as before the 3D
    drawing (digest of the old function's output, default options and pin_radius, z set)."""
    nodes, gx, gsink, gpress, gz = fixed_state()
    a = _graphics_from_snapshot(nodes, gx, gsink, gpress, GraphicsOptions(), gz)
    b = _graphics_from_snapshot(nodes, gx, gsink, gpress, GraphicsOptions(pin_radius=0.03, z=0.2))
    assert [g["type"] for g in a] == ["Line"] + ["Circle"] * 9 + ["Line", "TriangleList", "Line"]
    assert hashlib.sha256((_canon(a) + _canon(b)).encode()).hexdigest() == PLANAR_DIGEST


def _hull_state(yaw: float, p_h, y_s: float, pitch: float = 0.04) -> np.ndarray:
    """Item coordinates (one wheel in the side's plane, then the hull) of a hull at ``yaw``."""
    R = RotationMatrixZ(yaw) @ RotationMatrixY(-pitch)
    ep = RotationMatrix2EulerParameters(R)
    P = np.asarray(p_h, float) + y_s * R[:, 1]
    return np.concatenate([[P[0], P[1], 0.3], ep, p_h, ep]), R


def _drawing_in(frame: PlaneFrame, opt: GraphicsOptions):
    nodes, gx, gsink, gpress, gz = fixed_state()
    return _graphics_from_snapshot(nodes, gx, gsink, gpress, opt, gz, frame)


@pytest.mark.parametrize("y_s", [1.3, -1.3])
def test_mapped_points_equal_the_hand_mapped_plane_coordinates(y_s):
    yaw, p_h = 0.3, np.array([10.0, -4.0, 1.1])
    c, R = _hull_state(yaw, p_h, y_s)
    fr = _Frame(1, y_s, c)
    outward = 1.0 if y_s >= 0 else -1.0
    frame = PlaneFrame(tuple(fr.origin), tuple(fr.heading), outward)
    # by hand: e_x the heading, O the foot of the world origin on the side's plane line
    ex = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    ey = np.cross(EZ, ex)
    P = p_h + y_s * R[:, 1]
    P[2] = 0.0
    O = P - (P @ ex) * ex
    opt = GraphicsOptions(z=0.16)
    planar = _graphics_from_snapshot(*fixed_state()[:4], GraphicsOptions(z=0.16), fixed_state()[4])
    drawn = _drawing_in(frame, opt)
    assert len(drawn) == len(planar)

    def by_hand(p):
        return O + np.outer(p[:, 0], ex) + np.outer(p[:, 1], EZ) + outward * np.outer(p[:, 2], ey)

    for g2, g3 in zip(planar, drawn):
        if g2["type"] == "Circle":          # a pin: a closed polygon in the plane round the mapped centre
            assert g3["type"] == "Line"
            pts = _points(g3)
            assert pts.shape == (PIN_POLYGON_POINTS + 1, 3)
            np.testing.assert_array_equal(pts[0], pts[-1])
            centre = by_hand(np.asarray(g2["position"], float)[None])[0]
            d = pts - centre
            np.testing.assert_allclose(np.linalg.norm(d, axis=1), g2["radius"], rtol=0, atol=1e-12)
            np.testing.assert_allclose(d @ ey, 0.0, rtol=0, atol=1e-12)       # in the track's vertical plane
            continue
        assert g3["type"] == g2["type"]
        np.testing.assert_allclose(_points(g3), by_hand(_points(g2)), rtol=0, atol=1e-12)
        if g2["type"] == "TriangleList":
            np.testing.assert_array_equal(g3["triangles"], g2["triangles"])
    # every point lies y_s + z outward off the hull's centre line (hull frame y; no roll)
    pts = np.concatenate([_points(g) for g in drawn])
    np.testing.assert_allclose((pts - p_h) @ R[:, 1], y_s + outward * 0.16, rtol=0, atol=1e-12)
    validate_graphics_data(None, drawn)


def test_drawing_rotates_with_the_hull():
    """The hull (and its position) turned by yaw 0.3 about the world z axis: the drawn points
    are those at yaw 0 turned by 0.3 (the start plane's origin is the foot of the world origin)."""
    y_s, p0 = 1.45, np.array([3.0, 0.7, 1.0])
    yaw = 0.3
    Rz = RotationMatrixZ(yaw)
    out = []
    for a, p in ((0.0, p0), (yaw, Rz @ p0)):
        c, _ = _hull_state(a, p, y_s)
        fr = _Frame(1, y_s, c)
        out.append(np.concatenate([_points(g) for g in _drawing_in(PlaneFrame(tuple(fr.origin), tuple(fr.heading)),
                                                                     GraphicsOptions())]))
    np.testing.assert_allclose(out[1], out[0] @ Rz.T, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------
# the 3D rig (examples/track_on_3d_bodies.py): two sides, graphics on
# ---------------------------------------------------------------------------

rig = load_example("track_on_3d_bodies")
YAW_TORQUE = 1.0e6        # [N m] about the world z axis on the hull: the hull yaws during the run
END = 0.1
STEP = 2e-3
SENSOR_PERIOD = 1e-2


def _hull_frame(mbs, n_hull):
    ov = exu.OutputVariableType
    p = np.asarray(mbs.GetNodeOutput(n_hull, ov.Position), float)
    R = np.asarray(mbs.GetNodeOutput(n_hull, ov.RotationMatrix), float).reshape(3, 3)
    return p, R


def test_rig_sides_lie_at_half_gauge_and_exudyn_accepts_them():
    SC, mbs, n_hull, hs = rig.build_3d()
    p, R = _hull_frame(mbs, n_hull)
    for side, h in hs.items():
        obj = mbs.GetObject(h.object_number)
        assert obj["Vshow"] and obj["VgraphicsDataUserFunction"] != 0
        gd = h.graphics_data(mbs, h.object_number)        # before the run: a solve at the start state
        assert any(g["type"] == "TriangleList" for g in gd) and not any(g["type"] == "Circle" for g in gd)
        validate_graphics_data(None, gd)
        pts = np.concatenate([_points(g) for g in gd])
        sign = 1.0 if side == "left" else -1.0
        np.testing.assert_allclose((pts - p) @ R[:, 1], sign * (0.5 * rig.GAUGE + h.graphics.z), rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def yawing_run():
    SC, mbs, n_hull, hs = rig.build_3d()
    m = mbs.AddMarker(MarkerNodeRigid(nodeNumber=n_hull))
    mbs.AddLoad(LoadTorqueVector(markerNumber=m, loadVector=[0.0, 0.0, YAW_TORQUE]))
    sensors = {side: AddTrackSensors(mbs, h) for side, h in hs.items()}      # default: with plane_frame
    s_hull = mbs.AddSensor(SensorNode(nodeNumber=n_hull, outputVariableType=exu.OutputVariableType.RotationMatrix,
                                      storeInternal=True))
    s_pos = mbs.AddSensor(SensorNode(nodeNumber=n_hull, outputVariableType=exu.OutputVariableType.Position,
                                     storeInternal=True))
    mbs.Assemble()
    ss = rig.simulation_settings(END, STEP)
    ss.solution.sensors.writePeriod = SENSOR_PERIOD
    mbs.SolveDynamic(ss)
    return {"mbs": mbs, "n_hull": n_hull, "hs": hs, "sensors": sensors,
            "hull_R": mbs.GetSensorStoredData(s_hull), "hull_p": mbs.GetSensorStoredData(s_pos)}


def test_live_drawing_is_in_the_committed_yawed_plane(yawing_run):
    mbs, hs, n_hull = yawing_run["mbs"], yawing_run["hs"], yawing_run["n_hull"]
    p, R = _hull_frame(mbs, n_hull)
    yaw = math.atan2(R[1, 0], R[0, 0])
    assert yaw > 0.04
    for side, h in hs.items():
        ex = np.array([*h.frame.heading, 0.0])
        np.testing.assert_allclose(ex[:2], R[:2, 0] / np.hypot(*R[:2, 0]), rtol=0, atol=1e-12)
        # the renderer's state at the end of the run (headless, the visualization state stays at t = 0)
        gd = h.graphics_data(mbs, h.object_number, configuration=exu.ConfigurationType.Current)
        validate_graphics_data(None, gd)
        links = _points(gd[0])                    # the ground segment's links
        nodes = np.asarray(h.last_solution.nodes, float)
        O = np.array([*h.frame.origin, 0.0])
        want = O + np.outer(nodes[:, 0], ex) + np.outer(nodes[:, 1], EZ) + h.outward * h.graphics.z * np.cross(EZ, ex)
        np.testing.assert_allclose(links, want, rtol=0, atol=1e-12)
        pts = np.concatenate([_points(g) for g in gd])
        # the hull has rolled a little: its y axis is not horizontal; the plane's e_y is
        ey = np.cross(EZ, ex)
        P = p + h.plane.side_offset * R[:, 1]
        np.testing.assert_allclose((pts - P) @ ey, h.outward * h.graphics.z, rtol=0, atol=1e-12)


def test_replay_draws_the_recorded_frame_not_the_current_one(yawing_run):
    mbs, hs, S = yawing_run["mbs"], yawing_run["hs"], yawing_run["sensors"]
    hull_R = yawing_run["hull_R"]
    for side, h in hs.items():
        replay = AddTrackReplay(mbs, h)
        obj = mbs.GetObject(h.object_number)
        assert obj["VgraphicsDataUserFunction"] != 0
        frames = mbs.GetSensorStoredData(S[side]["plane_frame"])
        shapes = mbs.GetSensorStoredData(S[side]["track_shape"])
        np.testing.assert_array_equal(frames[:, 0], shapes[:, 0])
        k = frames.shape[0] // 2
        t = float(frames[k, 0])
        assert 0.03 < t < END - 0.03
        # the stored plane's heading is the hull's, stored at that time
        Rk = hull_R[k, 1:].reshape(3, 3)
        assert hull_R[k, 0] == pytest.approx(t, abs=1e-12)
        np.testing.assert_allclose(frames[k, 3:5], Rk[:2, 0] / np.hypot(*Rk[:2, 0]), rtol=0, atol=1e-12)
        current = np.array([*h.frame.origin, *h.frame.heading])
        assert np.linalg.norm(frames[k, 3:5] - current[2:]) > 1e-2       # the hull has turned since
        gd = replay.graphics_at(t)
        validate_graphics_data(None, gd)
        # what SolutionViewer calls, at the visualization time it sets from a solution row
        mbs.systemData.SetTime(t, exu.ConfigurationType.Visualization)
        assert _canon(replay.graphics_data(mbs, h.object_number)) == _canon(gd)
        shape = replay.shape_at(t)
        O, ex = np.array([*frames[k, 1:3], 0.0]), np.array([*frames[k, 3:5], 0.0])
        ey = np.cross(EZ, ex)
        nodes = shape.nodes[0]
        want = O + np.outer(nodes[:, 0], ex) + np.outer(nodes[:, 1], EZ) + h.outward * h.graphics.z * ey
        np.testing.assert_allclose(_points(gd[0]), want, rtol=0, atol=1e-12)
        Oc, exc = np.array([*current[:2], 0.0]), np.array([*current[2:], 0.0])
        in_current = Oc + np.outer(nodes[:, 0], exc) + np.outer(nodes[:, 1], EZ)
        assert np.max(np.linalg.norm(_points(gd[0]) - in_current, axis=1)) > 1e-2
        # the recorder's drawing (no replay; SolutionViewer at time t) also uses its own record's plane
        i = int(np.argmin(np.abs(np.asarray(h.recorder.times) - t)))
        snaps, fr = h._drawn(t, exu.ConfigurationType.Visualization)
        f = h.recorded_frames()[i]
        assert (fr.origin, fr.heading) == ((f[0], f[1]), (f[2], f[3]))
        np.testing.assert_allclose(f, frames[k, 1:], rtol=0, atol=1e-12)


def test_replay_of_a_3d_side_needs_its_planes(yawing_run):
    mbs, hs, S = yawing_run["mbs"], yawing_run["hs"], yawing_run["sensors"]
    h = hs["left"]
    rows = mbs.GetSensorStoredData(S["left"]["track_shape"])
    mbs.sys["exudyn_twt.trackSensors"], saved = {}, mbs.sys["exudyn_twt.trackSensors"]
    try:
        with pytest.raises(ValueError, match="plane_frame"):
            AddTrackReplay(mbs, h, rows)
        replay = AddTrackReplay(mbs, h, rows, frames=np.asarray(mbs.GetSensorStoredData(S["left"]["plane_frame"])))
        assert replay.frame_at(float(rows[-1, 0])).heading == tuple(h.frame.heading)
    finally:
        mbs.sys["exudyn_twt.trackSensors"] = saved


def test_m1a1_3d_draws_both_tracks_and_none_without_graphics():
    from exudyn_twt.vehicles.model_3d import build_vehicle_model_3d

    m = build_vehicle_model_3d("m1a1_3d", graphics=True)
    st = m.hull_state()
    R, p = st["rotation"], st["position"]
    for side, y_s in m.vehicle.sides:
        h = m.loops[side]
        assert m.mbs.GetObject(h.object_number)["VgraphicsDataUserFunction"] != 0
        gd = h.graphics_data(m.mbs, h.object_number)
        validate_graphics_data(None, gd)
        pts = np.concatenate([_points(g) for g in gd])
        assert np.ptp(pts[:, 0]) > 4.0                 # the whole loop, about its length
        np.testing.assert_allclose((pts - p) @ R[:, 1], y_s + math.copysign(h.graphics.z, y_s), rtol=0, atol=1e-9)
    m0 = build_vehicle_model_3d("m1a1_3d", graphics=False)
    for h in m0.loops.values():
        obj = m0.mbs.GetObject(h.object_number)
        assert not obj["Vshow"] and obj["VgraphicsDataUserFunction"] == 0
