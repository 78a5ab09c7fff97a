"""``twt turn`` (issue 18 deliverable 5), shortened: the files, the signs and ordering of a turn,
Wong's theory beside it, and the bad inputs refused before any work.

The full table (10 s per point) is in docs/three-d.md; here a point runs 2.6 s after settling
(0.6 s speed ramp, 0.6 s ratio ramp, 0.6 s window), which is not yet steady (the yaw rate still
moves, ``yaw_rate_drift`` says by how much), so the checks are the ones a steady turn must also
pass: K = 2 turns left (positive yaw rate), on a radius wider than the kinematic (no-slip) radius
(the inner and outer tracks slip), the outer sprocket drives and the inner one brakes more than
on the straight run, and the theory columns are finite numbers of the same sign. Measured
(K = 2, LETE sand, 2 m/s): radius 6.79 m (Wong 6.73 m, kinematic 4.35 m), yaw rate 0.290 rad/s,
sprocket torques 36.8 / -26.6 kN m; the straight run 6.6 kN m per side (still accelerating).
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from exudyn_twt.app import cli
from exudyn_twt.studies.turn import TURN_COLUMNS, TURN_FILES

SHORT = ["--duration", "2.6", "--ramp", "0.6", "--window", "0.6", "--processes", "1", "--quiet"]


def _one_error_line(err: str) -> str:
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("twt: error: ") and "Traceback" not in err, err
    return lines[0]


@pytest.mark.parametrize("argv, message", [
    (["--ratios", "2,x"], "--ratios: expected numbers"),
    (["--ratios", "0.5"], "is not a speed ratio between 1"),
    (["--ratios", "20"], "is not a speed ratio between 1"),
    (["--soil", "peat moss"], "--soil"),
    (["--speed", "-1"], "must be a finite number > 0"),
    (["--duration", "1.0", "--ramp", "0.6", "--window", "0.6"], "must cover the two ramps and the window"),
])
def test_bad_input_is_one_line_before_any_work(tmp_path, capsys, argv, message):
    out = tmp_path / "turn"
    assert cli.main(["turn", "--out", str(out), "--quiet", *argv]) == 2
    assert message in _one_error_line(capsys.readouterr().err)
    assert not out.exists()


def test_a_short_turn_table(tmp_path, capsys):
    out = tmp_path / "turn"
    assert cli.main(["turn", "--out", str(out), "--ratios", "2", *SHORT]) == 0
    for name in TURN_FILES:
        assert (out / name).stat().st_size > 0, name
    with open(out / "turn.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0])[:len(TURN_COLUMNS)] == list(TURN_COLUMNS)
    assert [float(r["speed_ratio"]) for r in rows] == [1.0, 2.0]          # the straight run is always in
    straight, turn = ({k: float(v) for k, v in r.items() if k in TURN_COLUMNS} for r in rows)
    assert all(r["status"] == "ok" for r in rows)
    assert abs(straight["yaw_rate_rad_s"]) < 1e-6 and math.isinf(straight["radius_m"])
    assert turn["yaw_rate_rad_s"] > 0.05                                   # K > 1 (right faster) turns left
    assert turn["kinematic_radius_m"] == pytest.approx(2.90 * 3 / 2)       # B (K + 1) / (2 (K - 1))
    assert turn["kinematic_radius_m"] < turn["radius_m"] < 3 * turn["kinematic_radius_m"]
    assert turn["torque_outer_Nm"] > 3 * abs(straight["torque_outer_Nm"]) > 0   # measured 36.8 vs 6.6 kN m
    assert turn["torque_inner_Nm"] < 0 < turn["torque_outer_Nm"]
    for key in ("theory_radius_m", "theory_yaw_rate_rad_s", "theory_torque_outer_Nm"):
        assert math.isfinite(turn[key]) and turn[key] > 0, key
    assert turn["theory_torque_inner_Nm"] < 0
    assert turn["sinkage_outer_m"] > 0 and turn["sinkage_inner_m"] > 0
    captured = capsys.readouterr()
    printed = captured.out
    assert "R Wong" in printed and f"results in {out}" in printed
    assert "memory allocations" not in printed + captured.err        # Exudyn's per-point warning kept out

    # a second table into the same folder is refused, the first one kept
    before = (out / "turn.csv").read_bytes()
    assert cli.main(["turn", "--out", str(out), "--ratios", "2", *SHORT]) == 2
    assert "an earlier turning table" in _one_error_line(capsys.readouterr().err)
    assert (out / "turn.csv").read_bytes() == before


def test_ctrl_c_before_any_point_exits_as_an_interrupt(tmp_path, monkeypatch, capsys):
    """Ctrl-C before the first point is done: the command's interrupt exit (130), no table
    and no 'every point failed' error."""
    from exudyn_twt.app import cli
    from exudyn_twt.studies import turn

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(turn, "_run_points", interrupted)
    rc = cli.main(["turn", "--out", str(tmp_path / "t"), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 130, err
    assert "every point failed" not in err
    assert not (tmp_path / "t" / "turn.csv").exists()
