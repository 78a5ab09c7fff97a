"""Exudyn's own cost per step of the 3D M1A1's mechanism: redundant against minimal coordinates.

The 3D run costs 6.3x the 2D run per simulated second (docs/three-d.md "Speed"); Exudyn's
own share of a 3D step (2649 us against 291 us in 2D) is most of it, and more than the
whole budget of a 2.5x bar (2.5 x 839 us). This benchmark asks whether minimal coordinates
would remove it: the mechanism of ``build_vehicle_model_3d("m1a1_3d")`` (its 39 bodies, with
their masses, inertias and reference positions, and its 36 revolute and 2 prismatic joints,
read from the built model) is rebuilt twice with no Python in the loop:

- ``redundant``: as the model builds it, rigid bodies with Euler parameters
  (``NodeRigidBodyEP``) and Exudyn's joints (``CreateRevoluteJoint``, ``CreatePrismaticJoint``),
  Eigen's sparse LU (``model_3d.solver_settings_3d``);
- ``tree``: one ``ObjectKinematicTree`` (minimal coordinates: the hull's 3 translations and
  yaw, pitch, roll, then one coordinate per joint), Exudyn's dense LU;
- ``own``: the floor of a minimal-coordinate model of our own, the tree's 44 coordinates as one
  ``ObjectGenericODE2`` whose mass matrix, forces and Jacobian come from Python user functions
  (a linear stand-in: the tree's mass matrix at the design position, the same springs; it
  measures Exudyn's side and the callbacks, not the cost of computing M(q) and the forces).

In all three, the track and the soil are replaced by a linear 6-DOF spring-damper holding the
hull (``HULL_STIFFNESS``), the road arms' torsion bars and the tensioners by linear joint
springs (all C++ items), and the vehicle settles under gravity from its design position at
the run's step (2 ms) with the run's Newton settings (``vehicle_model.simulation_settings``).
Without the track loops' Jacobian blocks the redundant LU has less fill than in the run
(its factorization here 0.81 ms per Jacobian against 1.9 ms in the 3D run, Exudyn's timer): this is the
floor of each formulation. All three settle to the same hull sinkage (10.02 mm). Printed: unknowns, Newton iterations and Jacobians per step, CPU
time per step, and Exudyn's timers per step (factorization, Jacobian, ODE2 right-hand side).

Measured (this 2-core machine, quiet, ``--duration 2 --repeat 3``, 2026-12-22):

=========  ========  ======  =============  ========  ===  ======
variant    unknowns  us/step factorization  Jacobian  RHS  Newton
=========  ========  ======  =============  ========  ===  ======
redundant  502       1099    729            192       40   1.00
tree       44        1057    58             931       24   1.00
own        44        124     57             16        28   1.00
=========  ========  ======  =============  ========  ===  ======

The tree removes the factorization, but Exudyn has no analytic Jacobian for it: it
differentiates the tree's equations numerically over its 44 coordinates and their rates, which
costs what the LU saved. Exudyn's items therefore keep its own step above the whole 2D step
(839 us). The same 44 coordinates with the mass matrix and an analytic Jacobian supplied by us
cost 124 us per step. That is the way to a 3D run within 2.5x of the 2D run (docs/three-d.md
"Speed").

    python benchmarks/bench_mechanism_3d.py
    python benchmarks/bench_mechanism_3d.py --duration 2 --repeat 3
"""
from __future__ import annotations

import argparse
import sys
import time
from collections import deque
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

import exudyn as exu  # noqa: E402
from exudyn.itemInterface import (  # noqa: E402
    MarkerBodyPosition, MarkerBodyRigid, NodeGenericData, NodeGenericODE2, ObjectConnectorCartesianSpringDamper,
    ObjectConnectorRigidBodySpringDamper, ObjectConnectorTorsionalSpringDamper, ObjectGenericODE2,
    ObjectGround, ObjectKinematicTree,
)
from exudyn.rigidBodyUtilities import RigidBodyInertia, RotationMatrixX  # noqa: E402

HULL_STIFFNESS = (1.0e5, 1.0e5, 5.6e7, 2.0e8, 8.0e8, 1.0e5)
"""Support of the hull [N/m, N m/rad] along x, y, z and about x, y, z (the track and soil's
stand-in): vertical 14 x 4 MN/m (about 60 kN over 15 mm under each roadwheel), roll and pitch
from it over the gauge and the wheelbase; x, y and yaw hold it in place."""
HULL_DAMPING_RATIO = 0.2
"""Damping of that support, as a fraction of each direction's critical damping."""
ARM_STIFFNESS = 2.0e5
"""Torsion bar stand-in at each road-arm pivot [N m/rad]."""
ARM_DAMPING = 5.0e3
"""Its damping [N m s/rad]."""
SLIDE_STIFFNESS = 1.0e6
"""Tensioner stand-in along the prismatic joints [N/m]."""


def mechanism() -> dict:
    """The 3D M1A1's bodies and joints, read from the built model: per body its reference
    position [m], mass [kg] and inertia diagonal [kg m^2]; per joint its kind ("revolute"
    about the hull's y or "prismatic" along x) and the two bodies; the hull's body index."""
    from exudyn_twt.terramechanics.courses import get_course
    from exudyn_twt.vehicles.model_3d import build_vehicle_model_3d

    model = build_vehicle_model_3d("m1a1_3d", get_course("flat"))
    mbs = model.mbs
    hull = -1
    bodies, index = [], {}
    for i in range(mbs.systemData.NumberOfObjects()):
        o = mbs.GetObject(i)
        if o["objectType"] != "RigidBody":
            continue
        if np.any(np.abs(np.asarray(o["centerOfMass"])) > 0.0):
            raise ValueError(f"body {i}: centre of mass off its reference point")
        J = np.asarray(o["inertia"], dtype=float)
        node = mbs.GetNode(o["nodeNumber"])
        index[i] = len(bodies)
        if int(o["nodeNumber"]) == int(model.nodes["hull"]):
            hull = index[i]
        bodies.append({"position": np.asarray(node["referenceCoordinates"][:3], dtype=float),
                       "mass": float(o["mass"]), "inertia": J[:3].copy()})
    joints = []
    for i in range(mbs.systemData.NumberOfObjects()):
        o = mbs.GetObject(i)
        kind = {"JointRevoluteZ": "revolute", "JointPrismaticX": "prismatic"}.get(o["objectType"])
        if kind is None:
            continue
        pair = [index[int(mbs.GetMarker(m)["bodyNumber"])] for m in o["markerNumbers"]]
        joints.append((kind, pair[0], pair[1]))
    return {"bodies": bodies, "joints": joints, "hull": hull}


def tree_order(mech: dict) -> list[tuple[int, int, str]]:
    """(body, parent body, joint kind) from the hull outwards (parents before children)."""
    adj: dict[int, list] = {}
    for kind, a, b in mech["joints"]:
        adj.setdefault(a, []).append((b, kind))
        adj.setdefault(b, []).append((a, kind))
    order, seen, todo = [], {mech["hull"]}, deque([mech["hull"]])
    while todo:
        p = todo.popleft()
        for c, kind in adj.get(p, []):
            if c not in seen:
                seen.add(c)
                order.append((c, p, kind))
                todo.append(c)
    if len(order) != len(mech["bodies"]) - 1:
        raise ValueError("the joints do not make a tree from the hull")
    return order


def roadwheels(mech: dict, order: list) -> list[int]:
    """Bodies on a revolute joint to a body on a revolute joint to the hull (wheel on road arm)."""
    parent = {c: (p, k) for c, p, k in order}
    return [c for c, p, k in order if k == "revolute" and p != mech["hull"] and parent[p][0] == mech["hull"]
            and parent[p][1] == "revolute" and not any(pp == c for _, pp, _ in order)]


def arms(mech: dict, order: list, wheels: list[int]) -> list[int]:
    parent = {c: p for c, p, _ in order}
    return [parent[w] for w in wheels]


def hull_damping(mech: dict, k6: np.ndarray) -> np.ndarray:
    """HULL_DAMPING_RATIO of the critical damping of the hull's support, the whole vehicle's
    mass and the hull's inertia."""
    mass = sum(b["mass"] for b in mech["bodies"])
    J = mech["bodies"][mech["hull"]]["inertia"]
    inertia = np.array([mass, mass, mass, J[0], J[1], J[2]])
    return 2.0 * HULL_DAMPING_RATIO * np.sqrt(k6 * inertia)


def settings(duration: float, step: float, sparse: bool):
    from exudyn_twt.vehicles.vehicle_model import simulation_settings
    ss = simulation_settings(duration, step, adaptive=False, absolute_tolerance=1e-2)
    ss.timeIntegration.verboseMode = 0
    ss.solution.file.write = False
    ss.show.computationTime = True            # Exudyn's timers (printed by the solver when verbose)
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse if sparse else exu.LinearSolverType.EXUdense
    return ss


def build_redundant(mech: dict):
    """The mechanism in redundant coordinates (as `build_vehicle_model_3d`)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.AddObject(ObjectGround())
    order = tree_order(mech)
    objs = []
    for b in mech["bodies"]:
        objs.append(mbs.CreateRigidBody(inertia=RigidBodyInertia(mass=b["mass"], inertiaTensor=np.diag(b["inertia"])),
                                        referencePosition=b["position"].tolist(), gravity=[0.0, 0.0, -9.81]))
    axle = RotationMatrixX(-0.5 * np.pi)
    arm_set = set(arms(mech, order, roadwheels(mech, order)))
    for c, p, kind in order:
        pc = mech["bodies"][c]["position"]
        if kind == "revolute":
            mbs.CreateRevoluteJoint(itemNumbers=[objs[p], objs[c]], position=pc.tolist(), axis=[0.0, 1.0, 0.0],
                                    show=False)
        else:
            mbs.CreatePrismaticJoint(itemNumbers=[objs[p], objs[c]], position=pc.tolist(), axis=[1.0, 0.0, 0.0],
                                     show=False)
        if c in arm_set:
            local = (pc - mech["bodies"][p]["position"]).tolist()
            mp = mbs.AddMarker(MarkerBodyRigid(bodyNumber=objs[p], localHT=exu.HT(rotation=axle, translation=local)))
            mc = mbs.AddMarker(MarkerBodyRigid(bodyNumber=objs[c], localHT=exu.HT(rotation=axle,
                                                                                  translation=[0.0, 0.0, 0.0])))
            data = mbs.AddNode(NodeGenericData(initialCoordinates=[0.0], numberOfDataCoordinates=1))
            mbs.AddObject(ObjectConnectorTorsionalSpringDamper(
                markerNumbers=[mp, mc], nodeNumber=data, stiffness=ARM_STIFFNESS, damping=ARM_DAMPING))
        if kind == "prismatic":
            local = (pc - mech["bodies"][p]["position"]).tolist()
            mp = mbs.AddMarker(MarkerBodyPosition(bodyNumber=objs[p], localPosition=local))
            mc = mbs.AddMarker(MarkerBodyPosition(bodyNumber=objs[c], localPosition=[0.0, 0.0, 0.0]))
            mbs.AddObject(ObjectConnectorCartesianSpringDamper(markerNumbers=[mp, mc],
                                                               stiffness=[SLIDE_STIFFNESS, 0.0, 0.0]))
    h = mech["hull"]
    k6 = np.array(HULL_STIFFNESS)
    mg = mbs.AddMarker(MarkerBodyRigid(bodyNumber=ground, localPosition=mech["bodies"][h]["position"].tolist()))
    mh = mbs.AddMarker(MarkerBodyRigid(bodyNumber=objs[h], localPosition=[0.0, 0.0, 0.0]))
    mbs.AddObject(ObjectConnectorRigidBodySpringDamper(markerNumbers=[mg, mh], stiffness=np.diag(k6),
                                                       damping=np.diag(hull_damping(mech, k6))))
    mbs.Assemble()
    return SC, mbs, True, int(mbs.GetObject(objs[mech['hull']])["nodeNumber"])


def build_tree(mech: dict):
    """The same mechanism as one ObjectKinematicTree (minimal coordinates)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    order = tree_order(mech)
    B = mech["bodies"]
    hull = mech["hull"]
    JT = exu.JointType
    jt, parents, offsets, masses, inertias = [], [], [], [], []
    link_of = {}

    def add(joint, parent, offset, mass, inertia):
        jt.append(joint)
        parents.append(parent)
        offsets.append(list(offset))
        masses.append(mass)
        inertias.append(np.diag(inertia))
        return len(jt) - 1

    z3 = np.zeros(3)
    link = -1
    for joint in (JT.PrismaticX, JT.PrismaticY, JT.PrismaticZ, JT.RevoluteZ, JT.RevoluteY):
        link = add(joint, link, z3, 0.0, z3)
    link_of[hull] = add(JT.RevoluteX, link, z3, B[hull]["mass"], B[hull]["inertia"])
    for c, p, kind in order:
        link_of[c] = add(JT.RevoluteY if kind == "revolute" else JT.PrismaticX, link_of[p],
                         B[c]["position"] - B[p]["position"], B[c]["mass"], B[c]["inertia"])
    n = len(jt)
    kp = np.zeros(n)
    kd = np.zeros(n)
    k6 = np.array(HULL_STIFFNESS)         # x, y, z, then yaw (z), pitch (y), roll (x): the tree's order
    kp[:6] = k6[[0, 1, 2, 5, 4, 3]]
    kd[:6] = hull_damping(mech, k6)[[0, 1, 2, 5, 4, 3]]
    wheels = roadwheels(mech, order)
    for a in arms(mech, order, wheels):
        kp[link_of[a]], kd[link_of[a]] = ARM_STIFFNESS, ARM_DAMPING
    for c, p, kind in order:
        if kind == "prismatic":
            kp[link_of[c]] = SLIDE_STIFFNESS
    node = mbs.AddNode(NodeGenericODE2(referenceCoordinates=[0.0] * n, initialCoordinates=[0.0] * n,
                                       initialCoordinates_t=[0.0] * n, numberOfODE2Coordinates=n))
    tree = mbs.AddObject(ObjectKinematicTree(
        nodeNumber=node, jointTypes=jt, linkParents=parents,
        jointTransformations=exu.Matrix3DList([np.eye(3)] * n), jointOffsets=exu.Vector3DList(offsets),
        linkInertiasCOM=exu.Matrix3DList(inertias), linkCOMs=exu.Vector3DList([[0.0, 0.0, 0.0]] * n),
        linkMasses=masses, baseOffset=B[hull]["position"].tolist(), gravity=[0.0, 0.0, -9.81],
        jointPControlVector=kp.tolist(), jointDControlVector=kd.tolist(),
        jointPositionOffsetVector=[0.0] * n, jointVelocityOffsetVector=[0.0] * n))
    mbs.Assemble()
    return SC, mbs, False, int(node)


def build_own(mech: dict):
    """The floor of our own minimal-coordinate model: the tree's 44 coordinates as one
    ObjectGenericODE2 whose mass matrix, forces and Jacobian come from Python user functions
    (as a compiled model of ours would deliver them), here a linear stand-in: the tree's mass
    matrix at the design position, the same joint springs and hull support, the weight on the
    hull's z. It measures Exudyn's side and the callbacks, not physics."""
    SCt, mbst, _, _ = build_tree(mech)
    ss = settings(0.0, 1.0, False)
    ss.timeIntegration.numberOfSteps = 1
    ss.timeIntegration.endTime = 1e-9
    mbst.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    M = np.array(mbst.sys["dynamicSolver"].GetSystemMassMatrix())
    tree = next(mbst.GetObject(i) for i in range(mbst.systemData.NumberOfObjects())
                if mbst.GetObject(i)["objectType"] == "KinematicTree")
    K = np.diag(np.asarray(tree["jointPControlVector"], dtype=float))
    D = np.diag(np.asarray(tree["jointDControlVector"], dtype=float))
    n = M.shape[0]
    weight = np.zeros(n)
    weight[2] = -9.81 * sum(b["mass"] for b in mech["bodies"])
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    node = mbs.AddNode(NodeGenericODE2(referenceCoordinates=[0.0] * n, initialCoordinates=[0.0] * n,
                                       initialCoordinates_t=[0.0] * n, numberOfODE2Coordinates=n))
    out_f = np.empty(n)
    out_j = np.empty((n, n))

    def mass(mbs_, t, item, q, q_t):
        return M

    def force(mbs_, t, item, q, q_t):
        np.subtract(weight, K @ q, out=out_f)
        np.subtract(out_f, D @ q_t, out=out_f)
        return out_f

    def jacobian(mbs_, t, item, q, q_t, f, f_t):
        np.multiply(K, f, out=out_j)
        np.add(out_j, f_t * D, out=out_j)
        return out_j

    mbs.AddObject(ObjectGenericODE2(nodeNumbers=[node], massMatrixUserFunction=mass, forceUserFunction=force,
                                    jacobianUserFunction=jacobian))
    mbs.Assemble()
    return SC, mbs, False, int(node)


def measure(build, mech: dict, duration: float, step: float) -> dict:
    SC, mbs, sparse, hull = build(mech)
    ss = settings(duration, step, sparse)
    t0 = time.process_time()
    mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    cpu = time.process_time() - t0
    solver = mbs.sys["dynamicSolver"]
    it, tm = solver.it, solver.timer
    steps = max(1, int(round(it.currentTime / step)))
    n_ode2 = mbs.systemData.ODE2Size()
    n_ae = mbs.systemData.AEsize()
    jac = max(1, it.newtonJacobiCount)
    return {"unknowns": n_ode2 + n_ae, "ode2": n_ode2, "ae": n_ae, "cpu": cpu, "steps": steps,
            "newton": it.newtonStepsCount / steps, "jacobians": it.newtonJacobiCount / steps,
            "us_step": 1e6 * cpu / steps, "us_factorization": 1e6 * tm.factorization / steps,
            "us_jacobian": 1e6 * tm.totalJacobian / steps, "us_rhs": 1e6 * tm.ODE2RHS / steps,
            "us_per_jacobian": 1e6 * tm.totalJacobian / jac, "t_end": it.currentTime,
            "hull_z": float(mbs.GetNodeOutput(hull, exu.OutputVariableType.Coordinates)[2])}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=2.0, help="simulated time [s] (default 2)")
    ap.add_argument("--step", type=float, default=2e-3, help="time step [s] (default 2e-3, the run's)")
    ap.add_argument("--repeat", type=int, default=2, help="runs per variant, the least CPU time kept (default 2)")
    a = ap.parse_args(argv)
    mech = mechanism()
    print(f"mechanism of m1a1_3d: {len(mech['bodies'])} bodies, {len(mech['joints'])} joints; {a.duration:g} s at "
          f"{a.step:g} s steps, best of {a.repeat}")
    for name, build in (("redundant", build_redundant), ("tree", build_tree), ("own", build_own)):
        runs = [measure(build, mech, a.duration, a.step) for _ in range(max(1, a.repeat))]
        r = min(runs, key=lambda x: x["cpu"])
        print(f"{name:9s}  {r['unknowns']:3d} unknowns ({r['ode2']} ODE2 + {r['ae']} AE)  "
              f"Newton {r['newton']:.2f}/step  Jacobians {r['jacobians']:.2f}/step  "
              f"{r['us_step']:7.0f} us/step: factorization {r['us_factorization']:6.0f}, Jacobian "
              f"{r['us_jacobian']:6.0f} ({r['us_per_jacobian']:.0f} per Jacobian), RHS {r['us_rhs']:5.0f}; "
              f"hull sinks {-1e3 * r['hull_z']:.2f} mm")
    return 0


if __name__ == "__main__":
    sys.exit(main())
