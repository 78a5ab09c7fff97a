"""Figures of ``twt run``: position-triggered snapshots (paper Figs. 13-16), the 4th-wheel
force with the windows of Figs. 13-15 (Fig. 17), the spectrum marks (Fig. 18), no clipped
labels. Fabricated samples drive the real scheduling and drawing code; one short run
(a few seconds) checks the snapshot plumbing in a simulation."""
from __future__ import annotations

import csv
import logging
import math

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
from matplotlib.figure import Figure

from exudyn_twt.runs import run as R
from exudyn_twt.terramechanics.courses import AVERAGE_ACCELERATION, Feature, get_course, profile4_like_features
from exudyn_twt.vehicles.vehicle import load_vehicle

A = AVERAGE_ACCELERATION
DT = 0.004                       # sample interval [s]


@pytest.fixture(scope="module")
def veh():
    return load_vehicle("m1a1")


@pytest.fixture(scope="module")
def seg_length(veh):
    c = np.array([a.wheel_centre for a in veh.stations])
    return float(np.hypot(*(c[0] - c[-1])))


@pytest.fixture()
def checked_figures(monkeypatch):
    """Every figure saved while active: its file name, vertical lines (all, and per axes),
    the Figure itself, and a check that no text sticks out of the figure (each axes' tight
    bbox, with its title, labels and tick labels, each figure legend and the suptitle inside
    the figure's bbox)."""
    seen = {}
    original = Figure.savefig

    def savefig(self, fname, *args, **kw):
        out = original(self, fname, *args, **kw)
        renderer = self.canvas.get_renderer()
        box = self.bbox
        parts = [(f"axes {i}", ax.get_tightbbox(renderer)) for i, ax in enumerate(self.axes)]
        parts += [(f"legend {i}", leg.get_window_extent(renderer)) for i, leg in enumerate(self.legends)]
        if self._suptitle is not None:
            parts.append(("suptitle", self._suptitle.get_window_extent(renderer)))
        for name, bb in parts:
            assert bb.x0 >= box.x0 - 1 and bb.y0 >= box.y0 - 1 and bb.x1 <= box.x1 + 1 and bb.y1 <= box.y1 + 1, \
                f"{fname}: {name} clipped: {bb} outside {box}"
        axes_vlines = [[float(ln.get_xdata()[0]) for ln in ax.lines
                        if len(ln.get_xdata()) == 2 and ln.get_xdata()[0] == ln.get_xdata()[1]] for ax in self.axes]
        seen[str(fname).rsplit("/", 1)[-1]] = {"vlines": [x for v in axes_vlines for x in v],
                                               "axes_vlines": axes_vlines, "figure": self,
                                               "legend": [t.get_text() for ax in self.axes
                                                          if ax.get_legend() for t in
                                                          ax.get_legend().get_texts()]}
        return out

    monkeypatch.setattr(Figure, "savefig", savefig)
    return seen


def _fabricated_frame(t, xc, terrain, veh, speed):
    """A plausible sampled state at segment centre ``xc``: wheels on the terrain, pins every
    pitch, pressure humps under the wheels, idler/sprocket/rollers and spans."""
    r = veh.roadwheel.radius
    xw = xc + np.linspace(-2.28, 2.28, 7)                      # rear to front
    zw = terrain.height(xw) + r - 0.03
    q = np.column_stack([xw, zw, 0.1 * xw])
    nx = np.arange(xw[0], xw[-1] + 1e-9, veh.track.pitch)
    nodes = np.column_stack([nx, terrain.height(nx) - 0.02])
    gx = np.linspace(xw[0], xw[-1], 400)
    gp = sum(3e5 * np.exp(-((gx - x) / 0.08) ** 2) for x in xw)
    others = np.array([[xc + 3.2, 0.85, 0], [xc - 3.1, 0.6, 0], [xc + 1.1, 1.0, 0], [xc - 1.2, 1.0, 0]])
    spans = [np.array([[xw[-1], zw[-1] - r], [xc + 3.2, 0.55]]), np.array([[xc + 3.2, 1.15], [xc - 3.1, 0.95]])]
    return {"t": t, "q": q, "nodes": nodes, "gx": gx, "gp": gp, "gs": np.full_like(gx, 0.02), "others": others,
            "radii": np.array([0.3, 0.33, 0.1, 0.1]), "hull": np.array([xc + 0.01, 1.1, 0.0]), "speed": speed,
            "spans": spans, "seg_radii": np.full(7, r), "pins": True, "xc": xc}


def test_trigger_positions_follow_the_course_features(seg_length):
    feats = {f.name: f for f in profile4_like_features()}
    snaps = {s.name: s for s in R.paper_snapshots(profile4_like_features(), seg_length)}
    assert set(snaps) == {p[0] for p in R.PAPER_SNAPSHOTS}
    bb, sb, lb = feats["broad bump"], feats["small bumps"], feats["last bump"]
    assert snaps["fig13b_broad_bump_summit"].x == pytest.approx(bb.centre)
    assert snaps["fig15b_last_bump_summit"].x == pytest.approx(lb.centre)
    assert snaps["fig14_small_bumps"].x == pytest.approx(sb.centre)
    # ascending: the segment's front half [xc, xc + L/2] centred on the rising flank
    asc = snaps["fig13a_broad_bump_ascending"].x
    assert asc + seg_length / 4 == pytest.approx(0.5 * (bb.start + bb.centre))
    desc = snaps["fig15c_last_bump_descending"].x
    assert desc - seg_length / 4 == pytest.approx(lb.end - lb.ramp / 2)
    assert snaps["fig16_front_wheels_broad_bump_ascending"].zoom
    order = [snaps[p[0]].x for p in R.PAPER_SNAPSHOTS[:7]]
    assert order == sorted(order)


def test_snapshots_are_taken_when_the_segment_centre_passes_them(tmp_path, veh, seg_length, checked_figures,
                                                                 caplog):
    caplog.set_level(logging.WARNING, logger="matplotlib")
    terrain = get_course("profile4_like")
    feats = profile4_like_features()
    sched = R.SnapshotSchedule(R.paper_snapshots(feats, seg_length) + R.time_snapshots([1.0]))
    duration = 23.0                                             # ends before the last bump
    for k in range(int(duration / DT) + 1):
        t = k * DT
        xc = 0.5 * A * t * t
        for snap in sched.due(t, xc):
            rec = R._draw_snapshot(tmp_path, terrain, _fabricated_frame(t, xc, terrain, veh, A * t), snap)
            sched.taken.append(rec)
    taken = {r["name"]: r for r in sched.taken}
    assert set(taken) == {"fig13a_broad_bump_ascending", "fig13b_broad_bump_summit", "fig13c_broad_bump_descending",
                          "fig14_small_bumps", "fig16_front_wheels_broad_bump_ascending", "snapshot_t01.00"}
    for rec in sched.taken:
        assert (tmp_path / rec["file"]).stat().st_size > 10_000
        assert rec["file"] in checked_figures
        if rec["trigger_x"] is not None:
            # the first sample at or past the trigger: within one sample's travel
            assert 0.0 <= rec["segment_centre_x"] - rec["trigger_x"] <= rec["speed"] * DT + 1e-9
    bump = next(f for f in feats if f.name == "broad bump")
    assert abs(taken["fig13b_broad_bump_summit"]["hull_x"] - bump.centre) < 0.05
    assert taken["fig13b_broad_bump_summit"]["t"] == pytest.approx(math.sqrt(2 * bump.centre / A), abs=DT)
    assert taken["snapshot_t01.00"]["t"] == pytest.approx(1.0)
    missing = {r["name"]: r["reason"] for r in sched.not_taken()}
    assert set(missing) == {"fig15a_last_bump_ascending", "fig15b_last_bump_summit", "fig15c_last_bump_descending"}
    assert all("ended before" in why for why in missing.values())
    assert not [r for r in caplog.records if r.name.startswith("matplotlib")]   # e.g. "Ignoring fixed y limits"
    # a file name says which figure it is; earlier_results knows them (safety: --overwrite/refusal)
    found = {p.name for p in R.earlier_results(tmp_path)}
    assert {r["file"] for r in sched.taken} <= found


def test_a_run_starting_past_a_feature_skips_it(seg_length):
    sched = R.SnapshotSchedule(R.paper_snapshots(profile4_like_features(), seg_length))
    assert [s.name for s in sched.due(0.0, 28.0)] == []        # started past Fig. 13a/b and 16
    assert [s.name for s in sched.due(0.1, 29.6)] == ["fig13c_broad_bump_descending"]
    why = {r["name"]: r["reason"] for r in sched.not_taken()}
    assert "started past" in why["fig13a_broad_bump_ascending"] and "started past" in why["fig13b_broad_bump_summit"]


def test_snapshot_options(veh):
    # default on profile4_like: the paper's figures only
    _, _, snaps = R._snapshot_plan("profile4_like", veh, 30.0, None, True)
    assert [s.name for s in snaps] == [p[0] for p in R.PAPER_SNAPSHOTS]
    # --snapshots T ...: in addition
    _, _, snaps = R._snapshot_plan("profile4_like", veh, 30.0, [2.0, 5.0], True)
    assert [s.name for s in snaps][-2:] == ["snapshot_t02.00", "snapshot_t05.00"] and len(snaps) == 10
    # --no-paper-snapshots --snapshots T ...: only the times
    _, _, snaps = R._snapshot_plan("profile4_like", veh, 30.0, [2.0], False)
    assert [s.name for s in snaps] == ["snapshot_t02.00"]
    # a course without known features: half the duration and the end
    _, _, snaps = R._snapshot_plan("flat", veh, 4.0, None, True)
    assert [s.t for s in snaps] == [2.0, 4.0]
    assert R.course_features("profile4_like.csv") and not R.course_features("flat")


def _write_samples(out, veh, duration=30.0, fp_amp=20e3, fb_amp=12e3):
    """timeseries.csv and wheels.npz of a vehicle at constant acceleration A; the 4th-wheel
    force carries lines at the pitch and bump passage frequencies of the moment."""
    t = np.arange(0.0, duration + 1e-9, DT)
    v = A * t
    x = 0.5 * A * t * t
    pitch = veh.track.pitch
    spacing = next(f for f in profile4_like_features() if f.name == "small bumps").spacing
    fz = 9e4 + fp_amp * np.sin(2 * np.pi * x / pitch) + fb_amp * np.sin(2 * np.pi * x / spacing)
    cols = R.SAMPLE_COLUMNS
    data = np.zeros((t.size, len(cols)))
    d = dict(zip(cols, range(len(cols))))
    data[:, d["t"]] = t
    data[:, d["hull_x"]] = x
    data[:, d["hull_z"]] = 1.1
    data[:, d["speed"]] = v
    data[:, d["wheel4_z"]] = 0.3
    data[:, d["Fz_station4"]] = fz
    with open(out / "timeseries.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(R.CSV_COLUMNS)                 # the header with the units, as a run writes it
        w.writerows(data.tolist())
    q = np.zeros((t.size, 7, 3))
    q[:, :, 0] = x[:, None] + np.linspace(-2.28, 2.28, 7)[None, :]
    np.savez_compressed(out / "wheels.npz", t=t, q=q, qdot=np.zeros_like(q))
    return t, v, x


def test_force_and_spectrum_figures_mark_the_windows_and_frequencies(tmp_path, veh, seg_length, checked_figures):
    t, v, _ = _write_samples(tmp_path, veh)
    feats = profile4_like_features()
    snaps = [{"name": "fig13b_broad_bump_summit", "figure": "13b", "t": 12.2},
             {"name": "fig14_small_bumps", "figure": "14", "t": 17.6}]
    summary = {}
    R._figures(tmp_path, veh, summary, None, feats, seg_length, snaps)
    for name in ("speed.png", "displacement.png", "wheel4_force.png", "wheel4_spectrum.png"):
        assert (tmp_path / name).stat().st_size > 10_000 and name in checked_figures
    # Fig. 17: the windows from the front wheel reaching a feature to the rear wheel leaving it
    by = {f.name: f for f in feats}
    for label, fname in R.FIGURE_WINDOWS:
        f = by[fname]
        t0 = math.sqrt(2 * (f.start - seg_length / 2) / A)
        t1 = min(math.sqrt(2 * (f.end + seg_length / 2) / A), t[-1])
        assert summary["figure_windows"][label] == pytest.approx([t0, t1], abs=DT + 1e-9), label
    assert sorted(checked_figures["wheel4_force.png"]["axes_vlines"][0]) == [12.2, 17.6]    # the whole run
    # Fig. 18, second panel: v / pitch, v / bump spacing, v / wheel spacing with v the mean speed in 15-20 s
    vbar = float(np.mean(v[(t >= 15.0) & (t <= 20.0)]))
    assert summary["spectrum_mean_speed"] == pytest.approx(vbar)
    expect = {"pitch passage": vbar / veh.track.pitch, "bump passage": vbar / by["small bumps"].spacing,
              "wheel passage": vbar / abs(veh.stations[0].wheel_centre[0] - veh.stations[1].wheel_centre[0])}
    for lab, fr in expect.items():
        assert summary["spectrum_lines"][lab]["frequency"] == pytest.approx(fr)
    assert sorted(checked_figures["wheel4_spectrum.png"]["axes_vlines"][1]) == pytest.approx(sorted(expect.values()))
    legend = " ".join(checked_figures["wheel4_spectrum.png"]["legend"])
    for lab, fr in expect.items():
        assert f"{lab}" in legend and f"{fr:.1f} Hz" in legend
    # the fabricated force lines show up at the marks (the speed varies in the window, so
    # the lines are smeared: the amplitude near the mark, not the full 20 kN)
    assert summary["spectrum_lines"]["pitch passage"]["amplitude_near"] > 2e3
    assert summary["spectrum_lines"]["bump passage"]["amplitude_near"] > \
        10 * summary["spectrum_lines"]["wheel passage"]["amplitude_near"]


def test_figures_of_a_short_run_without_features(tmp_path, veh, checked_figures):
    """A run that ends early (3 s): no windows, the spectrum of the whole history only, no bump line."""
    _write_samples(tmp_path, veh, duration=3.0)
    summary = {}
    R._figures(tmp_path, veh, summary, None, [], None, [])
    assert summary["figure_windows"] == {}
    assert summary["spectrum_window"] == [0.0, pytest.approx(3.0)]
    assert set(summary["spectrum_lines"]) == {"pitch passage", "wheel passage"}
    assert len(checked_figures["wheel4_spectrum.png"]["vlines"]) == 2


def test_a_short_run_takes_its_snapshot_at_the_position(tmp_path):
    """The real run: a strong drive on flat ground with a made-up 'broad bump' 3 cm ahead;
    its summit snapshot is taken when the segment centre passes X = 0.03 m, the ascending
    ones lie behind the start (not taken), the descending one is never reached."""
    veh = load_vehicle("m1a1").with_drive({"template": "TorqueProfile", "time": [0.0, 0.05, 10.0],
                                           "torque": [0.0, 3.0e4, 3.0e4]})
    bump = Feature("broad bump", "cosine", 1.0, 1.0, 1.0, start=0.01, end=0.05, centre=0.03, height=0.0)
    out = tmp_path / "run"
    s = R.run(veh, "flat", duration=0.5, out=out, settle_time=0.4, sample_interval=0.01, progress=False,
              gif=False, course_features=[bump], snapshot_times=[0.1])
    assert s["status"] == "ok", s["error"]
    taken = {r["name"]: r for r in s["snapshots"]}
    assert set(taken) == {"fig13b_broad_bump_summit", "snapshot_t00.10"}
    rec = taken["fig13b_broad_bump_summit"]
    assert 0.0 <= rec["segment_centre_x"] - 0.03 <= max(rec["speed"], 0.05) * 0.01 + 1e-6
    assert abs(rec["hull_x"] - 0.03) < 0.02
    assert (out / "fig13b_broad_bump_summit.png").stat().st_size > 10_000
    why = {r["name"]: r["reason"] for r in s["snapshots_not_taken"]}
    assert "started past" in why["fig13a_broad_bump_ascending"]
    assert "started past" in why["fig16_front_wheels_broad_bump_ascending"]
    assert "ended before" in why["fig13c_broad_bump_descending"]
    text = (out / "summary.txt").read_text()
    assert "fig13b_broad_bump_summit (t = " in text and "snapshots not taken" in text
