"""Full-vehicle Exudyn model in 3D: two track sides on a hull that pitches, rolls and yaws.

``build_vehicle_model_3d(vehicle, course, soil)`` builds a 3D vehicle
(:mod:`exudyn_twt.vehicles.vehicle_3d`) from its planar running gear: the planar builders
of :mod:`exudyn_twt.vehicles.subsystems` run once per side on a :class:`SideContext`,
which makes every body an Exudyn 3D rigid body (``NodeRigidBodyEP``) at y = y_s with the
side's share (half) of the lumped mass and inertia, and every revolute joint a 3D one
about the hull's y axis. The builders that add planar Exudyn items themselves have 3D
variants here (:class:`RigidHull3D`, :class:`TrailingArmTorsionBar3D`,
:class:`TranslationalTensioner3D`, :class:`SprocketTorqueDrive3D`); the track loop of
each side is the planar loop on the side's plane (:mod:`exudyn_twt.adapter.three_d`).

What differs from the planar model, on purpose:

- Bekker's k_c / b: the planar model lumps both tracks into one of width 2b and so uses
  k_c / (2b); each 3D side has its physical width b. ``lumped_soil_width=True`` gives
  each side the planar model's pressure law (k_c halved), which makes a straight run on
  a course the same under both tracks the planar run (tests/test_vehicle_3d.py);
- the settling dashpot also damps y, roll and yaw;
- ``side_slope=alpha`` tilts gravity on every body (a plane tilted about x, in its own frame).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np

import exudyn as exu
import exudyn.graphics as exu_graphics
from exudyn.itemInterface import (
    LoadForceVector, LoadTorqueVector, MarkerBodyPosition, MarkerBodyRigid, NodeGenericData,
    ObjectConnectorRigidBodySpringDamper, VObjectConnectorRigidBodySpringDamper,
    ObjectConnectorSpringDamper, ObjectConnectorTorsionalSpringDamper, ObjectGround, ObjectJointPrismaticX,
)
from exudyn.rigidBodyUtilities import RigidBodyInertia, RotationMatrixX
from exudyn.utilities import CreateSymbolicUserFunction

from exudyn_twt.adapter.graphics import GraphicsOptions
from exudyn_twt.adapter.three_d import TrackPlane, planar_start
from exudyn_twt.element.track import Wheel
from exudyn_twt.terramechanics import soils as _soils
from exudyn_twt.vehicles.subsystems import (
    RigidHull, SprocketTorqueDrive, SubsystemBuilder, TrailingArmTorsionBar, TranslationalTensioner, builder_for,
)
from exudyn_twt.vehicles.vehicle import GRAVITY, SpeedController, load_vehicle
from exudyn_twt.vehicles.vehicle_3d import SERVO_STEERINGS, Vehicle3D, hull_inertia_3d

__all__ = ["SideContext", "VehicleModel3D", "build_vehicle_model_3d", "station_torque_3d"]

esym = exu.symbolic
AXLE = RotationMatrixX(-0.5 * math.pi)
"""A marker rotation whose z axis is the body's y axis (the axles' direction)."""
WHEEL_DRAW_WIDTH = 0.3
"""Width [m] of the wheels' drawn cylinders (graphics only)."""
TRACK_DRAW_OFFSET = 0.5 * WHEEL_DRAW_WIDTH + 0.01
"""The tracks' drawing lies this far [m] outward of their planes: outside the drawn wheels
(``GraphicsOptions.z`` of a side, see :class:`~exudyn_twt.adapter.graphics.PlaneFrame`)."""


@dataclass
class Context3D:
    """What the sides share: the MainSystem, the hull, the design-frame shift (x_start, dz)."""

    mbs: Any
    ground: int
    shift: np.ndarray
    graphics: bool
    gravity: float                 # g normal to the (level) ground [m/s^2]: the track pieces' in-plane weight
    hull_body: int = -1
    hull_node: int = -1
    hull_position: np.ndarray | None = None     # (x, z) of the hull CoM in the course frame
    body_positions: dict = field(default_factory=dict)
    symbolic: list = field(default_factory=list)   # the symbolic user functions (kept alive)
    hull_width: float = 3.4                         # drawn width of the hull's box [m] (graphics only)
    gravity_vector: list | None = None             # every body's gravity [m/s^2] (world); None: (0, 0, -gravity)

    def body_gravity(self) -> list:
        return list(self.gravity_vector) if self.gravity_vector is not None else [0.0, 0.0, -self.gravity]


class SideContext:
    """One track side: the planar builders' :class:`~exudyn_twt.vehicles.subsystems.BuildContext`
    interface on 3D bodies at y = ``y_s``, each with ``share`` of the lumped values."""

    def __init__(self, common: Context3D, side: str, y_s: float, share: float, track_inertia_mass: float):
        self.common = common
        self.mbs = common.mbs
        self.ground = common.ground
        self.shift = common.shift
        # the track loop's drawing options (a truthy GraphicsOptions), or False: no graphics
        self.graphics = GraphicsOptions(z=TRACK_DRAW_OFFSET) if common.graphics else False
        self.gravity = common.gravity
        self.side = side
        self.y_s = float(y_s)
        self.share = float(share)
        self.track_inertia_mass = float(track_inertia_mass)
        self.track_pitch_inertia = 0.0
        self.bodies: list = []
        self.nodes: dict = {}
        self.objects: dict = {"hull_body": common.hull_body}
        self.hull_position = common.hull_position
        self.plane = TrackPlane(common.hull_node, self.y_s)
        self.loop_name = f"trackLoop_{side}"

    def place(self, p_design: Any) -> np.ndarray:
        return np.asarray(p_design, float) + self.shift

    def hull_local(self, p_global: Any) -> list:
        return (np.asarray(p_global) - self.hull_position).tolist()

    def world(self, p: Any) -> list:
        """3D position [m] of the side's course-frame point (x, z)."""
        return [float(p[0]), self.y_s, float(p[1])]

    def rigid(self, pos: Any, mass: float, inertia: float, gfx: list | None = None) -> tuple[int, int]:
        """A 3D rigid body (EP node) at course-frame ``pos`` (x, z) on this side with ``share`` of
        the lumped ``mass`` [kg] and axle inertia [kg m^2] (half of it about the other axes: a disc)."""
        m = self.share * float(mass)
        J = self.share * float(inertia)
        body = self.mbs.CreateRigidBody(
            inertia=RigidBodyInertia(mass=m, inertiaTensor=np.diag([0.5 * J, J, 0.5 * J])),
            referencePosition=self.world(pos), gravity=self.common.body_gravity(),
            graphicsDataList=gfx or [])
        node = self.mbs.GetObject(body)["nodeNumber"]
        self.bodies.append(body)
        self.common.body_positions[int(body)] = np.array(self.world(pos))
        return int(node), int(body)

    def circle_graphics(self, radius: float, color: list) -> list | None:
        if not self.graphics:
            return None
        w = WHEEL_DRAW_WIDTH
        return [exu_graphics.Cylinder(pAxis=[0, -0.5 * w, 0], vAxis=[0, w, 0], radius=radius, color=color,
                                      nTiles=24)]

    def revolute(self, b0: int, p0_local: Any, b1: int, p1_local: Any) -> int:
        """Revolute joint about the hull's y axis at body ``b1``'s local point (x, z)."""
        p = self.common.body_positions[int(b1)] + np.array([float(p1_local[0]), 0.0, float(p1_local[1])])
        out = self.mbs.CreateRevoluteJoint(itemNumbers=[b0, b1], position=p.tolist(), axis=[0.0, 1.0, 0.0],
                                           show=False)
        return out

    def hull_wheel(self, position_design: Any, mass: float, inertia: float, radius: float,
                   color: list) -> tuple[int, int]:
        pos = self.place(position_design)
        n, b = self.rigid(pos, mass, inertia, self.circle_graphics(radius, color))
        self.revolute(self.objects["hull_body"], self.hull_local(pos), b, [0.0, 0.0])
        return n, b

    def reference_state(self, node: int) -> np.ndarray:
        """The node's in-plane start state (X, Z, phi) in this side's plane."""
        return planar_start(self.mbs, [node], self.plane)[0]

    def axle_marker(self, body: int, local_xz: Any = (0.0, 0.0)) -> int:
        """A rigid marker on ``body`` at its local (x, z) (on the hull: at the side, y = y_s)
        whose z axis is the axle direction (the hull's y)."""
        y = self.y_s if int(body) == int(self.common.hull_body) else 0.0
        return self.mbs.AddMarker(MarkerBodyRigid(bodyNumber=body, localHT=exu.HT(
            rotation=AXLE, translation=[float(local_xz[0]), y, float(local_xz[1])])))


# ---------------------------------------------------------------------------
# 3D variants of the builders that add planar Exudyn items themselves
# ---------------------------------------------------------------------------

class RigidHull3D(RigidHull):
    """The hull as one 3D rigid body (EP node) at its CoM, carrying the two track loops' inertia."""

    def build(self, common: Context3D, inertia: np.ndarray, mass: float) -> None:
        h = self.record
        pos = np.asarray(h.com, float) + common.shift
        common.hull_position = pos
        gfx = ([exu_graphics.Brick([0, 0, 0.0], [7.6, common.hull_width, 1.15], color=[0.5, 0.55, 0.4, 1.0])]
               if common.graphics else [])
        body = common.mbs.CreateRigidBody(inertia=RigidBodyInertia(mass=float(mass), inertiaTensor=inertia),
                                          referencePosition=[float(pos[0]), 0.0, float(pos[1])],
                                          gravity=common.body_gravity(), graphicsDataList=gfx)
        common.hull_body = int(body)
        common.hull_node = int(common.mbs.GetObject(body)["nodeNumber"])
        common.body_positions[int(body)] = np.array([float(pos[0]), 0.0, float(pos[1])])


def station_torque_3d(arm: Any, share: float) -> Callable:
    """The torsion bar, damper and stops of one station as the ``springTorqueUserFunction`` of a
    TorsionalSpringDamper about the hull's y axis (marker 0 on the hull, 1 on the arm).

    The planar law (``RoadArm.spring_torque + stop_torque - c dq``, pushing the wheel down, on
    q = phi_arm - phi_hull counterclockwise in (X, Z)) with ``share`` of every torque and rate:
    the connector's rotation r about +y is -q, and it applies -T to the arm about +y, which is
    +T about the planar axis n = -y; so T(r, w) = -f(-r, -w) with f the planar item's force
    f(q) = k (q - offset) + c q_t + stops (``subsystems.add_station_spring``).
    """
    k = share * arm.torsion_rate
    c = share * arm.damper_rate
    ks = share * arm.stop_stiffness
    off = arm.torsion_preload / arm.torsion_rate
    lo = arm.jounce_stop - arm.arm_angle
    hi = arm.rebound_stop - arm.arm_angle

    def torque(mbs, t, itemNumber, rotation, angularVelocity, stiffness, damping, offset):
        q = -rotation
        qt = -angularVelocity
        f = k * (q - off) + c * qt
        f = f + esym.IfThenElse(q < lo, ks * (q - lo), esym.IfThenElse(q > hi, ks * (q - hi), 0.0 * q))
        return -f

    return torque


class TrailingArmTorsionBar3D(TrailingArmTorsionBar):
    """The planar stations on 3D bodies; torsion bar, damper and stops one TorsionalSpringDamper
    with a symbolic (C++) torque function per station."""

    def build_station(self, ctx: SideContext, arm: Any, roadwheel: Any) -> tuple[int, int, int]:
        piv = ctx.place(arm.pivot)
        wc = ctx.place(arm.wheel_centre)
        com = 0.5 * (piv + wc)
        na, ba = ctx.rigid(com, arm.arm_mass, arm.arm_inertia)
        ctx.revolute(ctx.objects["hull_body"], ctx.hull_local(piv), ba, (piv - com).tolist())
        nw = roadwheel.build(ctx, wc, ba, com)
        mbs = ctx.mbs
        m_h = ctx.axle_marker(ctx.objects["hull_body"], ctx.hull_local(piv))
        m_a = ctx.axle_marker(ba, (piv - com).tolist())
        data = mbs.AddNode(NodeGenericData(initialCoordinates=[0.0], numberOfDataCoordinates=1))
        spring = mbs.AddObject(ObjectConnectorTorsionalSpringDamper(markerNumbers=[m_h, m_a], nodeNumber=data,
                                                                    stiffness=0.0, damping=0.0))
        uf = CreateSymbolicUserFunction(mbs, station_torque_3d(arm, ctx.share), "springTorqueUserFunction", spring)
        ctx.common.symbolic.append(uf)
        mbs.SetObjectParameter(spring, "springTorqueUserFunction", uf)
        return na, nw, int(spring)


class TranslationalTensioner3D(TranslationalTensioner):
    """The planar tensioner on 3D bodies: a prismatic joint along the adjuster direction (all
    rotations locked), the preloaded spring-damper from a hull point behind it, ``share`` of
    its stiffness, damping and preload."""

    def build(self, ctx: SideContext, position: np.ndarray, carriage_mass: float,
              carriage_inertia: float) -> tuple[int, int]:
        ten = self.record
        mbs = ctx.mbs
        b_hull = ctx.objects["hull_body"]
        u = ten.direction
        n_car, b_car = ctx.rigid(position, carriage_mass, carriage_inertia)
        u3 = np.array([u[0], 0.0, u[1]])
        ey = np.array([0.0, 1.0, 0.0])
        R = np.column_stack([u3, ey, np.cross(u3, ey)])        # marker x along the adjuster
        loc = ctx.hull_local(position)
        m_h = mbs.AddMarker(MarkerBodyRigid(bodyNumber=b_hull, localHT=exu.HT(rotation=R, translation=[
            loc[0], ctx.y_s, loc[1]])))
        m_c = mbs.AddMarker(MarkerBodyRigid(bodyNumber=b_car, localHT=exu.HT(rotation=R, translation=[0, 0, 0])))
        mbs.AddObject(ObjectJointPrismaticX(markerNumbers=[m_h, m_c]))
        back = ctx.hull_local(position - self.adjuster_length * u)
        m_back = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b_hull, localPosition=[back[0], ctx.y_s, back[1]]))
        m_cp = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b_car, localPosition=[0.0, 0.0, 0.0]))
        s = ctx.share
        mbs.AddObject(ObjectConnectorSpringDamper(markerNumbers=[m_back, m_cp], referenceLength=self.adjuster_length,
                                                  stiffness=s * ten.stiffness, damping=s * ten.damping,
                                                  force=-s * ten.preload))
        return n_car, b_car


class SprocketTorqueDrive3D(SprocketTorqueDrive):
    """The planar drive's torque (profile or PI speed controller) on each side's sprocket, the
    side's share from the steering; a torque about the sprocket's axle (+ drives forward) and
    its reaction on the hull."""

    def build_sides(self, common: Context3D, sides: list[SideContext], settle_time: float, steering: Any) -> None:
        if isinstance(steering, SERVO_STEERINGS):
            self._build_servos(common, sides, settle_time, steering)
            return
        drive = self.record
        torque_state, ctrl = self.torque_state, self.controller
        n_hull = common.hull_node
        self.side_torques = {ctx.side: 0.0 for ctx in sides}
        at = [None]

        def lumped(mbs_, t):
            if t == at[0]:
                return torque_state[0]
            tr = t - settle_time
            if tr <= 0.0:
                T = 0.0
            elif isinstance(drive, SpeedController):
                v = np.asarray(mbs_.GetNodeOutput(n_hull, exu.OutputVariableType.Velocity))
                A = np.asarray(mbs_.GetNodeOutput(n_hull, exu.OutputVariableType.RotationMatrix)).reshape(3, 3)
                hx = A[:2, 0] / max(math.hypot(A[0, 0], A[1, 0]), 1e-12)
                e = drive.target_speed(tr) - float(v[:2] @ hx)
                T = max(-drive.torque_limit, min(drive.torque_limit, drive.kp * e + drive.ki * ctrl["integral"]))
            else:
                T = float(drive.torque_at(tr))
                at[0] = t
            torque_state[0] = T
            return T

        mbs = common.mbs
        for k, ctx in enumerate(sides):
            def side_torque(mbs_, t, _k=k, _side=ctx.side):
                T = lumped(mbs_, t)
                share = steering.shares(max(t - settle_time, 0.0))[_k]
                self.side_torques[_side] = share * T
                return share * T

            def sprocket_load(mbs_, t, load, _f=side_torque):
                return [0.0, _f(mbs_, t), 0.0]            # about the axle (+y): drives forward

            def hull_load(mbs_, t, load, _side=ctx.side):
                return [0.0, -self.side_torques[_side], 0.0]

            m_spr = mbs.AddMarker(MarkerBodyRigid(bodyNumber=ctx.objects["sprocket_body"], localPosition=[0, 0, 0]))
            m_hull = mbs.AddMarker(MarkerBodyRigid(bodyNumber=common.hull_body, localPosition=[0, ctx.y_s, 0]))
            mbs.AddLoad(LoadTorqueVector(markerNumber=m_spr, loadVector=[0.0, 0.0, 0.0], bodyFixed=True,
                                         loadVectorUserFunction=sprocket_load))
            mbs.AddLoad(LoadTorqueVector(markerNumber=m_hull, loadVector=[0.0, 0.0, 0.0], bodyFixed=True,
                                         loadVectorUserFunction=hull_load))


    def _build_servos(self, common: Context3D, sides: list[SideContext], settle_time: float,
                      steering: Any) -> None:
        """Speed-ratio and path-following steering (``SERVO_STEERINGS``): a rotary damper
        (TorsionalSpringDamper, no stiffness) between hull and each sprocket whose velocity
        offset is the side's target rate, set at every step
        (:meth:`set_targets`); no torque before the settling ends."""
        mbs = common.mbs
        self.servos = {}
        self.steering = steering
        self.settle_time = settle_time
        self.radius = float(self.sprocket_radius)
        self.hull_node = common.hull_node
        for ctx in sides:
            m_h = ctx.axle_marker(common.hull_body, ctx.hull_local(ctx.place(self.sprocket_position)))
            m_s = ctx.axle_marker(ctx.objects["sprocket_body"])
            data = mbs.AddNode(NodeGenericData(initialCoordinates=[0.0], numberOfDataCoordinates=1))
            self.servos[ctx.side] = mbs.AddObject(ObjectConnectorTorsionalSpringDamper(
                markerNumbers=[m_h, m_s], nodeNumber=data, stiffness=0.0, damping=0.0, velocityOffset=0.0))
        self.side_torques = {ctx.side: 0.0 for ctx in sides}
        self.path_arc = None

    def set_targets(self, mbs: Any, t: float) -> None:
        """Speed-ratio and path-following steering: the servos' target rates at Exudyn time ``t``
        (a pre-step call; a path-following steering reads the hull's pose at the step's start and
        follows the path along from the last step's projection, ``path_arc`` [m]:
        `~exudyn_twt.vehicles.vehicle_3d.pursuit_arc`)."""
        tr = t - self.settle_time
        on = tr > 0.0
        if on and self.steering.follows_path:
            from exudyn_twt.vehicles.vehicle_3d import pursuit_arc
            pose = self.hull_pose(mbs)
            self.path_arc = pursuit_arc(self.steering.path, pose[0], self.path_arc)
            speeds = self.steering.belt_speeds(tr, pose, self.path_arc)
        else:
            speeds = self.steering.belt_speeds(max(tr, 0.0)) if on else (0.0, 0.0)
        for side, u in zip(("left", "right"), speeds):
            obj = self.servos[side]
            mbs.SetObjectParameter(obj, "damping", self.steering.damping if on else 0.0)
            mbs.SetObjectParameter(obj, "velocityOffset", u / self.radius if on else 0.0)

    def hull_pose(self, mbs: Any) -> tuple[np.ndarray, np.ndarray]:
        """The hull CoM's world (x, y) [m] and heading (the horizontal projection of its x axis,
        unit length) in the current state."""
        ov = exu.OutputVariableType
        p = np.asarray(mbs.GetNodeOutput(self.hull_node, ov.Position))
        A = np.asarray(mbs.GetNodeOutput(self.hull_node, ov.RotationMatrix)).reshape(3, 3)
        h = A[:2, 0] / max(math.hypot(A[0, 0], A[1, 0]), 1e-12)
        return p[:2].copy(), h

    def servo_torques(self, mbs: Any) -> dict[str, float]:
        """The servos' torques on the sprockets [N m] (+ drives forward) at the current state."""
        out = {}
        for side, obj in self.servos.items():
            out[side] = -float(mbs.GetObjectOutput(obj, exu.OutputVariableType.TorqueLocal))
        self.side_torques = out
        return out

# ---------------------------------------------------------------------------
# the model
# ---------------------------------------------------------------------------

@dataclass
class VehicleModel3D:
    """What :func:`build_vehicle_model_3d` returns.

    Attributes: ``SC``, ``mbs``, ``vehicle`` (:class:`~exudyn_twt.vehicles.vehicle_3d.Vehicle3D`),
    ``nodes`` (``hull`` and per side ``left``/``right``: dicts like the planar model's
    ``arms``, ``wheels`` (rear to front), ``idler``, ``carriage``, ``sprocket``, ``rollers``),
    ``ground_pieces`` and ``loops`` (per side: the ground segment's view and the loop handle),
    ``spans`` (per side: list of (label, view)), ``settle_time``, ``terrain`` (the left side's
    planar terrain), ``terrains`` (each side's, :func:`side_terrains`), ``soil``.
    """

    SC: Any
    mbs: Any
    vehicle: Vehicle3D
    nodes: dict
    ground_pieces: dict
    loops: dict
    spans: dict
    settle_time: float
    terrain: Any
    soil: Any
    track_variant: str
    settle_damper: int
    terrains: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)
    drive: Any = None
    model = "3d"

    @property
    def sides(self) -> tuple[str, ...]:
        return tuple(self.ground_pieces)

    def hull_state(self, configuration=exu.ConfigurationType.Current) -> dict[str, np.ndarray]:
        """Hull CoM position, velocity [m, m/s], rotation matrix and angular velocity [rad/s] (world)."""
        ov = exu.OutputVariableType
        n = self.nodes["hull"]
        get = self.mbs.GetNodeOutput
        return {"position": np.asarray(get(n, ov.Position, configuration=configuration)),
                "velocity": np.asarray(get(n, ov.Velocity, configuration=configuration)),
                "rotation": np.asarray(get(n, ov.RotationMatrix, configuration=configuration)).reshape(3, 3),
                "angular_velocity": np.asarray(get(n, ov.AngularVelocity, configuration=configuration))}

    @property
    def drive_torque(self) -> float:
        """The drive torque of the latest evaluation [N m] (both sprockets, + forward)."""
        if hasattr(self.drive, "servos"):
            return float(sum(self.side_torques().values()))
        return float(self.drive.torque_state[0])

    def side_torques(self) -> dict[str, float]:
        """Each sprocket's torque [N m] (+ forward): of the latest evaluation (torque split) or
        the servos' at the current state (speed ratio)."""
        if hasattr(self.drive, "servos"):
            return self.drive.servo_torques(self.mbs)
        return dict(self.drive.side_torques)

    def update_controller(self, t: float) -> None:
        """Integrate the speed controller's error at an accepted step (Exudyn time ``t``)."""
        drive = self.vehicle.drive
        tr = t - self.settle_time
        if not isinstance(drive, SpeedController) or tr <= 0.0:
            return
        ctrl = self.drive.controller
        st = self.hull_state()
        hx = st["rotation"][:2, 0] / max(math.hypot(*st["rotation"][:2, 0]), 1e-12)
        last = ctrl["t_last"] if ctrl["t_last"] is not None else 0.0
        ctrl["integral"] += (drive.target_speed(tr) - float(st["velocity"][:2] @ hx)) * (tr - last)
        ctrl["t_last"] = tr

    def handles(self) -> list:
        """Every track piece's view, both sides."""
        out = []
        for side in self.sides:
            out.append(self.ground_pieces[side])
            out.extend(h for _, h in self.spans[side])
        return out

    def loop_tensions(self) -> tuple[float, float]:
        """(min, max) tension over both loops [N] (last commit)."""
        from exudyn_twt.vehicles.vehicle_model import tension_range
        return tension_range(self.handles())

    def wheel_loads(self) -> dict[str, np.ndarray]:
        """Each side's roadwheel loads (vertical force of the ground segment on the wheels, rear
        to front) [N] at the last commit."""
        return {side: np.asarray(self.ground_pieces[side].last_solution.forces)[:, 1] for side in self.sides}

    def element_stats(self) -> dict[str, float]:
        """Super-element solves and their wall time, both sides."""
        out = {"segment_solves": 0, "segment_time": 0.0, "segment_force_calls": 0, "segment_jacobian_calls": 0,
               "span_solves": 0, "span_time": 0.0}
        for side in self.sides:
            st = self.ground_pieces[side].stats
            out["segment_solves"] += st.solves
            out["segment_time"] += st.solve_time
            out["segment_force_calls"] += st.force_calls
            out["segment_jacobian_calls"] += st.jacobian_calls
            for _, h in self.spans[side]:
                out["span_solves"] += h.stats.solves
                out["span_time"] += h.stats.solve_time
        return out

    def total_mass(self) -> float:
        return float(self.info["body_mass"])


def _settling_dashpot_3d(common: Context3D, v: Vehicle3D, body_mass: float, settle_damping: float) -> int:
    """Temporary hull-to-ground dashpot in all six directions (about critical for bounce, pitch
    and roll); switched off by :func:`release_settling_3d`."""
    g = v.running_gear
    stations = g.stations_rear_to_front
    kz = sum(a.vertical_stiffness for a in stations)
    kt = sum(a.vertical_stiffness * (a.wheel_centre[0] - g.hull.com[0]) ** 2 for a in stations)
    kr = kz * (0.5 * v.hull_3d.gauge) ** 2
    c_z = settle_damping * 2.0 * math.sqrt(kz * body_mass)
    c_t = settle_damping * 2.0 * math.sqrt(kt * g.hull.pitch_inertia)
    c_r = settle_damping * 2.0 * math.sqrt(kr * v.hull_3d.roll_inertia)
    mbs = common.mbs
    p = [float(common.hull_position[0]), 0.0, float(common.hull_position[1])]
    m_g = mbs.AddMarker(MarkerBodyRigid(bodyNumber=common.ground, localPosition=p))
    m_h = mbs.AddMarker(MarkerBodyRigid(bodyNumber=common.hull_body, localPosition=[0.0, 0.0, 0.0]))
    return mbs.AddObject(ObjectConnectorRigidBodySpringDamper(
        markerNumbers=[m_g, m_h], stiffness=np.zeros((6, 6)),
        damping=np.diag([c_z, c_z, c_z, c_r, c_t, c_t]), visualization=VObjectConnectorRigidBodySpringDamper(show=False)))


def solver_settings_3d(ss: Any) -> Any:
    """Adapt the 2D model's `vehicle_model.simulation_settings` ``ss`` to the 3D model (in place;
    returns it): Eigen's sparse LU.

    The 3D M1A1 has 502 unknowns (39 rigid bodies with Euler parameters and their joints) against
    the 2D model's 98: a dense LU per step doubles the run (CPU 33.0 against 16.0 s for 3 s of the
    default course). Keeping the Jacobian across steps (``modifiedNewtonJacUpdatePerStep = False``)
    is slower on the running vehicle: for 10 s, with ``maxModifiedNewtonIterations`` 2 / 3 / 5,
    34.3 / 33.3 / 31.8 s CPU (3.64 / 4.40 / 5.53 Newton iterations per step) against 29.9 s (2.48)
    with a Jacobian per step, so the Jacobian stays per step (docs/three-d.md "Speed")."""
    import exudyn as exu
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    return ss


def release_settling_3d(model: VehicleModel3D) -> None:
    """Switch the settling dashpot off (called at t = settle_time)."""
    model.mbs.SetObjectParameter(model.settle_damper, "damping", np.zeros((6, 6)))


PROFILE_SPACING = 0.05
"""Largest sample spacing [m] of a height field's profile under a side (where the field is not
piecewise linear along the side's line)."""


def course_3d(course: Any, vehicle: Vehicle3D) -> Any:
    """A course for the 3D vehicle: a name or CSV path resolved to a height field (``"twist"``,
    with the vehicle's gauge, or a CSV whose header names ``y_m``) or to a planar course (the
    2D names and x, z CSVs, under both tracks); anything else is returned as it is.
    Raises ValueError naming the course."""
    from exudyn_twt.terramechanics import height_field as hf
    from exudyn_twt.terramechanics.courses import get_course

    if not isinstance(course, (str, Path)):
        return course
    name = str(course)
    key = name.strip().lower().replace("-", "_").replace(" ", "_")
    if key in hf.height_field_names():
        return hf.get_height_field(name, gauge=vehicle.hull_3d.gauge) if key == "twist" else hf.get_height_field(name)
    if Path(name).is_file() and hf._is_height_field_csv(Path(name)):
        return hf.get_height_field(name)
    try:
        return get_course(name)
    except ValueError as exc:
        if Path(name).is_file():
            raise
        raise ValueError(f"{exc}; for the 3D vehicle also {', '.join(hf.height_field_names())} or a height-field "
                         f"CSV (columns {', '.join(hf.CSV_COLUMNS)})") from None


def side_terrains(course: Any, vehicle: Vehicle3D, x_start: float = 0.0) -> dict[str, Any]:
    """The planar terrain under each side: a 2D course (name, CSV or Terrain) under both; a 3D
    terrain (a height field, ``"twist"``, a `~exudyn_twt.terramechanics.height_field.Field`)
    sampled along each side's straight ground line y = y_s at the start (heading +x).

    The element keeps that profile along its X for the whole run: exact on a straight run and
    for a course the same across; on a turn on a height field that varies in y the plane leaves
    the sampled line (docs/three-d.md)."""
    from exudyn_twt.terramechanics import height_field as hf

    field = course_3d(course, vehicle)
    if not isinstance(field, hf.Field):
        return {side: field for side, _ in vehicle.sides}
    if isinstance(field, hf.HeightField):
        lo, hi = float(field.x[0]), float(field.x[-1])
    else:
        lo, hi = x_start - 50.0, x_start + 1000.0
    return {side: field.profile_along((0.0, y_s), 0.0, lo, hi, PROFILE_SPACING) for side, y_s in vehicle.sides}


def side_track(track: Any, share: float) -> Any:
    """One side's share of the lumped :class:`~exudyn_twt.element.track.Track`."""
    return replace(track, EA=share * track.EA, mass_per_length=share * track.mass_per_length,
                   width=share * track.width, pin_stiffness=share * track.pin_stiffness,
                   bending_stiffness=share * track.bending_stiffness)


def build_vehicle_model_3d(vehicle: Vehicle3D | str = "m1a1_3d", course: Any = None, soil: Any = None, *,
                           track_variant: str = "adaptive", settle_time: float = 0.8, x_start: float = 0.0,
                           record_interval: float | None = None, settle_damping: float = 1.0,
                           graphics: bool = False, post_step: Callable | None = None,
                           min_pitch_fraction: float = 0.25, track_inertia: bool = True,
                           track_elements: int | None = None, track_adaptive: bool | None = None,
                           segment_tolerance: float | None = None,
                           lumped_soil_width: bool = False, side_slope: float = 0.0) -> VehicleModel3D:
    """Build and assemble the Exudyn model of the 3D ``vehicle`` on ``course`` and ``soil``.

    Parameters as :func:`~exudyn_twt.vehicles.vehicle_model.build_vehicle_model` (a 2D course
    lies under both tracks), and

    lumped_soil_width : bool
        False (default): each side's soil law at its own track width (Bekker's k_c / b with
        the physical b). True: the planar lumped model's law (k_c / (2 b)), by giving each
        side k_c / 2; with it a straight run equals the planar run (Bekker soils only).
    side_slope : float
        alpha [rad], |alpha| < pi/2 (default 0): the ground is a plane tilted by alpha about
        the x axis, modelled in the ground's frame, where the terrain stays as given and
        gravity tilts: every body's gravity is g (0, -sin(alpha), -cos(alpha)), so for
        alpha > 0 the downhill side is -y (the right track's side) and the left track is the
        upper one. The track pieces (massless, quasi-static, in the vertical plane of their
        side) carry their weight in-plane with g cos(alpha); the lateral part of the whole
        track's weight, m_track g sin(alpha), acts on the hull, which carries the track
        loops' inertia and moves them sideways (guide horns). The initial vertical placement
        of the wheels (a static settle with the full g) is not tilted: the settling dashpot
        takes up the difference (spec three-d.md Sec. 4 check 5; docs/three-d.md 6.5).
    """
    from exudyn_twt.terramechanics.courses import get_course
    from exudyn_twt.vehicles import vehicle_model as vm

    if isinstance(vehicle, str):
        vehicle = load_vehicle(vehicle)
    if not isinstance(vehicle, Vehicle3D):
        raise TypeError(f"build_vehicle_model_3d: {getattr(vehicle, 'name', vehicle)!r} is not a 3D vehicle "
                        "(its file has no [vehicle] model = \"3d\"); build_vehicle_model builds planar ones")
    alpha = _side_slope(side_slope)
    if course is None:
        course = "profile4_like"
    g = vehicle.running_gear
    terrains = side_terrains(course, vehicle, x_start)
    terrain = terrains["left"]
    if soil is None:
        soil = g.soil.law
    elif isinstance(soil, str):
        soil = _soils.get(soil)
    share = vehicle.side_share
    side_soil = soil
    if lumped_soil_width:
        if not isinstance(soil, _soils.BekkerSoil):
            raise ValueError(f"lumped_soil_width=True: the planar model's law at the lumped width is a Bekker "
                             f"k_c / b; {soil.name!r} is not a Bekker soil")
        side_soil = soil.scaled(kc=share, name=f"{soil.name} (k_c x {share:g}: the lumped width's k_c / b)")

    hull_builder = RigidHull3D(g.hull)
    suspension_builder = TrailingArmTorsionBar3D(g.suspension)
    roadwheel_builder = builder_for("roadwheel", g.roadwheel)
    idler_builder = builder_for("idler", g.idler)
    tensioner_builder = TranslationalTensioner3D(g.idler.tensioner)
    sprocket_builder = builder_for("sprocket", g.sprocket)
    roller_builders = [builder_for("support_roller", r) for r in g.support_rollers]
    drive_builder = SprocketTorqueDrive3D(g.drive)
    track_builder = builder_for("track", g.track)
    for kind, b in (("hull", builder_for("hull", g.hull)), ("suspension", builder_for("suspension", g.suspension)),
                    ("tensioner", builder_for("tensioner", g.idler.tensioner)), ("drive", builder_for("drive", g.drive))):
        if type(b) not in (RigidHull, TrailingArmTorsionBar, TranslationalTensioner, SprocketTorqueDrive):
            raise ValueError(f"build_vehicle_model_3d: the {kind} template {b.record.template!r} has no 3D builder")

    track, elements, adaptive = vm.make_track(g, track_variant, elements=track_elements, adaptive=track_adaptive)
    T0 = float(g.static_track_tension())
    stations = g.stations_rear_to_front
    rw = g.roadwheel
    wheel = Wheel(rw.radius, rw.contact_stiffness)
    body_mass = vm.running_gear_mass(g)
    pieces, _ = g.track_loop()
    s_track = side_track(track, share)
    s_wheel = Wheel(rw.radius, share * rw.contact_stiffness)
    # one side carries its share of everything (the running gear with its share of the track's mass)
    g_side = replace(g, track=replace(g.track, mass_per_length=share * g.track.mass_per_length))
    # the hull starts at the higher of the two sides' static placements (each on its own terrain):
    # symmetric in the sides, so mirrored terrain starts mirrored; the settling finds the roll
    placements = {}
    for side, _ in vehicle.sides:
        t_side = terrains[side]
        placements[side] = next((placements[s] for s in placements if terrains[s] is t_side), None) or \
            vm._vertical_placement(g_side, s_track, elements, adaptive, share * T0, s_wheel, pieces,
                                   share * body_mass, t_side, side_soil, x_start)
    dz = max(p[0] for p in placements.values())
    _, span_len, wrapped_mass, transmitted = placements["left"]
    wrapped_mass /= share
    m_track, I_loop = vm._track_inertia(g, pieces, track_inertia)

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    if post_step is not None:
        mbs.SetPostStepUserFunction(post_step)
    ground = mbs.AddObject(ObjectGround())
    g_n = GRAVITY * math.cos(alpha)                    # normal to the ground (GRAVITY exactly at alpha = 0)
    common = Context3D(mbs=mbs, ground=ground, shift=np.array([x_start, dz]), graphics=graphics, gravity=g_n,
                       gravity_vector=[0.0, -GRAVITY * math.sin(alpha), -g_n],
                       # the box between the tracks, so that the tracks show (graphics only)
                       hull_width=2.0 * min(abs(y) for _, y in vehicle.sides) - share * g.track.width)
    hull_builder.build(common, hull_inertia_3d(vehicle, m_track, I_loop), g.hull.mass + m_track)
    sides = [SideContext(common, side, y_s, share, m_track) for side, y_s in vehicle.sides]
    for ctx in sides:
        vm.build_running_gear(ctx, stations, suspension_builder, roadwheel_builder, idler_builder, tensioner_builder,
                              sprocket_builder, roller_builders)
    m_hw = mbs.AddMarker(MarkerBodyPosition(bodyNumber=common.hull_body, localPosition=[0.0, 0.0, 0.0]))
    # the pieces' weight (normal to the ground) acts through the pieces; all of the track's lateral weight on the hull
    mbs.AddLoad(LoadForceVector(markerNumber=m_hw, loadVector=[0.0, 0.0, (m_track - wrapped_mass) * g_n]))
    settle = _settling_dashpot_3d(common, vehicle, body_mass, settle_damping)
    drive_builder.sprocket_radius = g.sprocket.radius
    drive_builder.sprocket_position = g.sprocket.position
    drive_builder.build_sides(common, sides, settle_time, vehicle.steering)
    if isinstance(vehicle.steering, SERVO_STEERINGS):
        def servo_pre_step(mbs_, t, _d=drive_builder):      # the system is new: no pre-step to chain
            _d.set_targets(mbs_, t)
            return True

        mbs.SetPreStepUserFunction(servo_pre_step)
    loops, grounds, spans = {}, {}, {}
    for ctx in sides:
        h_loop, h_seg, sp = track_builder.build(
            ctx, track=s_track, elements=elements, adaptive=adaptive, pretension=share * T0, soil=side_soil,
            terrain=terrains[ctx.side], wheel=s_wheel, contact_stiffness=share * rw.contact_stiffness,
            idler_radius=g.idler.radius, sprocket_radius=g.sprocket.radius,
            roller_radii=[r.radius for r in g.support_rollers], min_pitch_fraction=min_pitch_fraction,
            soil_memory=None, record_interval=record_interval, segment_tolerance=segment_tolerance)
        loops[ctx.side], grounds[ctx.side], spans[ctx.side] = h_loop, h_seg, sp
    mbs.Assemble()
    nodes: dict = {"hull": common.hull_node}
    for ctx in sides:
        nodes[ctx.side] = {k: ctx.nodes[k] for k in ("arms", "wheels", "idler", "carriage", "sprocket", "rollers")}
    return VehicleModel3D(
        SC=SC, mbs=mbs, vehicle=vehicle, nodes=nodes, ground_pieces=grounds, loops=loops, spans=spans,
        settle_time=float(settle_time), terrain=terrain, terrains=terrains, soil=soil, track_variant=track_variant,
        settle_damper=settle, drive=drive_builder,
        info={"body_mass": body_mass, "static_tension": T0, "dz": dz, "x_start": x_start,
              "span_length": span_len, "transmitted_weight": 2 * transmitted, "wrapped_track_mass": wrapped_mass,
              "elements": elements, "adaptive": adaptive, "track": track, "side_track": s_track,
              "side_soil": side_soil, "track_inertia_mass": m_track, "track_pitch_inertia": I_loop,
              "symbolic": common.symbolic, "lumped_soil_width": bool(lumped_soil_width),
              "side_slope": alpha, "gravity_vector": list(common.gravity_vector)})


def _side_slope(alpha: Any) -> float:
    """The checked side-slope angle [rad] of :func:`build_vehicle_model_3d`."""
    try:
        a = float(alpha)
    except (TypeError, ValueError):
        raise ValueError(f"side_slope = {alpha!r}: must be an angle in rad") from None
    if isinstance(alpha, bool) or not (math.isfinite(a) and abs(a) < 0.5 * math.pi):
        raise ValueError(f"side_slope = {alpha!r}: must be a finite angle in rad with |side_slope| < pi/2 "
                         "(the ground's tilt about the x axis)")
    return a
