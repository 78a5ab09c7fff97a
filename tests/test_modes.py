"""Linear modes (exudyn_twt.studies.modes): closed forms, the track element's terms, the settled M1A1."""
from __future__ import annotations

import math

import numpy as np
import pytest

from exudyn_twt.terramechanics import soils

import exudyn as exu
from exudyn.itemInterface import (
    CoordinateSpringDamper, LoadMassProportional, MarkerBodyMass, MarkerBodyPosition, MarkerNodeCoordinate,
    NodePointGround, NodeRigidBody2D, ObjectGround, ObjectRigidBody2D, RevoluteJoint2D,
)

from exudyn_twt.studies.modes import harmonic_response, linear_system, modes, settled_vehicle, vehicle_modes


def _body(mbs, position, mass, inertia):
    n = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[position[0], position[1], 0.0]))
    b = mbs.AddObject(ObjectRigidBody2D(nodeNumber=n, mass=mass, inertia=inertia))
    return n, b


def _ground_coordinate(mbs):
    n = mbs.AddNode(NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    return mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n, coordinate=0))


def _coordinate(mbs, node, k):
    return mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=k))


def _hold(mbs, node, coordinates, stiffness=1e9):
    """Stiff springs on the listed coordinates of ``node`` (to ground)."""
    g = _ground_coordinate(mbs)
    for k in coordinates:
        mbs.AddObject(CoordinateSpringDamper(markerNumbers=[g, _coordinate(mbs, node, k)], stiffness=stiffness))


def _oscillating(lam_list, below=1e3):
    return sorted((lk for lk in lam_list if lk.imag > 0 and abs(lk) < below), key=abs)


def test_quarter_car_matches_its_characteristic_polynomial():
    # sprung mass on a spring-damper on an unsprung mass on a tyre spring (vertical only):
    # det(lambda^2 M + lambda C + K) = 0 is a quartic with closed-form coefficients
    m1, m2, k1, c1, k2 = 400.0, 50.0, 2.0e4, 1.5e3, 2.0e5
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n1, _ = _body(mbs, (0.0, 1.0), m1, 1.0)
    n2, _ = _body(mbs, (0.0, 0.5), m2, 1.0)
    for n in (n1, n2):
        _hold(mbs, n, (0, 2))
    g = _ground_coordinate(mbs)
    mbs.AddObject(CoordinateSpringDamper(markerNumbers=[_coordinate(mbs, n2, 1), _coordinate(mbs, n1, 1)],
                                         stiffness=k1, damping=c1))
    mbs.AddObject(CoordinateSpringDamper(markerNumbers=[g, _coordinate(mbs, n2, 1)], stiffness=k2))
    mbs.Assemble()
    found, _, _ = modes(linear_system(mbs))
    roots = np.roots([m1 * m2, c1 * (m1 + m2), k1 * (m1 + m2) + k2 * m1, c1 * k2, k1 * k2])
    expected = _oscillating(roots)
    got = [m.eigenvalue for m in found if m.frequency < 100.0]
    assert len(got) == 2
    for a, b in zip(got, expected):
        assert a == pytest.approx(b, rel=1e-8)
    # frequency and damping ratio as |lambda| / 2 pi and -Re / |lambda|
    lo = found[0]
    assert lo.frequency == pytest.approx(abs(expected[0]) / (2 * math.pi), rel=1e-8)
    assert lo.damping_ratio == pytest.approx(-expected[0].real / abs(expected[0]), rel=1e-8)
    # the low mode moves the sprung mass, the high one the unsprung mass
    assert lo.energy[1] > 0.9 and found[1].energy[4] > 0.9
    # a harmonic force F on the unsprung mass (Cramer's rule on the 2 x 2 dynamic stiffness)
    system = linear_system(mbs)
    f = np.zeros(system.size, dtype=complex)
    f[4] = 1.0e3
    freqs = [0.5, 3.0, 11.0, 40.0]
    x = harmonic_response(system, f, freqs)
    for xi, fr in zip(x, freqs):
        w = 2 * math.pi * fr
        a11 = k1 - w * w * m1 + 1j * w * c1
        a22 = k1 + k2 - w * w * m2 + 1j * w * c1
        a12 = -(k1 + 1j * w * c1)
        det = a11 * a22 - a12 * a12
        assert xi[1] == pytest.approx(-a12 * 1.0e3 / det, rel=1e-6)
        assert xi[4] == pytest.approx(a11 * 1.0e3 / det, rel=1e-6)
    with pytest.raises(ValueError, match="force must have shape"):
        harmonic_response(system, np.zeros(3), freqs)


def test_arm_on_a_revolute_joint_includes_the_joint_force_stiffness():
    # a rigid arm hanging from a ground pivot under gravity, a torsion spring-damper at the
    # pivot: omega^2 = (k_t + m g l) / (I_cm + m l^2), zeta = c_t / (2 sqrt(k_t_eff I_p)).
    # The m g l part is the joint force's geometric stiffness (Exudyn's ODE2 Jacobian
    # leaves it out: without it omega^2 = k_t / I_p).
    m, l, I_cm, k_t, c_t, gz = 200.0, 0.5, 4.0, 3.0e3, 40.0, 9.81
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.AddObject(ObjectGround())
    n, b = _body(mbs, (0.0, -l), m, I_cm)
    mg = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground, localPosition=[0.0, 0.0, 0.0]))
    mb = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b, localPosition=[0.0, l, 0.0]))
    mbs.AddObject(RevoluteJoint2D(markerNumbers=[mg, mb]))
    mbs.AddObject(CoordinateSpringDamper(markerNumbers=[_ground_coordinate(mbs), _coordinate(mbs, n, 2)],
                                         stiffness=k_t, damping=c_t))
    mbs.AddLoad(LoadMassProportional(markerNumber=mbs.AddMarker(MarkerBodyMass(bodyNumber=b)),
                                     loadVector=[0.0, -gz, 0.0]))
    mbs.Assemble()
    # the joint force m g (Lagrange multiplier) from a short damped run to rest
    ss = exu.SimulationSettings()
    ss.timeIntegration.endTime, ss.timeIntegration.numberOfSteps = 0.01, 10
    ss.solution.file.write = False
    mbs.SolveDynamic(ss)
    found, _, _ = modes(linear_system(mbs))
    assert len(found) == 1
    Ip = I_cm + m * l * l
    k_eff = k_t + m * gz * l
    omega = math.sqrt(k_eff / Ip)
    assert found[0].frequency == pytest.approx(omega / (2 * math.pi), rel=1e-6)
    assert found[0].damping_ratio == pytest.approx(c_t / (2 * math.sqrt(k_eff * Ip)), rel=1e-6)


@pytest.fixture(scope="module")
def settled_m1a1():
    """The M1A1 on flat LETE sand after a 0.6 s damped settling phase, and its modes."""
    model = settled_vehicle("m1a1", "flat", settle_time=0.6)
    return model, vehicle_modes(model)


def test_track_shear_is_a_stiffness_independent_of_the_step(settled_m1a1):
    model, _ = settled_m1a1
    K1 = linear_system(model.mbs, step=1e-3).stiffness
    K2 = linear_system(model.mbs, step=4e-3).stiffness
    scale = float(np.abs(K1).max())
    # equal to the element's convergence (its internal solve is warm-started differently)
    assert float(np.abs(K1 - K2).max()) <= 1e-8 * scale
    K0 = linear_system(model.mbs, shear="none").stiffness
    assert float(np.abs(K1 - K0).max()) > 1e-3 * scale         # the shear term is there
    # as a damper it grows with the step the integrator takes
    C1 = linear_system(model.mbs, shear="damping", step=1e-3).damping
    C2 = linear_system(model.mbs, shear="damping", step=2e-3).damping
    C0 = linear_system(model.mbs, shear="none").damping
    assert np.allclose(C2 - C0, 2.0 * (C1 - C0), rtol=1e-9, atol=1e-9 * np.abs(C2).max())


def test_the_undamped_soil_leaves_the_wheel_hop_nearly_undamped():
    # the soil's vertical damping set to 0 (the paper's elastic Bekker soil): the hop of
    # stations 3-6 rings with damping ratios below 0.05 (measured 0.000-0.003 before the soil
    # had a damping, docs/vehicle-run.md "The 19 Hz mode")
    soil = soils.get("LETE sand").scaled(vertical_damping=0)
    table = vehicle_modes(settled_vehicle("m1a1", "flat", soil, settle_time=0.6))
    hop = [m for m in table.below(25.0) if m.frequency > 15.0 and abs(m.damping_ratio) < 0.05]
    assert len(hop) >= 4 and all(18.0 < m.frequency < 22.0 for m in hop)


def test_settled_m1a1_has_soil_damped_wheel_hop_modes_near_19_hz(settled_m1a1):
    _, table = settled_m1a1
    # the middle roadwheels spin freely: zero eigenvalues, not modes
    assert table.zero_eigenvalues >= 2
    # the soil's vertical damping (R = 3e4 Pa s/m) damps the hop of stations 3-6: measured
    # damping ratios 0.092-0.104 at 19.4-20.6 Hz
    hop = [m for m in table.below(25.0) if m.frequency > 15.0 and 0.05 < m.damping_ratio < 0.2]
    assert len(hop) >= 4
    for m in hop:
        assert 18.0 < m.frequency < 22.0
        # wheel hop of the undamped stations 3-6: their wheels and arms hold the kinetic energy
        middle = sum(e for b, e in m.participation.items()
                     if b in {f"{kind} {s}" for kind in ("wheel", "arm") for s in (3, 4, 5, 6)})
        assert middle > 0.7
    # the damped stations' wheel hop is heavily damped
    for s in (2, 7):
        m = max(table.below(25.0), key=lambda md: md.participation[f"wheel {s}"])
        assert m.damping_ratio > 0.3
    # hull bounce and pitch near the suspension's closed forms (soil in series: a little lower)
    v = settled_m1a1[0].vehicle
    bounce = max(table.below(5.0), key=lambda md: table.body_motion(md, "hull")[1])
    pitch = max(table.below(5.0), key=lambda md: table.body_motion(md, "hull")[2])
    assert bounce.frequency == pytest.approx(v.bounce_frequency(), rel=0.05)
    assert pitch.frequency == pytest.approx(v.pitch_frequency(), rel=0.05)
    assert 0.05 < bounce.damping_ratio < 0.5 and 0.05 < pitch.damping_ratio < 0.5
    text = table.to_markdown(40.0)
    assert text.count("\n") == len(table.below(40.0)) + 1


def test_linearising_leaves_the_simulation_where_it_was(settled_m1a1):
    model, _ = settled_m1a1
    handle = model.info["loop_handle"]
    t_accepted = handle._t_accepted
    sd = model.mbs.systemData
    init = exu.ConfigurationType.Initial
    q_init = np.array(sd.GetODE2Coordinates(init))
    linear_system(model.mbs)
    assert handle._t_accepted == t_accepted
    assert np.array_equal(np.array(sd.GetODE2Coordinates(init)), q_init)
    with pytest.raises(ValueError, match="shear must be one of"):
        linear_system(model.mbs, shear="viscous")
    with pytest.raises(ValueError, match="step must be a positive"):
        linear_system(model.mbs, step=0.0)


def test_fixed_step_refuses_a_bad_step(settled_m1a1):
    handle = settled_m1a1[0].info["loop_handle"]
    with pytest.raises(ValueError, match="dt must be a finite number"):
        with handle.fixed_step(-1.0):
            pass
    assert handle._fixed_dt is None


@pytest.mark.parametrize("args, message", [
    (["--settle-time", "0"], "--settle-time must be a finite number > 0 s"),
    (["--max-frequency", "nan"], "--max-frequency must be a finite number > 0 Hz"),
    (["--step", "0.5", "--settle-time", "0.1"], "--step 0.5 s is longer than --settle-time"),
    (["--soil", "snow"], "cannot carry the M1A1"),
    (["--course", "nowhere"], "--course nowhere"),
])
def test_twt_modes_refuses_bad_input_in_one_line(args, message, capsys):
    from exudyn_twt.app import cli
    assert cli.main(["modes", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and message in err


def test_twt_modes_prints_the_mode_table(capsys):
    from exudyn_twt.app import cli
    assert cli.main(["modes", "--settle-time", "0.3", "--max-frequency", "25"]) == 0
    out = capsys.readouterr().out
    assert "| f [Hz] | damping ratio [-] |" in out
    rows = [line for line in out.splitlines() if line.startswith("| ") and "Hz" not in line]
    freqs = [float(line.split("|")[1]) for line in rows]
    assert freqs == sorted(freqs) and max(freqs) < 25.0
    assert any(19.0 < f < 21.0 for f in freqs)
