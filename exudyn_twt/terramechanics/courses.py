"""Test courses: terrain profiles for the vehicle runs.

Every generator returns a :class:`~exudyn_twt.terramechanics.terrain.Terrain` (piecewise linear,
heights in m, X forward). Courses::

    from exudyn_twt.terramechanics import courses
    t = courses.get_course("profile4_like")          # the synthetic "Profile 4"
    t = courses.get_course("half_round", heights=[0.254], positions=[20.0])
    t = courses.get_course("random", rms=0.0254, seed=3)
    t = courses.get_course("models/courses/profile4_like.csv")   # any x,z CSV

Registry names: ``"profile4_like"``, ``"flat"``, ``"trapezoid"``, ``"half_round"``,
``"random"`` (defaults in :data:`COURSE_DEFAULTS`); anything that looks like a path
(ends in ``.csv`` or is an existing file) is read with :func:`from_csv`.

The "Profile 4"-like course
---------------------------
The paper's Profile 4 is not public; :func:`profile4_like` builds a documented
stand-in with the features the paper describes, in the order the vehicle meets them.
Features are placed with the speed history expected from the default drive torque of
``models/vehicles/m1a1.toml``: about uniform acceleration from rest to 11 m/s
(~25 mph) in 30 s, ``a = 11/30 = 0.367 m/s^2``, so the hull centre of mass is at
``x(t) = x_start + a t^2 / 2`` and has speed ``v = a t``. A feature "met at time t" has
its centre under the hull CoM at t (the track segment, 4.56 m long, is then centred on
it). The real speed of a simulation differs (soil, bumps, slip): this is a planning
rule, not a prediction. See ``models/courses/README.md`` for the feature table.

All bad inputs raise :class:`ValueError` naming the parameter and the value.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from exudyn_twt.support._paths import models_dir
from exudyn_twt.terramechanics.terrain import Terrain

__all__ = [
    "MPH",
    "INCH",
    "AVERAGE_ACCELERATION",
    "COURSE_DEFAULTS",
    "Feature",
    "expected_position",
    "profile4_like_features",
    "profile4_like",
    "flat",
    "half_round_bumps",
    "trapezoid_bump",
    "random_profile",
    "from_csv",
    "get_course",
    "course_names",
]

MPH = 0.44704
"""One mile per hour in m/s."""

INCH = 0.0254
"""One inch in m (the shock-test half-rounds are 2 to 30 in high)."""

AVERAGE_ACCELERATION = 11.0 / 30.0
"""Planning acceleration [m/s^2] of the default drive: 0 -> 11 m/s in 30 s."""


# ---------------------------------------------------------------------------
# Argument checks
# ---------------------------------------------------------------------------


def _real(name: str, value: Any, cond: str = "any") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if cond == "positive" and not v > 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    if cond == "nonnegative" and not v >= 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    if cond == "nonzero" and v == 0.0:
        raise ValueError(f"{name} must be nonzero, got {value!r}")
    return v


def _reals(name: str, values: Any, cond: str = "any") -> np.ndarray:
    if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
        values = [values]
    seq = list(values)
    if not seq:
        raise ValueError(f"{name} must not be empty, got {values!r}")
    return np.array([_real(f"{name}[{i}]", v, cond) for i, v in enumerate(seq)])


# ---------------------------------------------------------------------------
# Shapes
# ---------------------------------------------------------------------------


def _cosine_bump(start: float, end: float, height: float, dx: float,
                 min_segments: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """Raised-cosine bump ``h (1 - cos(2 pi s / B)) / 2`` on [start, end], B = end - start."""
    base_length = end - start
    n = max(int(math.ceil(base_length / dx)), min_segments)
    n += n % 2  # even: the crest is a sample
    s = np.arange(n + 1) * (base_length / n)
    z = 0.5 * height * (1.0 - np.cos(2.0 * math.pi * s / base_length))
    z[0] = z[-1] = 0.0
    z[n // 2] = height
    x = start + s
    x[-1] = end
    return x, z


@dataclass(frozen=True)
class Feature:
    """One feature of a generated course.

    Attributes
    ----------
    name : str
        Label, e.g. ``"broad bump"``.
    shape : str
        ``"cosine"`` (raised cosine), ``"cosine train"`` or ``"trapezoid"``.
    time : float
        Planning time [s] at which the hull CoM is over the feature's centre (for a
        train: over its first and last bump, see ``time_end``).
    time_end : float
        End of the feature's time window [s] (= ``time`` for a single bump).
    speed : float
        Planned speed [m/s] at ``time``.
    start, end : float
        X range of the feature [m].
    centre : float
        X of the crest (single bump) or of the middle of the train [m].
    height : float
        Crest height above the flat ground [m].
    count : int
        Number of bumps (1 for a single bump).
    spacing : float
        Centre-to-centre spacing of a train [m] (0 for a single bump).
    ramp : float
        Horizontal ramp length of a trapezoid [m] (0 otherwise).
    """

    name: str
    shape: str
    time: float
    time_end: float
    speed: float
    start: float
    end: float
    centre: float
    height: float
    count: int = 1
    spacing: float = 0.0
    ramp: float = 0.0


def expected_position(t: float | np.ndarray, accel: float = AVERAGE_ACCELERATION,
                      x_start: float = 0.0) -> float | np.ndarray:
    """Planned hull-CoM position [m] at time t [s]: ``x_start + accel t^2 / 2``."""
    out = x_start + 0.5 * accel * np.asarray(t, dtype=float) ** 2
    return float(out) if np.ndim(out) == 0 else out


def profile4_like_features(
    accel: float = AVERAGE_ACCELERATION,
    x_start: float = 0.0,
    *,
    first_bump_time: float = 7.0,
    first_bump_height: float = 0.18,
    first_bump_base: float = 1.6,
    broad_bump_speed: float = 10.0 * MPH,
    broad_bump_height: float = 0.15,
    broad_bump_base: float = 4.5,
    small_bumps_window: tuple[float, float] = (15.0, 20.0),
    small_bump_height: float = 0.125,
    small_bump_base: float = 0.30,
    small_bump_spacing: float = 0.60,
    last_bump_speed: float = 20.0 * MPH,
    last_bump_height: float = 0.24,
    last_bump_ramp: float = 0.6,
    last_bump_top: float = 1.0,
) -> list[Feature]:
    """The features of the "Profile 4"-like course, in the order they are met.

    Parameters
    ----------
    accel : float
        Planning acceleration [m/s^2], > 0 (default 11/30: 0 -> 11 m/s in 30 s).
    x_start : float
        Hull-CoM position at t = 0 [m].
    first_bump_time, first_bump_height, first_bump_base : float
        1. First bump (raised cosine) met at this time [s] at low speed; height [m],
        base length [m].
    broad_bump_speed, broad_bump_height, broad_bump_base : float
        2. Broad raised-cosine bump met at this speed [m/s] (10 mph); base comparable
        to the 4.56 m ground segment.
    small_bumps_window : (float, float)
        3. Time window [s] of the train of small bumps (the track bridges them).
    small_bump_height, small_bump_base, small_bump_spacing : float
        Height [m], base [m] and centre spacing [m] of the small raised-cosine bumps;
        the spacing must exceed the base (flat gaps between them).
    last_bump_speed, last_bump_height, last_bump_ramp, last_bump_top : float
        4. Last broad, steep trapezoid met at this speed [m/s] (20 mph): height [m],
        horizontal length of each ramp [m], flat top [m].

    Returns
    -------
    list of Feature
    """
    a = _real("accel", accel, "positive")
    x0 = _real("x_start", x_start)
    t1 = _real("first_bump_time", first_bump_time, "positive")
    h1 = _real("first_bump_height", first_bump_height, "positive")
    b1 = _real("first_bump_base", first_bump_base, "positive")
    v2 = _real("broad_bump_speed", broad_bump_speed, "positive")
    h2 = _real("broad_bump_height", broad_bump_height, "positive")
    b2 = _real("broad_bump_base", broad_bump_base, "positive")
    if (isinstance(small_bumps_window, (str, bytes)) or not hasattr(small_bumps_window, "__len__")
            or len(small_bumps_window) != 2):
        raise ValueError(f"small_bumps_window must be a pair (t_begin, t_end) in s, got {small_bumps_window!r}")
    ta = _real("small_bumps_window[0]", small_bumps_window[0], "positive")
    tb = _real("small_bumps_window[1]", small_bumps_window[1], "positive")
    if not tb > ta:
        raise ValueError(f"small_bumps_window must have t_end > t_begin, got {small_bumps_window!r}")
    h3 = _real("small_bump_height", small_bump_height, "positive")
    b3 = _real("small_bump_base", small_bump_base, "positive")
    s3 = _real("small_bump_spacing", small_bump_spacing, "positive")
    if not s3 > b3:
        raise ValueError(
            f"small_bump_spacing must exceed small_bump_base = {small_bump_base!r} "
            f"(flat gaps between the bumps), got {small_bump_spacing!r}")
    v4 = _real("last_bump_speed", last_bump_speed, "positive")
    h4 = _real("last_bump_height", last_bump_height, "positive")
    r4 = _real("last_bump_ramp", last_bump_ramp, "positive")
    w4 = _real("last_bump_top", last_bump_top, "nonnegative")

    def x(t: float) -> float:
        return x0 + 0.5 * a * t * t

    feats = []
    c1 = x(t1)
    feats.append(Feature("first bump", "cosine", t1, t1, a * t1, c1 - b1 / 2, c1 + b1 / 2, c1, h1))
    t2 = v2 / a
    c2 = x(t2)
    feats.append(Feature("broad bump", "cosine", t2, t2, v2, c2 - b2 / 2, c2 + b2 / 2, c2, h2))
    first, last = x(ta), x(tb)
    count = int(math.floor((last - first) / s3 + 1e-9)) + 1
    span = (count - 1) * s3
    t_last = math.sqrt(2.0 * (first + span - x0) / a)  # CoM over the last small bump
    feats.append(Feature("small bumps", "cosine train", ta, t_last, a * 0.5 * (ta + t_last),
                         first - b3 / 2, first + span + b3 / 2, first + span / 2, h3,
                         count, s3))
    t4 = v4 / a
    c4 = x(t4)
    half = r4 + w4 / 2
    feats.append(Feature("last bump", "trapezoid", t4, t4, v4, c4 - half, c4 + half, c4, h4,
                         ramp=r4))
    names = [f.name for f in feats]
    for i in range(1, len(feats)):
        if not feats[i].start > feats[i - 1].end:
            raise ValueError(
                f"course features overlap: {names[i]} starts at x = {feats[i].start:.3f} m before "
                f"{names[i - 1]} ends at x = {feats[i - 1].end:.3f} m; change the times/speeds")
    if not feats[0].start > x0 + 4.0:
        raise ValueError(
            f"first_bump_time = {first_bump_time!r} s puts the first bump at x = {feats[0].start:.3f} m, "
            f"less than 4 m ahead of the start (x_start = {x0!r} m): the vehicle needs a flat run-in")
    return feats


def profile4_like(
    accel: float = AVERAGE_ACCELERATION,
    x_start: float = 0.0,
    *,
    dx: float = 0.05,
    run_in: float = 20.0,
    run_out: float = 60.0,
    **feature_options: Any,
) -> Terrain:
    """The synthetic "Profile 4"-like course as a :class:`Terrain`.

    Parameters
    ----------
    accel, x_start : float
        Planning acceleration [m/s^2] and hull-CoM start position [m], see
        :func:`profile4_like_features`.
    dx : float
        Largest sample spacing of the curved bumps [m], > 0 (small bumps get at least
        12 segments).
    run_in : float
        Flat ground behind the start [m] (the course begins at ``x_start - run_in``).
    run_out : float
        Flat ground after the last bump [m].
    **feature_options
        Passed to :func:`profile4_like_features`.

    Returns
    -------
    Terrain
        Flat at height 0 except for the features.
    """
    step = _real("dx", dx, "positive")
    r_in = _real("run_in", run_in, "nonnegative")
    r_out = _real("run_out", run_out, "nonnegative")
    feats = profile4_like_features(accel, x_start, **feature_options)
    x0 = float(x_start)
    xs: list[np.ndarray] = [np.array([x0 - r_in])]
    zs: list[np.ndarray] = [np.array([0.0])]
    for f in feats:
        if f.shape == "cosine":
            x, z = _cosine_bump(f.start, f.end, f.height, step)
        elif f.shape == "cosine train":
            base = (f.end - f.start) - (f.count - 1) * f.spacing
            starts = f.start + f.spacing * np.arange(f.count)
            ends = starts + base
            ends[-1] = f.end
            parts = [_cosine_bump(a, b, f.height, step) for a, b in zip(starts, ends)]
            x = np.concatenate([p[0] for p in parts])
            z = np.concatenate([p[1] for p in parts])
        else:  # trapezoid
            top = (f.end - f.start) - 2.0 * f.ramp
            x = np.array([f.start, f.start + f.ramp, f.end - f.ramp, f.end])
            z = np.array([0.0, f.height, f.height, 0.0])
            if not top > 1e-12:
                x, z = x[[0, 1, 3]], z[[0, 1, 3]]
        xs.append(x)
        zs.append(z)
    if r_out > 0.0:
        xs.append(np.array([feats[-1].end + r_out]))
        zs.append(np.array([0.0]))
    return Terrain.from_points(np.concatenate(xs), np.concatenate(zs))


def flat(height: float = 0.0) -> Terrain:
    """Flat ground at ``height`` [m]."""
    return Terrain.flat(_real("height", height))


def half_round_bumps(
    heights: Sequence[float] | float,
    positions: Sequence[float] | float,
    *,
    base: float = 0.0,
    segments: int = 64,
) -> Terrain:
    """Half-round obstacles (the 2-30 in shock-test bumps).

    A half-round of height h is the upper half of a circle of radius h standing on the
    ground: width 2h, vertical flanks, crest h above ``base``.

    Parameters
    ----------
    heights : sequence of float
        Heights h = radii [m], > 0 (2 in = 0.0508 m ... 30 in = 0.762 m; see
        :data:`INCH`).
    positions : sequence of float
        X of the bump centres [m], strictly increasing; neighbours must not touch
        (``positions[i+1] - heights[i+1] > positions[i] + heights[i]``).
    base : float
        Height of the flat ground [m].
    segments : int
        Chords per half-round, even, >= 4 (uniform in angle, so the sampling is finest
        on the steep flanks).

    Returns
    -------
    Terrain
    """
    h = _reals("heights", heights, "positive")
    c = _reals("positions", positions)
    b = _real("base", base)
    if isinstance(segments, bool) or not isinstance(segments, (int, np.integer)) \
            or segments < 4 or segments % 2:
        raise ValueError(f"segments must be an even integer >= 4, got {segments!r}")
    if h.size != c.size:
        raise ValueError(
            f"heights and positions must have the same length, got {h.size} heights "
            f"({heights!r}) and {c.size} positions ({positions!r})")
    for i in range(1, c.size):
        if not c[i] - h[i] > c[i - 1] + h[i - 1]:
            raise ValueError(
                f"positions[{i}] = {float(c[i])!r}: half-round of height {float(h[i])!r} m overlaps "
                f"or touches the previous one (centre {float(c[i - 1])!r} m, height "
                f"{float(h[i - 1])!r} m); positions "
                f"must increase by more than the sum of the two heights")
    theta = math.pi - np.arange(segments + 1) * (math.pi / segments)
    xs, zs = [], []
    for hi, ci in zip(h, c):
        x = ci + hi * np.cos(theta)
        z = b + hi * np.sin(theta)
        x[0], x[-1] = ci - hi, ci + hi
        z[0] = z[-1] = b
        x[segments // 2], z[segments // 2] = ci, b + hi
        xs.append(x)
        zs.append(z)
    return Terrain.from_points(np.concatenate(xs), np.concatenate(zs))


def trapezoid_bump(start: float, height: float, ramp_length: float, top_length: float,
                   base: float = 0.0) -> Terrain:
    """Trapezoidal bump (ditch for ``height < 0``), the paper's two-wheel case; see
    :meth:`Terrain.trapezoid` (ramp_length > 0, top_length >= 0, height != 0)."""
    _real("height", height, "nonzero")
    return Terrain.trapezoid(start, height, ramp_length, top_length, base)


def _detrend(x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Remove the least-squares line a + b x."""
    xm = x - x.mean()
    slope = float(xm @ (z - z.mean())) / float(xm @ xm)
    return z - z.mean() - slope * xm


def random_profile(
    rms: float,
    length: float,
    seed: int,
    correlation_length: float = 1.0,
    *,
    psd: str = "exponential",
    waviness: float = 2.0,
    dx: float = 0.05,
    x_start: float = 0.0,
    taper: float = 2.0,
) -> Terrain:
    """Random rough profile with an exact RMS height.

    Gaussian white noise (``numpy.random.default_rng(seed)``) is shaped in the
    wavenumber domain by the square root of the PSD, tapered to zero over ``taper``
    metres at both ends (cosine ramps), detrended (least-squares line removed) and
    scaled so that the RMS of the samples is exactly ``rms``.

    Parameters
    ----------
    rms : float
        RMS height of the detrended samples [m], > 0.
    length : float
        Course length [m], > 20 dx.
    seed : int
        Seed, integer >= 0; the same seed gives the same profile.
    correlation_length : float
        Correlation length L_c [m], > 0, for the ``"exponential"`` (autocorrelation
        exp(-|tau|/L_c), PSD ~ 1/(1 + (2 pi f L_c)^2)) and ``"gaussian"``
        (exp(-tau^2/L_c^2), PSD ~ exp(-(pi f L_c)^2)) shapes.
    psd : str
        ``"exponential"``, ``"gaussian"`` or ``"power"`` (ISO 8608-like
        PSD ~ f^-waviness for f >= 1/length).
    waviness : float
        Exponent w of the ``"power"`` shape, > 0 (ISO 8608: 2).
    dx : float
        Sample spacing [m], > 0.
    x_start : float
        X of the first sample [m].
    taper : float
        Length of the end ramps [m], >= 0, < length / 2.

    Returns
    -------
    Terrain
        Samples ``x_start + i dx``, i = 0..round(length/dx).
    """
    r = _real("rms", rms, "positive")
    step = _real("dx", dx, "positive")
    L = _real("length", length, "positive")
    if not L > 20.0 * step:
        raise ValueError(f"length must exceed 20 dx = {20.0 * step!r} m, got {length!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    lc = _real("correlation_length", correlation_length, "positive")
    w = _real("waviness", waviness, "positive")
    tp = _real("taper", taper, "nonnegative")
    if not tp < L / 2.0:
        raise ValueError(f"taper must be < length / 2 = {L / 2.0!r} m, got {taper!r}")
    x0 = _real("x_start", x_start)
    shapes = ("exponential", "gaussian", "power")
    if psd not in shapes:
        raise ValueError(f"psd must be one of {', '.join(shapes)}, got {psd!r}")

    n = int(round(L / step)) + 1
    x = x0 + step * np.arange(n)
    rng = np.random.default_rng(int(seed))
    spectrum = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, step)
    if psd == "exponential":
        shape = 1.0 / (1.0 + (2.0 * math.pi * f * lc) ** 2)
    elif psd == "gaussian":
        shape = np.exp(-((math.pi * f * lc) ** 2))
    else:
        shape = np.zeros_like(f)
        keep = f >= 1.0 / L
        shape[keep] = f[keep] ** (-w)
    z = np.fft.irfft(spectrum * np.sqrt(shape), n)
    if tp > 0.0:
        s = x - x0
        ramp = np.ones(n)
        up = s < tp
        down = s > L - tp
        ramp[up] = 0.5 * (1.0 - np.cos(math.pi * s[up] / tp))
        ramp[down] = 0.5 * (1.0 - np.cos(math.pi * (L - s[down]) / tp))
        z = z * ramp
    z = _detrend(x, z)
    z = z * (r / math.sqrt(float(np.mean(z * z))))
    return Terrain.from_points(x, z)


def from_csv(path: str | Path) -> Terrain:
    """Read a course from a CSV file with columns ``x``, ``z`` [m] (see
    :meth:`Terrain.from_csv`). A bare file name that does not exist is also looked up
    in ``models/courses``."""
    if not isinstance(path, (str, Path)):
        raise ValueError(f"path must be a file path, got {path!r}")
    p = Path(path)
    if not p.exists() and not p.is_absolute():
        alt = models_dir() / "courses" / p
        if alt.exists():
            p = alt
    return Terrain.from_csv(p)


# ---------------------------------------------------------------------------
# Registry
# ---------------------------------------------------------------------------

COURSE_DEFAULTS: dict[str, dict[str, Any]] = {
    "profile4_like": {},
    "flat": {"height": 0.0},
    # the paper's two-wheel case (its geometry is not given; these are estimates)
    "trapezoid": {"start": 10.0, "height": 0.3, "ramp_length": 1.0, "top_length": 2.0},
    # one 8 in (0.2032 m) half-round 20 m ahead of the start
    "half_round": {"heights": [8 * INCH], "positions": [20.0]},
    # 1 in RMS, 200 m, exponential correlation 1 m
    "random": {"rms": 1.0 * INCH, "length": 200.0, "seed": 0, "correlation_length": 1.0},
}
"""Default arguments of the registry courses (keyword arguments of get_course override)."""

_GENERATORS: dict[str, Callable[..., Terrain]] = {
    "profile4_like": profile4_like,
    "flat": flat,
    "trapezoid": trapezoid_bump,
    "half_round": half_round_bumps,
    "random": random_profile,
}


def course_names() -> list[str]:
    """Names known to :func:`get_course`."""
    return list(_GENERATORS)


def get_course(name_or_path: str | Path, **options: Any) -> Terrain:
    """A course by registry name (with defaults, overridden by ``options``) or a CSV path.

    Names are case-insensitive; ``-`` and spaces count as ``_``
    (``"Profile4-like"``, ``"half round"``). A :class:`pathlib.Path`, a string ending
    in ``.csv`` or the name of an existing file is read with :func:`from_csv`.
    """
    if isinstance(name_or_path, Path):
        if options:
            raise ValueError(f"options {sorted(options)} are not used for a CSV course {name_or_path}")
        return from_csv(name_or_path)
    if not isinstance(name_or_path, str) or not name_or_path.strip():
        raise ValueError(f"course must be a name ({', '.join(_GENERATORS)}) or a CSV path, got {name_or_path!r}")
    key = name_or_path.strip().lower().replace("-", "_").replace(" ", "_")
    if key in _GENERATORS:
        kwargs = dict(COURSE_DEFAULTS[key])
        kwargs.update(options)
        try:
            return _GENERATORS[key](**kwargs)
        except TypeError as exc:
            raise ValueError(f"course {name_or_path!r}: bad options {sorted(options)}: {exc}") from None
    if name_or_path.lower().endswith(".csv") or Path(name_or_path).is_file():
        if options:
            raise ValueError(f"options {sorted(options)} are not used for a CSV course {name_or_path!r}")
        return from_csv(name_or_path)
    raise ValueError(
        f"unknown course {name_or_path!r}: expected one of {', '.join(_GENERATORS)} or a CSV file path")
