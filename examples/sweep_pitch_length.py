"""Pitch length sweep: wheel-load fluctuation of the pitch track as the vehicle rolls over one pitch.

The M1A1's 7-wheel ground segment (`exudyn_twt.studies.sweeps.ground_case`: the vehicle file's
wheels, EA, mass, width, pin stiffness, static tension; flat LETE sand) with an adaptive
pitch track of 8 ... 48 pitches over the 4.56 m segment (pitch 0.57 ... 0.095 m; the
M1A1's T-158 has 24, 0.19 m). For each pitch:

1. the wheel heights at which every wheel carries the static load (77.7 kN) *on average
   over one pitch of travel*: settled at the start position, then corrected by Newton
   steps on the pitch-averaged forces (the settled Jacobian dF_z/dZ) until the averages
   are within ``--load-tolerance`` of the load;
2. a short rolling trajectory at those heights (`exudyn_twt.vehicles.vehicle_model.rolling_table`,
   `one_way`: all wheels roll forward without slip, ``--steps`` steps per pitch), half a
   pitch of lead-in and then one pitch recorded.

Reported: the 4th (centre) wheel's F_z over that pitch (peak-to-peak, RMS of the
fluctuation, its harmonics in travel: amplitude A_k at k times the pitch-passage frequency
v / d), the end wheel's peak-to-peak and the peak-to-peak of the largest tension. The
segment is quasi-static (no track inertia) and rolls without slip (no soil shear), so the
force over a pitch depends on the travel only, not on the speed; the frequency column is
v / d at ``--speed`` (default 11 m/s, the default run's top speed).

    python examples/sweep_pitch_length.py --out sweep-results [--quick] [--overwrite]

Writes ``pitch_length.csv`` and ``pitch_length.png``; prints the table. See docs/sweeps.md.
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
from exudyn_twt.studies.sweeps import claim_outputs, format_table, ground_case, wheel_sinkage, write_csv

FULL_COUNTS = (8, 10, 12, 14, 16, 18, 20, 24, 28, 30, 36, 42, 48)
QUICK_COUNTS = (12, 24, 48)
STEPS_PER_PITCH = 40
REFERENCE_SPEED = 11.0        # m/s: the default run reaches 25 mph (paper Fig. 10)
HARMONICS = 4


def _check_counts(values) -> tuple[int, ...]:
    vals = tuple(values)
    if not vals:
        raise ValueError("pitch counts: give at least one")
    for v in vals:
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 2:
            raise ValueError(f"pitch counts must be integers >= 2, got {v!r}")
    return tuple(sorted(set(int(v) for v in vals)))


def roll_one_pitch(case, track, q: np.ndarray, steps: int = STEPS_PER_PITCH, speed: float = 1.0) -> dict:
    """Roll the wheels forward without slip at heights ``q[:, 1]``: half a pitch of lead-in,
    then one pitch recorded (``steps`` samples, one period).

    Returns ``travel`` (steps,) [m] from the window start, ``forces`` (steps, N, 3) [N, N m],
    ``tension_max`` (steps,) [N].
    """
    from exudyn_twt.vehicles.vehicle_model import one_way, rolling_table

    d = float(track.pitch)
    dt = d / steps / speed
    lead = steps // 2
    t, table = rolling_table(q, case.wheel.radius, speed, (lead + steps - 1) * dt, dt)
    res = one_way(case.segment(track), t, table)
    sel = slice(lead, lead + steps)
    return {"travel": speed * (t[sel] - t[lead]), "forces": res.forces[sel], "tension_max": res.tension_max[sel]}


def pitch_averaged_heights(case, track, steps: int = STEPS_PER_PITCH, tolerance: float = 5e-3,
                           max_passes: int = 10) -> tuple[np.ndarray, dict, int]:
    """Wheel states at which every wheel's F_z averaged over one pitch of rolling equals
    the static load (within ``tolerance`` x load).

    Newton on the heights with the Jacobian block dF_z/dZ of the settled start position.
    Returns (q, the last rolling record, passes used). Raises TrackSolveError if it
    does not balance in ``max_passes``.
    """
    q, sol = case.settle(case.segment(track))
    rows = 3 * np.arange(case.n_wheels) + 1
    Kz = sol.jacobian[np.ix_(rows, rows)]
    for k in range(1, max_passes + 1):
        rec = roll_one_pitch(case, track, q, steps)
        imbalance = rec["forces"][:, :, 1].mean(axis=0) - case.load
        if np.max(np.abs(imbalance)) <= tolerance * case.load:
            return q, rec, k
        q = q.copy()
        q[:, 1] += np.linalg.solve(Kz, -imbalance)
    raise TrackSolveError(f"pitch {track.pitch:g} m: the pitch-averaged wheel loads did not balance in {max_passes} "
                          f"passes (worst {np.max(np.abs(imbalance)) / 1e3:.2f} kN off)")


def run_sweep(pitch_counts=FULL_COUNTS, *, vehicle: str = "m1a1", steps: int = STEPS_PER_PITCH,
              speed: float = REFERENCE_SPEED, load_tolerance: float = 5e-3) -> dict:
    """Run the sweep.

    Parameters
    ----------
    pitch_counts : pitches over the ground segment (pitch = ground length / count)
    vehicle : vehicle name or file
    steps : rolling steps per pitch (samples of one period)
    speed : speed [m/s] at which the pitch-passage frequency v / d is reported
    load_tolerance : pitch-averaged wheel loads within this fraction of the static load

    Returns
    -------
    dict with ``rows`` (one dict per pitch count: pitch [m], spacing_ratio = wheel spacing /
    pitch, F4_mean, F4_pp, F4_rms, A1..A4 [N], fundamental_share (of the fluctuation
    variance), Fend_pp, Tmax_mean, Tmax_pp [N], sink4 [m], f_pitch [Hz], passes), ``series``
    (pitch count -> travel/pitch, F4 [N]), ``case``.
    """
    counts = _check_counts(pitch_counts)
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 8:
        raise ValueError(f"steps per pitch must be an integer >= 8, got {steps!r}")
    if not (math.isfinite(speed) and speed > 0):
        raise ValueError(f"speed must be a positive number of m/s, got {speed!r}")
    if not (0 < load_tolerance < 0.1):
        raise ValueError(f"load_tolerance must be in (0, 0.1), got {load_tolerance!r}")
    case = ground_case(vehicle)
    spacing = case.ground_length / (case.n_wheels - 1)
    centre = case.n_wheels // 2
    rows, series = [], {}
    for c in counts:
        d = case.ground_length / c
        track = case.pitch_track(pitch=d)
        row = {"pitches": c, "pitch": d, "spacing_ratio": spacing / d, "f_pitch": speed / d}
        try:
            q, rec, passes = pitch_averaged_heights(case, track, steps, load_tolerance)
        except TrackSolveError as exc:
            row["error"] = f"{type(exc).__name__}: {str(exc)[:160]}"
            rows.append(row)
            continue
        f4 = rec["forces"][:, centre, 1]
        fluct = f4 - f4.mean()
        amp = 2.0 * np.abs(np.fft.rfft(fluct)) / f4.size
        var = float(np.mean(fluct ** 2))
        row.update(F4_mean=float(f4.mean()), F4_pp=float(np.ptp(f4)), F4_rms=math.sqrt(var),
                   fundamental_share=float(0.5 * amp[1] ** 2 / var) if var > 0 else math.nan,
                   Fend_pp=float(np.ptp(rec["forces"][:, 0, 1])), Tmax_mean=float(rec["tension_max"].mean()),
                   Tmax_pp=float(np.ptp(rec["tension_max"])), sink4=float(wheel_sinkage(case, q)[centre]),
                   passes=passes)
        for k in range(1, HARMONICS + 1):
            row[f"A{k}"] = float(amp[k])
        rows.append(row)
        series[c] = (rec["travel"] / d, f4)
    return {"rows": rows, "series": series, "case": case, "speed": speed, "steps": steps}


COLUMNS = [("pitches", "pitches", "d"), ("pitch", "pitch m", ".4f"), ("spacing_ratio", "spacing/d", ".2f"),
           ("F4_mean", "F4 mean kN", ".2f"), ("F4_pp", "F4 p-p kN", ".2f"), ("F4_rms", "F4 rms kN", ".2f"),
           ("A1", "A1 kN", ".2f"), ("A2", "A2 kN", ".2f"), ("A3", "A3 kN", ".3f"),
           ("fundamental_share", "A1 share", ".3f"), ("Fend_pp", "Fend p-p kN", ".2f"),
           ("Tmax_mean", "Tmax kN", ".1f"), ("Tmax_pp", "Tmax p-p kN", ".2f"), ("sink4", "sink4 mm", ".2f"),
           ("f_pitch", "v/d Hz", ".1f")]
KN = ("F4_mean", "F4_pp", "F4_rms", "A1", "A2", "A3", "A4", "Fend_pp", "Tmax_mean", "Tmax_pp")


def report(res: dict) -> str:
    case = res["case"]
    tr = case.vehicle.track
    lines = [f"{case.vehicle.name} ground segment {case.ground_length:.2f} m, adaptive pitch track EA = {tr.EA:.3g} N, "
             f"pin {tr.pin_stiffness:g} N m/rad, flat {getattr(case.soil, 'name', 'soil')}, "
             f"{case.load / 1e3:.1f} kN per wheel (pitch-averaged), {res['steps']} steps per pitch; "
             f"v/d at {res['speed']:g} m/s"]
    scaled = []
    for r in res["rows"]:
        s = dict(r)
        for k in KN:
            if k in s:
                s[k] = s[k] / 1e3
        if "sink4" in s:
            s["sink4"] *= 1e3
        scaled.append(s)
    lines.append(format_table(scaled, COLUMNS))
    for r in res["rows"]:
        if "error" in r:
            lines.append(f"  {r['pitches']} pitches failed: {r['error']}")
    return "\n".join(lines)


def plot(res: dict, path: Path) -> Path:
    """F4 over one pitch of travel; fluctuation vs pitch length; harmonics."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx, cx) = plt.subplots(1, 3, figsize=(16, 4.8))
    cmap = plt.get_cmap("viridis")
    counts = sorted(res["series"])
    for i, c in enumerate(counts):
        x, f = res["series"][c]
        ax.plot(np.append(x, 1.0), np.append(f, f[0]) / 1e3, color=cmap(i / max(len(counts) - 1, 1)),
                label=f"{c} pitches ({res['case'].ground_length / c:.3f} m)")
    ax.axhline(res["case"].load / 1e3, color="k", lw=0.6, ls=":", label="static load")
    ax.set_xlabel("travel / pitch")
    ax.set_ylabel("centre (4th) wheel F_z [kN]")
    ax.set_title("4th-wheel force over one pitch of rolling", fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    rows = [r for r in res["rows"] if "error" not in r]
    d = np.array([r["pitch"] for r in rows])
    for key, lab, st in (("F4_pp", "4th wheel F_z peak-to-peak", "o-"), ("A1", "4th wheel A1 (at v/d)", "s--"),
                         ("Fend_pp", "end wheel F_z peak-to-peak", "^-"), ("Tmax_pp", "largest tension p-p", "v:")):
        bx.plot(d, np.array([r[key] for r in rows]) / 1e3, st, ms=4, label=lab)
    spacing = res["case"].ground_length / (res["case"].n_wheels - 1)
    for k in range(1, 9):
        if d.min() <= spacing / k <= d.max():
            bx.axvline(spacing / k, color="0.8", lw=0.6, zorder=0)
    bx.set_xlabel("pitch d [m]  (grey: wheel spacing / k)")
    bx.set_ylabel("kN")
    bx.set_title("load fluctuation vs pitch length (same pitch-averaged load)", fontsize=9)
    bx.legend(fontsize=7)
    bx.grid(True, lw=0.3)
    width = 0.8 / max(len(rows), 1)
    for i, r in enumerate(rows):
        k = np.arange(1, HARMONICS + 1)
        cx.bar(k + (i - len(rows) / 2) * width, [r[f"A{j}"] / 1e3 for j in k], width,
               color=cmap(i / max(len(rows) - 1, 1)), label=f"{r['pitch']:.3f} m: v/d = {r['f_pitch']:.0f} Hz")
    cx.set_yscale("log")
    cx.set_xticks(range(1, HARMONICS + 1))
    cx.set_xlabel("harmonic k (frequency k v / d)")
    cx.set_ylabel("4th-wheel F_z amplitude [kN]")
    cx.set_title(f"pitch-passage content (v = {res['speed']:g} m/s)", fontsize=9)
    cx.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


CSV_COLUMNS = ["pitches", "pitch", "spacing_ratio", "F4_mean", "F4_pp", "F4_rms"] + \
    [f"A{k}" for k in range(1, HARMONICS + 1)] + \
    ["fundamental_share", "Fend_pp", "Tmax_mean", "Tmax_pp", "sink4", "f_pitch", "passes", "error"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="sweep-results", help="output folder (created)")
    ap.add_argument("--quick", action="store_true", help=f"small version ({', '.join(map(str, QUICK_COUNTS))} pitches)")
    ap.add_argument("--overwrite", action="store_true", help="replace existing pitch_length.csv / .png")
    ap.add_argument("--pitches", type=int, nargs="+", default=None, help="pitch counts over the ground segment")
    ap.add_argument("--steps", type=int, default=STEPS_PER_PITCH, help="rolling steps per pitch")
    ap.add_argument("--speed", type=float, default=REFERENCE_SPEED, help="speed for v / d [m/s]")
    ap.add_argument("--vehicle", default="m1a1", help="vehicle name or file")
    args = ap.parse_args(argv)
    counts = args.pitches or (QUICK_COUNTS if args.quick else FULL_COUNTS)
    try:
        _check_counts(counts)
        if args.steps < 8:
            raise ValueError(f"--steps must be >= 8, got {args.steps}")
        if not (math.isfinite(args.speed) and args.speed > 0):
            raise ValueError(f"--speed must be a positive number of m/s, got {args.speed!r}")
        ground_case(args.vehicle)
        paths = claim_outputs(args.out, ["pitch_length.csv", "pitch_length.png"], args.overwrite)
    except ValueError as exc:
        ap.error(str(exc))
    res = run_sweep(counts, vehicle=args.vehicle, steps=args.steps, speed=args.speed)
    print(report(res))
    write_csv(paths["pitch_length.csv"], res["rows"], CSV_COLUMNS)
    plot(res, paths["pitch_length.png"])
    print(f"wrote {paths['pitch_length.csv']} and {paths['pitch_length.png']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
