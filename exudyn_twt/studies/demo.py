"""Segment demo: the M1A1's 7-wheel ground segment (models/vehicles/m1a1.toml) settled into LETE sand.

Each roadwheel carries a seventh of the vehicle's weight; the wheel heights are found
with the element's analytic Jacobian (`settle_wheels`). Prints the wheel forces, the
track tension and the sinkage, and saves a figure of the track shape with the ground
pressure drawn under it.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from exudyn_twt.terramechanics import soils
from exudyn_twt.element.segment import TrackSegment
from exudyn_twt.element.statics import settle_wheels
from exudyn_twt.terramechanics.terrain import Terrain
from exudyn_twt.element.track import Wheel

LBF = 4.4482216152605  # N per pound-force
RESULT_FILES = ("segment_demo.png",)
"""The files ``twt demo`` writes (an ``--out`` holding one is refused without ``--overwrite``)."""


def build_segment(band: bool = False, elements: int = 150, soil: str = "LETE sand",
                  bump_height: float = 0.05, vehicle: str = "m1a1") -> tuple[TrackSegment, np.ndarray]:
    """The vehicle file's ground segment on a 5 cm trapezoid bump under the middle wheels.

    Roadwheels (radius, contact stiffness, spacing of the stations), track (EA, mass,
    width, pin or bending stiffness) and pretension (the adjuster's static tension) come
    from ``models/vehicles/<vehicle>.toml``: its pitch track (adaptive mesh), or with
    ``band`` its band variant with ``elements`` elements.
    """
    from exudyn_twt.vehicles.vehicle import load_vehicle
    from exudyn_twt.vehicles.vehicle_model import make_track

    v = load_vehicle(vehicle)
    track, _, _ = make_track(v, "band" if band else "adaptive")
    x = np.sort([a.wheel_centre[0] for a in v.stations_rear_to_front])
    x -= x[0]
    rw = v.roadwheel
    q = np.column_stack([x, np.full(x.size, rw.radius - 0.01), np.zeros(x.size)])
    wheels = [Wheel(rw.radius, rw.contact_stiffness) for _ in x]
    mid = 0.5 * x[-1]
    terrain = Terrain.trapezoid(start=mid - 0.9, height=bump_height, ramp_length=0.5, top_length=0.8)
    seg = TrackSegment(wheels, track, q, soil=soils.get(soil), terrain=terrain, elements=elements,
                       pretension=v.static_track_tension(), name=f"{v.name} ground segment")
    return seg, q


def run_demo(out_dir: str | Path = "twt-results", *, band: bool = False, elements: int = 150,
             soil: str = "LETE sand", vehicle_weight: float | None = None, show: bool = False) -> dict:
    """Settle the segment under the vehicle weight, print a report, save a PNG.

    Parameters
    ----------
    out_dir : path
        Folder for ``segment_demo.png``.
    band : bool
        A band track with ``elements`` elements instead of the vehicle file's pitch track.
    soil : str
        Registered soil name.
    vehicle_weight : float or None
        Weight shared equally by the 7 wheels [N]; None: the vehicle file's total mass
        times g.

    Returns
    -------
    dict
        ``forces`` (7, 3), ``tension`` (min, max) [N], ``max_sinkage`` [m],
        ``max_pressure`` [Pa], ``figure`` path.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from exudyn_twt.runs.plotting import plot_segment

    seg, q = build_segment(band=band, elements=elements, soil=soil)
    if vehicle_weight is None:
        from exudyn_twt.vehicles.vehicle import GRAVITY, load_vehicle
        vehicle_weight = load_vehicle("m1a1").total_mass * GRAVITY
    loads = np.full(7, vehicle_weight / 7.0)
    q, sol = settle_wheels(seg, q, loads)
    g = sol.ground
    kind = f"band, {seg.mesh.elements} elements" if band else f"{seg.mesh.elements}-pitch adaptive"
    print(f"{seg.name}: {kind} track on {seg.soil.name}, {vehicle_weight / 1e3:.0f} kN on 7 wheels")
    print(f"{'wheel':>5} {'X [m]':>8} {'Z [m]':>8} {'F_X [kN]':>9} {'F_Z [kN]':>9} {'M [kN m]':>9}")
    for i, (qi, fi) in enumerate(zip(q, sol.forces), start=1):
        print(f"{i:>5} {qi[0]:8.3f} {qi[1]:8.4f} {fi[0] / 1e3:9.2f} {fi[1] / 1e3:9.2f} {fi[2] / 1e3:9.3f}")
    print(f"track tension      {sol.tension.min() / 1e3:.1f} .. {sol.tension.max() / 1e3:.1f} kN")
    print(f"max sinkage        {g.sinkage.max() * 1e3:.1f} mm, max ground pressure {g.pressure.max() / 1e3:.0f} kPa")
    print(f"ground force       F_X {sol.ground_force[0] / 1e3:.2f} kN, F_Z {sol.ground_force[1] / 1e3:.1f} kN "
          f"(Newton iterations of the last solve: {sol.iterations}, residual {sol.residual:.1e})")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(11, 3.6))
    plot_segment(ax, seg, sol, q, label=kind)
    ax.set_title(f"{seg.name} on {seg.soil.name}: track shape and ground pressure "
                 f"(peak {g.pressure.max() / 1e3:.0f} kPa)")
    ax.legend(loc="upper right")
    fig.tight_layout()
    path = out / "segment_demo.png"
    fig.savefig(path, dpi=130)
    if show:
        plt.show()
    plt.close(fig)
    print(f"figure             {path}")
    return {"forces": sol.forces, "tension": (float(sol.tension.min()), float(sol.tension.max())),
            "max_sinkage": float(g.sinkage.max()), "max_pressure": float(g.pressure.max()), "figure": path,
            "q": q}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``twt demo`` to ``parser``."""
    from exudyn_twt.vehicles.vehicle import soil_choices_help

    parser.add_argument("--out", default="twt-results",
                        help="folder for segment_demo.png; one that holds an earlier demo's figure is refused "
                             "unless --overwrite (default: twt-results)")
    parser.add_argument("--overwrite", action="store_true", help="replace the earlier demo's segment_demo.png in --out")
    parser.add_argument("--band", type=int, metavar="N",
                        help="band track with N >= 1 elements instead of the vehicle file's pitch track (adaptive mesh)")
    parser.add_argument("--soil", default="LETE sand", help=f"soil, {soil_choices_help('m1a1')} (default: LETE sand)")


def main(args: argparse.Namespace) -> int:
    """``twt demo``: check the inputs, settle the segment, print the report (exit status 0).

    Raises
    ------
    InputError
        Unknown soil, a soil that cannot carry the M1A1, bad ``--band``, or an ``--out``
        that is a file or holds an earlier demo's figure without ``--overwrite`` (nothing
        written).
    RunFailure
        The segment could not be settled under the vehicle's weight on the soil.
    """
    from exudyn_twt.support.errors import InputError, RunFailure
    from exudyn_twt.support.folders import check_out_folder, files_in
    from exudyn_twt.vehicles.vehicle import load_vehicle

    try:
        soil = soils.get(args.soil)
    except ValueError as exc:
        raise InputError(f"--soil {args.soil}: {exc}") from None
    if args.band is not None and args.band < 1:
        raise InputError(f"--band must be >= 1 elements, got {args.band}")
    try:
        load_vehicle("m1a1").check_soil_carries(soil)
    except ValueError as exc:
        raise InputError(f"--soil: {exc}") from None
    out = check_out_folder(args.out, args.overwrite, earlier=lambda p: files_in(p, RESULT_FILES),
                           what="an earlier 'twt demo'")
    try:
        run_demo(out, band=bool(args.band), elements=args.band or 150, soil=soil.name)
    except Exception as exc:  # noqa: BLE001 - one line for the user; the cause is chained (--debug)
        raise RunFailure(f"settling the 7-wheel segment on {soil.name} under the vehicle's weight failed: "
                         f"{type(exc).__name__}: {exc}") from exc
    return 0
