"""twt ensemble: the spread of a run's reported features over runs perturbed at the 1e-6 level.

The main job on the Profile-4-like course is chaotic: a change of the numerics at the
level of round-off (a Newton tolerance, the time step) moves some of its reported
numbers by tens of percent (issue 17, item 5). Such a number is reported with its spread
over an ensemble: ``size`` runs that differ only by the start position of the vehicle on
the course, ``x_start + k * perturbation`` for k = 0 .. size - 1 (member 0 is the run
without a perturbation), run in parallel as a :class:`exudyn_twt.studies.study.Study`.

Why the start position: it is a physical input of the run (``twt run --x-start``) that
goes through everything (the settling, the course under the wheels, the pin positions
relative to the course), changes nothing else, and makes every member reproducible by
itself: ``twt run --x-start <the member's x_start in ensemble.csv>`` is that member. A
perturbation of the initial state would need a hook into the solver's initial
coordinates that no other command has. The offsets are deterministic (no seed): the list
is ``x_start + k * perturbation`` (rounded to 12 significant digits, so that 5e-6 is
written as 5e-06), written into ``ensemble.csv``.

Outputs in ``out`` (a folder that holds an earlier ensemble's or study's results is
refused unless ``overwrite``):

- ``ensemble.csv``: one row per member: ``member``, ``x_start`` [m], ``status``, ``error``,
  ``wall_time`` [s] and the reported features (:func:`exudyn_twt.runs.features.reported_features`,
  SI units);
- ``ensemble_summary.csv``: one row per feature: ``feature``, ``unit``, ``members`` (the
  completed members with a finite value), ``mean``, ``std`` (sample standard deviation,
  ddof = 1), ``min``, ``max``, ``range`` (max - min), ``relative_std`` (std / |mean|);
- ``ensemble.json``: the settings, the offsets, the rows and the summary;
- ``ensemble_divergence.png``: the largest difference of a member's 4th-wheel force from
  member 0's against time (log scale): when the members part;
- the study's ``study.json``, ``series.npz`` and each member's run folder ``member_<k>/``.

A feature is "converged up to chaos" (``benchmarks/convergence_table.py``) where a
change of the numerics moves it by no more than :data:`SPREAD_FACTOR` standard deviations
of the ensemble.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from exudyn_twt.support.errors import InputError, RunFailure, number_input, positive_input

__all__ = ["ensemble", "ensemble_variants", "member_offsets", "member_name", "feature_statistics",
           "within_spread", "spread_verdict", "divergence", "add_arguments", "main", "ENSEMBLE_FILES",
           "SPREAD_FACTOR", "DEFAULT_SIZE", "DEFAULT_PERTURBATION"]

DEFAULT_SIZE = 8
DEFAULT_PERTURBATION = 1e-6
"""Start-position step between two members [m]: far below any length of the model (the
course is sampled at 1 cm, a pitch is 0.19 m), far above the round-off of X ~ 100 m (1e-14 m)."""
SPREAD_FACTOR = 2.0
"""A difference is beyond the spread when it exceeds this many ensemble standard deviations."""
ENSEMBLE_FILES = ("ensemble.csv", "ensemble_summary.csv", "ensemble.json", "ensemble_divergence.png")
"""Files an ensemble writes into its results folder (besides the study's and the members')."""


# ---------------------------------------------------------------------------
# the members
# ---------------------------------------------------------------------------

def _count(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def member_name(k: int, size: int) -> str:
    """The name (and folder) of member ``k`` of ``size``: ``member_00`` .. (at least 2 digits)."""
    return f"member_{k:0{max(2, len(str(size - 1)))}d}"


def member_offsets(size: int, perturbation: float) -> np.ndarray:
    """The start-position offsets of the members [m]: k * ``perturbation`` for k = 0 .. size - 1,
    each rounded to 12 significant digits (5 x 1e-6 is 5e-06, not 4.9999999999999996e-06)."""
    size = _count("--size", size, 1)
    p = number_input("--perturbation", perturbation)
    return np.array([float(f"{k * p:.12g}") for k in range(size)])


def ensemble_variants(size: int, perturbation: float = DEFAULT_PERTURBATION, *, x_start: float = 0.0,
                      **fields: Any) -> list:
    """The members as coupled :class:`~exudyn_twt.studies.study.Variant` s: member k starts at
    ``x_start + member_offsets(size, perturbation)[k]``; ``fields`` are further Variant
    fields, the same for all (``track``, ``course``, ``segment_tolerance``, ...)."""
    from exudyn_twt.studies.study import Variant
    x0 = number_input("--x-start", x_start)
    return [Variant(member_name(k, size), x_start=x0 + dx, **fields)
            for k, dx in enumerate(member_offsets(size, perturbation))]


# ---------------------------------------------------------------------------
# statistics
# ---------------------------------------------------------------------------

def feature_statistics(rows: Sequence[Mapping[str, Any]], keys: Sequence[str]) -> list[dict]:
    """Mean, sample standard deviation (ddof = 1), min, max and range of each feature ``key``
    over the rows whose ``status`` is ``"ok"`` and whose value is finite.

    Returns
    -------
    list of dict
        ``feature``, ``unit``, ``members``, ``mean``, ``std``, ``min``, ``max``, ``range``,
        ``relative_std``; NaN where no member has a value (``std`` NaN below two).
    """
    from exudyn_twt.runs.features import feature_unit
    out = []
    for key in keys:
        vals = np.array([float(r[key]) for r in rows if r.get("status") == "ok" and r.get(key) is not None
                         and math.isfinite(float(r[key]))])
        n = int(vals.size)
        nan = float("nan")
        mean = float(np.mean(vals)) if n else nan
        std = float(np.std(vals, ddof=1)) if n >= 2 else nan
        lo, hi = (float(np.min(vals)), float(np.max(vals))) if n else (nan, nan)
        out.append({"feature": key, "unit": feature_unit(key), "members": n, "mean": mean, "std": std,
                    "min": lo, "max": hi, "range": hi - lo,
                    "relative_std": std / abs(mean) if n >= 2 and mean != 0.0 else nan})
    return out


def spread_verdict(values: Sequence[float], reference: float = 1.0, factor: float = SPREAD_FACTOR) -> dict:
    """Whether the members' ``values`` (e.g. ratios to a reference model) differ from ``reference``
    by more than their spread.

    The difference is ``mean - reference``; the spread the members' sample standard deviation
    (ddof = 1). ``verdict`` is ``"higher"`` / ``"lower"`` where ``|difference| > factor * std``,
    ``"within"`` where it is not, ``"not judged"`` with fewer than two finite values (one run
    has no spread). For values of independent members that do not differ from ``reference``
    in truth, the t statistic has n - 1 degrees of freedom and the rule errs with the
    probability P(|t| > factor sqrt(n)): 2.8 % for 4 members, 0.08 % for 8 (``factor`` 2).

    Returns
    -------
    dict
        ``members``, ``mean``, ``std``, ``min``, ``max``, ``difference``, ``verdict``.
    """
    v = np.array([float(x) for x in values if x is not None and math.isfinite(float(x))])
    n = int(v.size)
    nan = float("nan")
    mean = float(np.mean(v)) if n else nan
    std = float(np.std(v, ddof=1)) if n >= 2 else nan
    diff = mean - float(reference)
    if n < 2:
        verdict = "not judged"
    elif abs(diff) > factor * std:
        verdict = "higher" if diff > 0 else "lower"
    else:
        verdict = "within"
    return {"members": n, "mean": mean, "std": std, "min": float(np.min(v)) if n else nan,
            "max": float(np.max(v)) if n else nan, "difference": diff, "verdict": verdict}


def within_spread(value: float, mean: float, std: float, factor: float = SPREAD_FACTOR) -> bool | None:
    """True if ``value`` is within ``factor`` standard deviations of ``mean``, False if not,
    None if it cannot be judged (a NaN, or no spread: ``std`` NaN)."""
    if not all(math.isfinite(x) for x in (value, mean, std)):
        return None
    return abs(value - mean) <= factor * std


# ---------------------------------------------------------------------------
# the ensemble
# ---------------------------------------------------------------------------

def _earlier(out: Path, names: Sequence[str]) -> list[Path]:
    """An earlier ensemble's files, an earlier study's and the members' run results in ``out``."""
    from exudyn_twt.studies.study import earlier_study_results
    from exudyn_twt.support.folders import files_in
    return files_in(out, ENSEMBLE_FILES) + earlier_study_results(out, names)


def ensemble(out: str | Path = "twt-ensemble", *, size: int = DEFAULT_SIZE,
             perturbation: float = DEFAULT_PERTURBATION, x_start: float = 0.0, processes: int = 2,
             duration: float = 30.0, step: float = 2e-3, segment_tolerance: float | None = None,
             settle_time: float = 2.5, track: str = "adaptive", vehicle: str = "m1a1",
             course: str = "profile4_like", soil: str | None = None, overwrite: bool = False,
             progress: bool = True) -> dict:
    """Run an ensemble of the vehicle run and write its outputs (see the module docstring).

    Parameters
    ----------
    out : results folder
    size : members, >= 2
    perturbation : start-position step between two members [m], > 0
    x_start : member 0's start position [m] (``twt run --x-start``)
    processes : members run at a time on local cores, >= 1
    duration, step, settle_time : as ``twt run`` [s]
    segment_tolerance : the ground segment's Newton tolerance (None: its default 1e-10)
    track, vehicle, course, soil : as ``twt run``
    overwrite : replace an earlier ensemble's results in ``out``
    progress : print a line per stage and member

    Returns
    -------
    dict
        ``rows`` (one per member), ``statistics`` (one per feature, :func:`feature_statistics`),
        ``results`` (the :class:`~exudyn_twt.studies.study.StudyResults`), ``files``.

    Raises
    ------
    InputError
        A bad option (named), or ``out`` holds earlier results; nothing written.
    RunFailure
        Every member failed.
    """
    from exudyn_twt.runs.features import reported_features
    from exudyn_twt.runs.run import read_timeseries, segment_tolerance_input, time_inputs
    from exudyn_twt.studies.study import Study, run_study, write_table
    from exudyn_twt.support.folders import check_out_folder, files_in

    size = _count("--size", size, 2)
    perturbation = positive_input("--perturbation", perturbation, "m")
    x_start = number_input("--x-start", x_start)
    processes = _count("--processes", processes, 1)
    duration, step, settle_time = time_inputs(duration, step, settle_time)
    segment_tolerance = segment_tolerance_input("--segment-tolerance", segment_tolerance)
    variants = ensemble_variants(size, perturbation, x_start=x_start, track=track, vehicle=str(vehicle),
                                 course=str(course), soil=soil, segment_tolerance=segment_tolerance)
    names = [v.name for v in variants]
    try:
        study = Study(variants, duration=duration, step=step, settle_time=settle_time)
    except ValueError as exc:
        # a field every member shares (track, soil, course, vehicle): no member's name
        raise InputError(str(exc).replace(f"variant {names[0]!r}: ", "")) from None
    out = check_out_folder(out, overwrite, earlier=lambda p: _earlier(p, names),
                           what="an earlier ensemble or study")
    for p in files_in(out, ENSEMBLE_FILES) if overwrite else []:
        p.unlink()
    res = run_study(study, out, processes=processes, overwrite=overwrite, progress=progress,
                    command="ensemble")
    rows = []
    for v in variants:
        r = res[v.name]
        row: dict[str, Any] = {"member": v.name, "x_start": float(v.x_start), "status": r.status,
                               "error": r.error, "wall_time": r.wall_time}
        ts = out / v.name / "timeseries.csv"
        if ts.is_file():
            d = read_timeseries(ts)
            if d.get("t", np.zeros(0)).size:
                row.update(reported_features(d, vehicle, course, end=study.duration))
        rows.append(row)
    keys = [k for k in rows[0] if k not in ("member", "x_start", "status", "error", "wall_time")]
    for row in rows[1:]:
        keys += [k for k in row if k not in keys and k not in ("member", "x_start", "status", "error", "wall_time")]
    stats = feature_statistics(rows, keys)
    write_table(rows, out / "ensemble.csv")
    write_table(stats, out / "ensemble_summary.csv")
    settings = {"size": size, "perturbation": perturbation, "x_start": x_start, "offsets":
                [float(v.x_start) - x_start for v in variants], "processes": processes,
                "duration": study.duration, "step": study.step, "settle_time": study.settle_time,
                "segment_tolerance": segment_tolerance, "track": track, "vehicle": str(vehicle),
                "course": str(course), "soil": soil, "spread_factor": SPREAD_FACTOR}
    (out / "ensemble.json").write_text(json.dumps({"settings": settings, "members": rows, "summary": stats},
                                                  indent=2, default=float))
    files = [out / "ensemble.csv", out / "ensemble_summary.csv", out / "ensemble.json"]
    fig = divergence_figure(res, names, out / "ensemble_divergence.png")
    if fig is not None:
        files.append(fig)
    if not any(r["status"] == "ok" for r in rows):
        raise RunFailure(f"every member of the ensemble failed, e.g. {rows[0]['member']}: {rows[0]['error']} "
                         f"(results so far in {out})")
    return {"rows": rows, "statistics": stats, "results": res, "files": files}


def divergence(res, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """(t [s], the largest |F_k(t) - F_0(t)| over the completed members k > 0 [N]) of the
    4th-wheel force, on member 0's samples up to the shortest completed member."""
    first = res[names[0]]
    others = [res[n] for n in names[1:] if res[n].ok and res[n].t.size]
    if not first.ok or not others:
        return np.zeros(0), np.zeros(0)
    n = min([first.t.size] + [r.t.size for r in others])
    diff = np.max(np.abs(np.stack([r.force[:n] for r in others]) - first.force[:n]), axis=0)
    return first.t[:n], diff


def divergence_figure(res, names: Sequence[str], path: Path) -> Path | None:
    """``ensemble_divergence.png`` (see :func:`divergence`); None if there is nothing to draw."""
    t, diff = divergence(res, names)
    if t.size < 2:
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 4.0), layout="constrained")
    ax.semilogy(t, np.maximum(diff, 1e-6), lw=0.7, color="k")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("max_k |F_k - F_0| [N]")
    ax.set_title(f"4th-roadwheel force: the largest difference of {len(names) - 1} perturbed members from "
                 "member 0\n(floored at 1e-6 N for the log scale)", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------

def format_statistics(stats: Sequence[Mapping[str, Any]]) -> str:
    """The summary as aligned text (forces in kN, pressure in kPa, sinkage in mm)."""
    scale = {"N": (1e3, "kN"), "Pa": (1e3, "kPa"), "m": (1e-3, "mm"), "m/s": (1.0, "m/s"), "s": (1.0, "s")}
    lines = [f"{'feature':28} {'unit':>4} {'n':>2} {'mean':>9} {'std':>8} {'min':>9} {'max':>9} {'std/mean':>8}"]
    for s in stats:
        k, u = scale[s["unit"]]

        def f(x, w=9):
            return format(x / k, f"{w}.3f") if math.isfinite(x) else format("-", f">{w}s")
        rel = s["relative_std"]
        lines.append(f"{s['feature']:28} {u:>4} {s['members']:2d} {f(s['mean'])} {f(s['std'], 8)} {f(s['min'])} "
                     f"{f(s['max'])} {(format(rel, '8.2%') if math.isfinite(rel) else format('-', '>8s'))}")
    return "\n".join(lines)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``twt ensemble`` to ``parser``."""
    from exudyn_twt.vehicles.vehicle_model import TRACK_VARIANTS
    parser.epilog = ("Exit status: 0 done (every member completed), 1 a member failed (the table names it), "
                     "2 bad input (nothing written), 130 interrupted.")
    parser.add_argument("--size", type=int, default=DEFAULT_SIZE,
                        help=f"members, >= 2 (default: {DEFAULT_SIZE})")
    parser.add_argument("--perturbation", type=float, default=DEFAULT_PERTURBATION, metavar="DX",
                        help="start-position step between two members [m], > 0: member k starts at "
                             f"--x-start + k DX (default: {DEFAULT_PERTURBATION:g})")
    parser.add_argument("--x-start", type=float, default=0.0,
                        help="member 0's hull CoM X on the course at t = 0 [m] (default: 0)")
    parser.add_argument("--processes", type=int, default=min(2, os.cpu_count() or 1),
                        help="members run at a time on local cores (default: min(2, cores))")
    parser.add_argument("--duration", type=float, default=30.0,
                        help="simulated time after the settling phase [s], > 0 (default: 30)")
    parser.add_argument("--step", type=float, default=2e-3, help="time step [s], > 0 (default: 0.002)")
    parser.add_argument("--segment-tolerance", type=float, default=None, metavar="TOL",
                        help="the ground segment's Newton tolerance on the relative residual, 0 < TOL < 1 "
                             "(default: 1e-10)")
    parser.add_argument("--settle-time", type=float, default=2.5,
                        help="damped settling phase before t = 0 [s], >= 0 (default: 2.5)")
    parser.add_argument("--track", choices=TRACK_VARIANTS, default="adaptive",
                        help="track model (default: adaptive)")
    parser.add_argument("--vehicle", default="m1a1", help="vehicle name or TOML file (default: m1a1)")
    parser.add_argument("--course", default="profile4_like", help="course name or CSV (default: profile4_like)")
    parser.add_argument("--soil", default=None, help="soil name (default: the vehicle file's)")
    parser.add_argument("--out", default="twt-ensemble",
                        help="results folder; one with an earlier ensemble's or study's results is refused unless "
                             "--overwrite (default: twt-ensemble)")
    parser.add_argument("--overwrite", action="store_true", help="replace the earlier results in --out")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")


def main(args: argparse.Namespace) -> int:
    """``twt ensemble``: run, print the summary; 0 if every member completed, else 1."""
    res = ensemble(args.out, size=args.size, perturbation=args.perturbation, x_start=args.x_start,
                   processes=args.processes, duration=args.duration, step=args.step,
                   segment_tolerance=args.segment_tolerance, settle_time=args.settle_time, track=args.track,
                   vehicle=args.vehicle, course=args.course, soil=args.soil, overwrite=args.overwrite,
                   progress=not args.quiet)
    print(format_statistics(res["statistics"]))
    study = res["results"]
    print(f"ensemble of {len(res['rows'])} members, wall time {study.wall_time:.1f} s on {args.processes} "
          f"process(es); results in {args.out}/")
    failed = [r for r in res["rows"] if r["status"] != "ok"]
    for r in failed:
        print(f"twt: error: ensemble: {r['member']} failed: {r['error']}", flush=True)
    return 1 if failed else 0
