"""How far below today's cost a warm segment solve could go if parts of its physics were dropped.

Issue 7's speed targets (a warm 24-pitch solve with Jacobian and damping <= 30 us, band 150
<= 150 us) were set from a prototype with a tension-only string and a light ground model.
This script runs `bench_segment.py`'s case (7 wheels rolling on LETE sand over a
trapezoid, one warm solve and one commit per 1 ms step) with parts of the model taken out,
to show which part a target below today's cost would have to give up:

- ``full``: the shipped model (kink springs, soil with 3 Gauss points per soil part);
- ``no bending``: ``bending_stiffness=0`` (band) or ``pin_stiffness=0`` (pitch);
- ``ground 2 / 1 points``: the soil quadrature cut to 2 or 1 Gauss points per part (an
  experiment only: this script overrides the module constant ``_GAUSS_GROUND`` before the
  segments are built; it is not an option of the package). The wheel forces' change
  against ``full`` is printed;
- ``no soil``: no ground contact at all (the track hangs from the wheels, so the band cases
  have no Newton iterations and are not comparable);
- for every variant, the mean time of a solve spent in Python around the compiled call
  (`_fast.solve_kernel`, whose time includes numba's argument dispatch).

Times are median thread CPU microseconds per solve, the best of ``--repeat`` runs.

    python benchmarks/bench_floors.py [--steps 300] [--repeat 3]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_segment  # noqa: E402
import exudyn_twt.element.core.compiled as compiled  # noqa: E402
import exudyn_twt.element.core.soil as core_soil  # noqa: E402
from exudyn_twt.element import _fast  # noqa: E402

CASES = (("pitch 24", 0.19, 24, 30.0), ("band 150", None, 150, 150.0))
VARIANTS = ("full", "no bending", "ground 2 points", "ground 1 point", "no soil", "no soil, no bending")
_GAUSS_3 = core_soil._GAUSS_GROUND
_KERNEL = _fast.solve_kernel


class _KernelClock:
    """Times `_fast.solve_kernel` (thread CPU time summed over the calls) while installed in
    its place on the module, where `exudyn_twt.element.core.compiled` looks it up at each call."""

    def __init__(self):
        self.seconds = 0.0
        self.calls = 0

    def __call__(self, *args):
        t0 = time.thread_time()
        out = _KERNEL(*args)
        self.seconds += time.thread_time() - t0
        self.calls += 1
        return out


def _make_options(variant: str, pitch) -> dict:
    """`bench_segment.make`'s keywords for the variant's track and ground."""
    bend = ({"bending_stiffness": 0.0} if pitch is None else {"pin_stiffness": 0.0}) if "no bending" in variant else None
    return {"track_options": bend, "soil": "no soil" not in variant}


def _quadrature(variant: str):
    points = 2 if "2 points" in variant else 1 if "1 point" in variant else 3
    return np.polynomial.legendre.leggauss(points) if points != 3 else _GAUSS_3


def measure(variant: str, pitch, elements: int, steps: int, repeat: int):
    """(median us per solve, mean us per solve outside the compiled call, Newton iterations,
    the wheel forces of a static solve [N])."""
    g = _quadrature(variant)
    core_soil._GAUSS_GROUND = compiled._GAUSS_GROUND = g
    clock = _KernelClock()
    options = _make_options(variant, pitch)
    _fast.solve_kernel = clock
    try:
        best = None
        for _ in range(repeat):
            clock.seconds, clock.calls = 0.0, 0
            r = bench_segment.run(pitch, elements, steps, **options)
            inside = clock.seconds / max(clock.calls, 1) * 1e6
            if best is None or r[6] < best[0]:
                best = (r[6], r[0] - inside, r[2])
        seg, q = bench_segment.make(pitch, elements, **options)
        forces = seg.solve(q).forces[:, :2].copy()
    finally:
        _fast.solve_kernel = _KERNEL
        core_soil._GAUSS_GROUND = compiled._GAUSS_GROUND = _GAUSS_3
    return (*best, forces)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=bench_segment.positive_int, default=300)
    ap.add_argument("--repeat", type=bench_segment.positive_int, default=3,
                    help="runs per variant; the fastest median is reported")
    args = ap.parse_args(argv)
    print(f"{'case':<10}{'variant':<22}{'median us':>10}{'Python':>8}{'Newton it':>11}"
          f"{'max dF/F':>10}{'target':>8}")
    for label, pitch, elements, target in CASES:
        ref = None
        for variant in VARIANTS:
            us, python, it, forces = measure(variant, pitch, elements, args.steps, args.repeat)
            if variant == "full":
                ref = forces
            change = "" if "soil" in variant or ref is None else \
                f"{np.max(np.abs(forces - ref)) / np.max(np.abs(ref)):.1e}"
            print(f"{label:<10}{variant:<22}{us:>10.1f}{python:>8.1f}{it:>11.2f}{change:>10}"
                  f"{target:>8.0f}")


if __name__ == "__main__":
    main()
