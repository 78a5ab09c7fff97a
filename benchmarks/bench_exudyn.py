"""Benchmark of the track segment in Exudyn: analytic Jacobian vs Exudyn's numerical one.

The two-wheel rig of examples/add_segment_to_model.py (carrier on two suspension
spring-dampers, band track on LETE sand, 1 ms fixed steps, full Newton). For each
solver and Jacobian variant it prints the wall time per simulated second, the Newton
iterations per step, the element's solves and force calls per step and the time per
solve.

    python benchmarks/bench_exudyn.py                    # 0.2 s simulated per variant
    python benchmarks/bench_exudyn.py --end-time 0.1 --pitch 0.19
"""
from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import exudyn as exu  # noqa: E402


def _example():
    spec = importlib.util.spec_from_file_location("add_segment_to_model", ROOT / "examples" / "add_segment_to_model.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def run_variant(ex, solver, *, jacobian, epsilon, end_time, step, pitch):
    SC, mbs, h, info = ex.build_model(jacobian=jacobian, pitch=pitch)
    ss = ex.simulation_settings(end_time, step, None)
    if epsilon is not None:
        ss.timeIntegration.newton.numericalDifferentiation.relativeEpsilon = epsilon
    t0 = time.perf_counter()
    ok = True
    try:
        mbs.SolveDynamic(ss, solverType=solver)
    except Exception as exc:          # report, keep benchmarking the other variants
        ok = False
        print(f"  {solver} jacobian={jacobian}: failed: {str(exc).splitlines()[0][:120]}")
    wall = time.perf_counter() - t0
    it = mbs.sys["dynamicSolver"].it
    steps = max(1, h.stats.commits - 1)
    return {
        "ok": ok,
        "wall_per_s": wall / max(it.currentTime, 1e-12),
        "newton_per_step": it.newtonStepsCount / steps,
        "solves_per_step": h.stats.solves / steps,
        "force_calls_per_step": h.stats.force_calls / steps,
        "ms_per_solve": 1e3 * h.stats.solve_time / max(1, h.stats.solves),
        "t_end": it.currentTime,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end-time", type=float, default=0.2)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--pitch", type=float, default=None, help="link pitch [m] (default: band track)")
    ap.add_argument("--solvers", default="GeneralizedAlpha,TrapezoidalIndex2")
    args = ap.parse_args(argv)

    ex = _example()
    variants = [("analytic", True, None), ("numerical eps=1e-7 (default)", False, None),
                ("numerical eps=1e-6", False, 1e-6)]
    rows = []
    for sname in args.solvers.split(","):
        solver = getattr(exu.DynamicSolverType, sname.strip())
        for label, jac, eps in variants:
            r = run_variant(ex, solver, jacobian=jac, epsilon=eps, end_time=args.end_time, step=args.step,
                            pitch=args.pitch)
            rows.append((sname.strip(), label, r))
            print(f"  done: {sname.strip():18s} {label:30s} {r['wall_per_s']:8.2f} s/s", flush=True)

    track = "band, 20 elements" if args.pitch is None else f"pitch {args.pitch} m"
    print(f"\nTwo-wheel rig, {track}, LETE sand, dt = {args.step * 1e3:g} ms, {args.end_time:g} s simulated, "
          f"exudyn {exu.__version__}")
    hdr = (f"{'solver':18s} {'Jacobian':30s} {'wall/sim s':>10s} {'Newton/step':>11s} "
           f"{'solves/step':>11s} {'F calls/step':>12s} {'ms/solve':>8s}")
    print(hdr)
    print("-" * len(hdr))
    base = {}
    for sname, label, r in rows:
        if label == "analytic":
            base[sname] = r["wall_per_s"]
        flag = "" if r["ok"] else f"  (failed at t = {r['t_end']:.3f} s)"
        print(f"{sname:18s} {label:30s} {r['wall_per_s']:10.2f} {r['newton_per_step']:11.3f} "
              f"{r['solves_per_step']:11.2f} {r['force_calls_per_step']:12.2f} {r['ms_per_solve']:8.2f}{flag}")
    for sname, label, r in rows:
        if label != "analytic" and sname in base:
            print(f"speed-up of the analytic Jacobian over {label} ({sname}): {r['wall_per_s'] / base[sname]:.1f}x")
    return rows


if __name__ == "__main__":
    main()
