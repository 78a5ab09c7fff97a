"""Free decay of the 4th roadwheel's hop in the settled M1A1, against the linear modes.

The vehicle settles on flat LETE sand (`exudyn_twt.studies.modes.settled_vehicle`, 1 s), its modes
are computed (`vehicle_modes`), then road arm 4 gets an angular velocity (wheel centre
moving down at ``--kick`` m/s, hull at rest) and the run continues for ``--duration`` s
with the main job's integrator settings at each ``--steps`` value. Printed: the 4th wheel's
force oscillation (RMS over 0.1 s windows), its dominant frequency, and the decay rate of
a log-linear fit of the window RMS, as an apparent damping ratio zeta = sigma / omega.

The same integrator on one undamped mass-spring at the mode's frequency (`sdof_decay`)
gives the algorithmic damping of Exudyn's generalized-alpha (spectral radius 0.6) at each
step: what a mode with no physical damping decays by in the simulation.

Run: ``python benchmarks/wheel_hop_decay.py [--steps 2e-3 1e-3 5e-4] [--duration 3.0]``
(about 15 s of CPU for the three steps).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import exudyn as exu  # noqa: E402
import exudyn.solver as exu_solver  # noqa: E402
from exudyn.itemInterface import (  # noqa: E402
    CoordinateSpringDamper, MarkerNodeCoordinate, NodePointGround, NodeRigidBody2D, ObjectRigidBody2D,
)

from exudyn_twt.studies.modes import settled_vehicle, vehicle_modes  # noqa: E402
from exudyn_twt.vehicles.vehicle_model import newton_absolute_tolerance, simulation_settings  # noqa: E402
from remesh_continuity import dominant_frequency  # noqa: E402

WINDOW = 0.1        # s, RMS window of the decay fit


def decay_fit(t: np.ndarray, y: np.ndarray, frequency: float, start: float = 0.05) -> tuple[float, np.ndarray]:
    """(apparent damping ratio [-], window RMS [same unit as y]) of an oscillation about its mean.

    RMS over consecutive ``WINDOW`` s windows from ``start`` s; sigma from a least-squares
    line through log(RMS); zeta = sigma / (2 pi frequency).
    """
    y = y - np.mean(y[t >= start])
    edges = np.arange(start, t[-1] - WINDOW + 1e-12, WINDOW)
    rms = np.array([math.sqrt(np.mean(y[(t >= a) & (t < a + WINDOW)] ** 2)) for a in edges])
    centres = edges + 0.5 * WINDOW
    slope = np.polyfit(centres, np.log(rms), 1)[0]
    return -slope / (2.0 * math.pi * frequency), rms


def sdof_decay(frequency: float, step: float, duration: float = 1.0) -> float:
    """Damping ratio [-] by which the run's integrator decays an undamped mass-spring of
    ``frequency`` [Hz] at ``step`` [s] (log of the amplitude ratio over whole periods)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    m = 300.0
    k = m * (2.0 * math.pi * frequency) ** 2
    n = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[0.0, 0.0, 0.0], initialVelocities=[0.0, 1.0, 0.0]))
    mbs.AddObject(ObjectRigidBody2D(nodeNumber=n, mass=m, inertia=1.0))
    g = mbs.AddNode(NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    mg = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=g, coordinate=0))
    for c, kc in ((0, k), (1, k), (2, k)):
        mbs.AddObject(CoordinateSpringDamper(markerNumbers=[mg, mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n,
                                                                                                   coordinate=c))],
                                             stiffness=kc))
    mbs.Assemble()
    zs = []

    def record(mbs_, t):
        zs.append((t, float(mbs_.GetNodeOutput(n, exu.OutputVariableType.Coordinates)[1])))
        return True

    mbs.SetPostStepUserFunction(record)
    mbs.SolveDynamic(simulation_settings(duration, step), solverType=exu.DynamicSolverType.GeneralizedAlpha)
    t, z = np.array(zs).T
    zeta, _ = decay_fit(t, z, frequency, start=0.0)
    return zeta


def kicked_run(step: float, duration: float, kick: float, settle_time: float = 1.0) -> dict:
    """The settled M1A1 with arm 4 kicked (wheel centre down at ``kick`` m/s), integrated for
    ``duration`` s at ``step`` s: time, 4th-wheel force and Z, and the linear mode table."""
    rec = {"t": [], "fz": [], "z": [], "on": False}
    model_box = []

    def post_step(mbs, t):
        if rec["on"]:
            sol = model_box[0].ground_piece.last_solution
            rec["t"].append(t)
            rec["fz"].append(float(sol.forces[3, 1]))
            rec["z"].append(float(model_box[0].wheel_states()[3, 1]))
        return True

    model = settled_vehicle("m1a1", "flat", settle_time=settle_time, step=step, post_step=post_step)
    model_box.append(model)
    table = vehicle_modes(model)
    mbs = model.mbs
    sd = mbs.systemData
    cur, init = exu.ConfigurationType.Current, exu.ConfigurationType.Initial
    q = np.array(sd.GetODE2Coordinates(cur))
    v = np.zeros_like(q)
    # arm 4 (rear-to-front index 3) turns about its hull pivot; the wheel centre moves with it
    arm_node, wheel_node = model.nodes["arms"][3], model.nodes["wheels"][3]
    arm_c = model.node_state(arm_node)[0][:2]
    wheel_c = model.node_state(wheel_node)[0][:2]
    pivot = 2.0 * arm_c - wheel_c
    r_w = wheel_c - pivot
    omega = -kick / r_w[0] if abs(r_w[0]) > 1e-9 else 0.0     # wheel centre Z velocity = omega * r_x = -kick
    for node, r in ((arm_node, arm_c - pivot), (wheel_node, r_w)):
        idx = list(sd.GetNodeLTGODE2(node))
        v[idx[0]], v[idx[1]] = -omega * r[1], omega * r[0]
    v[list(sd.GetNodeLTGODE2(arm_node))[2]] = omega
    sd.SetODE2Coordinates(q, configuration=init)
    sd.SetODE2Coordinates_t(v, configuration=init)
    sd.SetAECoordinates(np.array(sd.GetAECoordinates(cur)), configuration=init)
    t0 = float(sd.GetTime(cur))
    ss = simulation_settings(t0 + duration, step,
                             absolute_tolerance=newton_absolute_tolerance(model.ground_segment.track.EA))
    ss.timeIntegration.startTime = t0
    ss.timeIntegration.numberOfSteps = int(round(duration / step))
    rec["on"] = True
    threshold = exu_solver.solverCheckMemoryAllocationsThreshold
    exu_solver.solverCheckMemoryAllocationsThreshold = float("inf")    # the user functions' copies (run.py)
    try:
        mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    finally:
        exu_solver.solverCheckMemoryAllocationsThreshold = threshold
    return {"t": np.array(rec["t"]) - t0, "fz": np.array(rec["fz"]), "z": np.array(rec["z"]), "table": table}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=float, nargs="+", default=[2e-3, 1e-3, 5e-4], help="time steps [s]")
    ap.add_argument("--duration", type=float, default=3.0,
                    help="simulated time after the kick [s]; shorter than the 1 s beat of the 19.5 and 20.5 Hz "
                         "modes, the fit reads the beat as decay")
    ap.add_argument("--kick", type=float, default=0.2, help="wheel 4 centre's initial downward velocity [m/s]")
    args = ap.parse_args(argv)
    for name, value in (("--duration", args.duration), ("--kick", args.kick), *(("--steps", s) for s in args.steps)):
        if not (math.isfinite(value) and value > 0.0):
            ap.error(f"{name} must be a positive number, got {value!r}")
    print(f"{'step [ms]':>9} {'f_force [Hz]':>12} {'RMS 0.05-0.15 s [kN]':>21} {'RMS last [kN]':>14} "
          f"{'apparent zeta':>13} {'integrator zeta (SDOF)':>23}")
    table = None
    for step in args.steps:
        r = kicked_run(step, args.duration, args.kick)
        table = r["table"]
        f = dominant_frequency(r["t"], r["fz"])
        zeta, rms = decay_fit(r["t"], r["fz"], f)
        print(f"{step * 1e3:>9.2f} {f:>12.2f} {rms[0] / 1e3:>21.2f} {rms[-1] / 1e3:>14.2f} {zeta:>13.4f} "
              f"{sdof_decay(f, step):>23.4f}")
    print()
    print("linear modes of the settled vehicle (shear as stiffness), below 40 Hz:")
    print(table.to_markdown(40.0))


if __name__ == "__main__":
    main()
