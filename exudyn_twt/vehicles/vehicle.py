"""Vehicle descriptions: a 2D (pitch-plane) tracked vehicle read from a TOML file.

A vehicle file describes the vehicle by subsystems, in the style of Chrono::Vehicle:
each subsystem table carries a ``template`` field that names its kind. The model is
the pitch plane with the left and right sides lumped (each body stands for the
left-right pair; forces, stiffnesses, masses and the track width are the sums of both
sides). Usage::

    from exudyn_twt.vehicles.vehicle import load_vehicle
    v = load_vehicle("m1a1")                  # models/vehicles/m1a1.toml
    v = load_vehicle("path/to/my_tank.toml")
    band = v.with_track(variant="band", elements=150)
    stiff = v.with_track(EA=10 * v.track.EA)
    print(v.summary())

Conventions
-----------
- Hull design frame: X forward (direction of travel), Z up, origin at the hull centre
  of mass (``hull.com`` gives the CoM in that frame, normally ``[0, 0]``). All
  positions are in this frame, with the vehicle at rest on flat ground under its own
  weight (the "design" or "rest" configuration).
- Stations are numbered 1..N from the FRONT (army convention: station 1 is the front
  roadwheel) and listed in that order. The track super-element lists its wheels from
  rear to front (X increasing): use :attr:`Vehicle.stations_rear_to_front`.
- Road-arm angles are measured BELOW the horizontal, in degrees in the file
  (``*_deg`` keys) and available in radians through properties. A trailing arm puts
  the wheel centre behind and below the pivot:
  ``wheel = pivot + arm_length * (-cos(theta), -sin(theta))``. Jounce (wheel up)
  decreases theta.
- Torsion bar: torque on the arm, positive when it pushes the wheel down,
  ``M(theta) = torsion_preload + torsion_rate * (arm_angle - theta)``; the preload is
  the torque at the rest angle (Chrono's convention). The damper torque is
  ``-damper_rate * dtheta/dt`` in the same sign convention.
- Drive torque: positive drives the vehicle forward (+X); the sprocket then turns
  clockwise (negative rotation in Exudyn's counter-clockwise convention).

File format
-----------
Top-level tables (all required except ``vehicle``): ``vehicle``, ``hull``,
``suspension`` (with ``suspension.common`` and the array ``suspension.stations``),
``roadwheel``, ``idler`` (with ``idler.tensioner``), ``sprocket``,
``support_rollers`` (array, may be empty), ``track``, ``soil``, ``drive``.
The accepted keys, units and templates are listed in ``models/vehicles/README.md``;
unknown keys are errors, so a typo never silently falls back to a default.

Every error is a :class:`ValueError` whose message names the file, the dotted key
(for example ``suspension.stations[3].torsion_rate``, the index counting from 0 in
file order) and the bad value.
"""
from __future__ import annotations

import copy
import dataclasses
import difflib
import math
import re
import tomllib as _toml
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from exudyn_twt.support._paths import models_dir


__all__ = [
    "GRAVITY",
    "Hull",
    "RoadArm",
    "Suspension",
    "Roadwheel",
    "Tensioner",
    "Idler",
    "Sprocket",
    "SupportRoller",
    "Track",
    "Soil",
    "TorqueProfile",
    "SpeedController",
    "Vehicle",
    "load_vehicle",
    "soil_choices_help",
    "vehicles_dir",
    "vehicle_names",
]

GRAVITY = 9.81
"""Gravitational acceleration [m/s^2] used by the derived quantities."""

TEMPLATES = {
    "hull": ("RigidHull",),
    "suspension": ("TrailingArmTorsionBar",),
    "roadwheel": ("RoadWheel",),
    "idler": ("TranslationalIdler",),
    "tensioner": ("TranslationalTensioner",),
    "sprocket": ("Sprocket",),
    "support_roller": ("SupportRoller",),
    "track": ("TrackWheelTerrain",),
    "drive": ("TorqueProfile", "SpeedController"),
}
"""Known ``template`` values per subsystem (the builders of :mod:`exudyn_twt.vehicles.subsystems`
add theirs through :func:`register_template`)."""


def register_template(kind: str, name: str) -> None:
    """Accept ``name`` as a ``template`` of subsystem ``kind`` in vehicle files.

    Called by :func:`exudyn_twt.vehicles.subsystems.register_builder`; a template without a
    registered builder loads but is refused when the model is built.
    """
    if kind not in TEMPLATES:
        raise ValueError(f"unknown subsystem kind {kind!r}; kinds: {', '.join(TEMPLATES)}")
    if name not in TEMPLATES[kind]:
        TEMPLATES[kind] = TEMPLATES[kind] + (name,)


# ---------------------------------------------------------------------------
# Subsystem records
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Hull:
    """The hull (sprung body): mass [kg], pitch inertia about its CoM [kg m^2], CoM [m]."""

    template: str
    mass: float
    pitch_inertia: float
    com: tuple[float, float]


@dataclass(frozen=True)
class RoadArm:
    """One suspension station: trailing road arm on a torsion bar, optional rotary damper.

    Attributes
    ----------
    station : int
        Station number, 1 = front.
    template : str
        ``"TrailingArmTorsionBar"``.
    pivot : (float, float)
        Arm pivot on the hull [m], design frame.
    arm_length : float
        Pivot to wheel centre [m].
    arm_angle_deg : float
        Arm angle below the horizontal at rest [deg].
    torsion_rate : float
        Torsion-bar rate [N m/rad].
    torsion_preload : float
        Torsion-bar torque at the rest angle [N m] (pushes the wheel down).
    damper_rate : float
        Rotary damper rate [N m s/rad]; 0 for no damper.
    jounce_stop_deg, rebound_stop_deg : float
        Arm angles of the bump stops [deg below horizontal];
        ``jounce_stop_deg < arm_angle_deg < rebound_stop_deg``.
    stop_stiffness : float
        Rotational stiffness of the bump stops beyond the limits [N m/rad].
    arm_mass : float
        Arm mass [kg] (CoM at mid-length).
    arm_inertia : float
        Arm inertia about its CoM [kg m^2].
    """

    station: int
    template: str
    pivot: tuple[float, float]
    arm_length: float
    arm_angle_deg: float
    torsion_rate: float
    torsion_preload: float
    damper_rate: float
    jounce_stop_deg: float
    rebound_stop_deg: float
    stop_stiffness: float
    arm_mass: float
    arm_inertia: float

    @property
    def arm_angle(self) -> float:
        """Arm angle below horizontal at rest [rad]."""
        return math.radians(self.arm_angle_deg)

    @property
    def jounce_stop(self) -> float:
        """Jounce-stop angle [rad]."""
        return math.radians(self.jounce_stop_deg)

    @property
    def rebound_stop(self) -> float:
        """Rebound-stop angle [rad]."""
        return math.radians(self.rebound_stop_deg)

    @property
    def free_angle(self) -> float:
        """Angle at which the torsion bar carries no torque [rad]."""
        return self.arm_angle + self.torsion_preload / self.torsion_rate

    @property
    def has_damper(self) -> bool:
        return self.damper_rate > 0.0

    def wheel_centre_at(self, theta: float) -> np.ndarray:
        """Wheel centre [m] for arm angle ``theta`` [rad below horizontal]."""
        return np.array(
            [self.pivot[0] - self.arm_length * math.cos(theta),
             self.pivot[1] - self.arm_length * math.sin(theta)]
        )

    @property
    def wheel_centre(self) -> np.ndarray:
        """Wheel centre at rest [m]."""
        return self.wheel_centre_at(self.arm_angle)

    def spring_torque(self, theta: float) -> float:
        """Torsion-bar torque [N m] (positive pushes the wheel down) at ``theta`` [rad]."""
        return self.torsion_preload + self.torsion_rate * (self.arm_angle - theta)

    def stop_torque(self, theta: float) -> float:
        """Bump-stop torque [N m] (positive pushes the wheel down) at ``theta`` [rad]."""
        if theta < self.jounce_stop:
            return self.stop_stiffness * (self.jounce_stop - theta)
        if theta > self.rebound_stop:
            return -self.stop_stiffness * (theta - self.rebound_stop)
        return 0.0

    @property
    def travel(self) -> float:
        """Vertical wheel travel between the jounce and the rebound stop [m]."""
        return self.arm_length * (math.sin(self.rebound_stop) - math.sin(self.jounce_stop))

    @property
    def static_sag(self) -> float:
        """Vertical wheel rise from the bar's free angle to the rest position [m]."""
        return self.arm_length * (math.sin(self.free_angle) - math.sin(self.arm_angle))

    @property
    def static_wheel_load(self) -> float:
        """Vertical force at the wheel centre [N] balanced by the bar at rest."""
        return self.torsion_preload / (self.arm_length * math.cos(self.arm_angle))

    @property
    def vertical_stiffness(self) -> float:
        """Linearised vertical stiffness at the wheel centre at rest [N/m].

        With F(theta) = M(theta) / (L cos theta) and dz = -L cos(theta) dtheta:
        ``k_z = k / (L cos)^2 - M sin / (L^2 cos^3)`` at the rest angle.
        """
        L, th = self.arm_length, self.arm_angle
        c, s = math.cos(th), math.sin(th)
        return self.torsion_rate / (L * c) ** 2 - self.torsion_preload * s / (L * L * c**3)

    @property
    def vertical_damping(self) -> float:
        """Linearised vertical damping at the wheel centre at rest [N s/m]."""
        return self.damper_rate / (self.arm_length * math.cos(self.arm_angle)) ** 2


@dataclass(frozen=True)
class Suspension:
    """The road arms, front (station 1) to rear."""

    template: str
    stations: tuple[RoadArm, ...]


@dataclass(frozen=True)
class Roadwheel:
    """Roadwheel (all stations): radius [m], mass [kg], spin inertia [kg m^2] and the
    radial penalty stiffness of the track-wheel contact [N/m^2] (force per unit track
    length per unit penetration)."""

    template: str
    radius: float
    mass: float
    inertia: float
    contact_stiffness: float


@dataclass(frozen=True)
class Tensioner:
    """Track adjuster: a preloaded spring-damper along ``direction_deg`` (from +X,
    counter-clockwise) pushing the idler away from the hull; ``preload`` [N] is the
    spring force at the rest position, ``stiffness`` [N/m], ``damping`` [N s/m]."""

    template: str
    direction_deg: float
    stiffness: float
    preload: float
    damping: float

    @property
    def direction(self) -> np.ndarray:
        a = math.radians(self.direction_deg)
        return np.array([math.cos(a), math.sin(a)])


@dataclass(frozen=True)
class Idler:
    """Front idler on a track adjuster: centre at rest [m], radius [m], mass [kg],
    spin inertia [kg m^2]."""

    template: str
    position: tuple[float, float]
    radius: float
    mass: float
    inertia: float
    tensioner: Tensioner


@dataclass(frozen=True)
class Sprocket:
    """Rear drive sprocket fixed on the hull: centre [m], pitch radius [m], mass [kg],
    spin inertia [kg m^2], number of teeth (pitch radius = pitch / (2 sin(pi/teeth)))."""

    template: str
    position: tuple[float, float]
    radius: float
    mass: float
    inertia: float
    teeth: int


@dataclass(frozen=True)
class SupportRoller:
    """Support roller of the top run, fixed on the hull: centre [m], radius [m],
    mass [kg], spin inertia [kg m^2]."""

    template: str
    position: tuple[float, float]
    radius: float
    mass: float
    inertia: float


@dataclass(frozen=True)
class Track:
    """Track properties (both sides lumped).

    Attributes
    ----------
    variant : str
        ``"pitch"`` (multi-pitch track, one element per pitch) or ``"band"``.
    EA : float
        Axial stiffness [N].
    mass_per_length : float
        [kg/m].
    width : float
        Contact width [m] (twice one track's width).
    pitch : float
        Shoe pitch [m].
    elements : int
        Elements of the ground segment (pitch: the pitches over it at rest; band: any).
    adaptive : bool
        Adaptive mesh (pitch track only; a band mesh is fixed).
    shoes : int
        Shoes per track loop (one side).
    pin_stiffness : float
        Torsional stiffness of one pin's bushings, both sides [N m/rad] (pitch variants).
    bending_stiffness : float
        Bending stiffness EI of the band variant, both sides [N m^2].
    """

    template: str
    variant: str
    EA: float
    mass_per_length: float
    width: float
    pitch: float
    elements: int
    adaptive: bool
    shoes: int
    pin_stiffness: float
    bending_stiffness: float

    @property
    def loop_length(self) -> float:
        """Unstretched loop length [m] = shoes * pitch."""
        return self.shoes * self.pitch

    @property
    def mass(self) -> float:
        """Track mass, both sides [kg]."""
        return self.mass_per_length * self.loop_length

    @property
    def adaptive_mesh(self) -> bool:
        """True when the segment uses the adaptive pitch mesh."""
        return self.variant == "pitch" and self.adaptive


@dataclass(frozen=True)
class Soil:
    """The soil under the vehicle: ``law`` is the :class:`~exudyn_twt.terramechanics.soils.BekkerSoil`;
    ``inline`` is True when the vehicle file defines it, False for a shipped soil."""

    name: str
    law: Any
    inline: bool


@dataclass(frozen=True)
class TorqueProfile:
    """Prescribed sprocket torque [N m] (both sprockets) versus time [s], linear
    interpolation, constant beyond the ends."""

    template: str
    time: tuple[float, ...]
    torque: tuple[float, ...]

    def torque_at(self, t: float | np.ndarray) -> float | np.ndarray:
        out = np.interp(t, self.time, self.torque)
        return float(out) if np.ndim(out) == 0 else out


@dataclass(frozen=True)
class SpeedController:
    """PI speed controller on the sprocket torque: target vehicle speed [m/s] versus
    time [s] (linear interpolation), ``torque = kp e + ki int(e)`` with
    ``e = target - speed``, clipped to +-``torque_limit``.
    Units: kp [N m/(m/s)], ki [N m/m], torque_limit [N m]."""

    template: str
    time: tuple[float, ...]
    speed: tuple[float, ...]
    kp: float
    ki: float
    torque_limit: float

    def target_speed(self, t: float | np.ndarray) -> float | np.ndarray:
        out = np.interp(t, self.time, self.speed)
        return float(out) if np.ndim(out) == 0 else out


# ---------------------------------------------------------------------------
# Reading and checking
# ---------------------------------------------------------------------------


def _fmt(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


class _Reader:
    """Typed access to the raw TOML tables with file/key/value error messages."""

    def __init__(self, source: str) -> None:
        self.source = source

    # -- errors
    def fail(self, key: str, value: Any, why: str) -> None:
        raise ValueError(f"{self.source}: {key} = {_fmt(value)}: {why}")

    def fail_missing(self, key: str, why: str = "missing (required)") -> None:
        raise ValueError(f"{self.source}: {key}: {why}")

    # -- tables
    def table(self, data: Mapping[str, Any], key: str, path: str) -> dict:
        full = f"{path}.{key}" if path else key
        if key not in data:
            self.fail_missing(full, "missing table (required)")
        value = data[key]
        if not isinstance(value, dict):
            self.fail(full, value, "must be a table")
        return value

    def check_keys(self, data: Mapping[str, Any], path: str, allowed: Sequence[str]) -> None:
        for key, value in data.items():
            if key not in allowed:
                full = f"{path}.{key}" if path else key
                close = difflib.get_close_matches(key, list(allowed), n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                where = f"[{path}]" if path else "the top level"
                self.fail(
                    full, value,
                    f"unknown key{hint} (allowed in {where}: {', '.join(allowed)})",
                )

    # -- scalars
    def number(self, data: Mapping[str, Any], key: str, path: str, cond: str = "any",
               unit: str = "", default: float | None = None) -> float:
        full = f"{path}.{key}"
        if key not in data:
            if default is not None:
                return float(default)
            self.fail_missing(full)
        value = data[key]
        u = f" [{unit}]" if unit else ""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(full, value, f"must be a number{u}")
        v = float(value)
        if not math.isfinite(v):
            self.fail(full, value, f"must be finite{u}")
        if cond == "positive" and not v > 0.0:
            self.fail(full, value, f"must be > 0{u}")
        if cond == "nonnegative" and not v >= 0.0:
            self.fail(full, value, f"must be >= 0{u}")
        return v

    def integer(self, data: Mapping[str, Any], key: str, path: str, minimum: int) -> int:
        full = f"{path}.{key}"
        if key not in data:
            self.fail_missing(full)
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(full, value, "must be an integer")
        if value < minimum:
            self.fail(full, value, f"must be an integer >= {minimum}")
        return int(value)

    def boolean(self, data: Mapping[str, Any], key: str, path: str) -> bool:
        full = f"{path}.{key}"
        if key not in data:
            self.fail_missing(full)
        value = data[key]
        if not isinstance(value, bool):
            self.fail(full, value, "must be true or false")
        return value

    def string(self, data: Mapping[str, Any], key: str, path: str,
               choices: Sequence[str] | None = None, default: str | None = None) -> str:
        full = f"{path}.{key}"
        if key not in data:
            if default is not None:
                return default
            self.fail_missing(full)
        value = data[key]
        if not isinstance(value, str):
            self.fail(full, value, "must be a string")
        if choices is not None and value not in choices:
            self.fail(full, value, f"must be one of {', '.join(repr(c) for c in choices)}")
        return value

    def point(self, data: Mapping[str, Any], key: str, path: str) -> tuple[float, float]:
        full = f"{path}.{key}"
        if key not in data:
            self.fail_missing(full)
        value = data[key]
        if (not isinstance(value, list) or len(value) != 2
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
            self.fail(full, value, "must be a point [X, Z] of two numbers [m]")
        if not all(math.isfinite(v) for v in value):
            self.fail(full, value, "must be finite [m]")
        return (float(value[0]), float(value[1]))

    def series(self, data: Mapping[str, Any], key: str, path: str, unit: str,
               cond: str = "any") -> tuple[float, ...]:
        full = f"{path}.{key}"
        if key not in data:
            self.fail_missing(full)
        value = data[key]
        if not isinstance(value, list) or not value:
            self.fail(full, value, f"must be a non-empty list of numbers [{unit}]")
        out = []
        for i, v in enumerate(value):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                self.fail(f"{full}[{i}]", v, f"must be a finite number [{unit}]")
            if cond == "nonnegative" and v < 0.0:
                self.fail(f"{full}[{i}]", v, f"must be >= 0 [{unit}]")
            out.append(float(v))
        return tuple(out)

    def template(self, data: Mapping[str, Any], path: str, kind: str) -> str:
        return self.string(data, "template", path, choices=TEMPLATES[kind])


_TOP_KEYS = ("vehicle", "hull", "suspension", "roadwheel", "idler", "sprocket",
             "support_rollers", "track", "soil", "drive")
_ARM_KEYS = ("arm_length", "arm_angle_deg", "torsion_rate", "torsion_preload", "damper_rate",
             "jounce_stop_deg", "rebound_stop_deg", "stop_stiffness", "arm_mass", "arm_inertia")
_ARM_RULES = {
    "arm_length": ("positive", "m"),
    "arm_angle_deg": ("any", "deg"),
    "torsion_rate": ("positive", "N m/rad"),
    "torsion_preload": ("nonnegative", "N m"),
    "damper_rate": ("nonnegative", "N m s/rad"),
    "jounce_stop_deg": ("any", "deg"),
    "rebound_stop_deg": ("any", "deg"),
    "stop_stiffness": ("positive", "N m/rad"),
    "arm_mass": ("positive", "kg"),
    "arm_inertia": ("positive", "kg m^2"),
}
_SOIL_PARAMS = ("n", "kc", "kphi", "cohesion", "shear_modulus")


def _read_hull(r: _Reader, data: dict) -> Hull:
    t = r.table(data, "hull", "")
    r.check_keys(t, "hull", ("template", "mass", "pitch_inertia", "com"))
    return Hull(
        template=r.template(t, "hull", "hull"),
        mass=r.number(t, "mass", "hull", "positive", "kg"),
        pitch_inertia=r.number(t, "pitch_inertia", "hull", "positive", "kg m^2"),
        com=r.point(t, "com", "hull"),
    )


def _read_suspension(r: _Reader, data: dict) -> Suspension:
    t = r.table(data, "suspension", "")
    r.check_keys(t, "suspension", ("template", "common", "stations"))
    template = r.template(t, "suspension", "suspension")
    common = t.get("common", {})
    if not isinstance(common, dict):
        r.fail("suspension.common", common, "must be a table")
    r.check_keys(common, "suspension.common", _ARM_KEYS)
    stations = t.get("stations")
    if stations is None:
        r.fail_missing("suspension.stations", "missing array of tables (required)")
    if not isinstance(stations, list) or not all(isinstance(s, dict) for s in stations):
        r.fail("suspension.stations", stations, "must be an array of tables [[suspension.stations]]")
    if len(stations) < 2:
        r.fail("suspension.stations", stations, "needs at least 2 stations")
    arms = []
    for i, st in enumerate(stations):
        path = f"suspension.stations[{i}]"
        r.check_keys(st, path, ("station", "pivot") + _ARM_KEYS)
        number = r.integer(st, "station", path, 1)
        if number != i + 1:
            r.fail(f"{path}.station", number,
                   f"stations must be numbered 1..N from the front in file order; expected {i + 1}")
        values = {}
        origin = {}
        for key in _ARM_KEYS:
            cond, unit = _ARM_RULES[key]
            if key in st:
                values[key] = r.number(st, key, path, cond, unit)
                origin[key] = f"{path}.{key}"
            elif key in common:
                values[key] = r.number(common, key, "suspension.common", cond, unit)
                origin[key] = f"suspension.common.{key}"
            else:
                r.fail_missing(f"{path}.{key}",
                               "missing (set it in the station or in [suspension.common])")
        for key in ("arm_angle_deg", "jounce_stop_deg", "rebound_stop_deg"):
            if not -90.0 < values[key] < 90.0:
                r.fail(origin[key], values[key], "arm angles must lie in (-90, 90) deg below horizontal")
        if not values["jounce_stop_deg"] < values["arm_angle_deg"]:
            r.fail(origin["jounce_stop_deg"], values["jounce_stop_deg"],
                   f"must be < arm_angle_deg = {values['arm_angle_deg']!r} "
                   f"(jounce raises the wheel, decreasing the angle)")
        if not values["rebound_stop_deg"] > values["arm_angle_deg"]:
            r.fail(origin["rebound_stop_deg"], values["rebound_stop_deg"],
                   f"must be > arm_angle_deg = {values['arm_angle_deg']!r}")
        arms.append(RoadArm(station=number, template=template, pivot=r.point(st, "pivot", path),
                            **values))
    return Suspension(template=template, stations=tuple(arms))


def _read_roadwheel(r: _Reader, data: dict) -> Roadwheel:
    t = r.table(data, "roadwheel", "")
    p = "roadwheel"
    r.check_keys(t, p, ("template", "radius", "mass", "inertia", "contact_stiffness"))
    return Roadwheel(
        template=r.template(t, p, "roadwheel"),
        radius=r.number(t, "radius", p, "positive", "m"),
        mass=r.number(t, "mass", p, "positive", "kg"),
        inertia=r.number(t, "inertia", p, "positive", "kg m^2"),
        contact_stiffness=r.number(t, "contact_stiffness", p, "positive", "N/m^2"),
    )


def _read_idler(r: _Reader, data: dict) -> Idler:
    t = r.table(data, "idler", "")
    p = "idler"
    r.check_keys(t, p, ("template", "position", "radius", "mass", "inertia", "tensioner"))
    tt = r.table(t, "tensioner", p)
    q = "idler.tensioner"
    r.check_keys(tt, q, ("template", "direction_deg", "stiffness", "preload", "damping"))
    tensioner = Tensioner(
        template=r.template(tt, q, "tensioner"),
        direction_deg=r.number(tt, "direction_deg", q, "any", "deg"),
        stiffness=r.number(tt, "stiffness", q, "positive", "N/m"),
        preload=r.number(tt, "preload", q, "positive", "N"),
        damping=r.number(tt, "damping", q, "nonnegative", "N s/m"),
    )
    return Idler(
        template=r.template(t, p, "idler"),
        position=r.point(t, "position", p),
        radius=r.number(t, "radius", p, "positive", "m"),
        mass=r.number(t, "mass", p, "positive", "kg"),
        inertia=r.number(t, "inertia", p, "positive", "kg m^2"),
        tensioner=tensioner,
    )


def _read_sprocket(r: _Reader, data: dict) -> Sprocket:
    t = r.table(data, "sprocket", "")
    p = "sprocket"
    r.check_keys(t, p, ("template", "position", "radius", "mass", "inertia", "teeth"))
    return Sprocket(
        template=r.template(t, p, "sprocket"),
        position=r.point(t, "position", p),
        radius=r.number(t, "radius", p, "positive", "m"),
        mass=r.number(t, "mass", p, "positive", "kg"),
        inertia=r.number(t, "inertia", p, "positive", "kg m^2"),
        teeth=r.integer(t, "teeth", p, 3),
    )


def _read_rollers(r: _Reader, data: dict) -> tuple[SupportRoller, ...]:
    if "support_rollers" not in data:
        r.fail_missing("support_rollers", "missing array of tables (required; may be empty: support_rollers = [])")
    rows = data["support_rollers"]
    if not isinstance(rows, list) or not all(isinstance(s, dict) for s in rows):
        r.fail("support_rollers", rows, "must be an array of tables [[support_rollers]]")
    out = []
    for i, t in enumerate(rows):
        p = f"support_rollers[{i}]"
        r.check_keys(t, p, ("template", "position", "radius", "mass", "inertia"))
        out.append(SupportRoller(
            template=r.template(t, p, "support_roller"),
            position=r.point(t, "position", p),
            radius=r.number(t, "radius", p, "positive", "m"),
            mass=r.number(t, "mass", p, "positive", "kg"),
            inertia=r.number(t, "inertia", p, "positive", "kg m^2"),
        ))
    if any(out[i + 1].position[0] >= out[i].position[0] for i in range(len(out) - 1)):
        i = next(i for i in range(len(out) - 1) if out[i + 1].position[0] >= out[i].position[0])
        r.fail(f"support_rollers[{i + 1}].position", list(out[i + 1].position),
               f"rollers must be listed front to rear (X decreasing); previous X = {out[i].position[0]!r}")
    return tuple(out)


def _read_track(r: _Reader, data: dict) -> Track:
    t = r.table(data, "track", "")
    p = "track"
    r.check_keys(t, p, ("template", "variant", "EA", "mass_per_length", "width", "pitch",
                        "elements", "adaptive", "shoes", "pin_stiffness", "bending_stiffness"))
    return Track(
        template=r.template(t, p, "track"),
        variant=r.string(t, "variant", p, choices=("pitch", "band")),
        EA=r.number(t, "EA", p, "positive", "N"),
        mass_per_length=r.number(t, "mass_per_length", p, "positive", "kg/m"),
        width=r.number(t, "width", p, "positive", "m"),
        pitch=r.number(t, "pitch", p, "positive", "m"),
        elements=r.integer(t, "elements", p, 2),
        adaptive=r.boolean(t, "adaptive", p),
        shoes=r.integer(t, "shoes", p, 4),
        pin_stiffness=r.number(t, "pin_stiffness", p, "nonnegative", "N m/rad"),
        bending_stiffness=r.number(t, "bending_stiffness", p, "nonnegative", "N m^2"),
    )


def _read_soil(r: _Reader, data: dict) -> Soil:
    from exudyn_twt.terramechanics import soils  # lazy: the soil registry reads models/soils

    t = r.table(data, "soil", "")
    p = "soil"
    inline_keys = _SOIL_PARAMS + ("friction_angle_deg", "friction_angle")
    r.check_keys(t, p, ("name", "onset_sinkage", "source", "uncertain") + inline_keys)
    name = r.string(t, "name", p)
    onset = r.number(t, "onset_sinkage", p, "positive", "m") if "onset_sinkage" in t else None
    given = [k for k in inline_keys if k in t]
    if not given:
        for k in ("source", "uncertain"):
            if k in t:
                r.fail(f"soil.{k}", t[k], "only allowed with an inline soil (the shipped soil files carry their own)")
        try:
            law = soils.get(name)
        except ValueError as exc:
            r.fail("soil.name", name, str(exc))
        if onset is not None:
            law = law.with_onset(onset)
        return Soil(name=law.name, law=law, inline=False)
    # inline Bekker / Janosi-Hanamoto soil, same keys and units as models/soils/*.toml
    for k in _SOIL_PARAMS:
        if k not in t:
            r.fail_missing(f"soil.{k}", f"missing (an inline soil needs {', '.join(_SOIL_PARAMS)} "
                                       f"and friction_angle_deg)")
    if ("friction_angle_deg" in t) == ("friction_angle" in t):
        r.fail_missing("soil.friction_angle_deg", "give exactly one of friction_angle_deg [deg] "
                                                  "or friction_angle [rad]")
    vals = {
        "n": r.number(t, "n", p, "positive", "-"),
        "kc": r.number(t, "kc", p, "nonnegative", "N/m^(n+1)"),
        "kphi": r.number(t, "kphi", p, "nonnegative", "N/m^(n+2)"),
        "cohesion": r.number(t, "cohesion", p, "nonnegative", "Pa"),
        "shear_modulus": r.number(t, "shear_modulus", p, "positive", "m"),
    }
    if "friction_angle_deg" in t:
        deg = r.number(t, "friction_angle_deg", p, "nonnegative", "deg")
        if not deg < 90.0:
            r.fail("soil.friction_angle_deg", t["friction_angle_deg"], "must be < 90 [deg]")
        phi = math.radians(deg)
    else:
        phi = r.number(t, "friction_angle", p, "nonnegative", "rad")
        if not phi < 0.5 * math.pi:
            r.fail("soil.friction_angle", t["friction_angle"], "must be < pi/2 [rad]")
    source = r.string(t, "source", p, default="")
    uncertain = t.get("uncertain", [])
    if not isinstance(uncertain, list) or not all(isinstance(u, str) for u in uncertain):
        r.fail("soil.uncertain", uncertain, "must be a list of parameter names")
    uncertain = ["friction_angle" if u == "friction_angle_deg" else u for u in uncertain]
    kwargs = {"onset_sinkage": onset} if onset is not None else {}
    try:
        law = soils.BekkerSoil(vals["n"], vals["kc"], vals["kphi"], vals["cohesion"], phi,
                               vals["shear_modulus"], name=name, source=source,
                               uncertain=tuple(uncertain), **kwargs)
    except ValueError as exc:
        r.fail("soil", {k: t[k] for k in t}, str(exc))
    return Soil(name=name, law=law, inline=True)


def _read_drive(r: _Reader, data: dict) -> TorqueProfile | SpeedController:
    t = r.table(data, "drive", "")
    p = "drive"
    template = r.template(t, p, "drive")
    if template == "TorqueProfile":
        r.check_keys(t, p, ("template", "time", "torque"))
        series_key, unit = "torque", "N m"
    else:
        r.check_keys(t, p, ("template", "time", "speed", "kp", "ki", "torque_limit"))
        series_key, unit = "speed", "m/s"
    time = r.series(t, "time", p, "s", "nonnegative")
    values = r.series(t, series_key, p, unit, "nonnegative" if series_key == "speed" else "any")
    for i in range(1, len(time)):
        if not time[i] > time[i - 1]:
            r.fail(f"drive.time[{i}]", time[i], f"times must be strictly increasing; previous {time[i - 1]!r}")
    if len(values) != len(time):
        r.fail(f"drive.{series_key}", t[series_key],
               f"must have as many entries as drive.time ({len(time)}), has {len(values)}")
    if template == "TorqueProfile":
        return TorqueProfile(template=template, time=time, torque=values)
    return SpeedController(
        template=template, time=time, speed=values,
        kp=r.number(t, "kp", p, "positive", "N m/(m/s)"),
        ki=r.number(t, "ki", p, "nonnegative", "N m/m"),
        torque_limit=r.number(t, "torque_limit", p, "positive", "N m"),
    )


# ---------------------------------------------------------------------------
# Track loop geometry (belt around convex wheels)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class LoopPiece:
    """A straight span of the track loop from wheel ``frm`` to wheel ``to``
    (labels such as ``"sprocket"``, ``"roadwheel 7"``, ``"idler"``, ``"roller 1"``)."""

    frm: str
    to: str
    start: tuple[float, float]
    end: tuple[float, float]

    @property
    def length(self) -> float:
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])

    @property
    def direction(self) -> np.ndarray:
        d = np.subtract(self.end, self.start)
        return d / np.hypot(*d)


def _belt(circles: Sequence[tuple[str, np.ndarray, float]]) -> tuple[list[LoopPiece], list[float]]:
    """Straight pieces and wrap angles of a belt around circles listed counter-clockwise.

    Consecutive circles are joined by their external tangent on the outer side (to the
    right of the direction of travel); wrap angles are signed (negative: the belt does
    not bear on that circle).
    """
    n = len(circles)
    pieces, normals = [], []
    for i in range(n):
        (na, ca, ra), (nb, cb, rb) = circles[i], circles[(i + 1) % n]
        d = np.subtract(cb, ca)
        D = float(np.hypot(*d))
        e = d / D
        right = np.array([e[1], -e[0]])
        s = (ra - rb) / D
        nrm = math.sqrt(max(0.0, 1.0 - s * s)) * right + s * e
        pieces.append(LoopPiece(na, nb, tuple(float(x) for x in ca + ra * nrm),
                              tuple(float(x) for x in cb + rb * nrm)))
        normals.append(nrm)
    wraps = []
    for j in range(n):
        a, b = normals[j - 1], normals[j]
        w = math.atan2(a[0] * b[1] - a[1] * b[0], float(a @ b))
        # a wrap beyond pi comes out of atan2 below -pi/2; a circle that the belt does
        # not bear on bends it the other way by less than pi/2
        wraps.append(w + 2.0 * math.pi if w < -0.5 * math.pi else w)
    return pieces, wraps


# ---------------------------------------------------------------------------
# The vehicle
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Vehicle:
    """A validated vehicle description. Build it with :func:`load_vehicle`."""

    name: str
    description: str
    source: str
    hull: Hull
    suspension: Suspension
    roadwheel: Roadwheel
    idler: Idler
    sprocket: Sprocket
    support_rollers: tuple[SupportRoller, ...]
    track: Track
    soil: Soil
    drive: TorqueProfile | SpeedController
    raw: dict = field(repr=False, compare=False)

    # ----------------------------------------------------------- structure
    @property
    def stations(self) -> tuple[RoadArm, ...]:
        """Road arms front (station 1) to rear."""
        return self.suspension.stations

    @property
    def stations_rear_to_front(self) -> tuple[RoadArm, ...]:
        """Road arms rear to front: the super-element's wheel order (X increasing)."""
        return tuple(reversed(self.suspension.stations))

    def wheel_centres(self) -> np.ndarray:
        """Roadwheel centres at rest, shape (N, 2) [m], front to rear."""
        return np.array([arm.wheel_centre for arm in self.stations])

    @property
    def ground_segment_length(self) -> float:
        """Distance between the rearmost and the frontmost roadwheel centre at rest [m]."""
        c = self.wheel_centres()
        return float(np.hypot(*(c[0] - c[-1])))

    # ----------------------------------------------------------- masses
    @property
    def sprung_mass(self) -> float:
        """Hull + sprocket + idler + support rollers [kg] (the bodies the arms carry)."""
        return (self.hull.mass + self.sprocket.mass + self.idler.mass
                + sum(r.mass for r in self.support_rollers))

    @property
    def unsprung_mass(self) -> float:
        """Roadwheels and road arms [kg]."""
        return len(self.stations) * self.roadwheel.mass + sum(a.arm_mass for a in self.stations)

    @property
    def total_mass(self) -> float:
        """All bodies plus the track [kg] (the combat mass)."""
        return self.sprung_mass + self.unsprung_mass + self.track.mass

    # ----------------------------------------------------------- track loop
    def track_loop(self) -> tuple[list[LoopPiece], dict[str, float]]:
        """Track loop at rest: straight pieces (counter-clockwise, starting at the
        sprocket going to the rear roadwheel) and the wrap angle [rad] on each wheel."""
        circles: list[tuple[str, np.ndarray, float]] = [
            ("sprocket", np.array(self.sprocket.position), self.sprocket.radius)]
        for arm in self.stations_rear_to_front:
            circles.append((f"roadwheel {arm.station}", arm.wheel_centre, self.roadwheel.radius))
        circles.append(("idler", np.array(self.idler.position), self.idler.radius))
        for i, roller in enumerate(self.support_rollers):
            circles.append((f"roller {i + 1}", np.array(roller.position), roller.radius))
        pieces, wraps = _belt(circles)
        return pieces, {name: w for (name, _, _), w in zip(circles, wraps)}

    def track_loop_length(self) -> float:
        """Length of the track path around the wheels at rest [m]."""
        pieces, wraps = self.track_loop()
        radius = {"sprocket": self.sprocket.radius, "idler": self.idler.radius}
        for arm in self.stations:
            radius[f"roadwheel {arm.station}"] = self.roadwheel.radius
        for i, roller in enumerate(self.support_rollers):
            radius[f"roller {i + 1}"] = roller.radius
        return sum(p.length for p in pieces) + sum(radius[k] * w for k, w in wraps.items())

    def check_soil_carries(self, soil: Any) -> None:
        """Refuse a soil the vehicle would sink into beyond its roadwheel radius.

        The whole weight on the ground run (rear to front roadwheel centre, track width)
        as a Bekker plate (`exudyn_twt.element.statics.check_soil_carries`).

        Raises
        ------
        ValueError
            Naming the soil, the plate sinkage and the radius.
        """
        from exudyn_twt.element.statics import check_soil_carries
        centres = np.array([a.wheel_centre for a in self.stations_rear_to_front])
        check_soil_carries(soil, self.total_mass * GRAVITY, self.track.width,
                           float(np.hypot(*(centres[-1] - centres[0]))), self.roadwheel.radius, f"the {self.name}")

    def soils_not_carried(self) -> list[str]:
        """The shipped soils (:func:`exudyn_twt.terramechanics.soils.names`, in that order) that cannot carry
        the vehicle (:meth:`check_soil_carries`)."""
        from exudyn_twt.terramechanics import soils

        refused = []
        for name in soils.names():
            try:
                self.check_soil_carries(soils.get(name))
            except ValueError:
                refused.append(name)
        return refused

    def static_track_tension(self) -> float:
        """Static track tension, both sides [N], from the adjuster preload.

        The adjuster pushes the idler along its direction u with the preload P; the
        two spans at the idler (incoming t_in from the front roadwheel, outgoing
        t_out along the top run) pull with T (t_out - t_in), so
        ``T = P / ((t_in - t_out) . u)``.
        """
        pieces, _ = self.track_loop()
        t_in = next(p for p in pieces if p.to == "idler").direction
        t_out = next(p for p in pieces if p.frm == "idler").direction
        return self.idler.tensioner.preload / float((t_in - t_out) @ self.idler.tensioner.direction)

    # ----------------------------------------------------------- suspension
    def static_station_load(self) -> float:
        """Design load per station at the wheel centre [N]: sprung weight / N."""
        return self.sprung_mass * GRAVITY / len(self.stations)

    def bounce_frequency(self) -> float:
        """Uncoupled hull bounce frequency [Hz]: sqrt(sum k_z / sprung mass) / 2 pi."""
        k = sum(a.vertical_stiffness for a in self.stations)
        return math.sqrt(k / self.sprung_mass) / (2.0 * math.pi)

    def pitch_frequency(self) -> float:
        """Uncoupled hull pitch frequency [Hz]: sqrt(sum k_z x^2 / I) / 2 pi, x from the CoM."""
        xc = self.hull.com[0]
        k = sum(a.vertical_stiffness * (a.wheel_centre[0] - xc) ** 2 for a in self.stations)
        return math.sqrt(k / self.hull.pitch_inertia) / (2.0 * math.pi)

    def damping_ratios(self) -> tuple[float, float]:
        """Uncoupled (bounce, pitch) damping ratios [-] of the rotary dampers."""
        xc = self.hull.com[0]
        kz = sum(a.vertical_stiffness for a in self.stations)
        cz = sum(a.vertical_damping for a in self.stations)
        kt = sum(a.vertical_stiffness * (a.wheel_centre[0] - xc) ** 2 for a in self.stations)
        ct = sum(a.vertical_damping * (a.wheel_centre[0] - xc) ** 2 for a in self.stations)
        return (cz / (2.0 * math.sqrt(kz * self.sprung_mass)),
                ct / (2.0 * math.sqrt(kt * self.hull.pitch_inertia)))

    def summary(self) -> str:
        """Derived quantities, one per line."""
        arm = self.stations[0]
        zb, zp = self.damping_ratios()
        lines = [
            f"{self.name} ({self.source})",
            f"  total mass              {self.total_mass:10.1f} kg",
            f"  sprung / unsprung / track {self.sprung_mass:.0f} / {self.unsprung_mass:.0f} / {self.track.mass:.0f} kg",
            f"  ground segment          {self.ground_segment_length:10.3f} m",
            f"  static sag / travel     {arm.static_sag:.4f} / {arm.travel:.4f} m (ratio {arm.static_sag / arm.travel:.3f}) at station 1",
            f"  bounce / pitch          {self.bounce_frequency():.3f} / {self.pitch_frequency():.3f} Hz",
            f"  damping ratios          {zb:.3f} (bounce) / {zp:.3f} (pitch)",
            f"  static track tension    {self.static_track_tension() / 2:.0f} N per side",
            f"  track loop: geometry    {self.track_loop_length():.3f} m, shoes x pitch {self.track.loop_length:.3f} m",
        ]
        return "\n".join(lines)

    # ----------------------------------------------------------- overrides
    def with_overrides(self, changes: Mapping[str, Any]) -> "Vehicle":
        """Return a new vehicle with values replaced by dotted key, re-validated.

        ``changes`` maps keys such as ``"track.EA"``, ``"hull.mass"`` or
        ``"suspension.stations[3].torsion_rate"`` to new values (``None`` removes the
        key). The whole description is checked again; errors name the key.
        """
        raw = copy.deepcopy(self.raw)
        for key, value in changes.items():
            _set_dotted(raw, key, value, self.source)
        label = f"{self.source} (override {', '.join(changes)})"
        return _build(raw, label)

    def with_track(self, **changes: Any) -> "Vehicle":
        """New vehicle with track fields replaced, e.g. ``with_track(variant="band",
        elements=150)`` or ``with_track(EA=10 * v.track.EA)``."""
        return self.with_overrides({f"track.{k}": v for k, v in changes.items()})

    def with_hull(self, **changes: Any) -> "Vehicle":
        """New vehicle with hull fields replaced."""
        return self.with_overrides({f"hull.{k}": _plain(v) for k, v in changes.items()})

    def with_suspension(self, **changes: Any) -> "Vehicle":
        """New vehicle with road-arm fields set for ALL stations (for example
        ``with_suspension(damper_rate=0.0)``)."""
        out: dict[str, Any] = {}
        for k, v in changes.items():
            out[f"suspension.common.{k}"] = v
            for i, st in enumerate(self.raw["suspension"]["stations"]):
                if k in st:
                    out[f"suspension.stations[{i}].{k}"] = None
        return self.with_overrides(out)

    def with_station(self, station: int, **changes: Any) -> "Vehicle":
        """New vehicle with road-arm fields replaced at one station (1 = front)."""
        n = len(self.stations)
        if isinstance(station, bool) or not isinstance(station, int) or not 1 <= station <= n:
            raise ValueError(f"{self.source}: station = {station!r}: must be an integer in 1..{n}")
        return self.with_overrides(
            {f"suspension.stations[{station - 1}].{k}": _plain(v) for k, v in changes.items()})

    def with_drive(self, drive: TorqueProfile | SpeedController | Mapping[str, Any]) -> "Vehicle":
        """New vehicle with another drive (a record or a ``[drive]`` table as a dict)."""
        table = _record_to_table(drive) if dataclasses.is_dataclass(drive) else dict(drive)
        return self.with_overrides({"drive": table})

    def with_soil(self, soil: Any) -> "Vehicle":
        """New vehicle on another soil: a shipped soil name, a ``[soil]`` table as a
        dict, or a :class:`~exudyn_twt.terramechanics.soils.BekkerSoil`."""
        if isinstance(soil, str):
            table: dict[str, Any] = {"name": soil}
        elif isinstance(soil, Mapping):
            table = dict(soil)
        elif dataclasses.is_dataclass(soil) and not hasattr(soil, "kc"):
            from exudyn_twt.terramechanics import soils
            if soils._shipped_soil(soil.name) != soil:
                raise ValueError(f"{self.source}: soil = {soil.name!r}: a vehicle's inline [soil] table holds a "
                                 f"Bekker soil; put this {type(soil).__name__} in a soil file "
                                 f"(models/soils/README.md) and give its name")
            table = {"name": soil.name}
        elif dataclasses.is_dataclass(soil):
            table = {"name": soil.name, "n": soil.n, "kc": soil.kc, "kphi": soil.kphi,
                     "cohesion": soil.cohesion, "friction_angle": soil.friction_angle,
                     "shear_modulus": soil.shear_modulus, "onset_sinkage": soil.onset_sinkage,
                     "source": soil.source, "uncertain": list(soil.uncertain)}
        else:
            raise ValueError(f"{self.source}: soil = {_fmt(soil)}: expected a soil name, a table or a BekkerSoil")
        return self.with_overrides({"soil": table})


def _plain(value: Any) -> Any:
    """Tuples/arrays to lists (the raw tables hold TOML-like values)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _record_to_table(record: Any) -> dict[str, Any]:
    return {k: _plain(v) for k, v in dataclasses.asdict(record).items()}


_TOKEN = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")


def _set_dotted(raw: dict, key: str, value: Any, source: str) -> None:
    if not isinstance(key, str) or not key:
        raise ValueError(f"{source}: override key {key!r}: must be a dotted key such as 'track.EA'")
    parts = key.split(".")
    node: Any = raw
    for depth, part in enumerate(parts):
        m = _TOKEN.match(part)
        if m is None:
            raise ValueError(f"{source}: override key {key!r}: cannot parse {part!r}")
        name, index = m.group(1), m.group(2)
        last = depth == len(parts) - 1
        if not isinstance(node, dict):
            raise ValueError(f"{source}: override key {key!r}: {'.'.join(parts[:depth])} is not a table")
        if index is None:
            if last:
                if value is None:
                    node.pop(name, None)
                else:
                    node[name] = _plain(value)
                return
            node = node.setdefault(name, {})
        else:
            seq = node.get(name)
            i = int(index)
            if not isinstance(seq, list) or not 0 <= i < len(seq):
                n = len(seq) if isinstance(seq, list) else 0
                raise ValueError(
                    f"{source}: override key {key!r}: index {i} out of range ({name} has {n} entries)")
            if last:
                seq[i] = _plain(value)
                return
            node = seq[i]


def _check_layout(r: _Reader, v: Vehicle) -> None:
    """Cross-table checks: station order, clearances, track consistency, rollers."""
    rw = v.roadwheel.radius
    centres = v.wheel_centres()
    for i in range(1, len(centres)):
        gap = centres[i - 1][0] - centres[i][0]
        if not gap > 0.0:
            r.fail(f"suspension.stations[{i}].pivot", list(v.stations[i].pivot),
                   f"wheel centre at rest X = {centres[i][0]:.4f} m is not behind station "
                   f"{i}'s (X = {centres[i - 1][0]:.4f} m): stations must be ordered front to rear")
        dist = float(np.hypot(*(centres[i - 1] - centres[i])))
        if not dist > 2.0 * rw:
            r.fail(f"suspension.stations[{i}].pivot", list(v.stations[i].pivot),
                   f"roadwheel overlaps station {i}'s (centre distance {dist:.4f} m < 2 r = {2 * rw:.4f} m)")
    front, rear = centres[0], centres[-1]
    sp, idl = np.array(v.sprocket.position), np.array(v.idler.position)
    if not sp[0] < rear[0]:
        r.fail("sprocket.position", list(v.sprocket.position),
               f"the sprocket must lie behind the rearmost roadwheel (X = {rear[0]:.4f} m)")
    if not idl[0] > front[0]:
        r.fail("idler.position", list(v.idler.position),
               f"the idler must lie ahead of the front roadwheel (X = {front[0]:.4f} m)")
    if not np.hypot(*(sp - rear)) > v.sprocket.radius + rw:
        r.fail("sprocket.position", list(v.sprocket.position), "the sprocket overlaps the rearmost roadwheel")
    if not np.hypot(*(idl - front)) > v.idler.radius + rw:
        r.fail("idler.position", list(v.idler.position), "the idler overlaps the front roadwheel")

    tr = v.track
    ground = v.ground_segment_length
    if tr.variant == "pitch" and abs(tr.elements * tr.pitch - ground) > tr.pitch:
        r.fail("track.elements", tr.elements,
               f"a pitch track needs one element per pitch over the ground segment: "
               f"{ground:.4f} m / {tr.pitch!r} m = {ground / tr.pitch:.2f} pitches")
    r_pitch = tr.pitch / (2.0 * math.sin(math.pi / v.sprocket.teeth))
    if abs(v.sprocket.radius - r_pitch) > 0.03 * r_pitch:
        r.fail("sprocket.radius", v.sprocket.radius,
               f"inconsistent with {v.sprocket.teeth} teeth of pitch {tr.pitch!r} m "
               f"(pitch radius {r_pitch:.4f} m, 3 % tolerance)")
    _, wraps = v.track_loop()
    for i, _roller in enumerate(v.support_rollers):
        if wraps[f"roller {i + 1}"] < -1e-9:
            r.fail(f"support_rollers[{i}].position", list(v.support_rollers[i].position),
                   "the roller does not bear on the top run (it lies below the line "
                   "between its neighbours)")
    for name, w in wraps.items():
        if w < -1e-9 and not name.startswith("roller"):
            r.fail("track", name, f"the track loop is not convex at the {name}")
    loop = v.track_loop_length()
    if abs(tr.loop_length - loop) > 0.03 * loop:
        r.fail("track.shoes", tr.shoes,
               f"shoes x pitch = {tr.loop_length:.3f} m differs by more than 3 % from the "
               f"track path around the wheels at rest ({loop:.3f} m)")
    if not v.static_track_tension() > 0.0:
        r.fail("idler.tensioner.direction_deg", v.idler.tensioner.direction_deg,
               "the adjuster does not push the idler against the track")


def _build(raw: dict, source: str) -> Vehicle:
    r = _Reader(source)
    if not isinstance(raw, dict):
        raise ValueError(f"{source}: not a TOML table")
    r.check_keys(raw, "", _TOP_KEYS)
    meta = raw.get("vehicle", {})
    if not isinstance(meta, dict):
        r.fail("vehicle", meta, "must be a table")
    r.check_keys(meta, "vehicle", ("name", "description", "model"))
    v = Vehicle(
        name=r.string(meta, "name", "vehicle", default=Path(source.split(" (")[0]).stem),
        description=r.string(meta, "description", "vehicle", default=""),
        source=source,
        hull=_read_hull(r, raw),
        suspension=_read_suspension(r, raw),
        roadwheel=_read_roadwheel(r, raw),
        idler=_read_idler(r, raw),
        sprocket=_read_sprocket(r, raw),
        support_rollers=_read_rollers(r, raw),
        track=_read_track(r, raw),
        soil=_read_soil(r, raw),
        drive=_read_drive(r, raw),
        raw=raw,
    )
    _check_layout(r, v)
    return v


def vehicles_dir() -> Path:
    """Folder of the shipped vehicle files, ``models_dir() / "vehicles"``."""
    return models_dir() / "vehicles"


def vehicle_names() -> list[str]:
    """Names of the shipped vehicles (file stems in ``models/vehicles``)."""
    return sorted(p.stem for p in vehicles_dir().glob("*.toml"))


def soil_choices_help(vehicle: str | Path = "m1a1") -> str:
    """The ``--soil`` choices for a command's help: ``"one of: a, b, c"``, with the shipped
    soils that cannot carry ``vehicle`` (:meth:`Vehicle.soils_not_carried`) named as refused."""
    from exudyn_twt.terramechanics import soils

    text = f"one of: {', '.join(soils.names()) or 'none found'}"
    try:
        v = load_vehicle(vehicle)
    except ValueError:
        return text
    refused = v.soils_not_carried()
    if refused:
        text += (f"; {', '.join(refused)} cannot carry the {v.name} (it would sink deeper than its roadwheel "
                 "radius) and is refused")
    return text


def load_vehicle(path_or_name: str | Path) -> Vehicle:
    """Read and validate a vehicle file.

    Parameters
    ----------
    path_or_name : str or pathlib.Path
        A path to a TOML file, or a bare name (``"m1a1"``, case-insensitive) that
        resolves to ``models/vehicles/<name>.toml``.

    Returns
    -------
    Vehicle

    Raises
    ------
    ValueError
        If the file is missing or not TOML, or any value is missing, unknown, of the
        wrong type or unphysical; the message names the file, the dotted key and the
        bad value.
    """
    if isinstance(path_or_name, Path) or (
        isinstance(path_or_name, str)
        and ("/" in path_or_name or "\\" in path_or_name or path_or_name.endswith(".toml"))
    ):
        path = Path(path_or_name)
    elif isinstance(path_or_name, str) and path_or_name:
        path = vehicles_dir() / f"{path_or_name.lower()}.toml"
        if not path.is_file():
            raise ValueError(
                f"unknown vehicle {path_or_name!r}: no file {path}; shipped vehicles: "
                f"{', '.join(vehicle_names()) or 'none'}")
    else:
        raise ValueError(f"vehicle: expected a file path or a vehicle name, got {path_or_name!r}")
    try:
        with open(path, "rb") as fh:
            raw = _toml.load(fh)
    except OSError as exc:
        raise ValueError(f"{path}: cannot read vehicle file ({exc})") from None
    except _toml.TOMLDecodeError as exc:
        raise ValueError(f"{path}: invalid TOML ({exc})") from None
    meta = raw.get("vehicle") if isinstance(raw, dict) else None
    if isinstance(meta, dict) and meta.get("model", "2d") != "2d":
        if meta.get("model") != "3d":
            raise ValueError(f"{path}: vehicle.model = {_fmt(meta.get('model'))}: must be \"2d\" (default) or \"3d\"")
        from exudyn_twt.vehicles.vehicle_3d import build_vehicle_3d
        return build_vehicle_3d(raw, str(path), _Reader(str(path)), load_vehicle)
    return _build(raw, str(path))
