"""Figures a reader can read (issue 15), checked through the matplotlib objects of
synthetic data: one pressure scale, in kPa, for every snapshot of a run, the pressure
drawn as colour and not as depth."""
from __future__ import annotations

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.collections import LineCollection

from exudyn_twt import run as R
from exudyn_twt.courses import get_course, profile4_like_features
from exudyn_twt.plotting import plot_vehicle_frame
from exudyn_twt.vehicle import load_vehicle
from test_run_figures import _fabricated_frame, checked_figures  # noqa: F401 - checked_figures: a fixture


@pytest.fixture(scope="module")
def veh():
    return load_vehicle("m1a1")


@pytest.fixture(scope="module")
def seg_length(veh):
    c = np.array([a.wheel_centre for a in veh.stations])
    return float(np.hypot(*(c[0] - c[-1])))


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
