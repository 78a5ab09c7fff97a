"""Full-vehicle model (exudyn_twt.vehicles.vehicle_model) and the main job (exudyn_twt.runs.run).

Short runs only: a settling phase of a fraction of a second, a few tenths of a second
of driving, and the one-way mode (prescribed wheel motion into a segment alone).
"""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import exudyn as exu

from exudyn_twt.terramechanics import soils
from exudyn_twt.terramechanics.closed_forms import plate_sinkage
from exudyn_twt.runs.run import CSV_COLUMNS, run
from exudyn_twt.support.spectra import spectrum
from exudyn_twt.element.segment import TrackSegment
from exudyn_twt.element.statics import settle_wheels
from exudyn_twt.terramechanics.terrain import Terrain
from exudyn_twt.element.track import Wheel
from exudyn_twt.vehicles.vehicle import GRAVITY, load_vehicle
from exudyn_twt.vehicles.vehicle_model import (
    build_vehicle_model, make_track, one_way, release_settling, rolling_table, simulation_settings,
)


@pytest.fixture(scope="module")
def settled():
    """The M1A1 on flat LETE sand after a 1.0 s damped settling phase (no drive).

    The ground force swings about the weight with a period of about 1.5 s while the
    vehicle settles: +2.2 % at 0.6 s, +0.35 % at 1.0 s with the pin stiffness of the
    vehicle file (-0.04 % and -0.6 % for free pins)."""
    m = build_vehicle_model("m1a1", "flat", settle_time=1.0, record_interval=0.05)
    m.mbs.SolveDynamic(simulation_settings(1.0, 2e-3), solverType=exu.DynamicSolverType.GeneralizedAlpha)
    return m


def _modelled_weight(m) -> float:
    """Weight of all bodies plus the whole track loop (pieces and wrapped parts) [N]."""
    mpl = m.info["track"].mass_per_length
    length = sum(float(h.last_solution.length) for h in m.handles())
    return (m.total_mass() + mpl * length + m.info["wrapped_track_mass"]) * GRAVITY


def test_static_equilibrium_on_flat_ground(settled):
    m = settled
    q, v = m.hull_state()
    assert np.abs(v[:2]).max() < 2e-2 and abs(v[2]) < 1e-2          # nearly at rest
    sol = m.segment.last_solution
    W = _modelled_weight(m)
    # the soil carries the whole vehicle (bodies + track) within 1 %
    assert sol.ground_force[1] == pytest.approx(W, rel=1e-2)
    assert abs(sol.ground_force[0]) < 0.01 * W
    # the wheels carry the bodies and the free spans: sum F_Z = W - segment weight (1 %)
    seg_weight = m.info["track"].mass_per_length * GRAVITY * float(sol.length)
    assert sol.forces[:, 1].sum() == pytest.approx(W - seg_weight, rel=1e-2)
    # every piece of the loop in tension, near the adjuster's static tension
    lo, hi = m.loop_tensions()
    T0 = m.info["static_tension"]
    assert lo > 0.5 * T0
    # (with the pins' bending stiffness the spans settle 12-20 % below the adjuster's
    # design tension: measured 0.80 T0 front roadwheel -> idler, 0.87 T0 on the others)
    for lab, T in m.span_tensions().items():
        assert 0.75 * T0 < T < 1.25 * T0, lab


def test_sinkage_against_the_plate_estimate(settled):
    # Bekker plate of the ground segment's length under the whole weight: z0. Under a
    # pitch track on 7 roadwheels the pressure peaks under the wheels, so the maximum
    # sinkage is several times z0 and the mean over the contact is above z0; stated
    # accuracy: mean sinkage within [1, 4] z0, max within [2, 8] z0 (z0 ~ 6 mm).
    m = settled
    sol = m.segment.last_solution
    g = sol.ground
    z0 = plate_sinkage(m.soil, load=sol.ground_force[1], width=m.info["track"].width,
                       length=m.vehicle.ground_segment_length)
    inside = (g.x >= m.wheel_states()[0, 0]) & (g.x <= m.wheel_states()[-1, 0])
    mean_sink = float(np.average(g.sinkage[inside], weights=g.weight[inside]))
    assert 1.0 * z0 < mean_sink < 4.0 * z0
    assert 2.0 * z0 < float(g.sinkage.max()) < 8.0 * z0


@pytest.fixture(scope="module")
def driven(tmp_path_factory):
    """A short run on flat ground with a strong sprocket torque (3e4 N m from 0.05 s)."""
    out = tmp_path_factory.mktemp("run")
    veh = load_vehicle("m1a1").with_drive({"template": "TorqueProfile", "time": [0.0, 0.05, 10.0],
                                           "torque": [0.0, 3.0e4, 3.0e4]})
    s = run(veh, "flat", duration=0.4, out=out, settle_time=0.4, sample_interval=0.01, progress=False,
            gif=True, gif_interval=0.1, snapshot_times=[0.2])
    return out, s


def _csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def test_vehicle_accelerates_under_torque(driven):
    out, s = driven
    assert s["status"] == "ok", s["error"]
    cols, data = _csv(out / "timeseries.csv")
    d = dict(zip(cols, data.T))
    # ideal a = T / r / m_eff = 3e4 / 0.3372 / 58978 = 1.5 m/s^2 (minus resistance)
    v_end = d["speed_m_s"][-1]
    assert 0.15 < v_end < 0.65
    assert d["speed_m_s"][-1] > d["speed_m_s"][len(d["speed_m_s"]) // 2] > d["speed_m_s"][0] - 1e-3
    assert d["hull_x_m"][-1] > d["hull_x_m"][0] + 0.03
    # traction forward on the soil
    assert np.mean(d["ground_Fx_N"][d["t_s"] > 0.1]) > 1e4
    # the track stays in tension all around the loop
    assert np.all(d["tension_min_N"] > 0.0)
    assert d["sprocket_torque_N_m"][-1] == pytest.approx(3e4)


def test_results_folder(driven):
    out, s = driven
    cols, data = _csv(out / "timeseries.csv")
    assert cols == CSV_COLUMNS
    assert data.shape[0] == 41 and abs(data[0, 0]) < 1e-9
    for name in ("speed.png", "displacement.png", "wheel4_force.png", "wheel4_spectrum.png", "track.gif",
                 "pressure.npz", "wheels.npz", "summary.txt", "snapshot_t00.20.png"):
        assert (out / name).exists(), name
    js = json.loads((out / "summary.json").read_text())
    for key in ("max_speed", "wheel4_peak_force", "wheel4_rms_force", "max_sinkage", "tension_min",
                "tension_max", "wall_time", "real_time_factor", "element_calls", "element_time"):
        assert np.isfinite(js[key]), key
    assert js["element_calls"] > 0
    z = np.load(out / "pressure.npz")
    assert z["pressure"].shape[0] == z["t"].size > 0


class _FailAfter:
    """Wraps a segment; its solve raises once Exudyn's time passes ``t_fail``."""

    def __init__(self, seg, mbs, t_fail):
        self._seg, self._mbs, self._t = seg, mbs, t_fail
        self.n_wheels = seg.n_wheels

    def solve(self, q, qdot=None, dt=0.0, jacobian=True):
        if self._mbs.systemData.GetTime() > self._t:
            from exudyn_twt.element.segment import TrackSolveError
            raise TrackSolveError("injected failure", residual=1.5e-3, iterations=60)
        return self._seg.solve(q, qdot, dt, jacobian=jacobian)

    def commit(self, sol):
        return self._seg.commit(sol)

    def __getattr__(self, name):
        return getattr(self._seg, name)


def test_failure_keeps_the_results_and_names_time_element_residual(tmp_path):
    def hook(model):
        loop = model.info["loop_handle"].segment        # the TrackLoop: piece 0 is the ground segment
        seg, idx = loop.pieces[0]
        loop.pieces[0] = (_FailAfter(seg, model.mbs, 0.1 + 0.15), idx)

    s = run("m1a1", "flat", duration=1.0, out=tmp_path, settle_time=0.1, sample_interval=0.01, progress=False,
            gif=False, figures=False, model_hook=hook)
    assert s["status"] == "failed"
    msg = s["error"]
    assert "groundSegment" in msg and "t = 0.15" in msg and "1.500e-03" in msg
    cols, data = _csv(tmp_path / "timeseries.csv")
    assert 10 <= data.shape[0] <= 17 and data[-1, 0] <= 0.15 + 1e-9       # the first 0.15 s kept
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "failed"


# ---------------------------------------------------------------------------
# one-way mode
# ---------------------------------------------------------------------------

def _seven_wheel_segment(variant="adaptive", q=None):
    v = load_vehicle("m1a1")
    tr, el, ad = make_track(v, variant)
    if q is None:
        q = np.column_stack([np.arange(7) * 0.76, np.full(7, 0.3175 - 0.02), np.zeros(7)])
    return TrackSegment([Wheel(0.3175, 3e8)] * 7, tr, q, soil=soils.get("LETE sand"), terrain=Terrain.flat(),
                        elements=el, adaptive=ad, pretension=8e4), q


def test_one_way_reproduces_direct_solves():
    seg, q0 = _seven_wheel_segment()
    t, q = rolling_table(q0, 0.3175, 2.0, 0.05, 5e-3, accel=1.0)
    q[:, 3, 1] -= 0.004 * np.sin(40 * t)                  # a wheel moving vertically too
    res = one_way(seg, t, q)
    ref, _ = _seven_wheel_segment()
    qd = np.gradient(q, t, axis=0)
    for i in range(t.size):
        sol = ref.solve(q[i], qd[i], 0.0 if i == 0 else t[i] - t[i - 1])
        ref.commit(sol)
        np.testing.assert_allclose(res.forces[i], sol.forces, rtol=1e-9, atol=1e-6)
    assert np.all(res.tension_min > 0) and np.all(res.max_sinkage > 0)


@pytest.mark.parametrize("variant", ["adaptive", "band"])
def test_spectrum_peak_at_pitch_passage_frequency(variant):
    # constant speed on flat ground, one-way: the adaptive pitch track loads the
    # central wheel at v / pitch, the band does not
    seg, q0 = _seven_wheel_segment(variant)
    q0, _ = settle_wheels(seg, q0, np.full(7, 75e3))
    seg, _ = _seven_wheel_segment(variant, q0)
    speed = 4.0
    t, q = rolling_table(q0, 0.3175, speed, 0.5, 2e-3)
    res = one_way(seg, t, q)
    sel = t > 0.1
    f, A = spectrum(t[sel], res.forces[sel, 3, 1])
    fp = speed / 0.19
    near = (f > 0.8 * fp) & (f < 1.2 * fp)
    mean = float(np.mean(res.forces[sel, 3, 1]))
    if variant == "adaptive":
        k = int(np.argmax(A[1:])) + 1
        assert abs(f[k] - fp) < 0.15 * fp
        assert A[near].max() > 0.03 * mean
    else:
        assert A[near].max() < 1e-4 * mean


def test_release_settling_switches_the_dashpot_off(settled):
    m = settled
    release_settling(m)
    assert np.allclose(m.mbs.GetObjectParameter(m.settle_damper, "damping"), 0.0)


def test_default_command_is_the_main_run(monkeypatch):
    from exudyn_twt.app import cli
    from exudyn_twt.runs import run as run_module
    seen = {}

    def fake_main(args):
        seen.update(vars(args))
        return 0

    monkeypatch.setattr(run_module, "main", fake_main)
    assert cli.main(["--duration", "1", "--track", "band"]) == 0
    assert seen["duration"] == 1.0 and seen["track"] == "band" and seen["vehicle"] == "m1a1"
    assert seen["course"] == "profile4_like" and seen["drive"] == "file" and seen["out"] == "twt-results"


def test_native_station_spring_is_the_road_arm_law():
    # the torsion bar, damper and stops are one CoordinateSpringDamperExt (no Python
    # callback); its force must be -(RoadArm.spring_torque + stop_torque - c q_t)
    from exudyn.itemInterface import MarkerNodeCoordinate, NodeGenericODE2

    from exudyn_twt.vehicles.vehicle_model import _add_station_spring
    arm = load_vehicle("m1a1").stations_rear_to_front[0]
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nodes = [mbs.AddNode(NodeGenericODE2(referenceCoordinates=[0.0], initialCoordinates=[0.0],
                                         initialCoordinates_t=[0.0], numberOfODE2Coordinates=1)) for _ in range(2)]
    markers = [mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n, coordinate=0)) for n in nodes]
    oc = _add_station_spring(mbs, arm, *markers)
    mbs.Assemble()
    lower, upper = arm.jounce_stop - arm.arm_angle, arm.rebound_stop - arm.arm_angle
    for q in np.linspace(lower - 0.05, upper + 0.05, 11):
        for qt in (0.0, 0.3):
            c = mbs.systemData.GetODE2Coordinates()
            c[1] = q
            mbs.systemData.SetODE2Coordinates(c)
            ct = mbs.systemData.GetODE2Coordinates_t()
            ct[1] = qt
            mbs.systemData.SetODE2Coordinates_t(ct)
            d = mbs.systemData.GetDataCoordinates()     # the stop state Exudyn's PostNewton sets
            d[2] = q - lower if q < lower else (q - upper if q > upper else 0.0)
            mbs.systemData.SetDataCoordinates(d)
            th = arm.arm_angle + q
            torque = arm.spring_torque(th) + arm.stop_torque(th) - arm.damper_rate * qt
            f = mbs.GetObjectOutput(oc, exu.OutputVariableType.Force)
            assert f == pytest.approx(-torque, rel=1e-12, abs=1e-6)
