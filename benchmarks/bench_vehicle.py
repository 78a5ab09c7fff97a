"""Benchmark of the full-vehicle run (exudyn_twt.runs.run): real-time factor and where the time goes.

A 5 s slice of the default job (M1A1, Profile-4-like course, LETE sand, 24-pitch
adaptive track, the vehicle file's sprocket torque), or the full 30 s run with
``--full``. Prints the real-time factor (time / simulated time after settling, the
settling and the model build included, as ``twt run`` reports it) from the process's CPU
time (``time.process_time``: on a machine shared with other jobs the wall time measures
the other jobs too) and from the wall time, the Newton iterations and Jacobians per step,
and the solves of the ground super-element and of the five free spans. ``--repeat N``
runs N times and keeps the best (least CPU time).

``--parts`` adds a per-part breakdown of the solve (CPU time of the main thread,
``time.thread_time``, measured by wrappers around every Python callback Exudyn makes):

- Exudyn's own: the solve minus all Python callbacks (Newton, LU, Jacobians of the other
  items, and the conversion of the callbacks' arguments and results);
- ground segment: inside the segment's solve (``TrackSegment._solve_prepared``, the
  pre-validated entry the loop calls; ``solve`` on a checkout without it);
- loop Python: the track loop's solve (``TrackLoop._solve_prepared``, the adapter's entry)
  minus the ground segment (the five spans' compiled call, the sum of the pieces' forces);
- adapter Python: the loop item's force and Jacobian callbacks minus the loop's solve
  (cache, Jacobian assembly and scaling);
- commit: the loop's post-step hook (history commit, recorder);
- run post-step: ``twt run``'s own post-step (sampling, CSV);
- loads: the drive torque callbacks; pre-step: the progress bar's pre-step hook.

The wrappers cost about 1 us per callback; they are in the parts' numbers.

    python benchmarks/bench_vehicle.py                   # 5 s slice
    python benchmarks/bench_vehicle.py --full            # the whole default run
    python benchmarks/bench_vehicle.py --duration 3 --parts
    python benchmarks/bench_vehicle.py --full --repeat 3
    python benchmarks/bench_vehicle.py --step 1e-3 --track band
    python benchmarks/bench_vehicle.py --torque-scale 1.25 --fixed-step
"""
from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from exudyn_twt.runs.run import DEFAULT_DURATION, DEFAULT_STEP, run  # noqa: E402
from exudyn_twt.vehicles.vehicle_model import TRACK_VARIANTS  # noqa: E402

PARTS = ("exudyn", "segment", "loop", "adapter", "commit", "post_step", "loads", "pre_step")
PART_LABELS = {"exudyn": "Exudyn's own", "segment": "ground segment solves", "loop": "loop Python (+ spans)",
               "adapter": "adapter Python", "commit": "commit (post-step hook)", "post_step": "run post-step",
               "loads": "drive torque callbacks", "pre_step": "pre-step (progress)"}


class PartTimer:
    """Thread-CPU-time wrappers around the Python callbacks of one run (``model_hook``)."""

    def __init__(self) -> None:
        self.acc: dict[str, list] = {}
        self.mbs = None

    def timed(self, name: str, fn):
        a = self.acc.setdefault(name, [0.0, 0])
        clock = time.thread_time

        def wrapper(*args, **kwargs):
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                a[0] += clock() - t0
                a[1] += 1
        return wrapper

    def hook(self, model) -> None:
        import exudyn as exu

        from exudyn_twt.adapter.exudyn import _REGISTRY_KEY

        mbs = self.mbs = model.mbs
        # the 2D model's one loop, or the 3D model's two (their times add up); the entries the run
        # calls: the pre-validated ones where the pieces have them (a wrapped ``solve`` on the
        # instance would send the adapter and the loop down the checked path instead); their
        # looked-up entries are forgotten so the wrappers are taken
        loops = list(model.loops.values()) if hasattr(model, "loops") else [model.info["loop_handle"]]
        for handle in loops:
            loop = handle.segment
            seg = loop.pieces[0][0]
            for obj, name in ((seg, "segment"), (loop, "loop_total")):
                entry = "_solve_prepared" if hasattr(obj, "_solve_prepared") else "solve"
                setattr(obj, entry, self.timed(name, getattr(obj, entry)))
            if hasattr(loop, "_plan"):
                loop._plan = handle._entry_of = None
            mbs.SetObjectParameter(handle.object_number, "forceUserFunction",
                                   self.timed("force_uf", handle._force_uf))
            mbs.SetObjectParameter(handle.object_number, "jacobianUserFunction",
                                   self.timed("jacobian_uf", handle._jacobian_uf))
        composer = mbs.sys[_REGISTRY_KEY]
        composer.hooks = [self.timed("commit", h) for h in composer.hooks]
        if composer.previous is not None:
            composer.previous = self.timed("post_step", composer.previous)
        for i in range(mbs.systemData.NumberOfLoads()):
            uf = mbs.GetLoadParameter(i, "loadVectorUserFunction")
            uf = uf.get("function") if isinstance(uf, dict) else uf
            if callable(uf):
                mbs.SetLoadParameter(i, "loadVectorUserFunction", self.timed("loads", uf))
        timer = self
        solve = exu.MainSystem.SolveDynamic

        def solve_dynamic(mbs_, *args, **kwargs):
            if mbs_ is timer.mbs:
                pre = mbs_.GetPreStepUserFunction()
                pre = pre.get("function") if isinstance(pre, dict) else pre
                if callable(pre):
                    mbs_.SetPreStepUserFunction(timer.timed("pre_step", pre))
            t0 = time.thread_time()
            try:
                return solve(mbs_, *args, **kwargs)
            finally:
                timer.acc["solve"] = [time.thread_time() - t0, 1]
                exu.MainSystem.SolveDynamic = solve
        exu.MainSystem.SolveDynamic = solve_dynamic

    def parts(self) -> dict[str, float]:
        """CPU time [s] of each part (see the module docstring)."""
        a = {k: v[0] for k, v in self.acc.items()}
        cb = sum(a.get(k, 0.0) for k in ("force_uf", "jacobian_uf", "commit", "post_step", "loads", "pre_step"))
        return {"exudyn": a.get("solve", 0.0) - cb, "segment": a.get("segment", 0.0),
                "loop": a.get("loop_total", 0.0) - a.get("segment", 0.0),
                "adapter": a.get("force_uf", 0.0) + a.get("jacobian_uf", 0.0) - a.get("loop_total", 0.0),
                "commit": a.get("commit", 0.0), "post_step": a.get("post_step", 0.0), "loads": a.get("loads", 0.0),
                "pre_step": a.get("pre_step", 0.0), "total": a.get("solve", 0.0)}

    def calls(self) -> dict[str, int]:
        return {k: v[1] for k, v in self.acc.items()}


def one_run(args, duration: float, parts: bool) -> dict:
    out = args.out or tempfile.mkdtemp(prefix="bench_vehicle_")
    timer = PartTimer() if parts else None
    c0, w0 = time.process_time(), time.perf_counter()
    s = run(args.vehicle, args.course, None, args.track, duration=duration, out=out, step=args.step,
            gif=False, figures=False, progress=not args.quiet, drive=args.drive, torque_scale=args.torque_scale,
            adaptive_step=not args.fixed_step, overwrite=args.out is not None,
            model_hook=timer.hook if timer else None)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    res = {"summary": s, "cpu": cpu, "wall": wall, "out": out, "timer": timer}
    if timer is not None:
        it = timer.mbs.sys["dynamicSolver"].it
        res["jacobians"] = int(it.newtonJacobiCount)
    if args.out is None:
        shutil.rmtree(out, ignore_errors=True)
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help=f"the full default run ({DEFAULT_DURATION:g} s)")
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--vehicle", default="m1a1", help="vehicle file or name (default m1a1; m1a1_3d: the 3D run)")
    ap.add_argument("--course", default="profile4_like", help="course (default profile4_like)")
    ap.add_argument("--step", type=float, default=DEFAULT_STEP)
    ap.add_argument("--track", choices=TRACK_VARIANTS, default="adaptive")
    ap.add_argument("--drive", choices=["file", "speed"], default="file")
    ap.add_argument("--torque-scale", type=float, default=1.0, help="scale the file's torque (1.25: breaks away)")
    ap.add_argument("--fixed-step", action="store_true", help="fixed steps (default: adaptive, as twt run)")
    ap.add_argument("--repeat", type=int, default=1, help="runs; the best (least CPU time) is reported")
    ap.add_argument("--parts", action="store_true", help="per-part breakdown of the solve (see the docstring)")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument("--out", default=None, help="results folder, overwritten (default: a temporary folder, removed)")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        ap.error(f"--repeat must be >= 1, got {args.repeat}")
    duration = DEFAULT_DURATION if args.full else args.duration
    runs = [one_run(args, duration, args.parts) for _ in range(args.repeat)]
    best = min(runs, key=lambda r: r["cpu"])
    s = best["summary"]
    sim = s["simulated_time"]
    settle = s["settle_time"]
    steps = s.get("steps") or max(1, round((sim + settle) / args.step))
    print(f"status {s['status']}" + (f": {s['error']}" if s["error"] else ""))
    print(f"simulated {sim:.2f} s (+ {settle:.2f} s settling), step {args.step:g} s, {args.track} track, "
          f"drive {s['drive']}, {'fixed' if args.fixed_step else 'adaptive'} steps, {steps} steps")
    rep = f"best of {args.repeat}: " if args.repeat > 1 else ""
    print(f"{rep}CPU {best['cpu']:.1f} s, real-time factor {best['cpu'] / sim:.3f} (CPU time / simulated time "
          f"after settling; build and settling included); wall {best['wall']:.1f} s, {best['wall'] / sim:.3f}"
          + ("; all runs' CPU: " + ", ".join(f"{r['cpu']:.1f}" for r in runs) + " s" if args.repeat > 1 else ""))
    print(f"Newton iterations per step {s.get('newton_per_step', float('nan')):.3f}"
          + (f", Jacobians per step {best['jacobians'] / steps:.3f}" if "jacobians" in best else ""))
    print(f"ground super-element: {s['element_calls']} solves ({s['element_calls'] / steps:.2f} per step), "
          f"{1e3 * s['element_time'] / max(1, s['element_calls']):.3f} ms each (wall)")
    print(f"5 free spans: {s['span_calls']} solves ({1e6 * s['span_time'] / max(1, s['span_calls']):.2f} us each, wall)")
    if best["timer"] is not None:
        p = best["timer"].parts()
        print(f"per-part CPU time of the solve ({p['total']:.2f} s, thread time, wrappers included):")
        for k in PARTS:
            print(f"  {PART_LABELS[k]:26s} {1e6 * p[k] / steps:7.1f} us/step  {100 * p[k] / p['total']:5.1f} %")
        print(f"  {'total':26s} {1e6 * p['total'] / steps:7.1f} us/step")
    print(f"max speed {s['max_speed']:.4f} m/s, 4th-wheel peak {s['wheel4_peak_force'] / 1e3:.2f} kN")
    if args.out:
        print(f"results in {args.out}")
    return 0 if s["status"] == "ok" else 1


if __name__ == "__main__":
    raise SystemExit(main())
