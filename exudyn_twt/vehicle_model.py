"""Full-vehicle Exudyn model: hull, road arms, roadwheels, idler, sprocket, rollers, track loop.

``build_vehicle_model(vehicle, course, soil)`` turns a validated vehicle description
(:func:`exudyn_twt.vehicle.load_vehicle`), a terrain and a soil into an Exudyn
``MainSystem`` (pitch plane, both sides lumped, X forward, Z up, phi CCW):

- hull: ``NodeRigidBody2D`` + ``ObjectRigidBody2D`` at its CoM;
- 7 road arms (rigid bodies, CoM at mid-length) on ``RevoluteJoint2D`` pivots on the
  hull; 7 roadwheels on ``RevoluteJoint2D`` joints at the arm ends;
- torsion bar + rotary damper + bump stops of each arm: one native
  ``CoordinateSpringDamperExt`` between the rotation coordinates of hull and arm
  (``RoadArm.spring_torque + stop_torque - c dtheta``: offset = preload / rate, linear
  limit stops; no Python callback);
- idler wheel on a carriage that slides along the adjuster direction on a
  ``JointPrismatic2D`` (rotation locked); the adjuster is a ``ConnectorSpringDamper``
  from a hull point 1 m behind the idler, compressed by its preload at rest;
- sprocket and 2 support rollers on revolute joints on the hull;
- the ground run: a 7-wheel :class:`~exudyn_twt.segment.TrackSegment` (rear to front)
  and the five free :class:`~exudyn_twt.segment.TrackSpan` (front roadwheel -> idler ->
  roller 1 -> roller 2 -> sprocket -> rear roadwheel), registered together as one
  Exudyn item with :func:`exudyn_twt.exudyn.add_track_loop`; every piece gets the static tension of
  the adjuster preload (``vehicle.static_track_tension()``) as pretension at the
  initial configuration, so the loop starts closed and tensioned;
- drive: the vehicle file's prescribed sprocket torque (a ``LoadTorqueVector`` on the
  sprocket, clockwise for forward, with the reaction on the hull), or its PI speed
  controller (torque from the hull speed, integral state updated at accepted steps).

Initial static equilibrium ("settling phase")
--------------------------------------------
1. The wheel heights: :func:`exudyn_twt.statics.settle_wheels` on a copy of the ground
   segment with each wheel carrying 1/7 of the weight the wheels transmit (all bodies,
   the free spans' track and the track wrapped round the wheels); the mean wheel-centre height sets the vertical
   position of the vehicle, which is otherwise in its design configuration (arms at
   their rest angle, bars at their preload).
2. A damped settling phase of ``settle_time`` seconds (``twt run``: 2.5 s) before t = 0:
   no drive torque and a temporary hull-to-ground dashpot (X, Z, pitch; about
   critical for bounce and pitch) take out the small remaining imbalance (span
   pulls on the end wheels, unequal station loads). At the end of the phase the
   dashpot is switched off (its damping set to 0). The run's clock starts there:
   reported time ``t = t_exudyn - settle_time``; nothing before is recorded.

One-way mode
------------
:func:`one_way` feeds prescribed wheel motion (a time table of X, Z, phi per wheel)
into a segment alone (the paper's setup), solving and committing at every table step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

import exudyn as exu
import exudyn.graphics as exu_graphics
from exudyn.itemInterface import (
    CoordinateSpringDamper, CoordinateSpringDamperExt, LoadForceVector, LoadMassProportional, LoadTorqueVector, MarkerBodyMass, MarkerBodyPosition,
    MarkerBodyRigid, MarkerNodeCoordinate, NodeGenericData, NodeRigidBody2D, ObjectConnectorCartesianSpringDamper,
    ObjectConnectorSpringDamper, ObjectGround, ObjectJointPrismatic2D, RevoluteJoint2D, RigidBody2D,
    VObjectConnectorCartesianSpringDamper, VRigidBody2D,
)

from . import soils as _soils
from .exudyn import add_track_loop
from .segment import TrackSegment, TrackSpan
from .statics import settle_wheels
from .track import Track, Wheel
from .vehicle import GRAVITY, SpeedController, Vehicle, load_vehicle

__all__ = ["TRACK_VARIANTS", "VehicleModel", "build_vehicle_model", "simulation_settings", "one_way",
           "OneWayResult", "make_track", "release_settling", "rolling_table"]

TRACK_VARIANTS = ("adaptive", "band", "fixed", "stiff")
"""Track models of the comparison study (paper Figs. 19-21)."""

BAND_ELEMENTS = 150


def make_track(vehicle: Vehicle, variant: str = "adaptive", *, elements: int | None = None,
               adaptive: bool | None = None) -> tuple[Track, int, bool]:
    """(Track, elements, adaptive) of a track variant for ``vehicle``.

    adaptive: the vehicle file's pitch track, adaptive mesh; band: 150-element
    continuous band; fixed: pitch track, fixed (non-adaptive) mesh; stiff: 10 x EA,
    adaptive mesh.

    ``elements`` (band track only: a pitch track meshes by its pitch) and ``adaptive``
    (pitch tracks only) override the variant's element count and mesh mode (None: the
    variant's own).
    """
    tr = vehicle.track
    if variant not in TRACK_VARIANTS:
        raise ValueError(f"track variant must be one of {TRACK_VARIANTS}, got {variant!r}")
    if elements is not None and (isinstance(elements, bool) or int(elements) != elements or elements < 1):
        raise ValueError(f"elements must be an integer >= 1, got {elements!r}")
    EA = tr.EA * (10.0 if variant == "stiff" else 1.0)
    pitch = None if variant == "band" else tr.pitch
    if tr.variant == "band" and variant == "adaptive":
        pitch = None
    track = Track(EA=EA, mass_per_length=tr.mass_per_length, width=tr.width, pitch=pitch,
                  pin_stiffness=tr.pin_stiffness, bending_stiffness=tr.bending_stiffness)
    if elements is not None and pitch is not None:
        raise ValueError(f"elements = {elements!r}: the element count applies to the band track only "
                         f"(the {variant} pitch track meshes by its pitch; override track.pitch instead)")
    if adaptive is not None and pitch is None and adaptive:
        raise ValueError(f"adaptive = True: the band track's mesh is fixed (variant {variant!r})")
    n_el = (BAND_ELEMENTS if elements is None else int(elements)) if pitch is None else tr.elements
    is_adaptive = (variant in ("adaptive", "stiff")) if adaptive is None else (bool(adaptive) and pitch is not None)
    return track, n_el, is_adaptive


@dataclass
class VehicleModel:
    """What :func:`build_vehicle_model` returns.

    Attributes: ``SC``, ``mbs``; ``vehicle``; ``nodes`` (dict: ``hull``, ``arms``,
    ``wheels`` (rear to front), ``idler``, ``carriage``, ``sprocket``, ``rollers``);
    ``segment`` (handle of the ground segment), ``spans`` (list of (label, handle));
    ``settle_time`` [s] (Exudyn time at which the run's t = 0 starts);
    ``drive_torque`` (callable t_run -> current torque [N m], + forward).
    """

    SC: Any
    mbs: Any
    vehicle: Vehicle
    nodes: dict
    segment: Any
    spans: list
    settle_time: float
    terrain: Any
    soil: Any
    track_variant: str
    settle_damper: int
    arm_objects: list
    info: dict = field(default_factory=dict)
    _torque: list = field(default_factory=lambda: [0.0])
    _ctrl: dict = field(default_factory=dict)

    # -------------------------------------------------------------- state
    def node_state(self, n: int, configuration=exu.ConfigurationType.Current) -> tuple[np.ndarray, np.ndarray]:
        """Absolute (X, Z, phi) and velocities of node ``n``."""
        mbs = self.mbs
        ref = np.asarray(mbs.GetNodeParameter(n, "referenceCoordinates"), float)
        q = np.asarray(mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates, configuration=configuration), float)
        v = np.asarray(mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates_t, configuration=configuration),
                       float)
        return ref + q, v

    def hull_state(self):
        return self.node_state(self.nodes["hull"])

    def wheel_states(self) -> np.ndarray:
        """(7, 3) roadwheel states, rear to front."""
        return np.array([self.node_state(n)[0] for n in self.nodes["wheels"]])

    @property
    def drive_torque(self) -> float:
        """Sprocket torque of the latest evaluation [N m] (+ drives forward)."""
        return float(self._torque[0])

    def update_controller(self, t: float) -> None:
        """Integrate the speed controller's error at an accepted step (Exudyn time ``t``)."""
        drive = self.vehicle.drive
        tr = t - self.settle_time
        if not isinstance(drive, SpeedController) or tr <= 0.0:
            return
        ctrl = self._ctrl
        vx = float(self.hull_state()[1][0])
        last = ctrl["t_last"] if ctrl["t_last"] is not None else 0.0
        ctrl["integral"] += (drive.target_speed(tr) - vx) * (tr - last)
        ctrl["t_last"] = tr

    def handles(self) -> list:
        return [self.segment] + [h for _, h in self.spans]

    def loop_tensions(self) -> tuple[float, float]:
        """(min, max) tension over the ground segment and the free spans [N] (last commit)."""
        lo, hi = math.inf, -math.inf
        for h in self.handles():
            s = h.last_solution
            if s is None or np.size(s.tension) == 0:
                continue
            lo = min(lo, float(np.min(s.tension)))
            hi = max(hi, float(np.max(s.tension)))
        return lo, hi

    def span_tensions(self) -> dict[str, float]:
        """Mean tension of each free span [N] (last commit)."""
        return {lab: float(np.mean(h.last_solution.tension)) for lab, h in self.spans
                if h.last_solution is not None}

    def element_stats(self) -> dict[str, float]:
        """Super-element calls (solves) and the wall time inside them, over all pieces."""
        seg = self.segment.stats
        sp = [h.stats for _, h in self.spans]
        return {"segment_solves": seg.solves, "segment_time": seg.solve_time,
                "segment_force_calls": seg.force_calls, "segment_jacobian_calls": seg.jacobian_calls,
                "span_solves": sum(s.solves for s in sp), "span_time": sum(s.solve_time for s in sp)}

    def total_mass(self) -> float:
        """Mass of all rigid bodies [kg] (the track is not a body)."""
        return float(self.info["body_mass"])


def build_vehicle_model(vehicle: Vehicle | str = "m1a1", course: Any = None, soil: Any = None, *,
                        track_variant: str = "adaptive", settle_time: float = 0.8, x_start: float = 0.0,
                        record_interval: float | None = None, settle_damping: float = 1.0,
                        graphics: bool = False, post_step: Callable | None = None,
                        min_pitch_fraction: float = 0.25,
                        track_inertia: bool = True, track_elements: int | None = None,
                        track_adaptive: bool | None = None, soil_memory: Any = None) -> VehicleModel:
    """Build and assemble the Exudyn model of ``vehicle`` on ``course`` and ``soil``.

    Parameters
    ----------
    vehicle : Vehicle or name (``"m1a1"``)
    course : Terrain, course name or CSV path (default: ``"profile4_like"``)
    soil : soil law or name (default: the vehicle file's soil)
    track_variant : one of :data:`TRACK_VARIANTS`
    settle_time : length of the damped settling phase before t = 0 [s]
    x_start : hull CoM X at t = 0 [m] (the design frame is shifted by it)
    record_interval : recorder interval of the track pieces (None: every step)
    settle_damping : settling dashpot as a fraction of critical damping
    graphics : draw the track pieces in Exudyn's renderer
    post_step : user post-step function ``f(mbs, t) -> bool``, installed before the
        track pieces (the adapter composes it after their commits)
    track_inertia : add the (quasi-static) track's inertia to hull and sprocket (see the
        comment in the code); without it a loop that leaves the ground spins up under the
        drive torque with only the wheels' inertia
    min_pitch_fraction : adaptive pitch mesh: partial end elements shorter than this
        fraction of the pitch are merged at re-mesh (the wheel travel per step must stay
        below it)
    track_elements, track_adaptive : overrides of the variant's band element count and
        mesh mode (see :func:`make_track`; None: the variant's own)
    soil_memory : passed to the ground segment (`TrackSegment`'s ``soil_memory``: a
        `~exudyn_twt.soil_memory.SoilMemory`, True for a new one, None/False for none);
        with memory the ground segment solves on the Python reference path
    """
    from .courses import get_course

    if isinstance(vehicle, str):
        vehicle = load_vehicle(vehicle)
    if course is None:
        course = "profile4_like"
    terrain = get_course(course) if isinstance(course, str) else course
    if soil is None:
        soil = vehicle.soil.law
    elif isinstance(soil, str):
        soil = _soils.get(soil)

    v = vehicle
    g = GRAVITY
    track, elements, adaptive = make_track(v, track_variant, elements=track_elements, adaptive=track_adaptive)
    T0 = float(v.static_track_tension())
    stations = v.stations_rear_to_front          # segment order
    rw = v.roadwheel
    wheel = Wheel(rw.radius, rw.contact_stiffness)

    # ---------------------------------------------------------------- masses
    idler_carriage_mass = 0.25 * v.idler.mass
    idler_wheel_mass = v.idler.mass - idler_carriage_mass
    body_mass = (v.hull.mass + sum(a.arm_mass for a in stations) + len(stations) * rw.mass
                 + v.idler.mass + v.sprocket.mass + sum(r.mass for r in v.support_rollers))

    # ---------------------------------------------------------------- vertical placement
    # design frame: hull CoM at the origin; shift by (x_start, dz) so the wheels sit in the soil
    centres = np.array([a.wheel_centre for a in stations])
    pieces, _ = v.track_loop()
    span_len = 0.0
    for p in pieces:
        if not (p.frm.startswith("roadwheel") and p.to.startswith("roadwheel")):
            span_len += p.length
    # the track wrapped round sprocket, idler, rollers and end wheels (not in a piece) weighs
    # on the hull (below), so the ground carries the whole loop
    wrapped_mass = max(v.track.mass - track.mass_per_length * sum(p.length for p in pieces), 0.0)
    transmitted = (body_mass + track.mass_per_length * span_len + wrapped_mass) * g
    z_guess = float(terrain.height(np.array([x_start]))[0]) + rw.radius - 0.005
    q_try = np.column_stack([centres[:, 0] + x_start, np.full(len(stations), z_guess), np.zeros(len(stations))])
    probe = TrackSegment([wheel] * len(stations), track, q_try, soil=soil, terrain=terrain, elements=elements,
                         adaptive=adaptive, pretension=T0, name="settle probe")
    q_set, _ = settle_wheels(probe, q_try, np.full(len(stations), transmitted / len(stations)))
    dz = float(np.mean(q_set[:, 1]) - np.mean(centres[:, 1]))
    shift = np.array([x_start, dz])

    def P(p):
        return np.asarray(p, float) + shift

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    if post_step is not None:
        mbs.SetPostStepUserFunction(post_step)
    ground = mbs.AddObject(ObjectGround())

    bodies = []

    def rigid(pos, mass, inertia, gfx=None):
        n = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[float(pos[0]), float(pos[1]), 0.0]))
        vis = VRigidBody2D(graphicsData=gfx or [])
        b = mbs.AddObject(RigidBody2D(nodeNumber=n, mass=float(mass), inertia=float(inertia), visualization=vis))
        bodies.append(b)
        return n, b

    def circle_gfx(r, color):
        return [exu_graphics.Circle([0, 0, 0], r, color=color), exu_graphics.Lines([[0, 0, 0], [r, 0, 0]], color=color)]

    def revolute(b0, p0_local, b1, p1_local):
        m0 = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b0, localPosition=[p0_local[0], p0_local[1], 0.0]))
        m1 = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b1, localPosition=[p1_local[0], p1_local[1], 0.0]))
        return mbs.AddObject(RevoluteJoint2D(markerNumbers=[m0, m1]))

    hull_pos = P(v.hull.com)
    hull_gfx = [exu_graphics.Quad([[-3.8, -0.55, 0], [3.8, -0.55, 0], [3.8, 0.6, 0], [-3.8, 0.6, 0]],
                                  color=[0.5, 0.55, 0.4, 1.0])] if graphics else []
    # The track pieces are quasi-static (massless in the dynamics; their weight acts): the
    # track's inertia is added to the bodies when track_inertia is True. A rigid loop moving
    # with the hull (velocity v) and circulating at speed u has kinetic energy
    # m_t v^2 / 2 + m_t u^2 / 2 (the cross term vanishes on a closed loop), so: the loop
    # mass m_t to the hull (translation; pitch inertia sum m' L d^2 about the CoM), and
    # m_t r_s^2 to the sprocket (u = omega_s r_s). Of the added hull mass only the part
    # wrapped round the wheels weighs on the hull (an upward force cancels the rest): the
    # pieces' weight already acts through the segment and the spans.
    m_track = v.track.mass if track_inertia else 0.0
    I_loop = 0.0
    if track_inertia:
        for p in pieces:
            mid = 0.5 * (np.asarray(p.start) + np.asarray(p.end)) - np.asarray(v.hull.com)
            I_loop += v.track.mass_per_length * p.length * float(mid @ mid)
        I_loop *= v.track.loop_length / max(sum(p.length for p in pieces), 1e-9)
    n_hull, b_hull = rigid(hull_pos, v.hull.mass + m_track, v.hull.pitch_inertia + I_loop, hull_gfx)

    def hull_local(p_global):
        return (np.asarray(p_global) - hull_pos).tolist()

    # ---------------------------------------------------------------- suspension
    arm_nodes, wheel_nodes, arm_objects = [], [], []
    m_hull_phi = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_hull, coordinate=2))
    for arm in stations:
        piv = P(arm.pivot)
        wc = P(arm.wheel_centre)
        com = 0.5 * (piv + wc)
        na, ba = rigid(com, arm.arm_mass, arm.arm_inertia)
        revolute(b_hull, hull_local(piv), ba, (piv - com).tolist())
        nw, bw = rigid(wc, rw.mass, rw.inertia, circle_gfx(rw.radius, [0.2, 0.2, 0.2, 1]) if graphics else None)
        revolute(ba, (wc - com).tolist(), bw, [0.0, 0.0])
        m_arm_phi = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=na, coordinate=2))
        oc = _add_station_spring(mbs, arm, m_hull_phi, m_arm_phi)
        arm_nodes.append(na)
        wheel_nodes.append(nw)
        arm_objects.append(oc)

    # ---------------------------------------------------------------- idler on its adjuster
    ipos = P(v.idler.position)
    ten = v.idler.tensioner
    u = ten.direction
    n_car, b_car = rigid(ipos, idler_carriage_mass, 0.1 * v.idler.inertia)
    m_h = mbs.AddMarker(MarkerBodyRigid(bodyNumber=b_hull, localPosition=hull_local(ipos) + [0.0]))
    m_c = mbs.AddMarker(MarkerBodyRigid(bodyNumber=b_car, localPosition=[0.0, 0.0, 0.0]))
    mbs.AddObject(ObjectJointPrismatic2D(markerNumbers=[m_h, m_c], axisMarker0=[u[0], u[1], 0.0],
                                         normalMarker1=[-u[1], u[0], 0.0], constrainRotation=True))
    L_adj = 1.0
    m_back = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b_hull, localPosition=hull_local(ipos - L_adj * u) + [0.0]))
    # f = k (L - L0) + d L_t + force; f > 0 pulls the markers together: force = -preload pushes
    mbs.AddObject(ObjectConnectorSpringDamper(markerNumbers=[m_back, m_c], referenceLength=L_adj,
                                              stiffness=ten.stiffness, damping=ten.damping, force=-ten.preload))
    n_idl, b_idl = rigid(ipos, idler_wheel_mass, v.idler.inertia,
                         circle_gfx(v.idler.radius, [0.3, 0.3, 0.3, 1]) if graphics else None)
    revolute(b_car, [0.0, 0.0], b_idl, [0.0, 0.0])

    # ---------------------------------------------------------------- sprocket and rollers
    spos = P(v.sprocket.position)
    n_spr, b_spr = rigid(spos, v.sprocket.mass, v.sprocket.inertia + m_track * v.sprocket.radius ** 2,
                         circle_gfx(v.sprocket.radius, [0.4, 0.2, 0.2, 1]) if graphics else None)
    revolute(b_hull, hull_local(spos), b_spr, [0.0, 0.0])
    roller_nodes = []
    for r in v.support_rollers:
        rp = P(r.position)
        nr, br = rigid(rp, r.mass, r.inertia, circle_gfx(r.radius, [0.3, 0.3, 0.3, 1]) if graphics else None)
        revolute(b_hull, hull_local(rp), br, [0.0, 0.0])
        roller_nodes.append(nr)

    # ---------------------------------------------------------------- gravity
    for b in bodies:
        mm = mbs.AddMarker(MarkerBodyMass(bodyNumber=b))
        mbs.AddLoad(LoadMassProportional(markerNumber=mm, loadVector=[0.0, -g, 0.0]))

    m_hw = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b_hull, localPosition=[0.0, 0.0, 0.0]))
    mbs.AddLoad(LoadForceVector(markerNumber=m_hw, loadVector=[0.0, (m_track - wrapped_mass) * g, 0.0]))

    # ---------------------------------------------------------------- settling dashpot
    kz = sum(a.vertical_stiffness for a in stations)
    kt = sum(a.vertical_stiffness * (a.wheel_centre[0] - v.hull.com[0]) ** 2 for a in stations)
    c_z = settle_damping * 2.0 * math.sqrt(kz * body_mass)
    c_t = settle_damping * 2.0 * math.sqrt(kt * v.hull.pitch_inertia)
    c_x = c_z
    m_g = mbs.AddMarker(MarkerBodyRigid(bodyNumber=ground, localPosition=[float(hull_pos[0]), float(hull_pos[1]), 0.0]))
    m_hr = mbs.AddMarker(MarkerBodyRigid(bodyNumber=b_hull, localPosition=[0.0, 0.0, 0.0]))
    # rotational part via a coordinate dashpot on the pitch coordinate
    m_gc = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground, localPosition=[float(hull_pos[0]), float(hull_pos[1]), 0.0]))
    m_hc = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b_hull, localPosition=[0.0, 0.0, 0.0]))
    settle_obj = mbs.AddObject(ObjectConnectorCartesianSpringDamper(
        markerNumbers=[m_gc, m_hc], stiffness=[0.0, 0.0, 0.0], damping=[c_x, c_z, 0.0],
        visualization=VObjectConnectorCartesianSpringDamper(show=False)))
    n_gnd = mbs.AddNode(exu.itemInterface.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    m_gphi = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_gnd, coordinate=0))
    settle_rot = mbs.AddObject(CoordinateSpringDamper(markerNumbers=[m_gphi, m_hull_phi], stiffness=0.0,
                                                      damping=c_t))
    del m_g, m_hr

    # ---------------------------------------------------------------- drive
    torque_state = [0.0]
    ctrl = {"integral": 0.0, "t_last": None}
    drive = v.drive

    profile_at = [None]        # time of the torque in torque_state (a torque profile depends on t only)

    def drive_torque(mbs_, t):
        if t == profile_at[0]:
            return torque_state[0]     # the same step's next evaluation (Newton iterations)
        tr = t - settle_time
        if tr <= 0.0:
            T = 0.0
        elif isinstance(drive, SpeedController):
            vx = float(mbs_.GetNodeOutput(n_hull, exu.OutputVariableType.Velocity)[0])
            e = drive.target_speed(tr) - vx
            T = drive.kp * e + drive.ki * ctrl["integral"]
            T = max(-drive.torque_limit, min(drive.torque_limit, T))
        else:
            T = float(drive.torque_at(tr))
            profile_at[0] = t
        torque_state[0] = T
        return T

    def spr_load(mbs_, t, load):
        return [0.0, 0.0, -drive_torque(mbs_, t)]      # clockwise drives forward

    def hull_load(mbs_, t, load):
        return [0.0, 0.0, torque_state[0]]             # reaction

    m_spr = mbs.AddMarker(MarkerBodyRigid(bodyNumber=b_spr, localPosition=[0.0, 0.0, 0.0]))
    m_hull = mbs.AddMarker(MarkerBodyRigid(bodyNumber=b_hull, localPosition=[0.0, 0.0, 0.0]))
    mbs.AddLoad(LoadTorqueVector(markerNumber=m_spr, loadVector=[0.0, 0.0, 0.0], loadVectorUserFunction=spr_load))
    mbs.AddLoad(LoadTorqueVector(markerNumber=m_hull, loadVector=[0.0, 0.0, 0.0], loadVectorUserFunction=hull_load))

    # ---------------------------------------------------------------- track loop
    def ref_state(n):
        return np.asarray(mbs.GetNodeParameter(n, "referenceCoordinates"), float)

    q_seg = np.array([ref_state(n) for n in wheel_nodes])
    # partial pitch elements at the ends are merged below 1/4 pitch (the segment's default
    # 1/10 allows 19 mm: a wheel turning more than that within one step, i.e. faster than
    # 9.5 m/s at 2 ms steps, would give an element of negative length in the frozen mesh)
    seg = TrackSegment([wheel] * len(stations), track, q_seg, soil=soil, terrain=terrain, elements=elements,
                       adaptive=adaptive, pretension=T0, gravity=g, name="ground segment",
                       min_pitch_fraction=min_pitch_fraction, soil_memory=soil_memory)
    pieces = [(seg, wheel_nodes, "groundSegment")]
    chain = [("roadwheel front", wheel_nodes[-1], wheel), ("idler", n_idl, Wheel(v.idler.radius, rw.contact_stiffness))]
    for i, (r, nr) in enumerate(zip(v.support_rollers, roller_nodes)):
        chain.append((f"roller {i + 1}", nr, Wheel(r.radius, rw.contact_stiffness)))
    chain.append(("sprocket", n_spr, Wheel(v.sprocket.radius, rw.contact_stiffness)))
    chain.append(("roadwheel rear", wheel_nodes[0], wheel))
    labels = []
    for (la, na_, wa), (lb, nb_, wb) in zip(chain[:-1], chain[1:]):
        qr = np.array([ref_state(na_), ref_state(nb_)])
        sp = TrackSpan(wa, wb, track, qr, pretension=T0, gravity=g, name=f"span {la} -> {lb}")
        label = f"{la}->{lb}"
        labels.append(label)
        pieces.append((sp, [na_, nb_], "span_" + label.replace(" ", "_").replace("->", "_to_")))
    # the whole loop (ground segment + 5 spans) is one Exudyn item: one force and one
    # Jacobian callback per Newton iteration instead of six pairs
    h_loop, views = add_track_loop(mbs, pieces, name="trackLoop", record_interval=record_interval,
                                   graphics=graphics)
    h_seg = views[0]
    spans = list(zip(labels, views[1:]))

    mbs.Assemble()
    model = VehicleModel(SC=SC, mbs=mbs, vehicle=v,
                         nodes={"hull": n_hull, "arms": arm_nodes, "wheels": wheel_nodes, "idler": n_idl,
                                "carriage": n_car, "sprocket": n_spr, "rollers": roller_nodes},
                         segment=h_seg, spans=spans, settle_time=float(settle_time), terrain=terrain, soil=soil,
                         track_variant=track_variant, settle_damper=settle_obj, arm_objects=arm_objects,
                         info={"body_mass": body_mass, "static_tension": T0, "dz": dz, "x_start": x_start,
                               "settle_rot": settle_rot, "span_length": span_len,
                               "transmitted_weight": transmitted, "wrapped_track_mass": wrapped_mass, "elements": elements, "adaptive": adaptive,
                               "track": track, "track_inertia_mass": m_track, "track_pitch_inertia": I_loop,
                               "loop_handle": h_loop})
    model._torque = torque_state
    model._ctrl = ctrl
    return model


def _add_station_spring(mbs, arm, marker_hull, marker_arm) -> int:
    """Torsion bar, rotary damper and bump stops of one station as one native Exudyn item.

    On the relative rotation q = phi_arm - phi_hull (theta = arm_angle + q below the
    horizontal) the torque pushing the wheel down is ``RoadArm.spring_torque(theta) +
    RoadArm.stop_torque(theta) - c q_t``. Exudyn's CoordinateSpringDamperExt applies
    -f_SD to the arm's coordinate with f_SD = k (q - offset) + c q_t + f_contact, so
    offset = preload / k, and the stops are its linear limit stops at
    q = jounce_stop - arm_angle (lower) and rebound_stop - arm_angle (upper) with the stop
    stiffness (no Python callback: the bars were 200 callbacks per step).
    """
    data = mbs.AddNode(NodeGenericData(initialCoordinates=[0.0, 0.0, 0.0], numberOfDataCoordinates=3))
    return mbs.AddObject(CoordinateSpringDamperExt(
        markerNumbers=[marker_hull, marker_arm], nodeNumber=data, stiffness=arm.torsion_rate,
        damping=arm.damper_rate, offset=arm.torsion_preload / arm.torsion_rate,
        useLimitStops=True, limitStopsLower=arm.jounce_stop - arm.arm_angle,
        limitStopsUpper=arm.rebound_stop - arm.arm_angle, limitStopsStiffness=arm.stop_stiffness,
        limitStopsDamping=0.0))


def release_settling(model: VehicleModel) -> None:
    """Switch the settling dashpot off (called at t = settle_time)."""
    mbs = model.mbs
    mbs.SetObjectParameter(model.settle_damper, "damping", [0.0, 0.0, 0.0])
    mbs.SetObjectParameter(model.info["settle_rot"], "damping", 0.0)


def simulation_settings(end_time: float, step: float = 2e-3, *, spectral_radius: float = 0.6,
                        verbose: int = 0, adaptive: bool = False, min_step: float = 1e-5) -> Any:
    """GeneralizedAlpha settings with numerical damping (spectral radius): fixed steps, or
    ``adaptive`` (Exudyn halves a step whose Newton fails, down to ``min_step``).

    The spectral radius 0.6 (more damping of the highest modes than Exudyn's 0.8): with the
    stiff track variant (10 x EA) the loop's wheel-spin modes (idler, end roadwheels) grew
    without bound at 0.8 in the settling phase, at 2 ms and at 1 ms steps (idler at 380 rad/s
    after 0.24 s); 0.6 and 0.5 settle to rest. Used for every variant so that the comparison
    runs alike.
    """
    ss = exu.SimulationSettings()
    ss.timeIntegration.endTime = float(end_time)
    ss.timeIntegration.numberOfSteps = max(1, int(round(end_time / step)))
    ss.timeIntegration.adaptiveStep = bool(adaptive)
    ss.timeIntegration.minimumStepSize = float(min_step)
    # Modified Newton with one Jacobian (and one LU) per step, Eigen's dense LU (98 unknowns
    # on the M1A1, the track loop a dense 33 x 33 block): Exudyn's own time per step with
    # the loop replaced by a linear spring was full Newton + sparse LU 390 us, modified +
    # sparse 230, modified + dense 175 (process time, best of 5). The residual tolerance is
    # tighter than full Newton's (relative 1e-10, so the absolute 1e-4 N decides): full
    # Newton's last, quadratic iteration lands far below its 1e-8, modified Newton's linear
    # iterations stop just below the tolerance, and at 1e-8 that difference grew on the
    # chaotic course (from 1e-8 relative at 5 s to a 4th-wheel peak at the last bump of
    # 199 instead of 298 kN); at 1e-10 it follows full Newton as closely as full Newton at
    # 1e-9 does (last-bump peak 293 / 296 / 298 kN). 2.9 Newton iterations and one Jacobian
    # per step instead of 2.0 and two (docs/vehicle-run.md, "Speed"). A step whose modified
    # Newton stalls gets a fresh Jacobian (full Newton), then a smaller step (adaptive).
    ss.linearSolver.solverType = exu.LinearSolverType.EigenDense
    ss.timeIntegration.newton.useModifiedNewton = True
    ss.timeIntegration.newton.modifiedNewtonJacUpdatePerStep = True
    ss.timeIntegration.newton.relativeTolerance = 1e-10
    ss.timeIntegration.newton.absoluteTolerance = 1e-4
    ss.timeIntegration.newton.maxIterations = 12
    ss.timeIntegration.generalizedAlpha.spectralRadius = float(spectral_radius)
    ss.timeIntegration.verboseMode = verbose
    ss.solution.file.write = False
    return ss


# ---------------------------------------------------------------------------
# one-way mode (the paper's setup): prescribed wheel motion into a segment alone
# ---------------------------------------------------------------------------

@dataclass
class OneWayResult:
    """Outputs of :func:`one_way` at each table time (arrays, one row per time)."""

    time: np.ndarray          # (n,)
    forces: np.ndarray        # (n, N, 3)
    tension_min: np.ndarray   # (n,)
    tension_max: np.ndarray   # (n,)
    max_sinkage: np.ndarray   # (n,)
    ground_x: list            # per time: arrays of the ground samples
    ground_pressure: list
    solutions: list | None = None


def one_way(segment: TrackSegment, time: Sequence[float], q_table: Any, *, qdot_table: Any = None,
            keep_solutions: bool = False, callback: Callable | None = None) -> OneWayResult:
    """Drive ``segment`` with prescribed wheel motion (one-way coupling, paper Sec. 4.2).

    Parameters
    ----------
    segment : TrackSegment (fresh: its committed state is the start)
    time : (n,) increasing times [s]
    q_table : (n, N, 3) wheel states X, Z, phi per wheel at those times
    qdot_table : (n, N, 3) velocities; default: finite differences of q_table
        (np.gradient)
    callback : called as ``callback(i, t, q, sol)`` after each commit

    The first row is solved with dt = 0; every later row with dt = t_i - t_{i-1} and
    committed, as the Exudyn adapter does at accepted steps.
    """
    t = np.asarray(time, float)
    q = np.asarray(q_table, float)
    if q.ndim != 3 or q.shape[0] != t.size or q.shape[2] != 3:
        raise ValueError(f"q_table must have shape (n, N, 3) with n = len(time) = {t.size}, got {q.shape}")
    if qdot_table is None:
        qd = np.gradient(q, t, axis=0) if t.size > 1 else np.zeros_like(q)
    else:
        qd = np.asarray(qdot_table, float)
    n = t.size
    N = q.shape[1]
    F = np.zeros((n, N, 3))
    tmin, tmax, smax = np.zeros(n), np.zeros(n), np.zeros(n)
    gx, gp, sols = [], [], []
    for i in range(n):
        dt = 0.0 if i == 0 else float(t[i] - t[i - 1])
        sol = segment.solve(q[i], qd[i], dt)
        segment.commit(sol)
        F[i] = sol.forces
        tmin[i], tmax[i] = float(np.min(sol.tension)), float(np.max(sol.tension))
        smax[i] = float(np.max(sol.ground.sinkage)) if sol.ground.sinkage.size else 0.0
        gx.append(sol.ground.x.copy())
        gp.append(sol.ground.pressure.copy())
        if keep_solutions:
            sols.append(sol)
        if callback is not None:
            callback(i, float(t[i]), q[i], sol)
    return OneWayResult(t, F, tmin, tmax, smax, gx, gp, sols if keep_solutions else None)


def rolling_table(q0: np.ndarray, radius: float, speed: float, duration: float, dt: float,
                  accel: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Time table of wheels rolling forward without slip at speed ``speed + accel t``.

    X = X0 + s(t), Z = Z0, phi = -s(t) / radius (forward rolling = phi decreasing).
    """
    t = np.arange(0.0, duration + 0.5 * dt, dt)
    s = speed * t + 0.5 * accel * t * t
    q = np.repeat(np.asarray(q0, float)[None], t.size, axis=0)
    q[:, :, 0] += s[:, None]
    q[:, :, 2] -= s[:, None] / radius
    return t, q
