"""3D vehicle descriptions: two tracks on a hull that pitches, rolls and yaws.

A 3D vehicle file (``[vehicle] model = "3d"``) names a planar, lumped vehicle file as
its ``running_gear``: each side carries half of every lumped value of that file (masses,
inertias, stiffnesses, dampings, preloads, torques, the track's width, stiffness and
mass), the sides at +/- half the ``gauge`` from the hull's centre plane. It adds what the
plane does not have: the hull's roll and yaw inertias, the gauge, the steering.
:func:`exudyn_twt.vehicles.vehicle.load_vehicle` reads both kinds; this module holds the
3D one (``../shared/spec/three-d.md``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Vehicle3D", "Hull3D", "TorqueSplit", "SpeedRatio", "STEERING_TEMPLATES", "speed_ratio_steering"]

STEERING_TEMPLATES = ("TorqueSplit", "SpeedRatio")
SIDES = (("left", 1.0), ("right", -1.0))
"""The two sides with their sign s: side offset y_s = s * gauge / 2 (y to the left)."""


@dataclass(frozen=True)
class Hull3D:
    """What the hull has in 3D besides its planar record: roll and yaw inertia about its
    CoM [kg m^2] (x forward, y left, z up) and the track gauge [m] (centre to centre)."""

    roll_inertia: float
    yaw_inertia: float
    gauge: float


@dataclass(frozen=True)
class TorqueSplit:
    """Steering by the split of the drive torque between the sides.

    ``split(t)`` = (T_left - T_right) / (T_left + T_right) [-] versus run time t [s]
    (linear interpolation, constant beyond the ends): T_left = T (1 + split) / 2,
    T_right = T (1 - split) / 2 with T the running gear's lumped drive torque. A positive
    split drives the left track harder: the vehicle turns right (negative yaw rate).
    """

    template: str
    time: tuple[float, ...]
    split: tuple[float, ...]

    def split_at(self, t: float) -> float:
        return float(np.interp(t, self.time, self.split))

    def shares(self, t: float) -> tuple[float, float]:
        """(left, right) shares of the lumped torque at run time ``t`` [s] (they add up to 1)."""
        s = self.split_at(t)
        return 0.5 * (1.0 + s), 0.5 * (1.0 - s)


@dataclass(frozen=True)
class SpeedRatio:
    """Steering by the sprockets' speeds: each sprocket turns relative to the hull at a target
    belt speed, held by a stiff rotary damper (servo) between hull and sprocket; the running
    gear's drive torque is not used.

    Belt speeds u_left = 2 v / (1 + K), u_right = 2 K v / (1 + K) [m/s] for the target speed
    v(t) (the mean belt speed) and the ratio K(t) = u_right / u_left (K > 1 turns left,
    K = 1 straight; linear interpolation of both tables, constant beyond the ends). The servo
    torque is ``damping`` (omega_target - omega) per side [N m s/rad]: a proportional speed
    control inside Exudyn's Jacobian, whose speed error at a torque T is T / damping.
    """

    template: str
    time: tuple[float, ...]
    speed: tuple[float, ...]
    ratio: tuple[float, ...]
    damping: float

    def belt_speeds(self, t: float) -> tuple[float, float]:
        """(left, right) target belt speeds [m/s] at run time ``t`` [s]."""
        v = float(np.interp(t, self.time, self.speed))
        K = float(np.interp(t, self.time, self.ratio))
        return 2.0 * v / (1.0 + K), 2.0 * K * v / (1.0 + K)

    def shares(self, t: float) -> tuple[float, float]:
        """Not a torque split: the servos set each side's torque."""
        raise TypeError("SpeedRatio steering sets the sprockets' speeds, not a split of the drive torque")


@dataclass(frozen=True)
class Vehicle3D:
    """A validated 3D vehicle: a lumped planar ``running_gear`` split over two sides.

    Attribute access falls through to the running gear (``v.stations``, ``v.track``,
    ``v.soil``, ``v.check_soil_carries`` ...), which describes the lumped pair of sides.
    """

    name: str
    description: str
    source: str
    running_gear: Any
    hull_3d: Hull3D
    steering: TorqueSplit | SpeedRatio
    raw: dict = field(repr=False, compare=False)
    model = "3d"
    side_share = 0.5
    """Each side's share of the running gear's lumped values."""

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.running_gear, name)

    def with_drive(self, drive: Any) -> "Vehicle3D":
        """New 3D vehicle whose running gear has another drive (a record or a ``[drive]``
        table as a dict; :meth:`~exudyn_twt.vehicles.vehicle.Vehicle.with_drive`): the lumped
        torque of both sprockets, split by the steering."""
        return replace(self, running_gear=self.running_gear.with_drive(drive))

    @property
    def sides(self) -> tuple[tuple[str, float], ...]:
        """(name, lateral offset y_s [m]) of the two sides, left first."""
        return tuple((name, s * 0.5 * self.hull_3d.gauge) for name, s in SIDES)


def build_vehicle_3d(raw: dict, source: str, reader: Any, load_planar: Any) -> Vehicle3D:
    """Read a 3D vehicle file's tables (``raw``) with the planar reader's checks."""
    r = reader
    r.check_keys(raw, "", ("vehicle", "hull_3d", "steering"))
    meta = r.table(raw, "vehicle", "")
    r.check_keys(meta, "vehicle", ("name", "description", "model", "running_gear"))
    gear_name = r.string(meta, "running_gear", "vehicle")
    here = Path(source).parent
    gear_path = here / f"{gear_name}.toml" if not gear_name.endswith(".toml") else here / gear_name
    if gear_path.resolve() == Path(source).resolve():
        r.fail("vehicle.running_gear", gear_name, "names the 3D file itself")
    try:
        gear = load_planar(gear_path if gear_path.is_file() else gear_name)
    except ValueError as exc:
        r.fail("vehicle.running_gear", gear_name, f"cannot be read: {exc}")
    if getattr(gear, "model", "2d") == "3d":
        r.fail("vehicle.running_gear", gear_name, "is a 3D vehicle; it must name a planar (lumped) vehicle file")
    h = r.table(raw, "hull_3d", "")
    r.check_keys(h, "hull_3d", ("roll_inertia", "yaw_inertia", "gauge"))
    hull = Hull3D(roll_inertia=r.number(h, "roll_inertia", "hull_3d", "positive", "kg m^2"),
                  yaw_inertia=r.number(h, "yaw_inertia", "hull_3d", "positive", "kg m^2"),
                  gauge=r.number(h, "gauge", "hull_3d", "positive", "m"))
    if not hull.gauge > gear.track.width / 2:
        r.fail("hull_3d.gauge", hull.gauge, f"must exceed one track's width ({gear.track.width / 2:g} m): the tracks "
                                            "would overlap")
    s = r.table(raw, "steering", "")
    template = r.string(s, "template", "steering")
    if template not in STEERING_TEMPLATES:
        r.fail("steering.template", template, f"unknown steering; known: {', '.join(STEERING_TEMPLATES)}")
    if template == "SpeedRatio":
        r.check_keys(s, "steering", ("template", "time", "speed", "ratio", "damping"))
        t = r.series(s, "time", "steering", "s", "nonnegative")
        for key in ("speed", "ratio"):
            vals = r.series(s, key, "steering", "m/s" if key == "speed" else "-", "nonnegative")
            if len(vals) != len(t):
                r.fail(f"steering.{key}", list(vals), f"must have as many entries as steering.time ({len(t)}), "
                       f"has {len(vals)}")
        steering = speed_ratio_steering(t, r.series(s, "speed", "steering", "m/s"),
                                        r.series(s, "ratio", "steering", "-"),
                                        r.number(s, "damping", "steering", "positive", "N m s/rad"), r.fail)
        return _vehicle(r, meta, source, gear, hull, steering, raw)
    r.check_keys(s, "steering", ("template", "time", "split"))
    t = r.series(s, "time", "steering", "s", "nonnegative")
    sp = r.series(s, "split", "steering", "-")
    if len(t) != len(sp):
        r.fail("steering.split", list(sp), f"must have as many entries as steering.time ({len(t)}), has {len(sp)}")
    for i in range(1, len(t)):
        if not t[i] > t[i - 1]:
            r.fail(f"steering.time[{i}]", t[i], f"times must be strictly increasing; previous {t[i - 1]!r}")
    for i, v in enumerate(sp):
        if not -1.0 <= v <= 1.0:
            r.fail(f"steering.split[{i}]", v, "must lie in [-1, 1] (the share of the torque moved to the left side)")
    return _vehicle(r, meta, source, gear, hull, TorqueSplit(template, tuple(t), tuple(sp)), raw)


def _vehicle(r: Any, meta: dict, source: str, gear: Any, hull: Hull3D, steering: Any, raw: dict) -> Vehicle3D:
    return Vehicle3D(name=r.string(meta, "name", "vehicle", default=Path(source).stem),
                     description=r.string(meta, "description", "vehicle", default=""), source=source,
                     running_gear=gear, hull_3d=hull, steering=steering, raw=raw)


def _refuse(key: str, value: Any, why: str) -> None:
    raise ValueError(f"{key} = {value!r}: {why}")


def speed_ratio_steering(time: Any, speed: Any, ratio: Any, damping: float, fail: Any = _refuse) -> SpeedRatio:
    """A checked :class:`SpeedRatio` steering (``fail(key, value, why)`` raises; default ValueError).

    Parameters
    ----------
    time : run times [s], strictly increasing
    speed : target speed (mean belt speed) at each time [m/s], >= 0
    ratio : right / left belt speed at each time [-], > 0 (> 1 turns left)
    damping : servo rate per side [N m s/rad], > 0
    """
    t = tuple(float(x) for x in np.atleast_1d(time))
    v = tuple(float(x) for x in np.atleast_1d(speed))
    K = tuple(float(x) for x in np.atleast_1d(ratio))
    if not t or len(v) != len(t) or len(K) != len(t):
        fail("steering.speed/ratio", (v, K), f"need one value per time ({len(t)} times)")
    for i in range(1, len(t)):
        if not t[i] > t[i - 1]:
            fail(f"steering.time[{i}]", t[i], f"times must be strictly increasing; previous {t[i - 1]!r}")
    for i, x in enumerate(v):
        if not (math.isfinite(x) and x >= 0.0):
            fail(f"steering.speed[{i}]", x, "must be a finite speed >= 0 m/s")
    for i, x in enumerate(K):
        if not (math.isfinite(x) and x > 0.0):
            fail(f"steering.ratio[{i}]", x, "must be a finite ratio > 0 (right / left belt speed)")
    if not (math.isfinite(float(damping)) and float(damping) > 0.0):
        fail("steering.damping", damping, "must be a finite rate > 0 N m s/rad")
    return SpeedRatio("SpeedRatio", t, v, K, float(damping))


def hull_inertia_3d(vehicle: Vehicle3D, track_mass: float, track_pitch_inertia: float) -> np.ndarray:
    """The hull's inertia tensor about its CoM [kg m^2] with the track's share: the planar
    model gives the hull the loop's mass and pitch inertia; in 3D the two loops, each half
    the mass, sit at +/- gauge / 2, which adds m_t (B/2)^2 to roll and to yaw, and yaw also
    gets the loop's spread along x (its pitch inertia without the vertical spread, taken
    equal to it: the loop is long and flat)."""
    g = vehicle.running_gear
    B2 = (0.5 * vehicle.hull_3d.gauge) ** 2
    roll = vehicle.hull_3d.roll_inertia + track_mass * B2
    pitch = g.hull.pitch_inertia + track_pitch_inertia
    yaw = vehicle.hull_3d.yaw_inertia + track_mass * B2 + track_pitch_inertia
    if not all(math.isfinite(x) and x > 0 for x in (roll, pitch, yaw)):
        raise ValueError(f"hull inertia: roll {roll!r}, pitch {pitch!r}, yaw {yaw!r} kg m^2 must be finite and > 0")
    return np.diag([roll, pitch, yaw])
