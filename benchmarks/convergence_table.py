"""Numerical convergence of the main job's reported features (issue 17, item 5).

The main job (``twt run``: the M1A1 on the Profile-4-like course, 30 s) at each time step
of ``--steps`` and each ground-segment Newton tolerance of ``--tolerances``
(``twt run --step ... --segment-tolerance ...``), the settings of one step run together as
a :class:`exudyn_twt.studies.study.Study` on ``--processes`` processes. Each run's
reported features (:func:`exudyn_twt.runs.features.reported_features`: speed at 30 s,
the 5-s window maxima and the per-feature peaks of the 4th-wheel force, its RMS
fluctuation, the peak ground pressure, the largest sinkage) go into ``convergence.csv``.

With ``--ensemble FOLDER`` (a ``twt ensemble`` results folder at the first setting, the
default one; its ``ensemble_summary.csv``), each feature gets the ensemble's mean and
standard deviation, the effect of the tolerance (at each step, the other tolerance's value
minus the first's) and of the step (at the first tolerance, each step's value minus the
first step's), both in ensemble standard deviations, and a verdict: "converged up to chaos"
where every effect is within :data:`exudyn_twt.studies.ensemble.SPREAD_FACTOR` standard
deviations (a tolerance effect: of 0; a step effect: the value of the ensemble mean),
else what changes it beyond the spread. (The spread at the other steps is taken to be the
first step's.) ``order``: the observed order of convergence in the step from three
halving steps. The table is also written as Markdown (``convergence.md``, the one in
docs/vehicle-run.md). ``--extra-steps`` run at the first tolerance only.

Run (about 2 x (20 + 40 + 80) s of CPU at the defaults on a quiet machine)::

    twt ensemble --out /tmp/ens-default                       # the 8-member spread
    python benchmarks/convergence_table.py --out /tmp/conv --ensemble /tmp/ens-default

``--reuse`` keeps the completed runs already in ``--out`` (a run whose summary says
``ok`` over the whole duration) and runs only the others; without it a folder with
results is refused unless ``--overwrite``.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from exudyn_twt.runs.features import feature_unit, reported_features  # noqa: E402
from exudyn_twt.runs.run import read_timeseries  # noqa: E402
from exudyn_twt.studies.ensemble import SPREAD_FACTOR, within_spread  # noqa: E402
from exudyn_twt.studies.study import Study, Variant, run_study, write_table  # noqa: E402

RESOLUTION = 1e-8
"""Relative precision of the recorded values (timeseries.csv has 9 significant digits): an
ensemble spread below it is not resolved, and the verdicts take it as the spread."""

SCALE = {"N": (1e3, "kN"), "Pa": (1e3, "kPa"), "m": (1e-3, "mm"), "m/s": (1.0, "m/s"), "s": (1.0, "s")}


def setting_name(step: float, tolerance: float) -> str:
    """The run folder of one setting: ``step2ms_tol1e-10``."""
    return f"step{step * 1e3:g}ms_tol{tolerance:.0e}"


def _complete(folder: Path, duration: float) -> bool:
    try:
        s = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return False
    return s.get("status") == "ok" and abs(float(s.get("simulated_time", 0.0)) - duration) < 1e-6


def run_grid(out: Path, steps, tolerances, duration: float, processes: int, reuse: bool, overwrite: bool,
             extra_steps=()) -> list:
    """Run the settings not yet complete: every step with every tolerance, the ``extra_steps``
    with the first tolerance only; one row per setting (step, tolerance, run summary, features)."""
    rows = []
    plan = [(step, list(tolerances)) for step in steps] + [(step, [tolerances[0]]) for step in extra_steps]
    for step, tols in plan:
        folder = out / f"step{step * 1e3:g}ms"
        todo = [Variant(setting_name(step, tol), segment_tolerance=tol) for tol in tols
                if not (reuse and _complete(folder / setting_name(step, tol), duration))]
        if todo:
            study = Study(todo, duration=duration, step=step)
            run_study(study, folder, command="convergence", processes=processes, overwrite=overwrite or reuse)
        for tol in tols:
            run_dir = folder / setting_name(step, tol)
            s = json.loads((run_dir / "summary.json").read_text())
            row = {"step": step, "tolerance": tol, "status": s["status"], "wall_time": s.get("wall_time"),
                   "rejected_steps": s.get("rejected_steps"),
                   "worst_committed_residual": s.get("worst_committed_residual"),
                   "internal_tolerance": s.get("internal_tolerance")}
            row.update(reported_features(read_timeseries(run_dir / "timeseries.csv"), end=duration))
            rows.append(row)
    return rows


def read_summary(folder: Path) -> dict:
    """feature -> row of a ``twt ensemble`` folder's ``ensemble_summary.csv`` (numbers as floats),
    the standard deviation floored at the recording's precision (:data:`RESOLUTION`; the
    row's ``resolved`` False where that floor applies)."""
    with open(folder / "ensemble_summary.csv", newline="") as fh:
        out = {}
        for r in csv.DictReader(fh):
            row = {k: (v if k in ("feature", "unit") else float(v)) for k, v in r.items()}
            floor = RESOLUTION * abs(row["mean"]) if math.isfinite(row["mean"]) else float("nan")
            row["resolved"] = bool(row["std"] >= floor)
            row["std"] = max(row["std"], floor) if math.isfinite(row["std"]) else row["std"]
            out[r["feature"]] = row
    return out


def _in_std(dev: float, std: float, scale: float, unit: str) -> str:
    """A deviation in ensemble standard deviations (or in the unit where the spread is 0)."""
    if not math.isfinite(dev):
        return "-"
    return f"{dev / std:+.1f}" if std > 0 else f"{dev / scale:+.3g} {unit} (std 0)"


def _value(v: float, scale: float, fmt: str) -> str:
    return format(v / scale, fmt) if math.isfinite(v) else "-"


def effects(rows: list, key: str, e: dict) -> tuple[list, list]:
    """The tolerance's and the step's effect on feature ``key``, against the ensemble ``e``.

    Tolerance: at each step, each other tolerance's value minus the first tolerance's.
    Step: at the first tolerance, each other step's value minus the first step's.
    Returns two lists of (label, deviation [SI], within the spread: bool or None).
    """
    steps = sorted({r["step"] for r in rows}, key=lambda x: -x)
    tols = []
    for r in rows:
        if r["tolerance"] not in tols:
            tols.append(r["tolerance"])
    at = {(r["step"], r["tolerance"]): r[key] for r in rows}
    tol, step = [], []
    for h in steps:
        for t in tols[1:]:
            if (h, t) in at and (h, tols[0]) in at:
                dev = at[(h, t)] - at[(h, tols[0])]
                # the difference of two runs: within the spread of one run about its mean
                tol.append((f"{h * 1e3:g} ms", dev, within_spread(dev, 0.0, e["std"])))
    for h in steps[1:]:
        if (h, tols[0]) in at and (steps[0], tols[0]) in at:
            dev = at[(h, tols[0])] - at[(steps[0], tols[0])]
            step.append((f"{h * 1e3:g} ms", dev, within_spread(at[(h, tols[0])], e["mean"], e["std"])))
    return tol, step


def observed_order(rows: list, key: str, noise: float = 0.0) -> float:
    """The observed order of convergence in the step from the three smallest halving steps at
    the first tolerance: log2((v(4h) - v(2h)) / (v(2h) - v(h))); NaN if not available, if
    the differences change sign or if one is within ``noise`` (the spread)."""
    tol0 = rows[0]["tolerance"]
    at = {r["step"]: r[key] for r in rows if r["tolerance"] == tol0}
    for h in sorted(at):
        two = next((x for x in at if math.isclose(x, 2 * h)), None)
        four = next((x for x in at if math.isclose(x, 4 * h)), None)
        if two is not None and four is not None:
            a, b = at[four] - at[two], at[two] - at[h]
            return math.log2(a / b) if a * b > 0 and min(abs(a), abs(b)) > noise else float("nan")
    return float("nan")


def markdown(rows: list, ens: dict | None) -> str:
    """The table: one line per feature, one column per setting, then the ensemble, the
    tolerance's and the step's effects in ensemble standard deviations, and the verdict."""
    keys = [k for k in rows[0] if k.startswith(("final_speed", "wheel4_", "max_"))]
    heads = [f"{r['step'] * 1e3:g} ms, {r['tolerance']:.0e}" for r in rows]
    cols = ["feature", *heads, "order"]
    if ens:
        cols += ["ensemble mean +- std (n)", "tolerance effect [std]", "step effect [std]", "verdict"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for k in keys:
        scale, unit = SCALE[feature_unit(k)]
        fmt = ".3f" if unit in ("m/s",) else ".1f"
        cells = [f"{k} [{unit}]"]
        for r in rows:
            v = r[k]
            t_key = k.replace("wheel4_peak_", "t_peak_")
            at = f" ({r[t_key]:.1f} s)" if t_key != k and t_key in r and math.isfinite(r[t_key]) else ""
            cells.append(format(v / scale, fmt) + at if math.isfinite(v) else "-")
        e = ens.get(k) if ens else None
        p = observed_order(rows, k, SPREAD_FACTOR * e["std"] if e and math.isfinite(e["std"]) else 0.0)
        cells.append(f"{p:.1f}" if math.isfinite(p) else "-")
        if ens and (e is None or not math.isfinite(e["std"])):
            cells += ["-", "-", "-", "not judged"]
        elif ens:
            spread = _value(e["std"], scale, ".2g" if e["std"] / scale < 0.1 else fmt)
            cells.append(f"{_value(e['mean'], scale, fmt)} +- {spread}{'' if e['resolved'] else ' (resolution)'} "
                         f"({int(e['members'])})")
            tol, step = effects(rows, k, e)
            cells.append(", ".join(f"{lab}: {_in_std(d, e['std'], scale, unit)}" for lab, d, _ in tol) or "-")
            cells.append(", ".join(f"{lab}: {_in_std(d, e['std'], scale, unit)}" for lab, d, _ in step) or "-")
            tol_ok = all(ok for _, _, ok in tol)
            step_ok = all(ok for _, _, ok in step)
            if tol_ok and step_ok:
                verdict = "converged up to chaos"
            else:
                verdict = "; ".join(f"{what} changes it beyond the spread" for what, ok in
                                    (("the tolerance", tol_ok), ("the step", step_ok)) if not ok)
            cells.append(verdict)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=float, nargs="+", default=[2e-3, 1e-3, 5e-4], help="time steps [s]")
    ap.add_argument("--tolerances", type=float, nargs="+", default=[1e-10, 1e-8],
                    help="ground-segment Newton tolerances (relative residual)")
    ap.add_argument("--extra-steps", type=float, nargs="*", default=[],
                    help="further time steps [s] run with the first tolerance only (the order of convergence)")
    ap.add_argument("--duration", type=float, default=30.0, help="simulated time after the settling [s]")
    ap.add_argument("--processes", type=int, default=2, help="runs at a time")
    ap.add_argument("--out", required=True, help="results folder (one sub-folder per step)")
    ap.add_argument("--ensemble", default=None, help="a 'twt ensemble' results folder at the default settings")
    ap.add_argument("--reuse", action="store_true", help="keep the completed runs in --out, run the others")
    ap.add_argument("--overwrite", action="store_true", help="replace the earlier results in --out")
    args = ap.parse_args(argv)
    ens = read_summary(Path(args.ensemble)) if args.ensemble else None
    out = Path(args.out)
    rows = run_grid(out, args.steps, args.tolerances, args.duration, args.processes, args.reuse, args.overwrite,
                    args.extra_steps)
    write_table(rows, out / "convergence.csv")
    text = markdown(rows, ens)
    if ens:
        text += (f"\n\n(effects in standard deviations of the ensemble at the first setting; within the spread: "
                 f"at most {SPREAD_FACTOR:g}; tolerance effect: the other tolerance's value minus the first's at "
                 "the same step; step effect: the value at the step minus the first step's, at the first "
                 "tolerance; order: the observed order of convergence in the step)")
    (out / "convergence.md").write_text(text + "\n")
    print(text)
    for r in rows:
        print(f"{setting_name(r['step'], r['tolerance'])}: {r['status']}, wall {r['wall_time']:.1f} s, "
              f"{r['rejected_steps']} rejected steps, worst committed residual {r['worst_committed_residual']:.2e}")
    return 0 if all(r["status"] == "ok" for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
