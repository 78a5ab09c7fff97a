"""Two-wheel study (paper Sec. 4.1, Table I, Fig. 7): band vs multi-pitch track on LETE sand.

Two M1A1-like roadwheels carry one track segment, (a) hanging under its own weight (the
band's mid-span sag is checked against Irvine's elastic catenary) and (b) pressed into
LETE sand over a trapezoid bump with the same wheel sinkage for every track model. Band
tracks of 6, 20 and 100 elements are compared with a multi-pitch track of 6 links of the
same unstretched length and properties. Writes ``two_wheel_table.csv`` and
``two_wheel.png`` (like Fig. 7) and prints the table. See docs/two-wheel.md.

Geometry and properties (chosen here, the paper gives none; read from
``models/rigs/two_wheel.toml``):

- roadwheels r = 0.3175 m (M1A1), centres 1.10 m apart; the lower tangent is horizontal, so
  A and B are the wheel bottoms and the A-B chord is 1.10 m;
- track pitch d = 0.19 m (M1A1 T-158), unstretched A-B length L0 = 6 d = 1.14 m (3.6 % more
  than the chord, so the hanging track sags about 13 cm), EA = 2e7 N, 110 kg/m, b = 1.27 m:
  the two tracks of the vehicle lumped into one 2D track, as in `exudyn_twt.studies.demo`;
- wheel-track contact stiffness 2e8 N/m^2;
- (b) wheel bottoms 4 cm below the flat ground (Z_wheel = r - 0.04 m); trapezoid bump
  0.15 m high, ramps 0.15 m, top 0.30 m, centred between the wheels.

Reported quantities: "tension" is the largest element tension of the segment; F_x and F_z
are the force exerted BY the track ON the first roadwheel (the second gets -F_x and the
same F_z by symmetry). The ground force, pressure peak and sinkage are reported as well.
"""
from __future__ import annotations

import argparse
import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from exudyn_twt.terramechanics import soils
from exudyn_twt.terramechanics.closed_forms import elastic_catenary
from exudyn_twt.element.segment import SegmentSolution, TrackSegment
from exudyn_twt.terramechanics.terrain import Terrain
from exudyn_twt.element.track import Track, Wheel

LBF = 4.4482216152605  # N per pound-force
RESULT_FILES = ("two_wheel_table.csv", "two_wheel.png")
"""The files ``twt two-wheel`` writes (an ``--out`` holding one is refused without ``--overwrite``)."""

def _load_rig(name: str = "two_wheel") -> dict:
    """The rig's data file ``models/rigs/<name>.toml`` (values SI, sources in the file)."""
    import tomllib

    from exudyn_twt.support._paths import models_dir
    path = models_dir() / "rigs" / f"{name}.toml"
    with open(path, "rb") as f:
        return tomllib.load(f)


RIG = _load_rig()
"""The two-wheel rig's data (``models/rigs/two_wheel.toml``)."""

RADIUS = float(RIG["radius"])                   # roadwheel radius [m]
PITCH = float(RIG["pitch"])                     # link pitch [m]
LINKS = int(RIG["links"])                       # links of the multi-pitch track
LENGTH = LINKS * PITCH                          # unstretched A-B length L0 [m]
SPAN = float(RIG["span"])                       # wheel centre distance = A-B chord [m]
EA = float(RIG["EA"])                           # axial stiffness [N]
MASS = float(RIG["mass_per_length"])            # mass per unstretched length [kg/m]
WIDTH = float(RIG["width"])                     # contact width [m]
K_WHEEL = float(RIG["contact_stiffness"])       # wheel-track contact stiffness [N/m^2]
SINKAGE = float(RIG["sinkage"])                 # wheel bottom below the flat ground in (b) [m]
BUMP = {k: float(v) for k, v in RIG["bump"].items()}
HANG_CLEARANCE = float(RIG["hang_clearance"])   # wheel bottoms above the flat ground in (a) [m]
SOIL = str(RIG["soil"])
BAND_ELEMENTS = tuple(int(n) for n in RIG["band_elements"])

# Paper, Table I [lbf]: (tension, F_x, F_z)
PAPER_TABLE = {"band": (0.188e6, 0.153e6, 0.110e6), "multi-pitch": (0.208e6, 0.138e6, 0.442e6)}


def terrain() -> Terrain:
    """The trapezoid bump centred between the wheels."""
    width = 2.0 * BUMP["ramp_length"] + BUMP["top_length"]
    return Terrain.trapezoid(start=0.5 * SPAN - 0.5 * width, **BUMP)


def wheel_states(case: str) -> np.ndarray:
    """Wheel states (X, Z, phi) of case "hanging" or "pressed" (phi = 0)."""
    bottom = HANG_CLEARANCE if case == "hanging" else -SINKAGE
    if case not in ("hanging", "pressed"):
        raise ValueError(f"case must be 'hanging' or 'pressed', got {case!r}")
    return np.array([[0.0, RADIUS + bottom, 0.0], [SPAN, RADIUS + bottom, 0.0]])


def make_segment(case: str, pitch: float | None = None, elements: int = 20) -> tuple[TrackSegment, np.ndarray]:
    """Segment of case "hanging" or "pressed"; ``pitch`` None for a band of ``elements``.

    Both cases get the soil and the bump (the hanging track just does not reach them) and
    the same unstretched length L0. The internal Newton limit is raised to 200: when a pin
    enters a slack hanging span (pin-shifted case) the solve needs about 70 iterations.
    """
    q = wheel_states(case)
    # the paper's string (no bending at the nodes or pins), so Table I is reproduced as is
    track = Track(EA=EA, mass_per_length=MASS, width=WIDTH, pitch=pitch, bending_stiffness=0.0, pin_stiffness=0.0)
    wheels = [Wheel(RADIUS, K_WHEEL), Wheel(RADIUS, K_WHEEL)]
    kind = f"multi-pitch, {LINKS} links" if pitch else f"band, {elements} elements"
    seg = TrackSegment(wheels, track, q, soil=soils.get(SOIL), terrain=terrain(), elements=elements,
                       length=LENGTH, max_iterations=200, name=f"two-wheel {case} ({kind})")
    return seg, q


def solve_hanging(pitch: float | None = None, elements: int = 20, *,
                  pin_shift: float = 0.0) -> tuple[TrackSegment, np.ndarray, SegmentSolution]:
    """Case (a): the track hangs between the wheels, clear of the bump.

    ``pin_shift`` [m]: both wheels turned by -pin_shift / r in committed steps of at most
    5 mm of track (L unchanged; the pins of a pitch track move by ``pin_shift`` towards A).
    """
    seg, q = make_segment("hanging", pitch, elements)
    q = q.copy()
    n_shift = max(1, math.ceil(abs(pin_shift) / 0.005))
    for f in np.linspace(0.0, 1.0, n_shift + 1) if pin_shift else (0.0,):
        q[:, 2] = -f * pin_shift / RADIUS
        sol = seg.solve(q)
        seg.commit(sol)
    if sol.ground.x.size and sol.ground.pressure.max() > 0.0:
        raise RuntimeError(f"{seg.name}: the hanging track touches the ground")
    return seg, q, sol


def solve_pressed(pitch: float | None = None, elements: int = 20, *, pin_shift: float = 0.0,
                  slack: float = 0.08, steps: int = 40) -> tuple[TrackSegment, np.ndarray, SegmentSolution]:
    """Case (b): the wheels at the prescribed sinkage, the track over the bump.

    A slack track reaching the soil has no unique shape until it tightens, so the state is
    reached by continuation in the track length at the final wheel positions: the first
    wheel starts turned back by ``slack`` / r (L = L0 - slack, taut) and turns forward in
    ``steps`` committed static steps (dt = 0: no slip, no shear history) to L = L0.
    ``pin_shift`` [m] turns both wheels by -pin_shift / r first, which leaves L unchanged and
    moves the pins of a pitch track by ``pin_shift`` towards A (no effect on a band).
    """
    seg, q = make_segment("pressed", pitch, elements)
    q = q.copy()
    path = [(-slack / RADIUS, 0.0)]                               # taut start, L = L0 - slack
    n_shift = max(1, math.ceil(abs(pin_shift) / 0.005))           # pins move <= 5 mm per step
    path += [(-(slack + f * pin_shift) / RADIUS, -f * pin_shift / RADIUS)
             for f in np.linspace(0.0, 1.0, n_shift + 1)[1:]] if pin_shift else []
    path += [(-(f * slack + pin_shift) / RADIUS, -pin_shift / RADIUS) for f in np.linspace(1.0, 0.0, steps + 1)[1:]]
    sol = None
    for phi_a, phi_b in path:
        q[0, 2], q[1, 2] = phi_a, phi_b
        sol = seg.solve(q)
        seg.commit(sol)
    return seg, q, sol


def mid_span_sag(sol: SegmentSolution) -> float:
    """Sag [m] of the material point s = L/2 below the A-B chord (linear along its element)."""
    A, B = sol.nodes[0], sol.nodes[-1]
    sm = 0.5 * sol.length
    p = np.array([np.interp(sm, sol.s, sol.nodes[:, 0]), np.interp(sm, sol.s, sol.nodes[:, 1])])
    z_chord = A[1] + (B[1] - A[1]) * (p[0] - A[0]) / (B[0] - A[0])
    return float(z_chord - p[1])


@dataclass
class Row:
    """One track model of the table (forces in N)."""

    track: str
    elements: int
    tension: float
    F_x: float
    F_z: float
    ground_z: float
    max_pressure: float
    max_track_sinkage: float
    hanging_sag: float
    sum_error: float = 0.0            # |sum of wheel forces - ground - weight| / max |force|
    extra: dict = field(default_factory=dict)


def _row(track: str, hang: SegmentSolution, sol: SegmentSolution) -> Row:
    total = sol.forces[:, :2].sum(axis=0)
    err = np.abs(total - sol.ground_force - sol.weight_force).max() / np.abs(sol.forces[:, :2]).max()
    return Row(track=track, elements=len(sol.s) - 1, tension=float(sol.tension.max()),
               F_x=float(sol.forces[0, 0]), F_z=float(sol.forces[0, 1]), ground_z=float(sol.ground_force[1]),
               max_pressure=float(sol.ground.pressure.max()), max_track_sinkage=float(sol.ground.sinkage.max()),
               hanging_sag=mid_span_sag(hang), sum_error=float(err))


def run_study(out_dir: str | Path = "twt-results", *, band_elements=BAND_ELEMENTS, pin_shifts=(0.5,),
              figure: bool = True, verbose: bool = True) -> dict:
    """Run the study, write the CSV table and the figure, print the table.

    Parameters
    ----------
    out_dir : path
        Output folder (created).
    band_elements : sequence of int
        Band meshes to compare (even numbers, so that a node sits at mid-span).
    pin_shifts : sequence of float
        Extra multi-pitch cases with the pins moved by these fractions of the pitch (the
        main multi-pitch row has the pins at the tangent points A and B).
    figure : bool
        Write ``two_wheel.png``.

    Returns
    -------
    dict
        ``rows`` (list of Row), ``catenary_sag`` [m], ``csv`` and ``figure`` paths,
        ``solutions`` {label: (segment, q, hanging sol, pressed segment, q, pressed sol)}.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cat = elastic_catenary(SPAN, 0.0, LENGTH, EA, MASS * 9.81)
    rows, solutions = [], {}
    for n in band_elements:
        h = solve_hanging(None, n)
        p = solve_pressed(None, n)
        rows.append(_row("band", h[2], p[2]))
        solutions[f"band {n}"] = h + p
    h = solve_hanging(PITCH)
    p = solve_pressed(PITCH)
    rows.append(_row("multi-pitch", h[2], p[2]))
    solutions["multi-pitch"] = h + p
    for f in pin_shifts:
        h = solve_hanging(PITCH, pin_shift=f * PITCH)
        p = solve_pressed(PITCH, pin_shift=f * PITCH)
        r = _row(f"multi-pitch, pins shifted {f:g} d", h[2], p[2])
        rows.append(r)
        solutions[f"multi-pitch shift {f:g}"] = h + p

    path_csv = out / "two_wheel_table.csv"
    with open(path_csv, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["track", "elements", "tension_N", "F_x_N", "F_z_N", "tension_lbf", "F_x_lbf", "F_z_lbf",
                    "force_over_tension", "ground_F_z_N", "max_pressure_Pa", "max_track_sinkage_m",
                    "hanging_sag_m"])
        for r in rows:
            w.writerow([r.track, r.elements, f"{r.tension:.6g}", f"{r.F_x:.6g}", f"{r.F_z:.6g}",
                        f"{r.tension / LBF:.6g}", f"{r.F_x / LBF:.6g}", f"{r.F_z / LBF:.6g}",
                        f"{math.hypot(r.F_x, r.F_z) / r.tension:.4f}", f"{r.ground_z:.6g}", f"{r.max_pressure:.6g}", f"{r.max_track_sinkage:.6g}",
                        f"{r.hanging_sag:.6g}"])
        for name, (t, fx, fz) in PAPER_TABLE.items():
            w.writerow([f"paper Table I: {name}", "", f"{t * LBF:.6g}", f"{fx * LBF:.6g}", f"{fz * LBF:.6g}",
                        f"{t:.6g}", f"{fx:.6g}", f"{fz:.6g}", f"{math.hypot(fx, fz) / t:.4f}", "", "", "", ""])
    path_png = out / "two_wheel.png" if figure else None
    if figure:
        plot_study(solutions, rows, path_png)
    result = {"rows": rows, "catenary_sag": cat.sag_at_midspan(), "catenary_H": cat.H, "csv": path_csv,
              "figure": path_png, "solutions": solutions}
    if verbose:
        print(format_report(result))
    return result


def format_report(result: dict) -> str:
    """The table and the checks as text."""
    rows = result["rows"]
    lines = [f"Two-wheel study (Ma & Perkins 2005, Sec. 4.1): r = {RADIUS} m wheels {SPAN} m apart, "
             f"L0 = {LENGTH:.2f} m, EA = {EA:.3g} N, {MASS:g} kg/m, b = {WIDTH} m, {SOIL}, "
             f"wheel sinkage {SINKAGE * 100:.0f} cm, bump {BUMP['height']} m",
             "tension = max element tension; F_x, F_z = force by the track on the first wheel",
             f"{'track':<32} {'el':>4} {'tension':>9} {'F_x':>9} {'F_z':>9} {'tension':>9} {'F_x':>9} "
             f"{'F_z':>9} {'|F|/T':>6} {'p_max':>6} {'sag':>7}",
             f"{'':<32} {'':>4} {'[kN]':>9} {'[kN]':>9} {'[kN]':>9} {'[lbf]':>9} {'[lbf]':>9} {'[lbf]':>9} "
             f"{'':>6} {'[kPa]':>6} {'[m]':>7}"]
    for r in rows:
        lines.append(f"{r.track:<32} {r.elements:>4} {r.tension / 1e3:9.1f} {r.F_x / 1e3:9.1f} {r.F_z / 1e3:9.1f} "
                     f"{r.tension / LBF:9.4g} {r.F_x / LBF:9.4g} {r.F_z / LBF:9.4g} "
                     f"{math.hypot(r.F_x, r.F_z) / r.tension:6.3f} {r.max_pressure / 1e3:6.0f} "
                     f"{r.hanging_sag:7.4f}")
    for name, (t, fx, fz) in PAPER_TABLE.items():
        lines.append(f"{'paper Table I: ' + name:<32} {'':>4} {t * LBF / 1e3:9.1f} {fx * LBF / 1e3:9.1f} "
                     f"{fz * LBF / 1e3:9.1f} {t:9.4g} {fx:9.4g} {fz:9.4g} {math.hypot(fx, fz) / t:6.3f}")
    lines.append("|F|/T: resultant track force on the first wheel over the tension; 1 if the wheel only feels "
                 "the tension where the track leaves it, > 1 if the ground pushes on the wheel through the track")
    lines.append(f"hanging sag, elastic catenary (Irvine): {result['catenary_sag']:.4f} m "
                 f"(H = {result['catenary_H'] / 1e3:.2f} kN)")
    band = {r.elements: r for r in rows if r.track == "band"}
    if band:
        ref = band[max(band)]
        for n, r in sorted(band.items()):
            if n != max(band):
                d = max(abs(r.tension - ref.tension) / ref.tension, abs(r.F_x - ref.F_x) / abs(ref.F_x),
                        abs(r.F_z - ref.F_z) / abs(ref.F_z))
                lines.append(f"band {n} vs {max(band)} elements: largest relative difference "
                             f"(tension, F_x, F_z) {100 * d:.2f} %")
    pitch = next((r for r in rows if r.track == "multi-pitch"), None)
    if pitch and band:
        ref = band[max(band)]
        lines.append(f"multi-pitch / band {max(band)}: tension {pitch.tension / ref.tension:.3f}, "
                     f"F_x {pitch.F_x / ref.F_x:.3f}, F_z {pitch.F_z / ref.F_z:.3f} "
                     f"(paper: {PAPER_TABLE['multi-pitch'][0] / PAPER_TABLE['band'][0]:.3f}, "
                     f"{PAPER_TABLE['multi-pitch'][1] / PAPER_TABLE['band'][1]:.3f}, "
                     f"{PAPER_TABLE['multi-pitch'][2] / PAPER_TABLE['band'][2]:.3f})")
    lines.append(f"table: {result['csv']}")
    if result["figure"]:
        lines.append(f"figure: {result['figure']}")
    return "\n".join(lines)


def plot_study(solutions: dict, rows, path: Path) -> Path:
    """Fig. 7-like figure: columns band | multi-pitch, rows (a) hanging, (b) pressed.

    Left: the finest band (solid, with its ground pressure) and the coarsest band (dashed);
    right: the multi-pitch track with the pins at A and B (solid, pins as dots, pressure)
    and the first pin-shifted case (dashed). The pressure bands share one scale.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from exudyn_twt.runs.plotting import plot_segment, pressure_scale_for

    bands = sorted((int(k.split()[1]), k) for k in solutions if k.startswith("band"))
    shifted = [k for k in solutions if k.startswith("multi-pitch shift")]
    columns = [(bands[-1][1], f"band, {bands[-1][0]} elements",
                bands[0][1] if len(bands) > 1 else None, f"band, {bands[0][0]} el."),
               ("multi-pitch", f"multi-pitch, {LINKS} links", shifted[0] if shifted else None,
                f"pins shifted {shifted[0].split()[-1]} d" if shifted else "")]
    pmax = max(float(solutions[k][5].ground.pressure.max()) for k, *_ in columns)
    scale = pressure_scale_for(pmax, depth=0.12)
    fig, axes = plt.subplots(2, 2, figsize=(11, 5.6), sharex=True, sharey=True)
    for j, (key, title, other, other_label) in enumerate(columns):
        hs, hq, hsol, ps, pq, psol = solutions[key]
        for i, (seg, q, sol) in enumerate(((hs, hq, hsol), (ps, pq, psol))):
            ax = axes[i, j]
            plot_segment(ax, seg, sol, q, label=title, pressure_scale=scale, margin=0.25)
            if other is not None:
                o = solutions[other][2 + 3 * i]
                ax.plot(o.nodes[:, 0], o.nodes[:, 1], "--", color="tab:red", lw=1.0, label=other_label)
            ax.legend(loc="upper center", fontsize=7, ncol=2)
        axes[0, j].set_title(f"(a) {title}: hanging, mid-span sag {mid_span_sag(hsol) * 100:.1f} cm", fontsize=9)
        axes[1, j].set_title(f"(b) pressed: T = {psol.tension.max() / 1e3:.0f} kN, F_x = {psol.forces[0, 0] / 1e3:.0f} kN, "
                             f"F_z = {psol.forces[0, 1] / 1e3:.0f} kN, p_max = {psol.ground.pressure.max() / 1e3:.0f} kPa",
                             fontsize=9)
    axes[1, 0].set_ylim(-0.2, 1.05)
    axes[1, 0].set_xlim(-0.45, SPAN + 0.45)
    fig.suptitle(f"Two-wheel track-wheel-terrain model on {SOIL} (cf. Ma & Perkins 2005, Fig. 7); "
                 "ground pressure in yellow (same scale), forces on the first wheel", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``twt two-wheel`` to ``parser``."""
    parser.add_argument("--out", default="twt-results",
                        help="folder for two_wheel_table.csv and two_wheel.png; one that holds an earlier study's "
                             "files is refused unless --overwrite (default: twt-results)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the earlier study's two_wheel_table.csv and two_wheel.png in --out (both are "
                             "deleted first)")
    parser.add_argument("--pin-shift", type=float, action="append", metavar="F",
                        help="extra multi-pitch case with the pins moved by F pitches towards A, -1 <= F <= 1 "
                             "(repeatable; default 0.5)")
    parser.add_argument("--no-figure", action="store_true", help="skip the PNG")


def main(args: argparse.Namespace) -> int:
    """``twt two-wheel``: check the inputs, run the study (exit status 0).

    Raises
    ------
    InputError
        A bad ``--pin-shift``, or an ``--out`` that is a file or holds an earlier study's
        files without ``--overwrite`` (nothing written).
    """
    from exudyn_twt.support.errors import InputError
    from exudyn_twt.support.folders import check_out_folder, files_in

    shifts = tuple(args.pin_shift) if args.pin_shift else (0.5,)
    for f in shifts:
        if not (math.isfinite(f) and -1.0 <= f <= 1.0):
            raise InputError(f"--pin-shift must be between -1 and 1 pitches, got {f!r}")
    out = check_out_folder(args.out, args.overwrite, earlier=lambda p: files_in(p, RESULT_FILES),
                           what="an earlier 'twt two-wheel'")
    for old in files_in(out, RESULT_FILES):      # only with --overwrite: no stale figure next to a new table
        old.unlink()
    run_study(out, pin_shifts=shifts, figure=not args.no_figure)
    return 0
