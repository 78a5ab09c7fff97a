"""A 4-wheel tracked trolley in your own Exudyn model, its track in three statements.

A carrier body (2 t) on four roadwheels, each on a spring-damper to the carrier (stiff
along x: it carries the track tension; soft along y: the suspension);
a band track under the wheels on LETE sand (`add_ground_track`: the segment's reference
states are the wheel nodes' own, the end wheels turn together as the return run of a
closed track would make them); a drive torque on the rear wheel from 0.2 s on. The
trolley settles into the sand and drives forward.

Run:
    python examples/trolley.py                   # simulate 1 s, print a summary
    python examples/trolley.py --torque 0        # no drive: it settles and stays
    python examples/trolley.py --view            # ... and open SolutionViewer

No display is needed unless ``--view`` is given.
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
import exudyn.graphics as graphics
from exudyn.itemInterface import (
    CartesianSpringDamper, LoadCoordinate, LoadMassProportional, MarkerBodyMass, MarkerBodyPosition,
    MarkerNodeCoordinate, NodeRigidBody2D, RigidBody2D, VRigidBody2D,
)

import exudyn_twt as twt
from exudyn_twt.adapter.exudyn import add_ground_track

sys.path.insert(0, str(Path(__file__).resolve().parent))
from add_segment_to_model import simulation_settings  # noqa: E402  (fixed steps, full Newton)

GRAVITY = 9.81


def build_model(*, wheel_x=(0.0, 0.8, 1.6, 2.4), wheel_radius=0.3, wheel_mass=80.0, carrier_mass=2000.0,
                suspension_stiffness=1e6, suspension_damping=3e4, axle_stiffness=1e8, initial_sinkage=0.01, drive_torque=1500.0,
                drive_start=0.2, soil="LETE sand", pitch=None, couple_end_rotations=True):
    """Build the trolley; returns (SC, mbs, handle, info)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    r, k, c, kx = wheel_radius, suspension_stiffness, suspension_damping, axle_stiffness
    z_wheel = r - initial_sinkage                 # the wheel bottoms start in the sand (surface Z = 0)
    x_mid = 0.5 * (wheel_x[0] + wheel_x[-1])
    n_carrier = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[x_mid, z_wheel + 0.5, 0.0]))
    box = graphics.Quad([[-1.4, -0.1, 0], [1.4, -0.1, 0], [1.4, 0.1, 0], [-1.4, 0.1, 0]], color=[0.6, 0.6, 0.6, 1])
    b_carrier = mbs.AddObject(RigidBody2D(nodeNumber=n_carrier, mass=carrier_mass, inertia=carrier_mass,
                                          visualization=VRigidBody2D(graphicsData=[box])))
    wheel_nodes, bodies = [], [b_carrier]
    for x in wheel_x:                             # A (rear) to B (front), X increasing
        n = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[x, z_wheel, 0.0]))
        drawing = [graphics.Circle([0, 0, 0], r, color=[0.2, 0.2, 0.2, 1]),
                   graphics.Lines([[0, 0, 0], [r, 0, 0]], color=[0.2, 0.2, 0.2, 1])]
        b = mbs.AddObject(RigidBody2D(nodeNumber=n, mass=wheel_mass, inertia=0.5 * wheel_mass * r * r,
                                      visualization=VRigidBody2D(graphicsData=drawing)))
        m_c = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b_carrier, localPosition=[x - x_mid, -0.5, 0.0]))
        m_w = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b, localPosition=[0.0, 0.0, 0.0]))
        mbs.AddObject(CartesianSpringDamper(markerNumbers=[m_c, m_w], stiffness=[kx, k, 0.0], damping=[c, c, 0.0]))
        wheel_nodes.append(n)
        bodies.append(b)
    for b in bodies:
        mbs.AddLoad(LoadMassProportional(markerNumber=mbs.AddMarker(MarkerBodyMass(bodyNumber=b)),
                                         loadVector=[0.0, -GRAVITY, 0.0]))
    # drive: a torque on the rear wheel (clockwise, phi decreasing, drives forward)
    m_drive = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=wheel_nodes[0], coordinate=2))
    mbs.AddLoad(LoadCoordinate(markerNumber=m_drive, load=0.0,
                               loadUserFunction=lambda mbs_, t, load: -drive_torque if t >= drive_start else 0.0))

    # the track: three statements
    track = twt.Track(EA=2e7, mass_per_length=50.0, width=0.5, pitch=pitch)
    wheel = twt.Wheel(radius=r, contact_stiffness=2e8)
    handle = add_ground_track(mbs, wheel_nodes, wheels=wheel, track=track, soil=soil, pretension=1e4,
                              couple_end_rotations=couple_end_rotations, name="trolleyTrack")

    mbs.Assemble()
    info = {"wheel_nodes": wheel_nodes, "carrier_node": n_carrier,
            "supported_weight": (carrier_mass + len(wheel_x) * wheel_mass) * GRAVITY}
    return SC, mbs, handle, info


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end-time", type=float, default=1.0)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--torque", type=float, default=1500.0, help="drive torque on the rear wheel [N m]")
    ap.add_argument("--pitch", type=float, default=None, help="link pitch [m] for a multi-pitch track")
    ap.add_argument("--solution-file", default="solution/trolley.txt")
    ap.add_argument("--view", action="store_true", help="open mbs.SolutionViewer() afterwards")
    args = ap.parse_args(argv)

    SC, mbs, handle, info = build_model(drive_torque=args.torque, pitch=args.pitch)
    ss = simulation_settings(args.end_time, args.step, args.solution_file)
    t0 = time.perf_counter()
    mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    wall = time.perf_counter() - t0

    hist = handle.history()
    F = hist.forces[-1]
    v = mbs.GetNodeOutput(info["carrier_node"], exu.OutputVariableType.Velocity)
    print(f"simulated {args.end_time:g} s in {wall:.2f} s wall")
    print(f"carrier speed {v[0]:.3f} m/s; wheel loads [kN] {(F[:, 1] / 1e3).round(2)}; "
          f"sum F_Z / supported weight {F[:, 1].sum() / info['supported_weight']:.4f}")
    print(f"track tension [kN]: start {np.nanmax(hist.tension[0]) / 1e3:.1f}, end min "
          f"{np.nanmin(hist.tension[-1]) / 1e3:.1f} max {np.nanmax(hist.tension[-1]) / 1e3:.1f}; "
          f"max sinkage {1e3 * np.nanmax(hist.ground_sinkage[-1]):.1f} mm")
    if args.view:
        SC.visualizationSettings.general.autoFitScene = True
        mbs.SolutionViewer()
    return hist


if __name__ == "__main__":
    main()
