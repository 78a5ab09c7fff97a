"""Add a track-wheel-terrain segment to your own Exudyn model.

A two-wheel rig: a carrier body (2 t) on two vertical suspension spring-dampers over
two roadwheels; a band track segment between the wheels on LETE sand. The wheel
rotations are coupled (as the closed track loop and the sprocket would couple them in
a vehicle). The rig drops 1.5 cm into the sand and settles.

Run:
    python examples/add_segment_to_model.py                 # simulate, print a summary
    python examples/add_segment_to_model.py --view          # ... and open SolutionViewer
    python examples/add_segment_to_model.py --end-time 0.05 # shorter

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
    CartesianSpringDamper, CoordinateConstraint, LoadMassProportional, MarkerBodyMass, MarkerBodyPosition,
    MarkerNodeCoordinate, NodeRigidBody2D, ObjectGround, RigidBody2D, VRigidBody2D,
)

import exudyn_twt as twt
from exudyn_twt.terramechanics import soils
from exudyn_twt.adapter.exudyn import add_track_segment
from exudyn_twt.terramechanics.terrain import Terrain

GRAVITY = 9.81


def build_model(*, wheel_radius=0.3175, span=1.5, wheel_mass=100.0, carrier_mass=2000.0,
                suspension_stiffness=1e6, suspension_damping=2e4, ground_damping=4e4,
                initial_sinkage=0.015, soil="LETE sand", pitch=None, elements=20, jacobian=True,
                record_interval=None):
    """Build the rig; returns (SC, mbs, handle, info)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    r, k = wheel_radius, suspension_stiffness
    z_wheel = r - initial_sinkage          # wheel centre height: bottoms below the sand surface Z = 0
    z_carrier = z_wheel + 0.5

    # carrier: a 2D rigid body, starting where its own weight compresses the springs
    n_carrier = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[span / 2, z_carrier, 0.0],
                                            initialCoordinates=[0.0, -carrier_mass * GRAVITY / (2 * k), 0.0]))
    carrier_box = graphics.Quad([[-span / 2, -0.1, 0], [span / 2, -0.1, 0], [span / 2, 0.1, 0], [-span / 2, 0.1, 0]],
                                color=[0.6, 0.6, 0.6, 1.0])
    b_carrier = mbs.AddObject(RigidBody2D(nodeNumber=n_carrier, mass=carrier_mass, inertia=0.3 * carrier_mass,
                                          visualization=VRigidBody2D(graphicsData=[carrier_box])))

    # roadwheels: NodeRigidBody2D (x = X forward, y = Z up, phi counter-clockwise) + RigidBody2D
    wheel_nodes, bodies = [], [b_carrier]
    for x in (0.0, span):
        n = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[x, z_wheel, 0.0]))
        wheel_graphics = [graphics.Circle([0, 0, 0], r, color=[0.2, 0.2, 0.2, 1.0]),
                          graphics.Lines([[0, 0, 0], [r, 0, 0]], color=[0.2, 0.2, 0.2, 1.0])]  # shows rotation
        b = mbs.AddObject(RigidBody2D(nodeNumber=n, mass=wheel_mass, inertia=0.5 * wheel_mass * r * r,
                                      visualization=VRigidBody2D(graphicsData=wheel_graphics)))
        wheel_nodes.append(n)
        bodies.append(b)
        m_c = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b_carrier, localPosition=[x - span / 2, -0.5, 0.0]))
        m_w = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b, localPosition=[0.0, 0.0, 0.0]))
        mbs.AddObject(CartesianSpringDamper(markerNumbers=[m_c, m_w], stiffness=[k, k, 0.0],
                                            damping=[suspension_damping, suspension_damping, 0.0]))

    # the wheels turn together (the return run of a closed track loop would do this)
    m_phi = [mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n, coordinate=2)) for n in wheel_nodes]
    mbs.AddObject(CoordinateConstraint(markerNumbers=m_phi))

    # a velocity-only dashpot carrier-to-ground: settles the rig faster, no static force
    ground = mbs.AddObject(ObjectGround())
    m_g = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground, localPosition=[span / 2, z_carrier, 0.0]))
    m_cc = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b_carrier, localPosition=[0.0, 0.0, 0.0]))
    mbs.AddObject(CartesianSpringDamper(markerNumbers=[m_g, m_cc], stiffness=[0.0, 0.0, 0.0],
                                        damping=[ground_damping, ground_damping, 0.0]))

    for b in bodies:
        m = mbs.AddMarker(MarkerBodyMass(bodyNumber=b))
        mbs.AddLoad(LoadMassProportional(markerNumber=m, loadVector=[0.0, -GRAVITY, 0.0]))

    # the track segment: wheels, track, reference wheel states (absolute X, Z, phi)
    q_ref = np.array([[0.0, z_wheel, 0.0], [span, z_wheel, 0.0]])
    track = twt.Track(EA=2e7, mass_per_length=50.0, width=0.635, pitch=pitch)
    wheels = [twt.Wheel(r, 2e8), twt.Wheel(r, 2e8)]
    segment = twt.TrackSegment(wheels, track, q_ref, soil=soils.get(soil), terrain=Terrain.flat(),
                               elements=elements, pretension=1e4)
    handle = add_track_segment(mbs, segment, wheel_nodes, name="rigTrack", jacobian=jacobian,
                               record_interval=record_interval)
    mbs.Assemble()
    info = {"wheel_nodes": wheel_nodes, "carrier_node": n_carrier,
            "supported_weight": (carrier_mass + 2 * wheel_mass) * GRAVITY,
            "track_weight": track.mass_per_length * GRAVITY * span}
    return SC, mbs, handle, info


def simulation_settings(end_time=0.3, step=1e-3, solution_file=None):
    ss = exu.SimulationSettings()
    ss.timeIntegration.endTime = end_time
    ss.timeIntegration.numberOfSteps = max(1, int(round(end_time / step)))
    ss.timeIntegration.adaptiveStep = False        # keep steps fixed: a wrong Jacobian shows
    ss.timeIntegration.newton.useModifiedNewton = False
    ss.timeIntegration.verboseMode = 0
    ss.solution.file.write = solution_file is not None
    if solution_file is not None:
        Path(solution_file).parent.mkdir(parents=True, exist_ok=True)
        ss.solution.file.name = str(solution_file)
        ss.solution.file.writePeriod = step        # every step: the viewer replays recorded states
    return ss


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end-time", type=float, default=0.3)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--solver", choices=["GeneralizedAlpha", "TrapezoidalIndex2"], default="GeneralizedAlpha")
    ap.add_argument("--pitch", type=float, default=None, help="link pitch [m] for a multi-pitch track")
    ap.add_argument("--solution-file", default="solution/add_segment_to_model.txt")
    ap.add_argument("--view", action="store_true", help="open mbs.SolutionViewer() afterwards")
    args = ap.parse_args(argv)

    SC, mbs, handle, info = build_model(pitch=args.pitch)
    ss = simulation_settings(args.end_time, args.step, args.solution_file)
    t0 = time.perf_counter()
    mbs.SolveDynamic(ss, solverType=getattr(exu.DynamicSolverType, args.solver))
    wall = time.perf_counter() - t0

    it = mbs.sys["dynamicSolver"].it
    hist = handle.history()           # numpy arrays, one row per accepted step
    F = hist.forces[-1]
    print(f"simulated {args.end_time:g} s in {wall:.2f} s wall; "
          f"Newton iterations per step {it.newtonStepsCount / ss.timeIntegration.numberOfSteps:.2f}")
    print(f"wheel forces [N]: F_X {F[:, 0].round(1)}, F_Z {F[:, 1].round(1)}; torques [N m] {F[:, 2].round(1)}")
    print(f"sum F_Z / supported weight = {F[:, 1].sum() / info['supported_weight']:.4f}")
    print(f"track tension [N]: min {np.nanmin(hist.tension[-1]):.0f}, max {np.nanmax(hist.tension[-1]):.0f}")
    print(f"max ground pressure [kPa]: {np.nanmax(hist.ground_pressure[-1]) / 1e3:.1f}; "
          f"max sinkage [mm]: {1e3 * np.nanmax(hist.ground_sinkage[-1]):.1f}")

    if args.view:
        SC.visualizationSettings.general.autoFitScene = True
        SC.visualizationSettings.openGL.lineWidth = 2
        mbs.SolutionViewer()
    return hist


if __name__ == "__main__":
    main()
