"""The reported features of a vehicle run, from its samples (issue 17, item 5).

What docs/vehicle-run.md reports of the main job (``twt run``), computed one way for a
single run, for the convergence table (``benchmarks/convergence_table.py``) and for the
members of an ensemble (:mod:`exudyn_twt.studies.ensemble`):

- ``final_speed``: the hull's speed at the last sample (30 s for the main job) [m/s];
- ``wheel4_max_<a>_<b>s``: the largest 4th-roadwheel vertical force in the window
  [a, b) of ``window`` seconds (0-5, 5-10, ... s; the last window closed at the run's
  end) [N] (paper Fig. 17: "the largest reactions between 25-30 s, the next largest between
  15-20 s");
- ``wheel4_peak_<feature>`` and ``t_peak_<feature>``: the largest 4th-wheel force while the
  ground segment is on a course feature (:func:`feature_peaks`) [N] and when [s];
- ``wheel4_peak`` (the whole run), ``wheel4_rms_fluctuation`` (the standard deviation of
  the 4th-wheel force over the run) [N];
- ``max_pressure``: the largest ground pressure under the ground segment [Pa];
  ``max_sinkage``: the largest sinkage [m].

The 4th roadwheel is station 4 of 7 (the middle one, the same from the front and the rear).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

__all__ = ["WINDOW", "PEAK_AFTER", "window_maxima", "feature_peaks", "reported_features", "feature_unit",
           "feature_key"]

WINDOW = 5.0
"""Width of the windows of the 4th-wheel force maxima [s] (the paper's Fig. 17 reads 5 s windows)."""

PEAK_AFTER = {"last bump": 1.0}
"""Seconds after the ground segment has left a feature that still count for its peak: the
vehicle lands after the last bump (the peak of the descent comes up to 1 s later)."""

STATION = 4
"""The reported roadwheel, station 4 of 7 (the middle one)."""


def feature_key(name: str) -> str:
    """The key part of a course feature's name: ``"small bumps"`` -> ``"small_bumps"``."""
    return "_".join(str(name).split()).lower()


def window_maxima(t: np.ndarray, force: np.ndarray, width: float = WINDOW,
                  end: float | None = None) -> list[tuple[float, float, float]]:
    """The largest ``force`` in consecutive windows of ``width`` seconds from t = 0.

    Parameters
    ----------
    t : (n,) sample times [s], from 0
    force : (n,) the force [N]
    width : window width [s], > 0
    end : the run's end [s] (default: the last sample); windows [a, a + width) for
        a = 0, width, ... while a < end - 1e-9, the last one closed at ``end``

    Returns
    -------
    list of (a, b, max) [s, s, N]; max is NaN for a window without samples.
    """
    t = np.asarray(t, float)
    f = np.asarray(force, float)
    if not (math.isfinite(width) and width > 0.0):
        raise ValueError(f"window width must be > 0 s, got {width!r}")
    if t.size == 0:
        return []
    end = float(t[-1]) if end is None else float(end)
    out = []
    k = 0
    while k * width < end - 1e-9:
        a, b = k * width, min((k + 1) * width, end)
        last = b >= end - 1e-9
        sel = (t >= a - 1e-9) & ((t <= b + 1e-9) if last else (t < b - 1e-9))
        out.append((a, b, float(np.max(f[sel])) if np.any(sel) else float("nan")))
        k += 1
    return out


def feature_peaks(t: np.ndarray, hull_x: np.ndarray, force: np.ndarray, features: Sequence[Any], reach: float,
                  after: Mapping[str, float] = PEAK_AFTER) -> dict[str, tuple[float, float]]:
    """The largest ``force`` while the ground segment is on each course feature.

    The segment is "on" a feature [start, end] while the hull CoM's X (the segment's
    centre in the design frame) is within ``reach`` of it: ``hull_x + reach > start`` and
    ``hull_x - reach < end``; the window runs from the first such sample to the last one
    plus ``after[name]`` seconds.

    Parameters
    ----------
    t, hull_x, force : (n,) sample times [s], hull CoM X [m], the force [N]
    features : course features (``name``, ``start``, ``end`` [m],
        :func:`exudyn_twt.terramechanics.courses.profile4_like_features`)
    reach : half the ground segment's length plus a roadwheel radius [m]
    after : seconds added after leaving a feature, by feature name

    Returns
    -------
    dict
        name -> (peak [N], time of the peak [s]); (NaN, NaN) for a feature the run does
        not reach.
    """
    t = np.asarray(t, float)
    x = np.asarray(hull_x, float)
    f = np.asarray(force, float)
    out = {}
    for feat in features:
        on = (x + reach > feat.start) & (x - reach < feat.end)
        if not np.any(on):
            out[feat.name] = (float("nan"), float("nan"))
            continue
        sel = (t >= t[on][0]) & (t <= t[on][-1] + float(after.get(feat.name, 0.0)) + 1e-9)
        i = int(np.argmax(np.where(sel, f, -np.inf)))
        out[feat.name] = (float(f[i]), float(t[i]))
    return out


def reported_features(d: Mapping[str, np.ndarray], vehicle: Any = "m1a1", course: Any = "profile4_like", *,
                      width: float = WINDOW, end: float | None = None) -> dict[str, float]:
    """The reported features (see the module docstring) of one run.

    Parameters
    ----------
    d : the run's timeseries columns without units (:func:`exudyn_twt.runs.run.read_timeseries`
        or :meth:`exudyn_twt.runs.run.VehicleRun.samples`): ``t``, ``speed``, ``hull_x``,
        ``Fz_station4``, ``max_pressure``, ``max_sinkage``
    vehicle : the run's vehicle (name, path or :class:`~exudyn_twt.vehicles.vehicle.Vehicle`):
        its roadwheel radius and ground-segment length place the features
    course : the run's course; its features (:func:`exudyn_twt.runs.run.course_features`,
        none for a course without known features) give the per-feature peaks
    width : the windows of the maxima [s]
    end : the run's requested end [s] (default: its last sample)

    Returns
    -------
    dict
        key -> value in SI (:func:`feature_unit`); NaN for what the run does not reach.
    """
    from exudyn_twt.runs.run import course_features
    from exudyn_twt.vehicles.vehicle import load_vehicle

    veh = load_vehicle(vehicle) if isinstance(vehicle, (str, Path)) else vehicle
    t = np.asarray(d["t"], float)
    fz = np.asarray(d[f"Fz_station{STATION}"], float)
    nan = float("nan")
    out: dict[str, float] = {"final_speed": float(d["speed"][-1]) if t.size else nan}
    for a, b, m in window_maxima(t, fz, width, end):
        out[f"wheel4_max_{a:g}_{b:g}s"] = m
    c = np.array([s.wheel_centre for s in veh.stations])
    reach = 0.5 * float(np.hypot(*(c[0] - c[-1]))) + float(veh.roadwheel.radius)
    peaks = feature_peaks(t, d["hull_x"], fz, course_features(course), reach) if t.size else {}
    for name, (peak, when) in peaks.items():
        out[f"wheel4_peak_{feature_key(name)}"] = peak
        out[f"t_peak_{feature_key(name)}"] = when
    out["wheel4_peak"] = float(np.max(fz)) if t.size else nan
    out["wheel4_rms_fluctuation"] = float(np.std(fz)) if t.size else nan
    out["max_pressure"] = float(np.max(d["max_pressure"])) if t.size else nan
    out["max_sinkage"] = float(np.max(d["max_sinkage"])) if t.size else nan
    return out


def feature_unit(key: str) -> str:
    """The SI unit of a :func:`reported_features` key (``"N"``, ``"s"``, ``"m/s"``, ``"Pa"``, ``"m"``)."""
    if key == "final_speed":
        return "m/s"
    if key.startswith("t_peak_"):
        return "s"
    if key.startswith("wheel4_"):
        return "N"
    if key == "max_pressure":
        return "Pa"
    if key == "max_sinkage":
        return "m"
    raise ValueError(f"unknown feature {key!r}")
