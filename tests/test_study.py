"""Studies (issue 9, items 1 and 2): variant specs checked before any run, overrides that
reach the model, the table's numbers on known series, the parallel path (2 processes,
tiny coupled runs), one-way mode on a short recorded window, MPI, and ``twt compare``'s
bad-input errors and its refusal to overwrite."""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from exudyn_twt.app import cli
from exudyn_twt.studies.compare import compare
from exudyn_twt.studies.study import (
    Study, StudyResults, Variant, VariantResult, band_mean_square, mpi_available, pitch_band_mean_square,
    series_metrics, validate_variant,
)
from conftest import kernel_interrupt

ROOT = Path(__file__).resolve().parents[1]
PITCH = 0.19
TINY = dict(duration=0.3, settle_time=0.2)       # coupled runs of 0.3 s after 0.2 s settling (~1 s each)


# ---------------------------------------------------------------------------
# spec validation
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, words", [
    (dict(track="rubber"), ["'rubber'", "track model"]),
    (dict(ea_factor=-1.0), ["ea_factor", "-1.0"]),
    (dict(ea_factor=0.0), ["ea_factor"]),
    (dict(soil="moon dust"), ["moon dust"]),
    (dict(soil="snow"), ["snow", "cannot carry"]),            # the run's own check, before any run
    (dict(mode="two-way"), ["two-way"]),
    (dict(track="fixed", elements=40), ["elements", "band"]),
    (dict(track="band", adaptive=True), ["adaptive"]),
    (dict(pin_stiffness=-5.0), ["pin_stiffness"]),
    (dict(course="no_such_course"), ["no_such_course"]),
    (dict(drive="cruise"), ["cruise"]),
    (dict(mode="one-way"), ["wheel_motion"]),
    (dict(window=(1.0, 2.0)), ["window"]),
    (dict(overrides={"track.EA": -3.0}), ["track.EA"]),
])
def test_bad_variant_spec_is_a_value_error_naming_it(kwargs, words, tmp_path):
    v = Variant("v1", **kwargs)
    with pytest.raises(ValueError) as exc:
        validate_variant(v)
    for w in words:
        assert w in str(exc.value), str(exc.value)
    assert "'v1'" in str(exc.value)
    # a study with it fails before anything is written
    with pytest.raises(ValueError):
        Study([Variant("ok"), v])
    assert list(tmp_path.iterdir()) == []


def test_study_level_checks(tmp_path):
    with pytest.raises(ValueError, match="unique"):
        Study([Variant("a"), Variant("a", track="band")])
    with pytest.raises(ValueError, match="neither a coupled variant"):
        Study([Variant("ow", mode="one-way", wheel_motion=str(tmp_path / "missing"))])
    with pytest.raises(ValueError, match="starts after"):
        Study([Variant("a"), Variant("ow", mode="one-way", wheel_motion="a", window=(5.0, 6.0))], duration=1.0)
    with pytest.raises(ValueError, match="name"):
        validate_variant(Variant("../escape"))
    with pytest.raises(ValueError, match="time steps"):
        Study([Variant("a")], duration=1e308)


# ---------------------------------------------------------------------------
# the table's numbers on known series
# ---------------------------------------------------------------------------

def test_band_mean_square_of_a_tone_is_half_its_amplitude_squared():
    t = np.arange(0.0, 5.0, 0.004)
    y = 2.0 + 3.0 * np.sin(2 * np.pi * 30.0 * t) + 5.0 * np.sin(2 * np.pi * 7.0 * t)
    # Parseval with the Hann window's power: exact to round-off for a tone on a bin
    # well inside the band; the 7 Hz tone and the mean are outside it
    assert band_mean_square(t, y, 25.5, 34.5) == pytest.approx(4.5, rel=1e-6)
    assert band_mean_square(t, y, 5.0, 9.0) == pytest.approx(12.5, rel=1e-6)
    assert band_mean_square(t, y, 40.0, 60.0) < 1e-6


def test_pitch_band_follows_the_speed():
    dt = 0.004
    t = np.arange(0.0, 5.0, dt)
    v = 4.0 + 0.367 * t                           # the course's acceleration
    phase = 2 * np.pi * np.cumsum(v / PITCH) * dt
    y = 2.0 * np.sin(phase) + np.sin(2 * np.pi * 3.0 * t)
    # a tone at v(t)/pitch of amplitude 2: mean square 2; in 1 s blocks the frequency
    # drifts by <= 9 % within a block, inside the +-15 % band: 1 % tolerance for leakage
    assert pitch_band_mean_square(t, y, v, PITCH) == pytest.approx(2.0, rel=0.01)
    # at a constant speed a tone off the pitch frequency (x 1.5) is not counted
    vc = np.full(t.size, 6.0)
    off = np.sin(2 * np.pi * 1.5 * 6.0 / PITCH * t)
    assert pitch_band_mean_square(t, off, vc, PITCH) < 1e-4
    # nearly at rest: no block left
    assert math.isnan(pitch_band_mean_square(t, y, np.full(t.size, 0.01), PITCH))


def test_series_metrics_and_reference_ratios(tmp_path):
    t = np.arange(0.0, 4.0, 0.004)
    v = np.full(t.size, 5.7)                       # v / pitch = 30 Hz
    f_ref = 1e5 + 2e4 * np.sin(2 * np.pi * 30.0 * t)
    f_var = 1e5 + 1e4 * np.sin(2 * np.pi * 30.0 * t)
    m = series_metrics(t, f_ref, v, PITCH, window=(1.0, 3.0))
    assert m["t_start"] == pytest.approx(1.0) and m["t_end"] == pytest.approx(3.0)
    # the 4 ms samples come within 0.04 % of a crest in the 60 periods of the window
    assert m["peak"] == pytest.approx(1.2e5, rel=1e-3)
    assert m["rms"] == pytest.approx(math.sqrt(1e10 + 2e8), rel=1e-3)
    assert m["fluctuation_rms"] == pytest.approx(2e4 / math.sqrt(2), rel=1e-3)
    assert m["pitch_band_energy"] == pytest.approx(2e8, rel=1e-3)
    assert m["pitch_frequency"] == pytest.approx(30.0)

    def vr(name, f):
        return VariantResult(Variant(name), "ok", None, 1.0, t, f, v, {}, os.getpid(), "here")

    res = StudyResults({"ref": vr("ref", f_ref), "half": vr("half", f_var)}, PITCH)
    rows = {r["variant"]: r for r in res.table(window=(1.0, 3.0), reference="ref")}
    assert rows["ref"]["peak_ratio"] == 1.0
    assert rows["half"]["peak_ratio"] == pytest.approx(1.1e5 / 1.2e5, rel=1e-3)
    assert rows["half"]["energy_ratio"] == pytest.approx(0.25, rel=1e-3)
    # drawn together
    png = tmp_path / "forces.png"
    assert res.plot_forces(png, reference="ref", window=(1.0, 3.0)) == png and png.stat().st_size > 5000
    assert res.plot_spectra(tmp_path / "spectra.png").stat().st_size > 5000
    z = np.load(res.save_series(tmp_path / "series.npz"))
    np.testing.assert_array_equal(z["half__force"], f_var)


# ---------------------------------------------------------------------------
# the parallel path: tiny coupled runs on 2 processes, then one-way from one of them
# ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / "tiny"
    study = Study([
        Variant("ref"),
        Variant("soft_band", track="band", elements=40, ea_factor=2.0, bending_stiffness=100.0, soil="dry sand"),
        Variant("ow_fixed", track="fixed", mode="one-way", wheel_motion="ref", window=(0.0, 0.3),
                pin_stiffness=1234.0),
        Variant("ow_ref", mode="one-way", wheel_motion="ref", window=(0.0, 0.3)),
    ], **TINY)
    return study, study.run(out, processes=2), out


def test_parallel_study_runs_in_worker_processes(tiny_study):
    study, res, out = tiny_study
    assert [r.status for r in res] == ["ok"] * 4, [r.error for r in res]
    # stage 1 (two coupled runs) ran in the Pool's processes, not in this one
    assert res["ref"].pid != os.getpid() and res["soft_band"].pid != os.getpid()
    assert res["ref"].pid != res["soft_band"].pid
    assert all(0.0 < r.cpu_time < 10 * r.wall_time + 1.0 for r in res)     # measured in the worker
    assert (out / "study.json").is_file() and (out / "series.npz").is_file()
    assert (out / "ref" / "timeseries.csv").is_file() and (out / "ref" / "wheels.npz").is_file()
    summary = json.loads((out / "study.json").read_text())
    assert summary["variants"]["soft_band"]["status"] == "ok"


def test_overrides_reach_the_model(tiny_study):
    _, res, _ = tiny_study
    ref, band, ow = res["ref"].info, res["soft_band"].info, res["ow_fixed"].info
    assert (ref["elements"], ref["adaptive"], ref["EA"], ref["soil"]) == (24, True, 8.0e7, "LETE sand")
    assert (band["elements"], band["adaptive"], band["pitch"]) == (40, False, None)
    assert band["EA"] == pytest.approx(2.0 * 8.0e7) and band["bending_stiffness"] == 100.0
    assert band["soil"].lower() == "dry sand"
    assert (ow["adaptive"], ow["pin_stiffness"]) == (False, 1234.0)
    # a different track and soil give a different force history
    assert not np.allclose(res["soft_band"].force, res["ref"].force)


def test_coupled_series_is_the_runs_timeseries(tiny_study):
    _, res, out = tiny_study
    from exudyn_twt.runs.run import read_timeseries
    d = read_timeseries(out / "ref" / "timeseries.csv")
    r = res["ref"]
    np.testing.assert_array_equal(r.t, d["t"])
    np.testing.assert_array_equal(r.force, d["Fz_station4"])
    assert r.t[-1] == pytest.approx(TINY["duration"])


def test_one_way_variant_equals_a_direct_one_way_solve(tiny_study):
    """The study's one-way result on the recorded window is the same as feeding that
    window to a fresh segment by hand (the independent path of vehicle_model.one_way)."""
    _, res, out = tiny_study
    from exudyn_twt.element.segment import TrackSegment
    from exudyn_twt.element.track import Wheel
    from exudyn_twt.vehicles.vehicle import load_vehicle
    from exudyn_twt.vehicles.vehicle_model import make_track, one_way
    from exudyn_twt.terramechanics.courses import get_course

    w = np.load(out / "ref" / "wheels.npz")
    sel = w["t"] <= 0.3 + 1e-9
    t, q, qd = w["t"][sel], w["q"][sel], w["qdot"][sel]
    veh = load_vehicle("m1a1").with_track(pin_stiffness=1234.0)
    tr, el, ad = make_track(veh, "fixed")
    # the fresh segment starts with the recorded run's track: its length and tension at t[0]
    L0 = float(w["segment_length"][0]) * (1 + float(w["segment_tension"][0]) / float(w["segment_EA"])) / (
        1 + float(w["segment_tension"][0]) / tr.EA)
    seg = TrackSegment([Wheel(veh.roadwheel.radius, veh.roadwheel.contact_stiffness)] * 7, tr, q[0],
                       soil=veh.soil.law, terrain=get_course("profile4_like"), elements=el, adaptive=ad,
                       length=L0, min_pitch_fraction=0.25)
    direct = one_way(seg, t, q, qdot_table=qd)
    keep = t >= t[0] + 0.2                                   # the study's start-up transient
    r = res["ow_fixed"]
    np.testing.assert_allclose(r.t, t[keep])
    np.testing.assert_allclose(r.force, direct.forces[keep, 3, 1], rtol=1e-12)
    np.testing.assert_allclose(r.speed, qd[keep, 3, 0])
    assert r.info["start"] == {"length": pytest.approx(L0, rel=1e-15)}


def test_one_way_replay_reproduces_the_recorded_run(tiny_study):
    """A one-way replay of the recorded wheel motion with the recorded run's track starts
    with that run's track length and tension, so it gives the run's wheel loads: the mean
    4th-wheel force within 3 % of the coupled run's at every sample (measured 1.4-1.5 %
    low: the two solve the same quasi-static segment on the same wheel states but not
    with the same pins: a fresh adaptive mesh places its pins at t[0] from the rear wheel,
    the run's mesh carries its history, and the centre-wheel load swings by 24 % over one
    pitch (docs/sweeps.md); the shear history starts at zero too). A segment given the
    adjuster preload on the chord instead was 21 % high at rest."""
    _, res, _ = tiny_study
    ref, ow = res["ref"], res["ow_ref"]
    sel = (ref.t >= ow.t[0] - 1e-9) & (ref.t <= ow.t[-1] + 1e-9)
    np.testing.assert_allclose(ow.t, ref.t[sel])
    np.testing.assert_allclose(ow.force, ref.force[sel], rtol=0.03)


def test_one_way_start_length():
    from exudyn_twt.vehicles.vehicle_model import one_way_start_length
    assert one_way_start_length(4.5, 8e4, 8e7, 8e7) == 4.5
    # 10 x EA: the same stretched length 4.5 (1 + 1e-3) under the same tension
    L = one_way_start_length(4.5, 8e4, 8e7, 8e8)
    assert L * (1 + 8e4 / 8e8) == pytest.approx(4.5 * (1 + 1e-3), rel=1e-15)
    with pytest.raises(ValueError, match="EA"):
        one_way_start_length(4.5, 8e4, 8e7, -1.0)


def test_study_refuses_a_folder_with_earlier_results(tiny_study):
    study, _, out = tiny_study
    before = (out / "study.json").read_text()
    with pytest.raises(ValueError, match="earlier study"):
        study.run(out)
    assert (out / "study.json").read_text() == before


def test_one_way_window_from_an_external_recording(tiny_study, tmp_path):
    """One-way variants fed a recorded window from a results folder, serially; a window
    outside the recording is a failed variant with the reason (the study completes)."""
    _, _, out = tiny_study
    src = tmp_path / "recorded"
    src.mkdir()
    shutil.copy(out / "ref" / "wheels.npz", src / "wheels.npz")
    study = Study([Variant("a", mode="one-way", wheel_motion=str(src), window=(0.05, 0.3)),
                   Variant("b", track="band", mode="one-way", wheel_motion=str(src / "wheels.npz"),
                           window=(0.05, 0.3)),
                   Variant("late", mode="one-way", wheel_motion=str(src), window=(5.0, 6.0))])
    res = study.run(tmp_path / "ow", processes=1)
    assert res["a"].ok and res["b"].ok
    assert res["a"].t[0] == pytest.approx(0.25, abs=0.005) and res["a"].t[-1] == pytest.approx(0.3)
    assert res["a"].pid == os.getpid()                       # serial: in this process
    assert not np.allclose(res["a"].force, res["b"].force)
    assert res["late"].status == "failed" and "window" in res["late"].error


# ---------------------------------------------------------------------------
# MPI
# ---------------------------------------------------------------------------

_MPI_OK, _MPI_WHY = mpi_available()


@pytest.mark.skipif(not _MPI_OK or shutil.which("mpiexec") is None,
                    reason=f"mpi4py or mpiexec not installed ({_MPI_WHY or 'no mpiexec on PATH'}); "
                           "pip install mpi4py mpich")
def test_mpi_study_under_mpiexec(tiny_study, tmp_path):
    _, res, out = tiny_study
    script = tmp_path / "mpi_study.py"
    script.write_text(textwrap.dedent(f"""
        import json, os
        from exudyn_twt.studies.study import Study, Variant
        st = Study([Variant("a", mode="one-way", wheel_motion={str(out / 'ref')!r}, window=(0.0, 0.3)),
                    Variant("b", track="stiff", mode="one-way", wheel_motion={str(out / 'ref')!r},
                            window=(0.0, 0.3))])
        r = st.run({str(tmp_path / 'mpi_out')!r}, use_mpi=True)
        json.dump({{"main": os.getpid(), "pids": [x.pid for x in r], "status": [x.status for x in r],
                   "ranks": [x.mpi_rank for x in r],
                   "force": [x.force.tolist() for x in r]}}, open({str(tmp_path / 'mpi.json')!r}, "w"))
    """))
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    p = subprocess.run(["mpiexec", "-n", "2", sys.executable, "-m", "mpi4py.futures", str(script)],
                       cwd=ROOT, env=env, capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stdout + p.stderr
    got = json.loads((tmp_path / "mpi.json").read_text())
    assert got["status"] == ["ok", "ok"]
    assert all(pid != got["main"] for pid in got["pids"])     # ran on the MPI worker (rank 1 of 2)
    assert got["ranks"] == [1, 1]
    # the same numbers as a serial run of the same one-way variant
    serial = Study([Variant("a", mode="one-way", wheel_motion=str(out / "ref"), window=(0.0, 0.3))])
    s = serial.run(tmp_path / "serial")
    np.testing.assert_allclose(got["force"][0], s["a"].force, rtol=1e-12)


# ---------------------------------------------------------------------------
# twt compare
# ---------------------------------------------------------------------------

def _err_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("twt: error: "), err
    return lines[0]


@pytest.mark.parametrize("args, word", [
    (["--window", "5", "1"], "--window"),
    (["--window", "10", "40"], "--window"),
    (["--duration", "-1"], "--duration"),
    (["--variants", "rubber"], "rubber"),
    (["--processes", "0"], "--processes"),
    (["--substeps", "0"], "--substeps"),
    (["--reference", "/no/such/folder"], "--reference"),
    (["--soil", "moon dust"], "moon dust"),
    (["--mode", "sideways"], "--mode"),
    (["--duration", "1e308"], "time steps"),          # overflowed Exudyn's step count after writing (issue 15)
    (["--settle-time", "1e308"], "time steps"),
])
def test_compare_bad_input_exit_2_nothing_written(args, word, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert cli.main(["compare", "--out", str(out), "--quiet", *args]) == 2
    assert word in _err_line(capsys)
    assert not out.exists()


def test_compare_one_way_outputs_and_refusal(tiny_study, tmp_path, capsys):
    _, _, out = tiny_study
    dest = tmp_path / "cmp"
    res = compare(dest, mode="one-way", reference=out / "ref", duration=0.3, window=(0.0, 0.3), processes=1,
                  progress=False)
    rows = res["rows"]
    assert len(rows) == 8 and {r["status"] for r in rows} == {"ok"}
    assert {(r["range"], r["model"]) for r in rows} == {(g, m) for g in ("window", "course")
                                                        for m in ("adaptive", "band", "fixed", "stiff")}
    for name in ("fig19_band.png", "fig20_fixed.png", "fig21_stiff.png", "spectra_window.png",
                 "spectra_course.png", "table.csv", "table.json", "study.json", "series.npz"):
        assert (dest / name).is_file(), name
    ref = [r for r in rows if r["model"] == "adaptive"]
    assert all(r["peak_ratio"] == 1.0 for r in ref)
    # the table's numbers are the series' (recomputed from series.npz)
    z = np.load(dest / "series.npz")
    band = next(r for r in rows if r["range"] == "course" and r["model"] == "band")
    assert band["peak"] == pytest.approx(float(np.max(z["oneway_course_band__force"])))
    # a second run into the same folder is refused, the table untouched
    before = (dest / "table.csv").read_text()
    assert cli.main(["compare", "--mode", "one-way", "--reference", str(out / "ref"), "--duration", "0.3",
                     "--window", "0", "0.3", "--out", str(dest), "--quiet"]) == 2
    line = _err_line(capsys)
    assert "--overwrite" in line and "earlier study" in line
    assert (dest / "table.csv").read_text() == before


def test_package_main_can_be_imported_without_running():
    """MPI workers of ``mpiexec ... python -m mpi4py.futures -m exudyn_twt compare --mpi``
    import the main module: it must not run the command line when imported."""
    import importlib
    mod = importlib.import_module("exudyn_twt.__main__")
    assert callable(mod.main)


@pytest.mark.parametrize("stop", [KeyboardInterrupt, kernel_interrupt("commit_shear")])
def test_compare_interrupted_says_what_is_kept(tmp_path, capsys, monkeypatch, stop):
    from exudyn_twt.app import cli
    from exudyn_twt.studies import study as study_mod

    def interrupted(self, out, **kw):
        run_dir = Path(out) / "coupled_adaptive"
        run_dir.mkdir(parents=True)
        (run_dir / "timeseries.csv").write_text("t\n0\n")
        raise stop

    monkeypatch.setattr(study_mod.Study, "run", interrupted)
    out = tmp_path / "cmp"
    assert cli.main(["compare", "--mode", "coupled", "--duration", "0.3", "--window", "0", "0.3",
                     "--out", str(out), "--quiet"]) == cli.EXIT_INTERRUPTED
    err = capsys.readouterr().err
    assert "no table written" in err and "coupled_adaptive" in err
    assert (out / "coupled_adaptive" / "timeseries.csv").read_text() == "t\n0\n"
