"""Pin stiffness (pitch track) and bending stiffness (band) sweeps over decades.

The M1A1's 7-wheel ground segment (`exudyn_twt.studies.sweeps.ground_case`, flat LETE sand, the
vehicle file's EA, mass, width, pitch 0.19 m, static tension) with

- the pitch track (adaptive mesh, 24 pitches, pins at A and B at the start) and its pin
  stiffness k = factor x the file's 4000 N m/rad;
- the band (``--band-elements``, default 600: the element must be shorter than the
  bending length sqrt(EI / T), 15 mm at the default, see sweep_band_mesh.py) and its EI =
  factor x the file's 53 N m^2;

factor 0 (the paper's string) ... 1e4. Two loadings for every stiffness:

- fixed wheel states: the wheels where the default track (factor 1) carries the static
  load (77.7 kN each); reported: F_z on every wheel, the end wheel's F_x, the largest
  tension, the ground force, the peak pressure, the track's depth at mid-bay between
  wheels 4 and 5, and the track shape;
- settled: every wheel carrying the static load; reported: centre- and end-wheel sinkage
  and the largest tension.

Also the dimensionless numbers that say how stiff "stiff" is: band, the bending length
sqrt(EI / T_max) against the wheel contact length (~13 cm) and the wheel spacing (0.76 m);
pitch, k / (T_max d), the pin's torque per kink angle against the chain's geometric
stiffness (tension x pitch).

    python examples/sweep_stiffness.py --out sweep-results [--quick] [--overwrite]

Writes ``stiffness.csv`` and ``stiffness.png``; prints the tables. See docs/sweeps.md.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

_ROOT = Path(__file__).resolve().parents[1]
if (_ROOT / "exudyn_twt" / "sweeps.py").is_file():    # run from a source checkout: use its package
    sys.path.insert(0, str(_ROOT))

from exudyn_twt.element.segment import TrackSolveError
from exudyn_twt.studies.sweeps import claim_outputs, format_table, ground_case, mid_bay_sinkage, wheel_sinkage, write_csv

FULL_FACTORS = (0.0, 1e-3, 1e-2, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0, 1e4)
QUICK_FACTORS = (0.0, 1e-3, 1.0, 10.0, 100.0, 1000.0)
FULL_BAND_ELEMENTS = 600
QUICK_BAND_ELEMENTS = 150
SHAPE_FACTORS = (0.0, 1.0, 10.0, 100.0, 1000.0)
KINDS = ("band", "pitch")


def _check_factors(values) -> tuple[float, ...]:
    vals = tuple(values)
    if not vals:
        raise ValueError("stiffness factors: give at least one")
    for v in vals:
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) \
                or not math.isfinite(v) or v < 0:
            raise ValueError(f"stiffness factors must be finite numbers >= 0, got {v!r}")
    return tuple(sorted(set(float(v) for v in vals)))


def _track(case, kind: str, stiffness: float):
    return case.band(stiffness) if kind == "band" else case.pitch_track(pin_stiffness=stiffness)


def sweep_one(case, kind: str, factors, band_elements: int = FULL_BAND_ELEMENTS) -> dict:
    """One family (``kind`` "band" or "pitch") over ``factors`` x the vehicle file's stiffness.

    Returns ``default`` (the file's stiffness: N m^2 or N m/rad), ``fixed_states``, ``rows``
    (one dict per factor; forces [N], lengths [m], pressure [Pa]) and ``shapes`` (factor ->
    node positions (m, 2) [m] at the fixed states).
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    tr = case.vehicle.track
    default = tr.bending_stiffness if kind == "band" else tr.pin_stiffness
    q_fix, _ = case.settle(case.segment(_track(case, kind, default), band_elements))
    n = case.n_wheels
    rows, shapes = [], {}
    for f in factors:
        k = f * default
        track = _track(case, kind, k)
        row = {"kind": kind, "factor": f, "stiffness": k}
        try:
            sol, q_set, sol_set = case.fixed_and_settled(track, band_elements, q_fix)
        except TrackSolveError as exc:
            row["error"] = f"{type(exc).__name__}: {str(exc)[:160]}"
            rows.append(row)
            continue
        for i in range(n):
            row[f"Fz{i + 1}"] = float(sol.forces[i, 1])
        T = float(np.max(sol.tension))
        sink = wheel_sinkage(case, q_set)
        row.update(Fx_end=float(sol.forces[0, 0]), T_max=T, ground_Fz=float(sol.ground_force[1]),
                   p_max=float(np.max(sol.ground.pressure)), mid_bay=mid_bay_sinkage(case, q_fix, sol, n // 2),
                   sink_centre=float(sink[n // 2]), sink_end=float(sink[0]),
                   T_max_settled=float(np.max(sol_set.tension)))
        if kind == "band":
            row["bending_length"] = math.sqrt(k / T)
        else:
            row["pin_ratio"] = k / (T * tr.pitch)
        rows.append(row)
        shapes[f] = sol.nodes.copy()
    return {"kind": kind, "default": default, "fixed_states": q_fix, "rows": rows, "shapes": shapes}


def run_sweep(factors=FULL_FACTORS, *, vehicle: str = "m1a1", band_elements: int = FULL_BAND_ELEMENTS) -> dict:
    """Both families; returns ``{"band": ..., "pitch": ..., "case": ...}`` (see `sweep_one`)."""
    factors = _check_factors(factors)
    if isinstance(band_elements, bool) or not isinstance(band_elements, (int, np.integer)) or band_elements < 2:
        raise ValueError(f"band_elements must be an integer >= 2, got {band_elements!r}")
    case = ground_case(vehicle)
    out = {kind: sweep_one(case, kind, factors, int(band_elements)) for kind in KINDS}
    out["case"] = case
    out["band_elements"] = int(band_elements)
    return out


def report(res: dict) -> str:
    case = res["case"]
    lines = [f"{case.vehicle.name} ground segment on flat {getattr(case.soil, 'name', 'soil')}, "
             f"{case.load / 1e3:.1f} kN per wheel; band {res['band_elements']} elements, pitch track "
             f"{case.vehicle.track.pitch:g} m (adaptive); fixed states: settled with the default stiffness"]
    n = case.n_wheels
    for kind in KINDS:
        fam = res[kind]
        unit = "N m^2" if kind == "band" else "N m/rad"
        lines.append(f"=== {kind}: default {fam['default']:g} {unit} (factor 1)")
        extra = ("bending_length", "l_b mm", ".1f") if kind == "band" else ("pin_ratio", "k/(T d)", ".3g")
        cols = [("factor", "factor", "g"), ("stiffness", unit, ".4g")]
        cols += [(f"Fz{i + 1}", f"Fz{i + 1}", ".2f") for i in range(n)]
        cols += [("Fx_end", "Fx_end", ".1f"), ("T_max", "Tmax", ".1f"), ("ground_Fz", "ground", ".1f"),
                 ("p_max", "p_max kPa", ".0f"), ("mid_bay", "mid-bay mm", ".2f"), extra,
                 ("sink_centre", "sink4 mm", ".2f"), ("sink_end", "sink1 mm", ".2f"),
                 ("T_max_settled", "Tmax set.", ".1f")]
        scaled = []
        for r in fam["rows"]:
            s = dict(r)
            for key in list(s):
                if key.startswith("Fz") or key in ("Fx_end", "T_max", "ground_Fz", "T_max_settled"):
                    s[key] = s[key] / 1e3
            for key in ("mid_bay", "sink_centre", "sink_end", "bending_length"):
                if key in s:
                    s[key] = s[key] * 1e3
            if "p_max" in s:
                s["p_max"] /= 1e3
            scaled.append(s)
        lines.append("forces in kN; F_z, F_x, Tmax, ground, p_max, mid-bay at the fixed states; "
                     "sink, Tmax set. settled")
        lines.append(format_table(scaled, cols))
        for r in fam["rows"]:
            if "error" in r:
                lines.append(f"  factor {r['factor']:g} failed: {r['error']}")
    return "\n".join(lines)


def plot(res: dict, path: Path) -> Path:
    """Per family: wheel forces vs stiffness, tension and sinkage vs stiffness, track shapes."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    case = res["case"]
    n = case.n_wheels
    fig, axes = plt.subplots(2, 3, figsize=(16, 8.5))
    for row_ax, kind in zip(axes, KINDS):
        fam = res[kind]
        rows = [r for r in fam["rows"] if "error" not in r]
        f = np.array([r["factor"] for r in rows])
        positive = f[f > 0]
        lin = positive.min() if positive.size else 1.0
        unit = "EI" if kind == "band" else "pin stiffness"
        ax, bx, cx = row_ax
        for i in range(n // 2 + 1):       # symmetric case: wheels 1..4 (rear half and the centre)
            ax.plot(f, [r[f"Fz{i + 1}"] / 1e3 for r in rows], "o-", ms=3, label=f"wheel {i + 1}")
        ax.axhline(case.load / 1e3, color="k", lw=0.5, ls=":")
        bx.plot(f, [r["T_max"] / 1e3 for r in rows], "o-", ms=3, color="C0", label="largest tension, fixed states")
        bx.plot(f, [r["T_max_settled"] / 1e3 for r in rows], "s--", ms=3, color="C0", label="largest tension, settled")
        sx = bx.twinx()
        sx.plot(f, [r["sink_centre"] * 1e3 for r in rows], "o-", ms=3, color="C3",
                label="centre-wheel sinkage, settled")
        sx.plot(f, [r["sink_end"] * 1e3 for r in rows], "s--", ms=3, color="C3", label="end-wheel sinkage, settled")
        sx.set_ylabel("sinkage [mm]", color="C3")
        for a in (ax, bx):
            a.set_xscale("symlog", linthresh=lin)
            a.set_xlim(0.0, 1.5 * f.max())
            a.axvline(1.0, color="0.6", lw=0.8)
            a.set_xlabel(f"{unit} / default ({fam['default']:g}); 0 = string")
            a.grid(True, lw=0.3)
        ax.set_ylabel("F_z at the fixed states [kN]")
        ax.set_title(f"{kind}: wheel forces (fixed wheel states)", fontsize=9)
        ax.legend(fontsize=7)
        bx.set_ylabel("tension [kN]", color="C0")
        bx.set_title(f"{kind}: tension and sinkage", fontsize=9)
        h1, l1 = bx.get_legend_handles_labels()
        h2, l2 = sx.get_legend_handles_labels()
        bx.legend(h1 + h2, l1 + l2, fontsize=7, loc="center left")
        q = fam["fixed_states"]
        for j, fac in enumerate(SHAPE_FACTORS):
            if fac in fam["shapes"]:
                nodes = fam["shapes"][fac]
                cx.plot(nodes[:, 0], nodes[:, 1] * 1e3, lw=1, color=plt.get_cmap("plasma")(j / len(SHAPE_FACTORS)),
                        label=f"{fac:g} x default")
        for x, z in q[:, :2]:
            cx.plot(x + case.wheel.radius * np.cos(np.linspace(-np.pi, 0, 60)),
                    (z + case.wheel.radius * np.sin(np.linspace(-np.pi, 0, 60))) * 1e3, color="0.5", lw=0.6)
        cx.axhline(0.0, color="k", lw=0.6)
        cx.set_ylim(-45, 15)
        cx.set_xlabel("X [m]")
        cx.set_ylabel("Z [mm] (surface at 0)")
        cx.set_title(f"{kind}: track shape at the fixed states (wheel rims grey)", fontsize=9)
        cx.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def csv_columns(n_wheels: int) -> list[str]:
    return (["kind", "factor", "stiffness"] + [f"Fz{i + 1}" for i in range(n_wheels)]
            + ["Fx_end", "T_max", "ground_Fz", "p_max", "mid_bay", "bending_length", "pin_ratio", "sink_centre",
               "sink_end", "T_max_settled", "error"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="sweep-results", help="output folder (created)")
    ap.add_argument("--quick", action="store_true", help="small version (6 factors, band 150 elements)")
    ap.add_argument("--overwrite", action="store_true", help="replace existing stiffness.csv / stiffness.png")
    ap.add_argument("--factors", type=float, nargs="+", default=None, help="stiffness / default factors")
    ap.add_argument("--band-elements", type=int, default=None, help="elements of the band")
    ap.add_argument("--vehicle", default="m1a1", help="vehicle name or file")
    args = ap.parse_args(argv)
    factors = args.factors or (QUICK_FACTORS if args.quick else FULL_FACTORS)
    band_elements = args.band_elements or (QUICK_BAND_ELEMENTS if args.quick else FULL_BAND_ELEMENTS)
    try:
        _check_factors(factors)
        if band_elements < 2:
            raise ValueError(f"--band-elements must be >= 2, got {band_elements}")
        case = ground_case(args.vehicle)
        paths = claim_outputs(args.out, ["stiffness.csv", "stiffness.png"], args.overwrite)
    except ValueError as exc:
        ap.error(str(exc))
    res = run_sweep(factors, vehicle=args.vehicle, band_elements=band_elements)
    print(report(res))
    write_csv(paths["stiffness.csv"], res["band"]["rows"] + res["pitch"]["rows"], csv_columns(case.n_wheels))
    plot(res, paths["stiffness.png"])
    print(f"wrote {paths['stiffness.csv']} and {paths['stiffness.png']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
