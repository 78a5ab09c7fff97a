"""The main job (segment demo), the CLI and the static wheel-load balance."""
from __future__ import annotations

import numpy as np
import pytest

from exudyn_twt.app import cli
from exudyn_twt.studies.demo import build_segment
from exudyn_twt.element.statics import settle_wheels


def test_settle_wheels_balances_the_loads_and_the_ground_carries_them():
    seg, q = build_segment()
    loads = np.linspace(60e3, 100e3, 7)
    q, sol = settle_wheels(seg, q, loads)
    assert np.allclose(sol.forces[:, 1], loads, rtol=1e-8)
    # what the wheels push down, the ground (minus the track's weight) pushes up
    assert sol.ground_force[1] == pytest.approx(loads.sum() - sol.weight_force[1], rel=1e-8)


def test_settle_wheels_rejects_bad_loads():
    seg, q = build_segment()
    with pytest.raises(ValueError, match="loads"):
        settle_wheels(seg, q, np.full(6, 1e4))
    with pytest.raises(ValueError, match="loads"):
        settle_wheels(seg, q, np.full(7, -1e4))


def test_default_job_writes_the_figure_and_reports(tmp_path, capsys):
    assert cli.main(["demo", "--out", str(tmp_path)]) == 0   # the default job is now "run" (issue 4)
    out = capsys.readouterr().out
    assert "track tension" in out and "max sinkage" in out
    png = tmp_path / "segment_demo.png"
    assert png.exists() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_unknown_soil_on_the_command_line_names_the_known_ones(tmp_path, capsys):
    assert cli.main(["demo", "--out", str(tmp_path), "--soil", "moon dust"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("twt: error:") and "LETE" in err and "Traceback" not in err
