"""Subsystem builders of the full-vehicle Exudyn model, dispatched on the vehicle file's templates.

In the spirit of Chrono::Vehicle's templates: each subsystem table of a vehicle file
(``hull``, ``suspension``, ``roadwheel``, ``idler``, ``idler.tensioner``, ``sprocket``,
``support_rollers``, ``drive``, ``track``) names its kind in its ``template`` field, and
:func:`builder_for` finds the builder class registered under that name. A new template is
a new builder class registered by name, not an edit of :func:`build_vehicle_model
<exudyn_twt.vehicles.vehicle_model.build_vehicle_model>`::

    from exudyn_twt.vehicles.subsystems import RigidHull, register_builder

    @register_builder("hull", "ArmouredHull")
    class ArmouredHull(RigidHull):
        def build(self, ctx):
            super().build(ctx)
            ...                                  # extra items on ctx.mbs

    # a vehicle file with [hull] template = "ArmouredHull" now loads and builds

Each builder is constructed with its subsystem record (:mod:`exudyn_twt.vehicles.vehicle`) and
adds its Exudyn items through ``build(ctx)`` on a shared :class:`BuildContext` (the
``MainSystem``, the design-frame shift, the bodies created so far, the node numbers the
later subsystems attach to). :func:`build_vehicle_model` calls them in a fixed order
(hull, suspension stations with their roadwheels, idler with its tensioner, sprocket,
support rollers, gravity, settling dashpot, drive, track loop), which fixes the
numbering of the Exudyn items and so the results.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

import exudyn as exu
import exudyn.graphics as exu_graphics
from exudyn.itemInterface import (
    CoordinateSpringDamperExt, LoadTorqueVector, MarkerBodyPosition, MarkerBodyRigid, MarkerNodeCoordinate,
    NodeGenericData, NodeRigidBody2D, ObjectConnectorSpringDamper, ObjectJointPrismatic2D, RevoluteJoint2D,
    RigidBody2D, VRigidBody2D,
)

from exudyn_twt.vehicles import vehicle as _vehicle
from exudyn_twt.adapter.exudyn import add_track_loop
from exudyn_twt.element.segment import TrackSegment, TrackSpan
from exudyn_twt.element.track import Wheel
from exudyn_twt.vehicles.vehicle import SpeedController

__all__ = ["BuildContext", "SubsystemBuilder", "BUILDERS", "register_builder", "builder_for",
           "RigidHull", "TrailingArmTorsionBar", "RoadWheel", "TranslationalTensioner", "TranslationalIdler",
           "SprocketBuilder", "SupportRollerBuilder", "SprocketTorqueDrive", "TrackWheelTerrain",
           "add_station_spring"]

BUILDERS: dict[str, dict[str, type["SubsystemBuilder"]]] = {kind: {} for kind in _vehicle.TEMPLATES}
"""Registered builder classes: ``BUILDERS[kind][template]``."""


def register_builder(kind: str, template: str, cls: type | None = None):
    """Register builder class ``cls`` for subsystem ``kind`` under the name ``template``.

    Usable as a decorator (``@register_builder("hull", "MyHull")``). The name is also
    added to the templates a vehicle file may use for that kind
    (:func:`exudyn_twt.vehicles.vehicle.register_template`). Raises ``ValueError`` for an unknown
    kind, an empty name or a class that is not a :class:`SubsystemBuilder`.
    """
    if kind not in BUILDERS:
        raise ValueError(f"unknown subsystem kind {kind!r}; kinds: {', '.join(BUILDERS)}")
    if not isinstance(template, str) or not template:
        raise ValueError(f"template name must be a non-empty string, got {template!r}")

    def register(c: type) -> type:
        if not (isinstance(c, type) and issubclass(c, SubsystemBuilder)):
            raise ValueError(f"builder for {kind} template {template!r} must be a SubsystemBuilder subclass, got {c!r}")
        BUILDERS[kind][template] = c
        _vehicle.register_template(kind, template)
        return c

    return register if cls is None else register(cls)


def builder_for(kind: str, record: Any) -> "SubsystemBuilder":
    """The builder of subsystem record ``record`` (dispatched on ``record.template``).

    Raises ``ValueError`` naming the template when no builder is registered for it.
    """
    template = getattr(record, "template", None)
    known = BUILDERS.get(kind, {})
    if template not in known:
        raise ValueError(f"{kind} template {template!r} has no builder; registered {kind} templates: "
                         f"{', '.join(sorted(known)) or 'none'}")
    return known[template](record)


@dataclass
class BuildContext:
    """What the builders share while the model is built.

    Attributes
    ----------
    mbs : exudyn MainSystem
    ground : int
        Ground object number.
    shift : (2,) ndarray
        Design frame to course frame offset (x_start, dz) [m].
    graphics : bool
        Add drawing data to the bodies.
    gravity : float
        [m/s^2]
    bodies : list[int]
        Rigid bodies created so far (gravity is applied to each).
    nodes : dict
        Node numbers by role (``hull``, ``arms``, ``wheels`` rear to front, ``carriage``,
        ``idler``, ``sprocket``, ``rollers``), filled by the builders.
    objects : dict
        Object / marker numbers other builders use (``hull_body``, ``hull_rotation_marker``,
        ``sprocket_body``, ``arm_springs``).
    track_inertia_mass, track_pitch_inertia : float
        The quasi-static track's inertia added to hull and sprocket [kg], [kg m^2].
    hull_position : (2,) ndarray
        Hull CoM in the course frame at build [m] (set by the hull builder).
    """

    mbs: Any
    ground: int
    shift: np.ndarray
    graphics: bool
    gravity: float
    track_inertia_mass: float = 0.0
    track_pitch_inertia: float = 0.0
    bodies: list = field(default_factory=list)
    nodes: dict = field(default_factory=dict)
    objects: dict = field(default_factory=dict)
    hull_position: np.ndarray | None = None

    def place(self, p_design: Any) -> np.ndarray:
        """Course-frame position [m] of design-frame point ``p_design``."""
        return np.asarray(p_design, float) + self.shift

    def hull_local(self, p_global: Any) -> list:
        """Hull-local coordinates of course-frame point ``p_global`` (hull unrotated at build)."""
        return (np.asarray(p_global) - self.hull_position).tolist()

    def rigid(self, pos: Any, mass: float, inertia: float, gfx: list | None = None) -> tuple[int, int]:
        """Add a 2D rigid body at ``pos`` [m]; (node, body)."""
        mbs = self.mbs
        n = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[float(pos[0]), float(pos[1]), 0.0]))
        vis = VRigidBody2D(graphicsData=gfx or [])
        b = mbs.AddObject(RigidBody2D(nodeNumber=n, mass=float(mass), inertia=float(inertia), visualization=vis))
        self.bodies.append(b)
        return n, b

    def circle_graphics(self, radius: float, color: list) -> list | None:
        """Drawing of a wheel of ``radius`` [m] (None without graphics)."""
        if not self.graphics:
            return None
        return [exu_graphics.Circle([0, 0, 0], radius, color=color),
                exu_graphics.Lines([[0, 0, 0], [radius, 0, 0]], color=color)]

    def revolute(self, b0: int, p0_local: Any, b1: int, p1_local: Any) -> int:
        """Revolute joint between local points of bodies ``b0`` and ``b1``."""
        mbs = self.mbs
        m0 = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b0, localPosition=[p0_local[0], p0_local[1], 0.0]))
        m1 = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b1, localPosition=[p1_local[0], p1_local[1], 0.0]))
        return mbs.AddObject(RevoluteJoint2D(markerNumbers=[m0, m1]))

    def hull_wheel(self, position_design: Any, mass: float, inertia: float, radius: float,
                   color: list) -> tuple[int, int]:
        """(node, body) of a wheel on a revolute joint on the hull at ``position_design``
        (the vehicle file's design coordinates) [m, kg, kg m^2, m]."""
        pos = self.place(position_design)
        n, b = self.rigid(pos, mass, inertia, self.circle_graphics(radius, color))
        self.revolute(self.objects["hull_body"], self.hull_local(pos), b, [0.0, 0.0])
        return n, b

    def reference_state(self, node: int) -> np.ndarray:
        """Reference coordinates (X, Z, phi) of ``node``."""
        return np.asarray(self.mbs.GetNodeParameter(node, "referenceCoordinates"), float)


class SubsystemBuilder:
    """Base class: a builder holds its subsystem record and adds its items in :meth:`build`."""

    kind: ClassVar[str] = ""

    def __init__(self, record: Any) -> None:
        self.record = record

    def build(self, ctx: BuildContext, *args: Any, **kwargs: Any) -> Any:
        raise NotImplementedError(f"{type(self).__name__}.build")


# ---------------------------------------------------------------------------
# hull
# ---------------------------------------------------------------------------

@register_builder("hull", "RigidHull")
class RigidHull(SubsystemBuilder):
    """The hull as one 2D rigid body at its CoM, carrying the track's inertia (see the context)."""

    kind = "hull"

    def build(self, ctx: BuildContext) -> None:
        h = self.record
        pos = ctx.place(h.com)
        gfx = [exu_graphics.Quad([[-3.8, -0.55, 0], [3.8, -0.55, 0], [3.8, 0.6, 0], [-3.8, 0.6, 0]],
                                 color=[0.5, 0.55, 0.4, 1.0])] if ctx.graphics else []
        ctx.hull_position = pos
        n, b = ctx.rigid(pos, h.mass + ctx.track_inertia_mass, h.pitch_inertia + ctx.track_pitch_inertia, gfx)
        ctx.nodes["hull"] = n
        ctx.objects["hull_body"] = b
        ctx.objects["hull_rotation_marker"] = ctx.mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n, coordinate=2))


# ---------------------------------------------------------------------------
# suspension stations and roadwheels
# ---------------------------------------------------------------------------

def add_station_spring(mbs: Any, arm: Any, marker_hull: int, marker_arm: int) -> int:
    """Torsion bar, rotary damper and bump stops of one station as one native Exudyn item.

    On the relative rotation q = phi_arm - phi_hull (theta = arm_angle + q below the
    horizontal) the torque pushing the wheel down is ``RoadArm.spring_torque(theta) +
    RoadArm.stop_torque(theta) - c q_t`` (the one definition of the law; this maps it onto
    the item). Exudyn's CoordinateSpringDamperExt applies -f_SD to the arm's coordinate
    with f_SD = k (q - offset) + c q_t + f_contact, so offset = preload / k, and the stops
    are its linear limit stops at q = jounce_stop - arm_angle (lower) and
    rebound_stop - arm_angle (upper) with the stop stiffness (no Python callback: the bars
    were 200 callbacks per step). ``tests/test_vehicle_model.py`` checks the item's force
    against the RoadArm law.
    """
    data = mbs.AddNode(NodeGenericData(initialCoordinates=[0.0, 0.0, 0.0], numberOfDataCoordinates=3))
    return mbs.AddObject(CoordinateSpringDamperExt(
        markerNumbers=[marker_hull, marker_arm], nodeNumber=data, stiffness=arm.torsion_rate,
        damping=arm.damper_rate, offset=arm.torsion_preload / arm.torsion_rate,
        useLimitStops=True, limitStopsLower=arm.jounce_stop - arm.arm_angle,
        limitStopsUpper=arm.rebound_stop - arm.arm_angle, limitStopsStiffness=arm.stop_stiffness,
        limitStopsDamping=0.0))


@register_builder("roadwheel", "RoadWheel")
class RoadWheel(SubsystemBuilder):
    """A roadwheel on a revolute joint at the end of its arm (record: ``vehicle.roadwheel``)."""

    kind = "roadwheel"

    def build(self, ctx: BuildContext, centre: np.ndarray, arm_body: int, arm_com: np.ndarray) -> int:
        """Add the wheel at course-frame ``centre`` [m] on ``arm_body`` (CoM ``arm_com``); its node."""
        rw = self.record
        n, b = ctx.rigid(centre, rw.mass, rw.inertia, ctx.circle_graphics(rw.radius, [0.2, 0.2, 0.2, 1]))
        ctx.revolute(arm_body, (centre - arm_com).tolist(), b, [0.0, 0.0])
        return n


@register_builder("suspension", "TrailingArmTorsionBar")
class TrailingArmTorsionBar(SubsystemBuilder):
    """Suspension stations: trailing road arm on a hull pivot, roadwheel, torsion bar/damper/stops.

    ``build(ctx, roadwheel)`` adds the stations rear to front (the ground segment's wheel
    order), each through :meth:`build_station`.
    """

    kind = "suspension"

    def build(self, ctx: BuildContext, roadwheel: RoadWheel, stations: Any = None) -> None:
        stations = self.record.stations[::-1] if stations is None else stations
        ctx.nodes["arms"], ctx.nodes["wheels"], ctx.objects["arm_springs"] = [], [], []
        for arm in stations:
            na, nw, spring = self.build_station(ctx, arm, roadwheel)
            ctx.nodes["arms"].append(na)
            ctx.nodes["wheels"].append(nw)
            ctx.objects["arm_springs"].append(spring)

    def build_station(self, ctx: BuildContext, arm: Any, roadwheel: RoadWheel) -> tuple[int, int, int]:
        """One station (``RoadArm`` record ``arm``): (arm node, wheel node, spring object)."""
        b_hull = ctx.objects["hull_body"]
        piv = ctx.place(arm.pivot)
        wc = ctx.place(arm.wheel_centre)
        com = 0.5 * (piv + wc)
        na, ba = ctx.rigid(com, arm.arm_mass, arm.arm_inertia)
        ctx.revolute(b_hull, ctx.hull_local(piv), ba, (piv - com).tolist())
        nw = roadwheel.build(ctx, wc, ba, com)
        m_arm_phi = ctx.mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=na, coordinate=2))
        spring = add_station_spring(ctx.mbs, arm, ctx.objects["hull_rotation_marker"], m_arm_phi)
        return na, nw, spring


# ---------------------------------------------------------------------------
# idler and tensioner
# ---------------------------------------------------------------------------

@register_builder("tensioner", "TranslationalTensioner")
class TranslationalTensioner(SubsystemBuilder):
    """Idler carriage sliding along the adjuster direction (prismatic joint, rotation locked),
    pushed by a preloaded spring-damper from a hull point 1 m behind it."""

    kind = "tensioner"
    adjuster_length = 1.0
    """Length of the adjuster spring-damper at rest [m]."""

    def build(self, ctx: BuildContext, position: np.ndarray, carriage_mass: float,
              carriage_inertia: float) -> tuple[int, int]:
        """Add the carriage at course-frame ``position`` [m]; (node, body)."""
        ten = self.record
        mbs = ctx.mbs
        b_hull = ctx.objects["hull_body"]
        u = ten.direction
        n_car, b_car = ctx.rigid(position, carriage_mass, carriage_inertia)
        m_h = mbs.AddMarker(MarkerBodyRigid(bodyNumber=b_hull, localPosition=ctx.hull_local(position) + [0.0]))
        m_c = mbs.AddMarker(MarkerBodyRigid(bodyNumber=b_car, localPosition=[0.0, 0.0, 0.0]))
        mbs.AddObject(ObjectJointPrismatic2D(markerNumbers=[m_h, m_c], axisMarker0=[u[0], u[1], 0.0],
                                             normalMarker1=[-u[1], u[0], 0.0], constrainRotation=True))
        L_adj = self.adjuster_length
        m_back = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b_hull,
                                                  localPosition=ctx.hull_local(position - L_adj * u) + [0.0]))
        # f = k (L - L0) + d L_t + force; f > 0 pulls the markers together: force = -preload pushes
        mbs.AddObject(ObjectConnectorSpringDamper(markerNumbers=[m_back, m_c], referenceLength=L_adj,
                                                  stiffness=ten.stiffness, damping=ten.damping, force=-ten.preload))
        return n_car, b_car


@register_builder("idler", "TranslationalIdler")
class TranslationalIdler(SubsystemBuilder):
    """Idler wheel on the tensioner's carriage; a quarter of the idler mass is the carriage's."""

    kind = "idler"
    carriage_mass_fraction = 0.25

    def build(self, ctx: BuildContext, tensioner: SubsystemBuilder) -> None:
        idl = self.record
        pos = ctx.place(idl.position)
        carriage_mass = self.carriage_mass_fraction * idl.mass
        n_car, b_car = tensioner.build(ctx, pos, carriage_mass, 0.1 * idl.inertia)
        n_idl, b_idl = ctx.rigid(pos, idl.mass - carriage_mass, idl.inertia,
                                 ctx.circle_graphics(idl.radius, [0.3, 0.3, 0.3, 1]))
        ctx.revolute(b_car, [0.0, 0.0], b_idl, [0.0, 0.0])
        ctx.nodes["carriage"] = n_car
        ctx.nodes["idler"] = n_idl


# ---------------------------------------------------------------------------
# sprocket, rollers, drive
# ---------------------------------------------------------------------------

@register_builder("sprocket", "Sprocket")
class SprocketBuilder(SubsystemBuilder):
    """Sprocket on a revolute joint on the hull; carries the track's circulation inertia."""

    kind = "sprocket"

    def build(self, ctx: BuildContext) -> None:
        s = self.record
        n, b = ctx.hull_wheel(s.position, s.mass, s.inertia + ctx.track_inertia_mass * s.radius ** 2, s.radius,
                              [0.4, 0.2, 0.2, 1])
        ctx.nodes["sprocket"] = n
        ctx.objects["sprocket_body"] = b


@register_builder("support_roller", "SupportRoller")
class SupportRollerBuilder(SubsystemBuilder):
    """A support roller on a revolute joint on the hull (appended to ``ctx.nodes["rollers"]``)."""

    kind = "support_roller"

    def build(self, ctx: BuildContext) -> None:
        r = self.record
        n, _ = ctx.hull_wheel(r.position, r.mass, r.inertia, r.radius, [0.3, 0.3, 0.3, 1])
        ctx.nodes.setdefault("rollers", []).append(n)


@register_builder("drive", "TorqueProfile")
@register_builder("drive", "SpeedController")
class SprocketTorqueDrive(SubsystemBuilder):
    """Sprocket torque from the vehicle file's profile or its PI speed controller.

    A ``LoadTorqueVector`` on the sprocket (clockwise drives forward) and its reaction on
    the hull; no torque before t = settle_time. After :meth:`build`, ``torque_state[0]``
    holds the latest torque [N m] and ``controller`` the PI state (``integral``,
    ``t_last``), which :meth:`VehicleModel.update_controller
    <exudyn_twt.vehicles.vehicle_model.VehicleModel.update_controller>` integrates at accepted steps.
    """

    kind = "drive"

    def __init__(self, record: Any) -> None:
        super().__init__(record)
        self.torque_state = [0.0]
        self.controller = {"integral": 0.0, "t_last": None}

    def build(self, ctx: BuildContext, settle_time: float) -> None:
        drive = self.record
        torque_state, ctrl = self.torque_state, self.controller
        n_hull = ctx.nodes["hull"]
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

        def sprocket_load(mbs_, t, load):
            return [0.0, 0.0, -drive_torque(mbs_, t)]      # clockwise drives forward

        def hull_load(mbs_, t, load):
            return [0.0, 0.0, torque_state[0]]             # reaction

        mbs = ctx.mbs
        m_spr = mbs.AddMarker(MarkerBodyRigid(bodyNumber=ctx.objects["sprocket_body"], localPosition=[0.0, 0.0, 0.0]))
        m_hull = mbs.AddMarker(MarkerBodyRigid(bodyNumber=ctx.objects["hull_body"], localPosition=[0.0, 0.0, 0.0]))
        mbs.AddLoad(LoadTorqueVector(markerNumber=m_spr, loadVector=[0.0, 0.0, 0.0],
                                     loadVectorUserFunction=sprocket_load))
        mbs.AddLoad(LoadTorqueVector(markerNumber=m_hull, loadVector=[0.0, 0.0, 0.0],
                                     loadVectorUserFunction=hull_load))


# ---------------------------------------------------------------------------
# track loop
# ---------------------------------------------------------------------------

@register_builder("track", "TrackWheelTerrain")
class TrackWheelTerrain(SubsystemBuilder):
    """The track loop: the ground segment under the roadwheels (rear to front) and the five
    free spans (front roadwheel -> idler -> roller 1 -> roller 2 -> sprocket -> rear
    roadwheel), registered as one Exudyn item (:func:`exudyn_twt.adapter.exudyn.add_track_loop`).

    ``build`` returns (loop handle, ground-segment view, [(span label, span view), ...]).
    The record is the vehicle file's ``track`` table; the mechanical track actually used
    (variant, elements, mesh mode) is passed in, as are soil and terrain.
    ``segment_tolerance``: the ground segment's internal Newton tolerance on the relative
    residual (`TrackSegment`'s ``tolerance``; None: its default); the spans are closed-form.
    """

    kind = "track"

    def build(self, ctx: BuildContext, *, track: Any, elements: int, adaptive: bool, pretension: float,
              soil: Any, terrain: Any, wheel: Wheel, contact_stiffness: float, idler_radius: float,
              sprocket_radius: float, roller_radii: list, min_pitch_fraction: float, soil_memory: Any,
              record_interval: float | None, segment_tolerance: float | None = None) -> tuple[Any, Any, list]:
        wheel_nodes = ctx.nodes["wheels"]
        g = ctx.gravity
        q_seg = np.array([ctx.reference_state(n) for n in wheel_nodes])
        # partial pitch elements at the ends are merged below 1/4 pitch (the segment's default
        # 1/10 allows 19 mm: a wheel turning more than that within one step, i.e. faster than
        # 9.5 m/s at 2 ms steps, would give an element of negative length in the frozen mesh)
        ground_segment = TrackSegment([wheel] * len(wheel_nodes), track, q_seg, soil=soil, terrain=terrain,
                                      elements=elements, adaptive=adaptive, pretension=pretension, gravity=g,
                                      name="ground segment", min_pitch_fraction=min_pitch_fraction,
                                      soil_memory=soil_memory,
                                      **({} if segment_tolerance is None else {"tolerance": segment_tolerance}))
        pieces = [(ground_segment, wheel_nodes, "groundSegment")]
        chain = [("roadwheel front", wheel_nodes[-1], wheel),
                 ("idler", ctx.nodes["idler"], Wheel(idler_radius, contact_stiffness))]
        for i, (radius, nr) in enumerate(zip(roller_radii, ctx.nodes.get("rollers", []))):
            chain.append((f"roller {i + 1}", nr, Wheel(radius, contact_stiffness)))
        chain.append(("sprocket", ctx.nodes["sprocket"], Wheel(sprocket_radius, contact_stiffness)))
        chain.append(("roadwheel rear", wheel_nodes[0], wheel))
        labels = []
        for (la, na_, wa), (lb, nb_, wb) in zip(chain[:-1], chain[1:]):
            qr = np.array([ctx.reference_state(na_), ctx.reference_state(nb_)])
            span = TrackSpan(wa, wb, track, qr, pretension=pretension, gravity=g, name=f"span {la} -> {lb}")
            label = f"{la}->{lb}"
            labels.append(label)
            pieces.append((span, [na_, nb_], "span_" + label.replace(" ", "_").replace("->", "_to_")))
        # the whole loop (ground segment + 5 spans) is one Exudyn item: one force and one
        # Jacobian callback per Newton iteration instead of six pairs; the Jacobian condensed
        # at each step's first iteration only (the run's modified Newton, simulation_settings)
        # a track side of a 3D vehicle (vehicles.model_3d.SideContext) names its loop and its plane
        loop_handle, views = add_track_loop(ctx.mbs, pieces, name=getattr(ctx, "loop_name", "trackLoop"),
                                            record_interval=record_interval, graphics=ctx.graphics,
                                            lazy_jacobian=True, plane=getattr(ctx, "plane", None))
        return loop_handle, views[0], list(zip(labels, views[1:]))
