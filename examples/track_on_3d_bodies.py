"""A track side on Exudyn 3D rigid bodies, checked against the same rig in 2D.

A hull (20 t) on seven roadwheels per side, each on a revolute joint on the hull, the
wheels driven towards 2 m/s by rotary dampers to the hull; a pitch track (0.19 m) under
each side's wheels on LETE sand with a trapezoid bump at X = 4.9 m. The 3D model has
two sides, each track with half the planar rig's width, stiffness, mass and tension; the
planar rig lumps both sides into one plane. Driven straight over a course that is the
same under both tracks, the two give the same motion and the same summed wheel loads
(``../shared/spec/three-d.md`` Sec. 4, check 1), up to the time discretisation's
difference between the 3D bodies' Euler parameters and the planar rig's angles
(second order in the step: see docs/three-d.md).

The soil is LETE sand with k_c = 0: Bekker's k_c / b makes the pressure depend on the
track width, so a track of half the width on the same soil would not carry exactly half
the load of the lumped one.

The 3D part is one call per side:

    plane = TrackPlane(hull_node, side_offset=+gauge / 2)          # left side
    add_ground_track(mbs, wheel_nodes, wheels=..., track=..., plane=plane)

Run:
    python examples/track_on_3d_bodies.py                 # 0.6 s, both models, compared
    python examples/track_on_3d_bodies.py --end-time 0.3 --step 1e-3
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

try:
    import exudyn_twt  # noqa: F401
except ImportError:  # running from a source checkout without installing the package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import exudyn as exu
from exudyn.itemInterface import (
    CoordinateSpringDamperExt, LoadMassProportional, MarkerBodyMass, MarkerBodyPosition, MarkerBodyRigid,
    MarkerNodeCoordinate, NodeGenericData, NodeRigidBody2D, ObjectConnectorTorsionalSpringDamper,
    RevoluteJoint2D, RigidBody2D,
)
from exudyn.rigidBodyUtilities import RigidBodyInertia, RotationMatrixX

import exudyn_twt as twt
from exudyn_twt.adapter.exudyn import add_ground_track
from exudyn_twt.adapter.three_d import TrackPlane
from exudyn_twt.terramechanics import soils
from exudyn_twt.terramechanics.terrain import Terrain
from exudyn_twt.vehicles.vehicle_model import simulation_settings

GRAVITY = 9.81
RADIUS = 0.3175              # roadwheel radius [m]
SPACING = 0.76               # roadwheel spacing [m]
N_WHEELS = 7
HULL_MASS = 2.0e4            # [kg]
HULL_PITCH_INERTIA = 6.0e4   # [kg m^2]
HULL_ROLL_INERTIA = 8.0e4    # [kg m^2] (3D only)
HULL_YAW_INERTIA = 9.0e4     # [kg m^2] (3D only)
WHEEL_MASS = 200.0           # both sides [kg]
WHEEL_INERTIA = 12.0         # both sides, about the axle [kg m^2]
TRACK_EA = 4.0e7             # both sides [N]
TRACK_MASS = 200.0           # both sides [kg/m]
TRACK_WIDTH = 1.2            # both sides [m]
CONTACT_STIFFNESS = 2.0e8    # both sides [N/m^2]
PRETENSION = 2.0e4           # both sides [N]
DRIVE_DAMPING = 2.0e4        # rotary damper wheel-hull, both sides [N m s/rad]
TARGET_SPEED = 2.0           # [m/s]
GAUGE = 2.6                  # track centre to centre [m]
WHEEL_Z = RADIUS - 0.004     # wheel centres at the start: 4 mm into the sand [m]
HULL_Z = WHEEL_Z + 0.6       # hull centre of mass [m]
HULL_X = 3 * SPACING         # over the middle wheel [m]


def soil():
    """LETE sand without k_c (the pressure does not depend on the track width)."""
    return soils.get("LETE sand").scaled(kc=0.0)


def terrain() -> Terrain:
    return Terrain.trapezoid(4.9, 0.03, 0.3, 0.5)


def track(share: float) -> twt.Track:
    """The track of one side (share 0.5) or of the lumped planar rig (1)."""
    return twt.Track(EA=share * TRACK_EA, mass_per_length=share * TRACK_MASS, width=share * TRACK_WIDTH, pitch=0.19)


def build_planar():
    """The planar rig (both sides lumped): (SystemContainer, mbs, hull node, track handle)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n_hull = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[HULL_X, HULL_Z, 0.0]))
    b_hull = mbs.AddObject(RigidBody2D(nodeNumber=n_hull, mass=HULL_MASS, inertia=HULL_PITCH_INERTIA))
    bodies = [b_hull]
    m_hull_phi = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n_hull, coordinate=2))
    wheels = []
    for i in range(N_WHEELS):
        n = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[i * SPACING, WHEEL_Z, 0.0]))
        b = mbs.AddObject(RigidBody2D(nodeNumber=n, mass=WHEEL_MASS, inertia=WHEEL_INERTIA))
        bodies.append(b)
        m0 = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b_hull, localPosition=[i * SPACING - HULL_X,
                                                                                 WHEEL_Z - HULL_Z, 0.0]))
        m1 = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b, localPosition=[0.0, 0.0, 0.0]))
        mbs.AddObject(RevoluteJoint2D(markerNumbers=[m0, m1]))
        m_phi = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n, coordinate=2))
        # planar angles turn counterclockwise in (X, Z): rolling forward is a negative rate
        mbs.AddObject(CoordinateSpringDamperExt(markerNumbers=[m_hull_phi, m_phi], stiffness=0.0,
                                                damping=DRIVE_DAMPING, velocityOffset=-TARGET_SPEED / RADIUS))
        wheels.append(n)
    for b in bodies:
        m = mbs.AddMarker(MarkerBodyMass(bodyNumber=b))
        mbs.AddLoad(LoadMassProportional(markerNumber=m, loadVector=[0.0, -GRAVITY, 0.0]))
    handle = add_ground_track(mbs, wheels, wheels=twt.Wheel(RADIUS, CONTACT_STIFFNESS), track=track(1.0),
                              soil=soil(), terrain=terrain(), pretension=PRETENSION, gravity=GRAVITY,
                              lazy_jacobian=True)
    mbs.Assemble()
    return SC, mbs, n_hull, handle


def build_3d():
    """The 3D rig, two sides: (SystemContainer, mbs, hull node, {"left": handle, "right": handle})."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    hull_inertia = RigidBodyInertia(mass=HULL_MASS, inertiaTensor=np.diag([HULL_ROLL_INERTIA, HULL_PITCH_INERTIA,
                                                                           HULL_YAW_INERTIA]))
    b_hull = mbs.CreateRigidBody(inertia=hull_inertia, referencePosition=[HULL_X, 0.0, HULL_Z],
                                 gravity=[0.0, 0.0, -GRAVITY])
    n_hull = mbs.GetObject(b_hull)["nodeNumber"]
    wheel_inertia = RigidBodyInertia(mass=0.5 * WHEEL_MASS, inertiaTensor=np.diag(
        [0.25 * WHEEL_INERTIA, 0.5 * WHEEL_INERTIA, 0.25 * WHEEL_INERTIA]))
    axle = RotationMatrixX(-0.5 * np.pi)          # a joint frame whose z axis is the hull's y axis
    handles = {}
    for side, y_s in (("left", 0.5 * GAUGE), ("right", -0.5 * GAUGE)):
        wheels = []
        for i in range(N_WHEELS):
            centre = [i * SPACING, y_s, WHEEL_Z]
            b = mbs.CreateRigidBody(inertia=wheel_inertia, referencePosition=centre, gravity=[0.0, 0.0, -GRAVITY])
            mbs.CreateRevoluteJoint(itemNumbers=[b_hull, b], position=centre, axis=[0.0, 1.0, 0.0])
            local = [centre[0] - HULL_X, y_s, WHEEL_Z - HULL_Z]
            m_h = mbs.AddMarker(MarkerBodyRigid(bodyNumber=b_hull, localHT=exu.HT(rotation=axle, translation=local)))
            m_w = mbs.AddMarker(MarkerBodyRigid(bodyNumber=b, localHT=exu.HT(rotation=axle, translation=[0, 0, 0])))
            data = mbs.AddNode(NodeGenericData(initialCoordinates=[0.0], numberOfDataCoordinates=1))
            # a turn about +y rolls forward
            mbs.AddObject(ObjectConnectorTorsionalSpringDamper(
                markerNumbers=[m_h, m_w], nodeNumber=data, stiffness=0.0, damping=0.5 * DRIVE_DAMPING,
                velocityOffset=TARGET_SPEED / RADIUS))
            wheels.append(mbs.GetObject(b)["nodeNumber"])
        handles[side] = add_ground_track(mbs, wheels, wheels=twt.Wheel(RADIUS, 0.5 * CONTACT_STIFFNESS),
                                         track=track(0.5), soil=soil(), terrain=terrain(),
                                         pretension=0.5 * PRETENSION, gravity=GRAVITY, lazy_jacobian=True,
                                         plane=TrackPlane(n_hull, y_s), name=f"track_{side}")
    mbs.Assemble()
    return SC, mbs, n_hull, handles


def compare(end_time: float = 0.6, step: float = 2e-3) -> dict:
    """Run both rigs; the 3D rig's differences from the planar one at ``end_time``."""
    out: dict = {}
    t0 = time.perf_counter()
    _, mbs2, n2, h2 = build_planar()
    mbs2.SolveDynamic(simulation_settings(end_time, step))
    out["wall_planar_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    _, mbs3, n3, h3 = build_3d()
    mbs3.SolveDynamic(simulation_settings(end_time, step))
    out["wall_3d_s"] = time.perf_counter() - t0
    ov = exu.OutputVariableType
    p2 = np.asarray(mbs2.GetNodeOutput(n2, ov.Position))
    v2 = np.asarray(mbs2.GetNodeOutput(n2, ov.Velocity))
    pitch2 = float(mbs2.GetNodeOutput(n2, ov.Rotation)[2])
    p3 = np.asarray(mbs3.GetNodeOutput(n3, ov.Position))
    v3 = np.asarray(mbs3.GetNodeOutput(n3, ov.Velocity))
    A3 = np.asarray(mbs3.GetNodeOutput(n3, ov.RotationMatrix)).reshape(3, 3)
    pitch3 = float(np.arctan2(A3[2, 0], A3[0, 0]))     # nose up positive, as the planar angle
    f2 = np.asarray(h2.last_solution.forces)
    f3 = np.asarray(h3["left"].last_solution.forces) + np.asarray(h3["right"].last_solution.forces)
    out.update(
        x_planar=float(p2[0]), x_3d=float(p3[0]), z_planar=float(p2[1]), z_3d=float(p3[2]),
        speed_planar=float(v2[0]), speed_3d=float(v3[0]), pitch_planar=pitch2, pitch_3d=pitch3,
        wheel_loads_planar=f2[:, 1].tolist(), wheel_loads_3d=f3[:, 1].tolist(),
        load_difference=float(np.max(np.abs(f3[:, 1] - f2[:, 1])) / np.max(np.abs(f2[:, 1]))),
        force_difference=float(np.max(np.abs(f3 - f2)) / np.max(np.abs(f2))),
        lateral_position=float(p3[1]), roll=float(np.arctan2(A3[2, 1], A3[2, 2])),
        yaw=float(np.arctan2(A3[1, 0], A3[0, 0])),
        sides_difference=float(np.max(np.abs(np.asarray(h3["left"].last_solution.forces)
                                             - np.asarray(h3["right"].last_solution.forces))) / np.max(np.abs(f2))),
        newton_iterations_3d=int(mbs3.sys["dynamicSolver"].it.newtonStepsCount) if "dynamicSolver" in mbs3.sys else None,
    )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end-time", type=float, default=0.6, help="simulated time [s] (default 0.6)")
    ap.add_argument("--step", type=float, default=2e-3, help="time step [s] (default 2e-3)")
    args = ap.parse_args(argv)
    if not (args.end_time > 0 and args.step > 0):
        ap.error(f"--end-time and --step must be > 0 s, got {args.end_time} and {args.step}")
    r = compare(args.end_time, args.step)
    print(f"after {args.end_time:g} s at {args.step:g} s steps (planar {r['wall_planar_s']:.1f} s wall, "
          f"3D {r['wall_3d_s']:.1f} s):")
    print(f"  hull X   planar {r['x_planar']:.9f} m   3D {r['x_3d']:.9f} m")
    print(f"  hull Z   planar {r['z_planar']:.9f} m   3D {r['z_3d']:.9f} m")
    print(f"  pitch    planar {r['pitch_planar']:.9e}   3D {r['pitch_3d']:.9e} rad")
    print(f"  speed    planar {r['speed_planar']:.9f}   3D {r['speed_3d']:.9f} m/s")
    print(f"  wheel loads: largest difference {r['load_difference']:.2e} of the largest load")
    print(f"  roll {r['roll']:.1e} rad, yaw {r['yaw']:.1e} rad, lateral position {r['lateral_position']:.1e} m; "
          f"left - right {r['sides_difference']:.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
