"""Multi-pass: sinkage and motion resistance of the M1A1 ground segment after 1, 2, 5 passes.

The M1A1's 7-wheel ground segment (both sides lumped: 1.27 m band track, EA 8e7 N,
380 kg/m, roadwheels r = 0.3175 m every 0.76 m, 80 kN on each) is towed over flat soil at
2 m/s with the wheels rolling freely (slip 0); the wheel heights are solved every 2 cm of
travel for the vertical balance (``soil_memory.roll``). All passes share one
``SoilMemory``, so every pass meets the soil the previous ones left (Wong's repeated
loading). Per pass over a window of ground that the whole track crossed in steady
motion: the largest sinkage z_max (mean), its growth, the permanent rut (the rebound
level z_e) and the motion resistance R of the pass: the soil's compaction work per metre,
``b mean(w(z_max after) - w(z_max before))`` (closed form from the recorded z_max,
``compaction_work``: Bekker's compaction resistance with Wong's elastic rebound). Also
printed: the element's own motion resistance, the wheels' work per metre from its forces
and torques (smaller than the compaction work: the front half of the leading wheel's
footprint lies outside the segment; docs/theory.md section 16). Without memory every pass
meets virgin soil: the same sinkage, and the element's resistance is zero (the Bekker law
is elastic).

    python examples/multi_pass.py --out twt-results         # about 1.5 min of CPU
    python examples/multi_pass.py --passes 3 --soils "LETE sand"

Writes multi_pass.png and multi_pass.json into the output folder (refuses to overwrite
them without --overwrite).

The main job with and without memory (pressure under each roadwheel, from two runs'
pressure.npz and wheels.npz):

    python -m exudyn_twt run --out run-plain
    python -m exudyn_twt run --out run-memory --soil-memory
    python examples/multi_pass.py --compare-runs run-plain run-memory --out twt-results
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

try:
    import exudyn_twt  # noqa: F401
except ImportError:  # source checkout
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from exudyn_twt.terramechanics import soils
from exudyn_twt.element.segment import TrackSegment
from exudyn_twt.terramechanics.soil_memory import SoilMemory, compaction_work, roll
from exudyn_twt.terramechanics.terrain import Terrain
from exudyn_twt.element.track import Track, Wheel

RADIUS = 0.3175          # m, M1A1 roadwheel
SPACING = 0.76           # m
WIDTH = 1.27             # m, both tracks lumped
LOAD = 8.0e4             # N per roadwheel station (57 t / 7, both sides)
SPEED = 2.0              # m/s
STEP = 0.02              # m of travel per step
TRAVEL = 11.0            # m per pass
WINDOW = (8.0, 10.0)     # m: ground the whole track crossed in steady motion


def ground_segment(memory: SoilMemory | None, soil) -> TrackSegment:
    """The M1A1 ground segment (band variant, 24 elements) at the start of a pass."""
    track = Track(EA=8.0e7, mass_per_length=380.0, width=WIDTH, bending_stiffness=53.0)
    q = np.column_stack([0.05 + SPACING * np.arange(7), np.full(7, RADIUS - 0.01), np.zeros(7)])
    return TrackSegment([Wheel(RADIUS, 3.0e8)] * 7, track, q, soil=soil, terrain=Terrain.flat(),
                        elements=24, pretension=4.0e4, soil_memory=memory, name="M1A1 ground segment")


def rut_depth(soil, zmax: np.ndarray) -> np.ndarray:
    """Permanent rut z_e = z_max - p_max / k_u [m] left after the rebound (0 if none)."""
    pm = soil.pressure(zmax, WIDTH)[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        ku = np.maximum(soil.unload_k0 + soil.unload_Au * zmax, pm / zmax)
        return np.where(zmax > 0.0, zmax - pm / ku, 0.0)


def passes(soil, n_passes: int, memory: bool = True) -> dict:
    """Run ``n_passes`` over the same ground; per-pass results and z_max profiles."""
    mem = SoilMemory(0.01) if memory else None
    x = np.linspace(*WINDOW, 151)
    profile_x = np.linspace(-0.5, TRAVEL + 5.0, 1201)
    zm_before = np.zeros(x.size)
    rows, profiles = [], []
    for k in range(n_passes):
        seg = ground_segment(mem, soil)
        t0 = time.process_time()
        out = roll(seg, [LOAD] * 7, SPEED, TRAVEL, STEP / SPEED)
        cpu = time.process_time() - t0
        steady = (out["x"] >= WINDOW[0]) & (out["x"] <= WINDOW[1])
        row = {"pass": k + 1, "cpu_s": cpu, "solves": seg.stats.reference + seg.stats.fast,
               "R_wheels_N": float(out["resistance"][steady].mean()),
               "wheel_sinkage_m": float(np.mean(RADIUS - out["z"][steady]))}
        if mem is not None:
            zm = mem.max_sinkage_at(x)[0]
            w = compaction_work(soil, WIDTH, zm, soil.unload_k0, soil.unload_Au) - \
                compaction_work(soil, WIDTH, zm_before, soil.unload_k0, soil.unload_Au)
            row.update(zmax_m=float(zm.mean()), growth_m=float(np.mean(zm - zm_before)),
                       rut_m=float(rut_depth(soil, zm).mean()), R_soil_N=float(WIDTH * w.mean()))
            profiles.append(mem.max_sinkage_at(profile_x)[0])
            zm_before = zm
        rows.append(row)
    return {"soil": soil.name, "memory": memory, "passes": rows, "profile_x": profile_x, "profiles": profiles}


def wheel_pressures(run: Path, window: tuple[float, float]) -> dict:
    """Peak ground pressure within one wheel radius of each roadwheel [Pa], averaged over
    the pressure samples of a ``twt run`` folder in the time window [s]."""
    p = np.load(run / "pressure.npz")
    w = np.load(run / "wheels.npz")
    sel = (p["t"] >= window[0]) & (p["t"] <= window[1])
    if not np.any(sel):
        raise ValueError(f"{run}: no pressure samples within {window} s")
    peaks, sinks = [], []
    for t, x, pr, sk in zip(p["t"][sel], p["x"][sel], p["pressure"][sel], p["sinkage"][sel]):
        X = np.array([np.interp(t, w["t"], w["q"][:, k, 0]) for k in range(w["q"].shape[1])])
        near = np.abs(x[None, :] - X[:, None]) < RADIUS          # NaN padding compares False
        peaks.append(np.where(near, pr[None, :], 0.0).max(axis=1))
        sinks.append(np.where(near, sk[None, :], 0.0).max(axis=1))
    summary = json.loads((run / "summary.json").read_text())
    return {"run": str(run), "window": list(window), "samples": int(sel.sum()),
            "peak_pressure_Pa": np.mean(peaks, axis=0).tolist(), "peak_sinkage_m": np.mean(sinks, axis=0).tolist(),
            "wall_s": summary.get("wall_time"), "rtf": summary.get("real_time_factor"),
            "max_sinkage_m": summary.get("max_sinkage"), "soil_memory": bool(summary.get("soil_memory", False))}


def compare_runs(plain: Path, memory: Path, out: Path, window: tuple[float, float]) -> int:
    """Print and plot the pressure under each roadwheel in two runs (without / with memory)."""
    rows = [wheel_pressures(plain, window), wheel_pressures(memory, window)]
    print(f"peak ground pressure within {RADIUS} m of each roadwheel, mean over t = {window[0]:g} .. {window[1]:g} s "
          f"({rows[0]['samples']} samples)")
    print(f"{'station (rear -> front)':>24} " + " ".join(f"{k + 1:>7}" for k in range(len(rows[0]["peak_pressure_Pa"]))))
    for r, label in zip(rows, ("no memory kPa", "memory kPa")):
        print(f"{label:>24} " + " ".join(f"{v / 1e3:7.0f}" for v in r["peak_pressure_Pa"]))
    for r, label in zip(rows, ("no memory sinkage mm", "memory sinkage mm")):
        print(f"{label:>24} " + " ".join(f"{v * 1e3:7.1f}" for v in r["peak_sinkage_m"]))
    for r, label in zip(rows, ("no memory", "memory")):
        print(f"{label:>10}: wall {r['wall_s']} s, real-time factor {r['rtf']}")
    (out / "memory_main_job.json").write_text(json.dumps(rows, indent=2))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 3.5))
    st = np.arange(1, len(rows[0]["peak_pressure_Pa"]) + 1)
    for r, label, off in zip(rows, ("without memory", "with memory"), (-0.18, 0.18)):
        ax.bar(st + off, np.asarray(r["peak_pressure_Pa"]) / 1e3, width=0.36, label=label)
    ax.set_xlabel("roadwheel station (1 = rear)")
    ax.set_ylabel("peak pressure under the wheel [kPa]")
    ax.set_title(f"main job, t = {window[0]:g} .. {window[1]:g} s")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "memory_main_job.png", dpi=110)
    print(f"figure {out / 'memory_main_job.png'}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="twt-results", help="output folder (default: twt-results)")
    ap.add_argument("--passes", type=int, default=5, help="number of passes (>= 1, default 5)")
    ap.add_argument("--soils", nargs="+", default=["LETE sand", "heavy clay", "clayey soil"],
                    help="shipped soil names")
    ap.add_argument("--overwrite", action="store_true", help="replace existing multi_pass.png/json")
    ap.add_argument("--compare-runs", nargs=2, metavar=("PLAIN", "MEMORY"), default=None,
                    help="instead: compare the pressure under the roadwheels of two twt run folders")
    ap.add_argument("--window", type=float, nargs=2, default=(5.0, 30.0), help="time window of --compare-runs [s]")
    args = ap.parse_args(argv)
    if args.compare_runs:
        out = Path(args.out)
        if not args.overwrite and (out / "memory_main_job.png").exists():
            ap.error(f"{out / 'memory_main_job.png'} exists; use --overwrite")
        out.mkdir(parents=True, exist_ok=True)
        return compare_runs(Path(args.compare_runs[0]), Path(args.compare_runs[1]), out, tuple(args.window))
    if args.passes < 1:
        ap.error(f"--passes must be >= 1, got {args.passes}")
    try:
        laws = [soils.get(s) for s in args.soils]
    except ValueError as exc:
        ap.error(str(exc))
    out = Path(args.out)
    targets = [out / "multi_pass.png", out / "multi_pass.json"]
    if not args.overwrite and any(p.exists() for p in targets):
        ap.error(f"{', '.join(str(p) for p in targets if p.exists())} exist; use --overwrite")
    out.mkdir(parents=True, exist_ok=True)

    results = []
    for soil in laws:
        virgin = passes(soil, 2, memory=False)
        mem = passes(soil, args.passes, memory=True)
        results.append((virgin, mem))
        print(f"\n{soil.name}: M1A1 ground segment, 7 x {LOAD / 1e3:.0f} kN, towed at {SPEED} m/s "
              f"(k_0 = {soil.unload_k0:g} N/m^3, A_u = {soil.unload_Au:.3g} N/m^4)")
        print(f"{'pass':>4} {'z_max mm':>9} {'growth mm':>9} {'rut mm':>7} {'wheel z mm':>10} "
              f"{'element R kN':>13} {'R kN':>7} {'cpu s':>6}")
        for r in virgin["passes"]:
            print(f"{r['pass']:>4} {'(no memory)':>27} {r['wheel_sinkage_m'] * 1e3:10.1f} "
                  f"{r['R_wheels_N'] / 1e3:13.3f} {'-':>7} {r['cpu_s']:6.1f}")
        for r in mem["passes"]:
            print(f"{r['pass']:>4} {r['zmax_m'] * 1e3:9.1f} {r['growth_m'] * 1e3:9.2f} {r['rut_m'] * 1e3:7.1f} "
                  f"{r['wheel_sinkage_m'] * 1e3:10.1f} {r['R_wheels_N'] / 1e3:13.3f} {r['R_soil_N'] / 1e3:7.2f} "
                  f"{r['cpu_s']:6.1f}")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(results), 2, figsize=(11, 3.6 * len(results)), squeeze=False)
    for (virgin, mem), (ax0, ax1) in zip(results, axes):
        for k in sorted({0, 1, args.passes - 1}):
            if k < len(mem["profiles"]):
                ax0.plot(mem["profile_x"], -mem["profiles"][k] * 1e3, lw=0.9, label=f"after pass {k + 1}")
        ax0.axvspan(*WINDOW, color="0.9", zorder=0)
        ax0.set_xlabel("x [m]")
        ax0.set_ylabel("-z_max [mm]")
        ax0.set_title(f"{mem['soil']}: largest sinkage reached")
        ax0.legend(fontsize=8)
        n = [r["pass"] for r in mem["passes"]]
        ax1.plot(n, [r["R_soil_N"] / 1e3 for r in mem["passes"]], "s-", label="R: compaction work per metre")
        ax1.plot(n, [r["R_wheels_N"] / 1e3 for r in mem["passes"]], "o:", lw=0.8,
                 label="element: wheels' work per metre")
        ax1.set_xlabel("pass")
        ax1.set_ylabel("motion resistance [kN]")
        ax2 = ax1.twinx()
        ax2.plot(n, [r["zmax_m"] * 1e3 for r in mem["passes"]], "^-", color="C3", label="z_max")
        ax2.set_ylabel("mean z_max [mm]", color="C3")
        ax1.set_title(f"{mem['soil']}: per pass")
        ax1.legend(fontsize=8, loc="center right")
    fig.tight_layout()
    fig.savefig(targets[0], dpi=110)
    data = [{k: v for k, v in part.items() if k not in ("profile_x", "profiles")} for pair in results for part in pair]
    targets[1].write_text(json.dumps(data, indent=2))
    print(f"\nfigure {targets[0]}, table {targets[1]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
