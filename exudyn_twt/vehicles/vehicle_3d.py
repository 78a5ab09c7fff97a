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

__all__ = ["Vehicle3D", "Hull3D", "TorqueSplit", "SpeedRatio", "PurePursuit", "STEERING_TEMPLATES",
           "speed_ratio_steering", "pure_pursuit_steering", "read_path_csv", "belt_speeds_of", "ratio_of_curvature",
           "pursuit_point", "pursuit_arc", "pursuit_curvature", "cross_track_error", "DEFAULT_MAX_RATIO",
           "SERVO_STEERINGS", "PATH_REACH",
           "SERVO_DAMPING", "path_file"]

STEERING_TEMPLATES = ("TorqueSplit", "SpeedRatio", "PurePursuit")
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

    def describe(self) -> dict:
        """The steering's parameters (summary.json's ``steering``)."""
        return {"template": self.template, "time": list(self.time), "split": list(self.split)}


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

    follows_path = False
    """The servos' targets need no hull pose (:class:`PurePursuit`'s do)."""

    def belt_speeds(self, t: float, pose: Any = None) -> tuple[float, float]:
        """(left, right) target belt speeds [m/s] at run time ``t`` [s] (``pose`` is not used)."""
        v = float(np.interp(t, self.time, self.speed))
        K = float(np.interp(t, self.time, self.ratio))
        return belt_speeds_of(v, K)

    def shares(self, t: float) -> tuple[float, float]:
        """Not a torque split: the servos set each side's torque."""
        raise TypeError("SpeedRatio steering sets the sprockets' speeds, not a split of the drive torque")

    def describe(self) -> dict:
        """The steering's parameters (summary.json's ``steering``)."""
        return {"template": self.template, "time": list(self.time), "speed": list(self.speed),
                "ratio": list(self.ratio), "damping": self.damping}


def belt_speeds_of(speed: float, ratio: float) -> tuple[float, float]:
    """(left, right) belt speeds [m/s] of mean belt speed ``speed`` [m/s] at ratio ``ratio`` =
    right / left [-]: u_left = 2 v / (1 + K), u_right = 2 K v / (1 + K) (what the servos of
    :class:`SpeedRatio` and :class:`PurePursuit` hold)."""
    v, K = float(speed), float(ratio)
    return 2.0 * v / (1.0 + K), 2.0 * K * v / (1.0 + K)


SERVO_DAMPING = 2.0e6
"""Sprocket servo rate per side [N m s/rad] of the turn study and of ``twt run``'s speed-setting
steerings: at the largest steady torque, about 30 kN m per side, the belt speed lags its target by
30e3 / 2e6 x 0.337 = 5 mm/s (the turn study reports the actual ratio and gives the theory the actual
speeds)."""

DEFAULT_MAX_RATIO = 3.0
"""Largest sprocket speed ratio (and smallest 1 / it) :class:`PurePursuit` commands by default:
the top of the range the turn study checks against Wong's steady-state theory (K = 1 .. 3,
spec three-d.md Sec. 4 check 4; kinematic radius B (K + 1) / (2 (K - 1)) = B = 2.9 m at K = 3)."""


def ratio_of_curvature(kappa: float, gauge: float, max_ratio: float = DEFAULT_MAX_RATIO) -> float:
    """The kinematic (no-slip) sprocket speed ratio K = u_right / u_left of path curvature ``kappa``.

    Parameters
    ----------
    kappa : float
        Signed curvature of the hull's path [1/m], positive turning left (centre on the left).
    gauge : float
        Track gauge B [m] (centre to centre).
    max_ratio : float
        Clip [-], >= 1: K is kept in [1 / max_ratio, max_ratio].

    Returns
    -------
    float
        K = (R + B/2) / (R - B/2) with R = 1 / kappa, written (1 + kappa B/2) / (1 - kappa B/2)
        so that kappa = 0 (straight) gives K = 1 and a right turn (kappa < 0) gives 1 / K of the
        mirrored left turn. The clip acts on kappa, at +/- (2/B) (K_max - 1) / (K_max + 1).
    """
    h = 0.5 * float(gauge)
    k_max = (float(max_ratio) - 1.0) / (float(max_ratio) + 1.0) / h
    kc = min(k_max, max(-k_max, float(kappa)))
    return (1.0 + kc * h) / (1.0 - kc * h)


def _polyline(path: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segment vectors, lengths and the arc length at each point of ``path`` (n x 2)."""
    d = np.diff(path, axis=0)
    lengths = np.hypot(d[:, 0], d[:, 1])
    return d, lengths, np.concatenate(([0.0], np.cumsum(lengths)))


PATH_REACH = 5.0
"""How far [m] along a path from the last projection the next one may land
(:func:`pursuit_arc`): a vehicle moves millimetres per step, so this keeps the projection on
the stretch it is on where the path crosses itself or comes back near itself."""


def _project(path: np.ndarray, p: np.ndarray, near: float | None = None,
             reach: float = PATH_REACH) -> tuple[float, np.ndarray]:
    """Arc length [m] and point of the projection of ``p`` onto the polyline ``path``; the first
    segment is extended backwards and the last one forwards (a point before the start or past
    the end projects onto those lines). With ``near`` [m], only onto the segments within
    ``reach`` [m] of that arc length (the whole path if none is)."""
    d, lengths, s = _polyline(path)
    u = np.einsum("ij,ij->i", p - path[:-1], d) / lengths ** 2
    u[1:] = np.maximum(u[1:], 0.0)
    u[:-1] = np.minimum(u[:-1], 1.0)
    foot = path[:-1] + u[:, None] * d
    dist = np.hypot(*(p - foot).T)
    if near is not None:
        within = (s[1:] >= near - reach) & (s[:-1] <= near + reach)
        if within.any():
            dist = np.where(within, dist, np.inf)
    i = int(np.argmin(dist))
    return float(s[i] + u[i] * lengths[i]), foot[i]


def _point_at(path: np.ndarray, arc: float) -> np.ndarray:
    """The point at arc length ``arc`` [m] along ``path``; beyond the ends along the first /
    last segment's direction."""
    d, lengths, s = _polyline(path)
    i = int(np.clip(np.searchsorted(s, arc, side="right") - 1, 0, len(lengths) - 1))
    return path[i] + (arc - s[i]) / lengths[i] * d[i]


def pursuit_arc(path: Any, position: Any, near: float | None = None) -> float:
    """The arc length [m] along the polyline ``path`` (n x 2) of the projection of ``position``
    (world x, y [m]): the nearest point of the whole path, or with ``near`` (the last step's
    arc length) the nearest within :data:`PATH_REACH` of it, so that a path that crosses itself
    (a figure eight) or comes back near itself is followed along, not switched at the crossing."""
    return _project(np.asarray(path, float), np.asarray(position, float)[:2], near)[0]


def pursuit_point(path: Any, position: Any, lookahead: float, near: float | None = None) -> np.ndarray:
    """The pure-pursuit goal point [m] (world x, y): the projection of ``position`` onto the
    polyline ``path`` (n x 2, n >= 2; :func:`pursuit_arc`, with ``near`` the last arc length),
    then ``lookahead`` [m] further along the path (past the end: along the last segment's
    direction)."""
    path = np.asarray(path, float)
    return _point_at(path, pursuit_arc(path, position, near) + float(lookahead))


def pursuit_curvature(position: Any, heading: Any, goal: Any) -> tuple[float, float]:
    """Pure pursuit (Coulter 1992, CMU-RI-TR-92-01): the curvature [1/m] of the arc that leaves
    ``position`` along ``heading`` (world x, y; normalised here) and passes through ``goal``,
    and the angle alpha [rad] from the heading to the goal (positive to the left).

    kappa = 2 sin(alpha) / L with L = |goal - position| (the distance to the goal point, the
    chord of that arc); positive turning left. 0 where the goal is at the position.
    """
    p = np.asarray(position, float)[:2]
    h = np.asarray(heading, float)[:2]
    h = h / max(math.hypot(h[0], h[1]), 1e-300)
    r = np.asarray(goal, float)[:2] - p
    L = math.hypot(r[0], r[1])
    if L < 1e-12:
        return 0.0, 0.0
    alpha = math.atan2(h[0] * r[1] - h[1] * r[0], h[0] * r[0] + h[1] * r[1])
    return 2.0 * math.sin(alpha) / L, alpha


def cross_track_error(path: Any, x: Any, y: Any) -> np.ndarray:
    """Signed distance [m] of the points (x, y) [m] from the polyline ``path`` (its first and
    last segments extended), positive with the point to the left of the path's direction."""
    path = np.asarray(path, float)
    d, lengths, s = _polyline(path)
    out = []
    for px, py in zip(np.atleast_1d(x), np.atleast_1d(y)):
        p = np.array([float(px), float(py)])
        arc, foot = _project(path, p)
        i = int(np.clip(np.searchsorted(s, arc, side="right") - 1, 0, len(lengths) - 1))
        e = p - foot
        out.append(math.copysign(math.hypot(*e), d[i, 0] * e[1] - d[i, 1] * e[0]))
    return np.array(out)


@dataclass(frozen=True)
class PurePursuit:
    """Path following: pure pursuit on a target path, through the sprocket speed servos of
    :class:`SpeedRatio`.

    At each step (the servos' pre-step) the hull CoM's horizontal position is projected onto
    the path (a polyline in world x, y; first and last segments extended), the goal point is
    ``lookahead`` [m] further along it (:func:`pursuit_point`), the curvature to reach it is
    kappa = 2 sin(alpha) / L (:func:`pursuit_curvature`), and its kinematic sprocket speed
    ratio K = (R + B/2) / (R - B/2), R = 1 / kappa (:func:`ratio_of_curvature`, clipped to
    [1 / ``max_ratio``, ``max_ratio``]); the servos then hold the belt speeds of the mean
    speed v(t) (``time``, ``speed``: linear interpolation, constant beyond the ends) at that
    ratio (:func:`belt_speeds_of`), each with ``damping`` [N m s/rad] as in
    :class:`SpeedRatio`. The kinematic ratio ignores the tracks' slip, so the vehicle turns
    wider than kappa; the loop (the next step's goal point) corrects it.
    """

    template: str
    path: tuple[tuple[float, float], ...]
    lookahead: float
    time: tuple[float, ...]
    speed: tuple[float, ...]
    damping: float
    gauge: float
    max_ratio: float = DEFAULT_MAX_RATIO
    source: str = ""
    follows_path = True
    """The servos' targets need the hull pose (position and heading)."""

    def ratio_at(self, position: Any, heading: Any, near: float | None = None) -> float:
        """The sprocket speed ratio K [-] (right / left) at hull ``position`` [m] and ``heading``
        (world x, y); ``near``: the last step's arc length along the path (:func:`pursuit_arc`)."""
        goal = pursuit_point(self.path, position, self.lookahead, near)
        kappa, _ = pursuit_curvature(position, heading, goal)
        return ratio_of_curvature(kappa, self.gauge, self.max_ratio)

    def belt_speeds(self, t: float, pose: Any = None, near: float | None = None) -> tuple[float, float]:
        """(left, right) target belt speeds [m/s] at run time ``t`` [s] and hull ``pose`` =
        (position, heading), world x, y [m] and a horizontal direction; ``near`` as in
        :meth:`ratio_at`."""
        if pose is None:
            raise TypeError("PurePursuit steering needs the hull pose (position, heading)")
        v = float(np.interp(t, self.time, self.speed))
        return belt_speeds_of(v, self.ratio_at(*pose, near))

    def shares(self, t: float) -> tuple[float, float]:
        """Not a torque split: the servos set each side's torque."""
        raise TypeError("PurePursuit steering sets the sprockets' speeds, not a split of the drive torque")

    def describe(self) -> dict:
        """The steering's parameters (summary.json's ``steering``)."""
        return {"template": self.template, "path": self.source or f"{len(self.path)} points",
                "path_points": len(self.path), "path_length": float(_polyline(np.asarray(self.path))[2][-1]),
                "lookahead": self.lookahead, "time": list(self.time), "speed": list(self.speed),
                "damping": self.damping, "max_ratio": self.max_ratio, "gauge": self.gauge}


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
    steering: TorqueSplit | SpeedRatio | PurePursuit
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
    if template == "PurePursuit":
        r.check_keys(s, "steering", ("template", "path", "lookahead", "time", "speed", "damping", "max_ratio"))
        name = r.string(s, "path", "steering")
        p = Path(name) if Path(name).is_absolute() else here / name
        t = r.series(s, "time", "steering", "s", "nonnegative")
        vals = r.series(s, "speed", "steering", "m/s", "nonnegative")
        if len(vals) != len(t):
            r.fail("steering.speed", list(vals), f"must have as many entries as steering.time ({len(t)}), "
                   f"has {len(vals)}")
        try:
            steering = pure_pursuit_steering(
                p, r.number(s, "lookahead", "steering", "positive", "m"), t, vals,
                r.number(s, "damping", "steering", "positive", "N m s/rad"), hull.gauge,
                r.number(s, "max_ratio", "steering", "positive", "-", default=DEFAULT_MAX_RATIO), r.fail)
        except ValueError as exc:
            if str(exc).startswith(str(source)):
                raise
            r.fail("steering.path", name, str(exc))
        return _vehicle(r, meta, source, gear, hull, steering, raw)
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


SERVO_STEERINGS = (SpeedRatio, PurePursuit)
"""The steerings that set the sprockets' speeds through the servos (the others split the drive torque)."""


def path_file(name: str | Path) -> Path:
    """The target-path file ``name``: the path as given if it is a file, else a shipped one,
    ``models/paths/<name>`` (``.csv`` added if missing; e.g. ``lane_change``)."""
    p = Path(name)
    if p.is_file():
        return p
    from exudyn_twt.support._paths import models_dir
    shipped = models_dir() / "paths" / (p.name if p.suffix == ".csv" else f"{p.name}.csv")
    return shipped if len(p.parts) == 1 and shipped.is_file() else p


def read_path_csv(path: str | Path) -> np.ndarray:
    """A target path from a CSV file with the header ``x_m,y_m`` (world x, y [m]; more columns
    are ignored): the points (n x 2), n >= 2, each finite and apart from the previous one.

    Raises
    ------
    ValueError
        One line naming the file and, where it applies, the row (1 = the first data row) and
        the value: an unreadable file, a missing column, a value that is not a finite number,
        fewer than 2 points, a point repeated (zero-length segment).
    """
    import csv

    name = str(path)
    try:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
    except OSError as exc:
        raise ValueError(f"path file {name}: cannot be read ({exc.strerror or exc})") from None
    rows = [r for r in rows if any(c.strip() for c in r)]
    if not rows:
        raise ValueError(f"path file {name}: empty; needs a header x_m,y_m and at least 2 points")
    header = [c.strip() for c in rows[0]]
    for col in ("x_m", "y_m"):
        if col not in header:
            raise ValueError(f"path file {name}: no column {col!r} in the header {','.join(header)!r} "
                             "(needs x_m,y_m: world x forward, y left [m])")
    ix, iy = header.index("x_m"), header.index("y_m")
    pts = []
    for k, r in enumerate(rows[1:], start=1):
        xy = []
        for col, i in (("x_m", ix), ("y_m", iy)):
            text = r[i].strip() if i < len(r) else ""
            try:
                v = float(text)
            except ValueError:
                v = math.nan
            if not math.isfinite(v):
                raise ValueError(f"path file {name}: row {k}: {col} = {text!r} is not a finite number [m]")
            xy.append(v)
        if pts and xy == pts[-1]:
            raise ValueError(f"path file {name}: row {k}: point ({xy[0]:g}, {xy[1]:g}) repeats the previous "
                             "row's (a zero-length segment)")
        pts.append(xy)
    if len(pts) < 2:
        raise ValueError(f"path file {name}: {len(pts)} point{'s' if len(pts) != 1 else ''}; a path needs at least 2")
    return np.array(pts, float)


def pure_pursuit_steering(path: Any, lookahead: float, time: Any, speed: Any, damping: float, gauge: float,
                          max_ratio: float = DEFAULT_MAX_RATIO, fail: Any = _refuse) -> PurePursuit:
    """A checked :class:`PurePursuit` steering (``fail(key, value, why)`` raises; default ValueError).

    Parameters
    ----------
    path : str, Path or array_like
        A CSV file (:func:`read_path_csv`) or the points (n x 2, world x, y [m]).
    lookahead : goal point's distance along the path ahead of the hull's projection [m], > 0
    time, speed : the speed schedule: run times [s] (strictly increasing) and the target speed
        (mean belt speed) at each [m/s], >= 0
    damping : servo rate per side [N m s/rad], > 0
    gauge : track gauge [m], > 0
    max_ratio : largest sprocket speed ratio [-], >= 1 (1: never steer)
    """
    source = ""
    if isinstance(path, (str, Path)):
        source = str(path)
        pts = read_path_csv(path)
    else:
        pts = np.asarray(path, float)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2 or not np.all(np.isfinite(pts)):
            fail("steering.path", pts.tolist() if pts.size < 10 else f"{pts.shape} array",
                 "must be at least 2 finite points (x, y) [m]")
        if np.any(np.all(np.diff(pts, axis=0) == 0.0, axis=1)):
            fail("steering.path", "points", "has a point repeated (a zero-length segment)")
    base = speed_ratio_steering(time, speed, np.ones(len(np.atleast_1d(time))), damping, fail)
    L = float(lookahead)
    if not (math.isfinite(L) and L > 0.0):
        fail("steering.lookahead", lookahead, "must be a finite distance > 0 m")
    if not (math.isfinite(float(gauge)) and float(gauge) > 0.0):
        fail("gauge", gauge, "must be a finite distance > 0 m")
    K = float(max_ratio)
    if not (math.isfinite(K) and K >= 1.0):
        fail("steering.max_ratio", max_ratio, "must be a finite ratio >= 1 (right / left belt speed)")
    return PurePursuit("PurePursuit", tuple((float(a), float(b)) for a, b in pts), L, base.time, base.speed,
                       base.damping, float(gauge), K, source)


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
