"""Records of the track segment and span: errors, solutions, ground samples, counters and
the private per-solve and committed state (docs/theory.md Sec. 9b: the fast path's pooled,
lazily read solutions; Sec. 7, 8: what a commit keeps)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from exudyn_twt.element.mesh import NodeCoordinates, ShearField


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
    lateral: "LateralSolution | None" = field(repr=False, default=None)

    @property
    def lateral_forces(self) -> np.ndarray | None:
        """(N,) lateral ground force on each wheel along e_y [N] (`LateralSolution.forces`); None
        for a planar solve (no ``lateral_velocity``, no committed lateral shear)."""
        return None if self.lateral is None else self.lateral.forces

    @property
    def lateral_moments(self) -> np.ndarray | None:
        """(N,) roll moment of the lateral force about each wheel centre, around e_x [N m]."""
        return None if self.lateral is None else self.lateral.moments

    @property
    def lateral_damping(self) -> np.ndarray | None:
        """(N, N) d lateral_forces / d lateral_velocity [N s/m] (None without the Jacobian)."""
        return None if self.lateral is None else self.lateral.damping

    @property
    def weight_force(self) -> np.ndarray:
        """Gravity force on the segment (0, -m g L) [N]."""
        return self._state.weight_force


@dataclass
class LateralForces:
    """The lateral shear's forces on wheels and their derivatives (a segment's, in
    `LateralSolution`; a loop's, summed over its pieces, in `TrackLoop.solve`'s ``lateral``).

    Attributes
    ----------
    velocity : (N,) the lateral velocities v_y of the wheel centres the solve took [m/s].
    forces : (N,) lateral force of the ground on each wheel along e_y [N]: each ground point's
        b W tau_y split between the two wheels around its X by the lever rule (outside the end
        wheels the end pair's, extrapolated), so ``forces.sum()`` and ``forces @ X_wheels`` are the
        quadrature's force and yaw moment.
    moments : (N,) moment about each wheel centre around e_x of its share of that force, which acts
        at the ground points (below the centre): -sum (Z_point - Z_wheel) dF [N m].
    damping : (N, N) d forces / d velocity [N s/m] (slip damping; None without the Jacobian).
    jacobian : (N, 3N) d forces / d q.ravel() (in-plane wheel states).
    qdot_jacobian : (N, 3N) d forces / d qdot.ravel().
    coupling : (3N, N) d (in-plane forces).ravel() / d velocity (tau_x falls with j_y).
    """

    velocity: np.ndarray
    forces: np.ndarray
    moments: np.ndarray
    damping: np.ndarray | None
    jacobian: np.ndarray | None
    qdot_jacobian: np.ndarray | None
    coupling: np.ndarray | None


@dataclass
class LateralSolution(LateralForces):
    """Lateral shear outputs of a segment solve (docs/theory.md "Lateral shear"): the
    `LateralForces` and, at the ground samples,

    Attributes
    ----------
    shear : (n_ground,) tau_y at the ground samples [Pa] (the points of ``SegmentSolution.ground``).
    shear_displacement : (n_ground,) j_y there [m].
    """

    shear: np.ndarray
    shear_displacement: np.ndarray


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
                  residual: float, state: Any, tmin: float = math.nan, definite: int = -1) -> "_FastSolution":
        """A solution on the output array ``out`` (the dataclass constructor is kept for
        `dataclasses.replace`, which passes every field); ``tmin`` the smallest element tension
        [N] and ``definite`` the compiled stability verdict (1, 0; -1 not checked) of the solve."""
        self = cls.__new__(cls)
        d = self.__dict__
        d["_out"] = out
        d["_views"] = views          # field -> (start, stop, shape) in ``out``
        d["_npt"] = npt
        d["converged"] = True
        d["iterations"] = iterations
        d["residual"] = residual
        d["_state"] = state
        d["_tmin"] = tmin
        d["_definite"] = definite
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
    dt: float = 0.0                      # the committed step [s]
    drift: np.ndarray | None = None      # (m - 2, 2) history drift of the free nodes [m] (`_fast.history_drift`)
    start: np.ndarray | None = None      # (m, 2) the next step's predictor base: nodes moved by the drift [m]
    rate_nodes: np.ndarray | None = None  # the committed nodes, then the commit before's (damping_rate_order 2)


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
    points: "_GroundPoints | None"     # per-point data of the sensitivities (`_ground_points`)


@dataclass(slots=True)


class _Evaluation:
    """Nodal forces of one iterate with their position derivatives (`_evaluate`), and, added
    at the converged state, the derivatives at fixed node positions (`_sensitivities`).

    Blocks (2x2): ``D[k] = dP_k/dy_k``, ``U[e] = dP_e/dy_{e+1}``, ``Lo[e] = dP_{e+1}/dy_e``.
    """

    P: np.ndarray                    # (m, 2) nodal forces [N]
    D: np.ndarray                    # (m, 2, 2) [N/m]
    U: np.ndarray                    # (m - 1, 2, 2)
    Lo: np.ndarray                   # (m - 1, 2, 2)
    T: np.ndarray                    # (m - 1,) element tensions [N]
    Tp: np.ndarray                   # (m - 1,) dT/dlambda [N]
    lam: np.ndarray                  # (m - 1,) stretch
    e: np.ndarray                    # (m - 1, 2) element unit vectors
    kneg: np.ndarray | None = None   # negative geometric stiffness of compressed elements (Newton drops it)
    wheel: tuple | None = None       # wheel-contact point data (element, wheel, Fa, Fb, Ga, Gb)
    bend: tuple | None = None        # kink springs: (U2, Lo2, psi, grad) of `_kernels.bending`
    ground: "_GroundLoads | None" = None
    # derivatives at fixed node positions (`_sensitivities`)
    dPdd: np.ndarray | None = None   # (n_el, 2, 2) by the element lengths d
    dPdc: np.ndarray | None = None   # (m, 2, N, 2) by the wheel centres
    dPdq_j: np.ndarray | None = None  # (m, 2, 3N) by q through the shear displacement j
    dPdqd_j: np.ndarray | None = None  # (m, 2, 3N) by qdot through j
    C: np.ndarray | None = None      # (N, 2) radial contact forces on the wheels [N]
    dCdY: np.ndarray | None = None   # (N, 2, m, 2)
    dCdc: np.ndarray | None = None   # (N, 2, N, 2)
    dCdd: np.ndarray | None = None   # (N, 2, n_el)


@dataclass(slots=True)


class _GroundPoints:
    """Per-point data of the soil contact (`_ground_points`) that the sensitivities and the
    ground samples need; ``W`` and ``E`` are added by `_ground` after the assembly."""

    ep: np.ndarray        # element of each point
    xi: np.ndarray        # local coordinate in [0, 1]
    s: np.ndarray         # material coordinate [m]
    jslope: np.ndarray    # dj/ds of the committed shear field
    dvt: np.ndarray       # rim velocity difference B - A along the terrain tangent [m/s]
    ratio: np.ndarray     # s / L
    tt: np.ndarray        # (n, 2) unit terrain tangent
    fj: np.ndarray        # (n, 2) df/dj [N/m^2]
    p: np.ndarray         # pressure [Pa]
    tau: np.ndarray       # shear stress [Pa]
    j: np.ndarray         # shear displacement [m]
    gX: np.ndarray | None = None   # (n, 2) df/dX at fixed sinkage (soil memory)
    W: np.ndarray | None = None    # quadrature weights [m]
    E: np.ndarray | None = None    # assembly data of `_kernels.ground_assemble`
    # lateral shear only (docs/theory.md "Lateral shear"); None for the planar model
    fjy: np.ndarray | None = None   # (n, 2) df/dj_y [N/m^2] (through tau_x)
    jys: np.ndarray | None = None   # dj_y/ds of the committed lateral field
    dvy: np.ndarray | None = None   # dv_y/dX [1/s]
    jy: np.ndarray | None = None    # lateral shear displacement [m]
    tau_y: np.ndarray | None = None  # lateral shear stress [Pa]
    X: np.ndarray | None = None     # point positions [m]


@dataclass


class FastPathStats:
    """Counters of `TrackSegment.solve`: fast-path solves and fallbacks to the reference path.

    ``fallbacks`` counts the compiled solves that handed over to the reference path by
    reason (`core.compiled.FALLBACK_REASONS`): ``"geometry"`` (end wheels too close for an
    external tangent), ``"length"`` (unstretched length <= 0), ``"element"`` (an element of
    near-zero length), ``"newton"`` (neither the compiled Newton nor the compiled pseudo-time
    continuation after it converged; the reference path continues), ``"pivot"`` (a small pivot
    in the band LU), ``"condense"`` (the condensation's LU failed). ``continuations`` counts the
    compiled solves that Newton alone did not converge and the compiled continuation did
    (docs/theory.md Sec. 14)."""

    fast: int = 0
    reference: int = 0
    fallbacks: dict = field(default_factory=dict)
    continuations: int = 0         # compiled solves finished by the compiled continuation
    stability_checks: int = 0      # converged compressed states checked for stability
    saddles_left: int = 0          # ... found unstable and walked to a stable equilibrium
    saddles_kept: int = 0          # ... unstable, and the continuation found no stable one


_EMPTY_1D = np.zeros(0)
_EMPTY_NODES = np.zeros((0, 2))
_EMPTY_Q = np.zeros((0, 3))

_EMPTY_2D = np.zeros((0, 0))
_EMPTY_GROUND = GroundSamples.empty()
