"""Benchmark of the full-vehicle run (exudyn_twt.run): wall time and real-time factor.

A 5 s slice of the default job (M1A1, Profile-4-like course, LETE sand, 24-pitch
adaptive track, the vehicle file's sprocket torque), or the full 30 s run with
``--full``. Prints the wall time, the real-time factor (wall / simulated time), the
Newton iterations per step, and the calls (solves) of the ground super-element and of
the five free spans with the wall time spent inside them.

    python benchmarks/bench_vehicle.py                   # 5 s slice
    python benchmarks/bench_vehicle.py --full            # the whole default run
    python benchmarks/bench_vehicle.py --step 1e-3 --track band
    python benchmarks/bench_vehicle.py --torque-scale 1.25 --fixed-step
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from exudyn_twt.run import DEFAULT_DURATION, DEFAULT_STEP, run  # noqa: E402
from exudyn_twt.vehicle_model import TRACK_VARIANTS  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help=f"the full default run ({DEFAULT_DURATION:g} s)")
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--step", type=float, default=DEFAULT_STEP)
    ap.add_argument("--track", choices=TRACK_VARIANTS, default="adaptive")
    ap.add_argument("--drive", choices=["file", "speed"], default="file")
    ap.add_argument("--torque-scale", type=float, default=1.0, help="scale the file's torque (1.25: breaks away)")
    ap.add_argument("--fixed-step", action="store_true", help="fixed steps (default: adaptive, as twt run)")
    ap.add_argument("--out", default=None, help="results folder (default: a temporary folder)")
    args = ap.parse_args(argv)
    duration = DEFAULT_DURATION if args.full else args.duration
    out = args.out or tempfile.mkdtemp(prefix="bench_vehicle_")
    s = run("m1a1", "profile4_like", None, args.track, duration=duration, out=out, step=args.step,
            gif=False, figures=False, progress=True, drive=args.drive, torque_scale=args.torque_scale,
            adaptive_step=not args.fixed_step)
    sim = s["simulated_time"] + s["settle_time"]
    steps = s.get("steps") or max(1, round(sim / args.step))
    print(f"status {s['status']}" + (f": {s['error']}" if s["error"] else ""))
    print(f"simulated {s['simulated_time']:.2f} s (+ {s['settle_time']:.2f} s settling), step {args.step:g} s, "
          f"{args.track} track, drive {s['drive']}, {'fixed' if args.fixed_step else 'adaptive'} steps")
    print(f"wall {s['wall_time']:.1f} s, real-time factor {s['real_time_factor']:.1f} "
          f"(wall / simulated time after settling; incl. settling: {s['wall_time'] / sim:.1f})")
    print(f"Newton iterations per step {s.get('newton_per_step', float('nan')):.2f}")
    print(f"ground super-element: {s['element_calls']} solves ({s['element_calls'] / steps:.2f} per step), "
          f"{s['element_time']:.1f} s inside ({1e3 * s['element_time'] / max(1, s['element_calls']):.2f} ms each, "
          f"{100 * s['element_time'] / s['wall_time']:.0f} % of the wall time)")
    print(f"5 free spans: {s['span_calls']} solves, {s['span_time']:.1f} s inside "
          f"({1e3 * s['span_time'] / max(1, s['span_calls']):.2f} ms each, "
          f"{100 * s['span_time'] / s['wall_time']:.0f} %)")
    print(f"max speed {s['max_speed']:.2f} m/s, 4th-wheel peak {s['wheel4_peak_force'] / 1e3:.1f} kN")
    print(f"results in {out}")
    return 0 if s["status"] == "ok" else 1


if __name__ == "__main__":
    raise SystemExit(main())
