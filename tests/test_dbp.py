"""Drawbar rig (exudyn_twt.studies.drawbar) and ``twt dbp`` (exudyn_twt.studies.dbp)."""
from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from exudyn_twt.app import cli
from exudyn_twt.terramechanics import closed_forms as cf
from exudyn_twt.terramechanics import soils
from exudyn_twt.studies.drawbar import DrawbarRig, wong_thrust_at_points
from exudyn_twt.studies.dbp import CSV_COLUMNS
from conftest import kernel_interrupt


@pytest.fixture(scope="module")
def band_lete():
    return DrawbarRig("LETE sand", track="band")


@pytest.fixture(scope="module")
def pitch_lete_sweep():
    rig = DrawbarRig("LETE sand")            # the M1A1's 7 wheels on its 24-pitch adaptive track
    return rig, rig.sweep([0.0, 0.02, 0.05, 0.1, 0.3, 0.6])


def _distance_from_front(sol):
    """x of the ground points from the front edge B (B is in contact on these soils)."""
    return sol.nodes[-1, 0] - sol.ground.x


@pytest.mark.parametrize("slip", [0.02, 0.1, 0.5])
def test_thrust_matches_wong_integral_of_the_produced_pressure(band_lete, slip):
    # band track on LETE sand: the track stays in contact between the wheels, so the
    # element's j (history) should be Wong's j = i x. Wong's integral (closed_forms,
    # independent quadrature of the sampled pressure) for the pressure the segment produced.
    rig = band_lete
    point, sol = rig.run(slip, keep_solution=True)
    g = sol.ground
    assert point.contact_fraction > 0.99
    x = _distance_from_front(sol)
    assert x.min() >= 0.0
    order = np.argsort(x)
    wong = cf.tractive_effort(rig.soil, (x[order], g.pressure[order]), rig.track.width, float(x.max()) + 1e-9, slip)
    thrust = rig.track.width * float(np.sum(g.shear * g.weight))
    # measured +0.27 %, +0.29 %, +0.43 %: the first step's entry (j lags by up to i * step) and
    # the linear interpolation of j on the 5 cm material grid; the 3 % of the issue
    assert thrust == pytest.approx(wong, rel=0.03)
    # the rig's own check (the element's quadrature, j = i x) over the window: measured 0.3-0.6 %
    assert point.thrust == pytest.approx(point.thrust_wong, rel=0.03)
    # on flat soil the ground's horizontal force on the segment is the thrust (pressure is vertical)
    assert sol.ground_force[0] == pytest.approx(thrust, rel=1e-12)
    # and j itself is -i x away from the front grid cell (the track slides backwards)
    far = x > 0.3
    assert np.median(g.shear_displacement[far] / (-slip * x[far])) == pytest.approx(1.0, abs=0.02)


@pytest.mark.parametrize("track", ["adaptive", "fixed"])
@pytest.mark.parametrize("slip", [0.02, 0.1, 0.5])
def test_pitch_track_thrust_matches_wong_where_the_contact_is_continuous(slip, track):
    # the 24-pitch track on clayey soil (35 mm sinkage: no lift-off between the wheels)
    point = DrawbarRig("clayey soil", track=track).run(slip)
    assert point.contact_fraction > 0.99
    # measured +0.14 %, +0.20 %, +0.15 % (adaptive mesh), +0.20 % at i = 0.1 (fixed mesh)
    assert point.thrust == pytest.approx(point.thrust_wong, rel=0.03)


@pytest.mark.parametrize("slip", [0.02, 0.1, 0.5])
def test_pitch_track_on_lete_sand_with_soil_memory_matches_wong(slip):
    # the 24-pitch track on LETE sand lifts off between the front wheels (contact 0.93-0.95):
    # without soil memory the element resets j to 0 in the gaps and its thrust is 9.7 %
    # (i = 0.02) and 2.2 % (i = 0.1) below Wong's j = i x; with the memory j continues
    # across the gaps: measured -2.15 %, +0.06 %, +0.40 %
    point = DrawbarRig("LETE sand", soil_memory=True).run(slip)
    assert point.contact_fraction < 0.97
    assert point.thrust == pytest.approx(point.thrust_wong, rel=0.03)


def test_soil_memory_needs_the_repeated_loading_parameters():
    import dataclasses
    from exudyn_twt.terramechanics import soils
    bare = dataclasses.replace(soils.get("LETE sand"), unload_k0=None, unload_Au=None)
    with pytest.raises(ValueError, match="unload_k0"):
        DrawbarRig(bare, soil_memory=True)


def test_drawbar_pull_rises_with_slip_and_saturates(pitch_lete_sweep):
    rig, points = pitch_lete_sweep
    dbp = np.array([p.drawbar_pull for p in points])
    assert np.all(np.diff(dbp) > 0.0)
    # zero slip: no shear, the drawbar pull is minus the motion resistance
    assert abs(points[0].thrust) < 1e-9 * rig.load
    assert points[0].drawbar_pull == pytest.approx(-points[0].resistance, rel=1e-12)
    assert points[0].resistance > 0.0
    last = points[-1]
    # Coulomb limit of the produced pressure vs A c + W tan(phi) with A = b x contact length,
    # W the soil's vertical force (load + segment weight): the cohesion ramp at the edges, 1 %
    soil = rig.soil
    coulomb = rig.track.width * last.contact_length * soil.cohesion + last.ground_force_z * math.tan(soil.friction_angle)
    assert last.thrust_limit == pytest.approx(coulomb, rel=0.01)
    # at i = 0.6, a = i l / K = 228: Wong's factor 1 - (1 - e^-a)/a = 0.9956
    assert last.drawbar_pull == pytest.approx(coulomb - last.resistance, rel=0.015)
    assert last.drawbar_pull < coulomb - last.resistance
    # the slip sweep changes the resistance and the sinkage little (no slip sinkage in the model)
    r = np.array([p.resistance for p in points])
    assert np.ptp(r) < 0.05 * r.mean()
    # Wong's uniform-pressure closed form at i = 0.6 is within 5 % of the rig's thrust here
    assert rig.wong(0.6)["thrust"] == pytest.approx(last.thrust, rel=0.05)


def test_load_is_held(pitch_lete_sweep):
    rig, points = pitch_lete_sweep
    for p in points:
        assert p.load_error <= rig.load_tolerance
        assert p.vertical_force == pytest.approx(rig.load, rel=1e-6)
        # the soil carries the load and the segment's weight (380 kg/m over 4.56 m)
        weight = rig.track.mass_per_length * 9.81 * rig.spacing_chord
        assert p.ground_force_z == pytest.approx(rig.load + weight, rel=2e-3)
    # a lighter load on a shorter rig (3 wheels) is held too, at a smaller sinkage
    light = DrawbarRig("LETE sand", 150e3, wheels=3).run(0.1)
    assert light.load_error <= 1e-6
    assert light.vertical_force == pytest.approx(150e3, rel=1e-6)
    assert light.contact_length == pytest.approx(2 * 0.76, rel=1e-6)


def test_first_loading_resistance_is_bekkers_compaction_resistance(band_lete):
    # counted only where the sinkage exceeds what the soil ahead has seen, the horizontal
    # pressure component on the loading faces is b * integral_0^z p d(delta): Bekker's
    # compaction resistance at the deepest sinkage z (plain Bekker: the onset blend below
    # 2 mm changes it by 0.06 %)
    point = band_lete.run(0.1)
    bekker = cf.compaction_resistance(band_lete.soil, band_lete.track.width, point.sinkage_max)
    assert point.resistance_first_loading == pytest.approx(bekker, rel=5e-3)
    # every re-loading under the memoryless soil costs the same work again
    assert point.resistance > 3.0 * point.resistance_first_loading


def test_wong_at_points_is_wongs_uniform_closed_form_for_uniform_pressure():
    soil = soils.get("clayey soil")
    b, l, load, slip = 1.27, 4.56, 5e5, 0.07
    x = (np.arange(4000) + 0.5) * l / 4000
    got = wong_thrust_at_points(soil, b, np.full(x.size, load / (b * l)), np.full(x.size, 0.05), x,
                                np.full(x.size, l / 4000), slip)
    assert got == pytest.approx(cf.tractive_effort_uniform(soil, load, b, l, slip), rel=1e-6)


@pytest.mark.parametrize("kwargs, match", [
    ({"soil": "snow"}, "cannot carry"),
    ({"soil": "LETE sand", "load": -1.0}, "load"),
    ({"soil": "LETE sand", "wheels": 1}, "wheels"),
    ({"soil": "LETE sand", "wheels": 8}, "wheels"),
    ({"soil": "LETE sand", "track": "rubber"}, "track"),
    ({"soil": "LETE sand", "step": 0.1}, "step"),
    ({"soil": "LETE sand", "contact_lengths": 0.5}, "contact_lengths"),
])
def test_rig_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        DrawbarRig(**kwargs)


@pytest.mark.parametrize("slip", [-0.1, 1.0, math.nan, "x"])
def test_rig_bad_slip(slip):
    with pytest.raises(ValueError, match="slip"):
        DrawbarRig("LETE sand", wheels=2).run(slip)


@pytest.mark.parametrize("argv, match", [
    (["--soil", "LETE sand", "--soil", "mud"], "unknown soil 'mud'"),
    (["--soil", "snow"], "'snow' cannot carry"),
    (["--slips", "0,0.7,0.3"], "increasing"),
    (["--slips", "0,1.2"], "1.2"),
    (["--slips", "0,abc"], "abc"),
    (["--load", "-5"], "--load"),
    (["--load", "1e308"], "cannot carry"),            # was an OverflowError, exit 1 (issue 15)
    (["--wheels", "9"], "--wheels"),
])
def test_cli_bad_input_writes_nothing(tmp_path, capsys, argv, match):
    out = tmp_path / "out"
    assert cli.main(["dbp", *argv, "--out", str(out)]) == cli.EXIT_INPUT
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1
    assert not out.exists()


def test_cli_writes_csv_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "dbp"
    argv = ["dbp", "--soil", "LETE sand", "--soil", "clayey_soil", "--slips", "0,0.2", "--wheels", "3",
            "--out", str(out)]
    assert cli.main(argv) == 0
    with open(out / "dbp.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == list(CSV_COLUMNS)
    assert [(r["soil"], float(r["slip"])) for r in rows] == [("LETE sand", 0.0), ("LETE sand", 0.2),
                                                            ("clayey soil", 0.0), ("clayey soil", 0.2)]
    for r in rows:
        assert float(r["drawbar_pull_N"]) == pytest.approx(float(r["thrust_N"]) - float(r["resistance_N"]))
        assert float(r["vertical_force_N"]) == pytest.approx(float(r["load_N"]), rel=1e-6)
        assert float(r["wong_drawbar_pull_N"]) == pytest.approx(float(r["wong_thrust_N"]) - float(r["wong_resistance_N"]))
    assert (out / "dbp.png").stat().st_size > 0
    before = (out / "dbp.csv").read_bytes()
    capsys.readouterr()
    assert cli.main(argv) == cli.EXIT_INPUT
    assert "--overwrite" in capsys.readouterr().err
    assert (out / "dbp.csv").read_bytes() == before
    assert cli.main(argv[:-2] + ["--slips", "0.1", "--out", str(out), "--overwrite"]) == 0
    with open(out / "dbp.csv", newline="") as fh:
        assert len(list(csv.DictReader(fh))) == 2


@pytest.mark.parametrize("stop, code", [(KeyboardInterrupt, cli.EXIT_INTERRUPTED),
                                        (kernel_interrupt(), cli.EXIT_INTERRUPTED),
                                        (RuntimeError("rig broke"), cli.EXIT_FAILURE)])
def test_cli_keeps_the_points_computed_before_an_interruption_or_a_failure(tmp_path, capsys, monkeypatch, stop, code):
    from exudyn_twt.studies import drawbar
    real = drawbar.DrawbarRig.run
    calls = []

    def run(self, slip, **kw):
        calls.append(slip)
        if len(calls) == 2:
            raise stop
        return real(self, slip, **kw)

    monkeypatch.setattr(drawbar.DrawbarRig, "run", run)
    out = tmp_path / "dbp"
    assert cli.main(["dbp", "--slips", "0,0.2", "--wheels", "3", "--out", str(out)]) == code
    with open(out / "dbp.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["slip"]) for r in rows] == [0.0]            # the first point, computed before the stop
    assert "1 point(s) computed before" in capsys.readouterr().err
