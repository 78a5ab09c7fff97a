"""Band track mesh convergence, 6 ... 600 elements: error, observed order, cost per element.

Two cases (physics core only, no Exudyn model):

1. The M1A1's 7-wheel ground segment, band track with the vehicle file's EA, mass, width
   and bending stiffness, on flat LETE sand (`exudyn_twt.studies.sweeps.ground_case`).
   - At fixed wheel states (the wheels settled under their static load, 77.7 kN each, with
     the reference mesh): end-wheel and centre-wheel F_z, end-wheel F_x, the largest element
     tension and the vertical ground force.
   - Settled with each mesh (every wheel carrying the static load): the centre wheel's
     and the end wheel's sinkage (the end wheels sink deepest).
   Errors are relative to a reference mesh (default 2400 elements, 4 x the finest of the
   sweep, so that the 600-element error is measured too); the observed order is the
   least-squares slope over the asymptotic range, the meshes whose element is shorter
   than both the bending length sqrt(EI / T_max) and a third of the wheel's contact length.
2. The two-wheel rig's hanging band (a string, EI = 0) against Irvine's elastic catenary
   (closed form): mid-span sag and horizontal tension H.

Cost: CPU time of one solve with its Jacobian, for a 5 mm rolling step (2 ms at 2.5 m/s)
from the committed settled state (predictor from the committed state, no warm start),
best of ``--repeats`` batches of `time.process_time` (the machine is shared and noisy; the
best of a few is the reproducible number; compare trends, not single digits).

    python examples/sweep_band_mesh.py --out sweep-results [--quick] [--overwrite]

Writes ``band_mesh.csv`` and ``band_mesh.png`` in ``--out``; prints the tables. See
docs/sweeps.md.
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

from exudyn_twt.studies import two_wheel
from exudyn_twt.terramechanics.closed_forms import elastic_catenary
from exudyn_twt.element.segment import TrackSolveError
from exudyn_twt.studies.sweeps import (best_process_time, claim_outputs, format_table, ground_case, observed_order,
                               wheel_sinkage, write_csv)

FULL_ELEMENTS = (6, 8, 10, 13, 16, 21, 27, 35, 45, 60, 75, 100, 125, 150, 200, 250, 300, 400, 500, 600)
FULL_REFERENCE = 2400
FULL_CATENARY = (6, 12, 24, 48, 96, 192, 384)
QUICK_ELEMENTS = (6, 12, 24, 48, 96, 192, 300, 400)
QUICK_REFERENCE = 1600
QUICK_CATENARY = (6, 12, 24, 48)

QUANTITIES = {
    # key: (description, unit scale, unit)
    "Fz_end": ("F_z on the rear (end) wheel, fixed states", 1e-3, "kN"),
    "Fz_centre": ("F_z on the centre wheel, fixed states", 1e-3, "kN"),
    "Fx_end": ("F_x on the rear (end) wheel, fixed states", 1e-3, "kN"),
    "T_max": ("largest element tension, fixed states", 1e-3, "kN"),
    "ground_Fz": ("vertical ground force, fixed states", 1e-3, "kN"),
    "sink_centre": ("centre-wheel sinkage, settled", 1e3, "mm"),
    "sink_end": ("rear (end) wheel sinkage, settled", 1e3, "mm"),
}
CATENARY_QUANTITIES = {"sag": "hanging mid-span sag vs Irvine", "H": "hanging horizontal tension vs Irvine"}
ROLL_STEP = 0.005     # rolling step of the timed solve [m]
TIME_STEP = 2e-3      # its time step [s]


def _check_elements(name: str, values) -> tuple[int, ...]:
    vals = tuple(values)
    if not vals:
        raise ValueError(f"{name} must list at least one element count")
    for v in vals:
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 2:
            raise ValueError(f"{name}: every element count must be an integer >= 2, got {v!r}")
    return tuple(sorted(set(int(v) for v in vals)))


def _outputs(case, seg_fixed_sol, q_settled) -> dict:
    s = seg_fixed_sol
    return {"Fz_end": float(s.forces[0, 1]), "Fz_centre": float(s.forces[case.n_wheels // 2, 1]),
            "Fx_end": float(s.forces[0, 0]), "T_max": float(np.max(s.tension)),
            "ground_Fz": float(s.ground_force[1]),
            "sink_centre": float(wheel_sinkage(case, q_settled)[case.n_wheels // 2]),
            "sink_end": float(wheel_sinkage(case, q_settled)[0])}


def run_sweep(elements=FULL_ELEMENTS, reference_elements: int = FULL_REFERENCE, *, vehicle: str = "m1a1",
              bending_stiffness: float | None = None, repeats: int = 5, timing: bool = True) -> dict:
    """Mesh convergence of the band on the vehicle's ground segment (case 1).

    Parameters
    ----------
    elements : element counts of the M1A1 band sweep (integers >= 2)
    reference_elements : the reference mesh; must exceed every count of ``elements``
    vehicle : vehicle name or file
    bending_stiffness : band EI [N m^2] (default: the vehicle file's)
    repeats : timing batches (best of)
    timing : measure the cost per solve

    Returns
    -------
    dict with ``rows`` (one dict per element count: values, relative errors ``err_<key>``,
    ``time_per_solve`` [s], ``time_per_element`` [s]), ``reference`` (values),
    ``orders`` (key -> observed order over ``fit_range``), ``fit_range`` (first, last
    element count), ``bending_length`` [m], ``contact_length`` [m], ``case``, ``track``,
    ``label`` (``"band EI=..."`` or ``"string"``).
    """
    elements = _check_elements("elements", elements)
    if isinstance(reference_elements, bool) or not isinstance(reference_elements, (int, np.integer)) \
            or reference_elements <= max(elements):
        raise ValueError(f"reference_elements must be an integer > the largest sweep count {max(elements)}, "
                         f"got {reference_elements!r}")
    if int(repeats) < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats!r}")
    case = ground_case(vehicle)
    track = case.band(bending_stiffness)
    label = f"band EI={track.bending_stiffness:g}" if track.bending_stiffness > 0 else "string"

    # reference: settled with the finest mesh; its wheel states are the fixed input of every mesh
    q_fix, ref_sol = case.settle(case.segment(track, int(reference_elements)))
    reference = _outputs(case, ref_sol, q_fix)
    t_ref = float(np.max(ref_sol.tension))
    bending_length = math.sqrt(track.bending_stiffness / t_ref) if track.bending_stiffness > 0 else 0.0
    centre = q_fix[case.n_wheels // 2, :2]
    inside = np.hypot(*(ref_sol.nodes - centre).T) < case.wheel.radius
    h_ref = ref_sol.length / (ref_sol.nodes.shape[0] - 1)
    contact_length = float(np.count_nonzero(inside) * h_ref)
    h_asym = min(bending_length, contact_length / 3.0) if bending_length > 0 else contact_length / 3.0

    q_step = q_fix.copy()
    q_step[:, 0] += ROLL_STEP
    q_step[:, 2] -= ROLL_STEP / case.wheel.radius
    qd_step = (q_step - q_fix) / TIME_STEP

    rows = []
    for n in elements:
        row = {"case": label, "elements": n, "h": ref_sol.length / n}
        try:
            fixed, q_set, _ = case.fixed_and_settled(track, n, q_fix)
        except TrackSolveError as exc:
            row["error"] = f"{type(exc).__name__}: {str(exc)[:160]}"
            rows.append(row)
            continue
        row.update(_outputs(case, fixed, q_set))
        for key in QUANTITIES:
            row["err_" + key] = abs(row[key] - reference[key]) / abs(reference[key])
        if timing:
            seg_t = case.segment(track, n, warm_start=False)
            seg_t.commit(seg_t.solve(q_fix))
            cost = best_process_time(lambda: seg_t.solve(q_step, qd_step, TIME_STEP), repeats=repeats)
            row["time_per_solve"] = cost
            row["time_per_element"] = cost / n
        rows.append(row)

    ok = [r for r in rows if "error" not in r and r["h"] <= h_asym * (1 + 1e-12)]
    fit_range = (ok[0]["elements"], ok[-1]["elements"]) if ok else None
    orders = {key: observed_order([r["elements"] for r in ok], [r["err_" + key] for r in ok]) for key in QUANTITIES}

    return {"rows": rows, "reference": reference, "reference_elements": int(reference_elements),
            "orders": orders, "fit_range": fit_range, "bending_length": bending_length,
            "contact_length": contact_length, "asymptotic_element": h_asym, "fixed_states": q_fix,
            "case": case, "track": track, "label": label}


def catenary_sweep(elements=FULL_CATENARY) -> dict:
    """The two-wheel rig's hanging band (string, `exudyn_twt.studies.two_wheel`) against Irvine's
    elastic catenary: mid-span sag and horizontal tension H (F_x on the first wheel).

    Returns ``rows`` (elements, h, sag [m], H [N], relative errors ``err_sag``, ``err_H``),
    ``orders`` (least squares over n >= 12) and ``exact`` (Irvine's sag [m], H [N]).
    """
    elements = _check_elements("catenary elements", elements)
    cat = elastic_catenary(two_wheel.SPAN, 0.0, two_wheel.LENGTH, two_wheel.EA, two_wheel.MASS * 9.81)
    rows = []
    for n in elements:
        _, _, sol = two_wheel.solve_hanging(None, n)
        sag = two_wheel.mid_span_sag(sol)
        H = float(sol.forces[0, 0])
        rows.append({"case": "catenary", "elements": n, "h": two_wheel.LENGTH / n, "sag": sag, "H": H,
                     "err_sag": abs(sag - cat.sag_at_midspan()) / cat.sag_at_midspan(),
                     "err_H": abs(H - cat.H) / cat.H})
    fit = [r for r in rows if r["elements"] >= 12]
    orders = {key: observed_order([r["elements"] for r in fit], [r["err_" + key] for r in fit])
              for key in CATENARY_QUANTITIES}
    return {"rows": rows, "orders": orders, "exact": {"sag": cat.sag_at_midspan(), "H": cat.H}}


def report(series: list[dict], catenary: dict) -> str:
    """The printed tables: one block per ground-segment series, then the catenary."""
    lines = []
    for res in series:
        case, track = res["case"], res["track"]
        lines += [f"=== {res['label']}: {case.vehicle.name} ground segment, EA = {track.EA:.3g} N, "
                  f"EI = {track.bending_stiffness:g} N m^2, flat {getattr(case.soil, 'name', 'soil')}, "
                  f"{case.load / 1e3:.1f} kN per wheel, pretension {case.pretension / 1e3:.1f} kN; "
                  f"reference {res['reference_elements']} elements",
                  f"bending length sqrt(EI/T_max) = {res['bending_length'] * 1e3:.1f} mm, centre-wheel contact "
                  f"length {res['contact_length'] * 1e3:.0f} mm -> asymptotic range: element <= "
                  f"{res['asymptotic_element'] * 1e3:.1f} mm, elements {res['fit_range']}"]
        cols = [("elements", "n", "d"), ("h", "h m", ".4f")]
        cols += [(k, f"{k} {u}", ".3f" if u == "mm" else ".2f") for k, (_, _, u) in QUANTITIES.items()]
        scaled = []
        for r in res["rows"]:
            row = dict(r)
            for k, (_, f, _) in QUANTITIES.items():
                if k in row:
                    row[k] = row[k] * f
            row["ms"] = r.get("time_per_solve", math.nan) * 1e3
            row["us_el"] = r.get("time_per_element", math.nan) * 1e6
            scaled.append(row)
        lines.append(format_table(scaled, cols + [("ms", "ms/solve", ".3f"), ("us_el", "us/element", ".2f")]))
        for r in res["rows"]:
            if "error" in r:
                lines.append(f"  {r['elements']} elements failed: {r['error']}")
        lines.append("reference: " + ", ".join(f"{k} {res['reference'][k] * f:.4f}"
                                               for k, (_, f, _) in QUANTITIES.items()))
        lines.append("relative error against the reference:")
        lines.append(format_table(res["rows"], [("elements", "n", "d")] + [("err_" + k, k, ".2e") for k in QUANTITIES]))
        lines.append("observed order (least squares over the asymptotic range): "
                     + ", ".join(f"{k} {p:.2f}" for k, p in res["orders"].items()))
        lines.append("")
    ex = catenary["exact"]
    lines.append(f"=== two-wheel hanging band (string) vs Irvine's elastic catenary: sag {ex['sag']:.5f} m, "
                 f"H {ex['H']:.1f} N")
    lines.append(format_table(catenary["rows"], [("elements", "n", "d"), ("sag", "sag m", ".6f"),
                                                 ("err_sag", "err sag", ".2e"), ("H", "H N", ".2f"),
                                                 ("err_H", "err H", ".2e")]))
    lines.append("observed order (n >= 12): " + ", ".join(f"{k} {p:.2f}" for k, p in catenary["orders"].items()))
    return "\n".join(lines)


def _error_panel(ax, res: dict, title: str) -> None:
    rows = [r for r in res["rows"] if "error" not in r]
    n = np.array([r["elements"] for r in rows], float)
    for k, (desc, _, _) in QUANTITIES.items():
        e = np.array([r["err_" + k] for r in rows])
        good = e > 0
        ax.loglog(n[good], e[good], "o-", ms=3, lw=1, label=f"{desc} (p = {res['orders'][k]:.2f})")
    if res["fit_range"]:
        ax.axvspan(*res["fit_range"], color="0.9", zorder=0, label="fit (asymptotic) range")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("elements over the ground segment")
    ax.grid(True, which="both", lw=0.3)


def _slopes(ax, n_lo: float, n_hi: float, e0: float = 0.3) -> None:
    nn = np.array([n_lo, n_hi])
    for p, style in ((1, ":"), (2, "-.")):
        ax.loglog(nn, e0 * (nn / nn[0]) ** -p, "k" + style, lw=0.8, label=f"slope -{p}")


def plot(series: list[dict], catenary: dict, path: Path) -> Path:
    """log-log error vs elements with reference slopes (one panel per series, the
    catenary with the string); cost per solve and per element vs elements."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(series) + 1, figsize=(6 * (len(series) + 1), 5.2))
    n_all = [r["elements"] for res in series for r in res["rows"]]
    for ax, res in zip(axes, series):
        _error_panel(ax, res, f"{res['label']} (reference {res['reference_elements']} elements)")
        _slopes(ax, min(n_all), max(n_all))
        ax.set_ylabel("relative error against the reference mesh")
    cr = catenary["rows"]
    ax = axes[len(series) - 1]
    ax.loglog([r["elements"] for r in cr], [r["err_sag"] for r in cr], "k^--", ms=4, lw=1,
              label=f"two-wheel hanging sag vs Irvine (p = {catenary['orders']['sag']:.2f})")
    for ax in axes[:-1]:
        ax.legend(fontsize=6, loc="lower left")
    bx = axes[-1]
    cx = bx.twinx()
    for i, res in enumerate(series):
        rows = [r for r in res["rows"] if "time_per_solve" in r]
        if not rows:
            continue
        n = np.array([r["elements"] for r in rows], float)
        t = np.array([r["time_per_solve"] for r in rows])
        bx.loglog(n, t * 1e3, "o-", color=f"C{i}", label=f"{res['label']}: ms per solve")
        cx.semilogx(n, t / n * 1e6, "s--", color=f"C{i}", ms=3, label=f"{res['label']}: us per element")
    bx.set_ylabel("CPU ms per solve with Jacobian (solid)")
    cx.set_ylabel("CPU us per element (dashed)")
    cx.set_ylim(bottom=0)
    bx.set_xlabel("elements")
    bx.set_title("cost of a 5 mm rolling step (best of N, process time; shared machine)", fontsize=9)
    bx.grid(True, which="both", lw=0.3)
    h1, l1 = bx.get_legend_handles_labels()
    h2, l2 = cx.get_legend_handles_labels()
    bx.legend(h1 + h2, l1 + l2, fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


CSV_COLUMNS = (["case", "elements", "h"] + list(QUANTITIES) + ["err_" + k for k in QUANTITIES]
               + ["time_per_solve", "time_per_element", "sag", "err_sag", "H", "err_H", "error"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="sweep-results", help="output folder (created)")
    ap.add_argument("--quick", action="store_true", help="small version (8 meshes up to 400, reference 1600)")
    ap.add_argument("--overwrite", action="store_true", help="replace existing band_mesh.csv / band_mesh.png")
    ap.add_argument("--elements", type=int, nargs="+", default=None, help="element counts of the sweep")
    ap.add_argument("--reference", type=int, default=None, help="reference mesh (elements)")
    ap.add_argument("--bending-stiffness", type=float, default=None,
                    help="band EI [N m^2] of the first series (default: the vehicle file's); the second is EI = 0")
    ap.add_argument("--vehicle", default="m1a1", help="vehicle name or file")
    ap.add_argument("--repeats", type=int, default=5, help="timing batches (best of)")
    args = ap.parse_args(argv)
    elements = args.elements or (QUICK_ELEMENTS if args.quick else FULL_ELEMENTS)
    reference = args.reference or (QUICK_REFERENCE if args.quick else FULL_REFERENCE)
    try:
        if args.bending_stiffness is not None and not (math.isfinite(args.bending_stiffness)
                                                       and args.bending_stiffness > 0):
            raise ValueError(f"--bending-stiffness must be a finite number > 0 N m^2 (EI = 0 is always run), "
                             f"got {args.bending_stiffness!r}")
        _check_elements("--elements", elements)
        if reference <= max(elements):
            raise ValueError(f"--reference must exceed the largest element count {max(elements)}, got {reference}")
        if args.repeats < 1:
            raise ValueError(f"--repeats must be >= 1, got {args.repeats}")
        ground_case(args.vehicle)
        paths = claim_outputs(args.out, ["band_mesh.csv", "band_mesh.png"], args.overwrite)
    except ValueError as exc:
        ap.error(str(exc))
    series = [run_sweep(elements, reference, vehicle=args.vehicle, bending_stiffness=ei, repeats=args.repeats)
              for ei in (args.bending_stiffness, 0.0)]
    catenary = catenary_sweep(QUICK_CATENARY if args.quick else FULL_CATENARY)
    print(report(series, catenary))
    write_csv(paths["band_mesh.csv"], [r for res in series for r in res["rows"]] + catenary["rows"], CSV_COLUMNS)
    plot(series, catenary, paths["band_mesh.png"])
    print(f"wrote {paths['band_mesh.csv']} and {paths['band_mesh.png']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
