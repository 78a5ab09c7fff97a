"""Adaptive pitch mesh at speed: a pin must never reach A or B inside a frozen step."""
from __future__ import annotations

import numpy as np
import pytest

import exudyn_twt as twt
from exudyn_twt.terramechanics.terrain import Terrain

RADIUS = 0.3175


@pytest.mark.parametrize("speed", [10.0, 20.0, -12.0])
def test_rolling_faster_than_the_merge_margin_keeps_every_element(speed):
    # 2 ms steps: the rim moves 2-4 cm per step, more than min_pitch_fraction x pitch
    # (0.1 x 0.19 m = 1.9 cm); before the commit's travel margin the first pin reached A
    # within a step (element of zero length, every later step failed)
    dt, n = 2e-3, 120
    q = np.array([[0.0, RADIUS - 0.02, 0.0], [1.52, RADIUS - 0.02, 0.0]])
    seg = twt.TrackSegment([twt.Wheel(RADIUS, 2e8)] * 2, twt.Track(EA=8e7, mass_per_length=110.0, width=1.27,
                                                                   pitch=0.19),
                           q, soil="LETE sand", terrain=Terrain.flat(), pretension=2e4)
    seg.commit(seg.solve(q))
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = speed, -speed / RADIUS
    shortest = np.inf
    for k in range(n):
        q = q + qd * dt
        sol = seg.solve(q, qd, dt)
        shortest = min(shortest, float(np.diff(sol.s).min()))
        seg.commit(sol)
    assert shortest > 0.0
    assert abs(q[0, 0]) == pytest.approx(abs(speed) * dt * n)
