"""The planar track element on Exudyn 3D rigid bodies (exudyn_twt.adapter.three_d).

- the Euler-parameter helpers against Exudyn's own;
- the map of a 3D state to a side's plane: it inverts the construction of the state
  (X, Z, phi of a wheel placed in the yawed plane), and its linear map B is its
  derivative (central differences) and gives the rates exactly;
- the generalized forces B^T f act on an EP body as Exudyn's own force and torque loads;
- a straight run on a course the same under both tracks equals the planar lumped rig
  (spec three-d.md Sec. 4 check 1) to 1e-6 at 1 ms steps, roll, yaw and lateral
  position at round-off;
- the checks before any work.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import exudyn as exu
from exudyn.itemInterface import (
    LoadForceVector, LoadTorqueVector, MarkerBodyRigid, NodeRigidBody2D, ObjectGenericODE2, RigidBody2D,
)
from exudyn.rigidBodyUtilities import (
    EulerParameters2G, EulerParameters2RotationMatrix, RigidBodyInertia, RotationMatrix2EulerParameters,
    RotationMatrixY, RotationMatrixZ,
)

import exudyn_twt as twt
from exudyn_twt.adapter.exudyn import add_ground_track
from exudyn_twt.adapter.three_d import TrackPlane, _Frame, ep_G, ep_rotation, planar_start

from conftest import load_example


def _random_ep(rng, k):
    ep = rng.normal(size=(k, 4))
    return ep / np.linalg.norm(ep, axis=1, keepdims=True)


def test_ep_helpers_match_exudyn():
    rng = np.random.default_rng(1)
    for ep in _random_ep(rng, 20):
        assert np.allclose(ep_rotation(ep), EulerParameters2RotationMatrix(ep), rtol=0, atol=1e-14)
        assert np.allclose(ep_G(ep), EulerParameters2G(ep), rtol=0, atol=1e-14)


def _rotation_about(axis, angle):
    """Rodrigues rotation matrix about the unit ``axis`` by ``angle`` [rad]."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _state(hull_pos, hull_R, wheel_pos, wheel_R):
    rows = [np.concatenate([p, RotationMatrix2EulerParameters(R)]) for p, R in zip(wheel_pos, wheel_R)]
    rows.append(np.concatenate([hull_pos, RotationMatrix2EulerParameters(hull_R)]))
    return np.concatenate(rows)


def test_map_inverts_the_construction_in_a_yawed_plane():
    """Wheels placed at O + X e_x + Z e_z of a yawed, pitched hull's side plane and turned by
    phi about n = e_x x e_z: the map returns (X, Z, phi), also after several turns."""
    yaw, pitch, y_s = 0.7, 0.05, 1.3
    R_h = RotationMatrixZ(yaw) @ RotationMatrixY(-pitch)
    ex = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    ey = np.array([-ex[1], ex[0], 0.0])
    n = np.cross(ex, [0, 0, 1.0])
    p_h = np.array([10.0, -4.0, 1.0])
    P = p_h + y_s * R_h[:, 1]
    P_h = np.array([P[0], P[1], 0.0])
    X = np.array([-2.0, -0.5, 1.7])
    Z = np.array([0.31, 0.28, 0.35])
    wheel_pos = [P_h + (x - P_h @ ex) * ex + z * np.array([0, 0, 1.0]) for x, z in zip(X, Z)]
    start = _state(p_h, R_h, wheel_pos, [R_h] * 3)
    frame = _Frame(3, y_s, start)
    qa, va, _, data = frame.map(start, np.zeros_like(start))
    assert np.allclose(qa[:, 0], X, rtol=0, atol=1e-12)
    assert np.allclose(qa[:, 1], Z, rtol=0, atol=1e-14)
    assert np.allclose(qa[:, 2], 0.0, rtol=0, atol=1e-14)
    assert float((P_h[:2] - frame.origin) @ ey[:2]) == pytest.approx(0.0, abs=1e-12)
    phis = np.array([0.4, -1.1, 2.5])
    total = np.zeros(3)
    for _ in range(4):                               # four steps: 1.6, -4.4, 10 rad, unwrapped
        total += phis
        state = _state(p_h, R_h, wheel_pos, [_rotation_about(n, t) @ R_h for t in total])
        qa, _, _, data = frame.map(state, np.zeros_like(state))
        assert np.allclose(qa[:, 2], total, rtol=0, atol=1e-12)
        frame.commit(data)


def _three_wheels(yaw):
    """Three turned wheels 1.1 m to the side of a hull yawed by ``yaw`` [rad]: the state's
    coordinates and its side's frame."""
    R_h = RotationMatrixZ(yaw)
    p_h = np.array([1.0, 2.0, 0.9])
    wheel_pos = [p_h + R_h @ np.array([x, 1.1, -0.6]) for x in (-1.0, 0.0, 1.0)]
    wheel_R = [_rotation_about([0, 1.0, 0], a) @ R_h for a in (0.2, -0.4, 1.0)]
    c = _state(p_h, R_h, wheel_pos, wheel_R)
    return c, _Frame(3, 1.1, c)


def test_map_matrix_is_the_derivative_and_gives_the_rates():
    rng = np.random.default_rng(7)
    c, frame = _three_wheels(0.3)
    qa, va, lin, _ = frame.map(c, np.zeros_like(c))
    B = lin.dense()
    ct = rng.normal(size=c.size)
    _, va, _, _ = frame.map(c, ct)
    assert np.allclose(va.ravel(), B @ ct, rtol=0, atol=1e-13)
    # central differences of the map over the wheels' coordinates (the hull's are dropped, see
    # the module: at the committed heading they are zero for a wheel in the plane)
    h = 1e-6
    fd = np.zeros((9, c.size))
    for k in range(21):
        cp, cm = c.copy(), c.copy()
        cp[k] += h
        cm[k] -= h
        fd[:, k] = (frame.map(cp, ct)[0].ravel() - frame.map(cm, ct)[0].ravel()) / (2 * h)
    # a free Euler-parameter perturbation is not a rotation (|ep| changes); the map's phi is
    # the in-plane turn, whose derivative along |ep| is not defined the same way: compare on
    # the tangent space, i.e. on perturbations G^T w (pure rotations w) and on positions
    err = 0.0
    for i in range(3):
        ep = c[7 * i + 3:7 * i + 7]
        T = ep_G(ep).T / 4.0                  # d ep = G^T w / 4 is a rotation by w (G G^T = 4 I)
        blk_fd = fd[:, 7 * i + 3:7 * i + 7] @ T
        blk_B = B[:, 7 * i + 3:7 * i + 7] @ T
        err = max(err, float(np.max(np.abs(blk_fd - blk_B))))
        err = max(err, float(np.max(np.abs(fd[:, 7 * i:7 * i + 3] - B[:, 7 * i:7 * i + 3]))))
    assert err < 1e-8                          # central differences at h = 1e-6: ~1e-10 truncation + round-off
    # the compiled products are B^T f and B^T (a J + b D) B
    f = rng.normal(size=9)
    J, D = rng.normal(size=(9, 9)), rng.normal(size=(9, 9))
    assert np.allclose(lin.forces(f), B.T @ f, rtol=0, atol=1e-13)
    assert np.allclose(lin.jacobian(J, D, -0.7, 0.3), B.T @ (-0.7 * J + 0.3 * D) @ B, rtol=0, atol=1e-12)
    assert np.allclose(lin.jacobian(J, None, 2.0, 5.0), B.T @ (2.0 * J) @ B, rtol=0, atol=1e-12)


def test_map_reads_the_normalized_euler_parameters():
    """Scaling a node's Euler parameters (Exudyn's iterates have |ep| = 1 only to its tolerance)
    changes neither the in-plane states nor the rates' map's null direction: the map's Jacobian
    B has no component along ep (n^T G(ep) ep = 0), so the state must not have one either
    (with the raw ep, Exudyn's Newton took 2.83 instead of 2.14 iterations per step)."""
    c, frame = _three_wheels(0.4)
    qa, _, B, _ = frame.map(c, np.zeros_like(c))
    for node in range(4):
        for scale in (1.0 + 1e-6, 1.0 - 3e-7, 1.3):
            cs = c.copy()
            cs[7 * node + 3:7 * node + 7] *= scale
            qs, _, _, _ = frame.map(cs, np.zeros_like(cs))
            assert np.allclose(qs, qa, rtol=0, atol=1e-14), (node, scale, qs - qa)
    for i in range(3):
        assert abs(float(B.gn[i] @ c[7 * i + 3:7 * i + 7])) < 1e-15


def test_generalized_forces_act_as_exudyns_force_and_torque():
    """B^T (F_X, F_Z, M) on a free EP body moves it as LoadForceVector F_X e_x + F_Z e_z and
    LoadTorqueVector M n do (n = e_x x e_z), with the hull's heading yawed."""
    yaw = 0.6
    f_planar = np.array([300.0, -2000.0, 150.0])
    results = []
    for use_map in (True, False):
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        inertia = RigidBodyInertia(mass=10.0, inertiaTensor=np.diag([1.0, 2.0, 1.5]))
        bh = mbs.CreateRigidBody(inertia=inertia, referencePosition=[0, 0, 1.0],
                                 referenceRotationMatrix=RotationMatrixZ(yaw))
        bw = mbs.CreateRigidBody(inertia=inertia, referencePosition=[0.5, 0.3, 0.3],
                                 referenceRotationMatrix=RotationMatrixZ(yaw) @ RotationMatrixY(0.3))
        nh, nw = (mbs.GetObject(b)["nodeNumber"] for b in (bh, bw))
        ex = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        n = np.cross(ex, [0, 0, 1.0])
        if use_map:
            ref = np.concatenate([mbs.GetNodeParameter(k, "referenceCoordinates") for k in (nw, nh)])
            frame = _Frame(1, 0.3, ref)

            def force(mbs_, t, item, q, q_t):
                _, _, B, _ = frame.map(np.add(q, ref), np.asarray(q_t))
                return B.forces(f_planar)

            mbs.AddObject(ObjectGenericODE2(nodeNumbers=[nw, nh], massMatrix=np.zeros((14, 14)),
                                            forceUserFunction=force))
        else:
            m = mbs.AddMarker(MarkerBodyRigid(bodyNumber=bw))
            mbs.AddLoad(LoadForceVector(markerNumber=m, loadVector=(f_planar[0] * ex + [0, 0, f_planar[1]]).tolist()))
            mbs.AddLoad(LoadTorqueVector(markerNumber=m, loadVector=(f_planar[2] * n).tolist()))
        mbs.Assemble()
        ss = exu.SimulationSettings()
        ss.timeIntegration.endTime = 0.05
        ss.timeIntegration.numberOfSteps = 50
        ss.timeIntegration.verboseMode = 0
        ss.solution.file.write = False
        mbs.SolveDynamic(ss)
        ov = exu.OutputVariableType
        results.append(np.concatenate([mbs.GetNodeOutput(nw, ov.Position), mbs.GetNodeOutput(nw, ov.AngularVelocity)]))
    # the torque about n is applied through G^T: the constant world torque and the mapped one
    # agree while the body turns (50 steps, 0.05 s)
    assert np.allclose(results[0], results[1], rtol=1e-9, atol=1e-12)


@pytest.fixture(scope="module")
def rig():
    return load_example("track_on_3d_bodies")


def test_straight_run_equals_the_planar_lumped_rig(rig):
    """Spec three-d.md Sec. 4 check 1 at 1 ms steps: hull X, Z, pitch, speed and the summed wheel
    loads to 1e-6 relative; roll, yaw and lateral position at round-off; the two sides equal.
    (At 2 ms the loads differ by 1.2e-5, at 1 ms 3.8e-7, at 0.5 ms 9.5e-8: the 3D bodies'
    Euler parameters and the planar angles are integrated differently, second order in the
    step; docs/three-d.md.)"""
    r = rig.compare(end_time=0.3, step=1e-3)
    travel = r["x_planar"] - rig.HULL_X
    assert travel > 0.2                                   # it drove
    assert abs(r["x_3d"] - r["x_planar"]) < 1e-6 * travel
    assert abs(r["z_3d"] - r["z_planar"]) < 1e-6 * abs(r["z_planar"])
    assert abs(r["speed_3d"] - r["speed_planar"]) < 1e-6 * abs(r["speed_planar"])
    assert abs(r["pitch_3d"] - r["pitch_planar"]) < 1e-6 * max(abs(r["pitch_planar"]), 1e-3)
    assert r["load_difference"] < 1e-6
    assert abs(r["roll"]) < 1e-12 and abs(r["yaw"]) < 1e-12 and abs(r["lateral_position"]) < 1e-12
    assert r["sides_difference"] < 1e-10


def _two_bodies(mbs, *, planar=False, y=1.0):
    inertia = RigidBodyInertia(mass=10.0, inertiaTensor=np.diag([1.0, 2.0, 1.5]))
    bh = mbs.CreateRigidBody(inertia=inertia, referencePosition=[0.38, 0.0, 1.0])
    nodes = []
    for x in (0.0, 0.76):
        if planar:
            n = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[x, 0.3, 0.0]))
            mbs.AddObject(RigidBody2D(nodeNumber=n, mass=1.0, inertia=1.0))
        else:
            b = mbs.CreateRigidBody(inertia=inertia, referencePosition=[x, y, 0.3])
            n = mbs.GetObject(b)["nodeNumber"]
        nodes.append(n)
    return mbs.GetObject(bh)["nodeNumber"], nodes


def _add(mbs, nodes, hull, y_s, **kw):
    return add_ground_track(mbs, nodes, wheels=twt.Wheel(0.3175, 1e8),
                            track=twt.Track(EA=1e7, mass_per_length=50.0, width=0.5), pretension=1e3,
                            plane=TrackPlane(hull, y_s), **kw)


def test_checks_before_any_work():
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    hull, nodes = _two_bodies(mbs, planar=True)
    with pytest.raises(TypeError, match="RigidBody2D.*NodeRigidBodyEP"):
        _add(mbs, nodes, hull, 1.0)
    mbs = SC.AddSystem()
    hull, nodes = _two_bodies(mbs)
    with pytest.raises(ValueError, match="off the side's plane"):
        _add(mbs, nodes, hull, -1.0)                  # the other side
    with pytest.raises(ValueError, match="X increasing"):
        _add(mbs, nodes[::-1], hull, 1.0)
    with pytest.raises(ValueError, match="couple_end_rotations"):
        _add(mbs, nodes, hull, 1.0, couple_end_rotations=True)
    with pytest.raises(ValueError, match="also a wheel node"):
        _add(mbs, [nodes[0], hull], hull, 1.0)
    with pytest.raises(ValueError, match="side_offset"):
        TrackPlane(hull, float("nan"))
    h = _add(mbs, nodes, hull, 1.0)
    assert np.allclose(planar_start(mbs, nodes, TrackPlane(hull, 1.0))[:, :2], [[0.0, 0.3], [0.76, 0.3]])
    assert h.item_nodes == [int(n) for n in nodes] + [int(hull)]
