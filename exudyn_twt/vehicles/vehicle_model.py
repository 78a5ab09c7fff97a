"""Full-vehicle Exudyn model: hull, road arms, roadwheels, idler, sprocket, rollers, track loop.

``build_vehicle_model(vehicle, course, soil)`` turns a validated vehicle description
(:func:`exudyn_twt.vehicles.vehicle.load_vehicle`), a terrain and a soil into an Exudyn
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
- the ground run: a 7-wheel :class:`~exudyn_twt.element.segment.TrackSegment` (rear to front)
  and the five free :class:`~exudyn_twt.element.segment.TrackSpan` (front roadwheel -> idler ->
  roller 1 -> roller 2 -> sprocket -> rear roadwheel), registered together as one
  Exudyn item with :func:`exudyn_twt.adapter.exudyn.add_track_loop`; every piece gets the static tension of
  the adjuster preload (``vehicle.static_track_tension()``) as pretension at the
  initial configuration, so the loop starts closed and tensioned;
- drive: the vehicle file's prescribed sprocket torque (a ``LoadTorqueVector`` on the
  sprocket, clockwise for forward, with the reaction on the hull), or its PI speed
  controller (torque from the hull speed, integral state updated at accepted steps).

Initial static equilibrium ("settling phase")
--------------------------------------------
1. The wheel heights: :func:`exudyn_twt.element.statics.settle_wheels` on a copy of the ground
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

Code structure
--------------
Each subsystem is added by the builder registered for its ``template`` in the vehicle
file (:mod:`exudyn_twt.vehicles.subsystems`: ``RigidHull``, ``TrailingArmTorsionBar`` with
``RoadWheel``, ``TranslationalIdler`` with ``TranslationalTensioner``, ``Sprocket``,
``SupportRoller``, ``TorqueProfile``/``SpeedController``, ``TrackWheelTerrain``);
:func:`build_vehicle_model` resolves all builders first (an unknown template is a
``ValueError`` before any work), places the vehicle, then composes them in a fixed order.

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
from exudyn.itemInterface import (
    CoordinateSpringDamper, LoadForceVector, LoadMassProportional, MarkerBodyMass, MarkerBodyPosition,
    MarkerNodeCoordinate, ObjectConnectorCartesianSpringDamper, ObjectGround, VObjectConnectorCartesianSpringDamper,
)

from exudyn_twt.terramechanics import soils as _soils
from exudyn_twt.element.segment import TrackSegment
from exudyn_twt.element.statics import settle_wheels
from exudyn_twt.vehicles.subsystems import BuildContext, add_station_spring, builder_for
from exudyn_twt.element.track import Track, Wheel
from exudyn_twt.vehicles.vehicle import GRAVITY, SpeedController, Vehicle, load_vehicle

__all__ = ["TRACK_VARIANTS", "VehicleModel", "build_vehicle_model", "simulation_settings",
           "newton_absolute_tolerance", "one_way", "OneWayResult", "one_way_start_length", "make_track",
           "release_settling", "rolling_table"]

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


def tension_range(handles: Any) -> tuple[float, float]:
    """(min, max) tension [N] over the track pieces' last committed solutions (inf, -inf if none)."""
    lo, hi = math.inf, -math.inf
    for h in handles:
        s = h.last_solution
        if s is None or np.size(s.tension) == 0:
            continue
        lo = min(lo, float(np.min(s.tension)))
        hi = max(hi, float(np.max(s.tension)))
    return lo, hi


@dataclass
class VehicleModel:
    """What :func:`build_vehicle_model` returns.

    Attributes: ``SC``, ``mbs``; ``vehicle``; ``nodes`` (dict: ``hull``, ``arms``,
    ``wheels`` (rear to front), ``idler``, ``carriage``, ``sprocket``, ``rollers``);
    ``ground_piece`` (the Exudyn adapter's view of the ground segment inside the track-loop
    item: ``last_solution``, ``stats``, ``wheel_nodes``; ``segment`` is an older name of it),
    :attr:`ground_segment` (the :class:`~exudyn_twt.element.segment.TrackSegment` super-element
    itself), ``spans`` (list of (label, piece view));
    ``settle_time`` [s] (Exudyn time at which the run's t = 0 starts);
    ``drive_torque`` (callable t_run -> current torque [N m], + forward).
    """

    SC: Any
    mbs: Any
    vehicle: Vehicle
    nodes: dict
    ground_piece: Any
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

    @property
    def ground_segment(self) -> TrackSegment:
        """The ground segment's :class:`~exudyn_twt.element.segment.TrackSegment` (super-element)."""
        return self.ground_piece.segment

    @property
    def segment(self) -> Any:
        """Older name of :attr:`ground_piece` (kept for existing scripts)."""
        return self.ground_piece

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
        return [self.ground_piece] + [h for _, h in self.spans]

    def loop_tensions(self) -> tuple[float, float]:
        """(min, max) tension over the ground segment and the free spans [N] (last commit)."""
        return tension_range(self.handles())

    def span_tensions(self) -> dict[str, float]:
        """Mean tension of each free span [N] (last commit)."""
        return {lab: float(np.mean(h.last_solution.tension)) for lab, h in self.spans
                if h.last_solution is not None}

    def element_stats(self) -> dict[str, float]:
        """Super-element calls (solves) and the wall time inside them, over all pieces."""
        seg = self.ground_piece.stats
        sp = [h.stats for _, h in self.spans]
        return {"segment_solves": seg.solves, "segment_time": seg.solve_time,
                "segment_force_calls": seg.force_calls, "segment_jacobian_calls": seg.jacobian_calls,
                "span_solves": sum(s.solves for s in sp), "span_time": sum(s.solve_time for s in sp)}

    def total_mass(self) -> float:
        """Mass of all rigid bodies [kg] (the track is not a body)."""
        return float(self.info["body_mass"])


def running_gear_mass(v: Any) -> float:
    """Mass [kg] of the hull and the running gear of vehicle ``v`` (arms, roadwheels, idler,
    sprocket, support rollers), without the track."""
    stations = v.stations_rear_to_front
    return (v.hull.mass + sum(a.arm_mass for a in stations) + len(stations) * v.roadwheel.mass
            + v.idler.mass + v.sprocket.mass + sum(r.mass for r in v.support_rollers))


def build_running_gear(ctx: Any, stations: Sequence, suspension_builder: Any, roadwheel_builder: Any,
                       idler_builder: Any, tensioner_builder: Any, sprocket_builder: Any,
                       roller_builders: Sequence) -> None:
    """Add the running gear to the context ``ctx`` (a planar model or one side of a 3D one): the
    road-arm stations with their roadwheels, the idler on its tensioner, the sprocket and the
    support rollers (``ctx.nodes["rollers"]``), in this order."""
    suspension_builder.build(ctx, roadwheel_builder, stations)
    idler_builder.build(ctx, tensioner_builder)
    sprocket_builder.build(ctx)
    ctx.nodes["rollers"] = []
    for rb in roller_builders:
        rb.build(ctx)


def build_vehicle_model(vehicle: Vehicle | str = "m1a1", course: Any = None, soil: Any = None, *,
                        track_variant: str = "adaptive", settle_time: float = 0.8, x_start: float = 0.0,
                        record_interval: float | None = None, settle_damping: float = 1.0,
                        graphics: bool = False, post_step: Callable | None = None,
                        min_pitch_fraction: float = 0.25,
                        track_inertia: bool = True, track_elements: int | None = None,
                        track_adaptive: bool | None = None, soil_memory: Any = None,
                        segment_tolerance: float | None = None, lumped_soil_width: bool = False) -> VehicleModel:
    """Build and assemble the Exudyn model of ``vehicle`` on ``course`` and ``soil``.

    A 3D vehicle (``[vehicle] model = "3d"``, e.g. ``"m1a1_3d"``) is built by
    :func:`exudyn_twt.vehicles.model_3d.build_vehicle_model_3d` with the same options and
    returns a :class:`~exudyn_twt.vehicles.model_3d.VehicleModel3D`.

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
        `~exudyn_twt.terramechanics.soil_memory.SoilMemory`, True for a new one, None/False for none);
        with memory the ground segment solves on the Python reference path
    segment_tolerance : the ground segment's internal Newton tolerance on the relative
        residual (`TrackSegment`'s ``tolerance``, > 0; None: its default 1e-10). The
        settling probe that places the vehicle keeps the default.
    lumped_soil_width : a 3D vehicle only (passed to the 3D builder): each side takes the
        planar model's soil law at the lumped width; ValueError for a planar vehicle.
    """
    from exudyn_twt.terramechanics.courses import get_course

    if isinstance(vehicle, str):
        vehicle = load_vehicle(vehicle)
    if getattr(vehicle, "model", "2d") == "3d":
        # a 3D vehicle file: the 3D model (vehicles.model_3d), the same options
        from exudyn_twt.vehicles.model_3d import build_vehicle_model_3d
        if soil_memory:
            raise ValueError(f"soil_memory: the {vehicle.name} (3D) has no soil memory yet; run without it")
        return build_vehicle_model_3d(vehicle, course, soil, track_variant=track_variant, settle_time=settle_time,
                                      x_start=x_start, record_interval=record_interval,
                                      settle_damping=settle_damping, graphics=graphics, post_step=post_step,
                                      min_pitch_fraction=min_pitch_fraction, track_inertia=track_inertia,
                                      track_elements=track_elements, track_adaptive=track_adaptive,
                                      segment_tolerance=segment_tolerance, lumped_soil_width=lumped_soil_width)
    if lumped_soil_width:
        raise ValueError(f"lumped_soil_width: the {vehicle.name} is a planar (lumped) model already; the option is "
                         "for a 3D vehicle")
    if course is None:
        course = "profile4_like"
    terrain = get_course(course) if isinstance(course, str) else course
    if soil is None:
        soil = vehicle.soil.law
    elif isinstance(soil, str):
        soil = _soils.get(soil)

    v = vehicle
    # every subsystem's builder first: an unknown template is refused before any work
    hull_builder = builder_for("hull", v.hull)
    suspension_builder = builder_for("suspension", v.suspension)
    roadwheel_builder = builder_for("roadwheel", v.roadwheel)
    idler_builder = builder_for("idler", v.idler)
    tensioner_builder = builder_for("tensioner", v.idler.tensioner)
    sprocket_builder = builder_for("sprocket", v.sprocket)
    roller_builders = [builder_for("support_roller", r) for r in v.support_rollers]
    drive_builder = builder_for("drive", v.drive)
    track_builder = builder_for("track", v.track)

    g = GRAVITY
    track, elements, adaptive = make_track(v, track_variant, elements=track_elements, adaptive=track_adaptive)
    T0 = float(v.static_track_tension())
    stations = v.stations_rear_to_front          # segment order
    rw = v.roadwheel
    wheel = Wheel(rw.radius, rw.contact_stiffness)
    body_mass = running_gear_mass(v)
    pieces, _ = v.track_loop()
    dz, span_len, wrapped_mass, transmitted = _vertical_placement(v, track, elements, adaptive, T0, wheel, pieces,
                                                                  body_mass, terrain, soil, x_start)
    m_track, I_loop = _track_inertia(v, pieces, track_inertia)

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    if post_step is not None:
        mbs.SetPostStepUserFunction(post_step)
    ground = mbs.AddObject(ObjectGround())
    ctx = BuildContext(mbs=mbs, ground=ground, shift=np.array([x_start, dz]), graphics=graphics, gravity=g,
                       track_inertia_mass=m_track, track_pitch_inertia=I_loop)

    hull_builder.build(ctx)
    build_running_gear(ctx, stations, suspension_builder, roadwheel_builder, idler_builder, tensioner_builder,
                       sprocket_builder, roller_builders)
    _add_gravity(ctx, (m_track - wrapped_mass) * g)
    settle_obj, settle_rot = _add_settling_dashpot(ctx, v, stations, body_mass, settle_damping)
    drive_builder.build(ctx, settle_time)
    h_loop, h_seg, spans = track_builder.build(
        ctx, track=track, elements=elements, adaptive=adaptive, pretension=T0, soil=soil, terrain=terrain,
        wheel=wheel, contact_stiffness=rw.contact_stiffness, idler_radius=v.idler.radius,
        sprocket_radius=v.sprocket.radius, roller_radii=[r.radius for r in v.support_rollers],
        min_pitch_fraction=min_pitch_fraction, soil_memory=soil_memory, record_interval=record_interval,
        segment_tolerance=segment_tolerance)

    mbs.Assemble()
    nodes = ctx.nodes
    model = VehicleModel(SC=SC, mbs=mbs, vehicle=v,
                         nodes={"hull": nodes["hull"], "arms": nodes["arms"], "wheels": nodes["wheels"],
                                "idler": nodes["idler"], "carriage": nodes["carriage"],
                                "sprocket": nodes["sprocket"], "rollers": nodes["rollers"]},
                         ground_piece=h_seg, spans=spans, settle_time=float(settle_time), terrain=terrain, soil=soil,
                         track_variant=track_variant, settle_damper=settle_obj,
                         arm_objects=ctx.objects["arm_springs"],
                         info={"body_mass": body_mass, "static_tension": T0, "dz": dz, "x_start": x_start,
                               "settle_rot": settle_rot, "span_length": span_len,
                               "transmitted_weight": transmitted, "wrapped_track_mass": wrapped_mass,
                               "elements": elements, "adaptive": adaptive,
                               "track": track, "track_inertia_mass": m_track, "track_pitch_inertia": I_loop,
                               "loop_handle": h_loop})
    model._torque = drive_builder.torque_state
    model._ctrl = drive_builder.controller
    return model


def _vertical_placement(v: Vehicle, track: Track, elements: int, adaptive: bool, pretension: float, wheel: Wheel,
                        pieces: list, body_mass: float, terrain: Any, soil: Any,
                        x_start: float) -> tuple[float, float, float, float]:
    """Vertical shift of the design frame that sets the wheels into the soil.

    :func:`~exudyn_twt.element.statics.settle_wheels` on a probe ground segment, each wheel
    carrying 1/N of the weight the wheels transmit (bodies, free spans, wrapped track).
    Returns (dz [m], free-span length [m], wrapped track mass [kg], transmitted weight [N]).
    """
    stations = v.stations_rear_to_front
    rw = v.roadwheel
    centres = np.array([a.wheel_centre for a in stations])
    span_len = 0.0
    for p in pieces:
        if not (p.frm.startswith("roadwheel") and p.to.startswith("roadwheel")):
            span_len += p.length
    # the track wrapped round sprocket, idler, rollers and end wheels (not in a piece) weighs
    # on the hull (see _add_gravity), so the ground carries the whole loop
    wrapped_mass = max(v.track.mass - track.mass_per_length * sum(p.length for p in pieces), 0.0)
    transmitted = (body_mass + track.mass_per_length * span_len + wrapped_mass) * GRAVITY
    z_guess = float(terrain.height(np.array([x_start]))[0]) + rw.radius - 0.005
    q_try = np.column_stack([centres[:, 0] + x_start, np.full(len(stations), z_guess), np.zeros(len(stations))])
    probe = TrackSegment([wheel] * len(stations), track, q_try, soil=soil, terrain=terrain, elements=elements,
                         adaptive=adaptive, pretension=pretension, name="settle probe")
    q_set, _ = settle_wheels(probe, q_try, np.full(len(stations), transmitted / len(stations)))
    dz = float(np.mean(q_set[:, 1]) - np.mean(centres[:, 1]))
    return dz, span_len, wrapped_mass, transmitted


def _track_inertia(v: Vehicle, pieces: list, track_inertia: bool) -> tuple[float, float]:
    """(mass [kg], pitch inertia about the hull CoM [kg m^2]) of the track given to the hull.

    The track pieces are quasi-static (massless in the dynamics; their weight acts): the
    track's inertia is added to the bodies when track_inertia is True. A rigid loop moving
    with the hull (velocity v) and circulating at speed u has kinetic energy
    m_t v^2 / 2 + m_t u^2 / 2 (the cross term vanishes on a closed loop), so: the loop
    mass m_t to the hull (translation; pitch inertia sum m' L d^2 about the CoM), and
    m_t r_s^2 to the sprocket (u = omega_s r_s). Of the added hull mass only the part
    wrapped round the wheels weighs on the hull (an upward force cancels the rest): the
    pieces' weight already acts through the segment and the spans.
    """
    m_track = v.track.mass if track_inertia else 0.0
    I_loop = 0.0
    if track_inertia:
        for p in pieces:
            mid = 0.5 * (np.asarray(p.start) + np.asarray(p.end)) - np.asarray(v.hull.com)
            I_loop += v.track.mass_per_length * p.length * float(mid @ mid)
        I_loop *= v.track.loop_length / max(sum(p.length for p in pieces), 1e-9)
    return m_track, I_loop


def _add_gravity(ctx: BuildContext, hull_lift: float) -> None:
    """Weight of every body, and the upward force ``hull_lift`` [N] on the hull that cancels
    the weight of the track inertia given to it except the wrapped part."""
    mbs = ctx.mbs
    for b in ctx.bodies:
        mm = mbs.AddMarker(MarkerBodyMass(bodyNumber=b))
        mbs.AddLoad(LoadMassProportional(markerNumber=mm, loadVector=[0.0, -ctx.gravity, 0.0]))
    m_hw = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ctx.objects["hull_body"], localPosition=[0.0, 0.0, 0.0]))
    mbs.AddLoad(LoadForceVector(markerNumber=m_hw, loadVector=[0.0, hull_lift, 0.0]))


def _add_settling_dashpot(ctx: BuildContext, v: Vehicle, stations: Sequence, body_mass: float,
                          settle_damping: float) -> tuple[int, int]:
    """Temporary hull-to-ground dashpot (X, Z and pitch, ``settle_damping`` x critical for
    bounce and pitch); (translational object, rotational object), switched off by
    :func:`release_settling`."""
    mbs = ctx.mbs
    hull_pos = ctx.hull_position
    kz = sum(a.vertical_stiffness for a in stations)
    kt = sum(a.vertical_stiffness * (a.wheel_centre[0] - v.hull.com[0]) ** 2 for a in stations)
    c_z = settle_damping * 2.0 * math.sqrt(kz * body_mass)
    c_t = settle_damping * 2.0 * math.sqrt(kt * v.hull.pitch_inertia)
    c_x = c_z
    m_gc = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ctx.ground,
                                            localPosition=[float(hull_pos[0]), float(hull_pos[1]), 0.0]))
    m_hc = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ctx.objects["hull_body"], localPosition=[0.0, 0.0, 0.0]))
    settle_obj = mbs.AddObject(ObjectConnectorCartesianSpringDamper(
        markerNumbers=[m_gc, m_hc], stiffness=[0.0, 0.0, 0.0], damping=[c_x, c_z, 0.0],
        visualization=VObjectConnectorCartesianSpringDamper(show=False)))
    # rotational part via a coordinate dashpot on the pitch coordinate
    n_gnd = mbs.AddNode(exu.itemInterface.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    m_gphi = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_gnd, coordinate=0))
    settle_rot = mbs.AddObject(CoordinateSpringDamper(markerNumbers=[m_gphi, ctx.objects["hull_rotation_marker"]],
                                                      stiffness=0.0, damping=c_t))
    return settle_obj, settle_rot


_add_station_spring = add_station_spring     # the name the tests and older code import


def release_settling(model: VehicleModel) -> None:
    """Switch the settling dashpot off (called at t = settle_time)."""
    mbs = model.mbs
    mbs.SetObjectParameter(model.settle_damper, "damping", [0.0, 0.0, 0.0])
    mbs.SetObjectParameter(model.info["settle_rot"], "damping", 0.0)


def newton_absolute_tolerance(track_EA: float) -> float:
    """Absolute residual tolerance [N] of Exudyn's Newton for a track of axial stiffness
    ``track_EA`` [N]: 1e-4 N up to the M1A1's 8e7 N, growing with EA above.

    The converged track solve carries force noise that grows with the track's stiffness:
    with the stiff variant (10 x EA) Newton could not get below 1e-4 N and the 30 s run
    halved 1308 of its steps (1145 with full Newton, 330 with 25 iterations); at 1e-3 N it
    halves none and costs what the default run costs. The default run keeps 1e-4 N.
    """
    return 1e-4 * max(1.0, float(track_EA) / 8e7)


def simulation_settings(end_time: float, step: float = 2e-3, *, spectral_radius: float = 0.6,
                        verbose: int = 0, adaptive: bool = False, min_step: float = 1e-5,
                        absolute_tolerance: float = 1e-4) -> Any:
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
    ss.timeIntegration.newton.absoluteTolerance = float(absolute_tolerance)   # newton_absolute_tolerance
    # Exudyn's default 25 (was 12): the same results wherever 12 sufficed (the default and the
    # stiff 30 s runs byte for byte), more room before a hard step is halved (with the stiff
    # track at 1e-4 N: 330 halved steps instead of 1308)
    ss.timeIntegration.newton.maxIterations = 25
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


def one_way_start_length(length: float, tension: float, EA_recorded: float, EA: float) -> float:
    """Unstretched length [m] of a fresh one-way segment that starts with a recorded run's track.

    The recorded ground segment had the unstretched A-B length ``length`` [m] under the
    mean tension ``tension`` [N] with axial stiffness ``EA_recorded`` [N]; a segment of
    stiffness ``EA`` [N] over the same wheels gets the same stretched length and hence,
    to first order, the same tension: L = length (1 + T / EA_recorded) / (1 + T / EA).
    (A fresh segment given the adjuster preload on the straight chord instead starts
    2.5 x too tight: the recorded track sags into the soil round the wheels.)
    """
    for nm, x in (("length", length), ("EA_recorded", EA_recorded), ("EA", EA)):
        if not (math.isfinite(x) and x > 0.0):
            raise ValueError(f"one_way_start_length: {nm} must be a positive number, got {x!r}")
    if not math.isfinite(tension):
        raise ValueError(f"one_way_start_length: tension must be finite, got {tension!r}")
    return length * (1.0 + tension / EA_recorded) / (1.0 + tension / EA)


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
    committed, as the Exudyn adapter does at accepted steps. To replay a recorded run
    (``wheels.npz`` of ``twt run``), build the segment at the first row with
    ``length=one_way_start_length(...)`` from the recorded ``segment_length``,
    ``segment_tension`` and ``segment_EA`` of that row: with the adjuster preload on
    the chord instead it starts 2.5 x too tight.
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
