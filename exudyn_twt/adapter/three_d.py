"""The planar track element on Exudyn 3D rigid bodies: one track side of a 3D vehicle.

A track side works in its own vertical plane (``../shared/spec/three-d.md`` Sec. 1): the
plane through the hull point (0, y_s, 0)_H spanned by the hull's heading e_x (the
horizontal projection of the hull's x axis) and the world vertical e_z. The planar
element (a :class:`~exudyn_twt.element.segment.TrackSegment` or a
:class:`~exudyn_twt.element.loop.TrackLoop`) solves exactly the problem it solves in 2D,
on each wheel's in-plane state

- X = (p - O) . e_x, Z = p . e_z (p the wheel centre, O the plane's origin, below),
- phi = the wheel's turn about n = e_x x e_z (= -e_y) since the start, from the turn of
  a body-fixed vector that lay along e_x at the start (unwrapped step by step),

and rates X_t = v . e_x, Z_t = v . e_z, phi_t = omega . n. Its forces (F_X, F_Z, M) go
back as the world force F_X e_x + F_Z e_z on the wheel centre and the torque M n.

The plane's origin O moves with the hull sideways but not along the heading, so that a
world-fixed ground point keeps its X (the element's committed ground states stay where
they were): at every state, O = P - X_P e_x with P the horizontal position of the hull
point and X_P its X in the plane of the last accepted step. A straight run along the
world x axis therefore has X = world x exactly, the 2D model's coordinate.

The wheel nodes are ``NodeRigidBodyEP`` (Euler parameters: no singular orientation for
a spinning wheel or a yawing hull; Exudyn's default for ``CreateRigidBody``). The map reads
the rotations of the normalized Euler parameters ep / |ep|: Exudyn's Newton iterates keep
|ep| = 1 only to its tolerance, and the map's Jacobian (below) has no component along ep
itself. The Exudyn item is one ``ObjectGenericODE2`` over the side's wheel nodes and the hull
node.
Its Jacobian is the planar element's, mapped with the same linear map B as the forces
(K_3D = B^T K_2D B, D_3D = B^T D_2D B); what it drops:

- the derivative of B itself (the turn of e_x with the hull's yaw; the torques' map G(ep)^T n
  and the spin rate n^T G(ep) ep_t, both linear in ep): terms of the size force x rotation and
  damping x spin rate. Added exactly, the torque and spin-rate terms changed Exudyn's Newton
  iterations per step by 0.004 (2.141 with, 2.137 without, 5 s of the 3D M1A1), so they are
  left out;
- the dependence of X on the hull node's coordinates: X_w = (p_w - P) . e_x + X_P, whose
  derivative by the hull position is e_x,c - e_x (zero at the committed heading) and by
  the yaw (p_w - P) . e_y (zero for a wheel in the side's plane).

What the projection drops: a wheel's plane differs from the vertical plane by the hull's
roll; the element sees the wheel's centre and spin in the vertical plane, and the
out-of-plane parts of the track's forces (cos(roll) - 1, about 0.15 % at 3 deg) are not
modelled.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

import exudyn as exu

from exudyn_twt.adapter import _plane
from exudyn_twt.adapter.exudyn import TrackSegmentHandle
from exudyn_twt.adapter.graphics import PlaneFrame

__all__ = ["TrackPlane", "TrackHandle3D", "ep_rotation", "ep_G", "planar_start"]

EP_NODE_TYPE = "RigidBodyEP"
_NC = 7            # ODE2 coordinates of a NodeRigidBodyEP: position (3) and Euler parameters (4)


@dataclass(frozen=True)
class TrackPlane:
    """Where a track side of a 3D vehicle lies.

    Parameters
    ----------
    hull_node : int
        The hull's ``NodeRigidBodyEP`` node number (its heading and position define the plane).
    side_offset : float
        y_s [m]: the side's offset along the hull's y axis from the hull node's position
        (left +, right -; +/- half the track gauge).
    """

    hull_node: int
    side_offset: float

    def __post_init__(self) -> None:
        y = float(self.side_offset)
        if not math.isfinite(y):
            raise ValueError(f"TrackPlane: side_offset must be a finite length in m, got {self.side_offset!r}")
        object.__setattr__(self, "side_offset", y)
        object.__setattr__(self, "hull_node", int(self.hull_node))


def ep_rotation(ep: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of Euler parameters ``ep`` (..., 4) = (e0, e1, e2, e3),
    Exudyn's convention (body to world)."""
    e0, e1, e2, e3 = np.moveaxis(np.asarray(ep, dtype=float), -1, 0)
    A = np.empty(np.shape(e0) + (3, 3))
    A[..., 0, 0] = 1.0 - 2.0 * (e2 * e2 + e3 * e3)
    A[..., 0, 1] = 2.0 * (e1 * e2 - e0 * e3)
    A[..., 0, 2] = 2.0 * (e1 * e3 + e0 * e2)
    A[..., 1, 0] = 2.0 * (e1 * e2 + e0 * e3)
    A[..., 1, 1] = 1.0 - 2.0 * (e1 * e1 + e3 * e3)
    A[..., 1, 2] = 2.0 * (e2 * e3 - e0 * e1)
    A[..., 2, 0] = 2.0 * (e1 * e3 - e0 * e2)
    A[..., 2, 1] = 2.0 * (e2 * e3 + e0 * e1)
    A[..., 2, 2] = 1.0 - 2.0 * (e1 * e1 + e2 * e2)
    return A


def ep_G(ep: np.ndarray) -> np.ndarray:
    """The matrices G (..., 3, 4) with world angular velocity omega = G ep_t (Exudyn's
    ``EulerParameters2G``); a world torque M acts on the Euler parameters as G^T M."""
    e0, e1, e2, e3 = np.moveaxis(np.asarray(ep, dtype=float), -1, 0)
    G = np.empty(np.shape(e0) + (3, 4))
    G[..., 0, :] = np.stack([-e1, e0, -e3, e2], axis=-1)
    G[..., 1, :] = np.stack([-e2, e3, e0, -e1], axis=-1)
    G[..., 2, :] = np.stack([-e3, -e2, e1, e0], axis=-1)
    return 2.0 * G


def _node_start(mbs, node: int) -> np.ndarray:
    data = mbs.GetNode(int(node))
    ref = np.asarray(data.get("referenceCoordinates"), dtype=float)
    init = np.asarray(data.get("initialCoordinates", np.zeros_like(ref)), dtype=float)
    return ref + init


def _node_start_rate(mbs, node: int) -> np.ndarray:
    data = mbs.GetNode(int(node))
    return np.asarray(data.get("initialCoordinates_t", np.zeros(_NC)), dtype=float)


def check_ep_node(mbs, node: int, caller: str, role: str) -> None:
    """Refuse a node that is not a ``NodeRigidBodyEP`` of this mbs (the message names it)."""
    try:
        data = mbs.GetNode(int(node))
    except Exception as exc:
        raise ValueError(f"{caller}: {role} {node!r} is not a node number of this mbs") from exc
    typ = data.get("nodeType", "")
    if typ != EP_NODE_TYPE:
        raise TypeError(f"{caller}: {role} node {int(node)} is a {typ!r} node; a track side on 3D bodies needs "
                        "NodeRigidBodyEP nodes (mbs.CreateRigidBody's default nodeType, "
                        "exu.NodeType.RotationEulerParameters)")


@dataclass(frozen=True)
class PlaneMap:
    """The linear map B (3N x 7(N+1)) of the item's coordinates to the in-plane ones at one
    state: rows X_i = e_x . p_i, Z_i = p_i,z, phi_i = n^T G(ep_i) ep_i (a wheel's own columns;
    the hull's are zero). ``forces`` and ``jacobian`` apply it without forming it."""

    n: int
    ex0: float
    ex1: float
    gn: np.ndarray
    gx: np.ndarray
    lateral_velocity: np.ndarray
    """(N,) the wheel centres' velocities along e_y [m/s] (the lateral shear's input)."""

    def forces(self, f: np.ndarray) -> np.ndarray:
        """B^T f: generalized forces on the item's coordinates of planar forces f (3N)."""
        out = np.empty(_NC * (self.n + 1))
        _plane.map_forces(np.ascontiguousarray(f, dtype=float), self.n, self.ex0, self.ex1, self.gn, out)
        return out

    def jacobian(self, J: np.ndarray, D: np.ndarray | None, a: float, b: float) -> np.ndarray:
        """B^T (a J + b D) B (D None: a J only)."""
        m = _NC * (self.n + 1)
        out = np.empty((m, m))
        D = np.zeros((0, 0)) if D is None else np.ascontiguousarray(D, dtype=float)
        _plane.map_jacobian(np.ascontiguousarray(J, dtype=float), D, float(a), float(b), self.n, self.ex0,
                            self.ex1, self.gn, out)
        return out

    def add_lateral_forces(self, out: np.ndarray, Fy: np.ndarray, Mx: np.ndarray) -> np.ndarray:
        """``out`` += the generalized forces of lateral forces ``Fy`` (N) along e_y on the wheel
        centres and roll moments ``Mx`` (N) about e_x."""
        _plane.map_lateral_forces(np.ascontiguousarray(Fy, dtype=float), np.ascontiguousarray(Mx, dtype=float),
                                  self.n, self.ex0, self.ex1, self.gx, out)
        return out

    def add_lateral_jacobian(self, out: np.ndarray, lat: Any, a: float, b: float) -> np.ndarray:
        """``out`` += the lateral shear's terms of the item's Jacobian (see `_plane.map_lateral_jacobian`),
        ``lat`` a `~exudyn_twt.element.core.records.LateralSolution` with its derivatives."""
        f = np.ascontiguousarray
        _plane.map_lateral_jacobian(f(lat.jacobian, dtype=float), f(lat.qdot_jacobian, dtype=float),
                                    f(lat.damping, dtype=float), f(lat.coupling, dtype=float), float(a), float(b),
                                    self.n, self.ex0, self.ex1, self.gn, out)
        return out

    def dense_lateral(self) -> np.ndarray:
        """B_y (N x 7(N+1)): the rows v . e_y of the wheels (for tests)."""
        n = self.n
        B = np.zeros((n, _NC * (n + 1)))
        for i in range(n):
            B[i, _NC * i] = -self.ex1
            B[i, _NC * i + 1] = self.ex0
        return B

    def dense(self) -> np.ndarray:
        """B as a dense array (for tests and inspection)."""
        n = self.n
        B = np.zeros((3 * n, _NC * (n + 1)))
        for i in range(n):
            B[3 * i, _NC * i] = self.ex0
            B[3 * i, _NC * i + 1] = self.ex1
            B[3 * i + 1, _NC * i + 2] = 1.0
            B[3 * i + 2, _NC * i + 3:_NC * i + 7] = self.gn[i]
        return B


class _Frame:
    """The side's plane at the last accepted state and the map of a state to the plane.

    Coordinates ``c`` and rates ``ct`` are flat arrays of the item's nodes (the wheels,
    then the hull), 7 each (absolute: reference + displacement).
    """

    def __init__(self, n_wheels: int, side_offset: float, c0: np.ndarray):
        self.n = int(n_wheels)
        self.y_s = float(side_offset)
        C = c0.reshape(self.n + 1, _NC)
        ex, P = self._heading_and_point(C[self.n])
        self.origin = P - float(P @ ex) * ex        # X along the heading = world coordinate along it
        self.heading = ex
        A = ep_rotation(C[:self.n, 3:])
        ex3 = np.array([ex[0], ex[1], 0.0])
        self.body_vector = np.einsum("nji,j->ni", A, ex3)    # A^T e_x: body-fixed, along e_x at the start
        self.alpha = np.zeros(self.n)
        self.phi = np.zeros(self.n)

    def _heading_and_point(self, hull: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        A_h = ep_rotation(hull[3:])
        hx = A_h[:2, 0]
        norm = math.hypot(hx[0], hx[1])
        if not norm > 1e-9:
            raise ValueError("track side on 3D bodies: the hull's x axis is vertical (no heading)")
        ex = hx / norm
        P = hull[:2] + self.y_s * A_h[:2, 1]
        return ex, P

    def map(self, c: np.ndarray, ct: np.ndarray) -> tuple[np.ndarray, np.ndarray, "PlaneMap", np.ndarray]:
        """(qa (N, 3), va (N, 3), the linear map B at this state, frame data) of absolute
        coordinates ``c`` and rates ``ct`` (one compiled call, `_plane.plane_map`); the
        frame data commit the plane at this state (:meth:`commit`)."""
        n = self.n
        qa = np.empty((n, 3))
        va = np.empty((n, 3))
        gn = np.empty((n, 4))
        gx = np.empty((n, 4))
        lat = np.empty(n)
        data = np.empty(4 + 2 * n)
        ok = _plane.plane_map(np.ascontiguousarray(c, dtype=float), np.ascontiguousarray(ct, dtype=float), n,
                              self.y_s, self.origin, self.heading, self.body_vector, self.alpha, self.phi,
                              qa, va, gn, gx, lat, data)
        if not ok:
            raise ValueError("track side on 3D bodies: the hull's x axis is vertical (no heading)")
        return qa, va, PlaneMap(n, float(data[2]), float(data[3]), gn, gx, lat), data

    def commit(self, data: np.ndarray) -> None:
        n = self.n
        self.origin = np.array(data[:2], dtype=float)
        self.heading = np.array(data[2:4], dtype=float)
        self.alpha = np.array(data[4:4 + n], dtype=float)
        self.phi = np.array(data[4 + n:4 + 2 * n], dtype=float)


def planar_start(mbs, wheel_nodes: Sequence[int], plane: TrackPlane) -> np.ndarray:
    """(N, 3) in-plane start states (X, Z, phi = 0) of 3D wheel nodes in a side's plane:
    what the side's track pieces take as ``q_ref``."""
    nodes = [int(w) for w in wheel_nodes] + [plane.hull_node]
    c0 = np.concatenate([_node_start(mbs, n) for n in nodes])
    frame = _Frame(len(wheel_nodes), plane.side_offset, c0)
    qa, _, _, _ = frame.map(c0, np.zeros_like(c0))
    return qa


class TrackHandle3D(TrackSegmentHandle):
    """What :func:`~exudyn_twt.adapter.exudyn.add_track_segment` returns for a track side on
    3D bodies (``plane=``): a :class:`~exudyn_twt.adapter.exudyn.TrackSegmentHandle` whose
    Exudyn item works on the wheels' and the hull's ``NodeRigidBodyEP`` coordinates.

    Attributes (besides the planar handle's)
    ----------
    plane : :class:`TrackPlane`
    item_nodes : the item's nodes: ``wheel_nodes`` then the hull node
    frame : the side's plane at the last accepted step (``origin``, ``heading``)
    """

    def __init__(self, mbs, segment, wheel_nodes, *, plane: TrackPlane, lateral_shear: bool = True, **kw):
        self.plane = plane
        self.item_nodes = [int(n) for n in wheel_nodes] + [plane.hull_node]
        super().__init__(mbs, segment, wheel_nodes, **kw)
        self._wheel_check_pending = False     # the planar model check reads 2D items: not for 3D
        self._refresh_reference()
        c0 = np.concatenate([_node_start(mbs, n) for n in self.item_nodes])
        self.frame = _Frame(self.n_wheels, plane.side_offset, c0)
        self._memo: tuple | None = None
        self._cache_last = None
        self._record_frames: list[tuple[float, float, float, float]] = []
        self.lateral_shear = bool(lateral_shear) and _takes_lateral(segment)
        """True: the wheels' lateral velocities go to the segment (lateral shear of its ground
        pieces, spec three-d.md Sec. 3); False: in-plane forces only."""

    # the item's coordinates are 7 per node, the wheels' and the hull's
    def _refresh_reference(self) -> None:
        try:
            ref = np.concatenate([np.asarray(self._mbs.GetNodeParameter(n, "referenceCoordinates"), dtype=float)
                                  for n in self.item_nodes])
        except Exception:
            return
        self.reference = ref.reshape(-1, _NC)
        self._ref_flat = ref

    def _mapped(self, q, q_t) -> tuple:
        memo = self._memo
        if memo is not None and memo[0] is q and memo[1] is q_t:
            return memo[2]
        c = np.add(q, self._ref_flat)
        ct = np.asarray(q_t, dtype=float)
        out = self.frame.map(c, ct)
        self._memo = (q, q_t, out)
        return out

    def absolute(self, q, q_t) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) in-plane states and rates (X, Z, phi) of the wheels from the item's 3D
        coordinates (displacements, as Exudyn passes them)."""
        qa, va, _, _ = self._mapped(q, q_t)
        return qa, va

    def _solve_extra(self, q, q_t) -> dict:
        if not self.lateral_shear:
            return {}
        return {"lateral_velocity": self._mapped(q, q_t)[2].lateral_velocity}

    def _trial_solve(self, t: float, q, q_t, dt: float, jacobian: bool = True):
        sol = super()._trial_solve(t, q, q_t, dt, jacobian)
        self._cache_last = sol
        return sol

    def _force_uf(self, mbs, t, itemNumber, q, q_t):
        f = super()._force_uf(mbs, t, itemNumber, q, q_t)
        _, _, B, _ = self._mapped(q, q_t)
        out = B.forces(f)
        sol = self._cache_last
        lat = getattr(sol, "lateral", None) if sol is not None else None
        if lat is not None:
            B.add_lateral_forces(out, lat.forces, lat.moments)
        return out

    def _jacobian_uf(self, mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        self.stats.jacobian_calls += 1
        dt = self._step_size(t)
        sol = self._trial_solve(t, q, q_t, dt)
        _, _, B, _ = self._mapped(q, q_t)
        m = _NC * (self.n_wheels + 1)
        if sol is None:
            return np.full((m, m), np.nan)
        damp = getattr(sol, "damping", None)
        out = B.jacobian(np.asarray(sol.jacobian, dtype=float), None if damp is None else np.asarray(damp, float),
                         -fODE2, -fODE2_t)
        lat = getattr(sol, "lateral", None)
        if lat is not None and lat.damping is not None:
            B.add_lateral_jacobian(out, lat, -fODE2, -fODE2_t)
        return out

    def _post_step(self, mbs, t) -> None:
        super()._post_step(mbs, t)
        q, v = self._accepted_coordinates
        self._memo = None
        _, _, _, data = self._mapped(q, v)
        self.frame.commit(data)
        self._memo = None
        rec = self.recorder
        if len(rec.times) > len(self._record_frames):      # the planar step recorded: its plane
            self._record_frames.append((*self.frame.origin, *self.frame.heading))

    def reset(self) -> None:
        """The planar handle's reset, and the side's plane back at the nodes' start state (a new
        ``SolveDynamic`` starts from the initial coordinates; the plane and the wheels' unwrapped
        turns are the adapter's time history, like its time base)."""
        super().reset()
        self._memo = None
        self._record_frames = []
        c0 = np.concatenate([_node_start(self._mbs, n) for n in self.item_nodes])
        self.frame = _Frame(self.n_wheels, self.plane.side_offset, c0)

    # -- graphics: the planar drawing in the side's plane ----------------------
    @property
    def outward(self) -> float:
        """+1 for a side left of the hull's centre line (side_offset >= 0), -1 right of it:
        the direction (along e_y) a drawing's out-of-plane offset goes."""
        return 1.0 if self.plane.side_offset >= 0.0 else -1.0

    def plane_frame(self, origin: Any = None, heading: Any = None) -> PlaneFrame:
        """The :class:`~exudyn_twt.adapter.graphics.PlaneFrame` (drawing -> world) of the plane
        with ``origin`` and ``heading`` (2 each); default the committed plane (``frame``)."""
        o = self.frame.origin if origin is None else origin
        h = self.frame.heading if heading is None else heading
        return PlaneFrame((float(o[0]), float(o[1])), (float(h[0]), float(h[1])), self.outward)

    def recorded_frames(self) -> np.ndarray:
        """(n, 4) the plane (origin x, y, heading x, y) at each record of ``history()``."""
        return np.asarray(self._record_frames, dtype=float).reshape(-1, 4)

    def _drawn(self, tvis: float | None, configuration) -> tuple[list, Any] | None:
        """The planar handle's choice of the drawn state (see ``graphics_data``), each with
        the plane it is expressed in: the committed plane for the committed solution, the
        plane recorded with a record, the plane of the visualization state for a solve at it.
        A loop's live solution draws all its pieces (a free span without pins, as the
        replay); a record holds the ground segment's shape only (as in 2D)."""
        last, t_last = self.last_solution, self.last_solution_time
        if tvis is not None:
            tol = 1e-6 * max(1.0, abs(tvis))
            if last is not None and t_last is not None and abs(t_last - tvis) <= tol:
                return self._piece_snapshots(last), self.plane_frame()
            rec = self.recorder
            if rec.times and len(self._record_frames) == len(rec.times):
                i = int(np.argmin(np.abs(np.asarray(rec.times) - tvis)))
                f = self._record_frames[i]
                return [(rec.rows[i], self.graphics)], self.plane_frame(f[:2], f[2:])
        if last is not None:
            return self._piece_snapshots(last), self.plane_frame()
        try:           # before any run: a solve at the visualization state, in its plane
            mbs = self._mbs
            ov = exu.OutputVariableType
            c = np.concatenate([np.asarray(mbs.GetNodeOutput(n, ov.Coordinates, configuration=configuration), float)
                                for n in self.item_nodes]) + self._ref_flat
            ct = np.concatenate([np.asarray(mbs.GetNodeOutput(n, ov.Coordinates_t, configuration=configuration),
                                            float) for n in self.item_nodes])
            qa, va, _, data = self.frame.map(c, ct)
            sol = self.segment.solve(qa, va, 0.0)
        except Exception:
            return None
        return self._piece_snapshots(sol), self.plane_frame(data[:2], data[2:4])

    def _piece_snapshots(self, sol: Any) -> list:
        pieces = getattr(sol, "pieces", None)
        if pieces is None:
            return [(self._snapshot_of(sol), self.graphics)]
        no_pins = dataclasses.replace(self.graphics, show_pins=False)
        out = []
        for p in pieces:
            snap = self._snapshot_of(p)
            out.append((snap, self.graphics if snap["nodes"].shape[0] > 2 else no_pins))
        return out


def _takes_lateral(segment: Any) -> bool:
    """Whether ``segment.solve`` takes ``lateral_velocity`` (TrackSegment, TrackLoop)."""
    import inspect
    try:
        return "lateral_velocity" in inspect.signature(segment.solve).parameters
    except (TypeError, ValueError):
        return False


def check_plane(mbs, plane: Any, wheel_nodes: Sequence[int], caller: str) -> TrackPlane:
    """The TrackPlane of ``plane`` after checking its nodes (EP nodes, the hull not a wheel)."""
    if not isinstance(plane, TrackPlane):
        raise TypeError(f"{caller}: plane must be a TrackPlane(hull_node, side_offset), got {plane!r}")
    for i, w in enumerate(wheel_nodes):
        check_ep_node(mbs, w, caller, f"wheel_nodes[{i}] =")
    check_ep_node(mbs, plane.hull_node, caller, "the plane's hull_node")
    if plane.hull_node in [int(w) for w in wheel_nodes]:
        raise ValueError(f"{caller}: the plane's hull_node {plane.hull_node} is also a wheel node")
    return plane


def check_wheel_nodes_3d(mbs, segment: Any, wheel_nodes: Sequence[int], plane: TrackPlane, caller: str) -> None:
    """Refuse 3D wheel nodes whose in-plane start (X, Z) is more than half the wheel radius
    from a track piece's ``q_ref``, or that stand off the side's plane by more than that
    (the message names the node and both values)."""
    from exudyn_twt.adapter.model_checks import POSITION_TOLERANCE, track_pieces

    start = planar_start(mbs, wheel_nodes, plane)
    c0 = np.concatenate([_node_start(mbs, n) for n in [int(w) for w in wheel_nodes] + [plane.hull_node]])
    frame = _Frame(len(wheel_nodes), plane.side_offset, c0)
    ex = frame.heading
    ey = np.array([-ex[1], ex[0]])
    index = {int(w): i for i, w in enumerate(wheel_nodes)}
    for piece, nodes, piece_name in track_pieces(segment, [int(w) for w in wheel_nodes]):
        q_ref = getattr(piece, "q_ref", None)
        radii = getattr(piece, "radii", None)
        if q_ref is None or radii is None:
            continue
        q_ref = np.asarray(q_ref, dtype=float)
        where = "the segment's" if piece_name is None else f"piece {piece_name!r}'s"
        for i, node in enumerate(nodes):
            k = index[int(node)]
            tol = POSITION_TOLERANCE * float(radii[i])
            off = float((c0[_NC * k:_NC * k + 2] - frame.origin) @ ey)
            if not abs(off) <= tol:
                raise ValueError(f"{caller}: wheel node {node} stands {off:.4g} m off the side's plane (hull node "
                                 f"{plane.hull_node}, side_offset {plane.side_offset:g} m), more than half its "
                                 f"wheel radius ({tol:.3g} m): wrong side_offset or a node of the other side")
            gap = float(np.hypot(*(start[k, :2] - q_ref[i, :2])))
            if not gap <= tol:
                raise ValueError(
                    f"{caller}: wheel node {node} starts at in-plane (X, Z) = ({start[k, 0]:.6g}, {start[k, 1]:.6g}) "
                    f"m but {where} q_ref[{i}] is ({q_ref[i, 0]:.6g}, {q_ref[i, 1]:.6g}) m, {gap:.3g} m apart (more "
                    f"than half the wheel radius, {tol:.3g} m): give the nodes in the track's wheel order, rear to "
                    "front (X increasing along the hull's heading)")
