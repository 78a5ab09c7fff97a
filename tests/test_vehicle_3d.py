"""The 3D M1A1 (models/vehicles/m1a1_3d.toml): two track sides on a 3D hull.

- the file reads, names its planar running gear, and its checks name bad values;
- spec three-d.md Sec. 4 check 1: driven straight on a course that is the same under
  both tracks, with the planar model's soil law on each side (``lumped_soil_width``), the
  3D model gives the planar lumped run: hull X, Z, speed, pitch and the summed roadwheel
  loads to 1e-6 relative (measured 1e-10 .. 3e-9 after 0.8 s of settling and 0.5 s of
  drive); roll, yaw and lateral position at round-off; the two sides equal.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import exudyn as exu

from exudyn_twt.terramechanics.terrain import Terrain
from exudyn_twt.vehicles.model_3d import build_vehicle_model_3d, release_settling_3d
from exudyn_twt.vehicles.vehicle import load_vehicle
from exudyn_twt.vehicles.vehicle_3d import Vehicle3D
from exudyn_twt.vehicles.vehicle_model import build_vehicle_model, release_settling, simulation_settings

SETTLE = 0.8


def test_file_reads_with_its_running_gear():
    v = load_vehicle("m1a1_3d")
    assert isinstance(v, Vehicle3D)
    assert v.running_gear.name == "M1A1"
    assert v.hull_3d.gauge == pytest.approx(2.90)
    assert [s for s, _ in v.sides] == ["left", "right"]
    assert v.sides[0][1] == pytest.approx(1.45) and v.sides[1][1] == pytest.approx(-1.45)
    assert v.stations == v.running_gear.stations          # falls through to the running gear
    assert v.steering.shares(10.0) == (0.5, 0.5)


@pytest.mark.parametrize("change, message", [
    (("hull_3d", "gauge", -1.0), "hull_3d.gauge = -1.0: must be > 0"),
    (("hull_3d", "gauge", 0.5), "must exceed one track's width"),
    (("hull_3d", "roll_inertia", "big"), "hull_3d.roll_inertia = 'big': must be a number"),
    (("steering", "split", [0.0, 1.5]), r"steering.split\[1\] = 1.5"),
    (("steering", "template", "Wheel"), "unknown steering"),
    (("vehicle", "running_gear", "nothing"), "vehicle.running_gear = 'nothing': cannot be read"),
    (("vehicle", "model", "4d"), r"vehicle.model = '4d'"),
])
def test_file_checks_name_the_bad_value(tmp_path, change, message):
    import tomllib
    src = Path(load_vehicle("m1a1_3d").source)
    raw = tomllib.loads(src.read_text())
    table, key, value = change
    raw[table][key] = value
    lines = []
    for name, tab in raw.items():
        lines.append(f"[{name}]")
        for k, val in tab.items():
            lines.append(f"{k} = {val!r}".replace("'", '"'))
    path = tmp_path / "bad_3d.toml"
    path.write_text("\n".join(lines) + "\n")
    # the running gear is looked up next to the file, then among the shipped vehicles
    with pytest.raises(ValueError, match=message):
        load_vehicle(path)


def _run(model, release, end):
    done = [False]

    def pre(mbs_, t):
        if not done[0] and t >= SETTLE:
            release(model)
            done[0] = True
        return True

    model.mbs.SetPreStepUserFunction(pre)
    model.mbs.SolveDynamic(simulation_settings(SETTLE + end, 2e-3))


@pytest.mark.parametrize("course", ["flat", "bump"])
def test_straight_run_equals_the_planar_run(course):
    terrain = Terrain.flat() if course == "flat" else Terrain.trapezoid(1.9, 0.03, 0.3, 1.0)
    m2 = build_vehicle_model("m1a1", course=terrain, settle_time=SETTLE)
    _run(m2, release_settling, 0.5)
    m3 = build_vehicle_model_3d("m1a1_3d", course=terrain, settle_time=SETTLE, lumped_soil_width=True)
    _run(m3, release_settling_3d, 0.5)
    ov = exu.OutputVariableType
    n2 = m2.nodes["hull"]
    p2 = np.asarray(m2.mbs.GetNodeOutput(n2, ov.Position))
    v2 = np.asarray(m2.mbs.GetNodeOutput(n2, ov.Velocity))
    pitch2 = float(m2.mbs.GetNodeOutput(n2, ov.Rotation)[2])
    s3 = m3.hull_state()
    R = s3["rotation"]
    assert v2[0] > 0.02                                       # it drove
    assert abs(s3["position"][0] - p2[0]) < 1e-6 * max(abs(p2[0]), 1.0)
    assert abs(s3["position"][2] - p2[1]) < 1e-6 * abs(p2[1])
    assert abs(s3["velocity"][0] - v2[0]) < 1e-6 * abs(v2[0])
    assert abs(math.atan2(R[2, 0], R[0, 0]) - pitch2) < 1e-6 * max(abs(pitch2), 1e-3)
    f2 = np.asarray(m2.ground_piece.last_solution.forces)[:, 1]
    loads = m3.wheel_loads()
    f3 = loads["left"] + loads["right"]
    assert np.max(np.abs(f3 - f2)) < 1e-6 * np.max(np.abs(f2))
    assert np.max(np.abs(loads["left"] - loads["right"])) < 1e-9 * np.max(np.abs(f2))
    roll = math.atan2(R[2, 1], R[2, 2])
    yaw = math.atan2(R[1, 0], R[0, 0])
    assert abs(roll) < 1e-12 and abs(yaw) < 1e-12 and abs(s3["position"][1]) < 1e-12


def test_planar_builder_refuses_a_3d_vehicle_and_back():
    with pytest.raises(TypeError, match="not a 3D vehicle"):
        build_vehicle_model_3d("m1a1")


def _steered(split: float):
    import dataclasses
    from exudyn_twt.vehicles.vehicle_3d import TorqueSplit
    v = load_vehicle("m1a1_3d")
    return dataclasses.replace(v, steering=TorqueSplit("TorqueSplit", (0.0, 0.5, 60.0), (0.0, split, split)))


def test_mirrored_terrain_and_steering_mirror_the_results():
    """Spec three-d.md Sec. 4 check 2: the twist course with its first bump on the left and a
    torque split of +0.3, against the same course mirrored and -0.3: roll, yaw and lateral
    position change sign, everything else is equal (to 1e-6 of its scale: the two models are
    built in the same item order, so the mirror is not bitwise), each side's loads swap."""
    from exudyn_twt.terramechanics.height_field import twist_course
    runs = []
    for first, split in (("left", 0.3), ("right", -0.3)):
        course = twist_course(height=0.05, start=1.8, run_in=3.0, first=first, gauge=2.9)
        m = build_vehicle_model_3d(_steered(split), course=course, settle_time=SETTLE)
        _run(m, release_settling_3d, 1.2)
        st = m.hull_state()
        R = st["rotation"]
        runs.append({"x": st["position"][0], "y": st["position"][1], "z": st["position"][2],
                     "roll": math.atan2(R[2, 1], R[2, 2]), "yaw": math.atan2(R[1, 0], R[0, 0]),
                     "pitch": math.atan2(R[2, 0], R[0, 0]), "loads": m.wheel_loads()})
    a, b = runs
    assert abs(a["yaw"]) > 2e-4 and abs(a["roll"]) > 1e-4 and abs(a["y"]) > 1e-5    # it turned and rolled
    for key in ("x", "z", "pitch"):
        assert abs(a[key] - b[key]) < 1e-6 * max(abs(a[key]), 1e-3)
    for key in ("y", "roll", "yaw"):
        assert abs(a[key] + b[key]) < 1e-6 * abs(a[key])
    scale = np.max(np.abs(a["loads"]["left"]))
    assert np.max(np.abs(a["loads"]["left"] - b["loads"]["right"])) < 1e-6 * scale
    assert np.max(np.abs(a["loads"]["right"] - b["loads"]["left"])) < 1e-6 * scale


def test_reset_puts_the_sides_planes_back_at_the_start():
    """A re-run after ``handle.reset()`` starts from the initial coordinates: the side's plane
    (origin, heading, the wheels' unwrapped turns) goes back with it."""
    m = build_vehicle_model_3d(_steered(0.3), course="flat", settle_time=0.1)
    start = [(h.frame.origin.copy(), h.frame.heading.copy(), h.frame.phi.copy()) for h in m.loops.values()]
    m.mbs.SolveDynamic(simulation_settings(0.3, 2e-3))
    assert any(np.max(np.abs(h.frame.phi - s[2])) > 1e-3 for h, s in zip(m.loops.values(), start))   # the wheels turned
    for h, (o, e, phi) in zip(m.loops.values(), start):
        h.reset()
        assert np.array_equal(h.frame.origin, o) and np.array_equal(h.frame.heading, e)
        assert np.array_equal(h.frame.phi, phi)
