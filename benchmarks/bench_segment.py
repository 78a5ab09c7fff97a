"""Time per warm-started `TrackSegment.solve` (forces + Jacobian + damping).

A 7-wheel M1A1-like segment on LETE sand rolls forward at 5 m/s with 0.2 % slip (traction well below the pretension) over a
gentle bump, one solve and one commit per 1 ms step, as inside an implicit integrator
(where the Newton iterates of one step are even closer to each other). Prints
microseconds per call for a 24-element pitch track and for band meshes of 20, 150 and
600 elements, and the cost ratios 150/24 and 600/150.

Also: the commit, a free span (`TrackSpan.solve`), the same runs on the Python reference
path (``fast=False``) and how often the fast path fell back to it.

Run: ``python benchmarks/bench_segment.py [--steps 300] [--repeat 3] [--reference]`` (best of
the repeats: the machine's speed varies between runs). Times are this thread's CPU time
(`time.thread_time`, so time slices given to other processes of a shared machine do not
count; ``--wall`` for `time.perf_counter`): the mean over the steps of a run and, less
sensitive to a busy machine, the median of the steps' times, each the best of the repeats. The first-call compile time is
measured with ``python benchmarks/bench_segment.py --compile`` in a fresh process (cold
disk cache: ``NUMBA_CACHE_DIR`` pointing at an empty folder; warm: the second such call).
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

# measure the checkout this file is in (run as a script, sys.path[0] is benchmarks/, and an
# installed exudyn_twt elsewhere would be imported instead)
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import exudyn_twt as twt  # noqa: E402
from exudyn_twt.terramechanics import soils  # noqa: E402
from exudyn_twt.terramechanics.terrain import Terrain  # noqa: E402
from exudyn_twt.vehicles.vehicle import load_vehicle  # noqa: E402

# the M1A1's roadwheels and station spacing (models/vehicles/m1a1.toml); the track of the
# benchmark case (EA 2e7 N, 100 kg/m, 5e4 N pretension, 2e8 N/m^2 contact) is this
# benchmark's own, kept so that its numbers compare with the earlier closing notes
_M1A1 = load_vehicle("m1a1")
RADIUS = _M1A1.roadwheel.radius
SPACING = float(np.diff(np.sort([a.wheel_centre[0] for a in _M1A1.stations_rear_to_front]))[0])
CLOCK = time.thread_time


def make(pitch, elements, fast=True, track_options=None, soil=True, memory=False):
    """The benchmark's segment and its wheel states; ``track_options``: extra `Track` keywords,
    ``soil=False``: no ground contact (`bench_floors.py`), ``memory``: a soil memory (Wong's
    repeated loading, LETE sand's unloading stiffness)."""
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=1.27, pitch=pitch, **(track_options or {}))
    wheels = [twt.Wheel(RADIUS, 2e8) for _ in range(7)]
    q = np.column_stack([np.arange(7) * SPACING, np.full(7, RADIUS - 0.012), np.zeros(7)])
    ground = {"soil": soils.get("LETE sand"), "terrain": Terrain.trapezoid(2.0, 0.02, 1.0, 1.0)} if soil else {}
    if memory:
        ground["soil_memory"] = True
    seg = twt.TrackSegment(wheels, track, q, elements=elements, pretension=5e4, fast=fast, **ground)
    return seg, q


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text}")
    return v


def run(pitch, elements, steps, dt=1e-3, speed=5.0, slip=0.002, fast=True, **make_options):
    """Returns (us per solve, us per commit, mean Newton iterations, elements, min tension,
    fallbacks to the reference path, median us per solve, median us per commit); the first
    two are means over the steps. ``make_options``: keywords of `make`."""
    seg, q = make(pitch, elements, fast, **make_options)
    qd = np.zeros_like(q)
    qd[:, 0] = speed
    qd[:, 2] = -speed / (RADIUS * (1.0 - slip))
    seg.commit(seg.solve(q))
    iters = []
    for _ in range(20):                         # settle the shear field before timing
        q = q + qd * dt
        sol = seg.solve(q, qd, dt)
        seg.commit(sol)
    ref0 = seg.stats.reference
    t_solve, t_commit = np.zeros(steps), np.zeros(steps)
    clock = CLOCK
    for k in range(steps):
        q = q + qd * dt
        t0 = clock()
        sol = seg.solve(q, qd, dt)
        t1 = clock()
        seg.commit(sol)
        t_commit[k] = clock() - t1
        t_solve[k] = t1 - t0
        iters.append(sol.iterations)
    return (t_solve.mean() * 1e6, t_commit.mean() * 1e6, float(np.mean(iters)), sol.nodes.shape[0] - 1,
            float(sol.tension.min()), seg.stats.reference - ref0, float(np.median(t_solve)) * 1e6,
            float(np.median(t_commit)) * 1e6)


def make_span(fast=True):
    """The benchmark's free span (an idler to a return roller) and its wheel states."""
    track = twt.Track(EA=8e7, mass_per_length=190.0, width=1.27, pitch=0.19)
    q = np.array([[3.1, 0.5, 0.0], [1.0, 0.75, 0.0]])
    span = twt.TrackSpan(twt.Wheel(0.32, 3e8), twt.Wheel(0.12, 3e8), track, q, pretension=4e4)
    span.fast = fast
    return span, q


def span_us(calls=20000):
    """Microseconds per `TrackSpan.solve` (forces and Jacobian of a free span)."""
    span, q = make_span()
    span.solve(q)
    t0 = CLOCK()
    for _ in range(calls):
        span.solve(q)
    return (CLOCK() - t0) / calls * 1e6


def compile_time():
    """Seconds from the first solve to the end of the first warm pitch solve, a forces-only
    solve and a free span (this process): (wall clock, this process's CPU time)."""
    t0 = time.perf_counter()
    c0 = time.process_time()
    seg, q = make(0.19, 24)
    seg.commit(seg.solve(q))
    qd = np.zeros_like(q)
    qd[:, 0] = 5.0
    qd[:, 2] = -5.0 / RADIUS
    seg.commit(seg.solve(q + qd * 1e-3, qd, 1e-3))
    seg.solve(q + 2e-3 * qd, qd, 1e-3, jacobian=False)
    twt.TrackSpan(twt.Wheel(0.3, 1e8), twt.Wheel(0.3, 1e8), seg.track, q[:2]).solve(q[:2])
    return time.perf_counter() - t0, time.process_time() - c0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=positive_int, default=300)
    ap.add_argument("--repeat", type=positive_int, default=3, help="runs per mesh; the fastest is reported")
    ap.add_argument("--reference", action="store_true", help="also time the Python reference path")
    ap.add_argument("--compile", action="store_true", help="only report the first-call time of this process")
    ap.add_argument("--wall", action="store_true", help="wall-clock time instead of this thread's CPU time")
    ap.add_argument("--soil-memory", action="store_true",
                    help="also time each mesh with a soil memory (Wong's repeated loading)")
    ap.add_argument("--cases", default="pitch24,band20,band150,band600",
                    help="comma-separated meshes to time (default all: pitch24,band20,band150,band600)")
    args = ap.parse_args(argv)
    global CLOCK
    CLOCK = time.perf_counter if args.wall else time.thread_time
    if args.compile:
        wall, cpu = compile_time()
        print(f"first warm solve incl. compilation / cache load: {wall:.2f} s ({cpu:.2f} s CPU)")
        return
    known = {"pitch24": ("pitch 24 (adaptive)", 0.19, 24), "band20": ("band 20", None, 20),
             "band150": ("band 150", None, 150), "band600": ("band 600", None, 600)}
    try:
        cases = [known[c.strip()] for c in args.cases.split(",")]
    except KeyError as exc:
        ap.error(f"--cases: unknown mesh {exc.args[0]!r}; known: {', '.join(known)}")
    out = {}
    paths = (True, False) if args.reference else (True,)
    variants = (False, True) if args.soil_memory else (False,)
    print(f"{'mesh':<22}{'path':>10}{'elements':>9}{'us/solve':>10}{'us/commit':>10}{'median':>8}{'median':>8}"
          f"{'Newton it':>11}{'min T [kN]':>12}{'fallbacks':>10}")
    for (label0, pitch, n), memory, fast in ((c, m, f) for c in cases for m in variants for f in paths):
            label = label0 + (" memory" if memory else "")
            runs = [run(pitch, n, args.steps, fast=fast, memory=memory) for _ in range(args.repeat if fast else 1)]
            us = min(r[0] for r in runs)
            uc = min(r[1] for r in runs)
            ms = min(r[6] for r in runs)
            mc = min(r[7] for r in runs)
            _, _, it, nel, tmin, fb = runs[0][:6]
            if fast:
                out[label] = us
            print(f"{label:<22}{'fast' if fast else 'reference':>10}{nel:>9}{us:>10.1f}{uc:>10.1f}{ms:>8.1f}{mc:>8.1f}"
                  f"{it:>11.2f}"
                  f"{tmin / 1e3:>12.1f}{fb if fast else '-':>10}")
    print(f"free span (TrackSpan.solve): {min(span_us() for _ in range(args.repeat)):.2f} us")
    for a, b, what in (("band 150", "pitch 24 (adaptive)", ""), ("band 600", "band 150", "  (linear: 4.0)")):
        if a in out and b in out:
            print(f"cost ratio {a} / {b}: {out[a] / out[b]:.2f}{what}")


if __name__ == "__main__":
    main()
