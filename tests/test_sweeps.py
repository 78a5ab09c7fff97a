"""The sweep examples (examples/sweep_*.py) in their quick form: the physics they report."""
from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from exudyn_twt.studies import sweeps

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(f"_sweep_example_{name}", EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


band_mesh = _load("sweep_band_mesh")
pitch_length = _load("sweep_pitch_length")
stiffness = _load("sweep_stiffness")


@pytest.fixture(scope="module")
def string_mesh():
    return band_mesh.run_sweep(band_mesh.QUICK_ELEMENTS, band_mesh.QUICK_REFERENCE, bending_stiffness=0.0, repeats=1)


@pytest.fixture(scope="module")
def stiffness_quick():
    return stiffness.run_sweep(stiffness.QUICK_FACTORS, band_elements=stiffness.QUICK_BAND_ELEMENTS)


# ---------------------------------------------------------------------------- shared helpers
def test_ground_case_is_the_m1a1_static_load():
    case = sweeps.ground_case("m1a1")
    v = case.vehicle
    assert case.n_wheels == 7 and case.ground_length == pytest.approx(4.56, abs=1e-3)
    # the hull's weight without the ground run of the track, shared by 7 wheels
    assert case.load * 7 == pytest.approx((v.total_mass - 380.0 * 4.56) * 9.81, rel=1e-4)
    assert case.load == pytest.approx(77.7e3, rel=2e-3)


def test_observed_order_recovers_a_power_law_and_refuses_too_few_points():
    n = np.array([10.0, 20.0, 40.0, 80.0])
    assert sweeps.observed_order(n, 3.0 * n ** -2.0) == pytest.approx(2.0, abs=1e-12)
    assert math.isnan(sweeps.observed_order([10.0], [1e-3]))


def test_claim_outputs_refuses_existing_files(tmp_path):
    (tmp_path / "a.csv").write_text("old")
    with pytest.raises(ValueError, match="a.csv.*--overwrite"):
        sweeps.claim_outputs(tmp_path, ["a.csv"])
    assert (tmp_path / "a.csv").read_text() == "old"
    paths = sweeps.claim_outputs(tmp_path / "new" / "sub", ["a.csv"])
    assert paths["a.csv"].parent.is_dir()


# ---------------------------------------------------------------------------- band mesh
def test_string_band_converges_at_second_order_and_the_max_tension_at_first(string_mesh):
    res = string_mesh
    # asymptotic range: elements shorter than a third of the wheel contact (~13 cm)
    assert res["contact_length"] == pytest.approx(0.13, abs=0.02)
    assert res["fit_range"] == (192, 400)
    # nodal and integral outputs of linear elements: h^2 (measured 1.94 .. 2.05)
    for key in ("Fz_end", "Fz_centre", "ground_Fz", "sink_centre", "sink_end"):
        assert 1.7 < res["orders"][key] < 2.4, (key, res["orders"][key])
    # the largest element tension is piecewise constant, largest at the end element where
    # dT/ds != 0: its midpoint sample is off by O(h) (measured 0.83)
    assert 0.5 < res["orders"]["T_max"] < 1.3
    rows = {r["elements"]: r for r in res["rows"]}
    for key in ("Fz_end", "Fz_centre", "ground_Fz"):
        assert rows[400]["err_" + key] < rows[24]["err_" + key] / 30.0
    assert rows[400]["err_Fz_end"] < 5e-4           # measured 1.9e-4
    assert all(r["time_per_solve"] > 0 and r["time_per_element"] == r["time_per_solve"] / r["elements"]
               for r in res["rows"])


def test_bending_sets_the_asymptotic_range_and_the_error_plateau():
    res = band_mesh.run_sweep((96, 192, 400), 1600, timing=False)
    T = res["reference"]["T_max"]
    assert res["bending_length"] == pytest.approx(math.sqrt(53.0 / T), rel=1e-12)
    assert res["bending_length"] == pytest.approx(0.015, abs=0.001)
    assert res["fit_range"] == (400, 400)         # the only mesh with h = 11 mm < 15 mm
    # coarser, the bending is under-resolved: an error of the size of the bending effect
    # itself (EI vs string at equal wheel states: 1 % on the end wheel at 600 elements),
    # falling slowly (measured 4.0e-3 at 192)
    rows = {r["elements"]: r for r in res["rows"]}
    assert 2e-3 < rows[192]["err_Fz_end"] < 8e-3
    assert rows[400]["err_Fz_end"] < rows[192]["err_Fz_end"]


def test_hanging_band_matches_irvine_at_second_order():
    cat = band_mesh.catenary_sweep(band_mesh.QUICK_CATENARY)
    assert cat["exact"]["sag"] == pytest.approx(0.13020, abs=1e-5)
    assert cat["orders"]["sag"] == pytest.approx(2.0, abs=0.1)     # measured 2.00
    assert cat["orders"]["H"] == pytest.approx(2.0, abs=0.15)
    assert cat["rows"][-1]["err_sag"] < 3e-4                        # 48 elements: 2.1e-4


# ---------------------------------------------------------------------------- pitch length
def test_pitch_fluctuation_grows_with_the_pitch_at_the_same_mean_load():
    res = pitch_length.run_sweep(pitch_length.QUICK_COUNTS, steps=24)
    rows = res["rows"]
    assert [r["pitches"] for r in rows] == [12, 24, 48] and all("error" not in r for r in rows)
    load = res["case"].load
    for r in rows:
        # heights balanced on the pitch-averaged loads
        assert abs(r["F4_mean"] - load) <= 5e-3 * load
        # the pitch passage: nearly all of the fluctuation is at v / d
        assert r["fundamental_share"] > 0.95
        assert r["f_pitch"] == pytest.approx(11.0 / r["pitch"])
    pp = [r["F4_pp"] for r in rows]
    assert pp[0] > pp[1] > pp[2]                    # longer pitch, larger fluctuation
    assert pp[2] < 0.1 * pp[0]                      # measured 44 / 18 / 1.5 kN
    assert pp[1] == pytest.approx(18.4e3, rel=0.1)  # the M1A1's 0.19 m pitch
    assert all(r["A1"] == pytest.approx(r["F4_pp"] / 2, rel=0.1) for r in rows)


def test_rolling_over_a_pitch_is_periodic_and_repeatable():
    case = sweeps.ground_case()
    track = case.pitch_track(pitch=case.ground_length / 24)
    q, _ = case.settle(case.segment(track))
    # the recorded window is one period: rolling on by one pitch gives the same forces
    from exudyn_twt.vehicles.vehicle_model import one_way, rolling_table
    d = track.pitch
    t, table = rolling_table(q, case.wheel.radius, 1.0, 2.0 * d, d / 16)
    f = one_way(case.segment(track), t, table).forces[:, :, 1]
    assert np.allclose(f[24], f[8], rtol=2e-3)
    rec = pitch_length.roll_one_pitch(case, track, q, steps=16)
    assert np.allclose(rec["forces"][:, :, 1], f[8:24], rtol=1e-9)
    assert rec["travel"][-1] == pytest.approx(15 * d / 16)


# ---------------------------------------------------------------------------- stiffness
@pytest.mark.parametrize("kind", ["band", "pitch"])
def test_zero_stiffness_limit_is_the_string(stiffness_quick, kind):
    rows = {r["factor"]: r for r in stiffness_quick[kind]["rows"]}
    string, soft = rows[0.0], rows[1e-3]
    for key in [f"Fz{i}" for i in range(1, 8)] + ["T_max", "ground_Fz", "sink_centre"]:
        assert soft[key] == pytest.approx(string[key], rel=2e-4), key
    # the string itself: the same as a segment built with no bending at all
    case = stiffness_quick["case"]
    fam = stiffness_quick[kind]
    track = case.band(0.0) if kind == "band" else case.pitch_track(pin_stiffness=0.0)
    assert not track.has_bending
    sol = case.segment(track, stiffness.QUICK_BAND_ELEMENTS).solve(fam["fixed_states"])
    assert sol.forces[3, 1] == pytest.approx(string["Fz4"], rel=1e-9)


@pytest.mark.parametrize("kind", ["band", "pitch"])
def test_stiffer_track_spreads_the_load_monotonically(stiffness_quick, kind):
    fam = stiffness_quick[kind]
    rows = [r for r in fam["rows"] if r["factor"] >= 1.0]
    assert [r["factor"] for r in rows] == [1.0, 10.0, 100.0, 1000.0]
    load = stiffness_quick["case"].load
    # the fixed states are those of the default: every wheel carries the load there
    assert all(abs(rows[0][f"Fz{i}"] - load) < 1e-6 * load for i in range(1, 8))
    fz4 = [r["Fz4"] for r in rows]
    tmax = [r["T_max"] for r in rows]
    sink = [r["sink_centre"] for r in rows]
    assert all(a < b for a, b in zip(fz4, fz4[1:]))         # pressed harder into the soil at fixed heights
    assert all(a > b for a, b in zip(tmax, tmax[1:]))       # bending carries what tension carried
    assert all(a > b for a, b in zip(sink, sink[1:]))       # settled: the load spreads, the wheels sink less
    # 10 x the default already matters: more than 5 % on the centre wheel
    assert fz4[1] > 1.05 * fz4[0]


def test_default_stiffness_sits_below_the_transition(stiffness_quick):
    band = {r["factor"]: r for r in stiffness_quick["band"]["rows"]}
    pitch = {r["factor"]: r for r in stiffness_quick["pitch"]["rows"]}
    # band: the default changes the wheel loads by < 1 % from the string; bending length 15 mm
    assert abs(band[1.0]["Fz4"] / band[0.0]["Fz4"] - 1) < 0.01
    assert band[1.0]["bending_length"] == pytest.approx(0.015, abs=0.001)
    # pitch: pin stiffness / (tension x pitch) = 0.1 at the default, about 1 at 10 x
    assert pitch[1.0]["pin_ratio"] == pytest.approx(0.1, abs=0.01)
    assert 0.03 < abs(pitch[1.0]["Fz4"] / pitch[0.0]["Fz4"] - 1) < 0.08     # measured 5.2 %


# ---------------------------------------------------------------------------- command lines
def test_script_writes_csv_and_png_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "res"
    assert pitch_length.main(["--out", str(out), "--pitches", "16", "24", "--steps", "12"]) == 0
    csv_text = (out / "pitch_length.csv").read_text()
    assert csv_text.startswith("pitches,pitch,") and len(csv_text.splitlines()) == 3
    assert (out / "pitch_length.png").stat().st_size > 10_000
    assert "F4 p-p kN" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        pitch_length.main(["--out", str(out), "--pitches", "16", "--steps", "12"])
    assert exc.value.code == 2
    assert (out / "pitch_length.csv").read_text() == csv_text
    assert "--overwrite" in capsys.readouterr().err


@pytest.mark.parametrize("script, argv, match", [
    ("band_mesh", ["--elements", "1", "10"], "integer >= 2"),
    ("band_mesh", ["--elements", "10", "100", "--reference", "50"], "--reference must exceed"),
    ("band_mesh", ["--bending-stiffness", "-3"], "--bending-stiffness"),
    ("pitch_length", ["--pitches", "1"], "integers >= 2"),
    ("pitch_length", ["--speed", "0"], "--speed"),
    ("stiffness", ["--factors", "1", "-1"], ">= 0"),
    ("stiffness", ["--factors", "nan"], ">= 0"),
])
def test_bad_input_exits_2_before_writing(tmp_path, capsys, script, argv, match):
    out = tmp_path / "never"
    mod = {"band_mesh": band_mesh, "pitch_length": pitch_length, "stiffness": stiffness}[script]
    with pytest.raises(SystemExit) as exc:
        mod.main(["--out", str(out)] + argv)
    assert exc.value.code == 2
    assert match in capsys.readouterr().err
    assert not out.exists()
