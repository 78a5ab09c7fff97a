"""Checks of how a track element sits in an Exudyn model (used by `exudyn_twt.adapter.exudyn`).

- :func:`check_wheel_nodes`, at registration: each wheel node starts where the track piece's
  ``q_ref`` puts that wheel (a reversed, shuffled or wrong node list is refused with the node
  and both positions), and, where the model draws the wheel as a circle, with its radius.
- :func:`unheld_end_wheels`, at the first step: the end wheels whose rotation or X nothing in
  the model but the track acts on (a segment that is not part of a closed loop then unwinds,
  or pulls its end wheels together, until it is slack).

Both read the items of the ``mbs`` (nodes, bodies, markers, connectors, loads) as Exudyn
1.13.6 reports them (``GetNode``, ``GetObject``, ``GetMarker``, ``GetLoad``). The second is
conservative: an item it does not know counts as acting on every coordinate it touches, so
it can miss an unheld wheel, never warn about a held one.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

#: A drawn wheel circle whose radius differs from the track's wheel by more than this
#: fraction is a mismatch.
RADIUS_TOLERANCE = 0.05
#: A node may start up to this fraction of its wheel's radius from its ``q_ref`` position
#: (round-off, an initial sinkage); a wheel of another place in the list is further away.
POSITION_TOLERANCE = 0.5

_X, _Z, _PHI = 0, 1, 2
_ALL = frozenset((_X, _Z, _PHI))
_POSITION = frozenset((_X, _Z))


def node_start(mbs, node: int) -> np.ndarray:
    """(X, Z, phi) of ``node`` at the start of a simulation: reference + initial coordinates."""
    data = mbs.GetNode(int(node))
    ref = np.asarray(data.get("referenceCoordinates", np.zeros(3)), dtype=float)
    init = np.asarray(data.get("initialCoordinates", np.zeros_like(ref)), dtype=float)
    return ref + init


def track_pieces(segment: Any, wheel_nodes: Sequence[int]) -> list[tuple[Any, list[int], str | None]]:
    """(piece, its wheel nodes, piece name) of a registered element: a loop's pieces, else the
    element itself (name None)."""
    pieces = getattr(segment, "pieces", None)
    if pieces is None:
        return [(segment, list(wheel_nodes), None)]
    names = getattr(segment, "piece_names", [None] * len(pieces))
    return [(p, [wheel_nodes[int(i)] for i in idx], nm) for (p, idx), nm in zip(pieces, names)]


class _Items:
    """The items of an ``mbs`` read once, by what refers to a node."""

    def __init__(self, mbs):
        sd = mbs.systemData
        self.mbs = mbs
        self.objects = [mbs.GetObject(i) for i in range(sd.NumberOfObjects())]
        self.markers = [mbs.GetMarker(i) for i in range(sd.NumberOfMarkers())]
        self.loads = [mbs.GetLoad(i) for i in range(sd.NumberOfLoads())]

    def bodies_on(self, node: int) -> set[int]:
        return {i for i, o in enumerate(self.objects) if _as_int(o.get("nodeNumber")) == node}

    def drawn_radii(self, node: int) -> list[float]:
        """Radii [m] of the circles centred at the node that its bodies draw."""
        radii = []
        for b in sorted(self.bodies_on(node)):
            try:
                gfx = self.mbs.GetObject(b, addGraphicsData=True).get("VgraphicsData", [])
            except Exception:  # noqa: BLE001 - an item without graphics data
                continue
            for g in gfx if isinstance(gfx, list) else []:
                if isinstance(g, dict) and g.get("type") == "Circle":
                    pos = np.asarray(g.get("position", (0.0, 0.0, 0.0)), dtype=float)
                    if np.all(np.abs(pos[:2]) < 1e-9):
                        radii.append(float(g["radius"]))
        return radii

    def acting_on(self, node: int, exclude: set[int]) -> set[int]:
        """The coordinates of ``node`` (0 X, 1 Z, 2 phi) that items other than its bodies and
        the objects ``exclude`` act on."""
        bodies = self.bodies_on(node)
        marker_coords = {m: _marker_coordinates(mk, node, bodies) for m, mk in enumerate(self.markers)}
        acting: set[int] = set()
        for i, obj in enumerate(self.objects):
            if i in exclude or i in bodies:
                continue
            if node in [_as_int(n) for n in _as_list(obj.get("nodeNumbers"))]:
                acting |= _ALL                          # another element over the node
            for m in _as_list(obj.get("markerNumbers")):
                acting |= _connector_coordinates(obj, marker_coords.get(_as_int(m), set()))
        for load in self.loads:
            acting |= _load_coordinates(load, marker_coords.get(_as_int(load.get("markerNumber")), set()))
        return acting


def _as_int(v: Any) -> int | None:
    try:
        return int(v)
    except (TypeError, ValueError):
        return None


def _as_list(v: Any) -> list:
    if v is None:
        return []
    try:
        return list(v)
    except TypeError:
        return [v]


def _has_function(item: dict, key: str) -> bool:
    f = item.get(key, 0)
    return not (f is None or (isinstance(f, int) and f == 0))


def _marker_coordinates(marker: dict, node: int, bodies: set[int]) -> set[int]:
    """The coordinates of ``node`` a marker passes forces to (empty if it is not on it)."""
    typ = marker.get("markerType", "")
    if _as_int(marker.get("nodeNumber")) == node:
        if typ == "NodeCoordinate":
            return {int(marker["coordinate"])}
        return set(_POSITION) if typ == "NodePosition" else set(_ALL)
    if _as_int(marker.get("bodyNumber")) in bodies:
        if typ == "BodyMass":
            return set(_POSITION)
        if typ == "BodyPosition":
            lever = np.asarray(marker.get("localPosition", (0.0, 0.0, 0.0)), dtype=float)[:2]
            return set(_POSITION) if not np.any(lever) else set(_ALL)
        return set(_ALL)
    if node in [_as_int(n) for n in _as_list(marker.get("nodeNumbers"))] or \
            bodies & {_as_int(b) for b in _as_list(marker.get("bodyNumbers"))}:
        return set(_ALL)
    return set()


def _directions(vector: Any) -> set[int]:
    v = np.asarray(vector, dtype=float).ravel()
    return {i for i in (_X, _Z) if i < v.size and v[i] != 0.0}


def _through(coords: set[int], directions: set[int]) -> set[int]:
    """What forces along ``directions`` [X, Z] at a marker with ``coords`` act on (a marker
    that also has phi sits off the centre: its forces turn the wheel too)."""
    out = coords & directions
    if out and _PHI in coords:
        out.add(_PHI)
    return out


def _connector_coordinates(obj: dict, coords: set[int]) -> set[int]:
    if not coords:
        return set()
    if obj.get("objectType") == "ConnectorCartesianSpringDamper" and not _has_function(obj, "springForceUserFunction"):
        return _through(coords, _directions(obj.get("stiffness", (1, 1, 1))) | _directions(obj.get("damping", (1, 1, 1))))
    return coords


def _load_coordinates(load: dict, coords: set[int]) -> set[int]:
    if not coords:
        return set()
    typ = load.get("loadType", "")
    varying = _has_function(load, "loadVectorUserFunction")
    if typ in ("MassProportional", "ForceVector"):
        return _through(coords, set(_POSITION) if varying else _directions(load.get("loadVector", (1, 1, 1))))
    if typ == "TorqueVector":
        vec = np.asarray(load.get("loadVector", (0, 0, 1)), dtype=float).ravel()
        return coords & {_PHI} if varying or (vec.size > 2 and vec[2] != 0.0) else set()
    return coords


def check_wheel_nodes(mbs, segment: Any, wheel_nodes: Sequence[int], caller: str) -> None:
    """Refuse wheel nodes that do not start where the track pieces' ``q_ref`` put their wheels.

    For every piece with ``q_ref`` and ``radii`` (TrackSegment, TrackSpan; a loop piece by
    piece): a node starting (reference + initial coordinates) more than half its wheel's
    radius from its ``q_ref`` (X, Z), or drawn by its bodies as circles none of which has
    the wheel's radius (to 5 %), raises ValueError naming the node and both values. phi is
    not compared (a wheel turned from its ``q_ref`` phi stretches the track, as intended).
    Pieces without ``q_ref`` (any other segment object) are not checked.
    """
    items = None
    for piece, nodes, piece_name in track_pieces(segment, wheel_nodes):
        q_ref = getattr(piece, "q_ref", None)
        radii = getattr(piece, "radii", None)
        if q_ref is None or radii is None:
            continue
        q_ref = np.asarray(q_ref, dtype=float)
        radii = np.asarray(radii, dtype=float)
        if q_ref.shape != (len(nodes), 3) or radii.shape != (len(nodes),):
            continue
        where = "the segment's" if piece_name is None else f"piece {piece_name!r}'s"
        for i, node in enumerate(nodes):
            label = f"wheel_nodes[{wheel_nodes.index(node)}]" if piece_name is None else \
                f"piece {piece_name!r} wheel {i}"
            start = node_start(mbs, node)
            gap = float(np.hypot(*(start[:2] - q_ref[i, :2])))
            tol = POSITION_TOLERANCE * radii[i]
            if not gap <= tol:
                raise ValueError(
                    f"{caller}: {label} = node {node} starts at (X, Z) = ({start[0]:.6g}, {start[1]:.6g}) m but "
                    f"{where} q_ref[{i}] is ({q_ref[i, 0]:.6g}, {q_ref[i, 1]:.6g}) m, {gap:.3g} m apart (more than "
                    f"half the wheel radius, {tol:.3g} m): give the nodes in the track's wheel order, A to B "
                    f"(X increasing)")
            if items is None:
                items = _Items(mbs)
            drawn = items.drawn_radii(node)
            if drawn and all(abs(d - radii[i]) > RADIUS_TOLERANCE * radii[i] for d in drawn):
                raise ValueError(
                    f"{caller}: {label} = node {node} is drawn as a wheel of radius "
                    f"{', '.join(f'{d:.6g}' for d in drawn)} m but {where} wheel {i} has radius {radii[i]:.6g} m "
                    f"(more than {100 * RADIUS_TOLERANCE:g} % apart): wrong node, or wrong Wheel radius "
                    f"(check_nodes=False skips this check)")


def end_wheels(segment: Any) -> list[int] | None:
    """Indices (in the element's wheel list) of the wheels a track element's end tensions act
    on alone: the first and last wheel of a TrackSegment or TrackSpan; the wheels of a loop
    that end one piece only (a wheel ending two pieces is held by the other). None for an
    element of another kind (not checked)."""
    from exudyn_twt.element.loop import TrackLoop
    from exudyn_twt.element.segment import TrackSegment, TrackSpan
    if isinstance(segment, (TrackSegment, TrackSpan)):
        return [0, segment.n_wheels - 1]
    if isinstance(segment, TrackLoop):
        count: dict[int, int] = {}
        for piece, idx in segment.pieces:
            if not isinstance(piece, (TrackSegment, TrackSpan)):
                return None
            for i in (int(idx[0]), int(idx[-1])):
                count[i] = count.get(i, 0) + 1
        return sorted(i for i, c in count.items() if c == 1)
    return None


def unheld_end_wheels(mbs, segment: Any, wheel_nodes: Sequence[int], object_number: int) -> tuple[list, list]:
    """(nodes whose rotation, nodes whose X) nothing but the track element acts on, over the
    element's end wheels (:func:`end_wheels`); ([], []) for an element not checked."""
    ends = end_wheels(segment)
    if not ends:
        return [], []
    items = _Items(mbs)
    free_phi, free_x = [], []
    for i in ends:
        node = int(wheel_nodes[i])
        acting = items.acting_on(node, {int(object_number)})
        if _PHI not in acting:
            free_phi.append(node)
        if _X not in acting:
            free_x.append(node)
    return free_phi, free_x
