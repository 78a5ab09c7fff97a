"""``twt dbp``: drawbar pull vs slip of the ground segment on flat soil, with Wong's closed form.

For each soil (``--soil``, repeatable) the rig of :mod:`exudyn_twt.studies.drawbar` holds the
vehicle's ground segment (default: the M1A1's 7 roadwheels on its 24-pitch track) under the
vehicle's weight at each slip i = 1 - v / (omega r) of the sweep (default 0 to 0.6) until
steady state, and reports thrust, motion resistance, drawbar pull and sinkage. Writes into
the output folder (``--out``; one holding earlier results is refused unless
``--overwrite``):

- ``dbp.csv``: one row per (soil, slip), the rig's results and Wong's closed form for a
  uniform-pressure track of the same contact length and load (:data:`CSV_COLUMNS`);
- ``dbp.png``: the curves of each soil with the closed form alongside.

See docs/dbp.md.
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from pathlib import Path
from typing import Any, Sequence

from exudyn_twt.terramechanics import soils as _soils

__all__ = ["DEFAULT_SLIPS", "CSV_COLUMNS", "RESULT_FILES", "sweep", "write_csv", "plot", "add_arguments", "main"]

DEFAULT_SLIPS = (0.0, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6)
"""Slips of the default sweep [-]."""
RESULT_FILES = ("dbp.csv", "dbp.png")
"""The files ``twt dbp`` writes (an output folder holding any of them is refused without --overwrite)."""

# column -> (DrawbarPoint field or closed-form key, description)
CSV_COLUMNS = {
    "slip": ("slip", "slip i = 1 - v / (omega r) [-]"),
    "soil": ("soil", "soil name"),
    "load_N": ("load", "prescribed vertical load on the wheels [N]"),
    "vertical_force_N": ("vertical_force", "track's vertical force on the wheels, window mean [N]"),
    "thrust_N": ("thrust", "integral of the shear stress b sum(tau W) [N]"),
    "resistance_N": ("resistance", "compaction resistance: horizontal pressure component on the loading faces, "
                                   "plus the entry ahead of B [N]"),
    "drawbar_pull_N": ("drawbar_pull", "thrust - resistance [N]"),
    "sinkage_max_m": ("sinkage_max", "largest sinkage of the track [m]"),
    "sinkage_mean_m": ("sinkage_mean", "length-weighted mean sinkage in contact [m]"),
    "resistance_first_loading_N": ("resistance_first_loading", "resistance counted on first loading only [N]"),
    "thrust_wong_produced_N": ("thrust_wong", "Wong's integral for the produced pressure, j = i x [N]"),
    "thrust_limit_N": ("thrust_limit", "A c + W tan(phi) of the produced pressure [N]"),
    "contact_length_m": ("contact_length", "front to rear edge of the contact [m]"),
    "contact_fraction": ("contact_fraction", "track length in contact / contact length [-]"),
    "load_error": ("load_error", "largest |vertical force - load| / load in the window [-]"),
    "window_spread": ("window_spread", "(max - min) / mean of the thrust over the window [-]"),
    "travel_m": ("travel", "track travel of the run [m]"),
    "steps": ("steps", "time steps"),
    "solves": ("solves", "segment solves"),
    "wong_thrust_N": ("wong:thrust", "Wong, uniform pressure: (A c + W tan phi)(1 - (1 - e^-a)/a), a = i l / K [N]"),
    "wong_resistance_N": ("wong:resistance", "Bekker's compaction resistance at the plate sinkage [N]"),
    "wong_drawbar_pull_N": ("wong:drawbar_pull", "wong_thrust - wong_resistance [N]"),
    "wong_sinkage_m": ("wong:sinkage", "Bekker plate sinkage of the uniform-pressure track [m]"),
}


def _parse_slips(text: str) -> list[float]:
    """Comma-separated slips, each 0 <= i < 1, strictly increasing."""
    from exudyn_twt.support.errors import InputError

    values = []
    for item in str(text).split(","):
        item = item.strip()
        try:
            v = float(item)
        except ValueError:
            raise InputError(f"--slips: {item!r} is not a number (give e.g. --slips 0,0.1,0.3)") from None
        if not (math.isfinite(v) and 0.0 <= v < 1.0):
            raise InputError(f"--slips: {item} is outside 0 <= slip < 1 (slip i = 1 - v / (omega r))")
        values.append(v)
    if any(b <= a for a, b in zip(values, values[1:])):
        raise InputError(f"--slips must be strictly increasing, got {text}")
    return values


def earlier_results(out: Path) -> list[Path]:
    """Files of an earlier ``twt dbp`` in ``out`` (:data:`RESULT_FILES`)."""
    from exudyn_twt.support.folders import files_in
    return files_in(out, RESULT_FILES)


def check_out_folder(out: Any, overwrite: bool = False) -> Path:
    """The output folder, refused (`InputError`) if it is a file, not writable, or holds
    an earlier ``twt dbp``'s results (:func:`earlier_results`) and ``overwrite`` is False.
    Nothing is created."""
    from exudyn_twt.support.folders import check_out_folder as _check

    return _check(out, overwrite, earlier=lambda p: earlier_results(Path(p)), what="an earlier 'twt dbp'")


def sweep(rigs: Sequence[Any], slips: Sequence[float], *, log=print, rows: list | None = None) -> list[dict]:
    """Run every rig at every slip; rows of :data:`CSV_COLUMNS` (closed form included).

    ``rows``: a list the rows are appended to as each point is done (so a caller keeps
    the points computed before an interruption or a failure); default a new list.
    """
    rows = [] if rows is None else rows
    for rig in rigs:
        wong = rig.wong(list(slips))
        for k, slip in enumerate(slips):
            t0 = time.process_time()
            point = rig.run(slip)
            values = point.as_dict()
            row = {}
            for col, (key, _) in CSV_COLUMNS.items():
                if key.startswith("wong:"):
                    v = wong[key[5:]]
                    row[col] = float(v[k]) if hasattr(v, "__len__") else float(v)
                else:
                    row[col] = values[key]
            rows.append(row)
            if log:
                log(f"{rig.soil.name:>12}  i = {slip:4.2f}  thrust {point.thrust / 1e3:7.1f} kN  resistance "
                    f"{point.resistance / 1e3:5.1f} kN  DBP {point.drawbar_pull / 1e3:7.1f} kN  (Wong "
                    f"{row['wong_drawbar_pull_N'] / 1e3:7.1f} kN)  sinkage {point.sinkage_max * 1e3:5.1f} mm  "
                    f"[{point.steps} steps, {time.process_time() - t0:.2f} s CPU]")
    return rows


def write_csv(path: Path, rows: Sequence[dict]) -> None:
    """Write the rows with the header of :data:`CSV_COLUMNS`."""
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(CSV_COLUMNS))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in row.items()})


def plot(path: Path, rows: Sequence[dict], title: str, closed_form: dict | None = None) -> None:
    """Drawbar pull (left) and thrust and resistance (right) vs slip, each soil with Wong's closed form.

    ``closed_form``: soil name -> (slips, thrust [N], drawbar pull [N]) of Wong's closed form on
    a fine slip grid; default: the closed form at the rows' slips.
    """
    import numpy as np
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
    soils_in = list(dict.fromkeys(r["soil"] for r in rows))
    for n, soil in enumerate(soils_in):
        rs = [r for r in rows if r["soil"] == soil]
        i = [r["slip"] for r in rs]
        c = f"C{n}"
        if closed_form and soil in closed_form:
            iw, tw, dw = closed_form[soil]
        else:
            iw, tw, dw = i, [r["wong_thrust_N"] for r in rs], [r["wong_drawbar_pull_N"] for r in rs]
        ax1.plot(i, [r["drawbar_pull_N"] / 1e3 for r in rs], "o-", color=c, label=f"{soil}: rig")
        ax1.plot(iw, np.asarray(dw) / 1e3, "--", color=c, label=f"{soil}: Wong, uniform p")
        ax2.plot(i, [r["thrust_N"] / 1e3 for r in rs], "o-", color=c, label=f"{soil}: thrust, rig")
        ax2.plot(iw, np.asarray(tw) / 1e3, "--", color=c, label=f"{soil}: thrust, Wong")
        ax2.plot(i, [r["resistance_N"] / 1e3 for r in rs], "s-.", color=c, ms=4, label=f"{soil}: resistance, rig")
    ax1.set_xlabel("slip i = 1 - v / (omega r)")
    ax1.set_ylabel("drawbar pull [kN]")
    ax1.set_title("drawbar pull = thrust - resistance")
    ax2.set_xlabel("slip i = 1 - v / (omega r)")
    ax2.set_ylabel("force [kN]")
    ax2.set_title("thrust and motion resistance")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        ax.set_xlim(left=0.0)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``twt dbp`` to ``parser``."""
    from exudyn_twt.studies.drawbar import TRACK_CHOICES
    from exudyn_twt.vehicles.vehicle import soil_choices_help

    parser.add_argument("--soil", action="append", metavar="NAME",
                        help=f"soil (repeat for several), {soil_choices_help('m1a1')} under its weight "
                             "(default: LETE sand)")
    parser.add_argument("--slips", default=",".join(f"{s:g}" for s in DEFAULT_SLIPS),
                        help="comma-separated slips i = 1 - v / (omega r), 0 <= i < 1, increasing "
                             "(default: %(default)s)")
    parser.add_argument("--load", type=float, default=None, metavar="N",
                        help="vertical load on the segment [N] (default: the vehicle's weight, both sides lumped)")
    parser.add_argument("--track", choices=TRACK_CHOICES, default="adaptive",
                        help="track model: the vehicle's pitch track, adaptive or fixed mesh, or a band "
                             "(default: adaptive)")
    parser.add_argument("--wheels", type=int, default=None, metavar="N",
                        help="roadwheels on the rig, 2 to all (the rear-most N; default: all)")
    parser.add_argument("--vehicle", default="m1a1", help="vehicle file or name (default: m1a1)")
    parser.add_argument("--soil-memory", action="store_true",
                        help="soil memory under the track (Wong's repeated loading; shear continues across lift-off "
                             "gaps; slower)")
    parser.add_argument("--out", default="twt-dbp", help="output folder (default: twt-dbp)")
    parser.add_argument("--overwrite", action="store_true", help="replace the results of an earlier 'twt dbp' in --out")


def main(args: argparse.Namespace) -> int:
    """``twt dbp``: check every input, run the sweep, write ``dbp.csv`` and ``dbp.png``.

    Raises
    ------
    InputError
        Unknown soil (named), a soil that cannot carry the load (with the reason), bad
        ``--slips``/``--load``/``--wheels``/``--vehicle``, or an ``--out`` holding earlier
        results without ``--overwrite``; all before anything is written.
    RunFailure
        A rig run failed (the soil, slip and cause are named); nothing is written.
    """
    from exudyn_twt.support.errors import InputError, RunFailure, caused_by_interrupt
    from exudyn_twt.studies.drawbar import DrawbarRig

    names = args.soil or ["LETE sand"]
    chosen = []
    for name in names:
        try:
            chosen.append(_soils.get(name))
        except (ValueError, TypeError) as exc:
            raise InputError(f"--soil {name}: {exc}") from None
    if len({s.name for s in chosen}) != len(chosen):
        raise InputError(f"--soil: a soil is given twice ({', '.join(names)})")
    slips = _parse_slips(args.slips)
    if args.load is not None and not (math.isfinite(args.load) and args.load > 0.0):
        raise InputError(f"--load must be a finite number > 0 N, got {args.load!r}")
    from exudyn_twt.vehicles.vehicle import load_vehicle
    try:
        vehicle = load_vehicle(args.vehicle)
    except ValueError as exc:
        raise InputError(f"--vehicle {args.vehicle}: {exc}") from None
    n_stations = len(vehicle.stations_rear_to_front)
    if args.wheels is not None and not 2 <= args.wheels <= n_stations:
        raise InputError(f"--wheels must be from 2 to {n_stations} ({vehicle.name}), got {args.wheels}")
    rigs = []
    for soil in chosen:
        try:
            rigs.append(DrawbarRig(soil, args.load, vehicle=args.vehicle, track=args.track, wheels=args.wheels,
                                   soil_memory=getattr(args, "soil_memory", False)))
        except ValueError as exc:            # e.g. a soil that cannot carry the load
            raise InputError(f"--soil {soil.name}: {exc}") from None
    out = check_out_folder(args.out, args.overwrite)
    rig = rigs[0]
    print(f"twt dbp: {rig.vehicle.name}, {rig.n_wheels} roadwheels, {rig.track_model} track, load "
          f"{rig.load / 1e3:.1f} kN, {len(slips)} slips x {len(rigs)} soil(s)"
          + (", soil memory (reference path, slower)" if rig.soil_memory else ""))
    rows: list[dict] = []

    def keep_partial(why: str) -> str:
        if not rows:
            return ""
        out.mkdir(parents=True, exist_ok=True)
        write_csv(out / "dbp.csv", rows)
        return f"; the {len(rows)} point(s) computed before {why} are in {out / 'dbp.csv'}"

    try:
        sweep(rigs, slips, rows=rows)
    except BaseException as exc:      # one line for the user; the cause is chained (--debug)
        if caused_by_interrupt(exc):       # Ctrl-C inside a compiled kernel may come as a SystemError
            print(f"twt dbp: interrupted{keep_partial('the interruption')}", file=sys.stderr)
            if isinstance(exc, KeyboardInterrupt):
                raise
            raise KeyboardInterrupt from exc
        if not isinstance(exc, Exception):
            raise
        raise RunFailure(f"the drawbar rig failed: {type(exc).__name__}: {exc}{keep_partial('the failure')}") from exc
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "dbp.csv", rows)
    dense = [k * slips[-1] / 120 for k in range(121)]
    curves = {}
    for r in rigs:
        w = r.wong(dense)
        curves[r.soil.name] = (dense, w["thrust"], w["drawbar_pull"])
    plot(out / "dbp.png", rows, f"{rig.vehicle.name}: {rig.n_wheels} roadwheels, {rig.track_model} track, "
                                f"load {rig.load / 1e3:.0f} kN, flat soil; dashed: Wong's closed form for uniform "
                                f"pressure over {rig.spacing_chord:.2f} m", curves)
    print(f"wrote {out / 'dbp.csv'} and {out / 'dbp.png'}")
    return 0
