"""Tests of exudyn_twt.vehicles.vehicle and models/vehicles/m1a1.toml.

The derived quantities written in the file (static sag, bounce and pitch frequencies,
static track tension, drive acceleration) are recomputed here from the file's raw
numbers with formulas independent of the module's own helpers.
"""
from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

try:
    import tomllib
except ImportError:  # Python 3.10
    tomllib = pytest.importorskip("tomli")
from scipy.linalg import eigh
from scipy.optimize import brentq

from exudyn_twt.support._paths import models_dir
from exudyn_twt.vehicles.vehicle import (
    SpeedController,
    TorqueProfile,
    Vehicle,
    _belt,
    load_vehicle,
    vehicle_names,
)

G = 9.81
M1A1 = models_dir() / "vehicles" / "m1a1.toml"


@pytest.fixture(scope="module")
def v() -> Vehicle:
    return load_vehicle("m1a1")


@pytest.fixture(scope="module")
def raw() -> dict:
    with open(M1A1, "rb") as fh:
        return tomllib.load(fh)


def station_value(raw: dict, i: int, key: str):
    st = raw["suspension"]["stations"][i]
    return st[key] if key in st else raw["suspension"]["common"][key]


# --------------------------------------------------------------------------- loading


def test_load_by_name_and_path_agree(v):
    assert "m1a1" in vehicle_names()
    by_path = load_vehicle(M1A1)
    by_str = load_vehicle(str(M1A1))
    assert by_path == v == by_str
    assert load_vehicle("M1A1") == v


def test_m1a1_structure(v):
    assert v.name == "M1A1"
    assert len(v.stations) == 7
    assert [a.station for a in v.stations] == list(range(1, 8))
    assert [a.station for a in v.stations_rear_to_front] == list(range(7, 0, -1))
    assert len(v.support_rollers) == 2
    assert v.track.variant == "pitch" and v.track.elements == 24 and v.track.adaptive_mesh
    assert v.soil.name == "LETE sand" and not v.soil.inline
    assert isinstance(v.drive, TorqueProfile)  # the paper's prescribed torque is the default
    assert v.hull.com == (0.0, 0.0)


def test_m1a1_public_values(v):
    assert v.total_mass == pytest.approx(57200.0, rel=1e-3)
    assert 2 * v.roadwheel.radius == pytest.approx(0.635, abs=1e-4)
    c = v.wheel_centres()
    spacing = -np.diff(c[:, 0])
    assert np.all((spacing >= 0.72) & (spacing <= 0.77))
    assert np.allclose(c[:, 1], c[0, 1], atol=1e-9)  # level on flat ground
    assert 4.5 <= v.ground_segment_length <= 4.7
    assert abs(v.track.elements * v.track.pitch - v.ground_segment_length) < 0.5 * v.track.pitch
    assert v.track.width == pytest.approx(2 * 0.635)
    assert v.track.pitch == pytest.approx(0.19, abs=0.005)
    assert 76 <= v.track.shoes <= 78
    assert [a.station for a in v.stations if a.has_damper] == [1, 2, 7]
    for a in v.stations:
        assert a.travel == pytest.approx(0.38, abs=0.01)


def test_m1a1_layout(v):
    c = v.wheel_centres()
    assert v.sprocket.position[0] < c[-1, 0]  # sprocket at the rear
    assert v.idler.position[0] > c[0, 0]  # idler at the front
    # the hull CoM is at the middle of the wheel base (level static attitude)
    assert abs(c[:, 0].mean() - v.hull.com[0]) < 0.05
    # the track path around the wheels closes with shoes x pitch (1 %)
    assert v.track_loop_length() == pytest.approx(v.track.loop_length, rel=0.01)


def test_every_value_has_a_unit_and_source_comment():
    """Each numeric assignment line carries a trailing comment (unit | source)."""
    bad = []
    for lineno, line in enumerate(M1A1.read_text().splitlines(), start=1):
        s = line.strip()
        if not s or s.startswith("#") or s.startswith("["):
            continue
        key, _, rest = s.partition("=")
        value = rest.split("#", 1)[0].strip()
        if re.match(r"^[-+\[\d.]", value) and "#" not in rest:
            bad.append((lineno, s))
        if re.match(r"^[-+\[\d.]", value) and "#" in rest:
            comment = rest.split("#", 1)[1]
            if not any(w in comment for w in ("public", "estimate", "paper", "convention")):
                bad.append((lineno, s))
    assert not bad, bad


# ------------------------------------------------------- derived quantities (independent)


def test_static_sag_is_a_third_of_travel(raw):
    m_s = (raw["hull"]["mass"] + raw["sprocket"]["mass"] + raw["idler"]["mass"]
           + sum(r["mass"] for r in raw["support_rollers"]))
    n = len(raw["suspension"]["stations"])
    W = m_s * G / n
    for i in range(n):
        L = station_value(raw, i, "arm_length")
        a0 = math.radians(station_value(raw, i, "arm_angle_deg"))
        k = station_value(raw, i, "torsion_rate")
        M0 = station_value(raw, i, "torsion_preload")
        # the preload holds the design load: solve k (a_free - a) = W L cos a for a
        a_free = a0 + M0 / k
        a_eq = brentq(lambda a: k * (a_free - a) - W * L * math.cos(a), a0 - 0.3, a_free)
        assert math.degrees(abs(a_eq - a0)) < 0.2
        sag = L * (math.sin(a_free) - math.sin(a0))
        travel = L * (math.sin(math.radians(station_value(raw, i, "rebound_stop_deg")))
                      - math.sin(math.radians(station_value(raw, i, "jounce_stop_deg"))))
        assert 0.30 <= sag / travel <= 0.37, (i, sag, travel)


def _vertical_stiffness_fd(raw: dict, i: int) -> float:
    """d(wheel force)/d(wheel rise) by central differences of the exact geometry."""
    L = station_value(raw, i, "arm_length")
    a0 = math.radians(station_value(raw, i, "arm_angle_deg"))
    k = station_value(raw, i, "torsion_rate")
    M0 = station_value(raw, i, "torsion_preload")
    zp = raw["suspension"]["stations"][i]["pivot"][1]
    z0 = zp - L * math.sin(a0)

    def force(z: float) -> float:
        a = math.asin((zp - z) / L)
        return (M0 + k * (a0 - a)) / (L * math.cos(a))

    h = 1e-5
    return (force(z0 + h) - force(z0 - h)) / (2 * h)


def test_bounce_and_pitch_frequencies_1_to_1p5_hz(raw, v):
    m_s = (raw["hull"]["mass"] + raw["sprocket"]["mass"] + raw["idler"]["mass"]
           + sum(r["mass"] for r in raw["support_rollers"]))
    I = raw["hull"]["pitch_inertia"]
    K = np.zeros((2, 2))
    xc = raw["hull"]["com"][0]
    for i, st in enumerate(raw["suspension"]["stations"]):
        kz = _vertical_stiffness_fd(raw, i)
        L = station_value(raw, i, "arm_length")
        x = st["pivot"][0] - L * math.cos(math.radians(station_value(raw, i, "arm_angle_deg"))) - xc
        K += kz * np.array([[1.0, x], [x, x * x]])
    w2 = eigh(K, np.diag([m_s, I]), eigvals_only=True)
    f = np.sqrt(w2) / (2 * math.pi)
    assert np.all((f >= 1.0) & (f <= 1.5)), f
    # the module's uncoupled formulas agree with the coupled eigenvalues (symmetric layout)
    assert sorted([v.bounce_frequency(), v.pitch_frequency()]) == pytest.approx(sorted(f), rel=1e-3)


def test_damping_ratios_reasonable(v):
    zb, zp = v.damping_ratios()
    assert 0.15 <= zb <= 0.4 and 0.15 <= zp <= 0.5


def test_static_track_tension_a_few_tens_of_kN_per_side(raw, v):
    # the idler and roadwheel 1 have the same radius: their lower tangent is parallel
    # to the line of centres; the top run leaves the idler on the upper external
    # tangent to roller 1 (different radii).
    r_w = raw["roadwheel"]["radius"]
    r_i = raw["idler"]["radius"]
    assert r_i == r_w
    st = raw["suspension"]["stations"][0]
    L = station_value(raw, 0, "arm_length")
    a0 = math.radians(station_value(raw, 0, "arm_angle_deg"))
    w1 = np.array([st["pivot"][0] - L * math.cos(a0), st["pivot"][1] - L * math.sin(a0)])
    idl = np.array(raw["idler"]["position"])
    t_in = (idl - w1) / np.linalg.norm(idl - w1)
    roller = raw["support_rollers"][0]
    c_r, r_r = np.array(roller["position"]), roller["radius"]
    d = c_r - idl
    D = np.linalg.norm(d)
    phi = math.atan2(d[1], d[0])
    gamma = math.asin((r_i - r_r) / D)  # the tangent tilts towards the smaller wheel
    t_out = np.array([math.cos(phi + gamma), math.sin(phi + gamma)])
    u = np.array([math.cos(math.radians(raw["idler"]["tensioner"]["direction_deg"])),
                  math.sin(math.radians(raw["idler"]["tensioner"]["direction_deg"]))])
    T = raw["idler"]["tensioner"]["preload"] / float((t_in - t_out) @ u)
    assert 20e3 <= T / 2 <= 60e3
    assert v.static_track_tension() == pytest.approx(T, rel=1e-9)


def test_open_belt_length_closed_form():
    c1, r1 = np.array([0.0, 0.0]), 0.5
    c2, r2 = np.array([3.0, 0.4]), 0.2
    pieces, wraps = _belt([("a", c1, r1), ("b", c2, r2)])
    D = float(np.linalg.norm(c2 - c1))
    exact = 2 * math.sqrt(D * D - (r1 - r2) ** 2) + math.pi * (r1 + r2) + 2 * (r1 - r2) * math.asin((r1 - r2) / D)
    length = sum(p.length for p in pieces) + r1 * wraps[0] + r2 * wraps[1]
    assert length == pytest.approx(exact, rel=1e-12)
    assert sum(wraps) == pytest.approx(2 * math.pi)


def test_drive_reaches_about_11_mps_in_30_s(raw, v):
    """Speed at 30 s from the file's torque: Newton on the lumped vehicle with the
    rotating parts' inertia, the Bekker compaction resistance of a uniform plate
    (doubled for the peaky pressure of a pitch track), 0.5 % of the weight and the soil damping's
    measured 3 kN."""
    from exudyn_twt.terramechanics import soils

    sand = soils.get(raw["soil"]["name"])
    m = v.total_mass
    rw, rs = raw["roadwheel"], raw["sprocket"]
    m_eff = (m + 7 * rw["inertia"] / rw["radius"] ** 2 + rs["inertia"] / rs["radius"] ** 2
             + raw["idler"]["inertia"] / raw["idler"]["radius"] ** 2
             + sum(4 * r["inertia"] / r["radius"] ** 2 for r in raw["support_rollers"]))
    b = raw["track"]["width"] / 2
    l = v.ground_segment_length
    W = m * G / 2
    k = sand.kc / b + sand.kphi
    z0 = (W / (b * l) / k) ** (1 / sand.n)
    Rc = 2 * b * k * z0 ** (sand.n + 1) / (sand.n + 1)  # both tracks
    # + the soil's vertical damping at speed: 3 kN, measured on the flat course (the ground's net
    # force 20 kN instead of 23 kN at one torque; models/vehicles/README.md [8])
    R = 2 * Rc + 0.005 * m * G + 3.0e3 * (sand.vertical_damping > 0)
    t = np.linspace(0.0, 30.0, 3001)
    torque = np.interp(t, raw["drive"]["time"], raw["drive"]["torque"])
    a = np.maximum(torque / rs["radius"] - R, 0.0) / m_eff
    v30 = float(np.sum(0.5 * (a[1:] + a[:-1]) * np.diff(t)))
    assert 10.0 <= v30 <= 12.0  # ~25 mph = 11.2 m/s
    assert v.drive.torque_at(0.0) == 0.0 and v.drive.torque_at(100.0) == raw["drive"]["torque"][-1]


# ------------------------------------------------------------------ validation errors


CASES = [
    ("hull.mass", 0.0, "must be > 0"),
    ("hull.mass", "heavy", "must be a number"),
    ("hull.mass", True, "must be a number"),
    ("hull.mass", float("nan"), "must be finite"),
    ("hull.pitch_inertia", -1.0, "must be > 0"),
    ("hull.com", [0.0], "point"),
    ("hull.template", "Box", "must be one of"),
    ("suspension.template", "LeadingArm", "must be one of"),
    ("suspension.common.torsion_rate", -5.0, "must be > 0"),
    ("suspension.stations[3].torsion_rate", -5.0, "must be > 0"),
    ("suspension.stations[3].station", 5, "numbered"),
    ("suspension.stations[3].station", 4.0, "integer"),
    ("suspension.stations[3].pivot", [0.4924], "point"),
    ("suspension.stations[3].pivot", [3.0, -0.7132], "ordered front to rear"),
    ("suspension.stations[1].pivot", [2.5, -0.7132], "overlaps"),
    ("suspension.common.jounce_stop_deg", 15.0, "must be < arm_angle_deg"),
    ("suspension.common.rebound_stop_deg", 5.0, "must be > arm_angle_deg"),
    ("suspension.common.arm_angle_deg", 95.0, "(-90, 90)"),
    ("suspension.common.damper_rate", -1.0, "must be >= 0"),
    ("suspension.stations[6].damper_rate", -1.0, "must be >= 0"),
    ("suspension.common.torsion_preload", -1.0, "must be >= 0"),
    ("suspension.common.stop_stiffness", 0.0, "must be > 0"),
    ("suspension.common.arm_mass", 0.0, "must be > 0"),
    ("suspension.common.arm_inertia", 0.0, "must be > 0"),
    ("suspension.common.arm_length", 0.0, "must be > 0"),
    ("suspension.common.torsion_rat", 1.0, "did you mean 'torsion_rate'"),
    ("suspension.stations[2].torsion_rat", 1.0, "did you mean 'torsion_rate'"),
    ("roadwheel.radius", -0.3, "must be > 0"),
    ("roadwheel.contact_stiffness", 0.0, "must be > 0"),
    ("roadwheel.mass", "x", "must be a number"),
    ("idler.position", [2.0, -0.5], "ahead of the front roadwheel"),
    ("idler.position", [2.6, -0.75], "overlaps"),
    ("idler.radius", 0.0, "must be > 0"),
    ("idler.tensioner.stiffness", 0.0, "must be > 0"),
    ("idler.tensioner.preload", -1.0, "must be > 0"),
    ("idler.tensioner.damping", -1.0, "must be >= 0"),
    ("idler.tensioner.direction_deg", 180.0, "does not push"),
    ("idler.tensioner.template", "Spring", "must be one of"),
    ("sprocket.position", [-2.0, -0.36], "behind the rearmost roadwheel"),
    ("sprocket.position", [-2.5, -0.7], "overlaps"),
    ("sprocket.radius", 0.25, "inconsistent with 11 teeth"),
    ("sprocket.teeth", 2, "integer >= 3"),
    ("sprocket.teeth", 11.0, "must be an integer"),
    ("support_rollers[0].position", [1.14, -0.6], "does not bear on the top run"),
    ("support_rollers[1].position", [1.5, -0.187], "front to rear"),
    ("support_rollers[0].radius", 0.0, "must be > 0"),
    ("track.variant", "chain", "must be one of"),
    ("track.EA", 0.0, "must be > 0"),
    ("track.mass_per_length", -1.0, "must be > 0"),
    ("track.width", 0.0, "must be > 0"),
    ("track.elements", 30, "one element per pitch"),
    ("track.elements", 1, "integer >= 2"),
    ("track.elements", 24.0, "must be an integer"),
    ("track.adaptive", "yes", "true or false"),
    ("track.shoes", 90, "differs by more than 3 %"),
    ("track.template", "Band", "must be one of"),
    ("track.EI", 1.0, "unknown key"),
    ("soil.name", "moon dust", "unknown soil"),
    ("soil.colour", "red", "unknown key"),
    ("soil.source", "me", "only allowed with an inline soil"),
    ("soil.onset_sinkage", 0.0, "must be > 0"),
    ("drive.time", [0.0, 2.0, 1.0], "strictly increasing"),
    ("drive.time", [-1.0, 1.0, 60.0], "must be >= 0"),
    ("drive.torque", [0.0, 1.0], "as many entries"),
    ("drive.torque", [0.0, "x", 1.0], "finite number"),
    ("drive.template", "Engine", "must be one of"),
    ("drive.speed", [1.0, 2.0, 3.0], "unknown key"),
    ("wheels", {"n": 7}, "unknown key"),
    ("vehicle.colour", "sand", "unknown key"),
]


def _key_in_message(key: str, msg: str) -> bool:
    return key in msg


@pytest.mark.parametrize("key, value, why", CASES, ids=[f"{k}={v!r}" for k, v, _ in CASES])
def test_validation_error_names_file_key_value(v, key, value, why):
    with pytest.raises(ValueError) as info:
        v.with_overrides({key: value})
    msg = str(info.value)
    assert str(M1A1) in msg
    # the dotted key of the bad value (list elements may be named with their index)
    assert key in msg or re.sub(r"\[\d+\]$", "", key) in msg, msg
    if isinstance(value, (list, dict)) and key.startswith("drive."):
        pass  # drive series errors name the bad element, e.g. drive.time[2] = 1.0
    elif isinstance(value, float) and math.isnan(value):
        assert "nan" in msg
    else:
        assert repr(value) in msg, msg
    assert why in msg, msg


@pytest.mark.parametrize("key, element", [
    ("drive.time", "drive.time[2] = 1.0"),
    ("drive.torque", "drive.torque[1] = 'x'"),
])
def test_series_errors_name_the_element(v, key, element):
    value = [0.0, 2.0, 1.0] if key == "drive.time" else [0.0, "x", 1.0]
    with pytest.raises(ValueError, match=re.escape(element)):
        v.with_overrides({key: value})


def test_missing_values_are_named(v):
    with pytest.raises(ValueError, match=r"suspension\.stations\[0\]\.arm_length: missing"):
        v.with_overrides({"suspension.common.arm_length": None})
    with pytest.raises(ValueError, match=r"track\.EA: missing"):
        v.with_overrides({"track.EA": None})
    with pytest.raises(ValueError, match=r"idler\.tensioner: missing table"):
        v.with_overrides({"idler.tensioner": None})
    with pytest.raises(ValueError, match=r"suspension\.stations: missing"):
        v.with_overrides({"suspension.stations": None})
    with pytest.raises(ValueError, match=r"support_rollers: missing"):
        v.with_overrides({"support_rollers": None})


def test_inline_soil(v):
    table = {"name": "my sand", "n": 0.8, "kc": 1.0e5, "kphi": 5.0e6, "cohesion": 1.0e3,
             "friction_angle_deg": 30.0, "shear_modulus": 0.01, "source": "test"}
    w = v.with_soil(table)
    assert w.soil.inline and w.soil.name == "my sand"
    assert w.soil.law.friction_angle == pytest.approx(math.radians(30.0))
    with pytest.raises(ValueError, match=r"soil\.kc = -1\.0: must be >= 0"):
        v.with_soil({**table, "kc": -1.0})
    with pytest.raises(ValueError, match=r"soil\.kphi: missing"):
        v.with_soil({k: val for k, val in table.items() if k != "kphi"})
    with pytest.raises(ValueError, match=r"soil\.friction_angle_deg = 95\.0: must be < 90"):
        v.with_soil({**table, "friction_angle_deg": 95.0})
    with pytest.raises(ValueError, match="exactly one of friction_angle_deg"):
        v.with_soil({**table, "friction_angle": 0.5})
    # a BekkerSoil record round-trips
    assert v.with_soil(w.soil.law).soil.law == w.soil.law
    assert v.with_soil("dry sand").soil.name == "dry sand"


def test_speed_controller_drive(v):
    table = {"template": "SpeedController", "time": [0.0, 30.0], "speed": [0.0, 11.0],
             "kp": 2.0e4, "ki": 2.0e3, "torque_limit": 6.0e4}
    w = v.with_drive(table)
    assert isinstance(w.drive, SpeedController)
    assert w.drive.target_speed(15.0) == pytest.approx(5.5)
    assert v.with_drive(w.drive).drive == w.drive
    with pytest.raises(ValueError, match=r"drive\.kp = 0\.0: must be > 0"):
        v.with_drive({**table, "kp": 0.0})
    with pytest.raises(ValueError, match=r"drive\.speed\[1\] = -1\.0: must be >= 0"):
        v.with_drive({**table, "speed": [0.0, -1.0]})
    with pytest.raises(ValueError, match=r"drive\.torque = .*unknown key"):
        v.with_drive({**table, "torque": [0.0, 1.0]})


# ------------------------------------------------------------------ file-level errors


def _write_variant(tmp_path: Path, old: str, new: str) -> Path:
    text = M1A1.read_text()
    assert old in text
    path = tmp_path / "variant.toml"
    path.write_text(text.replace(old, new, 1))
    return path


def test_unknown_key_in_file_is_rejected(tmp_path):
    path = _write_variant(tmp_path, "torsion_rate = 1.25e5", "torsion_rat = 1.25e5")
    with pytest.raises(ValueError) as info:
        load_vehicle(path)
    msg = str(info.value)
    assert str(path) in msg and "suspension.common.torsion_rat = 125000.0" in msg
    assert "unknown key; did you mean 'torsion_rate'?" in msg


def test_bad_station_value_in_file(tmp_path):
    path = _write_variant(tmp_path, "pivot = [0.4924, -0.7132]", "pivot = [0.4924, -0.7132]\ntorsion_rate = -1.0")
    with pytest.raises(ValueError) as info:
        load_vehicle(path)
    msg = str(info.value)
    assert str(path) in msg and "suspension.stations[3].torsion_rate = -1.0: must be > 0" in msg


def test_invalid_toml_and_missing_files(tmp_path):
    path = _write_variant(tmp_path, "[hull]", "[hull")
    with pytest.raises(ValueError, match=re.escape(str(path)) + ": invalid TOML"):
        load_vehicle(path)
    with pytest.raises(ValueError, match="cannot read vehicle file"):
        load_vehicle(tmp_path / "nope.toml")
    with pytest.raises(ValueError, match=r"unknown vehicle 'tiger'.*m1a1"):
        load_vehicle("tiger")
    with pytest.raises(ValueError, match="expected a file path or a vehicle name"):
        load_vehicle("")


def test_missing_table_in_file(tmp_path):
    text = M1A1.read_text()
    start = text.index("[roadwheel]")
    end = text.index("[idler]")
    path = tmp_path / "no_wheel.toml"
    path.write_text(text[:start] + text[end:])
    with pytest.raises(ValueError, match=re.escape(str(path)) + r": roadwheel: missing table"):
        load_vehicle(path)


# ------------------------------------------------------------------ overrides


def test_with_track_band_and_stiff(v):
    band = v.with_track(variant="band", elements=150)
    assert band.track.variant == "band" and band.track.elements == 150
    assert not band.track.adaptive_mesh
    assert band.track.EA == v.track.EA and band.hull == v.hull
    stiff = v.with_track(EA=10 * v.track.EA)
    assert stiff.track.EA == pytest.approx(8.0e8)
    fixed = v.with_track(adaptive=False)
    assert fixed.track.elements == 24 and not fixed.track.adaptive_mesh
    # the original is untouched and frozen
    assert v.track.variant == "pitch" and v.track.EA == pytest.approx(8.0e7)
    with pytest.raises(dataclasses.FrozenInstanceError):
        v.track.EA = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match=r"track\.elements = 150: a pitch track needs"):
        v.with_track(elements=150)
    with pytest.raises(ValueError, match=r"track\.colour = 1: unknown key"):
        v.with_track(colour=1)


def test_with_suspension_station_hull(v):
    w = v.with_suspension(damper_rate=0.0)
    assert all(a.damper_rate == 0.0 for a in w.stations)
    s4 = v.with_station(4, torsion_rate=2.0e5)
    assert s4.stations[3].torsion_rate == 2.0e5
    assert all(a.torsion_rate == v.stations[0].torsion_rate for i, a in enumerate(s4.stations) if i != 3)
    assert v.with_hull(pitch_inertia=2.5e5).hull.pitch_inertia == 2.5e5
    assert v.with_overrides({"idler.tensioner.preload": 2.0e5}).static_track_tension() > v.static_track_tension()
    with pytest.raises(ValueError, match="station = 8: must be an integer in 1..7"):
        v.with_station(8, torsion_rate=1.0)
    with pytest.raises(ValueError, match="index 9 out of range"):
        v.with_overrides({"suspension.stations[9].torsion_rate": 1.0})
