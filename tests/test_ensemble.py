"""Ensembles and the numerics of what the main job reports (issue 17, items 5 and 6).

The reported features of a run on known series; the ensemble machinery on tiny coupled
runs (the perturbation reaches each member, members differ, a member is the plain run
with its x_start, the summary is numpy's on ensemble.csv, bad options are refused by
name before anything is written, a folder with results is refused); the spread rule and
``twt compare``'s conclusions on synthetic ratios; one tiny real ``twt compare`` with an
ensemble; the ground segment's Newton tolerance option.
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from exudyn_twt.app import cli
from exudyn_twt.runs.features import feature_peaks, reported_features, window_maxima
from exudyn_twt.runs.run import check_inputs, read_timeseries, run
from exudyn_twt.studies import compare as cmp
from exudyn_twt.studies.ensemble import (
    ENSEMBLE_FILES, ensemble, feature_statistics, member_offsets, spread_verdict, within_spread,
)
from exudyn_twt.studies.study import Variant, validate_variant
from exudyn_twt.support.errors import InputError

TINY = dict(duration=0.3, settle_time=0.2)       # 0.3 s after 0.2 s settling: about a second a run
COURSE = "random"                                 # rough from x = 0: a start 1e-4 m further meets other heights


def _err_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("twt: error: "), err
    return lines[0]


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# ---------------------------------------------------------------------------
# the reported features
# ---------------------------------------------------------------------------

def test_window_maxima_half_open_windows_and_the_last_closed():
    t = np.arange(0.0, 12.0 + 1e-9, 0.5)
    f = np.zeros(t.size)
    f[t == 5.0] = 7.0           # the first sample of the second window, not the first's
    f[t == 4.5] = 3.0
    f[t == 12.0] = 9.0          # the run's end: in the last window (10-12 s)
    w = window_maxima(t, f, 5.0)
    assert [(a, b) for a, b, _ in w] == [(0.0, 5.0), (5.0, 10.0), (10.0, 12.0)]
    assert [m for _, _, m in w] == [3.0, 7.0, 9.0]
    with pytest.raises(ValueError, match="width"):
        window_maxima(t, f, 0.0)


def test_feature_peaks_window_follows_the_segment_and_the_time_after():
    t = np.linspace(0.0, 10.0, 1001)
    x = 2.0 * t                               # 2 m/s
    f = np.where(np.abs(t - 6.2) < 1e-9, 5.0, 0.0) + np.where(np.abs(t - 3.0) < 1e-9, 2.0, 0.0)
    bump = SimpleNamespace(name="bump", start=8.0, end=9.0)          # on while 8 - 1 < x < 9 + 1: 3.5 .. 5 s
    out = feature_peaks(t, x, f, [bump], reach=1.0)
    assert out["bump"][0] == 0.0                                       # 3.0 s and 6.2 s are outside
    out = feature_peaks(t, x, f, [bump], reach=1.0, after={"bump": 1.5})
    assert out["bump"] == (5.0, pytest.approx(6.2))                   # 6.2 s is within 1.5 s after
    far = SimpleNamespace(name="far", start=100.0, end=101.0)
    assert all(math.isnan(v) for v in feature_peaks(t, x, f, [far], reach=1.0)["far"])


# ---------------------------------------------------------------------------
# statistics and the spread rule (synthetic numbers)
# ---------------------------------------------------------------------------

def test_feature_statistics_against_numpy_without_failed_members_or_nans():
    rows = [{"status": "ok", "max_sinkage": 1.0}, {"status": "ok", "max_sinkage": 2.5},
            {"status": "ok", "max_sinkage": 4.0}, {"status": "failed", "max_sinkage": 100.0},
            {"status": "ok", "max_sinkage": float("nan")}]
    s = feature_statistics(rows, ["max_sinkage"])[0]
    v = np.array([1.0, 2.5, 4.0])
    assert s["members"] == 3 and s["mean"] == pytest.approx(v.mean()) and s["unit"] == "m"
    assert s["std"] == pytest.approx(np.std(v, ddof=1)) and (s["min"], s["max"], s["range"]) == (1.0, 4.0, 3.0)
    one = feature_statistics([{"status": "ok", "final_speed": 1.0}], ["final_speed"])[0]
    assert one["members"] == 1 and math.isnan(one["std"]) and one["unit"] == "m/s"


@pytest.mark.parametrize("values, verdict", [
    ([0.85, 0.86, 0.87, 0.88], "lower"),          # mean 0.865, std 0.013: far below 1
    ([1.20, 1.21, 1.19, 1.20], "higher"),
    ([0.90, 1.10, 1.00, 1.05], "within"),          # mean 1.01, std 0.085
    ([0.95, 0.96, 0.97, 0.98], "lower"),           # 0.035 below 1 > 2 x 0.013
    ([0.97, 0.99, 1.00, 0.96], "within"),          # mean 0.98, std 0.018: 0.02 < 2 x 0.018
    ([0.5], "not judged"),                          # one run: no spread
    ([0.5, float("nan")], "not judged"),
])
def test_spread_verdict(values, verdict):
    v = spread_verdict(values)
    assert v["verdict"] == verdict
    ok = np.array([x for x in values if math.isfinite(x)])
    assert v["members"] == ok.size and v["mean"] == pytest.approx(ok.mean())
    if ok.size >= 2:
        assert v["std"] == pytest.approx(np.std(ok, ddof=1))
        assert v["difference"] == pytest.approx(ok.mean() - 1.0)


def test_within_spread():
    assert within_spread(1.0, 0.0, 0.5) is True and within_spread(1.01, 0.0, 0.5) is False
    assert within_spread(1.0, 0.0, float("nan")) is None


def _member_row(k, mode, rng, model, ratios, status="ok"):
    peak, rms, energy = ratios
    return {"member": k, "x_start": k * 1e-6, "mode": mode, "range": rng, "model": model, "status": status,
            "peak": 1e5 * peak, "rms": 5e4 * rms, "pitch_band_energy": 1e8 * energy,
            "peak_ratio": peak, "rms_ratio": rms, "energy_ratio": energy}


def test_compare_ratios_and_conclusions_on_synthetic_members():
    band = [(0.85, 0.90, 0.5), (0.86, 0.91, 0.6), (0.87, 0.89, 0.4), (0.88, 0.90, 0.5)]
    fixed = [(0.90, 0.80, 1.0), (1.10, 0.81, 1.1), (1.00, 0.79, 0.9), (1.05, 0.80, 1.0)]
    stiff = [(1.20, 1.0, 1.0), (1.21, 1.1, 1.0), (1.19, 0.9, 1.0), (9.99, 9.9, 9.9)]
    rows = []
    for k in range(4):
        # member 3's reference failed: its stiff ratios (9.99) must not count
        rows.append(_member_row(k, "coupled", "window", "adaptive", (1, 1, 1), "ok" if k < 3 else "failed"))
        rows.append(_member_row(k, "coupled", "window", "band", band[k]))
        rows.append(_member_row(k, "coupled", "window", "fixed", fixed[k]))
        rows.append(_member_row(k, "coupled", "window", "stiff", stiff[k]))
    ratios = {(r["model"], r["metric"]): r for r in cmp.ratio_statistics(rows)}
    assert len(ratios) == 9                                    # 3 models x 3 metrics, the reference left out
    assert ratios[("band", "peak")]["members"] == 3            # member 3's reference failed
    assert ratios[("band", "peak")]["ratio_mean"] == pytest.approx(np.mean([0.85, 0.86, 0.87]))
    assert ratios[("band", "peak")]["ratio_std"] == pytest.approx(np.std([0.85, 0.86, 0.87], ddof=1))
    assert ratios[("band", "peak")]["value_mean"] == pytest.approx(1e5 * np.mean([0.85, 0.86, 0.87]))
    assert ratios[("stiff", "peak")]["ratio_max"] == pytest.approx(1.21)
    assert ratios[("band", "peak")]["verdict"] == "lower"
    assert ratios[("fixed", "peak")]["verdict"] == "within"
    assert ratios[("fixed", "rms")]["verdict"] == "lower"
    assert ratios[("stiff", "peak")]["verdict"] == "higher"
    found = cmp.conclusions(list(ratios.values()))
    outcome = {(c["model"], c["metric"]): c["outcome"] for c in found}
    assert outcome[("band", "peak")] == "supports" and outcome[("band", "rms")] == "supports"
    assert outcome[("band", "pitch_band_energy")] == "supports"
    assert outcome[("fixed", "peak")] == "no conclusion"
    assert outcome[("fixed", "rms")] == "contradicts"          # lower, the paper says higher
    assert outcome[("stiff", "peak")] == "supports" and outcome[("stiff", "rms")] == "no conclusion"
    text = cmp.format_conclusions(found, 4)
    over = text.split("the fixed mesh over-predicts")[1].split("\n- ")[0]
    assert "contradicted: coupled window RMS 0.800 +- 0.0100" in over and "holds" not in over
    assert "no conclusion (within the spread): coupled window peak 1.000 +- 0.1000" in over
    assert "none drawn" in cmp.format_conclusions(found, 1)
    # one member: every ratio "not judged", no conclusion
    single = cmp.ratio_statistics([r for r in rows if r["member"] == 0])
    assert {r["verdict"] for r in single} == {"not judged"}
    assert {c["outcome"] for c in cmp.conclusions(single)} == {"no conclusion"}


# ---------------------------------------------------------------------------
# the ensemble machinery on tiny runs
# ---------------------------------------------------------------------------

def test_member_offsets_are_reproducible_decimal_steps():
    assert list(member_offsets(8, 1e-6)) == [0.0, 1e-6, 2e-6, 3e-6, 4e-6, 5e-6, 6e-6, 7e-6]


@pytest.fixture(scope="module")
def tiny_ensemble(tmp_path_factory):
    out = tmp_path_factory.mktemp("ensemble") / "ens"
    res = ensemble(out, size=3, perturbation=1e-4, course=COURSE, segment_tolerance=1e-8, processes=2,
                   progress=False, **TINY)
    return res, out


def test_ensemble_members_are_perturbed_and_differ(tiny_ensemble):
    res, out = tiny_ensemble
    rows = _rows(out / "ensemble.csv")
    assert [r["member"] for r in rows] == ["member_00", "member_01", "member_02"]
    assert [float(r["x_start"]) for r in rows] == [0.0, 1e-4, 2e-4]
    assert {r["status"] for r in rows} == {"ok"}
    d = [read_timeseries(out / r["member"] / "timeseries.csv") for r in rows]
    for k in (1, 2):       # the start moved by k x 1e-4 m (the settling on the rough course adds < 1 %)
        assert d[k]["hull_x"][0] - d[0]["hull_x"][0] == pytest.approx(k * 1e-4, rel=0.01)
        assert not np.array_equal(d[k]["Fz_station4"], d[0]["Fz_station4"])
    for r in rows:                                          # the tolerance reached every member's segment
        s = json.loads((out / r["member"] / "summary.json").read_text())
        assert s["internal_tolerance"] == 1e-8
    for name in ENSEMBLE_FILES + ("study.json", "series.npz"):
        assert (out / name).is_file(), name
    js = json.loads((out / "ensemble.json").read_text())
    assert js["settings"]["offsets"] == [0.0, 1e-4, 2e-4] and js["settings"]["segment_tolerance"] == 1e-8


def test_ensemble_summary_is_numpy_on_the_csv(tiny_ensemble):
    res, out = tiny_ensemble
    rows = _rows(out / "ensemble.csv")
    summary = {r["feature"]: r for r in _rows(out / "ensemble_summary.csv")}
    assert {"final_speed", "wheel4_max_0_0.3s", "wheel4_peak", "wheel4_rms_fluctuation", "max_pressure",
            "max_sinkage"} <= set(summary)
    for key in ("final_speed", "wheel4_peak", "wheel4_rms_fluctuation", "max_pressure", "max_sinkage"):
        v = np.array([float(r[key]) for r in rows])
        s = summary[key]
        assert int(s["members"]) == 3
        assert float(s["mean"]) == pytest.approx(np.mean(v), rel=1e-12)
        assert float(s["std"]) == pytest.approx(np.std(v, ddof=1), rel=1e-9, abs=1e-12)
        assert (float(s["min"]), float(s["max"])) == (np.min(v), np.max(v))
    # each member's features are the run's own, recomputed from its timeseries.csv
    d = read_timeseries(out / "member_01" / "timeseries.csv")
    assert float(rows[1]["wheel4_peak"]) == pytest.approx(reported_features(d, course=COURSE)["wheel4_peak"])
    assert float(rows[1]["wheel4_peak"]) == pytest.approx(float(np.max(d["Fz_station4"])))


def test_an_ensemble_member_is_the_plain_run_at_its_x_start(tiny_ensemble, tmp_path):
    res, out = tiny_ensemble
    run(course=COURSE, x_start=2e-4, segment_tolerance=1e-8, out=tmp_path, gif=False, figures=False,
        progress=False, paper_snapshots=False, **TINY)
    assert (tmp_path / "timeseries.csv").read_bytes() == (out / "member_02" / "timeseries.csv").read_bytes()


def test_ensemble_refuses_a_folder_with_results(tiny_ensemble, capsys):
    res, out = tiny_ensemble
    before = (out / "ensemble.csv").read_text()
    assert cli.main(["ensemble", "--size", "3", "--perturbation", "1e-4", "--course", COURSE, "--duration", "0.3",
                     "--settle-time", "0.2", "--out", str(out), "--quiet"]) == 2
    line = _err_line(capsys)
    assert "--overwrite" in line and "ensemble.csv" in line
    assert (out / "ensemble.csv").read_text() == before


def test_ensemble_overwrite_replaces_its_results_and_keeps_other_files(tmp_path, capsys):
    out = tmp_path / "ens"
    args = ["ensemble", "--size", "2", "--perturbation", "1e-4", "--course", COURSE, "--duration", "0.2",
            "--settle-time", "0.1", "--processes", "1", "--out", str(out), "--quiet"]
    assert cli.main(args) == 0
    (out / "notes.txt").write_text("mine")
    first = (out / "ensemble.csv").read_text()
    assert cli.main(args + ["--overwrite"]) == 0
    assert (out / "notes.txt").read_text() == "mine"
    again = _rows(out / "ensemble.csv")
    assert [r["member"] for r in again] == ["member_00", "member_01"]
    # the same runs again: the same features (the wall times differ)
    assert [r["wheel4_peak"] for r in again] == [r["wheel4_peak"] for r in _rows_text(first)]
    assert "max_sinkage" in capsys.readouterr().out


def _rows_text(text: str) -> list[dict]:
    return list(csv.DictReader(text.splitlines()))


@pytest.mark.parametrize("args, word", [
    (["--size", "1"], "--size"),
    (["--size", "0"], "--size"),
    (["--perturbation", "0"], "--perturbation"),
    (["--perturbation", "nan"], "--perturbation"),
    (["--processes", "0"], "--processes"),
    (["--segment-tolerance", "0"], "--segment-tolerance"),
    (["--segment-tolerance", "1"], "--segment-tolerance"),
    (["--duration", "-1"], "--duration"),
    (["--step", "0"], "--step"),
    (["--settle-time", "-1"], "--settle-time"),
    (["--duration", "1e308"], "time steps"),
    (["--x-start", "inf"], "--x-start"),
    (["--soil", "moon dust"], "moon dust"),
    (["--course", "no_such_course"], "no_such_course"),
    (["--track", "rubber"], "--track"),
])
def test_ensemble_bad_input_exit_2_nothing_written(args, word, tmp_path, capsys):
    out = tmp_path / "ens"
    assert cli.main(["ensemble", "--out", str(out), "--quiet", *args]) == 2
    line = _err_line(capsys)
    assert word in line and "member_00" not in line
    assert not out.exists()


# ---------------------------------------------------------------------------
# twt compare with an ensemble
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("args, word", [
    (["--ensemble", "0"], "--ensemble"),
    (["--ensemble", "2", "--perturbation", "0"], "--perturbation"),
    (["--ensemble", "2", "--reference", "."], "--reference"),       # one recorded run: no ensemble
])
def test_compare_bad_ensemble_options_exit_2_nothing_written(args, word, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert cli.main(["compare", "--out", str(out), "--quiet", *args]) == 2
    assert word in _err_line(capsys)
    assert not out.exists()


def test_compare_with_an_ensemble_states_ratio_spreads(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert cli.main(["compare", "--variants", "band", "--ensemble", "2", "--perturbation", "1e-4",
                     "--course", COURSE, "--duration", "0.3", "--window", "0", "0.3", "--settle-time", "0.2",
                     "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "ratios to the adaptive reference over 2 members" in text and "conclusions" in text
    members = _rows(out / "members.csv")
    assert len(members) == 2 * 2 * 2 * 2                      # members x modes x ranges x models
    assert {float(r["x_start"]) for r in members if r["mode"] == "coupled"} == {0.0, 1e-4}
    table = _rows(out / "table.csv")                          # member 0 alone, as without an ensemble
    assert len(table) == 8 and "member" not in table[0]
    ratios = _rows(out / "ratios.csv")
    assert len(ratios) == 2 * 2 * 3                           # modes x ranges x metrics of the band
    for r in ratios:
        col = dict(cmp.METRICS)[r["metric"]]
        v = np.array([float(m[col]) for m in members
                      if (m["mode"], m["range"], m["model"]) == (r["mode"], r["range"], "band")])
        assert v.size == 2 and r["verdict"] == spread_verdict(v)["verdict"]
        if r["metric"] == "pitch_band_energy":      # nearly at rest: no pitch-passage band, no ratio
            assert np.all(np.isnan(v)) and int(r["members"]) == 0 and r["verdict"] == "not judged"
            continue
        assert int(r["members"]) == 2 and float(r["ratio_mean"]) == pytest.approx(v.mean())
        assert float(r["ratio_std"]) == pytest.approx(np.std(v, ddof=1), abs=1e-12)
    for name in ("ratios.png", "ratios.json", "conclusions.txt", "fig19_band.png", "study.json"):
        assert (out / name).is_file(), name
    assert (out / "coupled_band_m01" / "timeseries.csv").is_file()


# ---------------------------------------------------------------------------
# the ground segment's Newton tolerance
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("value", [0.0, 1.0, -1e-8, float("nan"), "tight"])
def test_segment_tolerance_refused_by_name(value, tmp_path):
    with pytest.raises(InputError, match="--segment-tolerance"):
        check_inputs(segment_tolerance=value, out=tmp_path / "r")
    with pytest.raises(ValueError, match="segment_tolerance"):
        validate_variant(Variant("v", segment_tolerance=value))
    assert not (tmp_path / "r").exists()


def test_segment_tolerance_cli_and_variant_checks(tmp_path, capsys):
    out = tmp_path / "r"
    assert cli.main(["run", "--segment-tolerance", "2", "--out", str(out), "--quiet"]) == 2
    assert "--segment-tolerance" in _err_line(capsys) and not out.exists()
    assert check_inputs(segment_tolerance=1e-8, out=out).segment_tolerance == 1e-8
    assert check_inputs(out=out).segment_tolerance is None
    with pytest.raises(ValueError, match="x_start is for coupled"):
        validate_variant(Variant("ow", mode="one-way", wheel_motion="ref", x_start=1e-6))


# ---------------------------------------------------------------------------
# benchmarks/convergence_table.py's verdicts (synthetic rows)
# ---------------------------------------------------------------------------

def _load_convergence_table():
    import importlib.util
    import sys
    name = "convergence_table"
    if name not in sys.modules:
        path = Path(__file__).resolve().parent.parent / "benchmarks" / "convergence_table.py"
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


def test_convergence_table_verdicts_on_synthetic_runs():
    ct = _load_convergence_table()
    rows = []
    for h in (2e-3, 1e-3, 5e-4, 2.5e-4):
        for tol in ((1e-10, 1e-8) if h > 3e-4 else (1e-10,)):
            rows.append({"step": h, "tolerance": tol,
                         "final_speed": 11.0 + 80.0 * h + (0.001 if tol == 1e-8 else 0.0),   # first order in h
                         "max_sinkage": 0.19 + (1e-5 if h == 1e-3 else 0.0)})              # within its spread
    ens = {"final_speed": {"mean": 11.16, "std": 0.002, "members": 8, "resolved": True},
           "max_sinkage": {"mean": 0.19, "std": 1e-4, "members": 8, "resolved": True}}
    assert ct.observed_order(rows, "final_speed") == pytest.approx(1.0)
    tol, step = ct.effects(rows, "final_speed", ens["final_speed"])
    assert [lab for lab, _, _ in tol] == ["2 ms", "1 ms", "0.5 ms"] and all(ok for _, _, ok in tol)
    assert [d for _, d, _ in step] == pytest.approx([-0.08, -0.12, -0.14])
    assert not any(ok for _, _, ok in step)
    text = ct.markdown(rows, ens)
    speed = next(ln for ln in text.splitlines() if ln.startswith("| final_speed"))
    sink = next(ln for ln in text.splitlines() if ln.startswith("| max_sinkage"))
    assert speed.endswith("| the step changes it beyond the spread |") and "| 1.0 |" in speed
    assert sink.endswith("| converged up to chaos |")
