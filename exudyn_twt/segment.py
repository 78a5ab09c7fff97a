"""The track-wheel-terrain super-element (Ma & Perkins 2005), physics core.

A `TrackSegment` is the part of a track between its first and last roadwheel. Given
the wheel states it solves the quasi-static equilibrium of a nonlinear finite-element
string (extensible, tension-only, large deflection) pressed by the wheels (radial
penalty) onto deformable soil, and returns the forces and torques on the wheels with
their exact derivatives (implicit function theorem on the converged internal solve).

Conventions (see docs/theory.md): X forward, Z up, phi counter-clockwise; wheels are
listed from A (first, smallest X) to B (last); forces are those exerted BY the track
ON the wheels, in the global frame, with the torque about the wheel centre.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Sequence

import numpy as np
from scipy.linalg import lapack

from . import _fast, _kernels
from .geometry import _ROT90, lower_tangent, wrap_angle
from .mesh import NodeCoordinates, PinMesh, ShearField, UniformMesh
from .track import STRING_COMPRESSION_RATIO, Track, Wheel, require_number

_GAUSS_WHEEL = np.polynomial.legendre.leggauss(4)
_GAUSS_GROUND = np.polynomial.legendre.leggauss(3)
_KL = 3  # band half-width of the interleaved (X, Z) node ordering (string)
_KL_BEND = 5   # with kink springs a node couples to its second neighbours

FAST_PATH = True
"""Default of `TrackSegment`'s ``fast`` option: solve in one compiled call (`_fast`) where
possible, else (and as reference) the Python orchestration below."""


class TrackSolveError(RuntimeError):
    """The internal Newton solve of a track segment did not converge."""

    def __init__(self, message: str, residual: float = math.nan, iterations: int = 0, worst_node: int = -1):
        super().__init__(message)
        self.residual = residual
        self.iterations = iterations
        self.worst_node = worst_node


@dataclass
class GroundSamples:
    """Quadrature points of the track-terrain contact (all arrays of equal length).

    Attributes: x, z [m] position; sinkage [m]; pressure [Pa]; shear [Pa] (shear
    stress on the track along the terrain tangent, + forward); shear_displacement
    [m]; weight [m] (unstretched track length each point stands for); element index.
    """

    x: np.ndarray
    z: np.ndarray
    sinkage: np.ndarray
    pressure: np.ndarray
    shear: np.ndarray
    shear_displacement: np.ndarray
    weight: np.ndarray
    element: np.ndarray

    def __getitem__(self, key: str) -> np.ndarray:
        return getattr(self, key)

    @classmethod
    def empty(cls) -> "GroundSamples":
        e = np.zeros(0)
        return cls(e, e, e, e, e, e, e, np.zeros(0, dtype=np.int64))


@dataclass
class SegmentSolution:
    """Result of `TrackSegment.solve`.

    Attributes
    ----------
    forces : (N, 3) F_X [N], F_Z [N], torque [N m] exerted by the track on each wheel.
    jacobian : (3N, 3N) d forces.ravel() / d q.ravel().
    damping : (3N, 3N) d forces.ravel() / d qdot.ravel().
    nodes : (m, 2) node positions [m], A first, B last.
    s : (m,) material coordinates of the nodes [m]; ``length`` is L [m].
    tension : (m - 1,) element tensions T [N] (not T-hat).
    ground_force : (2,) resultant force of the terrain on the segment [N].
    ground : GroundSamples of the terrain contact.
    converged, iterations, residual : internal Newton status; residual is the
        max-norm of the nodal force imbalance relative to the segment's force scale.
    """

    forces: np.ndarray
    jacobian: np.ndarray
    damping: np.ndarray
    nodes: np.ndarray
    s: np.ndarray
    length: float
    tension: np.ndarray
    ground_force: np.ndarray
    ground: GroundSamples
    converged: bool
    iterations: int
    residual: float
    wheel_contact_forces: np.ndarray = field(repr=False, default=None)  # (N, 2) radial contact on wheels
    _state: Any = field(repr=False, default=None)

    @property
    def weight_force(self) -> np.ndarray:
        """Gravity force on the segment (0, -m g L) [N]."""
        return self._state.weight_force


class _OutputView:
    """Non-data descriptor of `_FastSolution`: the field is made from the solution's output
    buffer on first access and then stored on the instance (later reads are plain)."""

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, sol, owner=None):
        if sol is None:
            return self
        value = sol._field(self.name)
        sol.__dict__[self.name] = value
        return value


class _FastSolution(SegmentSolution):
    """`SegmentSolution` of the compiled path (`TrackSegment._solve_fast`).

    It owns the output array the kernel wrote (`_fast.out_layout`, a fresh one per solve);
    its arrays are views of it, made when first read: inside an implicit integrator most
    solutions are read for forces and Jacobian only. Same fields and values as the
    dataclass; ``jacobian`` and ``damping`` are None for a forces-only solve.
    """

    forces = _OutputView()
    jacobian = _OutputView()
    damping = _OutputView()
    nodes = _OutputView()
    s = _OutputView()
    length = _OutputView()
    tension = _OutputView()
    ground_force = _OutputView()
    ground = _OutputView()
    wheel_contact_forces = _OutputView()

    @classmethod
    def of_output(cls, out: np.ndarray, views: dict, npt: int, jacobian: bool, iterations: int,
                  residual: float, state: Any) -> "_FastSolution":
        """A solution on the output array ``out`` (the dataclass constructor is kept for
        `dataclasses.replace`, which passes every field)."""
        self = cls.__new__(cls)
        d = self.__dict__
        d["_out"] = out
        d["_views"] = views          # field -> (start, stop, shape) in ``out``
        d["_npt"] = npt
        d["converged"] = True
        d["iterations"] = iterations
        d["residual"] = residual
        d["_state"] = state
        if not jacobian:
            d["jacobian"] = d["damping"] = None
        return self

    def _field(self, name: str):
        views = self._views
        if name == "length":
            return float(self._out[views["length"]])
        if name == "ground":
            npt = self._npt
            if not npt:
                return GroundSamples.empty()
            a, _, (_, cap) = views["samples"]
            smp = self._out[a:a + 8 * cap].reshape(8, cap)[:, :npt]
            return GroundSamples(x=smp[0], z=smp[1], sinkage=smp[2], pressure=smp[3], shear=smp[4],
                                 shear_displacement=smp[5], weight=smp[6], element=smp[7].astype(np.int64))
        a, b, shape = views[name]
        return self._out[a:b].reshape(shape)


class _SpanState:
    """`_TrialState` of a compiled free-span solution (`TrackSpan.solve`)."""

    __slots__ = ("serial", "_out")
    fast = True
    ctx = None
    du_dq = du_dqdot = None

    def __init__(self, serial: int, out: np.ndarray) -> None:
        self.serial = serial
        self._out = out

    @property
    def weight_force(self) -> np.ndarray:
        return self._out[85:87]


# fields of `_fast.span_kernel`'s output array
_SPAN_VIEWS = {"forces": (0, 6, (2, 3)), "jacobian": (6, 42, (6, 6)), "damping": (42, 78, (6, 6)),
               "nodes": (78, 82, (2, 2)), "s": (82, 84, (2,)), "length": 83, "tension": (84, 85, (1,)),
               "ground_force": (87, 89, (2,)), "wheel_contact_forces": (89, 93, (2, 2))}


class _FastState:
    """`_TrialState` of a fast-path solution; the step context (`_StepContext`, read by
    `commit`) and the weight force are made on first use."""

    __slots__ = ("serial", "du_dq", "du_dqdot", "_q", "_qdot", "_dt", "_cx", "_wpl", "_ctx")
    fast = True

    def __init__(self, serial: int, du_dq, du_dqdot, q: np.ndarray, qdot: np.ndarray, dt: float,
                 cx: np.ndarray, weight_per_length: float) -> None:
        self.serial = serial
        self.du_dq = du_dq
        self.du_dqdot = du_dqdot
        self._q, self._qdot, self._dt, self._cx, self._wpl = q, qdot, dt, cx, weight_per_length
        self._ctx = None

    @property
    def ctx(self) -> "_StepContext":
        if self._ctx is None:
            cx = self._cx
            self._ctx = _StepContext(self._q, self._qdot, self._dt, cx[0:2], cx[2:4], float(cx[8]), float(cx[9]),
                                     cx[4:6], cx[6:8])
        return self._ctx

    @property
    def weight_force(self) -> np.ndarray:
        return np.array([0.0, -self._wpl * float(self._cx[8])])


@dataclass
class _Context:
    """Everything a solve needs that depends on (q, qdot, dt) but not on the node positions."""

    q: np.ndarray
    qdot: np.ndarray
    dt: float
    A: np.ndarray
    B: np.ndarray
    n: np.ndarray
    dn_dq: np.ndarray       # (2, nq)
    dA_dq: np.ndarray       # (2, nq)
    dB_dq: np.ndarray       # (2, nq)
    L: float
    dL_dq: np.ndarray       # (nq,)
    sigma_A: float
    dsigma_dq: np.ndarray   # (nq,)
    coords: NodeCoordinates
    d: np.ndarray           # (n_el,) unstretched element lengths
    dd_dq: np.ndarray       # (n_el, nq)
    vA: np.ndarray
    vB: np.ndarray
    dvA_dq: np.ndarray      # (2, nq)
    dvB_dq: np.ndarray
    dvA_dqdot: np.ndarray
    dvB_dqdot: np.ndarray
    centres: np.ndarray     # (N, 2)
    dbeta_dq: np.ndarray    # (nq,) of the tangent angle (= angle of the rim tangent t)
    t: np.ndarray           # (2,) unit rim tangent at A and B, from A towards B
    kb: np.ndarray | None = None      # (m,) kink spring stiffness per node [N m/rad]
    dkb_dq: np.ndarray | None = None  # (m, nq)
    inertia: Any = None               # _Inertia of this step, None when static


@dataclass
class _Inertia:
    """Backward-Euler inertia of the free nodes over one step (theory.md Sec. 15).

    Node i, a material point with label sigma_i, has lumped mass m_i = mu l_bar_i and
    receives -m_i (y_i - y_hat_i) / dt^2, y_hat_i = y_c(sigma_i) + dt v_c(sigma_i) from
    the committed positions and velocities interpolated at its label.
    """

    stiffness: np.ndarray     # (m,) m_i / dt^2 [N/m]
    dstiffness_dq: np.ndarray  # (m, nq)
    yhat: np.ndarray          # (m, 2) [m]
    dyhat_dq: np.ndarray      # (m, 2, nq)


@dataclass
class _Committed:
    q: np.ndarray
    nodes: np.ndarray
    s: np.ndarray
    L: float
    A: np.ndarray
    B: np.ndarray
    sigma_A: float
    mesh: Any
    shear: ShearField
    serial: int
    qdot: np.ndarray | None = None
    du_dq: np.ndarray | None = None      # (2 m_free, 3N) sensitivity of the free nodes
    du_dqdot: np.ndarray | None = None
    labels: np.ndarray | None = None     # material labels of the committed nodes [m]
    velocities: np.ndarray | None = None  # (m, 2) committed node velocities [m/s] (inertia)
    same_topology: bool = True           # the next step's mesh has the committed nodes


class _StepContext(NamedTuple):
    """What `commit` needs of a solve's context (the fast path's stand-in for `_Context`; a
    named tuple: built once per commit, cheaper than a dataclass)."""

    q: np.ndarray
    qdot: np.ndarray
    dt: float
    A: np.ndarray
    B: np.ndarray
    L: float
    sigma_A: float
    vA: np.ndarray
    vB: np.ndarray


@dataclass
class _TrialState:
    ctx: Any               # _Context (reference path) or _StepContext (fast path)
    serial: int
    weight_force: np.ndarray
    du_dq: np.ndarray | None = None
    du_dqdot: np.ndarray | None = None
    fast: bool = False


class _Base(NamedTuple):
    """A converged state the predictor starts from: the committed one or the last trial (a
    named tuple: one is made per solve)."""

    q: np.ndarray
    qdot: np.ndarray
    nodes: np.ndarray
    du_dq: np.ndarray          # (2 m_free, 3N)
    du_dqdot: np.ndarray
    labels: np.ndarray | None  # material labels of the nodes [m] (re-mesh interpolation)
    same_topology: bool


class _GroundLoads(NamedTuple):
    """Soil loads of one evaluation (`TrackSegment._ground`)."""

    force: np.ndarray                  # (2,) resultant force of the terrain on the segment [N]
    samples: "GroundSamples | None"    # quadrature points, None without contact
    points: dict | None                # per-point data of the sensitivities (`_ground_points`)


@dataclass
class FastPathStats:
    """Counters of `TrackSegment.solve`: fast-path solves and fallbacks to the reference path
    (by reason, see `_fast`)."""

    fast: int = 0
    reference: int = 0
    fallbacks: dict = field(default_factory=dict)
    stability_checks: int = 0      # converged compressed states checked for stability
    saddles_left: int = 0          # ... found unstable and walked to a stable equilibrium
    saddles_kept: int = 0          # ... unstable, and the continuation found no stable one


_EMPTY_1D = np.zeros(0)
_EMPTY_NODES = np.zeros((0, 2))
_EMPTY_Q = np.zeros((0, 3))
_EMPTY_2D = np.zeros((0, 0))


_EMPTY_GROUND = GroundSamples.empty()


_POOL_SIZE = 4


def _free_buffer(pool: list, size: int) -> np.ndarray:
    """An output array of the compiled solve: one of ``pool`` that nothing references any more
    (no solution, view or predictor base: its reference count is the pool's alone), else a
    new one (kept in the pool while it has room). Reusing them spares the allocator and the
    page faults of a fresh large array per solve (band 600: about 0.9 MB)."""
    for buf in pool:
        if sys.getrefcount(buf) == 3:        # the pool, ``buf`` and getrefcount's argument
            return buf
    buf = np.empty(size)
    if len(pool) < _POOL_SIZE:
        pool.append(buf)
    return buf


def _node_lengths(d: np.ndarray) -> np.ndarray:
    """Length each node stands for: the mean of its two elements' ``d`` (rows), half the
    end element at A and B (also for the rows of d's derivatives)."""
    out = np.empty((d.shape[0] + 1,) + d.shape[1:])
    out[0], out[-1] = 0.5 * d[0], 0.5 * d[-1]
    out[1:-1] = 0.5 * (d[:-1] + d[1:])
    return out


def _element_sums(index: np.ndarray, values: np.ndarray, n_el: int) -> np.ndarray:
    """Sum rows of ``values`` that share an element ``index`` (sorted ascending)."""
    out = np.zeros((n_el, values.shape[1]))
    if index.size:
        starts = np.flatnonzero(np.concatenate(([True], index[1:] != index[:-1])))
        out[index[starts]] = np.add.reduceat(values, starts, axis=0)
    return out


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _check_states(q: Any, n_wheels: int, name: str) -> np.ndarray:
    """Wheel states ``q`` as a finite (n_wheels, 3) float array (X [m], Z [m], phi [rad])."""
    a = np.asarray(q, dtype=float)
    if a.shape != (n_wheels, 3):
        raise ValueError(f"{name} must have shape ({n_wheels}, 3) (X, Z, phi per wheel), got {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ValueError(f"{name}[{bad[0]}, {bad[1]}] is not finite: {a[bad[0], bad[1]]!r}")
    return a


def _check_no_overlap(q_ref: np.ndarray, radii: np.ndarray) -> None:
    """ValueError if consecutive wheels overlap at ``q_ref`` (centre spacing < r_i + r_{i+1})."""
    gap = np.hypot(np.diff(q_ref[:, 0]), np.diff(q_ref[:, 1])) - (radii[:-1] + radii[1:])
    if np.any(gap < 0.0):
        i = int(np.argmax(gap < 0.0))
        raise ValueError(f"wheels {i} and {i + 1} overlap in q_ref: centre spacing "
                         f"{gap[i] + radii[i] + radii[i + 1]:.6g} m < r_{i} + r_{i + 1} = "
                         f"{radii[i] + radii[i + 1]:.6g} m")


def _check_gravity_pretension(owner: str, gravity: Any, pretension: Any) -> tuple[float, float]:
    """``gravity`` [m/s^2] and ``pretension`` [N] as finite floats, pretension >= 0."""
    gravity = require_number(owner, "gravity", gravity)
    pretension = require_number(owner, "pretension", pretension)
    for nm, val in (("gravity", gravity), ("pretension", pretension)):
        if not math.isfinite(val):
            raise ValueError(f"{nm} must be finite, got {val!r}")
    return gravity, pretension


def _reference_length(owner: str, q_ref: np.ndarray, r_first: float, r_last: float, EA: float,
                      length: Any, pretension: float):
    """The lower tangent from the first to the last wheel at ``q_ref`` and the unstretched
    length L_ref [m] there: ``length``, or chord / (1 + pretension / EA) if it is None
    (theory.md Sec. 3, the paper's Eq. 21-22 measure L from this reference)."""
    tan = lower_tangent(q_ref[0, :2], r_first, q_ref[-1, :2], r_last)
    if length is None:
        L_ref = tan.chord / (1.0 + pretension / EA)
    else:
        L_ref = require_number(owner, "length", length)
        if not math.isfinite(L_ref) or L_ref <= 0.0:
            raise ValueError(f"length must be a positive number of metres, got {length!r}")
    return tan, L_ref


class TrackSegment:
    """Track segment between the first and the last of N >= 2 roadwheels.

    Parameters
    ----------
    wheels : sequence of Wheel
        Wheels touched by the segment, ordered from A to B (X increasing).
    track : Track
        Track properties; ``track.pitch`` None means a band track.
    q_ref : array_like, shape (N, 3)
        Reference wheel states (X [m], Z [m], phi [rad]) at which ``length`` applies.
    soil : SoilLaw, str or None
        Soil law (object with ``pressure`` and ``shear_stress``) or a registered soil
        name; None means no ground contact.
    terrain : Terrain or None
        Piecewise-linear terrain profile; None means no ground contact.
    elements : int
        Number of elements of a band track (pitch tracks mesh by pitch).
    adaptive : bool
        Pitch tracks: pins move with the wheel rotation (paper Eq. 21-22); if False
        the nodes stay at fixed fractions of L (the paper's non-adaptive variant).
    length : float or None
        Unstretched A-B length L at ``q_ref`` [m]. Default: derived from ``pretension``.
    pretension : float
        If ``length`` is None, L = chord / (1 + pretension / EA) at ``q_ref`` [N].
    gravity : float
        Gravitational acceleration acting along -Z [m/s^2].
    min_pitch_fraction : float
        Adaptive mesh: partial elements shorter than this fraction of the pitch are
        merged with their neighbour at re-mesh.
    shear_grid : float or None
        Spacing of the material grid that stores the shear displacement [m]; default
        pitch / 4 for a pitch track, about 5 cm (a divisor of the element length) for a band.
    tolerance : float
        Internal Newton tolerance on the relative residual.
    max_iterations : int
        Internal Newton iteration limit.
    on_failure : {"raise", "return"}
        On non-convergence raise `TrackSolveError` (default) or return a solution with
        ``converged = False`` (forces then are those of the last iterate).
    fast : bool or None
        Solve in one compiled call (`exudyn_twt._fast`) where possible: `BekkerSoil` or no
        ground; anything else, and any solve the compiled Newton does not finish, falls
        back to the Python reference path. False forces the reference path. Default
        (None): the module switch `FAST_PATH`.
    warm_start : bool
        Start the predictor from whichever of the committed state and the last trial
        solution since the commit is closer in q (within a time step an implicit
        integrator calls the element repeatedly at nearly the same state). False: always
        from the committed state.
    soil_memory : SoilMemory, bool or None
        Repeated loading (docs/theory.md, "Soil memory"): a terrain-fixed record of the
        largest sinkage and the shear displacement at each point, read frozen during a
        solve and written at `commit`. Pass a `exudyn_twt.soil_memory.SoilMemory` to share
        it with other segments (the next track, a second pass); True makes a new one
        (1 cm grid). Default None/False: virgin soil everywhere (the results are bitwise
        those without the option). Needs ground contact and the unloading parameters
        (``unload_k0``, ``unload_Au``) from the soil or the memory. With memory the end
        wheels also get the work done on the soil outside the segment (`_entry_exit`),
        and the segment solves on the Python reference path (the compiled path has no
        memory).
    """

    def __init__(self, wheels: Sequence[Wheel], track: Track, q_ref: Any, soil: Any = None,
                 terrain: Any = None, elements: int = 20, adaptive: bool = True,
                 length: float | None = None, pretension: float = 0.0, gravity: float = 9.81,
                 *, min_pitch_fraction: float = 0.1, shear_grid: float | None = None,
                 tolerance: float = 1e-10, max_iterations: int = 60, continuation_steps: int = 2000,
                 inertia: bool = False, on_failure: str = "raise", fast: bool | None = None,
                 warm_start: bool = True, soil_memory: Any = None,
                 name: str = "track segment", _ordered_along_x: bool = True):
        wheels = list(wheels)
        if len(wheels) < 2:
            raise ValueError(f"a track segment needs at least 2 wheels, got {len(wheels)}")
        for i, w in enumerate(wheels):
            if not isinstance(w, Wheel):
                raise ValueError(f"wheels[{i}] must be a Wheel, got {type(w).__name__}")
        if not isinstance(track, Track):
            raise ValueError(f"track must be a Track, got {type(track).__name__}")
        self.wheels = wheels
        self.track = track
        self.name = str(name)
        self.n_wheels = len(wheels)
        self.radii = np.array([w.radius for w in wheels])
        self.k_wheel = np.array([w.contact_stiffness for w in wheels])
        self._r2 = self.radii ** 2
        q_ref = self._check_q(q_ref, "q_ref")
        dx = np.diff(q_ref[:, 0])
        if _ordered_along_x and np.any(dx <= 0.0):
            i = int(np.argmax(dx <= 0.0))
            raise ValueError(f"wheels must be ordered along X from A to B: q_ref X[{i}] = {q_ref[i, 0]!r} "
                             f">= X[{i + 1}] = {q_ref[i + 1, 0]!r}")
        _check_no_overlap(q_ref, self.radii)
        self.q_ref = q_ref
        if isinstance(soil, str):
            from . import soils as _soils
            soil = _soils.get(soil)
        if soil is not None and not (hasattr(soil, "pressure") and hasattr(soil, "shear_stress")):
            raise ValueError(f"soil must provide pressure() and shear_stress(), got {type(soil).__name__}")
        if terrain is not None and not all(hasattr(terrain, a) for a in
                                           ("x", "height", "piece_index", "piece_slope", "piece_intercept")):
            raise ValueError(f"terrain must be a piecewise-linear Terrain, got {type(terrain).__name__}")
        self.soil = soil
        self.terrain = terrain
        self.has_ground = soil is not None and terrain is not None
        if self.has_ground:
            self._tx = np.concatenate(([-np.inf], np.asarray(terrain.x, float), [np.inf]))
            self._tslope = np.asarray(terrain.piece_slope, float)
            self._tinter = np.asarray(terrain.piece_intercept, float)
            onset = getattr(soil, "onset_sinkage", None)
            self._onset = float(onset) if onset else None
            self._levels = np.array([0.0] if self._onset is None else [0.0, self._onset])
        gravity, pretension = _check_gravity_pretension("TrackSegment", gravity, pretension)
        tolerance = require_number("TrackSegment", "tolerance", tolerance)
        if not (math.isfinite(tolerance) and tolerance > 0.0):
            raise ValueError(f"TrackSegment: tolerance must be a positive relative residual, got {tolerance!r}")
        counts = [("max_iterations", max_iterations, 1), ("continuation_steps", continuation_steps, 0)]
        if track.pitch is None:                   # a pitch track meshes by pitch: elements unused
            counts.append(("elements", elements, 1))
        for nm, val, lo in counts:
            if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or val < lo:
                raise ValueError(f"TrackSegment: {nm} must be an integer >= {lo}, got {val!r}")
        if pretension < 0.0:
            raise ValueError(f"pretension must be >= 0 N, got {pretension!r}")
        if not (0.0 < min_pitch_fraction < 0.5):
            raise ValueError(f"min_pitch_fraction must be in (0, 0.5), got {min_pitch_fraction!r}")
        if on_failure not in ("raise", "return"):
            raise ValueError(f"on_failure must be 'raise' or 'return', got {on_failure!r}")
        self.gravity = float(gravity)
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self.continuation_steps = int(continuation_steps)
        self.inertia = bool(inertia)
        self.on_failure = on_failure
        self.fast = FAST_PATH if fast is None else bool(fast)
        self.warm_start = bool(warm_start)

        tan, L_ref = _reference_length("TrackSegment", q_ref, self.radii[0], self.radii[-1], track.EA, length,
                                       pretension)
        self.beta_ref = tan.beta
        self.length_ref = L_ref
        self.sigma_A_ref = 0.0

        if track.pitch is not None:
            if adaptive:
                mesh = PinMesh.for_segment(track.pitch, L_ref, self.sigma_A_ref, min_pitch_fraction)
            else:
                mesh = UniformMesh(max(1, round(L_ref / track.pitch)))
            grid = track.pitch / 4.0 if shear_grid is None else float(shear_grid)
        else:
            mesh = UniformMesh(elements)
            el = L_ref / mesh.elements
            grid = el / math.ceil(el / 0.05) if shear_grid is None else float(shear_grid)
        if not grid > 0.0:
            raise ValueError(f"shear_grid must be positive, got {shear_grid!r}")
        self.adaptive = bool(adaptive) and track.pitch is not None
        self._bend = track.has_bending
        self._kl = _KL_BEND if self._bend else _KL
        self._serial = 0
        self._committed = _Committed(q=q_ref.copy(), nodes=None, s=None, L=L_ref, A=tan.A, B=tan.B,
                                     sigma_A=self.sigma_A_ref, mesh=mesh, shear=ShearField(grid), serial=0)
        self._band_cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._trial: _Base | None = None
        self._trial_serial = -1
        self.stats = FastPathStats()
        self._setup_fast()
        self._memory = self._setup_memory(soil_memory)
        if self._memory is not None:
            self._fast_ok = False        # the compiled path has no soil memory: reference path

    def _setup_memory(self, soil_memory: Any):
        """Validate the ``soil_memory`` option; prime the committed shear field from the record."""
        if soil_memory is None or soil_memory is False:
            return None
        from .soil_memory import SoilMemory
        if soil_memory is True:
            soil_memory = SoilMemory()
        if not isinstance(soil_memory, SoilMemory):
            raise ValueError(f"soil_memory must be a SoilMemory, True, False or None, got "
                             f"{type(soil_memory).__name__}")
        if not self.has_ground:
            raise ValueError("soil_memory needs ground contact (a soil and a terrain)")
        self._unload = soil_memory.stiffness(self.soil)
        cm = self._committed
        # material of the first step starts with the soil's recorded shear under it (track
        # laid along the chord at q_ref; the first commit places it exactly)
        k = cm.shear.labels_covering(cm.sigma_A, cm.sigma_A + cm.L)
        s = k * cm.shear.spacing - cm.sigma_A
        X = cm.A[0] + (s / cm.L) * (cm.B[0] - cm.A[0])
        cm.shear = ShearField(cm.shear.spacing, int(k[0]), soil_memory.shear_at(X))
        self._lead = (float(cm.B[0]), 1.0)    # leading tangent point X [m], direction of travel
        return soil_memory

    @property
    def soil_memory(self):
        """The `SoilMemory` this segment reads and writes, or None."""
        return self._memory

    def _setup_fast(self) -> None:
        """Constants of the compiled path (`_fast.solve_kernel`), packed once."""
        from .soils import BekkerSoil
        self._fast_ok = self.fast and (not self.has_ground or type(self.soil) is BekkerSoil)
        if not self._fast_ok:
            return
        tr = self.track
        cst = np.zeros(_fast.N_CST)
        cst[_fast.C_EA] = tr.EA
        cst[_fast.C_EPS] = tr.compression_ratio
        cst[_fast.C_WIDTH_TR] = tr.compression_transition
        cst[_fast.C_WEIGHT] = tr.mass_per_length * self.gravity
        cst[_fast.C_B] = tr.width
        cst[_fast.C_BETA_REF] = self.beta_ref
        cst[_fast.C_LREF] = self.length_ref
        cst[_fast.C_SIGA_REF] = self.sigma_A_ref
        cst[_fast.C_TOL] = self.tolerance
        cst[_fast.C_MU] = tr.mass_per_length
        cst[_fast.C_GRAV] = self.gravity
        cst[_fast.C_EI] = tr.bending_stiffness
        cst[_fast.C_PIN] = tr.pin_stiffness
        cst[_fast.C_SPACING] = self._committed.shear.spacing
        icst = np.zeros(_fast.N_ICST, dtype=np.int64)
        icst[_fast.I_MAXIT] = self.max_iterations
        icst[_fast.I_BEND] = int(self._bend)
        icst[_fast.I_PITCH] = int(tr.is_pitch)
        icst[_fast.I_GROUND] = int(self.has_ground)
        icst[_fast.I_KL] = self._kl
        if self.has_ground:
            soil = self.soil
            cst[_fast.C_SK] = soil.kc / tr.width + soil.kphi
            cst[_fast.C_SN] = soil.n
            cst[_fast.C_SD0] = soil.onset_sinkage
            cst[_fast.C_COH] = soil.cohesion
            cst[_fast.C_TANPHI] = math.tan(soil.friction_angle)
            cst[_fast.C_SK_SHEAR] = soil.shear_modulus
            terr = (self._tx, self._tslope, self._tinter, self._levels)
            self._commit_terrain = (np.asarray(self.terrain.x, float), self._tslope,
                                    np.asarray(self.terrain._x0, float), np.asarray(self.terrain._z0, float))
        else:
            cst[_fast.C_SD0] = 1.0
            cst[_fast.C_SK_SHEAR] = 1.0
            cst[_fast.C_SN] = 1.0
            z = np.zeros(1)
            terr = (np.array([-np.inf, 0.0, np.inf]), np.zeros(2), np.zeros(2), np.zeros(1))
        cst[_fast.C_PHI1_REF] = self.q_ref[0, 2]
        cst[_fast.C_PHIN_REF] = self.q_ref[-1, 2]
        icst[_fast.I_NGW] = _GAUSS_WHEEL[0].size
        icst[_fast.I_NGG] = _GAUSS_GROUND[0].size
        icst[_fast.I_NB] = terr[0].size - 2
        icst[_fast.I_NLEV] = terr[3].size
        gauss = np.zeros((4, max(_GAUSS_WHEEL[0].size, _GAUSS_GROUND[0].size)))
        for i, g in enumerate((*_GAUSS_WHEEL, *_GAUSS_GROUND)):
            gauss[i, :g.size] = g
        self._fast_const = (cst, icst, np.ascontiguousarray(np.stack([self.radii, self.k_wheel])),
                            np.concatenate(terr), gauss)
        self._fast_work: dict = {}     # node count -> work arrays, output size and the fields' places
        self._weight_per_length = self.track.mass_per_length * self.gravity

    # ------------------------------------------------------------------ inputs
    def _check_q(self, q: Any, name: str) -> np.ndarray:
        return _check_states(q, self.n_wheels, name)

    @property
    def mesh(self):
        """The committed mesh (topology fixed until the next `commit`)."""
        return self._committed.mesh

    @property
    def shear_field(self) -> ShearField:
        """The committed shear-displacement field on material points."""
        return self._committed.shear

    # ------------------------------------------------------------------ context
    def _context(self, q: np.ndarray, qdot: np.ndarray, dt: float, mesh) -> _Context:
        N = self.n_wheels
        nq = 3 * N
        r1, rN = self.radii[0], self.radii[-1]
        tan = lower_tangent(q[0, :2], r1, q[-1, :2], rN)
        n = tan.normal
        # d = c_N - c_1: columns of wheel N get +dn_dd, wheel 1 get -dn_dd
        dn_dq = np.zeros((2, nq))
        dn_dq[:, 0:2] = -tan.dnormal_dd
        dn_dq[:, nq - 3:nq - 1] = tan.dnormal_dd
        dbeta_dq = np.zeros(nq)
        dbeta_dq[0:2] = -tan.dbeta_dd
        dbeta_dq[nq - 3:nq - 1] = tan.dbeta_dd
        dA = r1 * dn_dq
        dA[0, 0] += 1.0
        dA[1, 1] += 1.0
        dB = rN * dn_dq
        dB[0, nq - 3] += 1.0
        dB[1, nq - 2] += 1.0
        dbeta = wrap_angle(tan.beta - self.beta_ref)
        dphi1 = q[0, 2] - self.q_ref[0, 2]
        dphiN = q[-1, 2] - self.q_ref[-1, 2]
        L = self.length_ref + r1 * (dphi1 - dbeta) - rN * (dphiN - dbeta)
        if not L > 0.0:
            raise TrackSolveError(f"{self.name}: unstretched length L = {L:.6g} m is not positive "
                                  f"(wheel rotations dphi_1 = {dphi1:.6g}, dphi_N = {dphiN:.6g} rad)")
        dL = (rN - r1) * dbeta_dq
        dL[2] += r1
        dL[nq - 1] -= rN
        sigma_A = self.sigma_A_ref - r1 * (dphi1 - dbeta)
        dsig = r1 * dbeta_dq
        dsig[2] -= r1
        coords = mesh.coordinates(L, sigma_A)
        d = np.diff(coords.s)
        if np.any(d <= 1e-6 * L):
            i = int(np.argmin(d))
            raise TrackSolveError(f"{self.name}: element {i} has unstretched length {d[i]:.3g} m; the wheels "
                                  f"turned too far within one step for the frozen pitch mesh (take smaller steps)")
        da = np.diff(coords.a)
        db = np.diff(coords.b)
        dd_dq = da[:, None] * dL[None, :] + db[:, None] * dsig[None, :]
        Rn = _ROT90 @ n
        vA = qdot[0, :2] + qdot[0, 2] * r1 * Rn
        vB = qdot[-1, :2] + qdot[-1, 2] * rN * Rn
        dvA_dq = qdot[0, 2] * r1 * (_ROT90 @ dn_dq)
        dvB_dq = qdot[-1, 2] * rN * (_ROT90 @ dn_dq)
        dvA_dqdot = np.zeros((2, nq))
        dvA_dqdot[:, 0:2] = np.eye(2)
        dvA_dqdot[:, 2] = r1 * Rn
        dvB_dqdot = np.zeros((2, nq))
        dvB_dqdot[:, nq - 3:nq - 1] = np.eye(2)
        dvB_dqdot[:, nq - 1] = rN * Rn
        kb = dkb = None
        if self._bend:
            kb, dkb = self._kink_stiffness(d, dd_dq)
        inertia = None
        if self.inertia and dt > 0.0 and self._committed.velocities is not None:
            inertia = self._inertia(coords, sigma_A, dL, dsig, d, dd_dq, dt)
        return _Context(q=q, qdot=qdot, dt=dt, A=tan.A, B=tan.B, n=n, dn_dq=dn_dq, dA_dq=dA, dB_dq=dB,
                        L=L, dL_dq=dL, sigma_A=sigma_A, dsigma_dq=dsig, coords=coords, d=d, dd_dq=dd_dq,
                        vA=vA, vB=vB, dvA_dq=dvA_dq, dvB_dq=dvB_dq, dvA_dqdot=dvA_dqdot,
                        dvB_dqdot=dvB_dqdot, centres=q[:, :2].copy(), dbeta_dq=dbeta_dq, t=Rn,
                        kb=kb, dkb_dq=dkb, inertia=inertia)

    def _inertia(self, coords: NodeCoordinates, sigma_A: float, dL: np.ndarray, dsig: np.ndarray,
                 d: np.ndarray, dd_dq: np.ndarray, dt: float) -> _Inertia:
        """Lumped node masses and the backward-Euler predicted positions of this step."""
        cm = self._committed
        mu = self.track.mass_per_length
        m = d.size + 1
        lbar, dlbar = _node_lengths(d), _node_lengths(dd_dq)
        labels = sigma_A + coords.s
        dlabel = (coords.a[:, None] * dL[None, :] + (1.0 + coords.b)[:, None] * dsig[None, :])
        lab_c = cm.labels
        pred = cm.nodes + dt * cm.velocities           # y_c + dt v_c at the committed labels
        yhat = np.empty((m, 2))
        slope = np.empty((m, 2))
        k = np.clip(np.searchsorted(lab_c, labels, side="right") - 1, 0, lab_c.size - 2)
        span = lab_c[k + 1] - lab_c[k]
        t = np.clip((labels - lab_c[k]) / span, 0.0, 1.0)       # clamped beyond the committed ends
        inside = ((labels - lab_c[k]) / span >= 0.0) & ((labels - lab_c[k]) / span <= 1.0)
        for c in range(2):
            yhat[:, c] = (1.0 - t) * pred[k, c] + t * pred[k + 1, c]
            slope[:, c] = np.where(inside, (pred[k + 1, c] - pred[k, c]) / span, 0.0)
        stiff = mu * lbar / dt ** 2
        return _Inertia(stiffness=stiff, dstiffness_dq=(mu / dt ** 2) * dlbar, yhat=yhat,
                        dyhat_dq=slope[:, :, None] * dlabel[:, None, :])

    def _kink_stiffness(self, d: np.ndarray, dd_dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rotational spring per node [N m/rad] and its derivative by q (theory.md Sec. 13).

        Pitch track: the pin stiffness at every node. Band: EI / l_bar with l_bar the mean
        unstretched length of the node's two elements (half the end element at A and B),
        the discrete elastica.
        """
        tr = self.track
        m = d.size + 1
        if tr.is_pitch:
            return np.full(m, tr.pin_stiffness), np.zeros((m, dd_dq.shape[1]))
        lbar, dlbar = _node_lengths(d), _node_lengths(dd_dq)
        EI = tr.bending_stiffness
        return EI / lbar, (-EI / lbar ** 2)[:, None] * dlbar

    # ------------------------------------------------------------------ evaluation
    def _evaluate(self, Y: np.ndarray, ctx: _Context, shear: ShearField) -> dict:
        """Nodal forces P (m, 2) with their position derivatives as 2x2 blocks.

        ``D[k] = dP_k/dy_k``, ``U[e] = dP_e/dy_{e+1}``, ``Lo[e] = dP_{e+1}/dy_e``. The
        intermediate per-point data are kept so that `_sensitivities` can add the
        derivatives with respect to q and qdot at the converged state without
        evaluating again.
        """
        tr = self.track
        (P, D, U, Lo, T, Tp, lam, unit, kneg, any_negative, pe, pw, Fa, Fb, Ga, Gb, status) = \
            _kernels.string_and_wheels(Y, ctx.d, tr.EA, tr.compression_ratio, tr.compression_transition,
                                       tr.mass_per_length * self.gravity, ctx.centres, self.radii,
                                       self.k_wheel, *_GAUSS_WHEEL)
        if status:
            raise TrackSolveError(f"{self.name}: nodes {status - 1} and {status} coincide (element of zero length)")
        out: dict[str, Any] = {"T": T, "Tp": Tp, "lam": lam, "e": unit}
        if any_negative:
            # Newton uses a tangent without the negative geometric stiffness of compressed
            # (slack) elements; the condensed Jacobian uses the exact one
            out["kneg"] = kneg
        if pe.size:
            out["wheel"] = (pe, pw, Fa, Fb, Ga, Gb)
        if self._bend:
            out["bend"] = _kernels.bending(Y, ctx.kb, ctx.t[0], ctx.t[1], P, D, U, Lo)
        if ctx.inertia is not None:
            inr = ctx.inertia
            P[1:-1] -= inr.stiffness[1:-1, None] * (Y[1:-1] - inr.yhat[1:-1])
            D[1:-1, 0, 0] -= inr.stiffness[1:-1]
            D[1:-1, 1, 1] -= inr.stiffness[1:-1]
        ground = self._ground(Y, ctx, shear, P, D, U, Lo) if self.has_ground else None
        out.update(P=P, D=D, U=U, Lo=Lo, ground=ground)
        return out

    def _sensitivities(self, ev: dict, ctx: _Context) -> None:
        """Add to ``ev`` the derivatives of the nodal and wheel forces with respect to the
        element lengths d, the wheel centres c and, through the shear displacement, q
        and qdot (all at fixed node positions)."""
        d = ctx.d
        n_el = d.size
        m = n_el + 1
        N = self.n_wheels
        nq = 3 * N
        dPdd = np.zeros((n_el, 2, 2))    # [e, node a/b, component]
        dTdd = -ev["Tp"] * ev["lam"] / d
        dPdd[:, 0, :] += dTdd[:, None] * ev["e"]
        dPdd[:, 1, :] -= dTdd[:, None] * ev["e"]
        w = self.track.mass_per_length * self.gravity
        dPdd[:, :, 1] -= 0.5 * w
        dPdc = np.zeros((m, 2, N, 2))
        C = np.zeros((N, 2))
        dCdY = np.zeros((N, 2, m, 2))
        dCdc = np.zeros((N, 2, N, 2))
        dCdd = np.zeros((N, 2, n_el))
        wheel = ev.get("wheel")
        if wheel is not None:
            ei, wi, Fa, Fb, Ga, Gb = wheel
            de = d[ei][:, None]
            Fs = Fa + Fb
            np.add.at(dPdd, (ei, 0), Fa / de)
            np.add.at(dPdd, (ei, 1), Fb / de)
            np.add.at(dPdc, (ei, slice(None), wi), -Ga)
            np.add.at(dPdc, (ei + 1, slice(None), wi), -Gb)
            np.add.at(C, wi, -Fs)
            np.add.at(dCdY, (wi, slice(None), ei), -Ga)
            np.add.at(dCdY, (wi, slice(None), ei + 1), -Gb)
            np.add.at(dCdc, (wi, slice(None), wi), Ga + Gb)
            np.add.at(dCdd, (wi, slice(None), ei), -Fs / de)
        dPdq_j = np.zeros((m, 2, nq))
        dPdqd_j = np.zeros((m, 2, nq))
        g = ev["ground"]
        if g is not None and g.points is not None:
            self._ground_sensitivities(g.points, ctx, dPdd, dPdq_j, dPdqd_j)
        ev.update(dPdd=dPdd, dPdc=dPdc, dPdq_j=dPdq_j, dPdqd_j=dPdqd_j, C=C, dCdY=dCdY, dCdc=dCdc, dCdd=dCdd)

    def _ground(self, Y, ctx: _Context, shear: ShearField, P, D, U, Lo):
        """Soil loads on the elements, integrated over the loaded part of each terrain piece.

        Each element is split at terrain breakpoints and where the sinkage crosses 0 and
        delta_0; every loaded part gets Gauss-Legendre points. The position derivatives
        are those of this quadrature, including the motion of the part's end points.
        """
        (ep, xi, W, slope, sink, dsink, tpos, pid, part_e, part_span, part_slo, part_shi) = \
            _kernels.ground_parts(Y, ctx.d, self._tx, self._tslope, self._tinter, self._levels, *_GAUSS_GROUND)
        if ep.size == 0:
            return _GroundLoads(force=np.zeros(2), samples=None, points=None)
        Delta = Y[ep + 1] - Y[ep]
        f, fd, fj, pts = self._ground_points(ctx, shear, ep, xi, slope, sink,
                                             None if self._memory is None else Y[ep, 0] + xi * Delta[:, 0])
        djdxi = ctx.d[ep] * (pts["jslope"] + ctx.dt * pts["dvt"] / ctx.L)
        fxi = fd * dsink[:, None] + fj * djdxi[:, None]
        gX = pts.pop("gX", None)
        if gX is not None:
            fxi += gX * Delta[:, 0:1]            # z_max(X) moves with the point along the element
        force, E = _kernels.ground_assemble(P, D, U, Lo, ep, xi, W, slope, f, fd, fxi, tpos, pid, part_e,
                                            part_span, part_slo, part_shi)
        if gX is not None:
            # df/dX at fixed sinkage (through z_max(X)) on the X columns of the element's nodes
            wa, wb = W * (1.0 - xi), W * xi
            np.add.at(D, (ep, slice(None), 0), (wa * (1.0 - xi))[:, None] * gX)
            np.add.at(D, (ep + 1, slice(None), 0), (wb * xi)[:, None] * gX)
            np.add.at(U, (ep, slice(None), 0), (wa * xi)[:, None] * gX)
            np.add.at(Lo, (ep, slice(None), 0), (wb * (1.0 - xi))[:, None] * gX)
        pts.update(W=W, E=E)
        samples = GroundSamples(x=Y[ep, 0] + xi * Delta[:, 0], z=Y[ep, 1] + xi * Delta[:, 1], sinkage=sink,
                                pressure=pts.pop("p"), shear=pts.pop("tau"), shear_displacement=pts.pop("j"),
                                weight=W, element=ep)
        return _GroundLoads(force=force, samples=samples, points=pts)

    def _ground_sensitivities(self, pt: dict, ctx: _Context, dPdd: np.ndarray, dPdq_j: np.ndarray,
                              dPdqd_j: np.ndarray) -> None:
        """Add the soil loads' derivatives at fixed node positions (theory.md Sec. 5, 7, 10):
        by the element lengths d to ``dPdd`` and, through the shear displacement j, by q and
        qdot to ``dPdq_j`` and ``dPdqd_j`` (all in place)."""
        d = ctx.d
        n_el = d.size
        nq = dPdq_j.shape[2]
        dPdd += pt["E"][:, 0:4].reshape(-1, 2, 2) / d[:, None, None]
        ep, x = pt["ep"], pt["xi"]
        co = ctx.coords
        alpha = (1.0 - x) * co.a[ep] + x * co.a[ep + 1]
        betac = (1.0 - x) * co.b[ep] + x * co.b[ep + 1]
        dt, L = ctx.dt, ctx.L
        dvt, ratio = pt["dvt"], pt["ratio"]
        cL = pt["jslope"] * alpha + dt * dvt * (alpha / L - pt["s"] / L ** 2)
        cS = pt["jslope"] * (1.0 + betac) + dt * dvt * betac / L
        tt = pt["tt"]
        wA = dt * (1.0 - ratio)
        wB = dt * ratio
        # dj/dq = coefficients (ng, 6) @ basis rows (6, nq): sum the coefficients per
        # element first, then multiply by the basis
        coef = np.empty((x.size, 6))
        coef[:, 0] = cL
        coef[:, 1] = cS
        coef[:, 2:4] = wA[:, None] * tt
        coef[:, 4:6] = wB[:, None] * tt
        basis = np.empty((6, nq))
        basis[0] = ctx.dL_dq
        basis[1] = ctx.dsigma_dq
        basis[2:4] = ctx.dvA_dq
        basis[4:6] = ctx.dvB_dq
        Wfj = pt["W"][:, None] * pt["fj"]
        nodal = np.empty((x.size, 4))
        nodal[:, 0:2] = (1.0 - x)[:, None] * Wfj
        nodal[:, 2:4] = x[:, None] * Wfj
        C4 = _element_sums(ep, (nodal[:, :, None] * coef[:, None, :]).reshape(x.size, 24), n_el)
        Ej = C4.reshape(n_el, 4, 6) @ basis
        dPdq_j[:-1] += Ej[:, 0:2]
        dPdq_j[1:] += Ej[:, 2:4]
        if dt:
            basis_d = np.empty((4, nq))
            basis_d[0:2] = ctx.dvA_dqdot
            basis_d[2:4] = ctx.dvB_dqdot
            Ejd = C4.reshape(n_el, 4, 6)[:, :, 2:6] @ basis_d
            dPdqd_j[:-1] += Ejd[:, 0:2]
            dPdqd_j[1:] += Ejd[:, 2:4]

    _ENTRY_SPEED = 0.1   # m/s: the entry/exit forces fade in as tanh(v / _ENTRY_SPEED)

    def _entry_exit(self, ctx: _Context, F: np.ndarray, J, Dm) -> np.ndarray:
        """Soil memory: the work done on the soil outside the segment, as forces on the end wheels.

        The segment ends at the bottoms of its end wheels, so soil enters it at the leading
        wheel's depth and leaves it at the trailing wheel's with no work path. The leading
        end gets the horizontal force -s w_entry b (the work per metre of pressing the soil
        from its rut to the end's sinkage, Bekker's compaction resistance with memory), the
        trailing end +s w_exit b (the elastic energy the soil returns as it rebounds),
        s = tanh(v / 0.1 m/s), v the mean X velocity of the end wheels; applied at the wheel
        centres (a drag on the vehicle: at A or B, the rim points that do not move on a
        rolling wheel, it would do no work). Adds to F, J and Dm in place (exact
        derivatives) and returns the added force (2,) [N].
        """
        from .soil_memory import end_work
        N = self.n_wheels
        nq = 3 * N
        v = 0.5 * (float(ctx.qdot[0, 0]) + float(ctx.qdot[-1, 0]))
        s = math.tanh(v / self._ENTRY_SPEED)
        total = np.zeros(2)
        if s == 0.0:
            return total
        ds = 0.5 * (1.0 - s * s) / self._ENTRY_SPEED     # ds / d(qdot_X) of each end wheel
        b = self.track.width
        for w, P, dP in ((0, ctx.A, ctx.dA_dq), (N - 1, ctx.B, ctx.dB_dq)):
            leads = (w == N - 1) == (s > 0.0)
            piece = int(np.searchsorted(self._tx[1:-1], P[0], side="right"))
            slope = float(self._tslope[piece])
            delta = float(self._tinter[piece] + slope * P[0] - P[1])
            zm, dzm = self._memory.effective_max_sinkage(np.array([P[0]]), *self._lead,
                                                         self.radii[-1 if self._lead[1] > 0 else 0])
            e, de_dd, de_dz = end_work(self.soil, b, delta, float(zm[0]), *self._unload, entry=leads)
            if e == 0.0 and de_dd == 0.0:
                continue
            sign = -1.0 if leads else 1.0
            fx = sign * s * b * e
            F[w, 0] += fx
            total[0] += fx
            if J is not None:
                dfx = sign * s * b * (de_dd * (slope * dP[0] - dP[1]) + de_dz * float(dzm[0]) * dP[0])
                J[3 * w] += dfx
                dfv = np.zeros(nq)
                dfv[0] = dfv[nq - 3] = sign * ds * b * e
                Dm[3 * w] += dfv
        return total

    def _ground_points(self, ctx: _Context, shear: ShearField, ep, xi, slope, sink, X=None):
        """Soil load per unit length at points (element ep, local xi) and its derivatives
        df/dsinkage and df/dj, plus the point data the sensitivities and samples need.

        With soil memory, ``X`` [m] are the points' positions: the pressure follows the
        repeated-loading law for the frozen z_max(X), and ``pts["gX"]`` is df/dX at fixed
        sinkage and j."""
        b = self.track.width
        inv = 1.0 / np.sqrt(1.0 + slope * slope)
        sinv = slope * inv
        s_g = ctx.coords.s[ep] + xi * ctx.d[ep]
        jc, jslope = shear.sample(ctx.sigma_A + s_g)
        ratio = s_g / ctx.L
        vA, vB = ctx.vA, ctx.vB
        vAt = vA[0] * inv + vA[1] * sinv            # rim velocities along the terrain tangent
        dvt = (vB[0] - vA[0]) * inv + (vB[1] - vA[1]) * sinv
        j = jc + (vAt + ratio * dvt) * ctx.dt
        if X is None:
            p, dp = self.soil.pressure(sink, b)
        else:
            from .soil_memory import repeated_loading_pressure
            zmax, dzmax_dX = self._memory.effective_max_sinkage(X, *self._lead, self.radii[-1 if self._lead[1] > 0 else 0])
            p, dp, dp_dzmax = repeated_loading_pressure(self.soil, sink, b, zmax, *self._unload)
        tau, tau_p, tau_j, tau_d = self.soil.shear_stress(p, j, sink)
        n = ep.size
        f = np.empty((n, 2))
        f[:, 0] = b * (-p * sinv + tau * inv)
        f[:, 1] = b * (p * inv + tau * sinv)
        td = tau_p * dp + tau_d
        fd = np.empty((n, 2))
        fd[:, 0] = b * (-dp * sinv + td * inv)
        fd[:, 1] = b * (dp * inv + td * sinv)
        tt = np.empty((n, 2))
        tt[:, 0] = inv
        tt[:, 1] = sinv
        fj = (b * tau_j)[:, None] * tt
        pts = {"ep": ep, "xi": xi, "s": s_g, "jslope": jslope, "dvt": dvt, "ratio": ratio, "tt": tt, "fj": fj,
               "p": p, "tau": tau, "j": j}
        if X is not None:
            px = dp_dzmax * dzmax_dX                 # dp/dX at fixed sinkage
            gX = np.empty((n, 2))
            gX[:, 0] = b * (-sinv + tau_p * inv) * px
            gX[:, 1] = b * (inv + tau_p * sinv) * px
            pts["gX"] = gX
        return f, fd, fj, pts

    # ------------------------------------------------------------------ linear algebra
    def _band_index(self, m: int) -> tuple[np.ndarray, np.ndarray]:
        idx = self._band_cache.get(m)
        if idx is None:
            nf = m - 2
            rows, cols = [], []
            rr, cc = np.meshgrid(np.arange(2), np.arange(2), indexing="ij")
            # blocks D (dP_f/dy_f), U (dP_f/dy_{f+1}), Lo (dP_{f+1}/dy_f), then with kink
            # springs U2 (dP_f/dy_{f+2}) and Lo2 (dP_{f+2}/dy_f), in the order of _stiffness_band
            offsets = [(0, 0), (0, 1), (1, 0)] + ([(0, 2), (2, 0)] if self._bend else [])
            for orow, ocol in offsets:
                for f in range(nf - max(orow, ocol)):
                    rows.append(2 * (f + orow) + rr.ravel())
                    cols.append(2 * (f + ocol) + cc.ravel())
            r = np.concatenate(rows) if rows else np.zeros(0, int)
            cl = np.concatenate(cols) if cols else np.zeros(0, int)
            idx = (2 * self._kl + r - cl, cl)
            self._band_cache[m] = idx
        return idx

    def _stiffness_band(self, ev: dict, newton: bool = False) -> np.ndarray:
        """K = -dR/du of the free nodes in LAPACK band storage (with room for the LU)."""
        D, U, Lo = ev["D"], ev["U"], ev["Lo"]
        kneg = ev.get("kneg") if newton else None
        if kneg is not None:
            D = D.copy()
            D[:-1] += kneg
            D[1:] += kneg
            U = U - kneg
            Lo = Lo - kneg
        m = D.shape[0]
        n = 2 * (m - 2)
        kl = self._kl
        ab = np.zeros((3 * kl + 1, n))
        parts = [D[1:-1].ravel(), U[1:-1].ravel(), Lo[1:-1].ravel()]
        if self._bend:
            U2, Lo2 = ev["bend"][0], ev["bend"][1]
            parts += [U2[1:-1].ravel(), Lo2[1:-1].ravel()]
        ab[self._band_index(m)] = -np.concatenate(parts)
        return ab

    def _band_solve(self, ab: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        _, _, x, info = lapack.dgbsv(self._kl, self._kl, ab, rhs, overwrite_ab=1, overwrite_b=0)
        if info != 0:
            raise np.linalg.LinAlgError(f"singular track stiffness matrix (LAPACK dgbsv info = {info})")
        return x

    # ------------------------------------------------------------------ solve
    def _base(self, q: np.ndarray, dists: tuple[float, float] | None = None) -> _Base | None:
        """The state the predictor starts from: the committed solution or, if closer in q
        (max-norm), the last trial solution since the commit; None without sensitivities
        (then a trial within 1e-3 L of q, else the cold guess). ``dists``: the max-norms
        |q - trial q|, |q - committed q| if known (`_fast.input_check`)."""
        cm = self._committed
        base = None
        if cm.du_dq is not None:
            cb = self.__dict__.get("_committed_base")
            if cb is None or cb[0] is not cm:       # built once per commit
                cb = self._committed_base = (cm, _Base(q=cm.q, qdot=cm.qdot, nodes=cm.nodes, du_dq=cm.du_dq,
                                                       du_dqdot=cm.du_dqdot, labels=cm.labels,
                                                       same_topology=cm.same_topology))
            base = cb[1]
        tr = self._trial
        if self.warm_start and tr is not None and self._trial_serial == cm.serial:
            if dists is None:
                dist = float(np.max(np.abs(q - tr.q)))
            else:
                dist = dists[0]
            # without committed sensitivities the reference start is the cold guess, robust for
            # any q: a first-order trial predictor replaces it only close to the trial
            if base is not None:
                near = dist < (float(np.max(np.abs(q - cm.q))) if dists is None else dists[1])
            else:
                near = dist <= 1e-3 * self.length_ref
            if near:
                base = tr
        return base

    def _remember_trial(self, q, qdot, Y, du_dq, du_dqdot) -> None:
        if du_dq is None:
            return
        self._trial = _Base(q, qdot, Y, du_dq, du_dqdot, None, True)
        self._trial_serial = self._committed.serial

    def _initial_nodes(self, ctx: _Context, base: _Base | None = None) -> np.ndarray:
        cm = self._committed
        s = ctx.coords.s
        frac = s / ctx.L
        if base is not None:
            # first-order predictor from the base solution's sensitivities
            Y = base.nodes.copy()
            du = base.du_dq @ (ctx.q - base.q).ravel() + base.du_dqdot @ (ctx.qdot - base.qdot).ravel()
            Y[1:-1] += du.reshape(-1, 2)
            if not base.same_topology:
                # a pin entered or left at the last commit: the surviving pins keep their
                # predicted positions, new nodes are placed by material label along the
                # predicted polygon (its ends at the new A and B)
                Y[0], Y[-1] = ctx.A, ctx.B
                lab = base.labels.copy()
                lab[0], lab[-1] = ctx.sigma_A, ctx.sigma_A + ctx.L
                lab = np.maximum.accumulate(lab)
                new_lab = ctx.sigma_A + s
                Y = np.stack([np.interp(new_lab, lab, Y[:, 0]), np.interp(new_lab, lab, Y[:, 1])], axis=1)
        elif cm.nodes is not None:
            fc = cm.s / cm.L
            Y = np.stack([np.interp(frac, fc, cm.nodes[:, 0]), np.interp(frac, fc, cm.nodes[:, 1])], axis=1)
            Y += (1.0 - frac)[:, None] * (ctx.A - cm.A)[None, :] + frac[:, None] * (ctx.B - cm.B)[None, :]
        else:
            chord = ctx.B - ctx.A
            lc = math.hypot(*chord)
            Y = self._hanging_guess(ctx, frac, chord, lc)
            # nodes start on or above the terrain surface (a guess sunk into the soil meets
            # large pressures before the track has any tension to resist them)
            if self.has_ground:
                Y[1:-1, 1] = np.maximum(Y[1:-1, 1], self.terrain.height(Y[1:-1, 0]))
            # nodes inside a wheel start on its rim
            for c, r in zip(ctx.centres, self.radii):
                rel = Y - c
                rho = np.hypot(rel[:, 0], rel[:, 1])
                inside = (rho < r) & (rho > 0.0)
                Y[inside] = c + rel[inside] * (r / rho[inside])[:, None]
        Y[0] = ctx.A
        Y[-1] = ctx.B
        return Y

    def _hanging_guess(self, ctx: _Context, frac: np.ndarray, chord: np.ndarray, lc: float) -> np.ndarray:
        """Nodes of an inextensible catenary (or, without weight, a parabola) from A to B.

        Its length is the stretched length under its own horizontal tension H = w a, so
        the first Newton iterate starts taut and near the answer for a hanging span.
        """
        w = self.track.mass_per_length * self.gravity
        l, h = float(chord[0]), float(chord[1])

        def catenary(arc: float):
            if arc * arc - h * h <= l * l * (1.0 + 1e-12):
                return None, None
            lhs = math.sqrt(arc * arc - h * h)
            lo_a, hi_a = l * 1e-4, l * 1e6               # 2 a sinh(l / 2a) decreases in a
            while hi_a / lo_a > 1.0 + 1e-12:
                a = math.sqrt(lo_a * hi_a)
                if 2.0 * a * math.sinh(min(l / (2.0 * a), 700.0)) > lhs:
                    lo_a = a
                else:
                    hi_a = a
            x0 = 0.5 * l - a * math.atanh(h / arc)
            s_start = a * math.sinh(-x0 / a)
            x = x0 + a * np.arcsinh((s_start + frac * arc) / a)
            z = a * (np.cosh((x - x0) / a) - math.cosh(x0 / a))
            return ctx.A[None, :] + np.column_stack([x, z]), a

        if w > 0.0 and l > 0.0:
            arc = ctx.L
            Y, a = catenary(arc)
            for _ in range(4):
                if Y is None:
                    break
                desired = ctx.L * (1.0 + w * a / self.track.EA)   # stretched under H = w a
                polygon = float(np.sum(np.hypot(*np.diff(Y, axis=0).T)))
                arc += desired - polygon
                Y, a = catenary(arc)
            if Y is not None:
                return Y
        Y = ctx.A[None, :] + frac[:, None] * chord[None, :]
        if ctx.L > lc:
            sag = math.sqrt(3.0 * lc * (ctx.L - lc) / 8.0)
            Y[:, 1] -= 4.0 * sag * frac * (1.0 - frac)
        return Y

    def _force_scale(self, ev: dict, ctx: _Context) -> float:
        w = self.track.mass_per_length * max(abs(self.gravity), 1e-9) * ctx.L
        return max(float(np.max(np.abs(ev["T"]))), float(np.max(np.abs(ev["P"][[0, -1]]))), w, 1e-9)

    def _roundoff_floor(self, Y: np.ndarray, ctx: _Context) -> float:
        """Force noise of one element [N]: EA times the rounding of lambda = |y_b - y_a| / d."""
        return 64.0 * np.finfo(float).eps * self.track.EA * float(np.max(np.abs(Y))) / float(ctx.d.min())

    def _residual_norm(self, Y: np.ndarray, ev: dict, ctx: _Context) -> tuple[float, bool]:
        """Relative max-norm of the free nodes' force imbalance, and whether it is converged."""
        R = ev["P"][1:-1]
        scale = self._force_scale(ev, ctx)
        res = float(np.max(np.abs(R))) / scale if R.size else 0.0
        return res, res <= max(self.tolerance, self._roundoff_floor(Y, ctx) / scale)

    def _newton(self, Y: np.ndarray, ctx: _Context, shear: ShearField, max_iterations: int | None = None):
        """Newton with a backtracking line search, then Levenberg-Marquardt (theory.md Sec. 9).

        Returns (Y, evaluation, converged, iterations, relative residual).
        """
        ev = self._evaluate(Y, ctx, shear)
        m = Y.shape[0]
        it = 0
        res = math.inf
        mu = 0.0
        converged = False
        while True:
            R = ev["P"][1:-1].ravel()
            res, converged = self._residual_norm(Y, ev, ctx)
            if converged:
                break
            if it >= (self.max_iterations if max_iterations is None else max_iterations):
                break
            it += 1
            # Newton with a backtracking line search (the step must reduce ||R||); if even a
            # 1/1024 step does not, Levenberg-Marquardt: mu * I added to the tangent, mu growing
            # tenfold per retry from a fraction of the stiffest diagonal entry
            ab = self._stiffness_band(ev, newton=True)
            mu_unit = 1e-9 * float(np.max(np.abs(ab[2 * self._kl])))
            rn = float(np.linalg.norm(R))
            accepted = False
            for _ in range(14):
                abm = ab.copy()
                if mu:
                    abm[2 * self._kl] += mu
                try:
                    du = self._band_solve(abm, R)
                except np.linalg.LinAlgError:
                    du = None
                if du is not None and np.all(np.isfinite(du)):
                    step = du.reshape(-1, 2)
                    alpha = 1.0
                    while alpha >= 1.0 / 1024.0:
                        Yt = Y.copy()
                        Yt[1:-1] += alpha * step
                        step_small = alpha * float(np.max(np.abs(du))) < 1e-7 * ctx.L
                        try:
                            evt = self._evaluate(Yt, ctx, shear)
                            rt = float(np.linalg.norm(evt["P"][1:-1]))
                        except TrackSolveError:
                            rt = math.inf
                        if rt < (1.0 - 1e-4 * alpha) * rn or (step_small and rt <= 10.0 * rn):
                            accepted = True
                            break
                        if mu:
                            break                 # damped steps are not searched
                        alpha *= 0.5
                    if accepted:
                        break
                mu = max(10.0 * mu, mu_unit)
            if not accepted:
                break
            Y, ev = Yt, evt
            mu = 0.0 if mu <= mu_unit else 0.1 * mu
        return Y, ev, converged, it, res

    def _continuation(self, Y: np.ndarray, ctx: _Context, shear: ShearField):
        """Pseudo-time continuation to a stable equilibrium (theory.md Sec. 14).

        Implicit, fully damped pseudo-time steps (the proximal point method): each step
        solves R(Y) - c M (Y - Y_prev) = 0 with a lumped isotropic pseudo-mass M (node
        weights l_bar / mean l_bar), by Newton on the exact tangent K + c M, and is taken
        only if it converges to a point where the symmetric part of K + c M is positive
        definite: a minimum of the step's energy, never a saddle. c starts at the stiffest
        diagonal entry of K and falls fourfold per step taken (rises fourfold per step
        refused); once the residual is small a plain Newton from the step's end finishes
        at a true root of R.

        Returns (Y, evaluation, converged, linear solves, relative residual).
        """
        m = Y.shape[0]
        kl = self._kl
        lbar = _node_lengths(ctx.d)
        mass = np.repeat(lbar[1:-1] / lbar.mean(), 2)
        ev = self._evaluate(Y, ctx, shear)
        res, converged = self._residual_norm(Y, ev, ctx)
        c = float(np.max(np.abs(self._stiffness_band(ev)[2 * kl])))
        solves = 0
        polish_res = math.inf
        while not converged and solves < self.continuation_steps:
            Yp = Y
            R0 = float(np.linalg.norm(ev["P"][1:-1]))
            Yt, evt, ok = Y, ev, False
            for inner in range(8):                       # Newton on the pseudo-time step
                G = evt["P"][1:-1].ravel() - c * mass * (Yt[1:-1] - Yp[1:-1]).ravel()
                ab = self._stiffness_band(evt)
                ab[2 * kl] += c * mass
                solves += 1
                if not self._symmetric_part_is_definite(ab, kl):
                    break
                if float(np.linalg.norm(G)) <= 1e-2 * R0:
                    ok = True
                    break
                try:
                    du = self._band_solve(ab, G)
                except np.linalg.LinAlgError:
                    break
                if not np.all(np.isfinite(du)):
                    break
                Yn = Yt.copy()
                Yn[1:-1] += du.reshape(-1, 2)
                try:
                    evt = self._evaluate(Yn, ctx, shear)
                except TrackSolveError:
                    break
                Yt = Yn
            if not ok:
                c *= 4.0
                if c > 1e30:
                    break
                continue
            Y, ev = Yt, evt
            res, converged = self._residual_norm(Y, ev, ctx)
            c *= (0.1, 0.1, 0.25, 0.25)[inner] if inner < 4 else 0.5     # easy steps: a longer next one
            if not converged and res < min(1e-3, 0.1 * polish_res):
                polish_res = res                         # one polish per decade of residual
                Yn, evn, conv_n, it_n, res_n = self._newton(Y, ctx, shear, max_iterations=10)
                solves += it_n
                if conv_n:
                    return Yn, evn, True, solves, res_n
        return Y, ev, converged, solves, res

    @staticmethod
    def _symmetric_part_is_definite(ab: np.ndarray, kl: int) -> bool:
        """True if (A + A^T) / 2 of the general band matrix ``ab`` is positive definite."""
        n = ab.shape[1]
        ub = np.zeros((kl + 1, n))
        for o in range(min(kl, n - 1) + 1):
            ub[kl - o, o:] = 0.5 * (ab[2 * kl - o, o:] + ab[2 * kl + o, :n - o])
        _, info = lapack.dpbtrf(ub, lower=0)
        return info == 0

    def solve(self, q: Any, qdot: Any = None, dt: float = 0.0, jacobian: bool = True) -> SegmentSolution:
        """Solve the segment for the given wheel states.

        Parameters
        ----------
        q : array_like, shape (N, 3)
            Wheel states (X [m], Z [m], phi [rad]), absolute.
        qdot : array_like, shape (N, 3), optional
            Wheel velocities [m/s, m/s, rad/s]; needed for the shear displacement
            increment within a step. Default zero.
        dt : float
            Length of the current time step [s]; j = j_committed + v_slip * dt.
            Zero for a static solve.
        jacobian : bool
            False: forces only; ``jacobian`` and ``damping`` of the solution are None
            (the condensation, 6N right-hand sides, is skipped).

        Returns
        -------
        SegmentSolution
            Committed state is not changed. The predictor may start from the last trial
            solution (``warm_start``), so repeated calls agree to the solver tolerance;
            repeating the last call gives the same result.
        """
        dists = None
        shp = (self.n_wheels, 3)
        if (type(q) is np.ndarray and q.dtype == np.float64 and q.shape == shp
                and (qdot is None or (type(qdot) is np.ndarray and qdot.dtype == np.float64 and qdot.shape == shp))):
            # the common call: one compiled pass checks finiteness and measures `_base`'s distances
            if qdot is None:
                qdot = np.zeros_like(q)
            cm = self._committed
            tr = self._trial
            tq = tr.q if tr is not None else q
            fin, dtr, dcm = _fast.input_check(q, qdot, tq, cm.q)
            if fin:
                dists = (dtr, dcm)
        if dists is None:
            q = self._check_q(q, "q")
            qdot = np.zeros_like(q) if qdot is None else self._check_q(qdot, "qdot")
        dt = require_number("TrackSegment.solve", "dt", dt)
        if not math.isfinite(dt) or dt < 0.0:
            raise ValueError(f"dt must be a finite non-negative step size in s, got {dt!r}")
        jacobian = bool(jacobian)
        base = self._base(q, dists)
        if self._fast_ok:
            sol = self._solve_fast(q, qdot, dt, jacobian, base)
            if sol is not None:
                self.stats.fast += 1
                if not self._bend or sol._tmin > -1e-4 * self.track.EA:     # `_stable`'s cheap test
                    return sol
                return self._stable(sol, q, qdot, dt, jacobian, base)
        self.stats.reference += 1
        cm = self._committed
        mesh = cm.mesh
        ctx = self._context(q, qdot, dt, mesh)
        Y = self._initial_nodes(ctx, base)
        m = Y.shape[0]
        shear = cm.shear
        Y0 = Y
        Y, ev, converged, it, res = self._newton(Y0, ctx, shear)
        if not converged and m > 2:
            Yc, evc, converged_c, it_c, res_c = self._continuation(Y0, ctx, shear)
            it += it_c
            if converged_c or res_c < res:
                Y, ev, converged, res = Yc, evc, converged_c, res_c
        if not converged:
            worst = int(np.argmax(np.abs(ev["P"][1:-1]).max(axis=1))) + 1 if m > 2 else -1
            msg = (f"{self.name}: internal solve did not converge after {it} iterations (Newton, then "
                   f"pseudo-time continuation), relative residual "
                   f"{res:.3e} (tolerance {self.tolerance:.1e}), worst at node {worst} of {m} "
                   f"(X = {Y[worst, 0] if worst >= 0 else math.nan:.4f} m)")
            if self.on_failure == "raise":
                raise TrackSolveError(msg, residual=res, iterations=it, worst_node=worst)
        sol = self._finish(Y, ev, ctx, converged, it, res, jacobian, base)
        if converged:
            st = sol._state
            self._remember_trial(q, qdot, Y, st.du_dq, st.du_dqdot)
            sol = self._stable(sol, q, qdot, dt, jacobian, base, ctx)
        return sol

    def _stable(self, sol: SegmentSolution, q: np.ndarray, qdot: np.ndarray, dt: float, jacobian: bool,
                base, ctx: _Context | None = None) -> SegmentSolution:
        """A converged compressed state must be stable (theory.md Sec. 14).

        With bending, a track pushed into compression (strain below -1e-4) can have
        converged to a saddle: the straight, compressed shape that buckles. Its tangent then
        has a negative eigenvalue. From that state displaced along the eigenvector (the
        buckling mode, arching upwards) the pseudo-time continuation walks to a stable
        equilibrium, which is returned instead. Tensioned states cost nothing here.
        """
        m = sol.nodes.shape[0]
        if not self._bend or m < 3 or float(sol.tension.min()) > -1e-4 * self.track.EA:
            return sol
        self.stats.stability_checks += 1
        if ctx is None:
            ctx = self._context(q, qdot, dt, self._committed.mesh)
        shear = self._committed.shear
        Y = np.array(sol.nodes, dtype=float)
        ev = self._evaluate(Y, ctx, shear)
        ab = self._stiffness_band(ev)
        kl = self._kl
        if self._symmetric_part_is_definite(ab, kl):
            return sol
        mode = self._softest_mode(ab, kl).reshape(-1, 2)
        if mode[:, 1].sum() < 0.0:
            mode = -mode
        Yp = Y.copy()
        Yp[1:-1] += 0.1 * float(ctx.d.min()) * mode / float(np.abs(mode).max())
        Yc, evc, conv, it_c, res_c = self._continuation(Yp, ctx, shear)
        if not conv or not self._symmetric_part_is_definite(self._stiffness_band(evc), kl):
            self.stats.saddles_kept += 1
            return sol
        self.stats.saddles_left += 1
        new = self._finish(Yc, evc, ctx, True, sol.iterations + it_c, res_c, jacobian, base)
        st = new._state
        self._remember_trial(q, qdot, Yc, st.du_dq, st.du_dqdot)
        return new

    @staticmethod
    def _softest_mode(ab: np.ndarray, kl: int) -> np.ndarray:
        """Eigenvector of the smallest eigenvalue of (A + A^T) / 2 of the band matrix ``ab``."""
        n = ab.shape[1]
        A = np.zeros((n, n))
        for o in range(-kl, kl + 1):              # general band storage: ab[2 kl + i - j, j]
            j = np.arange(max(0, o), min(n, n + o))
            A[j - o, j] = ab[2 * kl - o, j]
        w, V = np.linalg.eigh(0.5 * (A + A.T))
        return V[:, 0]

    def _solve_fast(self, q: np.ndarray, qdot: np.ndarray, dt: float, jacobian: bool,
                    base: _Base | None) -> SegmentSolution | None:
        """The whole solve in one compiled call (`_fast.solve_kernel`); None where it falls back."""
        cm = self._committed
        mesh = cm.mesh
        s0, ma, mb = mesh.affine()
        Y0 = _EMPTY_NODES
        if base is None:
            # cold start (no sensitivities yet): the Python guess, then the compiled solve
            try:
                ctx = self._context(q, qdot, dt, mesh)
            except TrackSolveError:
                return None
            Y0 = self._initial_nodes(ctx, None)
            mode = 0
            bq = bqd = _EMPTY_Q
            bnodes = _EMPTY_NODES
            bSq = bSqd = _EMPTY_2D
            same, labels = True, _EMPTY_1D
        else:
            mode = 1
            bq, bqd, bnodes, bSq, bSqd = base.q, base.qdot, base.nodes, base.du_dq, base.du_dqdot
            same = base.same_topology
            labels = base.labels if base.labels is not None else _EMPTY_1D
        inertia = self.inertia and dt > 0.0 and cm.velocities is not None
        if inertia:
            lab_c, nodes_c, vel_c = cm.labels, cm.nodes, cm.velocities
        else:
            lab_c, nodes_c, vel_c = _EMPTY_1D, _EMPTY_NODES, _EMPTY_NODES
        shear = cm.shear
        cst, icst, wheel, terr, gauss = self._fast_const
        icst[_fast.I_MAXIT] = self.max_iterations      # public attributes, may be changed between solves
        cst[_fast.C_TOL] = self.tolerance
        m = s0.size
        N = self.n_wheels
        nq = 3 * N
        nf = 2 * (m - 2)
        work = self._fast_work.get(m)
        if work is None:
            work = self._fast_work[m] = self._fast_work_arrays(m, max(64, 12 * (m - 1)))
        for _ in range(8):
            wf, wi, cap, size, views, pool = work
            out = _free_buffer(pool, size)     # owned by the solution (no copies of the outputs)
            status, it, res, npt, tmin = _fast.solve_kernel(
                q, qdot, dt, cst, icst, wheel, terr, gauss, s0, ma, mb, shear.values, shear.first, mode, Y0, bq,
                bqd, bnodes, bSq, bSqd, same, labels, inertia, lab_c, nodes_c, vel_c, jacobian, wf, wi, out, cap)
            if status != _fast.FAIL_WORK:
                break
            work = self._fast_work[m] = self._fast_work_arrays(m, max(2 * cap, npt))
        if status != _fast.OK:
            fb = self.stats.fallbacks
            fb[status] = fb.get(status, 0) + 1
            return None
        if jacobian and nf:
            a, b, shape = views["du_dq"]
            du_dq = out[a:b].reshape(shape)
            a, b, shape = views["du_dqdot"]
            du_dqdot = out[a:b].reshape(shape)
        elif jacobian:
            du_dq = du_dqdot = None
        else:
            du_dq = base.du_dq if base is not None else None
            du_dqdot = base.du_dqdot if base is not None else None
        a = views["context"][0]
        state = _FastState(cm.serial, du_dq, du_dqdot, q, qdot, dt, out[a:a + 10], self._weight_per_length)
        sol = _FastSolution.of_output(out, views, npt, jacobian, it, res, state)
        sol._tmin = tmin
        if du_dq is not None:
            self._remember_trial(q, qdot, sol.nodes, du_dq, du_dqdot)
        return sol

    def _fast_work_arrays(self, m: int, cap: int) -> tuple:
        """Work arrays of `_fast.solve_kernel` for m nodes and ``cap`` ground points, the size
        of its output array and the fields' places in it (`_fast.out_layout`)."""
        N = self.n_wheels
        nfl, nin = _fast.work_size(m, N, cap)
        lay = [int(v) for v in _fast.out_layout(m, N, cap)]
        nf = 2 * max(m - 2, 0)
        names = ("forces", "jacobian", "damping", "nodes", "tension", "wheel_contact_forces", "ground_force", "s",
                 "context", "samples", "du_dq", "du_dqdot")
        shapes = ((N, 3), (3 * N, 3 * N), (3 * N, 3 * N), (m, 2), (m - 1,), (N, 2), (2,), (m,), (10,), (8, cap),
                  (nf, 3 * N), (nf, 3 * N))
        views = {nm: (lay[i], lay[i + 1], sh) for i, (nm, sh) in enumerate(zip(names, shapes))}
        views["length"] = lay[8] + 8
        return np.zeros(nfl), np.zeros(nin, dtype=np.int64), cap, lay[12], views, []

    def _finish(self, Y, ev, ctx: _Context, converged: bool, it: int, res: float, jacobian: bool = True,
                base: _Base | None = None) -> SegmentSolution:
        self._sensitivities(ev, ctx)
        N = self.n_wheels
        nq = 3 * N
        m = Y.shape[0]
        P = ev["P"]
        D, U, Lo = ev["D"], ev["U"], ev["Lo"]
        bend = ev.get("bend")
        reach = 2 if bend is not None else 1
        ends = {0: ctx.dA_dq, m - 1: ctx.dB_dq}     # prescribed nodes and dy/dq

        def block(j: int, k: int) -> np.ndarray | None:
            """dP_j / dy_k (2x2), None outside the band."""
            if j == k:
                return D[j]
            if k == j + 1:
                return U[j]
            if k == j - 1:
                return Lo[k]
            if bend is not None and k == j + 2:
                return bend[0][j]
            if bend is not None and k == j - 2:
                return bend[1][k]
            return None

        # direct sensitivity of the nodal forces to q (node positions held)
        dPdq = np.zeros((m, 2, nq))
        for k, dY in ends.items():
            for j in range(max(0, k - reach), min(m, k + reach + 1)):
                b = block(j, k)
                if b is not None:
                    dPdq[j] += b @ dY
        if bend is not None:
            psi, grad = bend[2], bend[3]
            kb = ctx.kb
            if not self.track.is_pitch:          # EI / l_bar follows the element lengths
                G = -psi[:, None, None] * grad
                dk = ctx.dkb_dq
                dPdq[:-1] += G[1:, 0, :, None] * dk[1:, None, :]
                dPdq += G[:, 1, :, None] * dk[:, None, :]
                dPdq[1:] += G[:-1, 2, :, None] * dk[:-1, None, :]
            # the end springs act against the rim tangent, whose angle is beta + pi/2
            dbeta = ctx.dbeta_dq
            dPdq[0] += kb[0] * grad[0, 1][:, None] * dbeta[None, :]
            dPdq[1] += kb[0] * grad[0, 2][:, None] * dbeta[None, :]
            dPdq[m - 2] -= kb[-1] * grad[-1, 0][:, None] * dbeta[None, :]
            dPdq[m - 1] -= kb[-1] * grad[-1, 1][:, None] * dbeta[None, :]
        if ctx.inertia is not None:
            inr = ctx.inertia
            dPdq[1:-1] += inr.stiffness[1:-1, None, None] * inr.dyhat_dq[1:-1]
            dPdq[1:-1] -= (Y[1:-1] - inr.yhat[1:-1])[:, :, None] * inr.dstiffness_dq[1:-1, None, :]
        dPdd = ev["dPdd"]
        dPdq[:-1] += dPdd[:, 0, :, None] * ctx.dd_dq[:, None, :]
        dPdq[1:] += dPdd[:, 1, :, None] * ctx.dd_dq[:, None, :]
        dPdc = ev["dPdc"]
        dPdq.reshape(m, 2, N, 3)[:, :, :, 0:2] += dPdc          # wheel centre columns of q
        dPdq += ev["dPdq_j"]
        dPdqd = ev["dPdqd_j"]
        C = ev["C"]
        dCdY = ev["dCdY"]
        dCdq = np.zeros((N, 2, nq))
        dCdq.reshape(N, 2, N, 3)[:, :, :, 0:2] += ev["dCdc"]
        dCdq += dCdY[:, :, 0, :] @ ctx.dA_dq + dCdY[:, :, m - 1, :] @ ctx.dB_dq
        dCdq += np.einsum("wke,eq->wkq", ev["dCdd"], ctx.dd_dq)

        # forces on the wheels and their partial derivatives
        r1, rN = self.radii[0], self.radii[-1]
        n = ctx.n
        F = np.zeros((N, 3))
        F[:, :2] = C
        F[0, :2] += P[0]
        F[-1, :2] += P[-1]
        F[0, 2] = r1 * _cross(n, P[0])
        F[-1, 2] += rN * _cross(n, P[-1])
        nf = 2 * (m - 2)
        Fq = np.zeros((N, 3, nq))
        Fq[:, :2] += dCdq
        Fq[0, :2] += dPdq[0]
        Fq[-1, :2] += dPdq[-1]
        Fq[0, 2] += r1 * (_cross(n[None, :], dPdq[0].T) + _cross(ctx.dn_dq.T, P[0][None, :]))
        Fq[-1, 2] += rN * (_cross(n[None, :], dPdq[-1].T) + _cross(ctx.dn_dq.T, P[-1][None, :]))
        Fqd = np.zeros((N, 3, nq))
        Fqd[0, :2] += dPdqd[0]
        Fqd[-1, :2] += dPdqd[-1]
        Fqd[0, 2] += r1 * _cross(n[None, :], dPdqd[0].T)
        Fqd[-1, 2] += rN * _cross(n[None, :], dPdqd[-1].T)
        Fu = np.zeros((N, 3, m, 2))
        if bend is not None:
            # the end springs' reaction torques on the first and last wheel
            # (wheel, sign of its torque, end node, dpsi/dbeta, dpsi/dy of the end element's nodes)
            torque_end = ((0, 1.0, 0, -1.0, grad[0, 1:], range(0, 2)),
                          (N - 1, -1.0, m - 1, 1.0, grad[-1, :2], range(m - 2, m)))
            for w, sign, i, dpsi_dbeta, gr, nodes in torque_end:
                kw = sign * kb[i]
                F[w, 2] += kw * psi[i]
                Fq[w, 2] += kw * dpsi_dbeta * ctx.dbeta_dq + sign * psi[i] * ctx.dkb_dq[i]
                for gk, node in zip(gr, nodes):
                    if node in ends:
                        Fq[w, 2] += kw * (gk @ ends[node])
                    else:
                        Fu[w, 2, node] += kw * gk
        if nf and not jacobian:
            J = Dm = X = None
        elif nf:
            # sensitivity of the wheel forces to the free node positions
            Fu[:, :2] += dCdY
            for w, k, r in ((0, 0, r1), (N - 1, m - 1, rN)):
                for j in range(max(1, k - reach), min(m - 1, k + reach + 1)):
                    b = block(k, j)
                    if b is not None:
                        Fu[w, :2, j] += b
                        Fu[w, 2, j] += r * _cross(n[None, :], b.T)
            Fu = Fu[:, :, 1:-1].reshape(3 * N, nf)
            rhs = np.concatenate([dPdq[1:-1].reshape(nf, nq), dPdqd[1:-1].reshape(nf, nq)], axis=1)
            X = self._band_solve(self._stiffness_band(ev), rhs)
            J = Fq.reshape(3 * N, nq) + Fu @ X[:, :nq]
            Dm = Fqd.reshape(3 * N, nq) + Fu @ X[:, nq:]
        else:
            J = Fq.reshape(3 * N, nq) if jacobian else None
            Dm = Fqd.reshape(3 * N, nq) if jacobian else None
            X = None
        g = ev["ground"]
        gforce = g.force if g is not None else np.zeros(2)
        if self._memory is not None:
            gforce = gforce + self._entry_exit(ctx, F, J, Dm)
        samples = g.samples if (g is not None and g.samples is not None) else GroundSamples.empty()
        weight = np.array([0.0, -self.track.mass_per_length * self.gravity * ctx.L])
        if X is not None and nf:
            # contiguous, as the fast path's: one compiled signature of `_fast.solve_kernel`
            du_dq, du_dqdot = np.ascontiguousarray(X[:, :nq]), np.ascontiguousarray(X[:, nq:])
        elif nf and base is not None:        # forces only: keep the base's sensitivities
            du_dq, du_dqdot = base.du_dq, base.du_dqdot
        else:
            du_dq = du_dqdot = None
        state = _TrialState(ctx=ctx, serial=self._committed.serial, weight_force=weight,
                            du_dq=du_dq, du_dqdot=du_dqdot)
        return SegmentSolution(forces=F, jacobian=J, damping=Dm, nodes=Y, s=ctx.coords.s.copy(), length=ctx.L,
                               tension=ev["T"], ground_force=gforce, ground=samples, converged=converged,
                               iterations=it, residual=res, wheel_contact_forces=C, _state=state)

    # ------------------------------------------------------------------ history
    def _commit_memory(self, sol: SegmentSolution, ctx, shear: ShearField) -> ShearField:
        """The shear field of the next step with soil memory; writes the memory.

        As the reference commit for material in ground contact (j grows by the slip of
        the step); the memory then records the largest sinkage at every terrain grid
        point under the track and the contact material's j there. Material off the ground
        (and the cells ahead of B and behind A, where the track is laid and lifted) takes
        the j recorded for the ground beneath it, so shear continues where the previous
        wheel or pass left it.
        """
        margin = 4                       # cells beyond the ends: room for the track laid in the next step
        k = shear.labels_covering(ctx.sigma_A, ctx.sigma_A + ctx.L)
        k = np.arange(k[0] - margin, k[-1] + margin + 1)
        s, X, contact, jc = self._advanced_shear(ctx, sol, shear, k)
        self._memory.record(sol.nodes, self.terrain, X[contact], jc[contact])
        # the leading wheel: the last one moving towards +X, else the first (SoilMemory, Notes)
        advance = 0.5 * (ctx.A[0] + ctx.B[0]) - 0.5 * (self._committed.A[0] + self._committed.B[0])
        sign = self._lead[1] if advance == 0.0 else math.copysign(1.0, advance)
        self._lead = (float(ctx.B[0] if sign > 0 else ctx.A[0]), sign)
        self._memory.activate(*self._lead, self.radii[-1 if sign > 0 else 0])
        # where the material is (or will be laid / was lifted): unrolled beyond A and B
        X_off = np.where(s < 0.0, ctx.A[0] + s, np.where(s > ctx.L, ctx.B[0] + (s - ctx.L), X))
        jnew = np.where(contact, jc, self._memory.shear_at(X_off))
        return ShearField(shear.spacing, int(k[0]), jnew)

    def _advanced_shear(self, ctx, sol: SegmentSolution, shear, k: np.ndarray):
        """Material labels ``k`` of the shear grid advanced over the step: their position X,
        whether they are in ground contact, and their committed j plus the slip of the
        rim along the terrain over dt (theory.md Sec. 7). Returns (s, X, contact, j)."""
        sig = k * shear.spacing
        s = sig - ctx.sigma_A
        # material behind A has left for the first wheel; its grid values still shape j in
        # the cell that straddles A, so it keeps growing as if at A. Ahead of B: fresh track.
        inside = s <= ctx.L
        X = np.interp(s, sol.s, sol.nodes[:, 0])
        Z = np.interp(s, sol.s, sol.nodes[:, 1])
        contact = inside & (np.asarray(self.terrain.height(X)) - Z > 0.0)
        jc = shear.committed_at(k)
        if ctx.dt:
            piece = np.searchsorted(self._tx[1:-1], X, side="right")
            sl = self._tslope[piece]
            inv = 1.0 / np.sqrt(1.0 + sl * sl)
            ratio = np.clip(s / ctx.L, 0.0, 1.0)
            vs = (1.0 - ratio)[:, None] * ctx.vA[None, :] + ratio[:, None] * ctx.vB[None, :]
            vt = (vs[:, 0] + sl * vs[:, 1]) * inv
            jc = jc + vt * ctx.dt
        return s, X, contact, jc

    def commit(self, sol: SegmentSolution) -> None:
        """Accept ``sol`` as the end of a time step.

        Advances the shear displacement of the material points in ground contact by
        their slip over the step (reset to zero for points off the ground), stores the
        node positions for the next warm start and, for an adaptive pitch mesh,
        re-meshes: the set of pins inside the segment is updated for the next step.
        With soil memory, also writes the memory (`_commit_memory`).
        """
        st = sol._state
        cm = self._committed
        if st is None or st.serial != cm.serial:
            raise ValueError("commit() needs a solution of this segment computed since its last commit")
        ctx = st.ctx
        shear = cm.shear
        if self._memory is not None:
            shear = self._commit_memory(sol, ctx, shear)
        elif self.has_ground and self._fast_ok:
            first, jnew = _fast.commit_shear(float(ctx.sigma_A), float(ctx.L), float(ctx.dt), ctx.vA, ctx.vB, sol.s,
                                             sol.nodes, shear.spacing, shear.first, shear.values,
                                             *self._commit_terrain)
            shear = ShearField(shear.spacing, first, jnew)
        elif self.has_ground:
            k = shear.labels_covering(ctx.sigma_A, ctx.sigma_A + ctx.L)
            _, _, contact, jc = self._advanced_shear(ctx, sol, shear, k)
            jnew = np.where(contact, jc, 0.0)
            shear = ShearField(shear.spacing, int(k[0]), jnew)
        labels = ctx.sigma_A + sol.s
        velocities = None
        if self.inertia:
            velocities = np.zeros_like(sol.nodes)
            if ctx.dt > 0.0 and cm.velocities is not None and self._fast_ok:
                velocities = _fast.commit_velocities(sol.nodes, labels, cm.labels, cm.nodes, float(ctx.dt))
            elif ctx.dt > 0.0 and cm.velocities is not None:
                for c in range(2):
                    velocities[:, c] = (sol.nodes[:, c] - np.interp(labels, cm.labels, cm.nodes[:, c])) / ctx.dt
        # the track slid this far through A and B in the step: a frozen pin closer than
        # twice that to an end could reach it within the next step, so it leaves now
        travel = max(abs(ctx.sigma_A - cm.sigma_A), abs(ctx.sigma_A + ctx.L - cm.sigma_A - cm.L))
        mesh = cm.mesh.remeshed(ctx.L, ctx.sigma_A, margin=2.0 * travel)
        same_topology = mesh is cm.mesh or np.array_equal(mesh.pins, cm.mesh.pins)
        self._serial += 1
        self._committed = _Committed(q=ctx.q.copy(), nodes=sol.nodes.copy(), s=sol.s.copy(), L=ctx.L, A=ctx.A,
                                     B=ctx.B, sigma_A=ctx.sigma_A, mesh=mesh, shear=shear, serial=self._serial,
                                     qdot=ctx.qdot.copy(), du_dq=st.du_dq, du_dqdot=st.du_dqdot,
                                     labels=labels, same_topology=same_topology, velocities=velocities)


class _SpanKernelArgs(NamedTuple):
    """Constants of `_fast.span_kernel` after q (`TrackSpan.solve`; `loop` reads them too)."""

    radii: np.ndarray              # (2,) [m]
    phi_from_ref: float            # [rad]
    phi_to_ref: float              # [rad]
    beta_ref: float                # [rad]
    length_ref: float              # [m]
    EA: float                      # [N]
    compression_ratio: float
    compression_transition: float
    half_weight_per_length: float  # [N/m]


class TrackSpan:
    """A free span of the track loop: a straight, elastic, tension-only band.

    It runs from wheel ``wheel_from`` to wheel ``wheel_to`` along their common external
    tangent on the right-hand side of the direction of travel (the outside of a loop
    traversed counter-clockwise, i.e. with the ground run going forward), with no slip on
    either wheel, so its unstretched length follows the wheel rotations exactly as for a
    `TrackSegment`. One element, no soil; its weight is lumped half on each wheel. Same
    API as `TrackSegment` (``n_wheels``, ``solve``/``commit``, forces, Jacobian), so the
    Exudyn adapter registers it the same way; it is not a `TrackSegment` (no internal
    unknowns, no mesh, no history): it shares the segment's input checks and reference
    geometry (`_reference_length`) and solves in closed form.

    Parameters
    ----------
    wheel_from, wheel_to : Wheel
        The wheels the span leaves and reaches (any direction, e.g. idler -> roller).
    track : Track
        Track properties; a pitch track's spans are modelled as band (no pins).
    q_ref : array_like, shape (2, 3)
        Reference states of the two wheels.
    length, pretension, gravity : see `TrackSegment`.
    """

    has_ground = False      # no soil contact: the attributes a `TrackSegment` reader may look at
    soil = None
    terrain = None

    def __init__(self, wheel_from: Wheel, wheel_to: Wheel, track: Track, q_ref: Any,
                 length: float | None = None, pretension: float = 0.0, gravity: float = 9.81,
                 name: str = "track span"):
        for i, w in enumerate((wheel_from, wheel_to)):
            if not isinstance(w, Wheel):
                raise ValueError(f"wheels[{i}] must be a Wheel, got {type(w).__name__}")
        if not isinstance(track, Track):
            raise ValueError(f"track must be a Track, got {type(track).__name__}")
        # one straight element: in compression a real span buckles at a negligible load, so
        # it stays the paper's tension-only string whatever the track's bending stiffness
        band = Track(EA=track.EA, mass_per_length=track.mass_per_length, width=track.width, pitch=None,
                     compression_ratio=STRING_COMPRESSION_RATIO,
                     compression_transition=track.compression_transition, bending_stiffness=0.0)
        self.wheels = [wheel_from, wheel_to]
        self.track = band
        self.name = str(name)
        self.n_wheels = 2
        self.radii = np.array([wheel_from.radius, wheel_to.radius])
        self.k_wheel = np.array([wheel_from.contact_stiffness, wheel_to.contact_stiffness])
        q_ref = _check_states(q_ref, 2, "q_ref")
        _check_no_overlap(q_ref, self.radii)
        self.q_ref = q_ref
        gravity, pretension = _check_gravity_pretension("TrackSpan", gravity, pretension)
        if pretension < 0.0:
            raise ValueError(f"pretension must be >= 0 N, got {pretension!r}")
        self.gravity = float(gravity)
        self.fast = FAST_PATH
        tan, self.length_ref = _reference_length("TrackSpan", q_ref, self.radii[0], self.radii[-1], band.EA,
                                                 length, pretension)
        self.beta_ref = tan.beta
        self.sigma_A_ref = 0.0
        self._serial = 0          # a span has no history: its solutions never go stale
        self._span_args = _SpanKernelArgs(self.radii, float(q_ref[0, 2]), float(q_ref[1, 2]), self.beta_ref,
                                          self.length_ref, band.EA, band.compression_ratio,
                                          band.compression_transition,
                                          0.5 * band.mass_per_length * self.gravity)

    def _check_q(self, q: Any, name: str) -> np.ndarray:
        return _check_states(q, 2, name)

    def solve(self, q: Any, qdot: Any = None, dt: float = 0.0, jacobian: bool = True) -> SegmentSolution:
        """Closed-form forces and Jacobian of the span (no internal unknowns).

        Same results as the general one-element `TrackSegment.solve`, at a fraction of
        its cost; the span has no history, so qdot and dt do not enter (damping is 0).
        Compiled (`_fast.span_kernel`) unless ``fast`` is False; ``jacobian`` is accepted
        for API compatibility (the closed-form Jacobian costs nothing extra).
        """
        if self.fast and type(q) is np.ndarray and q.shape == (2, 3) and q.dtype == np.float64:
            status, o = _fast.span_kernel(q, *self._span_args)
            if status == _fast.OK:
                return _FastSolution.of_output(o, _SPAN_VIEWS, 0, True, 0, 0.0, _SpanState(self._serial, o))
        return self._solve_reference(q)

    def _solve_reference(self, q: Any) -> SegmentSolution:
        """`solve` in numpy (the reference of `_fast.span_kernel`; raises the input errors)."""
        q = self._check_q(q, "q")
        r0, r1 = self.radii
        tan = lower_tangent(q[0, :2], r0, q[1, :2], r1)
        n = tan.normal
        dn = np.zeros((2, 6))
        dn[:, 0:2] = -tan.dnormal_dd
        dn[:, 3:5] = tan.dnormal_dd
        dbeta = np.zeros(6)
        dbeta[0:2] = -tan.dbeta_dd
        dbeta[3:5] = tan.dbeta_dd
        db = wrap_angle(tan.beta - self.beta_ref)
        L = self.length_ref + r0 * (q[0, 2] - self.q_ref[0, 2] - db) - r1 * (q[1, 2] - self.q_ref[1, 2] - db)
        if not L > 0.0:
            raise TrackSolveError(f"{self.name}: unstretched length L = {L:.6g} m is not positive")
        dL = (r1 - r0) * dbeta
        dL[2] += r0
        dL[5] -= r1
        dDelta = (r1 - r0) * dn                   # d(B - A)/dq
        dDelta[0, 0] -= 1.0
        dDelta[1, 1] -= 1.0
        dDelta[0, 3] += 1.0
        dDelta[1, 4] += 1.0
        delta = tan.B - tan.A
        ln = tan.chord
        e = delta / ln
        lam = ln / L
        T, Tp = _kernels.tension_law(lam, self.track.EA, self.track.compression_ratio,
                                     self.track.compression_transition)
        ee = np.outer(e, e)
        ke = (Tp / L) * ee + (T / ln) * (np.eye(2) - ee)
        half_w = 0.5 * self.track.mass_per_length * self.gravity
        weight = np.array([0.0, -half_w * L])
        pull = T * e
        dpull = ke @ dDelta + np.outer(e, -Tp * lam / L * dL)
        dweight = np.outer([0.0, -half_w], dL)
        F = np.zeros((2, 3))
        J = np.zeros((2, 3, 6))
        for i, (sign, r) in enumerate(((1.0, r0), (-1.0, r1))):
            P = sign * pull + weight
            dP = sign * dpull + dweight
            F[i, :2] = P
            F[i, 2] = r * (n[0] * P[1] - n[1] * P[0])
            J[i, :2] = dP
            J[i, 2] = r * (dn[0] * P[1] + n[0] * dP[1] - dn[1] * P[0] - n[1] * dP[0])
        state = _TrialState(ctx=None, serial=self._serial, weight_force=2.0 * weight)
        return SegmentSolution(forces=F, jacobian=J.reshape(6, 6), damping=np.zeros((6, 6)),
                               nodes=np.stack([tan.A, tan.B]), s=np.array([0.0, L]), length=L,
                               tension=np.array([T]), ground_force=np.zeros(2), ground=GroundSamples.empty(),
                               converged=True, iterations=0, residual=0.0, wheel_contact_forces=np.zeros((2, 2)),
                               _state=state)

    def commit(self, sol: SegmentSolution) -> None:
        """A span has no history: nothing to commit."""
        if sol._state is None or sol._state.serial != self._serial:
            raise ValueError("commit() needs a solution of this span")
