"""Every choice that ``twt run --help`` lists runs (issue 8, item 3): each soil and each
track variant, 0.2 s of settling and 0.02 s of driving, no GIF.

A choice the model cannot represent (snow under the M1A1) must be refused up front with a
one-line reason instead.
"""
from __future__ import annotations

import json
import re

import pytest

from exudyn_twt.app import cli
from exudyn_twt.terramechanics import soils
from exudyn_twt.vehicles.vehicle_model import TRACK_VARIANTS

SHORT = ["--duration", "0.02", "--settle-time", "0.2", "--no-gif", "--quiet"]

# Choices that the model cannot represent are refused before anything is written, with
# the reason: the M1A1's Bekker plate sinkage in snow is 0.635 m, twice the roadwheel
# radius (the hull would rest on the snow).
REFUSED = {("--soil", "snow"): "soil 'snow' cannot carry the M1A1: .* 0.635 m, more than the roadwheel radius"}


def _cases():
    for flag, values in (("--soil", soils.names()), ("--track", TRACK_VARIANTS)):
        for v in values:
            yield pytest.param(flag, v, id=f"{flag[2:]}={v}")


@pytest.mark.parametrize("flag, value", list(_cases()))
def test_every_listed_choice_runs(tmp_path, capsys, flag, value):
    out = tmp_path / "r"
    code = cli.main(["run", flag, value, "--out", str(out), *SHORT])
    err = capsys.readouterr().err
    refused = REFUSED.get((flag, value))
    if refused:
        assert code == 2 and re.search(refused, err) and err.count("\n") == 1, err
        assert not out.exists()
        return
    assert code == 0, err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "ok" and s["simulated_time"] == pytest.approx(0.02)


def test_the_choices_are_those_of_the_help():
    parser, _ = cli.build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices["run"]
    acts = {a.dest: a for a in sub._actions}
    assert tuple(acts["track"].choices) == tuple(TRACK_VARIANTS)
    for name in soils.names():
        assert name in acts["soil"].help
