"""Super-element vs Exudyn's own ANCF track route on the two-wheel rig (docs/vs-ancf.md).

Both rigs: `exudyn_twt.studies.two_wheel`'s geometry (r = 0.3175 m wheels 1.10 m apart, L0 = 1.14 m,
EA = 2e7 N, 110 kg/m, b = 1.27 m, k_w = 2e8 N/m^2, trapezoid bump, LETE sand's Bekker pressure
law without shear). The ANCF rig is `exudyn_twt.studies.ancf_rig.AncfTwoWheelRig`, with the soil law on
the cable nodes and on 3 Gauss points per element (two variants); the super-element
rig is `exudyn_twt.studies.ancf_rig.SegmentTwoWheelRig` (add_track_segment) for the dynamic runs and
the standalone segment for the static ones.

1. Static (wheel bottoms 4 cm deep, and hanging): wheel forces F_x, F_z, the largest tension,
   the sinkage / sag vs element count. References: the super-element's finest mesh (pressed),
   Irvine's elastic catenary (hanging).
2. Dynamic: both wheels pressed a further 2 cm and back, dZ = -A (1 - cos 2 pi f t) / 2,
   A = 0.02 m, f = 1 Hz, over ``--end-time`` s, generalized alpha with fixed steps, for several
   element counts and step sizes. Error: the largest deviation of the first wheel's (F_x, F_z)
   from the quasi-static reference (the finest super-element solved statically at the same
   wheel positions) over the largest reference force; cost: process time per simulated
   second, best of ``--repeats``. Ratio of costs at equal error (the cheapest run of each
   model within each error level), with any step and at 1 ms steps. Each model's Newton
   variant (modified or full) is the faster one measured on one mesh first.

    python benchmarks/bench_vs_ancf.py --out bench-results/vs-ancf          # about 4 min
    python benchmarks/bench_vs_ancf.py --quick --out /tmp/vs-ancf-quick      # about 15 s

Writes ``vs_ancf.json``, ``static.csv``, ``dynamic.csv`` and ``vs_ancf.png`` into ``--out``
(refused if the folder holds results, unless ``--overwrite``).
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from exudyn_twt.terramechanics import soils  # noqa: E402
from exudyn_twt.studies import two_wheel  # noqa: E402
from exudyn_twt.studies.ancf_rig import (  # noqa: E402
    AncfSolveError, AncfTwoWheelRig, SegmentTwoWheelRig, normal_only, solve_segment_pressed,
)
from exudyn_twt.terramechanics.closed_forms import elastic_catenary  # noqa: E402

OUTPUTS = ("vs_ancf.json", "static.csv", "dynamic.csv", "vs_ancf.png")
SE = "super-element"
ANCF_NODES = "ANCF, soil at nodes"
ANCF_GAUSS = "ANCF, soil at 3 Gauss points"
GROUND_POINTS = {ANCF_NODES: 0, ANCF_GAUSS: 3}      # AncfTwoWheelRig(ground_points=...)
MODELS = (SE, ANCF_NODES, ANCF_GAUSS)
STYLE = {SE: ("o", "tab:blue"), ANCF_NODES: ("s", "tab:orange"), ANCF_GAUSS: ("^", "tab:green")}
AMPLITUDE = 0.02     # extra wheel sinkage at the bottom of the stroke [m]
FREQUENCY = 1.0      # stroke frequency [Hz]


def wheel_motion(t: float) -> float:
    """Prescribed vertical wheel displacement [m] from the pressed position (zero velocity at t = 0)."""
    return -AMPLITUDE * 0.5 * (1.0 - math.cos(2.0 * math.pi * FREQUENCY * t))


def soil() -> soils.BekkerSoil:
    return normal_only(soils.get(two_wheel.SOIL))


# ---------------------------------------------------------------------------- static
def static_rows(se_elements, ancf_elements) -> tuple[list[dict], dict]:
    law = soil()
    cat = elastic_catenary(two_wheel.SPAN, 0.0, two_wheel.LENGTH, two_wheel.EA, two_wheel.MASS * 9.81)
    rows = []
    for n in se_elements:
        t0 = time.process_time()
        seg, q, sol = solve_segment_pressed(n, law)
        cpu = time.process_time() - t0
        _, _, hang = two_wheel.solve_hanging(None, n)
        rows.append(dict(model=SE, elements=n, F_x=float(sol.forces[0, 0]), F_z=float(sol.forces[0, 1]),
                         tension=float(sol.tension.max()), ground_z=float(sol.ground_force[1]),
                         max_sinkage=float(sol.ground.sinkage.max()), hanging_sag=two_wheel.mid_span_sag(hang),
                         hanging_F_x=float(hang.forces[0, 0]), cpu_static=cpu))
    for model, g in GROUND_POINTS.items():
        for n in ancf_elements:
            t0 = time.process_time()
            try:
                r = AncfTwoWheelRig(n, -two_wheel.SINKAGE, soil=law, ground_points=g).solve_static()
            except AncfSolveError as exc:
                print(f"  {model} {n}: {exc}")
                continue
            cpu = time.process_time() - t0
            h = AncfTwoWheelRig(n, two_wheel.HANG_CLEARANCE).solve_static()
            rows.append(dict(model=model, elements=n, F_x=float(r.forces[0, 0]), F_z=float(r.forces[0, 1]),
                             tension=r.tension, ground_z=float(r.ground_force[1]), max_sinkage=r.max_sinkage,
                             hanging_sag=h.mid_span_sag, hanging_F_x=float(h.forces[0, 0]), cpu_static=cpu,
                             min_tension=r.min_tension))
    ref = max((r for r in rows if r["model"] == SE), key=lambda r: r["elements"])
    scale = max(abs(ref["F_x"]), abs(ref["F_z"]))
    for r in rows:
        r["force_error"] = max(abs(r["F_x"] - ref["F_x"]), abs(r["F_z"] - ref["F_z"])) / scale
        r["tension_error"] = abs(r["tension"] - ref["tension"]) / ref["tension"]
        r["sag_error_m"] = r["hanging_sag"] - cat.sag_at_midspan()
        r["hanging_H_error"] = r["hanging_F_x"] / cat.H - 1.0
    return rows, dict(reference=f"super-element, {ref['elements']} elements", catenary_sag=cat.sag_at_midspan(),
                      catenary_H=cat.H)


# ---------------------------------------------------------------------------- dynamic
def quasi_static_reference(elements: int, times: np.ndarray) -> np.ndarray:
    """First wheel (F_x, F_z) of the super-element solved statically (dt = 0) at the prescribed
    wheel positions, committed in order (continuation)."""
    seg, q, sol = solve_segment_pressed(elements, soil())
    out = np.zeros((len(times), 2))
    for k, t in enumerate(times):
        qq = q.copy()
        qq[:, 1] += wheel_motion(float(t))
        s = seg.solve(qq)
        seg.commit(s)
        out[k] = s.forces[0, :2]
    return out


def dynamic_run(model: str, elements: int, step: float, end_time: float, repeats: int,
                t_ref: np.ndarray, f_ref: np.ndarray, *, modified_newton: bool | None = None,
                symbolic: bool = True) -> dict:
    """One dynamic run, best process time of ``repeats`` (``modified_newton`` None: True for the
    ANCF rig, False for the super-element, the defaults of its examples)."""
    best, err, failed = math.inf, math.nan, ""
    mod = (model != SE) if modified_newton is None else bool(modified_newton)
    for _ in range(repeats):
        try:
            if model != SE:
                rig = AncfTwoWheelRig(elements, -two_wheel.SINKAGE, soil=soil(), wheel_motion=wheel_motion,
                                      symbolic=symbolic, ground_points=GROUND_POINTS[model])
                rig.solve_static()
            else:
                rig = SegmentTwoWheelRig(elements, soil=soil(), wheel_motion=wheel_motion)
            t, F, cpu = rig.simulate(end_time, step, modified_newton=mod)
        except Exception as exc:          # report the failure, keep benchmarking the others
            failed = str(exc).splitlines()[0][:160]
            break
        best = min(best, cpu)
        idx = np.minimum(np.searchsorted(t, t_ref - 1e-9), len(t) - 1)
        ok = np.abs(t[idx] - t_ref) < 1e-6
        dev = np.abs(F[idx, 0, :] - f_ref)[ok]
        err = float(dev.max() / np.abs(f_ref).max())
    steps = int(round(end_time / step))
    return dict(model=model, elements=elements, step=step, modified_newton=mod, symbolic=symbolic,
                cpu_per_simulated_s=best / end_time if not failed else math.nan,
                ms_per_step=1e3 * best / steps if not failed else math.nan,
                error=err if not failed else math.nan, failed=failed)


def pareto_front(runs: list[dict]) -> list[dict]:
    """The runs no other run beats in both cost and error (errors within 10 % count as equal)."""
    front, best = [], math.inf
    for r in sorted(runs, key=lambda r: r["cpu_per_simulated_s"]):
        if math.isfinite(r["error"]) and r["error"] < 0.9 * best:
            best = r["error"]
            front.append(r)
    return front


def ratio_at_equal_error(runs: list[dict], levels) -> list[dict]:
    """Cheapest run of each model whose error is <= each level, and each ANCF variant's cost over
    the super-element's."""
    out = []
    for lev in levels:
        row = dict(error_level=lev)
        for m in MODELS:
            ok = [r for r in runs if r["model"] == m and r["error"] <= lev]
            best = min(ok, key=lambda r: r["cpu_per_simulated_s"]) if ok else None
            row[m] = best["cpu_per_simulated_s"] if best else math.nan
            row[m + ": run"] = f"{best['elements']} el., {best['step'] * 1e3:g} ms" if best else "not reached"
        for m in (ANCF_NODES, ANCF_GAUSS):
            row[m + " / " + SE] = row[m] / row[SE]
        out.append(row)
    return out


# ---------------------------------------------------------------------------- figure
def plot(static: list[dict], info: dict, runs: list[dict], ratios: list[dict], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(15, 6.0))
    for m in MODELS:
        mk, col = STYLE[m]
        rs = sorted((r for r in static if r["model"] == m), key=lambda r: r["elements"])
        n = [r["elements"] for r in rs]
        if m == SE:      # the reference itself has no error to draw
            rs, n = rs[:-1], n[:-1]
        ax[0].loglog(n, [max(r["force_error"], 1e-7) for r in rs], mk + "-", color=col, label=f"{m}: wheel force")
        ax[0].loglog(n, [max(r["tension_error"], 1e-7) for r in rs], mk + ":", color=col, mfc="none", alpha=0.7,
                     label=f"{m}: tension")
        if m != ANCF_GAUSS:            # the hanging track touches no soil: the same as soil at nodes
            rs = sorted((r for r in static if r["model"] == m), key=lambda r: r["elements"])
            ax[1].loglog([r["elements"] for r in rs], [max(abs(r["sag_error_m"]), 1e-9) for r in rs], mk + "-",
                         color=col, label=SE if m == SE else "ANCF")
    ax[0].set_xlabel("elements between A and B")
    ax[0].set_ylabel("relative error")
    ax[0].set_title(f"(a) pressed 4 cm: error vs {info['reference']}", fontsize=9)
    ax[0].grid(True, which="both", alpha=0.3)
    ax[0].legend(fontsize=6, loc="lower left")
    ax[1].set_xlabel("elements between A and B")
    ax[1].set_ylabel("|mid-span sag - catenary| [m]")
    ax[1].set_title(f"(b) hanging: sag vs Irvine's catenary ({info['catenary_sag'] * 100:.2f} cm)", fontsize=9)
    ax[1].grid(True, which="both", alpha=0.3)
    ax[1].legend(fontsize=7)
    for m in MODELS:
        mk, col = STYLE[m]
        rs = [r for r in runs if r["model"] == m and math.isfinite(r["error"])]
        ax[2].loglog([r["error"] for r in rs], [r["cpu_per_simulated_s"] for r in rs], mk, color=col, alpha=0.35,
                     ms=4, label=f"{m}: all runs (elements x step)")
        front = pareto_front(rs)
        ax[2].loglog([r["error"] for r in front], [r["cpu_per_simulated_s"] for r in front], mk + "-", color=col,
                     lw=2, label=f"{m}: cheapest run at each accuracy")
        ms1 = sorted((r for r in rs if abs(r["step"] - 1e-3) < 1e-12), key=lambda r: r["elements"])
        if ms1:
            ax[2].loglog([r["error"] for r in ms1], [r["cpu_per_simulated_s"] for r in ms1], mk + "--", color=col,
                         lw=1, mfc="none", label=f"{m}: 1 ms steps")
        for r in front:
            ax[2].annotate(f"{r['elements']}, {r['step'] * 1e3:g} ms", (r["error"], r["cpu_per_simulated_s"]),
                           fontsize=6, xytext=(3, 3), textcoords="offset points", color=col)
    ax[2].set_xlabel("largest wheel-force error vs the quasi-static reference")
    ax[2].set_ylabel("process time per simulated second [s]")
    ax[2].set_title(f"(c) wheels pressed {AMPLITUDE * 100:g} cm deeper at {FREQUENCY:g} Hz (elements, step)",
                    fontsize=9)
    ax[2].grid(True, which="both", alpha=0.3)
    handles, labels = ax[2].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=7)
    fig.suptitle("Two-wheel rig: track-wheel-terrain super-element vs Exudyn ANCF cable + circle contact + "
                 "node Bekker springs (same geometry, EA, mass, soil)", fontsize=10)
    fig.tight_layout(rect=(0.0, 0.13, 1.0, 0.96))
    fig.savefig(path, dpi=100)
    plt.close(fig)


# ---------------------------------------------------------------------------- main
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="bench-results/vs-ancf", help="output folder (default: bench-results/vs-ancf)")
    ap.add_argument("--overwrite", action="store_true", help="replace results already in --out")
    ap.add_argument("--quick", action="store_true", help="few meshes and a short run (about 20 s)")
    ap.add_argument("--end-time", type=float, default=None, help="simulated time of the dynamic runs [s] "
                                                                  "(default 1.0, quick 0.25)")
    ap.add_argument("--repeats", type=int, default=None, help="best of N process times (default 2, quick 1)")
    args = ap.parse_args(argv)
    end_time = args.end_time if args.end_time is not None else (0.25 if args.quick else 1.0)
    repeats = args.repeats if args.repeats is not None else (1 if args.quick else 2)
    if not (math.isfinite(end_time) and end_time > 0.0):
        ap.error(f"--end-time must be > 0 s, got {end_time!r}")
    if repeats < 1:
        ap.error(f"--repeats must be >= 1, got {repeats!r}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        ap.error(f"--out {out}: exists and is not a folder")
    present = [f for f in OUTPUTS if (out / f).exists()]
    if present and not args.overwrite:
        ap.error(f"--out {out} already holds {', '.join(present)}; pass --overwrite to replace them")
    out.mkdir(parents=True, exist_ok=True)

    if args.quick:
        se_static, ancf_static = (6, 20, 100), (8, 16, 32)
        se_dyn, ancf_dyn, steps = (10, 20), (8, 16), (4e-2, 1e-2)
        gauss_dyn = (4, 8)
    else:
        se_static, ancf_static = (6, 10, 20, 50, 100, 200, 400), (4, 8, 16, 32, 64, 128)
        se_dyn, ancf_dyn, steps = (6, 10, 20, 50, 100), (8, 16, 32, 64, 128), (4e-2, 2e-2, 1e-2, 5e-3, 2e-3, 1e-3)
        gauss_dyn = (4, 8, 16, 32, 64)

    print("static ...", flush=True)
    static, info = static_rows(se_static, ancf_static)
    for r in static:
        print(f"  {r['model']:28s} {r['elements']:4d}: F_x {r['F_x'] / 1e3:8.2f} kN  F_z {r['F_z'] / 1e3:8.2f} kN  "
              f"T {r['tension'] / 1e3:8.2f} kN  sinkage {r['max_sinkage'] * 1e3:6.2f} mm  force err "
              f"{r['force_error']:.2e}  sag err {r['sag_error_m']:+.2e} m", flush=True)

    print("dynamic ...", flush=True)
    sample = 0.04      # a multiple of every step size
    t_ref = np.arange(0.0, end_time + 1e-9, sample)
    f_ref = quasi_static_reference(max(se_static), t_ref)
    print("solver settings ...", flush=True)
    variants = [dynamic_run(ANCF_NODES, 32, 1e-2, end_time, repeats, t_ref, f_ref, modified_newton=m, symbolic=sy)
                for m, sy in ((True, True), (False, True), (True, False))]
    variants += [dynamic_run(SE, 20, 1e-2, end_time, repeats, t_ref, f_ref, modified_newton=m)
                 for m in (False, True)]
    for r in variants:
        print(f"  {r['model']:28s} {r['elements']:4d} dt 10 ms, modified Newton {r['modified_newton']!s:5s} "
              f"symbolic {r['symbolic']!s:5s}: {r['cpu_per_simulated_s']:8.3f} s/s  error {r['error']:.2e}")
    # each model's sweep uses the faster Newton variant measured here (symbolic ground law)
    newton = {m: min((r for r in variants if r["model"] == m and r["symbolic"]),
                     key=lambda r: r["cpu_per_simulated_s"])["modified_newton"] for m in (ANCF_NODES, SE)}
    newton[ANCF_GAUSS] = newton[ANCF_NODES]
    print(f"  sweeps with modified Newton: {newton}", flush=True)
    runs = []
    for model, ns in ((SE, se_dyn), (ANCF_NODES, ancf_dyn), (ANCF_GAUSS, gauss_dyn)):
        for st in steps:
            for n in ns:
                r = dynamic_run(model, n, st, end_time, repeats, t_ref, f_ref, modified_newton=newton[model])
                runs.append(r)
                print(f"  {model:28s} {n:4d} dt {st * 1e3:5g} ms: {r['cpu_per_simulated_s']:8.3f} s/s  "
                      f"error {r['error']:.2e} {r['failed']}", flush=True)
    levels = (0.05, 0.02, 0.01, 0.005, 0.002, 0.001)
    ratios = ratio_at_equal_error(runs, levels)
    ratios_1ms = ratio_at_equal_error([r for r in runs if abs(r["step"] - 1e-3) < 1e-12], levels)
    for label, rr in (("any step", ratios), ("1 ms steps", ratios_1ms)):
        for q in rr:
            print(f"  {label}, error <= {q['error_level']:.3g}: " + "; ".join(
                f"{m} {q[m]:.4f} s/s ({q[m + ': run']})" for m in MODELS) + "; ratios " + ", ".join(
                f"{q[m + ' / ' + SE]:.2f}" for m in (ANCF_NODES, ANCF_GAUSS)))

    with open(out / "static.csv", "w", newline="") as fh:
        keys = ["model", "elements", "F_x", "F_z", "tension", "ground_z", "max_sinkage", "hanging_sag", "hanging_F_x",
                "force_error", "tension_error", "sag_error_m", "hanging_H_error", "cpu_static"]
        w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(static)
    with open(out / "dynamic.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["model", "elements", "step", "modified_newton", "symbolic",
                                           "cpu_per_simulated_s", "ms_per_step", "error", "failed"])
        w.writeheader()
        w.writerows(runs + variants)
    meta = dict(info, quick=args.quick, end_time=end_time, repeats=repeats, amplitude=AMPLITUDE, frequency=FREQUENCY,
                timer="time.process_time, best of repeats (a shared 2-core machine: other jobs were running)",
                static=static, dynamic=runs, solver_settings=variants, modified_newton=newton,
                equal_error=ratios, equal_error_1ms_steps=ratios_1ms)
    (out / "vs_ancf.json").write_text(json.dumps(meta, indent=1, default=float))
    plot(static, info, runs, ratios, out / "vs_ancf.png")
    print(f"wrote {', '.join(str(out / f) for f in OUTPUTS)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
