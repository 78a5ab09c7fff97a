"""The track element in Exudyn's tool chain: its outputs as Exudyn sensors, its drawing replayed.

``AddTrackSensors(mbs, handle, outputs=[...])`` adds one ``SensorUserFunction`` per
output of a registered track element (:func:`exudyn_twt.adapter.exudyn.add_track_segment`, the
loop handle of :func:`exudyn_twt.adapter.exudyn.add_track_loop`, or one piece of a loop, e.g.
``VehicleModel.segment``) and returns the sensor numbers by output name. They are
ordinary Exudyn sensors: ``storeInternal`` data (``mbs.GetSensorStoredData``), sensor
files, ``exudyn.plot.PlotSensor`` and ``mbs.GetSensorValues`` work as for any item.

``AddTrackReplay(mbs, handle, source)`` makes the element draw the track shape and the
ground pressure stored by its ``"track_shape"`` sensor (from ``storeInternal`` data or
from the sensor file) at the visualization time, so that ``mbs.SolutionViewer()`` (or
``exudyn.interactive.SolutionViewer``) replays a stored solution with the element's
drawing. The wheels are Exudyn coordinates (in the solution file); the track shape is
the element's internal state, which is why it travels in a sensor. A track side of a 3D
vehicle (``plane=``) also has a ``plane_frame`` output: its plane (origin, heading) at each
stored time, which its replay draws the record in (the plane follows the hull's history,
not only its state at that time, so it cannot be rebuilt from the solution file alone).

How Exudyn 1.13.6 evaluates a ``SensorUserFunction`` during ``SolveDynamic`` (checked
by ``tests/test_sensors.py``): once at the initial time before the first step (to size
the sensor; that value is neither stored nor written), then after each accepted step
that reaches ``simulationSettings.solution.sensors.writePeriod``, AFTER the post-step
user function. The adapter commits the element in the post-step function, so at every
stored sensor time the element's ``last_solution`` is the converged solution of that
accepted step, and ``last_solution_time`` equals the sensor's time. The sensors read
exactly that; when the element has no commit at the sensor's time (the sizing call, a
call outside a simulation at another time, a configuration other than ``Current``)
they return NaN, never a trial state.

Values are NaN-padded to a fixed length (Exudyn's ``storeInternal`` needs one): the
``track_shape`` vector has a capacity for node positions and ground samples, fixed when
the sensors are added. A state that does not fit raises (with the capacity's name).

This module imports Exudyn; the physics core does not.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

import exudyn as exu
from exudyn.basicUtilities import OutputFilePath
from exudyn.itemInterface import SensorUserFunction

from exudyn_twt.adapter.graphics import GraphicsOptions, PlaneFrame, _graphics_from_snapshot

__all__ = ["OUTPUTS", "OUTPUTS_3D", "DEFAULT_OUTPUTS", "AddTrackSensors", "AddTrackReplay", "TrackReplay", "TrackShape",
           "track_outputs", "decode_track_shape", "load_sensor_file"]

#: Output name -> (unit, description). ``wheel_loads`` and ``wheel_forces`` have one
#: (three) values per wheel of the element in its wheel order; ``track_shape`` is the
#: replay record (see :func:`decode_track_shape`).
OUTPUTS: dict[str, tuple[str, str]] = {
    "tension_min": ("N", "smallest element tension of the element (a loop: over all its pieces)"),
    "tension_max": ("N", "largest element tension of the element (a loop: over all its pieces)"),
    "ground_force": ("N", "resultant force of the terrain on the track, components X, Z"),
    "max_sinkage": ("m", "largest sinkage at the ground samples (0 without contact)"),
    "max_pressure": ("Pa", "largest normal ground pressure at the ground samples (0 without contact)"),
    "wheel_loads": ("N", "vertical force F_Z of the track on each wheel"),
    "wheel_forces": ("N, N, N m", "F_X, F_Z, torque of the track on each wheel (3 values a wheel)"),
    "track_shape": ("m, Pa", "replay record: node positions and ground samples (NaN-padded)"),
}
#: The outputs of a track side on 3D bodies only (``add_track_segment(..., plane=)``).
OUTPUTS_3D: dict[str, tuple[str, str]] = {
    "plane_frame": ("m, 1", "the side's plane: origin x, y and heading x, y (world), for the replay"),
}
DEFAULT_OUTPUTS = ("tension_min", "tension_max", "ground_force", "max_sinkage", "max_pressure", "wheel_loads",
                   "track_shape")

_HEADER = 3          # track_shape: pieces, node capacity, sample capacity
_FRAME_SIZE = 4      # plane_frame: origin x, y, heading x, y
_SAMPLE_FIELDS = ("x", "z", "sinkage", "pressure")
_REGISTRY_KEY = "exudyn_twt.trackSensors"


# ---------------------------------------------------------------------------
# reading the element
# ---------------------------------------------------------------------------

def _is_3d(item: Any) -> bool:
    """Whether the element's item is a track side on 3D bodies (`exudyn_twt.adapter.three_d`)."""
    return getattr(item, "plane", None) is not None and hasattr(item, "plane_frame")


def _element_handle(handle: Any) -> Any | None:
    """The handle of the Exudyn item behind ``handle`` (a loop piece's loop: the handles'
    ``element_handle``, `exudyn_twt.adapter.exudyn`), or None if ``handle`` is not a track
    element handle. Read from the handle so that this module need not import the adapter's."""
    item = getattr(handle, "element_handle", None)
    return item if getattr(item, "element_handle", None) is item else None


class _Source:
    """The committed solution of a track handle, a loop handle or a loop piece."""

    def __init__(self, handle: Any):
        item = _element_handle(handle)
        if item is None:
            raise TypeError("AddTrackSensors: handle must be what add_track_segment or add_track_loop returned "
                            f"(a TrackSegmentHandle or TrackPieceView), got {type(handle).__name__}")
        self.timed = item
        self.piece_index: int | None = handle.piece_index
        self.segment = handle.segment
        self.handle = handle
        self.name = str(handle.name)
        self.n_wheels = len(handle.wheel_nodes)
        pieces = getattr(self.segment, "pieces", None)
        self.is_loop = self.piece_index is None and pieces is not None
        self.piece_segments = [p for p, _ in pieces] if self.is_loop else [self.segment]

    def committed(self, t: float) -> Any | None:
        """The solution committed at time ``t`` (None if the element's last commit is not at t)."""
        ts = self.timed.last_solution_time
        sol = self.timed.last_solution
        if sol is None or ts is None or abs(ts - t) > 1e-10 * max(1.0, abs(t)):
            return None
        if self.piece_index is not None:
            return sol.pieces[self.piece_index]
        return sol

    def pieces_of(self, sol: Any) -> list:
        return list(sol.pieces) if self.is_loop else [sol]

    def node_count_now(self) -> int:
        """Nodes of the committed mesh(es) (before any solve: the initial mesh)."""
        total = 0
        for seg in self.piece_segments:
            mesh = getattr(seg, "mesh", None)
            n = getattr(mesh, "nodes", None)
            if n is None:
                raise ValueError(f"AddTrackSensors: cannot size 'track_shape' for {self.name!r} (the segment has no "
                                 "mesh); pass node_capacity and sample_capacity")
            total += int(n)
        return total


def _ground_max(pieces: Sequence[Any], name: str) -> float:
    best = 0.0
    for s in pieces:
        a = np.asarray(getattr(s.ground, name), dtype=float)
        if a.size:
            best = max(best, float(np.max(a)))
    return best


def track_outputs(sol: Any, pieces: Sequence[Any], output: str) -> np.ndarray:
    """Value of ``output`` (see :data:`OUTPUTS`, not ``track_shape``) of a committed solution.

    Parameters
    ----------
    sol : the element's solution (segment, piece or loop solution)
    pieces : the solutions the extrema and sums run over (``[sol]``, or a loop's pieces)
    output : output name
    """
    if output == "tension_min":
        return np.array([min(float(np.min(s.tension)) for s in pieces if np.size(s.tension))])
    if output == "tension_max":
        return np.array([max(float(np.max(s.tension)) for s in pieces if np.size(s.tension))])
    if output == "ground_force":
        return np.sum([np.asarray(s.ground_force, dtype=float).reshape(2) for s in pieces], axis=0)
    if output == "max_sinkage":
        return np.array([_ground_max(pieces, "sinkage")])
    if output == "max_pressure":
        return np.array([_ground_max(pieces, "pressure")])
    forces = np.asarray(sol.forces, dtype=float).reshape(-1, 3)
    if output == "wheel_loads":
        return forces[:, 1].copy()
    if output == "wheel_forces":
        return forces.ravel().copy()
    raise ValueError(f"unknown output {output!r}")


def _output_size(output: str, n_wheels: int, node_capacity: int, sample_capacity: int, n_pieces: int) -> int:
    if output == "ground_force":
        return 2
    if output == "wheel_loads":
        return n_wheels
    if output == "wheel_forces":
        return 3 * n_wheels
    if output == "track_shape":
        return _HEADER + 2 * n_pieces + 2 * node_capacity + len(_SAMPLE_FIELDS) * sample_capacity
    if output == "plane_frame":
        return _FRAME_SIZE
    return 1


# ---------------------------------------------------------------------------
# the track_shape record
# ---------------------------------------------------------------------------

@dataclass
class TrackShape:
    """One decoded ``track_shape`` record.

    Attributes: ``time`` [s] (NaN if decoded from a bare value vector); ``nodes``: one
    (m, 2) array of node positions (X, Z) [m] per piece; ``ground``: one dict per piece
    with arrays ``x``, ``z`` [m], ``sinkage`` [m], ``pressure`` [Pa] of its ground samples.
    """

    time: float
    nodes: list[np.ndarray]
    ground: list[dict[str, np.ndarray]] = field(default_factory=list)

    def polyline(self, piece: int = 0) -> np.ndarray:
        """(m, 2) node positions of ``piece`` [m]."""
        return self.nodes[piece]


def _encode_shape(pieces: Sequence[Any], node_capacity: int, sample_capacity: int, name: str) -> np.ndarray:
    P = len(pieces)
    out = np.full(_output_size("track_shape", 0, node_capacity, sample_capacity, P), np.nan)
    out[0:3] = (P, node_capacity, sample_capacity)
    nodes = [np.asarray(s.nodes, dtype=float).reshape(-1, 2) for s in pieces]
    ms = [n.shape[0] for n in nodes]
    ks = [int(np.size(s.ground.x)) for s in pieces]
    if sum(ms) > node_capacity:
        raise ValueError(f"track_shape sensor of {name!r}: {sum(ms)} nodes exceed node_capacity = {node_capacity}; "
                         "add the sensors with a larger node_capacity")
    if sum(ks) > sample_capacity:
        raise ValueError(f"track_shape sensor of {name!r}: {sum(ks)} ground samples exceed sample_capacity = "
                         f"{sample_capacity}; add the sensors with a larger sample_capacity")
    out[_HEADER:_HEADER + P] = ms
    out[_HEADER + P:_HEADER + 2 * P] = ks
    base = _HEADER + 2 * P
    if nodes:
        allnodes = np.concatenate(nodes)
        out[base:base + 2 * allnodes.shape[0]] = allnodes.ravel()
    base += 2 * node_capacity
    for f, fname in enumerate(_SAMPLE_FIELDS):
        col = [np.asarray(getattr(s.ground, fname), dtype=float).ravel() for s in pieces]
        vals = np.concatenate(col) if col else np.zeros(0)
        out[base + f * sample_capacity:base + f * sample_capacity + vals.size] = vals
    return out


def decode_track_shape(values: Any, time: float = math.nan) -> TrackShape:
    """Decode one ``track_shape`` sensor value vector (without the time column).

    Raises
    ------
    ValueError
        If the vector is not a ``track_shape`` record (wrong length or header), or is the
        NaN record of a time without a committed solution.
    """
    v = np.asarray(values, dtype=float).ravel()
    if v.size < _HEADER or not np.all(np.isfinite(v[:_HEADER])):
        raise ValueError(f"not a track_shape record at t = {time!r} (no committed element state was stored there)")
    P, ncap, kcap = (int(round(x)) for x in v[:_HEADER])
    if P < 1 or v.size != _output_size("track_shape", 0, ncap, kcap, P):
        raise ValueError(f"not a track_shape record: {v.size} values for header (pieces {P}, node capacity {ncap}, "
                         f"sample capacity {kcap})")
    ms = [int(round(x)) for x in v[_HEADER:_HEADER + P]]
    ks = [int(round(x)) for x in v[_HEADER + P:_HEADER + 2 * P]]
    base = _HEADER + 2 * P
    allnodes = v[base:base + 2 * sum(ms)].reshape(-1, 2)
    base += 2 * ncap
    cols = {f: v[base + i * kcap:base + i * kcap + sum(ks)] for i, f in enumerate(_SAMPLE_FIELDS)}
    nodes, ground = [], []
    i0 = k0 = 0
    for m, k in zip(ms, ks):
        nodes.append(allnodes[i0:i0 + m].copy())
        ground.append({f: cols[f][k0:k0 + k].copy() for f in _SAMPLE_FIELDS})
        i0 += m
        k0 += k
    return TrackShape(time=float(time), nodes=nodes, ground=ground)


def load_sensor_file(path: str | Path) -> np.ndarray:
    """Rows (time, values...) of an Exudyn sensor file (``#`` header lines, comma separated)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"sensor file {str(path)!r} does not exist")
    data = np.loadtxt(path, comments="#", delimiter=",", ndmin=2)
    return data


# ---------------------------------------------------------------------------
# sensors
# ---------------------------------------------------------------------------

class _SensorFunction:
    """``sensorUserFunction`` of one output: the committed value at the sensor's time, else NaN."""

    def __init__(self, source: _Source, output: str, size: int, node_capacity: int, sample_capacity: int):
        self.source = source
        self.output = output
        self.size = int(size)
        self.node_capacity = node_capacity
        self.sample_capacity = sample_capacity
        self.evaluations = 0        # calls that returned a committed value
        self.nan_calls = 0          # calls without a commit at the sensor's time

    def __call__(self, mbs, t, sensorNumbers, factors, configuration):
        sol = None
        if configuration == exu.ConfigurationType.Current:
            sol = self.source.committed(float(t))
        if sol is None:
            self.nan_calls += 1
            return [math.nan] * self.size
        pieces = self.source.pieces_of(sol)
        if self.output == "track_shape":
            val = _encode_shape(pieces, self.node_capacity, self.sample_capacity, self.source.name)
        elif self.output == "plane_frame":
            f = self.source.timed.frame          # committed with the solution at t (post-step)
            val = np.concatenate([f.origin, f.heading])
        else:
            val = track_outputs(sol, pieces, self.output)
        self.evaluations += 1
        return val.tolist()


def _file_names(fileName: str | Path | dict | None, outputs: Sequence[str]) -> dict[str, str]:
    if fileName is None:
        return {}
    if isinstance(fileName, dict):
        unknown = sorted(set(fileName) - set(outputs))
        if unknown:
            raise ValueError(f"AddTrackSensors: fileName has entries for outputs not requested: {unknown}")
        return {k: str(v) for k, v in fileName.items()}
    text = str(fileName)
    if not text:
        raise ValueError("AddTrackSensors: fileName must not be empty (None: no files)")
    if "{output}" in text:
        return {o: text.format(output=o) for o in outputs}
    p = Path(text)
    suffix = p.suffix or ".txt"
    stem = str(p.with_suffix("")) if p.suffix else text
    return {o: f"{stem}_{o}{suffix}" for o in outputs}


def AddTrackSensors(mbs, handle: Any, outputs: Sequence[str] | None = None, *, storeInternal: bool = True,
                    fileName: str | Path | dict | None = None, name: str | None = None,
                    node_capacity: int | None = None, sample_capacity: int | None = None,
                    overwrite: bool = False) -> dict[str, Any]:
    """Add the outputs of a track element to ``mbs`` as Exudyn ``SensorUserFunction`` sensors.

    Parameters
    ----------
    mbs : exudyn MainSystem holding the element (call ``mbs.Assemble()`` again afterwards
        if it was assembled already)
    handle : what :func:`exudyn_twt.adapter.exudyn.add_track_segment` returned, the loop handle of
        :func:`exudyn_twt.adapter.exudyn.add_track_loop` (extrema and ground force over all its
        pieces, wheel forces on all its nodes), or one of its piece views (that piece alone,
        e.g. ``VehicleModel.segment``: the ground segment and its roadwheels)
    outputs : names from :data:`OUTPUTS` (a track side on 3D bodies: also :data:`OUTPUTS_3D`);
        default :data:`DEFAULT_OUTPUTS` (a 3D side: and ``plane_frame``, which its replay needs)
    storeInternal : keep the values in memory (``mbs.GetSensorStoredData``)
    fileName : None (no files); a path ``"dir/run.txt"`` (one file per output,
        ``dir/run_<output>.txt``); a pattern with ``{output}``; or a dict output -> path.
        Relative names follow ``exudyn.config.outputDirectory`` as every sensor file.
    name : sensor name prefix; default the element's name (``<name>_<output>``)
    node_capacity, sample_capacity : size of the ``track_shape`` record: node positions
        (all pieces) and ground samples it can hold; default twice the current node count
        plus 8, and 9 samples per node capacity plus 60 (3 Gauss points in up to 3 loaded
        parts of an element)
    overwrite : allow the run to replace existing sensor files (default: refuse)

    Returns
    -------
    dict output name -> Exudyn sensor number, in the order of ``outputs``

    Raises
    ------
    ValueError
        Unknown output names (all are named), duplicates, an empty list, a bad capacity
        or file name, existing files without ``overwrite``, sensor names that exist in
        ``mbs`` already; before anything is added.
    """
    default = outputs is None
    outputs = list(DEFAULT_OUTPUTS if outputs is None else ([outputs] if isinstance(outputs, str) else outputs))
    if not outputs:
        raise ValueError("AddTrackSensors: outputs is empty")
    source = _Source(handle)
    is_3d = _is_3d(source.timed)
    known = {**OUTPUTS, **OUTPUTS_3D} if is_3d else OUTPUTS
    bad = [o for o in outputs if not isinstance(o, str) or o not in known]
    if bad:
        more = (f" ({[o for o in bad if o in OUTPUTS_3D]} only for a track side on 3D bodies)"
                if any(o in OUTPUTS_3D for o in bad) else "")
        raise ValueError(f"AddTrackSensors: unknown output name(s) {bad}; known: {list(known)}{more}")
    dup = sorted({o for o in outputs if outputs.count(o) > 1})
    if dup:
        raise ValueError(f"AddTrackSensors: output name(s) given twice: {dup}")
    if default and is_3d:
        outputs.append("plane_frame")
    if source.timed._mbs is not mbs:
        raise ValueError(f"AddTrackSensors: the element {source.name!r} belongs to another MainSystem than mbs")
    files = _file_names(fileName, outputs)
    prefix = source.name if name is None else str(name)
    n_pieces = len(source.piece_segments)
    if "track_shape" in outputs:
        if node_capacity is None:
            node_capacity = 2 * source.node_count_now() + 8
        if sample_capacity is None:
            sample_capacity = 9 * int(node_capacity) + 60
    node_capacity = int(node_capacity or 0)
    sample_capacity = int(sample_capacity or 0)
    if "track_shape" in outputs and (node_capacity < 2 * n_pieces or sample_capacity < 0):
        raise ValueError(f"AddTrackSensors: node_capacity = {node_capacity} (>= {2 * n_pieces}) and "
                         f"sample_capacity = {sample_capacity} (>= 0) needed")
    if not storeInternal and not files:
        raise ValueError("AddTrackSensors: storeInternal=False and no fileName: the sensors would keep nothing")
    existing = [f for f in files.values() if Path(OutputFilePath(f, "AddTrackSensors")).exists()]
    if existing and not overwrite:
        raise ValueError(f"AddTrackSensors: sensor file(s) exist already: {existing}; pass overwrite=True "
                         "to let the run replace them")

    taken = {mbs.GetSensor(i)["name"] for i in range(mbs.systemData.NumberOfSensors())}
    clash = [f"{prefix}_{o}" for o in outputs if f"{prefix}_{o}" in taken]
    if clash:
        raise ValueError(f"AddTrackSensors: sensor name(s) {clash} exist already in mbs; pass another name=")

    registry = mbs.sys.setdefault(_REGISTRY_KEY, {})
    result: dict[str, Any] = {}
    for o in outputs:
        size = _output_size(o, source.n_wheels, node_capacity, sample_capacity, n_pieces)
        fn = _SensorFunction(source, o, size, node_capacity, sample_capacity)
        fname = files.get(o, "")
        s = mbs.AddSensor(SensorUserFunction(name=f"{prefix}_{o}", sensorUserFunction=fn, storeInternal=storeInternal,
                                             writeToFile=bool(fname), fileName=fname))
        result[o] = s
        registry[int(s)] = {"handle": handle, "output": o, "function": fn, "fileName": fname,
                            "storeInternal": bool(storeInternal)}
    return result


# ---------------------------------------------------------------------------
# replay
# ---------------------------------------------------------------------------

class _StoredRows:
    """Rows (time, values...) of a sensor: an array, a sensor file or ``(mbs, sensor number)``
    (its stored data, read when first needed and again when a time passes the last row read,
    so that a replay can be installed before the run)."""

    def __init__(self, source: Any, min_columns: int):
        self._mbs = None
        self._sensor = None
        self._data: np.ndarray | None = None
        self._min_columns = int(min_columns)
        if isinstance(source, tuple) and len(source) == 2:
            self._mbs, self._sensor = source
        elif isinstance(source, (str, Path)):
            self._data = load_sensor_file(source)
        else:
            self._data = np.atleast_2d(np.asarray(source, dtype=float))

    def data(self, t: float | None = None) -> np.ndarray:
        if self._sensor is not None and (self._data is None or (t is not None and t > self._data[-1, 0])):
            d = np.atleast_2d(np.asarray(self._mbs.GetSensorStoredData(self._sensor), dtype=float))
            if d.size == 0 or d.shape[1] < self._min_columns:
                return np.zeros((0, self._min_columns))
            self._data = d
        return self._data if self._data is not None else np.zeros((0, self._min_columns))

    def index_at(self, t: float, what: str) -> int:
        """The last row at or before ``t`` (before the first: the first)."""
        d = self.data(t)
        if d.shape[0] == 0:
            raise ValueError(f"track replay: no stored {what} rows yet")
        tol = 1e-9 * max(1.0, abs(t))
        i = int(np.searchsorted(d[:, 0], t + tol, side="right")) - 1
        return max(i, 0)


class TrackReplay:
    """Track shape and ground pressure of stored ``track_shape`` records, by time.

    Parameters
    ----------
    source : one of
        - an array of rows (time, values...) as ``mbs.GetSensorStoredData`` returns,
        - the path of the sensor file,
        - ``(mbs, sensor number)``: that sensor's stored data, read when first needed and
          again when the visualization time passes the last row read (so the replay can be
          installed before the run).
    graphics : drawing options (default :class:`exudyn_twt.adapter.graphics.GraphicsOptions`)
    frames : a 3D track side's stored ``plane_frame`` rows (the same kinds of source); the
        record at ``t`` is drawn in the plane stored at ``t`` (None: the planar drawing)
    outward : the side's outward direction along e_y (+1 left, -1 right; see
        :class:`~exudyn_twt.adapter.graphics.PlaneFrame`)

    Notes
    -----
    ``shape_at(t)`` is the record stored at ``t``, exact when the solution file and the
    sensor are written at the same times (``solution.file.writePeriod`` =
    ``solution.sensors.writePeriod``); otherwise the last record at or before ``t``
    (before the first record: the first). ``frame_at(t)``: the same for the plane.
    """

    def __init__(self, source: Any, graphics: GraphicsOptions | None = None, *, frames: Any = None,
                 outward: float = 1.0):
        self._rows = _StoredRows(source, 1 + _HEADER)
        if self._rows._data is not None:
            self._check(self._rows._data)
        self._frames = None if frames is None else _StoredRows(frames, 1 + _FRAME_SIZE)
        if self._frames is not None and self._frames._data is not None \
                and self._frames._data.shape[1] != 1 + _FRAME_SIZE:
            raise ValueError(f"track replay: plane_frame rows need {1 + _FRAME_SIZE} columns (time, origin x, y, "
                             f"heading x, y), got shape {self._frames._data.shape}")
        self.outward = 1.0 if outward >= 0 else -1.0
        self.graphics = graphics if graphics is not None else GraphicsOptions()
        self._last_index: int | None = None

    @staticmethod
    def _check(data: np.ndarray) -> None:
        if data.ndim != 2 or data.shape[0] == 0 or data.shape[1] < 1 + _HEADER:
            raise ValueError(f"track replay: no track_shape rows in the data (shape {data.shape})")
        decode_track_shape(data[0, 1:], data[0, 0])      # raises if not a track_shape record

    def data(self, t: float | None = None) -> np.ndarray:
        """The rows (time, values...) the replay draws from."""
        return self._rows.data(t)

    @property
    def times(self) -> np.ndarray:
        """Stored record times [s]."""
        return self.data()[:, 0].copy()

    def index_at(self, t: float) -> int:
        return self._rows.index_at(t, "track_shape")

    def shape_at(self, t: float) -> TrackShape:
        """The stored record at time ``t`` [s] (see the class notes)."""
        d = self.data(t)
        i = self.index_at(t)
        return decode_track_shape(d[i, 1:], d[i, 0])

    def frame_at(self, t: float) -> PlaneFrame | None:
        """The plane stored at time ``t`` [s] (a 3D side; None: planar replay)."""
        if self._frames is None:
            return None
        d = self._frames.data(t)
        row = d[self._frames.index_at(t, "plane_frame")]
        if not np.all(np.isfinite(row[1:])):
            raise ValueError(f"track replay: no plane stored at t = {row[0]!r}")
        return PlaneFrame((float(row[1]), float(row[2])), (float(row[3]), float(row[4])), self.outward)

    def graphics_at(self, t: float) -> list[dict]:
        """Exudyn graphics data of the stored state at ``t``: per piece its node polyline
        and pins (not for a one-element span); the ground line and pressure profile where
        a piece has ground samples (a 3D side: in the plane stored at ``t``)."""
        shape = self.shape_at(t)
        frame = self.frame_at(t)
        out: list[dict] = []
        # a one-element piece (a free span) has no pins: its end nodes are tangent points
        no_pins = dataclasses.replace(self.graphics, show_pins=False)
        for nodes, g in zip(shape.nodes, shape.ground):
            opt = self.graphics if nodes.shape[0] > 2 else no_pins
            out += _graphics_from_snapshot(nodes, g["x"], g["sinkage"], g["pressure"], opt, g["z"], frame)
        return out

    def graphics_data(self, mbs, itemNumber) -> list[dict]:
        """``graphicsDataUserFunction(mbs, itemNumber)``: the stored state at the
        visualization time (``SolutionViewer`` sets it from the solution row)."""
        try:
            t = float(mbs.systemData.GetTime(exu.ConfigurationType.Visualization))
            return self.graphics_at(t)
        except Exception:          # never break the renderer
            return []


def _stored_source(mbs, registry: dict, source: Any, output: str) -> Any:
    """A sensor number of AddTrackSensors' ``output`` -> its stored data or its file; else as given."""
    if isinstance(source, (int, exu.SensorIndex)) and not isinstance(source, bool):
        entry = registry.get(int(source))
        if entry is None or entry["output"] != output:
            raise ValueError(f"AddTrackReplay: sensor {int(source)} is not a {output} sensor of AddTrackSensors")
        if entry["storeInternal"]:
            return (mbs, source)
        return OutputFilePath(entry["fileName"], "AddTrackReplay")
    return source


def AddTrackReplay(mbs, handle: Any, source: Any = None, *, graphics: GraphicsOptions | None = None,
                   frames: Any = None) -> TrackReplay:
    """Draw ``handle``'s Exudyn item from stored ``track_shape`` records (replay).

    Replaces the ``graphicsDataUserFunction`` of the element's ``ObjectGenericODE2`` (and
    shows it), so that ``mbs.SolutionViewer()`` draws, at each solution row, the track
    shape and the ground pressure that the element had at that time. Use it after a run
    (same session) or in a new session that rebuilt the same model.

    Parameters
    ----------
    mbs : the MainSystem with the element
    handle : the element handle (or a loop's piece view: the loop's item draws the record)
    source : the ``track_shape`` sensor number of this ``mbs`` (its stored data, or its
        file if it has no stored data), a sensor file path, or an array of rows (time,
        values...); default: the ``track_shape`` sensor added for ``handle``
    graphics : drawing options (default: the handle's)
    frames : a track side on 3D bodies only: its ``plane_frame`` rows (sensor number, file or
        rows, as ``source``); default the ``plane_frame`` sensor added for the element. Each
        record is drawn in the plane stored with it (the hull's state at that time), not in
        the element's current plane.

    Returns
    -------
    TrackReplay (its ``graphics_data`` is the installed function)
    """
    item = _element_handle(handle)
    if item is None:
        raise TypeError(f"AddTrackReplay: handle must be a track element handle, got {type(handle).__name__}")
    registry = mbs.sys.get(_REGISTRY_KEY, {})
    if source is None:
        found = [s for s, e in registry.items() if e["output"] == "track_shape"
                 and (e["handle"] is handle or e["handle"] is item)]
        if not found:
            raise ValueError(f"AddTrackReplay: no track_shape sensor was added for {handle.name!r}; "
                             "pass source (sensor number, file or data)")
        source = found[-1]
    source = _stored_source(mbs, registry, source, "track_shape")
    outward = 1.0
    if _is_3d(item):
        if frames is None:
            found = [s for s, e in registry.items() if e["output"] == "plane_frame"
                     and _element_handle(e["handle"]) is item]
            if not found:
                raise ValueError(f"AddTrackReplay: {handle.name!r} is a track side on 3D bodies: its replay needs the "
                                 "plane stored with each record; add the 'plane_frame' sensor (AddTrackSensors) or "
                                 "pass frames (its sensor number, file or rows)")
            frames = found[-1]
        frames = _stored_source(mbs, registry, frames, "plane_frame")
        outward = item.outward
    elif frames is not None:
        raise ValueError(f"AddTrackReplay: frames is for a track side on 3D bodies; {handle.name!r} is planar")
    replay = TrackReplay(source, graphics if graphics is not None else item.graphics, frames=frames, outward=outward)
    mbs.SetObjectParameter(item.object_number, "VgraphicsDataUserFunction", replay.graphics_data)
    mbs.SetObjectParameter(item.object_number, "Vshow", True)
    item.replay = replay
    return replay
