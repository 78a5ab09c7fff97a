"""Time per warm-started `TrackSegment.solve` (forces + Jacobian + damping).

A 7-wheel M1A1-like segment on LETE sand rolls forward at 5 m/s with 0.2 % slip (traction well below the pretension) over a
gentle bump, one solve and one commit per 1 ms step, as inside an implicit integrator
(where the Newton iterates of one step are even closer to each other). Prints
microseconds per call for a 24-element pitch track and for band meshes of 20, 150 and
600 elements, and the cost ratios 150/24 and 600/150.

Run: ``python benchmarks/bench_segment.py [--steps 300] [--repeat 3]`` (best of the repeats:
the machine's speed varies between runs)
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import exudyn_twt as twt
from exudyn_twt import soils
from exudyn_twt.terrain import Terrain

RADIUS, SPACING = 0.3175, 0.76


def make(pitch, elements):
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=1.27, pitch=pitch)
    wheels = [twt.Wheel(RADIUS, 2e8) for _ in range(7)]
    q = np.column_stack([np.arange(7) * SPACING, np.full(7, RADIUS - 0.012), np.zeros(7)])
    terrain = Terrain.trapezoid(2.0, 0.02, 1.0, 1.0)
    seg = twt.TrackSegment(wheels, track, q, soil=soils.get("LETE sand"), terrain=terrain,
                           elements=elements, pretension=5e4)
    return seg, q


def run(pitch, elements, steps, dt=1e-3, speed=5.0, slip=0.002):
    seg, q = make(pitch, elements)
    qd = np.zeros_like(q)
    qd[:, 0] = speed
    qd[:, 2] = -speed / (RADIUS * (1.0 - slip))
    seg.commit(seg.solve(q))
    iters = []
    for _ in range(20):                         # settle the shear field before timing
        q = q + qd * dt
        sol = seg.solve(q, qd, dt)
        seg.commit(sol)
    t0 = time.perf_counter()
    for _ in range(steps):
        q = q + qd * dt
        sol = seg.solve(q, qd, dt)
        iters.append(sol.iterations)
        seg.commit(sol)
    wall = time.perf_counter() - t0
    return wall / steps * 1e6, float(np.mean(iters)), sol.nodes.shape[0] - 1, float(sol.tension.min())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=3, help="runs per mesh; the fastest is reported")
    args = ap.parse_args(argv)
    cases = [("pitch 24 (adaptive)", 0.19, 24), ("band 20", None, 20), ("band 150", None, 150),
             ("band 600", None, 600)]
    out = {}
    print(f"{'mesh':<22}{'elements':>9}{'us/call':>10}{'Newton it':>11}{'min T [kN]':>12}")
    for label, pitch, n in cases:
        us, it, nel, tmin = min(run(pitch, n, args.steps) for _ in range(args.repeat))
        out[label] = us
        print(f"{label:<22}{nel:>9}{us:>10.0f}{it:>11.2f}{tmin / 1e3:>12.1f}")
    print(f"cost ratio band 150 / pitch 24: {out['band 150'] / out['pitch 24 (adaptive)']:.2f}")
    print(f"cost ratio band 600 / band 150: {out['band 600'] / out['band 150']:.2f}  (linear: 4.0)")


if __name__ == "__main__":
    main()
