"""Figures a reader can read (issue 15, items 12-15), checked through the matplotlib objects
of synthetic data: the 4th-wheel force of a long run as a min/max envelope with the
Figs. 13-15 windows zoomed (Fig. 17); the spectrum of the whole history (Fig. 18); no
promise of Figs. 13-15 on a course without their features; one pressure scale, in kPa,
for every snapshot of a run, the pressure drawn as colour and not as depth; one colour per
model in every comparison figure and spectrum, the reference on top, legends outside the
data."""
from __future__ import annotations

import re

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.colors import to_hex
from matplotlib.lines import Line2D

from exudyn_twt.studies import compare as C
from exudyn_twt.runs import run as R
from exudyn_twt.terramechanics.courses import get_course, profile4_like_features
from exudyn_twt.runs.plotting import MODEL_COLOURS, REFERENCE_ZORDER, model_colours, plot_dense_series, plot_vehicle_frame
from exudyn_twt.studies.study import StudyResults, Variant, VariantResult
# fixtures of the figures' tests: checked_figures (every saved figure), veh (the M1A1), seg_length [m]
from test_run_figures import A, DT, _fabricated_frame, checked_figures, seg_length, veh  # noqa: F401

PROMISE = re.compile(r"Figs?\. ?1[3-5]")       # "Fig. 13", "Figs. 13-15", ...


def _samples(veh, duration: float):
    """In-memory timeseries columns (keyed as VehicleRun.samples() keys them, by position in
    SAMPLE_COLUMNS) of a vehicle at constant acceleration with a 4th-wheel force carrying the
    pitch passage; and the ground segment centre X per row."""
    t = np.arange(0.0, duration + 1e-9, DT)
    x = 0.5 * A * t * t
    fz = 9e4 + 4e4 * np.sin(2 * np.pi * x / veh.track.pitch) + 5e3 * np.sin(2 * np.pi * 0.7 * t)
    cols = R.SAMPLE_COLUMNS
    d = {c: np.zeros(t.size) for c in cols}
    # t, hull_x, hull_z, pitch, speed, wheel4_z, then the stations' Fz (station 4 at 6 + 3)
    d[cols[0]], d[cols[1]], d[cols[2]], d[cols[4]], d[cols[5]], d[cols[9]] = t, x, 1.1 + 0 * t, A * t, 0.3 + 0 * t, fz
    return d, x, fz


def _texts(fig) -> list[str]:
    out = [fig.get_suptitle()] if hasattr(fig, "get_suptitle") else []
    for ax in fig.axes:
        out += [ax.get_title(), *(t.get_text() for t in ax.texts)]
    return out


def _overlaps(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def _legends_clear_of_the_data(fig) -> None:
    """Every legend lies outside every axes."""
    canvas = FigureCanvasAgg(fig)                  # the figure was closed after saving
    canvas.draw()
    renderer = canvas.get_renderer()
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    assert legends
    for leg in legends:
        box = leg.get_window_extent(renderer)
        for ax in fig.axes:
            assert not _overlaps(box, ax.get_window_extent(renderer)), f"legend over the data of {ax.get_title()!r}"


# ---------------------------------------------------------------------------
# item 12: Fig. 17
# ---------------------------------------------------------------------------

def test_dense_series_keeps_every_peak_and_a_short_one_stays_a_line():
    fig, ax = plt.subplots()
    t = np.arange(0.0, 30.0, DT)
    y = np.sin(2 * np.pi * 31.0 * t) * (1 + t)
    long = plot_dense_series(ax, t, y, color="tab:blue", bins=450, label="F")
    assert long["kind"] == "envelope" and long["bin_time"] == pytest.approx(30.0 / 450, rel=1e-3)
    band = next(c for c in ax.collections if isinstance(c, PolyCollection))
    v = np.concatenate([p.vertices for p in band.get_paths()])
    assert v[:, 1].max() == pytest.approx(y.max()) and v[:, 1].min() == pytest.approx(y.min())
    assert all(len(ln.get_xdata()) <= 450 for ln in ax.lines)
    short = plot_dense_series(ax, t[:500], y[:500], color="k", bins=450)
    assert short["kind"] == "line" and len(short["artists"][0].get_xdata()) == 500
    plt.close(fig)


def test_force_figure_of_a_long_run_is_an_envelope_with_the_windows_zoomed(tmp_path, veh, seg_length,
                                                                           checked_figures):
    d, x, fz = _samples(veh, 30.0)
    snaps = [{"name": "fig13b_broad_bump_summit", "figure": "13b", "t": 12.2},
             {"name": "fig14_small_bumps", "figure": "14", "t": 17.6}]
    summary = {}
    R._figures(tmp_path, veh, summary, None, profile4_like_features(), seg_length, snaps, data=d,
               centre_x=x)
    fig = checked_figures["wheel4_force.png"]["figure"]
    main, *zooms = fig.axes
    # the whole run: a band from the per-bin minimum to maximum (no 7500-point line), every peak kept
    bands = [c for c in main.collections if isinstance(c, PolyCollection)]
    assert bands and all(len(ln.get_xdata()) < 1000 for ln in main.lines)
    top = max(np.concatenate([p.vertices for p in c.get_paths()])[:, 1].max() for c in bands)
    assert top == pytest.approx(fz.max() / 1e3)
    # a second row: one zoom per window, over the window, on the main panel's force scale
    windows = summary["figure_windows"]
    assert [ax.get_title().split(":")[0] for ax in zooms] == list(windows) == ["Fig. 13", "Fig. 14", "Fig. 15"]
    for ax, (t0, t1) in zip(zooms, windows.values()):
        assert ax.get_xlim() == pytest.approx((t0, t1))
        assert ax.get_ylim() == pytest.approx(main.get_ylim())
    assert checked_figures["wheel4_force.png"]["axes_vlines"][1:3] == [[12.2], [17.6]]     # the snapshots
    assert "Figs. 13, 14, 15" in main.get_title()


def test_force_figure_promises_only_the_windows_the_run_reached(tmp_path, veh, seg_length, checked_figures):
    d, x, _ = _samples(veh, 14.0)                 # into the broad bump's passage only
    summary = {}
    R._figures(tmp_path, veh, summary, None, profile4_like_features(), seg_length, [], data=d, centre_x=x)
    fig = checked_figures["wheel4_force.png"]["figure"]
    assert list(summary["figure_windows"]) == ["Fig. 13"] and len(fig.axes) == 2
    title = fig.axes[0].get_title()
    assert "the passage of Fig. 13" in title and "14" not in title and "15" not in title and "snapshots" not in title


# ---------------------------------------------------------------------------
# item 15: Fig. 18; titles on a course without the paper's features
# ---------------------------------------------------------------------------

def test_spectrum_is_of_the_whole_history_with_the_window_as_a_second_panel(tmp_path, veh, seg_length,
                                                                            checked_figures):
    d, x, fz = _samples(veh, 30.0)
    summary = {}
    R._figures(tmp_path, veh, summary, None, profile4_like_features(), seg_length, [], data=d, centre_x=x)
    whole, window = checked_figures["wheel4_spectrum.png"]["figure"].axes
    n = fz.size
    # the lowest frequency drawn is the whole history's resolution 1 / (n dt), the window's 1 / 5 s
    f_whole = next(ln for ln in whole.lines if len(ln.get_xdata()) > 2).get_xdata()
    f_window = next(ln for ln in window.lines if len(ln.get_xdata()) > 2).get_xdata()
    assert f_whole[0] == pytest.approx(1.0 / (n * DT)) and f_window[0] == pytest.approx(1.0 / 5.0, rel=1e-2)
    assert "whole history" in whole.get_title() and "15.0-20.0 s" in window.get_title()
    assert summary["spectrum_whole_history"]["window"] == [0.0, pytest.approx(30.0)]
    assert summary["spectrum_window"] == [15.0, 20.0]


def test_a_flat_course_figure_promises_no_figs_13_to_15(tmp_path, veh, checked_figures):
    d, x, _ = _samples(veh, 22.0)                 # reaches 15-20 s: two spectrum panels
    summary = {}
    R._figures(tmp_path, veh, summary, None, [], None, [], data=d, centre_x=x)
    for name in ("wheel4_force.png", "wheel4_spectrum.png"):
        fig = checked_figures[name]["figure"]
        assert not [s for s in _texts(fig) if PROMISE.search(s)], name
    assert len(checked_figures["wheel4_force.png"]["figure"].axes) == 1          # no zoom row
    assert "bump passage" not in summary["spectrum_lines"]


# ---------------------------------------------------------------------------
# item 13: the snapshots' pressure scale
# ---------------------------------------------------------------------------

def test_every_snapshot_of_a_run_has_the_same_kpa_scale(tmp_path, veh, seg_length, checked_figures):
    terrain = get_course("profile4_like")
    snaps = R.paper_snapshots(profile4_like_features(), seg_length)[:4]
    frames = []
    for k, (snap, factor) in enumerate(zip(snaps, (0.4, 1.0, 2.7, 1.3))):
        fr = _fabricated_frame(10.0 + k, snap.x, terrain, veh, 5.0)
        fr["gp"] = fr["gp"] * factor                   # peaks of 120 .. 810 kPa
        frames.append((fr, snap))
    records, errors = R.draw_snapshots(tmp_path, terrain, frames)
    assert not errors
    top = R.snapshot_pressure_top([fr for fr, _ in frames])
    assert top >= 1.1 * 810.0 and {r["pressure_scale_kpa"] for r in records} == {top}
    for rec in records:
        fig = checked_figures[rec["file"]]["figure"]
        bars = [ax for ax in fig.axes if ax.get_ylabel() == "ground pressure [kPa]"]     # the colour bar
        assert len(bars) == 1 and bars[0].get_ylim() == pytest.approx((0.0, top))
        panel = next(ax for ax in fig.axes if ax.get_ylabel() == "pressure [kPa]")
        assert panel.get_ylim() == pytest.approx((0.0, top))


def test_pressure_is_drawn_as_colour_not_as_depth(veh):
    """Twice the pressure changes the colours under the track, not where anything is drawn."""
    terrain = get_course("profile4_like")
    frame = _fabricated_frame(10.0, 25.0, terrain, veh, 5.0)

    def geometry(gp):
        fig, ax = plt.subplots()
        plot_vehicle_frame(ax, None, {**frame, "gp": gp}, terrain, xlim=(21.0, 29.0), pressure_top=1000.0)
        shapes = [p.get_path().transformed(p.get_patch_transform()).vertices for p in ax.patches]
        shapes += [np.asarray(s) for c in ax.collections if isinstance(c, LineCollection) for s in c.get_segments()]
        colours = [c.get_colors() for c in ax.collections if isinstance(c, LineCollection)]
        plt.close(fig)
        return shapes, colours

    shapes1, colours1 = geometry(frame["gp"])
    shapes2, colours2 = geometry(2.0 * frame["gp"])
    assert len(shapes1) == len(shapes2)
    for a, b in zip(shapes1, shapes2):
        np.testing.assert_allclose(a, b)
    assert colours1 and not np.allclose(colours1[0], colours2[0])


# ---------------------------------------------------------------------------
# item 14: comparison plots
# ---------------------------------------------------------------------------

def _result(name, track, mode, t, force):
    return VariantResult(Variant(name, track=track, mode=mode), "ok", None, 1.0, t, force, np.full(t.size, 6.0),
                         {}, 0, "here")


@pytest.fixture(scope="module")
def study_results():
    """Synthetic series of the four track models, both modes, window and course (as twt compare names them)."""
    t = np.arange(0.0, 30.0, DT)
    res = {}
    for k, tr in enumerate(("adaptive", "band", "fixed", "stiff")):
        force = 9e4 + (2e4 - 3e3 * k) * np.sin(2 * np.pi * 31.6 * t) + 1e3 * k
        for m in ("one-way", "coupled"):
            for rng in C.RANGES:
                name = C._name(m, rng, tr)
                res[name] = _result(name, tr, "coupled" if m == "coupled" else "one-way", t, force)
    return StudyResults(res, 0.19)


def _series(fig):
    """(model, colour, zorder) of every drawn series artist of the figure's data axes."""
    out = []
    for ax in fig.axes:
        for art in [*ax.lines, *ax.collections]:
            lab = art.get_label()
            if lab.startswith("_"):
                continue
            model = lab.split(":")[0].split(" (")[0]
            colour = art.get_color() if isinstance(art, Line2D) else art.get_facecolor()[0]
            out.append((model, to_hex(colour), art.get_zorder(), ax))
    return out


def test_compare_figures_one_colour_per_model_reference_on_top(tmp_path, study_results, checked_figures):
    tracks = ["adaptive", "band", "fixed", "stiff"]
    files = C._figures(tmp_path, study_results, ("one-way", "coupled"), tracks, (15.0, 20.0), 30.0, 0.2)
    assert {p.name for p in files} == {*C.FIGURES.values(), "spectra_window.png", "spectra_course.png"}
    seen: dict[str, set] = {}
    for p in files:
        fig = checked_figures[p.name]["figure"]
        series = _series(fig)
        for model, colour, _, _ in series:
            seen.setdefault(model, set()).add(colour)
        for ax in {id(s[3]): s[3] for s in series}.values():
            mine = [s for s in series if s[3] is ax]
            ref = [z for m, _, z, _ in mine if m == "adaptive"]
            other = [z for m, _, z, _ in mine if m != "adaptive"]
            assert ref and other and min(ref) > max(other), p.name           # the reference on top
        _legends_clear_of_the_data(fig)
    assert {m: c for m, (c,) in ((m, tuple(cs)) for m, cs in seen.items())} == \
        {m: to_hex(MODEL_COLOURS[m]) for m in tracks}                          # one colour each, everywhere
    # one mode: narrower figures, nothing clipped (checked_figures)
    C._figures(tmp_path, study_results, ("coupled",), tracks, (15.0, 20.0), 30.0, 0.2)


def test_study_plots_give_a_variant_one_colour_and_the_reference_the_top(tmp_path, checked_figures):
    t = np.arange(0.0, 4.0, DT)
    res = StudyResults({n: _result(n, "adaptive", "coupled", t, 1e5 + k * 1e4 * np.sin(2 * np.pi * 30 * t))
                        for k, n in enumerate(("ref", "soft", "band"))}, 0.19)
    res.plot_forces(tmp_path / "forces.png", reference="ref")
    res.plot_spectra(tmp_path / "spectra.png", reference="ref")
    colours = model_colours(["ref", "soft", "band"])
    assert colours["band"] == MODEL_COLOURS["band"] and len(set(colours.values())) == 3
    for name in ("forces.png", "spectra.png"):
        fig = checked_figures[name]["figure"]
        series = _series(fig)
        assert {(m, c) for m, c, _, _ in series} == {(m, to_hex(c)) for m, c in colours.items()}
        assert [z for m, _, z, _ in series if m == "ref"] == [REFERENCE_ZORDER]
        assert max(z for m, _, z, _ in series if m != "ref") < REFERENCE_ZORDER
        _legends_clear_of_the_data(fig)
