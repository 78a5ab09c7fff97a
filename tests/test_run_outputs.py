"""What `twt run` writes says what happened (issue 15): timeseries.csv's units."""
from __future__ import annotations

import csv
import json

import pytest

from exudyn_twt import cli
from exudyn_twt import run as run_module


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
