"""Two-wheel study (paper Sec. 4.1, Table I, Fig. 7): CLI outputs, catenary, convergence, setup, balance."""
from __future__ import annotations

import csv

import numpy as np
import pytest

from exudyn_twt.app import cli
from exudyn_twt.studies import two_wheel as tw
from exudyn_twt.terramechanics.closed_forms import elastic_catenary


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    return tw.run_study(tmp_path_factory.mktemp("two_wheel"), pin_shifts=(0.5,), figure=False, verbose=False)


def test_cli_writes_the_table_and_the_figure(tmp_path, capsys):
    assert cli.main(["two-wheel", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "paper Table I" in out and "multi-pitch" in out and "[lbf]" in out
    png = tmp_path / "two_wheel.png"
    assert png.exists() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with open(tmp_path / "two_wheel_table.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    ours = [r for r in rows if r["track"] in ("band", "multi-pitch")]
    assert [(r["track"], r["elements"]) for r in ours] == [("band", "6"), ("band", "20"), ("band", "100"),
                                                             ("multi-pitch", "6")]
    for r in ours:                      # the lbf columns are the N columns converted
        for q in ("tension", "F_x", "F_z"):
            assert float(r[f"{q}_lbf"]) == pytest.approx(float(r[f"{q}_N"]) / tw.LBF, rel=1e-5)
            assert float(r[f"{q}_N"]) > 0.0
    paper = {r["track"]: r for r in rows if r["track"].startswith("paper")}
    assert float(paper["paper Table I: multi-pitch"]["F_z_lbf"]) == pytest.approx(0.442e6)


def test_hanging_band_matches_the_elastic_catenary():
    cat = elastic_catenary(tw.SPAN, 0.0, tw.LENGTH, tw.EA, tw.MASS * 9.81)
    seg, q, sol = tw.solve_hanging(None, 100)
    # linear elements converge as h^2: measured 6.4e-6 m (100), 1.6e-4 m (20), 1.8e-3 m (6)
    assert tw.mid_span_sag(sol) == pytest.approx(cat.sag_at_midspan(), abs=2e-5)
    # the first wheel is pulled along +X with H (measured 4e-5 off) and carries half the weight
    assert sol.forces[0, 0] == pytest.approx(cat.H, rel=2e-4)
    assert sol.forces[0, 1] == pytest.approx(-0.5 * tw.MASS * 9.81 * tw.LENGTH, abs=10 * _roundoff_floor(sol))
    assert sol.ground_force == pytest.approx([0.0, 0.0], abs=1e-12)     # clear of the bump


def test_band_20_elements_is_converged_against_100(study):
    band = {r.elements: r for r in study["rows"] if r.track == "band"}

    def worst(a, b):
        return max(abs(a.tension - b.tension) / b.tension, abs(a.F_x - b.F_x) / abs(b.F_x),
                   abs(a.F_z - b.F_z) / abs(b.F_z))
    # measured 0.39 % (20 vs 100); 6 elements are 4.9 % off, so the check can tell
    assert worst(band[20], band[100]) < 1e-2
    assert worst(band[6], band[100]) > 2e-2


def test_both_track_types_have_the_same_sinkage_length_and_properties(study):
    sols = study["solutions"]
    for key in ("band 20", "band 100", "multi-pitch", "multi-pitch shift 0.5"):
        hs, hq, hsol, ps, pq, psol = sols[key]
        assert ps.length_ref == pytest.approx(tw.LENGTH, abs=1e-12)
        assert hs.length_ref == pytest.approx(tw.LENGTH, abs=1e-12)
        assert psol.length == pytest.approx(tw.LENGTH, abs=1e-12)       # continuation ended at L0
        assert hsol.length == pytest.approx(tw.LENGTH, abs=1e-12)
        assert np.array_equal(pq[:, :2], tw.wheel_states("pressed")[:, :2])
        assert pq[:, 1] - tw.RADIUS == pytest.approx([-tw.SINKAGE] * 2, abs=1e-15)
        assert ps.track == hs.track
        assert (ps.track.EA, ps.track.mass_per_length, ps.track.width) == (tw.EA, tw.MASS, tw.WIDTH)
    _, _, _, ps, _, psol = sols["multi-pitch"]
    assert ps.track.pitch == tw.PITCH and np.allclose(np.diff(psol.s), tw.PITCH)   # 6 whole links
    assert len(psol.s) - 1 == tw.LINKS


def _roundoff_floor(sol):
    """The internal solve's round-off floor 8 eps EA max|y| / min(d) [N] (docs/theory.md, Sec. 9)."""
    return 8 * np.finfo(float).eps * tw.EA * np.abs(sol.nodes).max() / np.diff(sol.s).min()


@pytest.mark.parametrize("key", ["band 6", "band 20", "band 100", "multi-pitch", "multi-pitch shift 0.5"])
def test_force_balance_of_each_case(study, key):
    hs, hq, hsol, ps, pq, psol = study["solutions"][key]
    for sol in (hsol, psol):
        weight = np.array([0.0, -tw.MASS * 9.81 * sol.length])
        total = sol.forces[:, :2].sum(axis=0)
        # to round-off: the slack hanging 100-element band stops at the solve's round-off floor
        # (3.4e-6 N, 2.6e-9 of its 1.3 kN end force), the other cases at 1e-10 of the force scale
        tol = 1e-9 * np.abs(sol.forces).max() + 10 * _roundoff_floor(sol)
        assert np.allclose(total, sol.ground_force + weight, rtol=0, atol=tol)
    # pressed: the ground carries the wheels; symmetric rig, so both wheels carry the same
    assert psol.ground_force[1] > 1e5
    assert psol.forces[0, 1] == pytest.approx(psol.forces[1, 1], rel=1e-6)


@pytest.mark.parametrize("pitch,elements", [(None, 20), (tw.PITCH, 0)])
def test_pressed_state_does_not_depend_on_the_continuation_path(pitch, elements):
    # static, dt = 0: no shear history, so the continuation only has to reach the same equilibrium
    a = tw.solve_pressed(pitch, elements)[2]
    b = tw.solve_pressed(pitch, elements, slack=0.12, steps=60)[2]
    assert np.abs(a.forces - b.forces).max() < 1e-9 * np.abs(a.forces).max()
    assert np.abs(a.nodes - b.nodes).max() < 1e-9


def test_example_script_refuses_an_earlier_study(tmp_path, monkeypatch, capsys):
    """examples/two_wheel.py, like ``twt two-wheel``, keeps an earlier study's files unless
    --overwrite: exit 2 with one line, the table untouched."""
    from conftest import load_example

    example = load_example("two_wheel")
    (tmp_path / "two_wheel_table.csv").write_text("an earlier study\n")
    monkeypatch.setattr("sys.argv", ["two_wheel.py", "--out", str(tmp_path)])
    assert example.main() == 2
    assert "--overwrite" in capsys.readouterr().err
    assert (tmp_path / "two_wheel_table.csv").read_text() == "an earlier study\n"
