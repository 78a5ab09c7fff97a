"""Spec three-d.md Sec. 4 check 6: the 3D M1A1 over a twist course (LETE sand).

Course: `height_field.twist_course` with the vehicle's gauge, 5 cm raised-cosine bumps 1.5 m
long, the first under the left track (y = +B/2) centred on the rear roadwheel at the start,
the second under the right track 8 m further on (each under the other side's flat). The
vehicle settles on the first bump (dashpot, 0.8 s), then drives at 1.5 m/s (speed-ratio servos,
0.3 s ramp): the rear wheel rolls off the bump, the hull rolls freely on flat ground under both
tracks until the front right wheel reaches the second bump.

Roll convention: roll = atan2(R_zy, R_zz) of the hull's rotation matrix R (body to world;
x forward, y left, z up); a rotation about +x by theta has R_zy = sin(theta), R_zz = cos(theta),
so roll > 0 lifts the left side (+y) (checked on `RotationMatrixX` below).

Measured (2 ms steps, 3.25 s, about 12 .. 30 s wall): static roll on the first bump +3.46 mrad
(left up); the free roll after it: zero crossings 0.423 and 0.423 s apart, 1.18 Hz; roll on the
second bump -2.66 mrad (right up) by the end (at 1 ms steps: 3.454, 1.175 Hz, -2.669 mrad). No step halved (adaptive steps allowed), the
elements' rejected steps, unsolved trials and commit re-solves 0; each side's ground load
>= 215 kN (a quarter of its share is 70 kN). At rest (flat, a 30 kN m roll-torque pulse of 50 ms,
`test_roll_at_rest_against_the_estimate`): 1.174 Hz, 0.75 % from the estimate's held limit
(undamped, 1.166 Hz).

Independent roll frequency (`roll_mode_estimate`, a linear (y, roll) model of the hull on its
suspension): roll stiffness k_roll = sum over both sides' stations of k_eff (B/2)^2, k_eff the
station's vertical stiffness at the wheel (torsion bar through the arm geometry,
`vertical_stiffness`) in series with the soil under its wheel (Bekker plate of one wheel
spacing, n W_i / z_i), less the overturning W_s h_c of the sprung weight over the wheel
centres; inertia the hull file's roll inertia with the track loops' m_t (B/2)^2 and the
hull-fixed wheels; damping the stations' dampers' c (B/2)^2. Its two limits: lateral free
(roll about the CoM) 1.43 Hz, lateral held at the wheel centres with the force at the ground
(the element's kinematics: lateral slip of the wheel centre, force and roll moment at the
ground points) 1.13 Hz, both damped. The measured frequency lies between them (1.18 Hz); the
Janosi lateral restraint of a driving track (j_y with the reversals of docs/theory.md "Lateral
shear") has no closed-form dynamic stiffness, and the measured roll centre (0.65 m below the CoM, above the
wheel centres, 0.8 m) says it is not the held limit: so the check is the bracket, and the
number is recorded for the comparison with a sharper model (docs/three-d.md 6.6).
"""
from __future__ import annotations

import dataclasses
import logging
import math

import numpy as np
import pytest

import exudyn as exu
from exudyn.rigidBodyUtilities import RotationMatrixX

from exudyn_twt.terramechanics import closed_forms as cf
from exudyn_twt.terramechanics.height_field import twist_course
from exudyn_twt.vehicles.model_3d import build_vehicle_model_3d, release_settling_3d
from exudyn_twt.vehicles.vehicle import GRAVITY, load_vehicle
from exudyn_twt.vehicles.vehicle_3d import hull_inertia_3d, speed_ratio_steering
from exudyn_twt.vehicles.vehicle_model import newton_absolute_tolerance, simulation_settings

_LOG = logging.getLogger(__name__)      # the measured numbers (pytest --log-cli-level=INFO shows them)
SETTLE = 0.8
DT = 2e-3
SPEED = 1.5
HEIGHT, BASE, START, SPACING = 0.05, 1.5, -3.0, 8.0


def roll_angle(R: np.ndarray) -> float:
    """Hull roll [rad], positive left side up (atan2(R_zy, R_zz))."""
    return math.atan2(R[2, 1], R[2, 2])


def test_roll_convention():
    R = np.asarray(RotationMatrixX(0.1))
    assert roll_angle(R) == pytest.approx(0.1, rel=1e-14)
    left = R @ np.array([0.0, 1.0, 0.0])           # the hull's left (+y) point goes up
    assert left[2] > 0.0


def roll_mode_estimate(vehicle, wheel_loads: dict) -> dict:
    """Independent estimate of the roll mode (see the module docstring): (frequency [Hz], damping
    ratio) of the roll-dominated mode of the linear (y, roll) model at the two limits of the
    lateral restraint, and its parts."""
    g = vehicle.running_gear
    share = vehicle.side_share
    B2 = 0.5 * vehicle.hull_3d.gauge
    stations = g.stations_rear_to_front
    soil = g.soil.law
    b = share * g.track.width
    spacing = abs(stations[1].wheel_centre[0] - stations[0].wheel_centre[0])
    k_roll = c_roll = 0.0
    for side in ("left", "right"):
        for a, W in zip(stations, wheel_loads[side]):
            k_st = share * a.vertical_stiffness
            z = cf.plate_sinkage(soil, float(W), b, spacing)
            k_soil = soil.n * float(W) / z
            k_roll += B2 * B2 / (1.0 / k_st + 1.0 / k_soil)
            c_roll += share * a.vertical_damping * B2 * B2
    m_track = g.track.mass
    hull_fixed = g.idler.mass + g.sprocket.mass + sum(r.mass for r in g.support_rollers)
    I = float(hull_inertia_3d(vehicle, m_track, 0.0)[0, 0]) + hull_fixed * B2 * B2
    m_s = g.hull.mass + m_track + hull_fixed                     # moves with the hull
    h_c = g.hull.com[1] - stations[0].wheel_centre[1]            # CoM over the wheel centres
    h_g = h_c + g.roadwheel.radius                               # over the ground
    k_eff = k_roll - m_s * GRAVITY * h_c

    def damped(I_eff):
        wn = math.sqrt(k_eff / I_eff)
        zeta = c_roll / (2.0 * math.sqrt(k_eff * I_eff))
        return wn * math.sqrt(1.0 - zeta * zeta) / (2.0 * math.pi), zeta

    # lateral free (no lateral force): the hull rolls about its CoM, the supports (wheel centres) swing
    # sideways with it by h_c th, so the overturning W_s h_c acts as well
    free = damped(I)
    # wheel centres held sideways (the element's slip is theirs) and the lateral force at the ground:
    # m y'' = F, I th'' = -k_eff th + h_g F, y = -h_c th  ->  (I + m_s h_c h_g) th'' = -k_eff th
    held = damped(I + m_s * h_c * h_g)
    return {"k_roll": k_roll, "c_roll": c_roll, "inertia": I, "sprung_mass": m_s, "h_c": h_c, "h_g": h_g,
            "free": free, "held": held}


def _zero_crossings(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    i = np.flatnonzero(y[:-1] * y[1:] < 0.0)
    return t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])


def test_twist_course_roll_sign_and_frequency():
    v = load_vehicle("m1a1_3d")
    v = dataclasses.replace(v, steering=speed_ratio_steering([0.0, 0.3, 60.0], [0.0, SPEED, SPEED], [1.0, 1.0, 1.0],
                                                             2.0e6))
    course = twist_course(height=HEIGHT, base=BASE, spacing=SPACING, count=2, start=START, gauge=v.hull_3d.gauge,
                          first="left", run_in=20.0, run_out=30.0)
    rec = []
    state = {"model": None, "released": False, "settled_loads": None}

    def post(mbs_, t):
        m = state["model"]
        if m is None:
            return True
        if not state["released"] and t >= SETTLE - 1e-9:
            state["settled_loads"] = {k: np.array(x) for k, x in m.wheel_loads().items()}
            release_settling_3d(m)
            state["released"] = True
        s = m.hull_state()
        loads = m.wheel_loads()
        lo, _ = m.loop_tensions()
        rec.append([t, s["position"][0], roll_angle(s["rotation"]), min(float(np.min(x)) for x in loads.values()), lo,
                    min(float(np.sum(x)) for x in loads.values())])
        return True

    model = build_vehicle_model_3d(v, course=course, settle_time=SETTLE, post_step=post)
    state["model"] = model
    rear = model.vehicle.running_gear.stations_rear_to_front[0].wheel_centre[0]
    for side, expect in (("left", HEIGHT), ("right", 0.0)):      # the first bump is under the left track
        assert float(model.terrains[side].height(np.array([START + 0.5 * BASE]))[0]) == pytest.approx(expect)
    assert START + 0.5 * BASE == pytest.approx(rear, abs=0.05)
    end = 2.45
    ss = simulation_settings(SETTLE + end, DT, adaptive=True, absolute_tolerance=newton_absolute_tolerance(
        model.info["track"].EA))
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    model.mbs.SolveDynamic(ss, storeSolver=True)
    it = model.mbs.sys["dynamicSolver"].it
    h = np.array(rec)
    t, x, roll, wmin, tmin, side_load = h.T

    # sign: settled on the left bump the left side is up; on the right bump the right side
    static = float(roll[t < SETTLE][-1])
    front = model.vehicle.running_gear.stations_rear_to_front[-1].wheel_centre[0]
    right_start = START + SPACING
    on_right = x + front > right_start + 0.3 * BASE
    # frequency: the free window, the rear wheel off the first bump + 0.05 m, the front right wheel
    # short of the second
    free = (t > SETTLE) & (x + rear > START + BASE + 0.05) & (x + front < right_start)
    z = _zero_crossings(t[free], roll[free])
    half = np.diff(z)
    f = 1.0 / (2.0 * float(np.mean(half)))
    est = roll_mode_estimate(model.vehicle, state["settled_loads"])
    _LOG.info(f"twist: static roll on the left bump {static * 1e3:.3f} mrad; roll on the right bump "
          f"{float(np.min(roll[on_right])) * 1e3:.3f} mrad; free roll crossings {np.round(z, 4)}, half periods "
          f"{np.round(half, 4)} s, {f:.4f} Hz; estimate: lateral free {est['free'][0]:.4f} Hz (zeta "
          f"{est['free'][1]:.3f}), held {est['held'][0]:.4f} Hz (zeta {est['held'][1]:.3f}); k_roll "
          f"{est['k_roll']:.4g} N m/rad, I {est['inertia']:.4g} kg m^2, c_roll {est['c_roll']:.4g} N m s/rad; "
          f"steps {it.currentStepIndex}, rejected {it.rejectedAutomaticStepSizeSteps}, min wheel load "
          f"{np.min(wmin):.0f} N at {t[np.argmin(wmin)]:.3f} s, min tension {np.min(tmin):.0f} N at "
          f"{t[np.argmin(tmin)]:.3f} s; after 0.1 s: {np.min(wmin[t > 0.1]):.0f} N, {np.min(tmin[t > 0.1]):.0f} N; least side load "
          f"{np.min(side_load[t > 0.1]):.0f} N")
    assert static > 2e-3                                         # left side up
    assert np.any(on_right) and float(np.min(roll[on_right])) < -5e-4
    assert len(z) >= 3
    assert est["held"][0] * 0.97 <= f <= est["free"][0]
    assert np.max(np.abs(half - np.mean(half))) < 0.1 * np.mean(half)     # one frequency
    # nothing lost, no step rejected
    assert it.rejectedAutomaticStepSizeSteps == 0
    assert abs(it.currentTime - (SETTLE + end)) < 1e-9
    assert it.currentStepIndex == int(round((SETTLE + end) / DT)) + 1
    for side in model.sides:
        st = model.loops[side].stats
        assert st.rejected_steps == 0 and st.unsolved_trials == 0 and st.commit_resolves == 0
    # each side's ground carries at least a quarter of its static share at every step (no side
    # lifted off); single wheels may see a small downward pull of the band (recorded, not checked)
    weight = (model.info["body_mass"] + model.info["track_inertia_mass"]) * GRAVITY
    assert np.min(side_load[t > 0.1]) > 0.25 * 0.5 * weight
    assert np.all(np.isfinite(h))


def test_roll_at_rest_against_the_estimate():
    """The parked vehicle on flat ground, released after settling, a 30 kN m roll torque on the
    hull for 50 ms, then free (the lateral shear's to-and-fro within its elastic range, docs/theory.md
    "Lateral shear": j_y accumulates): the roll rings at 1.174 Hz (half periods 0.431, 0.420 s), damping ratio 0.094 from the decay,
    against the held limit of `roll_mode_estimate`: 1.166 Hz undamped (+0.75 %; the measured
    damping shifts it by 0.4 %; the estimate's own damping ratio from the stations' dampers,
    0.23, is not what the run shows: recorded in docs/three-d.md 6.6). Tolerance 5 %: the
    lateral restraint is the Janosi tangent, finite (28 MN/m), which the limit takes as rigid, and
    the unsprung parts' share of the motion is approximate. (With the earlier law that restarted j_y
    at every reversal the same run rang at 1.263 Hz, damping ratio 0.145.)"""
    import sys
    from pathlib import Path
    here = str(Path(__file__).resolve().parent)
    if here not in sys.path:
        sys.path.insert(0, here)
    from _lateral_law import parked_vehicle
    from exudyn.itemInterface import LoadTorqueVector, MarkerBodyRigid
    from exudyn_twt.terramechanics.terrain import Terrain

    pulse, width, end = 3.0e4, 0.05, 1.5
    rec = []
    state = {"model": None, "released": False, "loads": None}

    def post(mbs_, t):
        m = state["model"]
        if m is None:
            return True
        if not state["released"] and t >= SETTLE - 1e-9:
            state["loads"] = {k: np.array(x) for k, x in m.wheel_loads().items()}
            release_settling_3d(m)
            state["released"] = True
        rec.append([t, roll_angle(m.hull_state()["rotation"])])
        return True

    model = build_vehicle_model_3d(parked_vehicle(), course=Terrain.flat(), settle_time=SETTLE, post_step=post)
    state["model"] = model
    mbs = model.mbs
    hull = [i for i in range(mbs.systemData.NumberOfObjects()) if mbs.GetObject(i)["objectType"] == "RigidBody"
            and int(mbs.GetObject(i)["nodeNumber"]) == int(model.nodes["hull"])][0]
    marker = mbs.AddMarker(MarkerBodyRigid(bodyNumber=hull, localPosition=[0.0, 0.0, 0.0]))
    mbs.AddLoad(LoadTorqueVector(markerNumber=marker, loadVector=[0.0, 0.0, 0.0], loadVectorUserFunction=lambda
                                 mbs_, t, load: [pulse if SETTLE <= t < SETTLE + width else 0.0, 0.0, 0.0]))
    mbs.SetPreStepUserFunction(lambda mbs_, t: model.drive.set_targets(mbs_, t) or True)
    mbs.Assemble()
    ss = simulation_settings(SETTLE + end, DT, absolute_tolerance=newton_absolute_tolerance(model.info["track"].EA))
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    mbs.SolveDynamic(ss)
    h = np.array(rec)
    t, roll = h.T
    free = t > SETTLE + width + 0.05
    z = _zero_crossings(t[free], roll[free])
    half = np.diff(z)
    f = 1.0 / (2.0 * float(np.mean(half)))
    est = roll_mode_estimate(model.vehicle, state["loads"])
    fh, zh = est["held"]
    f_undamped = fh / math.sqrt(1.0 - zh * zh)
    peaks = [abs(float(np.max(np.abs(roll[(t > a) & (t < b)])))) for a, b in zip(z[:-1], z[1:])]
    zeta = float(np.mean([math.log(p0 / p1) for p0, p1 in zip(peaks[:-1], peaks[1:])])) / math.pi
    _LOG.info(f"roll at rest (accumulated j_y): crossings {np.round(z, 4)}, half periods {np.round(half, 4)} s, {f:.4f} Hz, "
          f"damping ratio {zeta:.3f} (peaks {np.round(np.array(peaks) * 1e3, 4)} mrad); estimate held {f_undamped:.4f} Hz "
          f"undamped ({fh:.4f} damped at zeta {zh:.3f}), free {est['free'][0]:.4f} Hz")
    assert len(z) >= 3
    assert roll[free][0] > 0.0                                   # the +x torque lifted the left side first
    assert abs(f / f_undamped - 1.0) <= 0.05
