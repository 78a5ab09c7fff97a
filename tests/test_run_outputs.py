"""What `twt run` writes says what happened (issue 15): the summary's times and lines,
timeseries.csv's units, Ctrl-C while the outputs are written."""
from __future__ import annotations

import csv
import json
import os
import signal

import pytest

from exudyn_twt.app import cli
from exudyn_twt.runs import run as run_module


@pytest.fixture
def sigint_default():
    """Python's own SIGINT handler for the test (a background CI job may inherit SIGINT ignored)."""
    outer = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, outer)


def _ctrl_c(times: int = 1) -> None:
    """What Ctrl-C does: SIGINT to this process (the run's handler counts it)."""
    for _ in range(times):
        os.kill(os.getpid(), signal.SIGINT)


def _partial_files(out):
    return sorted(p.name for p in out.iterdir() if ".partial" in p.name)


# ---------------------------------------------------------------------------
# a short run: the summary, the CSV
# ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """0.1 s after 0.02 s of settling, a row at every step (--sample-interval 1e-300 hung the
    run: the next sample time was advanced in steps of the interval)."""
    out = tmp_path_factory.mktemp("tiny") / "run"
    code = cli.main(["run", "--out", str(out), "--duration", "0.1", "--settle-time", "0.02",
                     "--sample-interval", "1e-300", "--no-gif", "--quiet"])
    with open(out / "timeseries.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    return code, out, json.loads((out / "summary.json").read_text()), (out / "summary.txt").read_text(), rows


def test_the_real_time_factor_is_the_simulations_own(tiny_run):
    code, _, s, _, _ = tiny_run
    assert code == 0 and s["status"] == "ok"
    # the solve's wall time and the model build are separate fields; the factor is the
    # simulation's (it was (build + solve) / simulated time: 57 for a 1 s run)
    assert s["integrated_time"] == pytest.approx(0.12, abs=1e-9)          # settling included
    assert s["real_time_factor"] == pytest.approx(s["simulation_wall_time"] / s["integrated_time"], rel=1e-12)
    assert s["wall_time"] == pytest.approx(s["build_time"] + s["simulation_wall_time"] + s["outputs_time"],
                                           rel=1e-12)
    assert min(s["build_time"], s["simulation_wall_time"], s["outputs_time"]) > 0.0


def test_the_summary_text_reads_as_what_happened(tiny_run):
    _, _, s, text, _ = tiny_run
    lines = {ln[:25].strip(): ln[25:] for ln in text.split("\n\nall values:")[0].splitlines()}
    wall = lines["wall time"]
    assert f"model build {s['build_time']:.1f} s" in wall and f"simulation {s['simulation_wall_time']:.1f} s" in wall
    rtf = lines["real-time factor"]
    assert rtf.startswith(f"{s['real_time_factor']:.2f} = simulation wall time / simulated time")
    assert "settling included" in rtf and "below 1: faster than real time" in rtf
    # a pass reads as a pass (it read "worst committed residual 1.40e-07 (tolerance 1e-10 ...")
    assert lines["internal solves"].startswith("every solve converged: worst committed residual")


def test_timeseries_header_names_the_units_and_time_starts_at_0(tiny_run):
    _, out, s, _, rows = tiny_run
    assert rows[0] == run_module.CSV_COLUMNS
    assert rows[0][:5] == ["t_s", "hull_x_m", "hull_z_m", "pitch_rad", "speed_m_s"]
    assert "Fz_station4_N" in rows[0] and "max_pressure_Pa" in rows[0] and "sprocket_torque_N_m" in rows[0]
    assert rows[1][0] == "0"
    # a row at every 2 ms step from t = 0 to 0.1 s
    assert len(rows) - 1 == s["samples"] == 51
    d = run_module.read_timeseries(out / "timeseries.csv")      # the names the package uses
    assert list(d) == run_module.SAMPLE_COLUMNS and d["t"][-1] == pytest.approx(0.1)


def test_a_row_time_is_never_minus_0():
    # the run's time after the settling is a difference of sums of steps: -1e-13 s at t = 0
    assert f"{run_module._row_time(-1e-13):.9g}" == "0"
    assert run_module._row_time(0.0123456789012) == 0.012345679


def test_the_tension_line_explains_the_compression():
    base = {"tension_min": -50.7e3, "pin_stiffness": 4000.0, "bending_stiffness": None}
    note = run_module._tension_note(base)
    assert "compression" in note and "4000 N m/rad" in note and "theory.md Sec. 13" in note
    band = run_module._tension_note({**base, "pin_stiffness": None, "bending_stiffness": 53.34})
    assert "compression" in band and "53.34 N m^2" in band
    assert run_module._tension_note({**base, "tension_min": 1e3}) == ""


# ---------------------------------------------------------------------------
# Ctrl-C while the outputs are written
# ---------------------------------------------------------------------------

def _summary(out):
    return json.loads((out / "summary.json").read_text())


def test_ctrl_c_while_the_figures_are_drawn_stops_and_says_so(tmp_path, capsys, monkeypatch, sigint_default):
    # at 8 s into the default run (the figures) Ctrl-C was ignored and the run said "ok";
    # three presses here: a third no longer raises in the middle of a figure
    drawn = run_module._figures

    def figures_pressed(*a, **kw):
        _ctrl_c(3)
        return drawn(*a, **kw)

    monkeypatch.setattr(run_module, "_figures", figures_pressed)
    out = tmp_path / "r"
    assert cli.main(["run", "--out", str(out), "--duration", "0.4", "--settle-time", "0.02", "--quiet"]) == 130
    s = _summary(out)
    assert s["status"] == "interrupted" and "while the outputs were written" in s["error"]
    assert s["outputs_skipped"] == ["track.gif"]
    assert not (out / "track.gif").exists() and _partial_files(out) == []
    for name in run_module.FIGURE_FILES:              # the figure being drawn is finished
        assert (out / name).stat().st_size > 0, name
    text = (out / "summary.txt").read_text()
    assert "status                   interrupted" in text and "not written (Ctrl-C)     track.gif" in text
    err = capsys.readouterr().err
    assert "twt: interrupted by the user (Ctrl-C) while the outputs were written" in err and "Traceback" not in err


def test_ctrl_c_while_the_gif_is_written_leaves_no_gif(tmp_path, monkeypatch, sigint_default):
    # at 9 s it said "track.gif skipped" and left an 8-frame track.gif
    written = run_module._gif
    seen = []

    def gif_pressed(out, model, frames, progress=None):
        def frame_done(i, total):
            seen.append(i)
            if i == 1:
                _ctrl_c()
            progress(i, total)
        return written(out, model, frames, progress=frame_done)

    monkeypatch.setattr(run_module, "_gif", gif_pressed)
    out = tmp_path / "r"
    assert cli.main(["run", "--out", str(out), "--duration", "0.4", "--settle-time", "0.02", "--quiet"]) == 130
    assert seen == [0, 1]                          # stopped at the next frame
    s = _summary(out)
    assert s["status"] == "interrupted" and s["outputs_skipped"] == ["track.gif"]
    assert not (out / "track.gif").exists() and _partial_files(out) == []


def test_ctrl_c_while_the_snapshots_are_drawn_skips_the_rest_and_names_it(tmp_path, monkeypatch, sigint_default):
    drawn = run_module._draw_snapshot

    def snapshot_pressed(*a, **kw):
        _ctrl_c()
        return drawn(*a, **kw)

    monkeypatch.setattr(run_module, "_draw_snapshot", snapshot_pressed)
    out = tmp_path / "r"
    argv = ["run", "--out", str(out), "--duration", "0.02", "--settle-time", "0.02", "--quiet",
            "--no-paper-snapshots", "--snapshots", "0", "0.02"]
    assert cli.main(argv) == 130
    s = _summary(out)
    assert s["status"] == "interrupted"
    assert s["outputs_skipped"] == ["snapshot_t00.02.png", *run_module.FIGURE_FILES, "track.gif"]
    assert [r["name"] for r in s["snapshots"]] == ["snapshot_t00.00"]
    assert {"name": "snapshot_t00.02", "reason": "skipped (Ctrl-C)"} in s["snapshots_not_taken"]
    written = sorted(p.name for p in out.iterdir())
    assert "snapshot_t00.00.png" in written and not set(s["outputs_skipped"]) & set(written)
    assert _partial_files(out) == []


def test_a_file_is_whole_or_absent(tmp_path):
    target = tmp_path / "wheels.npz"
    target.write_bytes(b"the earlier, complete file")
    with pytest.raises(KeyboardInterrupt):
        with run_module._whole_or_absent(target) as path:
            path.write_bytes(b"half")
            raise KeyboardInterrupt
    assert target.read_bytes() == b"the earlier, complete file" and list(tmp_path.iterdir()) == [target]
    with run_module._whole_or_absent(target) as path:
        assert path.name == "wheels.partial.npz"
        path.write_bytes(b"new")
    assert target.read_bytes() == b"new" and list(tmp_path.iterdir()) == [target]
