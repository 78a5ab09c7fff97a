"""Write ``lane_change.csv``: a single lane change of 4 m to the left over 40 m (models/paths/README.md).

    python models/paths/generate_lane_change.py

Deterministic; tests/test_pursuit.py checks that the committed CSV equals this output.
"""
from __future__ import annotations

import math
from pathlib import Path

START = 20.0
"""Where the lane change begins, world x [m]: after the run-in of ``twt run --path`` (0 to 4 m/s in
4 s covers 8 m from x = 0) and 12 m more to settle on the straight."""
LENGTH = 40.0
"""Length of the lane change along x [m]."""
OFFSET = 4.0
"""Lateral offset [m], to the left (+y): about one lane width (3.5-3.75 m) plus margin."""
END = 120.0
"""Last point, world x [m]."""


def lane_change_points() -> list[tuple[float, float]]:
    """(x, y) [m]: straight on y = 0 from x = -10 m, the half-cosine y = OFFSET (1 - cos(pi u)) / 2,
    u = (x - START) / LENGTH, sampled every 1 m, then straight on y = OFFSET to END (every 5 m)."""
    pts = [(x, 0.0) for x in range(-10, int(START), 5)]
    n = int(LENGTH)
    for k in range(n + 1):
        u = k / n
        pts.append((START + LENGTH * u, 0.5 * OFFSET * (1.0 - math.cos(math.pi * u))))
    x = START + LENGTH + 5.0
    while x <= END + 1e-9:
        pts.append((x, OFFSET))
        x += 5.0
    return pts


def csv_text() -> str:
    return "x_m,y_m\n" + "".join(f"{x:.6f},{y:.6f}\n" for x, y in lane_change_points())


if __name__ == "__main__":
    Path(__file__).with_name("lane_change.csv").write_text(csv_text())
