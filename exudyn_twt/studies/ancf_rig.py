"""Exudyn's own flexible-track route on the two-wheel rig: ANCF cable, circle-cable contact, node ground law.

The native alternative to the super-element (docs/vs-ancf.md): the track between the
tangent points A and B of two roadwheels is a chain of Exudyn ``ObjectANCFCable2D``
elements (Bernoulli-Euler ANCF cable, cubic Hermite positions and slopes), the wheels push
on it through ``ObjectContactFrictionCircleCable2D`` with friction 0 (a radial penalty on
straight contact segments, the super-element's wheel law k_w, paper Eq. 7, once Exudyn's
per-segment stiffness is scaled by the segment length; the older ``ObjectContactCircleCable2D``
puts the same forces on the cable but, in 1.13.6, a wrong reaction on the circle when adjacent
segments are in contact: a point shared by two of them is counted twice, 40 % too much wheel
load in this rig), and the soil acts on the cable nodes through
one ``ObjectConnectorCartesianSpringDamper`` per node whose spring force is an Exudyn
*symbolic* user function (evaluated in C++, no Python call per Newton iteration): the same
Bekker pressure law with the same C1 onset blend as `exudyn_twt.terramechanics.soils.BekkerSoil`, lumped at
the nodes, ``F_i = b w_i p(delta_i) n_t`` with w_i the node's share of the unstretched length,
delta_i = z_t(X_i) - Z_i measured vertically and n_t the terrain normal (as the super-element
does at its quadrature points). With ``ground_points=g`` the same springs sit on g Gauss points
of every element instead (``MarkerBodyPosition`` on the cable, Gauss weights): the pressure is
then integrated rather than sampled, which removes most of the coarse-mesh error. Exudyn has
no native pressure-sinkage law; a Python user function would cost a Python call per soil point
and Newton iteration (about 5 times slower here).

Same rig as `exudyn_twt.studies.two_wheel` (Ma & Perkins Sec. 4.1): the cable ends are pinned
(``ObjectJointRevolute2D``) to the wheel rims at A and B, so that, as in the super-element,
the unstretched A-B length is L0 and the track beyond A and B is not modelled. Each wheel is
a ``RigidBody2D`` held by three ``CoordinateConstraint``; their reactions are the forces the
track exerts on the wheels. The vertical constraint may follow a prescribed motion.

Matching the two formulations (exact, not approximate):

- axial law: ANCF's N = EA_c (|r'| - 1 - eps_0) with r' = dr/dx, x the element parameter.
  The cable is parametrised by the unstretched arc length (``length`` = L0 / n), so
  |r'| - 1 is the engineering strain and N = EA e as in the super-element, in tension. In
  compression the ANCF cable is as stiff as in tension; the super-element's string is not
  (1e-3 EA): the rig stays in tension everywhere (checked, ``min_tension``);
- bending: the paper's string has none; the ANCF cable needs EI > 0 to keep its slope
  coordinates determined. EI = 1e-2 N m^2 by default: its boundary layer sqrt(EI / T) is
  3 mm in the hanging case (T = 1.3 kN) and 0.2 mm pressed (T = 257 kN);
- mass per length, gravity (``LoadMassProportional``), wheel contact stiffness [N/m^2],
  soil, terrain, width, L0: the same numbers.

Static states are reached as in `exudyn_twt.studies.two_wheel`: by continuation in the track length
(here through the ANCF reference strain eps_0, from a taut start to eps_0 = 0) at the final
wheel positions; each step is one ``SolveStatic`` that starts from the previous solution.
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

import exudyn as exu
from exudyn.itemInterface import (
    CartesianSpringDamper, CoordinateConstraint, LoadMassProportional, MarkerBodyCable2DShape, MarkerBodyMass,
    MarkerBodyPosition, MarkerBodyRigid, MarkerNodeCoordinate, MarkerNodePosition, NodeGenericData,
    NodePoint2DSlope1, NodePointGround, NodeRigidBody2D, ObjectANCFCable2D, ObjectContactFrictionCircleCable2D,
    ObjectGround, ObjectJointRevolute2D, RigidBody2D, SensorObject,
)
from exudyn.utilities import CreateSymbolicUserFunction

from exudyn_twt.studies import two_wheel
from exudyn_twt.terramechanics.soils import BekkerSoil
from exudyn_twt.terramechanics.soils import get as soils_get
from exudyn_twt.terramechanics.terrain import Terrain

__all__ = ["AncfRigParameters", "AncfTwoWheelRig", "AncfStaticResult", "AncfSolveError", "SegmentTwoWheelRig",
           "implicit_settings", "normal_only", "solve_segment_pressed"]

esym = exu.symbolic


class AncfSolveError(RuntimeError):
    """An Exudyn solve of the ANCF rig did not converge."""


@dataclass(frozen=True)
class AncfRigParameters:
    """Geometry and properties of the two-wheel rig (defaults: `exudyn_twt.studies.two_wheel`).

    Parameters
    ----------
    radius : float
        Roadwheel radius r [m].
    span : float
        Wheel centre distance [m] (equal radii: the A-B chord).
    length : float
        Unstretched A-B track length L0 [m].
    EA : float
        Axial stiffness [N].
    mass_per_length : float
        Mass per unstretched length [kg/m].
    width : float
        Contact width b [m] of the soil law.
    wheel_contact_stiffness : float
        Radial wheel-track penalty stiffness k_w [N/m^2] (force per track length per metre of
        penetration).
    bending_stiffness : float
        ANCF bending stiffness EI [N m^2] (> 0, small: the super-element's string has none).
    gravity : float
        Gravitational acceleration along -Z [m/s^2].
    wheel_mass, wheel_inertia : float
        Wheel body mass [kg] and inertia [kg m^2] (only felt under prescribed motion).
    """

    radius: float = two_wheel.RADIUS
    span: float = two_wheel.SPAN
    length: float = two_wheel.LENGTH
    EA: float = two_wheel.EA
    mass_per_length: float = two_wheel.MASS
    width: float = two_wheel.WIDTH
    wheel_contact_stiffness: float = two_wheel.K_WHEEL
    bending_stiffness: float = 1e-2
    gravity: float = 9.81
    wheel_mass: float = 1.0
    wheel_inertia: float = 0.05

    def __post_init__(self) -> None:
        for name in ("radius", "span", "length", "EA", "mass_per_length", "width", "wheel_contact_stiffness",
                     "bending_stiffness", "wheel_mass", "wheel_inertia"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0.0:
                raise ValueError(f"AncfRigParameters: {name} must be a positive finite number, got {v!r}")
        if not (isinstance(self.gravity, (int, float)) and math.isfinite(self.gravity) and self.gravity >= 0.0):
            raise ValueError(f"AncfRigParameters: gravity must be >= 0 m/s^2, got {self.gravity!r}")
        if self.span <= 2.0 * self.radius:
            raise ValueError(f"AncfRigParameters: the wheels overlap: span {self.span!r} m <= 2 r = "
                             f"{2 * self.radius!r} m")


@dataclass
class AncfStaticResult:
    """A static state of the ANCF rig (forces in N, lengths in m).

    ``forces`` (2, 3): F_X, F_Z, M by the track on each wheel (M about the wheel centre);
    ``tension``: the largest axial force (at the element mid-points);
    ``min_tension``: the smallest one; ``nodes`` (n+1, 2) node positions;
    ``mid_span_sag``: the middle node below the A-B chord; ``max_sinkage``: the largest node
    sinkage; ``ground_force`` (2,): the soil's resultant on the track;
    ``steps``: continuation steps; ``newton_iterations``: Newton iterations in all steps.
    """

    elements: int
    forces: np.ndarray
    tension: float
    min_tension: float
    nodes: np.ndarray
    mid_span_sag: float
    max_sinkage: float
    ground_force: np.ndarray
    steps: int
    newton_iterations: int
    extra: dict = field(default_factory=dict)


def _bekker_symbolic(delta, soil: BekkerSoil, width: float):
    """The soil's pressure p(delta) [Pa] as an Exudyn symbolic expression: the power law with its
    C1 onset quadratic, with the constants of the compiled law (`soils.BekkerSoil.compiled_law`,
    `exudyn_twt.terramechanics._soil_laws.power_pressure`). Exudyn's C++ user function cannot call the compiled
    law; tests/test_ancf_rig.py checks that the two agree."""
    _, slab = soil.compiled_law(width)
    k, n, d0, a, c2 = (float(v) for v in slab)
    pos = esym.max(delta, 0.0)
    if n < 1.0:
        # the power branch is evaluated on max(delta, d0) so that it stays finite where it is unused
        return esym.IfThenElse(pos < d0, pos * (a + c2 * pos), k * esym.pow(esym.max(pos, d0), n))
    return k * esym.pow(pos, n)


def _terrain_symbolic(X, terrain: Terrain):
    """(height z_t(X), slope dz_t/dX) of a piecewise-linear Terrain as symbolic expressions."""
    xs = np.asarray(terrain.x, float)
    slope = np.asarray(terrain.piece_slope, float)
    inter = np.asarray(terrain.piece_intercept, float)
    # pieces 0..K; piece i holds for x[i-1] <= X < x[i]; nest from the right
    z = esym.Real(float(inter[-1])) + float(slope[-1]) * X
    s = esym.Real(float(slope[-1])) + 0.0 * X
    for i in range(len(xs) - 1, -1, -1):
        zi = esym.Real(float(inter[i])) + float(slope[i]) * X
        si = esym.Real(float(slope[i])) + 0.0 * X
        z = esym.IfThenElse(X < float(xs[i]), zi, z)
        s = esym.IfThenElse(X < float(xs[i]), si, s)
    return z, s


class AncfTwoWheelRig:
    """The two-wheel rig built from Exudyn's own items (see the module docstring).

    Parameters
    ----------
    elements : int
        Number of ANCF cable elements between A and B (>= 2).
    wheel_bottom : float
        Height of the wheel bottoms [m] (the flat ground is Z = 0; the rig of
        `exudyn_twt.studies.two_wheel`: +0.35 hanging, -0.04 pressed).
    soil : BekkerSoil or None
        Soil law; None: no ground (hanging track).
    terrain : Terrain or None
        Terrain profile (default: the two-wheel rig's trapezoid bump).
    params : AncfRigParameters
        Geometry and properties.
    contact_segments : int
        ``numberOfContactSegments`` per element of the circle-cable contacts.
    contact_reach : float or None
        Circle-cable contacts are created only for the elements within this distance [m] of
        a wheel centre in the first guess (default 1.5 r; the track wraps about 35 degrees
        of the rim here). Results check that no other element enters a wheel.
    wheel_motion : callable or None
        ``wheel_motion(t) -> dZ`` [m]: prescribed vertical displacement of both wheels from
        ``wheel_bottom`` (Python ``offsetUserFunction`` of the vertical constraints); None: fixed.
    symbolic : bool
        Ground law as an Exudyn symbolic user function (C++); False: a Python user function
        (the same law; slow, kept as a cross-check).
    ground_points : int
        0 (default): the soil law acts on the nodes, each with its share of the unstretched
        length. g > 0: on g Gauss-Legendre points of every element (``MarkerBodyPosition``
        on the cable), weighted by the Gauss weights: the pressure is integrated, not sampled.
    """

    def __init__(self, elements: int, wheel_bottom: float, *, soil: BekkerSoil | None = None,
                 terrain: Terrain | None = None, params: AncfRigParameters | None = None,
                 contact_segments: int = 8, contact_reach: float | None = None, wheel_motion=None,
                 symbolic: bool = True, ground_points: int = 0):
        if isinstance(elements, bool) or not isinstance(elements, (int, np.integer)) or elements < 2:
            raise ValueError(f"AncfTwoWheelRig: elements must be an integer >= 2, got {elements!r}")
        if isinstance(contact_segments, bool) or not isinstance(contact_segments, (int, np.integer)) \
                or contact_segments < 1:
            raise ValueError(f"AncfTwoWheelRig: contact_segments must be an integer >= 1, got {contact_segments!r}")
        if not (isinstance(wheel_bottom, (int, float)) and math.isfinite(wheel_bottom)):
            raise ValueError(f"AncfTwoWheelRig: wheel_bottom must be a finite height in m, got {wheel_bottom!r}")
        if isinstance(ground_points, bool) or not isinstance(ground_points, (int, np.integer)) or ground_points < 0:
            raise ValueError(f"AncfTwoWheelRig: ground_points must be an integer >= 0, got {ground_points!r}")
        if soil is not None and not hasattr(soil, "compiled_law"):
            raise ValueError(f"AncfTwoWheelRig: soil must be a BekkerSoil, a ReeceSoil or None, got "
                             f"{type(soil).__name__}")
        if soil is not None and getattr(soil, "vertical_damping", 0.0):
            raise ValueError(f"AncfTwoWheelRig: the ANCF rig's ground law has no vertical damping; soil "
                             f"{soil.name!r} has vertical_damping = {soil.vertical_damping!r} Pa s/m "
                             f"(use normal_only(soil), or a soil with vertical_damping=0)")
        if wheel_motion is not None and not callable(wheel_motion):
            raise ValueError("AncfTwoWheelRig: wheel_motion must be callable t -> dZ [m] or None")
        self.params = p = params if params is not None else AncfRigParameters()
        self.elements = int(elements)
        self.contact_segments = int(contact_segments)
        self.contact_reach = 1.5 * p.radius if contact_reach is None else float(contact_reach)
        self.wheel_bottom = float(wheel_bottom)
        self.soil = soil
        self.terrain = terrain if terrain is not None else (two_wheel.terrain() if soil is not None else None)
        self.wheel_motion = wheel_motion
        self.symbolic = bool(symbolic)
        self.ground_points = int(ground_points)
        self.SC = exu.SystemContainer()
        self.mbs = self.SC.AddSystem()
        self._build()

    # ------------------------------------------------------------------ model
    @property
    def wheel_centres(self) -> np.ndarray:
        """(2, 2) wheel centres (X, Z) [m] at the reference state."""
        z = self.wheel_bottom + self.params.radius
        return np.array([[0.0, z], [self.params.span, z]])

    def initial_shape(self) -> tuple[np.ndarray, np.ndarray]:
        """First guess (nodes (n+1, 2), unit slopes (n+1, 2)): a parabola of length L0 hanging
        from A to B, or, with a soil, the straight chord (the taut start of the continuation)."""
        p, n = self.params, self.elements
        A = self.wheel_centres[0] - [0.0, p.radius]
        B = self.wheel_centres[1] - [0.0, p.radius]
        c = B[0] - A[0]
        u = np.linspace(0.0, 1.0, n + 1)
        if self.soil is None:
            # parabola z = -4 f u (1 - u) with arc length L0
            def arc(f):
                xx = np.linspace(0.0, 1.0, 2001)
                dz = -4.0 * f * (1.0 - 2.0 * xx) / c
                return np.trapezoid(np.sqrt(1.0 + dz * dz), xx) * c
            lo, hi = 0.0, 0.5 * p.length
            for _ in range(80):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if arc(mid) < p.length else (lo, mid)
            f = 0.5 * (lo + hi)
            # nodes at equal arc length
            xx = np.linspace(0.0, 1.0, 4001)
            zz = -4.0 * f * xx * (1.0 - xx)
            seg = np.hypot(np.diff(xx) * c, np.diff(zz))
            sarc = np.concatenate(([0.0], np.cumsum(seg)))
            xn = np.interp(u * sarc[-1], sarc, xx)
            nodes = np.column_stack([A[0] + c * xn, A[1] - 4.0 * f * xn * (1.0 - xn)])
            t = np.column_stack([np.full(n + 1, c), -4.0 * f * (1.0 - 2.0 * xn)])
            # slopes stretched by the parabola's tension estimate H = w L0 c / (8 f): a string at
            # zero tension has no transverse stiffness but EI, and Newton's first step explodes
            stretch = 1.0 + p.mass_per_length * p.gravity * p.length * c / (8.0 * f) / p.EA
            t /= np.linalg.norm(t, axis=1)[:, None]
            return nodes, t * stretch
        else:
            nodes = A + np.outer(u, B - A)
            t = np.tile(B - A, (n + 1, 1))
        t /= np.linalg.norm(t, axis=1)[:, None]
        return nodes, t

    def _build(self) -> None:
        mbs, p, n = self.mbs, self.params, self.elements
        h = p.length / n
        ground = mbs.AddObject(ObjectGround())
        m_ground = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground))
        n_ground = mbs.AddNode(NodePointGround())
        m_ground_coord = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=0))

        # wheels, held by coordinate constraints (their reactions = the track's forces)
        self.wheel_bodies, self.wheel_nodes, self.wheel_constraints = [], [], []
        for i, (xc, zc) in enumerate(self.wheel_centres):
            nd = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[float(xc), float(zc), 0.0]))
            body = mbs.AddObject(RigidBody2D(nodeNumber=nd, mass=p.wheel_mass,
                                             inertia=p.wheel_inertia))
            cons = []
            for j in range(3):
                mc = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nd, coordinate=j))
                kw = {}
                if j == 1 and self.wheel_motion is not None:
                    motion = self.wheel_motion
                    kw["offsetUserFunction"] = lambda mbs_, t, itemNumber, lOffset, _m=motion: float(_m(t))
                cons.append(mbs.AddObject(CoordinateConstraint(markerNumbers=[m_ground_coord, mc], **kw)))
            self.wheel_bodies.append(body)
            self.wheel_nodes.append(nd)
            self.wheel_constraints.append(cons)

        # the cable: nodes along the first guess, unstretched arc-length parametrisation
        nodes, slopes = self.initial_shape()
        self.cable_nodes = [mbs.AddNode(NodePoint2DSlope1(referenceCoordinates=[*nodes[k], *slopes[k]]))
                            for k in range(n + 1)]
        self.cables = []
        for e in range(n):
            self.cables.append(mbs.AddObject(ObjectANCFCable2D(
                nodeNumbers=[self.cable_nodes[e], self.cable_nodes[e + 1]], length=h,
                massPerLength=p.mass_per_length, axialStiffness=p.EA,
                bendingStiffness=p.bending_stiffness)))
        if p.gravity > 0.0:
            for c in self.cables:
                mm = mbs.AddMarker(MarkerBodyMass(bodyNumber=c))
                mbs.AddLoad(LoadMassProportional(markerNumber=mm, loadVector=[0.0, -p.gravity, 0.0]))

        # ends pinned to the rims at A and B
        for k, body in ((0, self.wheel_bodies[0]), (n, self.wheel_bodies[1])):
            m_rim = mbs.AddMarker(MarkerBodyPosition(bodyNumber=body, localPosition=[0.0, -p.radius, 0.0]))
            m_end = mbs.AddMarker(MarkerNodePosition(nodeNumber=self.cable_nodes[k]))
            mbs.AddObject(ObjectJointRevolute2D(markerNumbers=[m_rim, m_end]))

        # circle-cable contacts near each wheel
        self.contacts = []
        self._uncovered: list[list[int]] = []     # per wheel: elements without a contact item
        ns = self.contact_segments
        for body, centre in zip(self.wheel_bodies, self.wheel_centres):
            m_circle = mbs.AddMarker(MarkerBodyRigid(bodyNumber=body))
            self._uncovered.append([])
            for e, c in enumerate(self.cables):
                mid = 0.5 * (nodes[e] + nodes[e + 1])
                if np.hypot(*(mid - centre)) > self.contact_reach + 0.5 * h:
                    self._uncovered[-1].append(e)
                    continue
                m_shape = mbs.AddMarker(MarkerBodyCable2DShape(bodyNumber=c, numberOfSegments=ns))
                # data: per segment the gap (0.1: open), the friction state (-2: undefined), the
                # last sticking position
                gap = mbs.AddNode(NodeGenericData(initialCoordinates=[0.1] * ns + [-2.0] * ns + [0.0] * ns,
                                                  numberOfDataCoordinates=3 * ns))
                # Exudyn's contact stiffness is per contact segment (force = k gap, not k gap times
                # the segment length): k_w [N/m^2] times the segment's unstretched length
                self.contacts.append(mbs.AddObject(ObjectContactFrictionCircleCable2D(
                    markerNumbers=[m_circle, m_shape], nodeNumber=gap, numberOfContactSegments=ns,
                    contactStiffness=p.wheel_contact_stiffness * h / ns, circleRadius=p.radius,
                    frictionCoefficient=0.0, useSegmentNormals=True)))

        # soil on the nodes (lumped) or on Gauss points of every element
        self.ground_springs = []
        self._ground_points: list[tuple[int, float]] = []     # (cable, local x) or (-1 - node, 0)
        self._symbolic_functions: list = []
        if self.soil is not None:
            if self.ground_points == 0:
                for k, nd in enumerate(self.cable_nodes):
                    share = (0.5 if k in (0, n) else 1.0) * h * p.width
                    self._add_ground_spring(m_ground, mbs.AddMarker(MarkerNodePosition(nodeNumber=nd)), share)
                    self._ground_points.append((-1 - k, 0.0))
            else:
                xi, wi = np.polynomial.legendre.leggauss(self.ground_points)
                for c in self.cables:
                    for x, w in zip(0.5 * h * (xi + 1.0), 0.5 * h * wi):
                        m = mbs.AddMarker(MarkerBodyPosition(bodyNumber=c, localPosition=[float(x), 0.0, 0.0]))
                        self._add_ground_spring(m_ground, m, float(w) * p.width)
                        self._ground_points.append((int(c), float(x)))
        # reactions of both wheels [[X0, Z0], [X1, Z1]] every step (added before Assemble: a later
        # Assemble would reset the state to the first guess)
        self.force_sensors = [[mbs.AddSensor(SensorObject(objectNumber=c, storeInternal=True,
                                                          outputVariableType=exu.OutputVariableType.Force))
                               for c in cons[:2]] for cons in self.wheel_constraints]
        mbs.Assemble()

    def _add_ground_spring(self, m_ground, m_point, share: float) -> None:
        mbs = self.mbs
        csd = mbs.AddObject(CartesianSpringDamper(markerNumbers=[m_ground, m_point], stiffness=[0.0, 0.0, 0.0],
                                                  damping=[0.0, 0.0, 0.0]))
        uf = self._ground_function(share)
        if self.symbolic:
            uf = CreateSymbolicUserFunction(mbs, uf, "springForceUserFunction", csd)
            self._symbolic_functions.append(uf)     # keep the expression trees alive
        mbs.SetObjectParameter(csd, "springForceUserFunction", uf)
        self.ground_springs.append(csd)

    def _ground_function(self, share: float):
        """Spring-force user function of one node: the connector force is minus the soil's
        force on the node, ``-share p(delta) n_t`` (share = b w_i [m^2])."""
        soil, terrain, width = self.soil, self.terrain, self.params.width
        if self.symbolic:
            def uf(mbs, t, itemNumber, u, v, k, d, offset):
                X, Z = u[0], u[1]
                zt, s = _terrain_symbolic(X, terrain)
                p = _bekker_symbolic(zt - Z, soil, width)
                scale = -share * p / esym.sqrt(1.0 + s * s)
                return [-(s * scale), scale, 0.0 * X]
            return uf

        def uf_py(mbs, t, itemNumber, u, v, k, d, offset):
            X, Z = float(u[0]), float(u[1])
            zt = float(terrain.height(X))
            s = float(terrain.slope(X))
            pr = float(soil.pressure(np.array([zt - Z]), width)[0][0])
            scale = -share * pr / math.sqrt(1.0 + s * s)
            return [-s * scale, scale, 0.0]
        return uf_py

    # ------------------------------------------------------------------ outputs
    def wheel_forces(self) -> np.ndarray:
        """(2, 3) F_X, F_Z, M [N, N m] exerted by the track on each wheel (current state).

        The constraint reactions hold the wheel: at rest they balance the track's force, and
        Exudyn's ``CoordinateConstraint`` output ``Force`` (the Lagrange multiplier) equals minus
        the force the track exerts (checked on the hanging track: F_X = +H, F_Z = -w L0 / 2 on the
        first wheel, as the super-element reports). Under prescribed motion the wheel's own
        inertia (``wheel_mass`` times the prescribed acceleration) is included."""
        out = np.zeros((2, 3))
        for i, cons in enumerate(self.wheel_constraints):
            for j, c in enumerate(cons):
                out[i, j] = -float(np.ravel(self.mbs.GetObjectOutput(c, exu.OutputVariableType.Force))[0])
        return out

    def node_positions(self) -> np.ndarray:
        """(n+1, 2) cable node positions [m] (current configuration)."""
        return np.array([np.asarray(self.mbs.GetNodeOutput(nd, exu.OutputVariableType.Position))[:2]
                         for nd in self.cable_nodes])

    def axial_forces(self) -> np.ndarray:
        """Axial force [N] at the mid-point of every element, (n,).

        At the mid-point: the element's axial force from its cubic interpolation oscillates
        towards the element ends (Exudyn's documentation of ``ForceLocal`` warns about this)."""
        L = self.params.length / self.elements
        return np.array([float(np.ravel(self.mbs.GetObjectOutputBody(
            c, exu.OutputVariableType.ForceLocal, localPosition=[0.5 * L, 0.0, 0.0]))[0]) for c in self.cables])

    def ground_force(self) -> np.ndarray:
        """Resultant (F_X, F_Z) [N] of the soil on the track (current state)."""
        f = np.zeros(2)
        for c in self.ground_springs:
            f -= np.ravel(self.mbs.GetObjectOutput(c, exu.OutputVariableType.Force))[:2]
        return f

    def ground_point_positions(self) -> np.ndarray:
        """(k, 2) positions [m] of the points that carry the soil law (nodes or Gauss points)."""
        nodes = self.node_positions()
        out = np.zeros((len(self._ground_points), 2))
        for i, (c, x) in enumerate(self._ground_points):
            if c < 0:
                out[i] = nodes[-1 - c]
            else:
                out[i] = np.asarray(self.mbs.GetObjectOutputBody(c, exu.OutputVariableType.Position,
                                                                 localPosition=[x, 0.0, 0.0]))[:2]
        return out

    def sinkages(self) -> np.ndarray:
        """Sinkages delta = z_t(X) - Z [m] at the soil points (nodes or Gauss points; empty without soil)."""
        pts = self.ground_point_positions()
        if self.terrain is None or not len(pts):
            return np.zeros(0)
        return np.asarray(self.terrain.height(pts[:, 0]), float) - pts[:, 1]

    def check_contact_coverage(self) -> None:
        """Raise AncfSolveError if a node of an element without a contact item for a wheel lies
        inside that wheel (the contacts exist only within ``contact_reach``)."""
        nodes = self.node_positions()
        for w, elements in enumerate(self._uncovered):
            centre = np.asarray(self.mbs.GetNodeOutput(self.wheel_nodes[w], exu.OutputVariableType.Position))[:2]
            for e in elements:
                d = np.hypot(*(nodes[e:e + 2] - centre).T)
                if np.any(d < self.params.radius):
                    raise AncfSolveError(f"ANCF rig ({self.elements} elements): element {e} enters wheel {w} "
                                         f"but has no contact item; increase contact_reach "
                                         f"(now {self.contact_reach:g} m)")

    def result(self, steps: int = 0, newton_iterations: int = 0) -> AncfStaticResult:
        """The current state as an :class:`AncfStaticResult` (after checking the contact coverage)."""
        self.check_contact_coverage()
        nodes = self.node_positions()
        ax = self.axial_forces()
        m = self.elements // 2
        A, B = nodes[0], nodes[-1]
        if self.elements % 2 == 0:
            pm = nodes[m]
        else:
            pm = 0.5 * (nodes[m] + nodes[m + 1])
        zc = A[1] + (B[1] - A[1]) * (pm[0] - A[0]) / (B[0] - A[0])
        return AncfStaticResult(elements=self.elements, forces=self.wheel_forces(), tension=float(ax.max()),
                                min_tension=float(ax.min()), nodes=nodes, mid_span_sag=float(zc - pm[1]),
                                max_sinkage=float(max(self.sinkages().max(initial=0.0), 0.0)),
                                ground_force=self.ground_force(),
                                steps=steps, newton_iterations=newton_iterations)

    # ------------------------------------------------------------------ solves
    def static_settings(self) -> exu.SimulationSettings:
        """Static solver settings: sparse LU, full Newton, discontinuous (contact) iterations."""
        ss = exu.SimulationSettings()
        ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
        ss.solution.file.write = False
        ss.solution.sensors.writePeriod = 1e10
        st = ss.staticSolver
        st.numberOfLoadSteps = 1
        st.newton.relativeTolerance = 1e-10
        st.newton.absoluteTolerance = 1e-6
        st.newton.maxIterations = 50
        st.discontinuous.maxIterations = 50
        st.verboseMode = 0
        return ss

    def _set_reference_strain(self, eps0: float) -> None:
        for c in self.cables:
            self.mbs.SetObjectParameter(c, "referenceAxialStrain", float(eps0))

    def _solve_static_once(self, ss) -> int:
        ok = self.mbs.SolveStatic(ss, updateInitialValues=True)
        if not ok:
            raise AncfSolveError(f"ANCF rig ({self.elements} elements): SolveStatic did not converge")
        try:
            return int(self.mbs.sys["staticSolver"].it.newtonStepsCount)
        except Exception:
            return 0

    def solve_static(self, *, slack: float = 0.08, steps: int = 40) -> AncfStaticResult:
        """Static equilibrium at the current wheel positions.

        Hanging (no soil): one solve from the parabola. With soil: continuation in the
        reference strain eps_0 = -slack / L0 ... 0 in ``steps`` solves (a track shorter by
        ``slack`` starts taut across the bump, as in `exudyn_twt.studies.two_wheel.solve_pressed`).

        Raises
        ------
        AncfSolveError
            A static solve did not converge.
        """
        ss = self.static_settings()
        its = 0
        if self.soil is None:
            its += self._solve_static_once(ss)
            return self.result(1, its)
        path = np.linspace(-slack / self.params.length, 0.0, steps + 1)
        for eps0 in path:
            self._set_reference_strain(eps0)
            its += self._solve_static_once(ss)
        return self.result(len(path), its)

    def dynamic_settings(self, end_time: float, step: float, *, modified_newton: bool = True,
                         spectral_radius: float = 0.8) -> exu.SimulationSettings:
        """Implicit generalized-alpha settings with fixed steps: sparse LU, (modified) Newton,
        discontinuous iterations for the contacts' active sets."""
        return implicit_settings(end_time, step, modified_newton=modified_newton, spectral_radius=spectral_radius)

    def simulate(self, end_time: float, step: float, **settings) -> tuple[np.ndarray, np.ndarray, float]:
        """Run ``SolveDynamic`` (generalized alpha) from the current state.

        Returns
        -------
        (time (k,), forces (k, 2, 2) F_X, F_Z by the track on each wheel, process time [s])

        Raises
        ------
        AncfSolveError
            The solver stopped, or at the end an element without a contact item enters a wheel.
        """
        ss = self.dynamic_settings(end_time, step, **settings)
        t0 = time.process_time()
        try:
            self.mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
        except Exception as exc:
            raise AncfSolveError(f"ANCF rig ({self.elements} elements): SolveDynamic failed at step "
                                 f"{step:g} s: {str(exc).splitlines()[0]}") from exc
        cpu = time.process_time() - t0
        self.check_contact_coverage()
        data = [[self.mbs.GetSensorStoredData(s) for s in pair] for pair in self.force_sensors]
        t = data[0][0][:, 0]
        # the stored sensor value of a CoordinateConstraint's Force is the track's force on the
        # wheel (checked: at t = 0 it equals wheel_forces() of the static state)
        forces = np.stack([np.stack([d[:, 1] for d in pair], axis=1) for pair in data], axis=1)
        return t, forces, cpu


def implicit_settings(end_time: float, step: float, *, modified_newton: bool = True,
                      spectral_radius: float = 0.8) -> exu.SimulationSettings:
    """Exudyn settings for a fixed-step generalized-alpha run (no solution file, sensors every step).

    Parameters
    ----------
    end_time, step : float
        Simulated time and step size [s] (> 0).
    modified_newton : bool
        Re-use the Jacobian across iterations and steps until convergence slows.
    spectral_radius : float
        Generalized-alpha spectral radius at infinite frequency (numerical damping of the
        stiff axial and contact modes).
    """
    if not (math.isfinite(end_time) and end_time > 0.0 and math.isfinite(step) and 0.0 < step <= end_time):
        raise ValueError(f"implicit_settings: need 0 < step <= end_time, got step={step!r}, end_time={end_time!r}")
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = step
    ti = ss.timeIntegration
    ti.endTime = end_time
    ti.numberOfSteps = int(round(end_time / step))
    ti.adaptiveStep = False
    ti.verboseMode = 0
    ti.newton.useModifiedNewton = bool(modified_newton)
    ti.newton.relativeTolerance = 1e-8
    ti.newton.absoluteTolerance = 1e-6
    ti.newton.maxIterations = 25
    ti.discontinuous.maxIterations = 10
    ti.generalizedAlpha.spectralRadius = float(spectral_radius)
    ti.generalizedAlpha.computeInitialAccelerations = True
    return ss


class SegmentTwoWheelRig:
    """The same rig with the super-element: `exudyn_twt.studies.two_wheel`'s pressed band segment
    registered with `exudyn_twt.adapter.exudyn.add_track_segment` over two wheel bodies held (and moved)
    exactly as in :class:`AncfTwoWheelRig`.

    Parameters
    ----------
    elements : int
        Band elements of the segment.
    wheel_motion : callable or None
        ``wheel_motion(t) -> dZ`` [m] from the pressed position (both wheels), or None.
    params : AncfRigParameters
        Only ``wheel_mass`` and ``wheel_inertia`` are used (the track is two_wheel's).
    """

    def __init__(self, elements: int, *, soil: BekkerSoil | None = None, wheel_motion=None,
                 params: AncfRigParameters | None = None, slack: float = 0.08, steps: int = 40,
                 terrain: Terrain | None = None):
        from exudyn_twt.adapter.exudyn import add_track_segment
        if wheel_motion is not None and not callable(wheel_motion):
            raise ValueError("SegmentTwoWheelRig: wheel_motion must be callable t -> dZ [m] or None")
        p = params if params is not None else AncfRigParameters()
        self.elements = int(elements)
        self.segment, q, self.static_solution = solve_segment_pressed(self.elements, soil, slack=slack, steps=steps,
                                                                                 terrain=terrain)
        self.SC = exu.SystemContainer()
        self.mbs = mbs = self.SC.AddSystem()
        n_ground = mbs.AddNode(NodePointGround())
        m_ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=0))
        self.wheel_nodes, self.wheel_constraints = [], []
        for qi in q:
            nd = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[float(v) for v in qi]))
            mbs.AddObject(RigidBody2D(nodeNumber=nd, mass=p.wheel_mass, inertia=p.wheel_inertia))
            cons = []
            for j in range(3):
                mc = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nd, coordinate=j))
                kw = {}
                if j == 1 and wheel_motion is not None:
                    kw["offsetUserFunction"] = lambda mbs_, t, itemNumber, lOffset, _m=wheel_motion: float(_m(t))
                cons.append(mbs.AddObject(CoordinateConstraint(markerNumbers=[m_ground, mc], **kw)))
            self.wheel_nodes.append(nd)
            self.wheel_constraints.append(cons)
        self.handle = add_track_segment(mbs, self.segment, self.wheel_nodes, graphics=False, record_interval=1e10)
        self.force_sensors = [[mbs.AddSensor(SensorObject(objectNumber=c, storeInternal=True,
                                                          outputVariableType=exu.OutputVariableType.Force))
                               for c in cons[:2]] for cons in self.wheel_constraints]
        mbs.Assemble()

    def simulate(self, end_time: float, step: float, *, modified_newton: bool = False,
                 spectral_radius: float = 0.8) -> tuple[np.ndarray, np.ndarray, float]:
        """As :meth:`AncfTwoWheelRig.simulate`; default full Newton (the adapter's analytic
        Jacobian, as in examples/add_segment_to_model.py)."""
        ss = implicit_settings(end_time, step, modified_newton=modified_newton, spectral_radius=spectral_radius)
        t0 = time.process_time()
        self.mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
        cpu = time.process_time() - t0
        data = [[self.mbs.GetSensorStoredData(s) for s in pair] for pair in self.force_sensors]
        t = data[0][0][:, 0]
        forces = np.stack([np.stack([d[:, 1] for d in pair], axis=1) for pair in data], axis=1)
        return t, forces, cpu


def normal_only(soil: BekkerSoil) -> BekkerSoil:
    """``soil`` without shear (cohesion 0, friction angle 0) and without its vertical damping:
    the pressure law both rigs share.

    The node ground law of the ANCF rig carries no shear and no rate term; the super-element
    shears the soil where the track moves along it (with the wheels moving vertically: on the
    bump's ramps) and damps it where it sinks (docs/theory.md Sec. 17). Reece's law is refused:
    its pressure depends on the cohesion.
    """
    if not isinstance(soil, BekkerSoil):
        raise ValueError(f"normal_only: {soil.name!r} is a {type(soil).__name__}, whose pressure depends on the "
                         f"cohesion; only a BekkerSoil can drop its shear this way")
    return dataclasses.replace(soil, cohesion=0.0, friction_angle=0.0, vertical_damping=0.0,
                               name=f"{soil.name}, normal law only")


def solve_segment_pressed(elements: int, soil: BekkerSoil | None = None, *, slack: float = 0.08,
                          steps: int = 40, terrain: Terrain | None = None):
    """`exudyn_twt.studies.two_wheel.solve_pressed` for a band of ``elements`` with a given soil (None:
    the rig's LETE sand) and terrain (None: the rig's bump): (segment, q, solution),
    continuation in the track length."""
    from exudyn_twt.element.segment import TrackSegment
    from exudyn_twt.element.track import Track, Wheel
    if soil is None and terrain is None:
        return two_wheel.solve_pressed(None, elements, slack=slack, steps=steps)
    soil = soil if soil is not None else soils_get(two_wheel.SOIL)
    terrain = terrain if terrain is not None else two_wheel.terrain()
    q = two_wheel.wheel_states("pressed")
    track = Track(EA=two_wheel.EA, mass_per_length=two_wheel.MASS, width=two_wheel.WIDTH, pitch=None,
                  bending_stiffness=0.0, pin_stiffness=0.0)
    wheels = [Wheel(two_wheel.RADIUS, two_wheel.K_WHEEL), Wheel(two_wheel.RADIUS, two_wheel.K_WHEEL)]
    seg = TrackSegment(wheels, track, q, soil=soil, terrain=terrain, elements=elements,
                       length=two_wheel.LENGTH, max_iterations=200, name=f"two-wheel pressed (band, {elements})")
    q = q.copy()
    sol = None
    for f in np.linspace(1.0, 0.0, steps + 1):
        q[0, 2] = -f * slack / two_wheel.RADIUS
        sol = seg.solve(q)
        seg.commit(sol)
    return seg, q, sol
