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
printed: the element's own torque balance, the wheels' work per metre (diagnostic: the
soil pressure acts along the terrain normal, so the compaction work has no horizontal
force path in the element, and the leading wheel's footprint ahead of the segment is
missing; see docs/theory.md, "Soil memory"). Without memory every pass meets virgin soil:
the same sinkage, and the torque balance is zero (the Bekker law is elastic).

    python examples/multi_pass.py --out twt-results         # about 1.5 min of CPU
    python examples/multi_pass.py --passes 3 --soils "LETE sand"

Writes multi_pass.png and multi_pass.json into the output folder (refuses to overwrite
them without --overwrite).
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

from exudyn_twt import soils
from exudyn_twt.segment import TrackSegment
from exudyn_twt.soil_memory import SoilMemory, compaction_work, roll
from exudyn_twt.terrain import Terrain
from exudyn_twt.track import Track, Wheel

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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="twt-results", help="output folder (default: twt-results)")
    ap.add_argument("--passes", type=int, default=5, help="number of passes (>= 1, default 5)")
    ap.add_argument("--soils", nargs="+", default=["LETE sand", "heavy clay", "clayey soil"],
                    help="shipped soil names")
    ap.add_argument("--overwrite", action="store_true", help="replace existing multi_pass.png/json")
    args = ap.parse_args(argv)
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
              f"{'torque bal kN':>13} {'R kN':>7} {'cpu s':>6}")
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
                 label="element torque balance (diagnostic)")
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
