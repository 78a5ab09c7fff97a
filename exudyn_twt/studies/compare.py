"""twt compare: the track models of the paper's Figs. 19-21, one-way and coupled.

The paper's four track models (:data:`exudyn_twt.vehicles.vehicle_model.TRACK_VARIANTS`):
adaptive pitch mesh (24 pitches, the reference), continuous band (150 elements), fixed
pitch mesh, stiff (10 x EA, adaptive), each run

- ``one-way`` (the paper's method): the roadwheel motion recorded by the adaptive
  reference's full-vehicle run (``wheels.npz`` of ``twt run``; ``--reference`` a
  results folder, else the study's own coupled adaptive run) fed to a fresh ground
  segment of each model (:func:`exudyn_twt.vehicles.vehicle_model.one_way`);
- ``coupled``: a full vehicle run (:func:`exudyn_twt.runs.run.run`) with that track;

over the small-bump window (``--window``, default 15-20 s as the paper) and over the
whole course (``--duration``, default 30 s). The runs are a :class:`exudyn_twt.studies.study.Study`,
``--processes`` of them at a time (``exudyn.processing.ParameterVariation``), or on MPI
workers with ``--mpi`` (``mpiexec -n 5 python -m mpi4py.futures -m exudyn_twt compare
--mpi ...`` needs mpi4py: ``pip install exudyn-twt[mpi]``).

Outputs in ``--out`` (a folder that holds an earlier study's results is refused unless
``--overwrite``):

- ``fig19_band.png``, ``fig20_fixed.png``, ``fig21_stiff.png``: each model's 4th-roadwheel
  force against the adaptive reference (one panel per mode and range; a long series as its
  min/max envelope);
- ``spectra_window.png``, ``spectra_course.png``: the models' spectra overlaid, the band
  within 15 % of the pitch-passage frequency v / pitch shaded;
- in all of them each model in its one colour (:data:`exudyn_twt.runs.plotting.MODEL_COLOURS`),
  the reference drawn on top, the legend below the panels;
- ``table.csv`` / ``table.json`` (also printed): per mode, range and model the peak, RMS
  and fluctuation RMS of the 4th-wheel force, its mean square within 15 % of v / pitch
  (:func:`exudyn_twt.studies.study.pitch_band_mean_square`, 1 s blocks following the speed),
  the ratios to the adaptive reference, the wall time and the status, of member 0 (the
  unperturbed runs);
- with ``--ensemble N`` (default 8; 1 with ``--reference``): every model run N times,
  member k of the coupled runs started ``k * --perturbation`` further on the course
  (``x_start``, as ``twt ensemble``), member k of the one-way models fed member k's
  coupled reference run; ``members.csv``: the
  table's rows of every member; ``ratios.csv`` / ``ratios.json`` (printed): per mode, range,
  model and metric the ratio to the member's own reference over the members (mean, standard
  deviation, min, max) and its verdict: ``higher`` / ``lower`` where |mean - 1| exceeds
  :data:`exudyn_twt.studies.ensemble.SPREAD_FACTOR` standard deviations, else ``within``
  (:func:`exudyn_twt.studies.ensemble.spread_verdict`); ``ratios.png`` draws them;
  ``conclusions.txt`` (printed): the paper's conclusions (:data:`CLAIMS`) where the
  difference exceeds the spread, and the cases that allow none;
- ``study.json``, ``series.npz`` (every series), and the coupled runs' folders
  ``coupled_<model>/`` (``timeseries.csv``, ``wheels.npz``, ``summary.json``).
"""
from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from exudyn_twt.studies.ensemble import (DEFAULT_PERTURBATION, DEFAULT_SIZE, SPREAD_FACTOR, member_offsets,
                                         spread_verdict)
from exudyn_twt.support.errors import InputError, RunFailure, positive_input

__all__ = ["compare", "add_arguments", "main", "FIGURES", "RANGES", "METRICS", "CLAIMS", "DEFAULT_ENSEMBLE",
           "ratio_statistics", "conclusions", "format_conclusions", "format_ratios", "ratio_figure"]

FIGURES = {"band": "fig19_band.png", "fixed": "fig20_fixed.png", "stiff": "fig21_stiff.png"}
"""The paper's comparison figures: Fig. 19 band, Fig. 20 fixed mesh, Fig. 21 stiff track."""
RANGES = ("window", "course")
MODES = ("one-way", "coupled", "both")
DEFAULT_WINDOW = (15.0, 20.0)
DEFAULT_ENSEMBLE = DEFAULT_SIZE
"""Members per model of ``twt compare`` (``--ensemble``): 8, the size at which the spread rule
errs for a model no different from the reference with 0.08 % per ratio (4 members: 2.8 %),
see :func:`exudyn_twt.studies.ensemble.spread_verdict`."""
REFERENCE = "adaptive"


METRICS = (("peak", "peak_ratio"), ("rms", "rms_ratio"), ("pitch_band_energy", "energy_ratio"))
"""The compared metrics of the table and their ratio columns."""
METRIC_LABELS = {"peak": "peak", "rms": "RMS", "pitch_band_energy": "E(v/p)"}
CLAIMS = (
    ("band", ("peak", "rms"), "lower", "the band under-predicts the roadwheel force"),
    ("band", ("pitch_band_energy",), "lower", "the band lacks the pitch-passage content"),
    ("fixed", ("peak", "rms"), "higher", "the fixed mesh over-predicts the roadwheel force"),
    ("fixed", ("pitch_band_energy",), "lower", "the fixed mesh misses the pitch-passage content"),
    ("stiff", ("peak", "rms"), "higher", "the stiff track over-predicts the roadwheel force"),
)
"""The paper's conclusions (Sec. 4.2, Figs. 19-21): (model, metrics, the expected direction of
its ratio to the adaptive reference, the statement)."""


def _name(mode: str, rng: str, track: str, member: int = 0) -> str:
    """The variant name of a model in a mode and range; member k > 0 of an ensemble gets ``_m<k>``."""
    base = f"coupled_{track}" if mode == "coupled" else f"oneway_{rng}_{track}"
    return base if member == 0 else f"{base}_m{member:02d}"


def _check(mode: str, window: Any, duration: Any, variants: Sequence[str], processes: Any, reference: Any,
           substeps: Any, ensemble: Any = 1) -> tuple[tuple[float, float], float, list[str], int, Path | None, int]:
    from exudyn_twt.vehicles.vehicle_model import TRACK_VARIANTS
    if mode not in MODES:
        raise InputError(f"--mode must be one of {', '.join(MODES)}, got {mode!r}")
    duration = positive_input("--duration", duration)
    try:
        a, b = (float(x) for x in window)
    except (TypeError, ValueError):
        raise InputError(f"--window must be two times START END [s], got {window!r}") from None
    if not (math.isfinite(a) and math.isfinite(b) and 0.0 <= a < b):
        raise InputError(f"--window must have 0 <= START < END, got {window!r}")
    if b > duration and (mode != "one-way" or reference is None):
        raise InputError(f"--window {a:g} {b:g} ends after the course run (--duration {duration:g} s)")
    tracks = []
    for v in variants:
        if v not in TRACK_VARIANTS:
            raise InputError(f"--variants: unknown track model {v!r}; one of {', '.join(TRACK_VARIANTS)}")
        if v not in tracks:
            tracks.append(v)
    if REFERENCE not in tracks:
        tracks.insert(0, REFERENCE)            # the reference every model is compared with
    else:
        tracks.remove(REFERENCE)
        tracks.insert(0, REFERENCE)
    if isinstance(processes, bool) or not isinstance(processes, int) or processes < 1:
        raise InputError(f"--processes must be an integer >= 1, got {processes!r}")
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise InputError(f"--substeps must be an integer >= 1, got {substeps!r}")
    if ensemble is None:                        # one recorded reference run has no ensemble
        ensemble = 1 if reference is not None else DEFAULT_ENSEMBLE
    if isinstance(ensemble, bool) or not isinstance(ensemble, int) or ensemble < 1:
        raise InputError(f"--ensemble must be an integer >= 1 (members per model), got {ensemble!r}")
    if reference is not None and ensemble > 1:
        raise InputError(f"--reference feeds one recorded run to the one-way segments: it has no ensemble; "
                         f"leave it out or pass --ensemble 1 (got --ensemble {ensemble})")
    ref = None
    if reference is not None:
        ref = Path(reference)
        f = ref / "wheels.npz" if ref.is_dir() else ref
        if not f.is_file():
            raise InputError(f"--reference {reference}: no wheels.npz there (the results folder of 'twt run')")
        ref = f
    return (a, b), duration, tracks, processes, ref, ensemble


def compare(out: str | Path = "twt-compare", *, mode: str = "both", window: Sequence[float] = DEFAULT_WINDOW,
            duration: float = 30.0, variants: Sequence[str] = ("adaptive", "band", "fixed", "stiff"),
            processes: int = 2, use_mpi: bool = False, reference: str | Path | None = None, vehicle: str = "m1a1",
            course: str = "profile4_like", soil: str | None = None, substeps: int = 1, settle_time: float = 2.5,
            step: float = 2e-3, ensemble: int | None = None, perturbation: float = DEFAULT_PERTURBATION,
            overwrite: bool = False, progress: bool = True) -> dict:
    """Run the track-model comparison and write its outputs (see the module docstring).

    Parameters
    ----------
    out : results folder
    mode : ``one-way``, ``coupled`` or ``both``
    window : (start, end) of the small-bump window [s]
    duration : the whole-course run [s] (coupled runs and the one-way reference)
    variants : track models (the adaptive reference is always included)
    processes : variants run at a time on local cores
    use_mpi : run the variants on MPI workers (under ``mpiexec ... -m mpi4py.futures``)
    reference : one-way: a ``twt run`` results folder (or its ``wheels.npz``) whose wheel
        motion is fed to the segments (default: the study's coupled adaptive run)
    substeps : one-way: linear sub-steps per recorded sample
    ensemble : members per model, >= 1: member k of every coupled run starts at
        ``k * perturbation`` on the course (:func:`exudyn_twt.studies.ensemble.member_offsets`),
        member k of a one-way model is fed member k's reference run; 1: one run per model
        (no spread, no conclusions); None: :data:`DEFAULT_ENSEMBLE`, or 1 with ``reference``
        (one recorded run; more members with it are refused)
    perturbation : start-position step between two members [m], > 0

    Returns
    -------
    dict
        ``rows`` (the table of member 0, the unperturbed runs), ``members`` (the table's rows
        of every member, with ``member`` and ``x_start``), ``ratios`` (per mode, range, model
        and metric: the ratio's statistics and verdict, :func:`ratio_statistics`),
        ``conclusions`` (:func:`conclusions`), ``ensemble`` (the members per model), ``results``
        (:class:`~exudyn_twt.studies.study.StudyResults`), ``files`` (written paths).

    Raises
    ------
    InputError
        A bad option, or ``out`` holds earlier results (nothing written).
    RunFailure
        The adaptive reference failed (no comparison possible).
    """
    from exudyn_twt.studies.study import Study, Variant, run_study, write_table

    win, duration, tracks, processes, ref, ensemble = _check(mode, window, duration, variants, processes,
                                                             reference, substeps, ensemble)
    if ensemble > 1:
        positive_input("--perturbation", perturbation, "m")
    offsets = member_offsets(ensemble, perturbation if ensemble > 1 else 0.0)
    modes = ("one-way", "coupled") if mode == "both" else (mode,)
    common = dict(vehicle=str(vehicle), course=str(course), soil=soil)
    vs = []
    need_coupled_ref = "one-way" in modes and ref is None
    for k, dx in enumerate(offsets):
        for tr in tracks:
            if "coupled" in modes or (need_coupled_ref and tr == REFERENCE):
                vs.append(Variant(_name("coupled", "", tr, k), track=tr, x_start=float(dx), **common))
        if "one-way" in modes:
            source = str(ref) if ref is not None else _name("coupled", "", REFERENCE, k)
            for rng in RANGES:
                for tr in tracks:
                    vs.append(Variant(_name("one-way", rng, tr, k), track=tr, mode="one-way", wheel_motion=source,
                                      window=win if rng == "window" else (0.0, duration), **common))
    try:
        study = Study(vs, duration=duration, settle_time=settle_time, step=step, substeps=substeps)
        study.check_out(out, overwrite)
    except ValueError as exc:
        msg = str(exc).replace("overwrite=True (--overwrite)", "--overwrite")
        raise InputError("--" + msg if msg.startswith("out ") else msg) from None
    if use_mpi:
        from exudyn_twt.studies.study import mpi_available
        ok, why = mpi_available()
        if not ok:
            raise InputError(f"--mpi needs mpi4py and an MPI library (pip install exudyn-twt[mpi] mpich): {why}")
    res = run_study(study, out, command="compare", processes=processes, use_mpi=use_mpi, overwrite=overwrite,
                    progress=progress)
    out = Path(out)
    transient = study.transient
    members = []
    for k, dx in enumerate(offsets):
        for m in modes:
            for rng in RANGES:
                names = [_name(m, rng, tr, k) for tr in tracks]
                # the same range for every mode: a one-way series starts after the fresh
                # segment's start-up
                a = (win[0] if rng == "window" else 0.0) + transient
                b = win[1] if rng == "window" else duration
                for row in res.table(names, window=(a, b), reference=_name(m, rng, REFERENCE, k)):
                    members.append({"member": k, "x_start": float(dx), "mode": m, "range": rng,
                                    "model": res[row["variant"]].variant.track, **row})
    rows = [{key: v for key, v in r.items() if key not in ("member", "x_start")} for r in members
            if r["member"] == 0]
    ratios = ratio_statistics(members)
    found = conclusions(ratios)
    ref_rows = [r for r in rows if r["model"] == REFERENCE and r["status"] != "ok"]
    files = []
    write_table(rows, out / "table.csv", out / "table.json")
    write_table(members, out / "members.csv")
    write_table(ratios, out / "ratios.csv", out / "ratios.json")
    (out / "conclusions.txt").write_text(format_conclusions(found, ensemble) + "\n")
    files += [out / n for n in ("table.csv", "table.json", "members.csv", "ratios.csv", "ratios.json",
                                "conclusions.txt")]
    files += _figures(out, res, modes, tracks, win, duration, transient)
    if ratios:
        files.append(ratio_figure(ratios, out / "ratios.png", ensemble))
    if ref_rows:
        r = ref_rows[0]
        raise RunFailure(f"the adaptive reference ({r['variant']}) failed: {r['error']} (results so far in {out})")
    return {"rows": rows, "members": members, "ratios": ratios, "conclusions": found, "ensemble": ensemble,
            "results": res, "files": files}


def ratio_statistics(members: Sequence[Mapping[str, Any]]) -> list[dict]:
    """Per mode, range, model (the reference left out) and metric: the members' ratios to
    their own member's reference and :func:`exudyn_twt.studies.ensemble.spread_verdict` of them.

    A member counts where both the model's run and its reference completed.

    Returns
    -------
    list of dict
        ``mode``, ``range``, ``model``, ``metric`` (``peak``, ``rms``, ``pitch_band_energy``),
        ``members``, ``ratio_mean``, ``ratio_std``, ``ratio_min``, ``ratio_max``,
        ``difference`` (mean - 1), ``verdict`` (``higher``, ``lower``, ``within`` the spread,
        ``not judged``), ``value_mean``, ``value_std`` (the metric itself [N, N^2]).
    """
    ref_ok = {(r["member"], r["mode"], r["range"]) for r in members
              if r["model"] == REFERENCE and r["status"] == "ok"}
    groups: dict[tuple, list] = {}
    for r in members:
        if r["model"] == REFERENCE:
            continue
        groups.setdefault((r["mode"], r["range"], r["model"]), []).append(r)
    out = []
    for (m, rng, model), rs in groups.items():
        ok = [r for r in rs if r["status"] == "ok" and (r["member"], m, rng) in ref_ok]
        for metric, col in METRICS:
            v = spread_verdict([r[col] for r in ok])
            vals = np.array([r[metric] for r in ok if math.isfinite(r[metric])], float)
            out.append({"mode": m, "range": rng, "model": model, "metric": metric, "members": v["members"],
                        "ratio_mean": v["mean"], "ratio_std": v["std"], "ratio_min": v["min"],
                        "ratio_max": v["max"], "difference": v["difference"], "verdict": v["verdict"],
                        "value_mean": float(np.mean(vals)) if vals.size else float("nan"),
                        "value_std": float(np.std(vals, ddof=1)) if vals.size >= 2 else float("nan")})
    return out


def conclusions(ratios: Sequence[Mapping[str, Any]]) -> list[dict]:
    """The paper's conclusions (:data:`CLAIMS`) against the ratios' verdicts: one entry per
    claim, mode, range and metric of the models compared, with ``outcome`` ``"supports"``
    (the ratio differs from 1 beyond the spread in the claimed direction), ``"contradicts"``
    (beyond the spread, the other way) or ``"no conclusion"`` (within the spread, or not judged)."""
    out = []
    for model, metrics, expected, text in CLAIMS:
        for r in ratios:
            if r["model"] != model or r["metric"] not in metrics:
                continue
            if r["verdict"] == expected:
                outcome = "supports"
            elif r["verdict"] in ("higher", "lower"):
                outcome = "contradicts"
            else:
                outcome = "no conclusion"
            out.append({"claim": text, "model": model, "mode": r["mode"], "range": r["range"],
                        "metric": r["metric"], "outcome": outcome, "verdict": r["verdict"],
                        "ratio_mean": r["ratio_mean"], "ratio_std": r["ratio_std"], "members": r["members"]})
    return out


def _spread(std: float) -> str:
    """A standard deviation of a ratio as text: 4 decimals, or 2 digits below 1e-4."""
    if not math.isfinite(std):
        return "-"
    return f"{std:.4f}" if std >= 1e-4 or std == 0.0 else f"{std:.1e}"


def _ratio_text(c: Mapping[str, Any]) -> str:
    what = f"{c['mode']} {c['range']} {METRIC_LABELS[c['metric']]}"
    if not math.isfinite(c["ratio_mean"]):
        return f"{what} (no value)"
    spread = f" +- {_spread(c['ratio_std'])}" if math.isfinite(c["ratio_std"]) else ""
    return f"{what} {c['ratio_mean']:.3f}{spread}"


def format_conclusions(found: Sequence[Mapping[str, Any]], ensemble: int) -> str:
    """The conclusions as text: per claim the cases that support or contradict it (the
    difference beyond the spread), then those that allow no conclusion."""
    if ensemble < 2:
        return ("conclusions: none drawn: one run per model has no spread (run with --ensemble N, N >= 2, "
                "to judge the paper's conclusions)")
    lines = [f"conclusions (ratio to the adaptive reference, mean +- std over {ensemble} members; a ratio "
             f"differs from 1 only where |mean - 1| > {SPREAD_FACTOR:g} std):"]
    for _, _, _, text in CLAIMS:
        cs = [c for c in found if c["claim"] == text]
        if not cs:
            continue
        lines.append(f"- {text}:")
        for outcome in ("supports", "contradicts"):
            hit = [_ratio_text(c) for c in cs if c["outcome"] == outcome]
            if hit:
                lines.append(f"    {'holds' if outcome == 'supports' else 'contradicted'}: {'; '.join(hit)}")
        rest = [_ratio_text(c) for c in cs if c["outcome"] == "no conclusion"]
        if rest:
            lines.append(f"    no conclusion (within the spread): {'; '.join(rest)}")
    return "\n".join(lines)


def format_ratios(ratios: Sequence[Mapping[str, Any]]) -> str:
    """The ratios' statistics as aligned text."""
    lines = [f"{'mode':8} {'range':7} {'model':7} {'metric':7} {'n':>2} {'ratio':>6} {'std':>7} {'min':>6} "
             f"{'max':>6}  verdict"]

    def f(x):
        return format(x, "6.3f") if math.isfinite(x) else format("-", ">6s")
    for r in ratios:
        lines.append(f"{r['mode']:8} {r['range']:7} {r['model']:7} {METRIC_LABELS[r['metric']]:7} "
                     f"{r['members']:2d} {f(r['ratio_mean'])} {_spread(r['ratio_std']):>7} {f(r['ratio_min'])} "
                     f"{f(r['ratio_max'])}  {r['verdict']}")
    return "\n".join(lines)


def ratio_figure(ratios: Sequence[Mapping[str, Any]], path: Path, ensemble: int) -> Path:
    """``ratios.png``: per mode and range a panel of each model's ratio to the reference per
    metric, the members' mean with an error bar of :data:`~exudyn_twt.studies.ensemble.SPREAD_FACTOR`
    standard deviations and their min and max (small marks); the line at 1 is the reference."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.ticker import FuncFormatter, NullFormatter

    from exudyn_twt.runs.plotting import model_colours
    panels = []
    for r in ratios:
        if (r["mode"], r["range"]) not in panels:
            panels.append((r["mode"], r["range"]))
    models = []
    for r in ratios:
        if r["model"] not in models:
            models.append(r["model"])
    colours = model_colours(models)
    markers = {"peak": "o", "rms": "s", "pitch_band_energy": "^"}
    fig, axes = plt.subplots(1, len(panels), figsize=(3.6 * len(panels) + 1.0, 4.2), squeeze=False,
                             layout="constrained")
    for ax, (m, rng) in zip(axes[0], panels):
        for i, model in enumerate(models):
            for j, (metric, _) in enumerate(METRICS):
                r = next((x for x in ratios if (x["mode"], x["range"], x["model"], x["metric"]) ==
                          (m, rng, model, metric)), None)
                if r is None or not math.isfinite(r["ratio_mean"]) or r["ratio_mean"] <= 0:
                    continue
                x = i + 0.25 * (j - 1)
                err = SPREAD_FACTOR * r["ratio_std"] if math.isfinite(r["ratio_std"]) else 0.0
                lo = max(r["ratio_mean"] - err, 1e-3)
                ax.errorbar([x], [r["ratio_mean"]], yerr=[[r["ratio_mean"] - lo], [err]], fmt=markers[metric],
                            color=colours[model], ms=5, capsize=3, mfc="white" if r["verdict"] == "within" else None)
                ax.plot([x, x], [r["ratio_min"], r["ratio_max"]], "_", color=colours[model], ms=8)
        ax.axhline(1.0, color="black", lw=0.8)
        ax.set_yscale("log")
        plain = FuncFormatter(lambda y, _: f"{y:.3g}")
        ax.yaxis.set_major_formatter(plain)
        lo, hi = ax.get_ylim()
        # minor ticks labelled within a decade; over more they crowd
        ax.yaxis.set_minor_formatter(plain if hi / lo < 5.0 else NullFormatter())
        ax.tick_params(axis="y", which="minor", labelsize=7)
        ax.set_xticks(range(len(models)), models)
        ax.set_title(f"{m}, {rng}", fontsize=9)
        ax.grid(alpha=0.3, which="both", axis="y")
    axes[0, 0].set_ylabel("ratio to the adaptive reference")
    fig.suptitle(f"ratio to the adaptive reference over {ensemble} member(s): mean, +-{SPREAD_FACTOR:g} std "
                 "(bars), min and max (dashes); hollow: within the spread", fontsize=9)
    handles = [Line2D([], [], ls="none", marker=markers[m], color="0.3", label=METRIC_LABELS[m]) for m, _ in METRICS]
    handles += [Line2D([], [], ls="none", marker="s", color=colours[m], label=m) for m in models]
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=8, frameon=False)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return Path(path)


def _figures(out: Path, res, modes, tracks, win, duration, transient) -> list[Path]:
    """Figs. 19-21 (each model against the adaptive reference) and the spectra; every model
    in its one colour (:func:`exudyn_twt.runs.plotting.model_colours`), the reference drawn last
    (on top), the legend below the panels."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from exudyn_twt.runs.plotting import legend_below, model_colours, plot_dense_series, series_style
    from exudyn_twt.support.spectra import spectrum
    files = []
    colours = model_colours(tracks)
    ranges = {"window": (win[0] + transient, win[1]), "course": (transient, duration)}
    titles = {"window": f"small-bump window, {ranges['window'][0]:g}-{win[1]:g} s",
              "course": f"whole course, {transient:g}-{duration:g} s"}

    def label(tr, r):
        return (f"{tr} (reference)" if tr == REFERENCE else tr) + ("" if r.ok else f" ({r.status})")

    for tr in tracks:
        if tr == REFERENCE:
            continue
        fname = FIGURES.get(tr, f"fig_{tr}.png")
        fig, axes = plt.subplots(len(modes), 2, figsize=(13, 3.2 * len(modes) + 0.6), squeeze=False,
                                 layout="constrained")
        for i, m in enumerate(modes):
            for j, rng in enumerate(RANGES):
                ax = axes[i, j]
                for model in (tr, REFERENCE):            # the reference last: on top
                    r = res[_name(m, rng, model)]
                    sel = (r.t >= ranges[rng][0] - 1e-9) & (r.t <= ranges[rng][1] + 1e-9)
                    # a long series as its min/max envelope: the reference's edges over the model's band
                    plot_dense_series(ax, r.t[sel], r.force[sel] / 1e3, label=label(model, r), bins=700,
                                      fill=model != REFERENCE, **series_style(colours[model], model == REFERENCE))
                ax.set_title(f"{m}, {titles[rng]}", fontsize=9)
                ax.set_xlabel("time [s]")
                ax.set_ylabel("F_Z 4th roadwheel [kN]")
                ax.grid(alpha=0.3)
        num = {"band": "Fig. 19", "fixed": "Fig. 20", "stiff": "Fig. 21"}.get(tr, tr)
        fig.suptitle(f"{num}: {tr} track against the adaptive pitch track")
        legend_below(fig, ncols=3)
        fig.savefig(out / fname, dpi=100)
        plt.close(fig)
        files.append(out / fname)
    for rng in RANGES:
        fig, axes = plt.subplots(1, len(modes), figsize=(6.5 * len(modes), 4.4), squeeze=False,
                                 layout="constrained")
        for j, m in enumerate(modes):
            ax = axes[0, j]
            fp = None
            for tr in [t for t in tracks if t != REFERENCE] + [REFERENCE]:      # the reference last: on top
                r = res[_name(m, rng, tr)]
                sel = (r.t >= ranges[rng][0] - 1e-9) & (r.t <= ranges[rng][1] + 1e-9)
                if np.count_nonzero(sel) < 8:
                    continue
                f, A = spectrum(r.t[sel], r.force[sel])
                keep = (f > 0) & (f <= 80.0)
                ax.semilogy(f[keep], np.maximum(A[keep], 1.0) / 1e3, label=label(tr, r),
                            **series_style(colours[tr], tr == REFERENCE))
                if tr == REFERENCE or fp is None:
                    fp = abs(float(np.mean(r.speed[sel]))) / res.pitch
            shade = ""
            if fp:
                ax.axvspan(0.85 * fp, 1.15 * fp, color="0.85", zorder=0)
                shade = f"\nshaded: v/pitch +-15 % at the reference's mean speed ({fp:.1f} Hz)"
            ax.set_title(f"{m}, {titles[rng]}{shade}", fontsize=9)
            ax.set_xlabel("frequency [Hz]")
            ax.set_ylabel("amplitude [kN]")
            ax.grid(alpha=0.3, which="both")
        fig.suptitle("spectra of the 4th-roadwheel force" + ("\n(the speed varies over the course: the table "
                                                             "follows it in 1 s blocks)" if rng == "course" else ""),
                     fontsize=10)
        legend_below(fig)
        fig.savefig(out / f"spectra_{rng}.png", dpi=100)
        plt.close(fig)
        files.append(out / f"spectra_{rng}.png")
    return files


def format_table(rows: Sequence[dict]) -> str:
    """The table as aligned text (kN, kN^2, s)."""
    head = (f"{'mode':8} {'range':7} {'model':9} {'peak kN':>8} {'RMS kN':>7} {'fluct kN':>8} {'E(v/p) kN^2':>11} "
            f"{'peak/ref':>8} {'RMS/ref':>7} {'E/ref':>6} {'wall s':>7}  status")
    lines = [head]

    def f(x, scale=1.0, fmt="8.1f"):
        return format(x / scale, fmt) if x is not None and math.isfinite(x) else format("-", fmt.split(".")[0] + "s")

    for r in rows:
        st = r["status"] + (f": {r['error'][:120]}" if r.get("error") else "")
        lines.append(f"{r['mode']:8} {r['range']:7} {r['model']:9} {f(r['peak'], 1e3)} {f(r['rms'], 1e3, '7.1f')} "
                     f"{f(r['fluctuation_rms'], 1e3)} {f(r['pitch_band_energy'], 1e6, '11.1f')} "
                     f"{f(r.get('peak_ratio'), 1, '8.2f')} {f(r.get('rms_ratio'), 1, '7.2f')} "
                     f"{f(r.get('energy_ratio'), 1, '6.2f')} {f(r['wall_time'], 1, '7.1f')}  {st}")
    return "\n".join(lines)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``twt compare`` to ``parser``."""
    from exudyn_twt.vehicles.vehicle_model import TRACK_VARIANTS
    parser.epilog = ("Exit status: 0 done (every model completed), 1 a run failed (the table names it), "
                     "2 bad input (nothing written).")
    parser.add_argument("--mode", choices=MODES, default="both",
                        help="one-way (the paper's method: the reference run's wheel motion fed to each track "
                             "segment), coupled (a full vehicle run per track model) or both (default)")
    parser.add_argument("--window", type=float, nargs=2, default=list(DEFAULT_WINDOW), metavar=("START", "END"),
                        help="the small-bump window [s] (default: 15 20, as the paper)")
    parser.add_argument("--duration", type=float, default=30.0,
                        help="the whole-course run [s], > 0 (default: 30)")
    parser.add_argument("--variants", nargs="+", default=list(TRACK_VARIANTS), metavar="MODEL",
                        help=f"track models, of {', '.join(TRACK_VARIANTS)} (default: all; the adaptive reference "
                             "is always run)")
    parser.add_argument("--processes", type=int, default=min(2, os.cpu_count() or 1),
                        help="runs at a time on local cores (default: min(2, cores))")
    parser.add_argument("--mpi", action="store_true",
                        help="run the variants on MPI workers: start as 'mpiexec -n N python -m mpi4py.futures "
                             "-m exudyn_twt compare --mpi ...' (needs mpi4py)")
    parser.add_argument("--reference", default=None,
                        help="one-way: a 'twt run' results folder (wheels.npz) to feed instead of this study's "
                             "coupled adaptive run")
    parser.add_argument("--vehicle", default="m1a1", help="vehicle name or TOML file (default: m1a1)")
    parser.add_argument("--course", default="profile4_like", help="course name or CSV (default: profile4_like)")
    parser.add_argument("--soil", default=None, help="soil name (default: the vehicle file's)")
    parser.add_argument("--settle-time", type=float, default=2.5,
                        help="damped settling phase of the coupled runs before t = 0 [s], >= 0 (default: 2.5)")
    parser.add_argument("--substeps", type=int, default=1,
                        help="one-way: linear sub-steps per recorded sample (default: 1)")
    parser.add_argument("--ensemble", type=int, default=None, metavar="N",
                        help=f"members per model, >= 1 (default: {DEFAULT_ENSEMBLE}; 1 with --reference): member k "
                             "of every coupled run starts k x --perturbation further on the course, member k of a "
                             "one-way model is fed member k's reference run; ratios are stated with their spread "
                             "and a conclusion is drawn only where the difference exceeds it; 1: one run per model "
                             "(no conclusions)")
    parser.add_argument("--perturbation", type=float, default=DEFAULT_PERTURBATION, metavar="DX",
                        help=f"start-position step between two members [m], > 0 (default: {DEFAULT_PERTURBATION:g})")
    parser.add_argument("--out", default="twt-compare",
                        help="results folder; one with an earlier study's results is refused unless --overwrite "
                             "(default: twt-compare)")
    parser.add_argument("--overwrite", action="store_true", help="replace the earlier study's results in --out")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")


def main(args: argparse.Namespace) -> int:
    """``twt compare``: run, print the table; 0 if every run completed, else 1."""
    res = compare(args.out, mode=args.mode, window=args.window, duration=args.duration, variants=args.variants,
                  processes=args.processes, use_mpi=args.mpi, reference=args.reference, vehicle=args.vehicle,
                  course=args.course, soil=args.soil, substeps=args.substeps, settle_time=args.settle_time,
                  ensemble=args.ensemble, perturbation=args.perturbation, overwrite=args.overwrite,
                  progress=not args.quiet)
    rows = res["rows"]
    print(format_table(rows))
    members = res["ensemble"]
    if members > 1:
        print(f"\nratios to the adaptive reference over {members} members:")
        print(format_ratios(res["ratios"]))
    print()
    print(format_conclusions(res["conclusions"], members))
    study = res["results"]
    print(f"study wall time {study.wall_time:.1f} s on {'MPI workers' if args.mpi else f'{args.processes} process(es)'}"
          f"; results in {args.out}/")
    failed = [r for r in study if not r.ok]
    for r in failed:
        print(f"twt: error: compare: {r.name} failed: {r.error}", flush=True)
    return 1 if failed else 0
