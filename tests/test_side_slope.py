"""Spec three-d.md Sec. 4 check 5: the 3D M1A1 at rest on a side slope (LETE sand).

``build_vehicle_model_3d(side_slope=alpha)`` tilts gravity on every body (level terrain,
g (0, -sin, -cos): downhill is -y). The vehicle is parked (sprockets held to the hull by the
speed-ratio servos at zero speed), settles with the dashpot (0.8 s), is released. Closed forms
(`closed_forms.side_slope_*`) with m = 57 200 kg (W = 561.1 kN) and the element's own contact
area A (both tracks, b times the length of the points with pressure > 0):

- creep, 15 deg: j* = 6.86 mm; the wheels shift 7.42 mm (1.08 j*), the lateral force 144.6 kN
  = W sin (0.4 %) (docs/three-d.md 6.5);
- slide, 40 deg: 1.7175 m/s^2 against a = g (sin - cos tan phi) - c A / m = 1.672 (+2.7 %);
- critical angle 31.6 deg, between 30 deg (held, decelerating) and 33 deg (slides, 0.345 m/s^2).

Half step (1 ms): creep 7.45 mm, slide 1.71750 m/s^2. Closed forms' unit tests first.
"""
from __future__ import annotations

import logging
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import exudyn as exu

from exudyn_twt.terramechanics import closed_forms as cf
from exudyn_twt.terramechanics.terrain import Terrain
from exudyn_twt.vehicles.model_3d import build_vehicle_model_3d, release_settling_3d
from exudyn_twt.vehicles.vehicle import GRAVITY
from exudyn_twt.vehicles.vehicle_model import simulation_settings

_HERE = str(Path(__file__).resolve().parent)
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)

from _lateral_law import parked_vehicle  # noqa: E402

_LOG = logging.getLogger(__name__)      # the measured numbers (pytest --log-cli-level=INFO shows them)
SETTLE = 0.8
DT = 2e-3


# ---------------------------------------------------------------------------
# the closed forms
# ---------------------------------------------------------------------------

W0, C0, PHI0, A0, K0 = 5.6e5, 1.3e3, math.radians(31.1), 5.8, 0.012


def test_creep_shift_balances_the_downhill_weight():
    for deg in (0.0, 5.0, 15.0, 25.0, 31.0):
        a = math.radians(deg)
        j = cf.side_slope_creep_shift(a, W0, C0, PHI0, A0, K0)
        F = cf.side_slope_lateral_resistance(a, W0, C0, PHI0, A0)
        assert F == pytest.approx(C0 * A0 + W0 * math.cos(a) * math.tan(PHI0), rel=1e-15)
        assert F * (1.0 - math.exp(-j / K0)) == pytest.approx(W0 * math.sin(a), rel=1e-13, abs=1e-9)
        assert j == cf.side_slope_creep_shift(-a, W0, C0, PHI0, A0, K0)        # the magnitude, either side
    assert cf.side_slope_creep_shift(0.0, W0, C0, PHI0, A0, K0) == 0.0


def test_critical_angle_and_slide_acceleration():
    ac = cf.side_slope_critical_angle(W0, C0, PHI0, A0)
    assert PHI0 < ac < PHI0 + math.radians(2.0)
    F = cf.side_slope_lateral_resistance(ac, W0, C0, PHI0, A0)
    assert W0 * math.sin(ac) == pytest.approx(F, rel=1e-13)
    assert cf.side_slope_critical_angle(W0, 0.0, PHI0, A0) == pytest.approx(PHI0, rel=1e-15)
    assert cf.side_slope_critical_angle(W0, W0 / A0, PHI0, A0) == 0.5 * math.pi      # c A = W: holds anywhere
    with pytest.raises(ValueError, match="slides"):
        cf.side_slope_creep_shift(ac + 1e-9, W0, C0, PHI0, A0, K0)
    m = W0 / 9.81
    assert cf.side_slope_slide_acceleration(ac, m, C0, PHI0, A0) == pytest.approx(0.0, abs=1e-12)
    a = math.radians(35.0)
    got = cf.side_slope_slide_acceleration(a, m, C0, PHI0, A0)
    assert got == pytest.approx(9.81 * (math.sin(a) - math.cos(a) * math.tan(PHI0)) - C0 * A0 / m, rel=1e-14)
    assert got > 0.0 > cf.side_slope_slide_acceleration(math.radians(20.0), m, C0, PHI0, A0)


@pytest.mark.parametrize("call, message", [
    (lambda: cf.side_slope_creep_shift(0.5 * math.pi, W0, C0, PHI0, A0, K0), "pi/2"),
    (lambda: cf.side_slope_creep_shift(float("nan"), W0, C0, PHI0, A0, K0), "finite"),
    (lambda: cf.side_slope_creep_shift(0.1, W0, C0, PHI0, A0, 0.0), "shear_modulus"),
    (lambda: cf.side_slope_lateral_resistance(0.1, -1.0, C0, PHI0, A0), "weight"),
    (lambda: cf.side_slope_lateral_resistance(0.1, W0, C0, 0.5 * math.pi, A0), "friction_angle"),
    (lambda: cf.side_slope_critical_angle(0.0, C0, PHI0, A0), "weight"),
    (lambda: cf.side_slope_slide_acceleration(0.1, 0.0, C0, PHI0, A0), "mass"),
])
def test_closed_forms_refuse_bad_input(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_builder_refuses_a_bad_slope():
    for bad in (0.5 * math.pi, -2.0, float("nan"), "steep"):
        with pytest.raises(ValueError, match="side_slope"):
            build_vehicle_model_3d("m1a1_3d", course=Terrain.flat(), side_slope=bad)


# ---------------------------------------------------------------------------
# the 3D model
# ---------------------------------------------------------------------------

def run_on_slope(deg: float, end: float, dt: float = DT, settle: float = SETTLE) -> dict:
    """Build the parked vehicle on a side slope of ``deg`` degrees, settle (dashpot), release,
    run ``end`` s more; the history at every accepted step."""
    model = build_vehicle_model_3d(parked_vehicle(), course=Terrain.flat(), settle_time=settle,
                                   side_slope=math.radians(deg))
    mbs = model.mbs
    ov = exu.OutputVariableType
    wheels = [n for s in model.sides for n in model.nodes[s]["wheels"]]
    y0 = np.array([mbs.GetNodeOutput(n, ov.Position, configuration=exu.ConfigurationType.Initial)[1]
                   for n in wheels])
    hist = []
    done = [False]

    def pre(mbs_, t):
        model.drive.set_targets(mbs_, t)
        if not done[0] and t >= settle:
            release_settling_3d(model)
            done[0] = True
        s = model.hull_state()
        R = s["rotation"]
        yw = np.array([mbs_.GetNodeOutput(n, ov.Position)[1] for n in wheels]) - y0
        fy = 0.0
        for sd in model.sides:
            sol = model.ground_pieces[sd].last_solution
            if sol is not None and sol.lateral is not None:
                fy += float(np.sum(sol.lateral.forces))
        hist.append([t, s["position"][0], s["position"][1], s["velocity"][1], math.atan2(R[2, 1], R[2, 2]),
                     float(np.mean(yw)), fy])
        return True

    mbs.SetPreStepUserFunction(pre)
    mbs.SolveDynamic(simulation_settings(settle + end, dt))
    h = np.array(hist)
    mass = model.info["body_mass"] + model.info["track_inertia_mass"]
    soil = model.info["side_soil"]
    b = model.info["side_track"].width
    area = normal = full = 0.0
    jy = []
    for sd in model.sides:
        sol = model.ground_pieces[sd].last_solution
        g = sol.ground
        c = g.pressure > 0.0
        area += b * float(np.sum(g.weight[c]))
        normal += b * float(np.sum(g.pressure * g.weight))
        # the full-mobilisation quadrature of the element's own records (cohesion ramp h(z) included)
        x = np.clip(g.sinkage / soil.onset_sinkage, 0.0, 1.0)
        ramp = x * x * (3.0 - 2.0 * x)                                # the smoothstep ramp of _soil_laws
        full += b * float(np.sum((soil.cohesion * ramp + g.pressure * math.tan(soil.friction_angle)) * g.weight))
        jy.append(sol.lateral.shear_displacement[c])
    return {"t": h[:, 0], "x": h[:, 1], "y": h[:, 2], "vy": h[:, 3], "roll": h[:, 4], "y_wheels": h[:, 5],
            "Fy": h[:, 6], "mass": mass, "soil": soil, "area": area, "normal": normal, "full": full, "jy": np.concatenate(jy), "model": model}


def _closed(r: dict, deg: float) -> dict:
    """The closed forms with the run's mass, soil and the element's own contact area."""
    s = r["soil"]
    a = math.radians(deg)
    W = r["mass"] * GRAVITY
    out = {"W": W, "W_sin": W * math.sin(a),
           "F_max": cf.side_slope_lateral_resistance(a, W, s.cohesion, s.friction_angle, r["area"]),
           "alpha_c": cf.side_slope_critical_angle(W, s.cohesion, s.friction_angle, r["area"]),
           "a_slide": cf.side_slope_slide_acceleration(a, r["mass"], s.cohesion, s.friction_angle, r["area"],
                                                       GRAVITY)}
    if a < out["alpha_c"]:
        out["j_star"] = cf.side_slope_creep_shift(a, W, s.cohesion, s.friction_angle, r["area"], s.shear_modulus)
    return out


def _window(r: dict, lo: float, hi: float | None = None) -> np.ndarray:
    t = r["t"]
    return (t >= SETTLE + lo) & (t <= (t[-1] if hi is None else SETTLE + hi))


def _acceleration(r: dict, key: str, lo: float) -> float:
    m = _window(r, lo)
    return 2.0 * float(np.polyfit(r["t"][m], r[key][m], 2)[0])


def test_creep_shift_against_the_closed_form():
    """15 deg: the wheels' lateral shift (the element's j_y is the integral of the wheel centres'
    lateral velocity) over the last 0.4 s against j* = -K ln(1 - W sin / (c A + W cos tan phi))
    (A the element's contact area); measured 7.42 mm against 6.86 mm: 1.08; the lateral force
    144.6 kN = W sin alpha (0.4 %). The excess: the element's j_y is not one value over the contact
    (1.1 .. 7.6 mm; the contact ends see the track's longitudinal to-and-fro of a few mm, new labels
    start at 0) and j_x (up to 9 mm, the track's stretch under the wheels) takes part of the
    resultant: a rigid shift is the closed form's assumption. Tolerance 1.0 .. 1.2 j*; the force
    to 3 %. The small to-and-fro of a vehicle at rest stays within the elastic range of the lateral
    shear (docs/theory.md "Lateral shear", reversal: 3 K = 36 mm here), so it holds: the same run
    with j_y simply accumulated gives the same shift to 1e-6 m. (With the earlier law, which
    restarted j_y at every reversal, the vehicle ratcheted downhill: 11.7 mm at 0.8 s, 1.71 j*,
    and 13.2 mm at 1 ms steps.)"""
    deg = 15.0
    r = run_on_slope(deg, 0.8)
    cl = _closed(r, deg)
    m = _window(r, 0.4)
    shift = -float(np.mean(r["y_wheels"][m]))
    force = float(np.mean(r["Fy"][m]))
    _LOG.info(f"side slope {deg} deg: wheels' shift {shift * 1e3:.3f} mm, j* {cl['j_star'] * 1e3:.3f} mm "
              f"(ratio {shift / cl['j_star']:.3f}); lateral force {force / 1e3:.2f} kN, W sin {cl['W_sin'] / 1e3:.2f} kN, "
              f"F_max {cl['F_max'] / 1e3:.2f} kN; A {r['area']:.3f} m^2; j_y {r['jy'].min() * 1e3:.2f} .. "
              f"{r['jy'].max() * 1e3:.2f} mm; roll {r['roll'][-1]:.4f} rad")
    assert 1.0 <= shift / cl["j_star"] <= 1.2
    assert abs(force - cl["W_sin"]) <= 0.03 * cl["W_sin"]
    assert np.max(np.abs(r["vy"][m])) < 0.02                  # at rest: no slide


def test_slide_acceleration():
    """40 deg (above alpha_c = 31.6 deg): the hull's lateral acceleration, a parabola fitted to
    its y from 0.1 s after the release to the end (0.8 s), against the closed form
    a = g (sin - cos tan phi) - c A / m with the element's contact area A: measured 1.717 against
    1.672 m/s^2 (+2.7 %); the element's lateral force 263.4 kN is 99.4 % of c A + W cos tan phi
    (the contact's ends, the cohesion ramp h(z)), and the force balance (W sin - F_y) / m = 1.701
    m/s^2 is what the hull does to 1 %. Tolerances 5 % (closed form), 2 % (force balance). At
    1 ms steps: see docs/three-d.md 6.5."""
    deg = 40.0
    r = run_on_slope(deg, 0.8)
    cl = _closed(r, deg)
    acc = -_acceleration(r, "y", 0.1)
    force = float(np.mean(r["Fy"][_window(r, 0.1)]))
    balance = (cl["W_sin"] - force) / r["mass"]
    _LOG.info(f"side slope {deg} deg: acceleration {acc:.4f} m/s^2, closed form {cl['a_slide']:.4f} "
          f"({acc / cl['a_slide'] - 1:+.2%}), force balance {balance:.4f}; lateral force {force / 1e3:.1f} kN of "
          f"F_max {cl['F_max'] / 1e3:.1f} kN; A {r['area']:.3f} m^2, alpha_c {math.degrees(cl['alpha_c']):.2f} deg")
    assert cl["a_slide"] > 0.0
    assert abs(acc / cl["a_slide"] - 1.0) <= 0.05
    assert abs(acc / balance - 1.0) <= 0.02
    assert force <= cl["F_max"] * 1.005


def test_critical_angle_bracketed():
    """alpha_c = 31.6 deg (c A = 6.3 kN on the element's A, W = 561 kN) lies between a slope where
    the parked vehicle is held (30 deg: its lateral motion decelerates, fitted -0.11 m/s^2, 4.6 mm/s
    at 0.8 s after the release, shifted 52 mm against j* = 33 mm: near the critical angle the
    points that pass the elastic range 3 K = 36 mm creep at each to-and-fro, docs/theory.md "Lateral
    shear") and one where it slides away (33 deg: 0.27 m/s at 0.6 s and
    accelerating at 0.345 m/s^2; the closed form's 0.278 m/s^2 is the small difference
    W sin - F_max, the element's force is 98.7 % of F_max)."""
    below = run_on_slope(30.0, 0.8)
    above = run_on_slope(33.0, 0.6)
    cb, ca = _closed(below, 30.0), _closed(above, 33.0)
    v_below, v_above = float(below["vy"][-1]), float(above["vy"][-1])
    acc_below = -_acceleration(below, "y", 0.1)        # downhill +
    acc_above = -_acceleration(above, "y", 0.1)
    _LOG.info(f"alpha_c {math.degrees(cb['alpha_c']):.2f} / {math.degrees(ca['alpha_c']):.2f} deg; 30 deg: lateral speed "
          f"{v_below:.4f} m/s, downhill acceleration {acc_below:.3f} m/s^2, shift {-below['y_wheels'][-1] * 1e3:.1f} mm "
          f"(j* {cb['j_star'] * 1e3:.1f} mm); 33 deg: {v_above:.3f} m/s, acceleration {acc_above:.3f} m/s^2 (closed "
          f"form {ca['a_slide']:.3f})")
    assert math.radians(30.0) < cb["alpha_c"] < math.radians(33.0)
    assert math.radians(30.0) < ca["alpha_c"] < math.radians(33.0)
    assert acc_below < 0.0 and abs(v_below) < 0.03           # held: the creep slows down
    assert v_above < -0.2 and acc_above > 0.5 * ca["a_slide"]
