"""Safety of the command line (issue 8, item 3): inputs checked before anything is
written, earlier results never touched, one-line errors and exit codes, Ctrl-C, the
progress display, the help texts."""
from __future__ import annotations

import io
import json
import signal
import subprocess
import sys
import time

import pytest

from exudyn_twt.app import cli
from exudyn_twt.runs import run as run_module
from conftest import kernel_interrupt

TINY = ["--duration", "0.02", "--settle-time", "0.02", "--no-gif", "--quiet"]


def _one_error_line(err: str) -> str:
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("twt: error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("args, names", [
    (["--duration", "-0.5"], "--duration"),
    (["--duration", "0"], "--duration"),
    (["--duration", "-5"], "--duration"),
    (["--duration", "nan"], "--duration"),
    (["--step", "0"], "--step"),
    (["--sample-interval", "-0.004"], "--sample-interval"),
    (["--settle-time", "-0.1"], "--settle-time"),
    (["--torque-scale", "0"], "--torque-scale"),
    (["--drive", "speed", "--torque-scale", "2"], "--torque-scale"),
    (["--duration", "1", "--snapshots", "0.5", "2"], "--snapshots"),
    (["--soil", "mud"], "--soil"),
    (["--vehicle", "m2a9"], "--vehicle"),
    (["--course", "moon"], "--course"),
    (["--track", "rubber"], "--track"),
    (["--duration", "abc"], "--duration"),
    # a step count past Exudyn's: an OverflowError (exit 1) after timeseries.csv was written (issue 15)
    (["--duration", "1e308"], "--duration"),
    (["--step", "1e-300"], "--step"),
    (["--settle-time", "1e308"], "--settle-time"),
])
def test_bad_input_is_one_line_exit_2_and_nothing_is_written(tmp_path, capsys, args, names):
    out = tmp_path / "results"
    assert cli.main(["run", "--out", str(out), *args]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert names in line
    assert not out.exists()


def test_an_earlier_runs_results_are_never_touched(tmp_path, capsys):
    out = tmp_path / "earlier"
    out.mkdir()
    (out / "timeseries.csv").write_text("t,hull_x\n0,0\n0.004,0.1\n")
    (out / "snapshot_t06.00.png").write_bytes(b"png")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    # the case: a bad soil into an earlier run's folder
    assert cli.main(["run", "--soil", "mud", "--out", str(out)]) == 2
    _one_error_line(capsys.readouterr().err)
    # good inputs, but the folder holds results: refused, naming the folder and --overwrite
    assert cli.main(["run", "--out", str(out), *TINY]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert str(out) in line and "--overwrite" in line
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_out_must_be_a_folder(tmp_path, capsys):
    f = tmp_path / "a_file"
    f.write_text("keep me")
    assert cli.main(["run", "--out", str(f), *TINY]) == 2
    assert "--out" in _one_error_line(capsys.readouterr().err)
    assert f.read_text() == "keep me"


def test_overwrite_replaces_only_a_runs_files_and_the_memory_warning_is_explained(tmp_path, capfd):
    out = tmp_path / "again"
    out.mkdir()
    (out / "timeseries.csv").write_text("old\n")
    (out / "snapshot_t99.00.png").write_bytes(b"stale")
    (out / "notes.txt").write_text("mine")
    assert cli.main(["run", "--out", str(out), "--overwrite", *TINY]) == 0
    captured = capfd.readouterr()
    assert not (out / "snapshot_t99.00.png").exists()          # the earlier run's file is gone
    assert (out / "notes.txt").read_text() == "mine"            # not a run's file: kept
    assert (out / "timeseries.csv").read_text().startswith("t_s,")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["simulated_time"] == pytest.approx(0.02)
    # Exudyn's unexplained "large amount (N) of memory allocations" line is replaced by a count
    assert "memory allocations" not in captured.out + captured.err
    assert summary["exudyn_allocations"] > 0
    assert not (out / "solver.log").exists()                   # Exudyn printed nothing


def test_debug_shows_the_traceback(tmp_path, capsys):
    assert cli.main(["--debug", "run", "--duration", "0", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" in err and err.strip().splitlines()[-1].startswith("twt: error: --duration")
    assert cli.main(["run", "--debug", "--duration", "0", "--out", str(tmp_path / "x")]) == 2
    assert "Traceback" in capsys.readouterr().err


def test_a_failed_model_build_is_one_line_exit_1_and_writes_nothing(tmp_path, capsys, monkeypatch):
    import exudyn_twt.vehicles.vehicle_model as vm

    def broken(*a, **k):
        raise ArithmeticError("no equilibrium")

    monkeypatch.setattr(vm, "build_vehicle_model", broken)
    out = tmp_path / "r"
    assert cli.main(["run", "--out", str(out), *TINY]) == 1
    line = _one_error_line(capsys.readouterr().err)
    assert "ArithmeticError: no equilibrium" in line and "--debug" in line
    assert not out.exists()


def test_demo_and_two_wheel_errors_are_one_line(tmp_path, capsys, monkeypatch):
    assert cli.main(["demo", "--soil", "moon dust", "--out", str(tmp_path)]) == 2
    assert "LETE" in _one_error_line(capsys.readouterr().err)     # names the known soils
    assert cli.main(["demo", "--band", "0", "--out", str(tmp_path)]) == 2
    assert "--band" in _one_error_line(capsys.readouterr().err)
    assert cli.main(["two-wheel", "--pin-shift", "7", "--out", str(tmp_path)]) == 2
    assert "--pin-shift" in _one_error_line(capsys.readouterr().err)
    import exudyn_twt.studies.demo as demo

    def failing(*a, **k):
        raise RuntimeError("Singular matrix")

    monkeypatch.setattr(demo, "run_demo", failing)
    assert cli.main(["demo", "--out", str(tmp_path)]) == 1
    assert "Singular matrix" in _one_error_line(capsys.readouterr().err)


@pytest.mark.parametrize("argv, command", [
    (["run", "--bogus"], "run"),
    (["--bogus"], "run"),                       # the default command
    (["--debug", "--bogus", "1"], "run"),
    (["demo", "--bogus"], "demo"),
    (["two-wheel", "--bogus"], "two-wheel"),
    (["dbp", "--bogus"], "dbp"),
    (["compare", "--bogus"], "compare"),
])
def test_an_unknown_option_points_to_the_commands_help(capsys, argv, command):
    assert cli.main(argv) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert "--bogus" in line and line.endswith(f"(see 'twt {command} --help')")


def test_an_unknown_command_points_to_twts_help(capsys):
    assert cli.main(["bogus"]) == 2
    assert _one_error_line(capsys.readouterr().err).endswith("(see 'twt --help')")


def test_demo_refuses_a_soil_the_m1a1_cannot_carry_and_the_help_says_so(tmp_path, capsys):
    out = tmp_path / "demo"
    assert cli.main(["demo", "--soil", "snow", "--out", str(out)]) == 2      # was exit 1, a long message
    line = _one_error_line(capsys.readouterr().err)
    assert line.startswith("twt: error: --soil: soil 'snow' cannot carry the M1A1")
    assert not out.exists()
    parser, _ = cli.build_parser()
    for command in ("demo", "run", "dbp"):
        soil = next(a for a in parser.command_parsers[command]._actions if a.dest == "soil")
        assert "snow cannot carry the M1A1" in soil.help, command
        assert "LETE sand" in soil.help.split(";")[0], command


@pytest.mark.parametrize("command, module, function, files", [
    ("demo", "exudyn_twt.studies.demo", "run_demo", ["segment_demo.png"]),
    ("two-wheel", "exudyn_twt.studies.two_wheel", "run_study", ["two_wheel_table.csv", "two_wheel.png"]),
])
def test_demo_and_two_wheel_refuse_their_earlier_results(tmp_path, capsys, monkeypatch, command, module, function,
                                                         files):
    import importlib
    out = tmp_path / "earlier"
    out.mkdir()
    for name in files:
        (out / name).write_bytes(b"earlier")
    (out / "notes.txt").write_text("mine")
    calls = []
    monkeypatch.setattr(importlib.import_module(module), function,
                        lambda folder, **kw: calls.append(sorted(p.name for p in folder.iterdir())))
    assert cli.main([command, "--out", str(out)]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert str(out) in line and "--overwrite" in line and files[0] in line
    assert calls == [] and all((out / name).read_bytes() == b"earlier" for name in files)
    # --overwrite: the command runs; two-wheel deletes its earlier files first (no stale figure with --no-figure)
    assert cli.main([command, "--out", str(out), "--overwrite"]) == 0
    assert calls == [["notes.txt"] if command == "two-wheel" else sorted(files + ["notes.txt"])]
    assert (out / "notes.txt").read_text() == "mine"


def test_help_texts_describe_the_options():
    parser, _ = cli.build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices["run"]
    helps = {a.dest: a.help or "" for a in sub._actions}
    assert "fixed time step" not in helps["step"] and "halves" in helps["step"]
    assert "--overwrite" in helps["out"] and "overwrite" in helps
    for dest in ("vehicle", "course", "soil", "track", "duration", "sample_interval", "settle_time",
                 "torque_scale", "snapshots", "debug"):
        assert len(helps[dest]) > 20, dest


# ---------------------------------------------------------------------------
# Ctrl-C
# ---------------------------------------------------------------------------

def test_interrupt_handler_counts_presses_and_is_restored():
    # the test process may have inherited SIGINT ignored (a CI job started in the
    # background does): set Python's default handler for the test, restore it after
    outer = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        before = signal.getsignal(signal.SIGINT)
        with run_module._Interrupt() as it:
            assert signal.getsignal(signal.SIGINT) == it.handler
            assert not it.requested
            it.handler(signal.SIGINT, None)            # what Ctrl-C does: a flag, no exception
            assert it.requested and it.presses == 1
        assert signal.getsignal(signal.SIGINT) == before
        signal.signal(signal.SIGINT, signal.SIG_IGN)   # ignored: nothing is installed
        with run_module._Interrupt():
            assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, outer)


def test_ctrl_c_keeps_the_rows_draws_the_figures_and_exits_130(tmp_path):
    out = tmp_path / "stopped"
    cmd = [sys.executable, "-m", "exudyn_twt", "run", "--out", str(out), "--duration", "20",
           "--settle-time", "0.02", "--sample-interval", "0.002", "--snapshots", "0"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    csv_path = out / "timeseries.csv"
    deadline = time.monotonic() + 300          # a cold numba cache compiles the kernels first (about 1 min)
    while time.monotonic() < deadline and p.poll() is None:
        if csv_path.exists() and len(csv_path.read_text().splitlines()) > 6:
            break
        time.sleep(0.05)
    assert p.poll() is None, p.communicate()
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 130, stderr
    assert "Exudyn solver failed" not in stdout + stderr and "Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert "status                   interrupted" in (out / "summary.txt").read_text()
    rows = csv_path.read_text().splitlines()[1:]
    assert len(rows) == summary["samples"] > 6                  # every computed row kept
    assert 0 < summary["simulated_time"] < 20
    for name in ("speed.png", "displacement.png", "wheel4_force.png", "wheel4_spectrum.png", "track.gif",
                 "wheels.npz", "pressure.npz"):
        assert (out / name).stat().st_size > 0, name
    assert "writing the figures" in stderr and "writing track.gif" in stderr


# ---------------------------------------------------------------------------
# progress display
# ---------------------------------------------------------------------------

class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_progress_rate_is_sane_from_the_first_redraw_and_keeps_moving():
    stream = _Tty()
    prog = run_module._Progress(duration=30.0, settle_time=0.8, step=2e-3, enabled=True, stream=stream,
                                interval=0.05)
    prog.start()
    prog.note(t_sim=0.0)
    time.sleep(0.12)
    prog.note(t_sim=0.03, speed=0.0)             # 30 ms simulated in about 0.12 s
    time.sleep(0.12)
    first = [s for s in stream.getvalue().split("\r") if "real-time factor" in s][0]
    # the label says which way the factor goes (wall / simulated: ~4 here), as the summary's
    assert "real-time factor" in first and "(wall / simulated)" in first and "x real time" not in first
    rate = float(first.split("real-time factor")[1].split()[0])
    assert 0.5 < rate < 50.0, first
    n = stream.getvalue().count("\r")
    time.sleep(0.2)                              # no step completes (a long step): still redrawn
    assert stream.getvalue().count("\r") > n
    walls = [float(s.split("wall")[1].split()[0]) for s in stream.getvalue().split("\r") if "wall" in s]
    assert walls[-1] > walls[0]
    prog.note(trial=(0.03, 1.2e-4))
    assert "[step 1.2e-04 s" in prog.line()
    prog.close()
    assert stream.getvalue().endswith("\n")


def test_an_interrupt_that_arrives_as_a_chained_error_counts_as_an_interrupt(tmp_path, capsys, monkeypatch):
    # Ctrl-C while a numba kernel runs can surface as a SystemError chained to the KeyboardInterrupt
    from exudyn_twt.vehicles import vehicle_model as vm

    def interrupted_build(*a, **kw):
        raise kernel_interrupt()

    monkeypatch.setattr(vm, "build_vehicle_model", interrupted_build)
    assert cli.caused_by_interrupt(SystemError("x")) is False
    out = tmp_path / "r"
    assert cli.main(["run", "--out", str(out), *TINY]) == cli.EXIT_INTERRUPTED
    assert capsys.readouterr().err.strip().splitlines()[-1] == "twt: interrupted"
    assert not out.exists()
