"""The track element in Exudyn's tool chain: its outputs as Exudyn sensors, its drawing replayed.

Runs the two-wheel rig of ``add_segment_to_model.py`` (pitch track on LETE sand; or the
M1A1 vehicle with ``--vehicle``) with the element's outputs as Exudyn sensors
(:func:`exudyn_twt.adapter.exudyn.AddTrackSensors`: stored internally and written to sensor
files), plots them with ``exudyn.plot.PlotSensor`` into PNG files (matplotlib's Agg
backend), and replays the stored solution with the element's track and pressure drawing
(:func:`exudyn_twt.adapter.exudyn.AddTrackReplay`, from the ``track_shape`` sensor FILE, as a new
session would). With a display, ``--view`` opens Exudyn's ``SolutionViewer``; without
one (or without ``--view``) the example checks the replay headless: at each solution row
it sets Exudyn's visualization state from the solution file as ``SolutionViewer`` does,
asks the element's graphics function for its drawing and compares the drawn track with
the element's own recorded nodes at that time, and draws a few replayed frames into
``replay_frames.png``.

Run:
    python examples/exudyn_sensors_viewer.py                    # rig, 0.2 s, headless check
    python examples/exudyn_sensors_viewer.py --view             # ... and SolutionViewer
    python examples/exudyn_sensors_viewer.py --vehicle          # M1A1 for 0.3 s
    python examples/exudyn_sensors_viewer.py --out DIR --overwrite
    python examples/exudyn_sensors_viewer.py --replay [--view]  # a new session: replay the stored run
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

_HERE = Path(__file__).resolve().parent
if (_HERE.parent / "exudyn_twt" / "__init__.py").is_file():
    sys.path.insert(0, str(_HERE.parent))     # a source checkout: use its package, not another installed copy

import matplotlib

matplotlib.use("Agg")          # PNG files only; PlotSensor opens no window with Agg
import matplotlib.pyplot as plt  # noqa: E402

import exudyn as exu  # noqa: E402
import exudyn.plot as exu_plot  # noqa: E402
from exudyn.utilities import LoadSolutionFile, SetSolutionState  # noqa: E402

from exudyn_twt.adapter.exudyn import AddTrackReplay, AddTrackSensors  # noqa: E402
from exudyn_twt.adapter.sensors import decode_track_shape, load_sensor_file  # noqa: E402

OUTPUTS = ["tension_min", "tension_max", "ground_force", "max_sinkage", "max_pressure", "wheel_loads",
           "track_shape"]


def _rig_module():
    spec = importlib.util.spec_from_file_location("add_segment_to_model", _HERE / "add_segment_to_model.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def has_display() -> bool:
    """True if a window can open: a Windows or macOS desktop, or an X11 / Wayland display."""
    if sys.platform in ("win32", "darwin"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def build(vehicle: bool, out: Path, overwrite: bool, with_sensors: bool = True):
    """The rig or the vehicle with the element's sensors.

    Returns (SC, mbs, handle, sensors, wheel_load_sensor, wheel_labels, settings(end_time, step), step);
    without sensors (``with_sensors=False``, a replay session) the sensor entries are None.
    For the vehicle the sensors are the whole loop's (tension over the ground segment and the
    five spans) and the wheel loads are the ground segment's on the seven roadwheels (its
    piece view ``model.segment``).
    """
    if vehicle:
        from exudyn_twt.vehicles.vehicle_model import build_vehicle_model, simulation_settings
        model = build_vehicle_model("m1a1", "flat", settle_time=0.2)
        SC, mbs, handle = model.SC, model.mbs, model.info["loop_handle"]

        def settings(end_time, step):
            return simulation_settings(end_time, step)
        step = 2e-3
    else:
        rig = _rig_module()
        SC, mbs, handle, _ = rig.build_model(pitch=0.19)     # multi-pitch track: pins and re-meshing
        model = None

        def settings(end_time, step):
            return rig.simulation_settings(end_time, step)
        step = 1e-3
    if not with_sensors:
        return SC, mbs, handle, None, None, None, settings, step
    sensors = AddTrackSensors(mbs, handle, OUTPUTS, storeInternal=True, fileName=str(out / "track.txt"),
                              overwrite=overwrite)
    if model is not None:
        wheel = AddTrackSensors(mbs, model.segment, ["wheel_loads"], fileName=str(out / "groundSegment.txt"),
                                overwrite=overwrite)["wheel_loads"]
        labels = [f"roadwheel {i + 1} (rear to front)" for i in range(len(model.segment.wheel_nodes))]
    else:
        wheel = sensors["wheel_loads"]
        labels = [f"wheel {i}" for i in range(len(handle.wheel_nodes))]
    mbs.Assemble()      # sensors were added after the model's own Assemble
    return SC, mbs, handle, sensors, wheel, labels, settings, step


def plot_sensors(mbs, sensors: dict, wheel_sensor, wheel_labels: list[str], out: Path) -> list[Path]:
    """PlotSensor PNGs of the element's sensors (from storeInternal data and from a file)."""
    files = []
    p = out / "sensor_tension.png"
    exu_plot.PlotSensor(mbs, [sensors["tension_min"], sensors["tension_max"]], components=[0, 0],
                        labels=["tension min", "tension max"], yLabel="track tension [N]", fileName=str(p),
                        closeAll=True)
    files.append(p)
    p = out / "sensor_wheel_loads.png"
    n = len(wheel_labels)
    exu_plot.PlotSensor(mbs, [wheel_sensor] * n, components=list(range(n)),
                        labels=wheel_labels, yLabel="F_Z of the track on the wheel [N]",
                        fileName=str(p), newFigure=True)
    files.append(p)
    # from the sensor FILE (as a later session would plot it)
    p = out / "sensor_ground.png"
    exu_plot.PlotSensor(mbs, [str(out / "track_max_pressure.txt")], components=[0], labels=["max pressure [Pa]"],
                        yLabel="max ground pressure [Pa]", fileName=str(p), newFigure=True)
    files.append(p)
    plt.close("all")
    return files


def headless_replay_check(mbs, replay, handle, solution: dict, out: Path) -> dict:
    """Step through the solution rows as SolutionViewer does and compare the drawn track
    with the element's recorded nodes (the recorder of the run, in memory)."""
    hist = handle.history()
    worst = 0.0
    rows = int(solution["nRows"])
    frames = np.unique(np.linspace(0, rows - 1, 4).round().astype(int))
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for row in range(rows):
        SetSolutionState(mbs, solution, row, exu.ConfigurationType.Visualization, sendRedrawSignal=False)
        t = float(mbs.systemData.GetTime(exu.ConfigurationType.Visualization))
        gdata = replay.graphics_data(mbs, handle.object_number)
        lines = [np.asarray(g["data"], float).reshape(-1, 3)[:, :2] for g in gdata if g["type"] == "Line"]
        i = int(np.argmin(np.abs(hist.time - t)))
        rec = hist.nodes[i][np.all(np.isfinite(hist.nodes[i]), axis=1)]
        if abs(hist.time[i] - t) > 1e-9 or not lines or lines[0].shape != rec.shape:
            raise RuntimeError(f"replay at t = {t:.6g} s does not match the recorded element state")
        diff = float(np.max(np.abs(lines[0] - rec)))
        if diff > 1e-12:     # the files carry 16 digits: the replay must be the recorded state
            raise RuntimeError(f"replay at t = {t:.6g} s is {diff:.3g} m off the recorded element state")
        worst = max(worst, diff)
        if row in frames:
            shape = replay.shape_at(t)
            for k, nodes in enumerate(shape.nodes):
                ax.plot(nodes[:, 0], nodes[:, 1], "o-", ms=3, color=f"C{list(frames).index(row)}",
                        label=f"t = {t:.3f} s" if k == 0 else None)
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Z [m]")
    ax.set_title("track shape replayed from the track_shape sensor file")
    ax.legend(fontsize=8)
    ax.set_aspect("equal", adjustable="datalim")
    fig.tight_layout()
    png = out / "replay_frames.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return {"rows": rows, "worst_node_difference": worst, "png": png}


def replay_session(out: Path, view: bool) -> int:
    """A new session: rebuild the model of an earlier run in ``out`` (no simulation) and
    replay its stored files: the wheels from the solution file, the track from the
    ``track_shape`` sensor file."""
    meta = json.loads((out / "run.json").read_text())
    SC, mbs, handle, *_ = build(bool(meta["vehicle"]), out, False, with_sensors=False)
    shape_file = out / "track_track_shape.txt"
    replay = AddTrackReplay(mbs, handle, str(shape_file))
    solution = LoadSolutionFile(str(out / "solution.txt"), verbose=False)
    if view and has_display():
        SC.visualizationSettings.general.autoFitScene = True
        SC.visualizationSettings.openGL.lineWidth = 2
        print("opening SolutionViewer on the stored run (close the window to end)")
        mbs.SolutionViewer(solution)
        return 0
    why = "no --view" if not view else "no display (DISPLAY / WAYLAND_DISPLAY unset)"
    print(f"SolutionViewer not opened ({why}); checking the replay headless instead")
    records = load_sensor_file(shape_file)
    for row in range(int(solution["nRows"])):
        SetSolutionState(mbs, solution, row, exu.ConfigurationType.Visualization, sendRedrawSignal=False)
        t = float(mbs.systemData.GetTime(exu.ConfigurationType.Visualization))
        lines = [np.asarray(g["data"], float).reshape(-1, 3)[:, :2]
                 for g in replay.graphics_data(mbs, handle.object_number) if g["type"] == "Line"]
        r = int(np.argmin(np.abs(records[:, 0] - t)))
        stored = decode_track_shape(records[r, 1:], records[r, 0]).nodes[0]
        if abs(records[r, 0] - t) > 1e-12 or not lines or not np.array_equal(lines[0], stored):
            raise RuntimeError(f"replay at t = {t:.6g} s does not draw the record stored at that time")
    print(f"  replayed {int(solution['nRows'])} solution rows of {out} in a model without a run: each draws "
          "the track_shape record of its time")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", action="store_true", help="the M1A1 vehicle instead of the two-wheel rig")
    ap.add_argument("--end-time", type=float, default=None, help="simulated time [s] (rig 0.2, vehicle 0.3)")
    ap.add_argument("--out", default="twt-results/exudyn_sensors_viewer", help="output folder")
    ap.add_argument("--overwrite", action="store_true", help="replace files of an earlier run in --out")
    ap.add_argument("--view", action="store_true", help="open exudyn's SolutionViewer (needs a display)")
    ap.add_argument("--replay", action="store_true",
                    help="no simulation: rebuild the model of the earlier run in --out and replay its files")
    args = ap.parse_args(argv)
    if args.replay:
        if not (Path(args.out) / "run.json").is_file():
            ap.error(f"--replay: no earlier run in {args.out} (run.json missing)")
        return replay_session(Path(args.out), args.view)
    end_time = args.end_time if args.end_time is not None else (0.3 if args.vehicle else 0.2)
    if not (end_time > 0 and np.isfinite(end_time)):
        ap.error(f"--end-time must be > 0, got {end_time}")
    out = Path(args.out)
    solution_file = out / "solution.txt"
    if solution_file.exists() and not args.overwrite:
        ap.error(f"{solution_file} exists: pass --overwrite or another --out")
    out.mkdir(parents=True, exist_ok=True)

    try:
        SC, mbs, handle, sensors, wheel_sensor, wheel_labels, settings, step = build(args.vehicle, out,
                                                                                     args.overwrite)
    except ValueError as exc:
        ap.error(str(exc))
    ss = settings(end_time, step)
    # solution file and sensors at every step: the replay is exact at every solution row
    ss.solution.file.write = True
    ss.solution.file.name = str(solution_file)
    ss.solution.file.writePeriod = step
    ss.solution.sensors.writePeriod = step
    ss.solution.precision = 16          # full double precision in the text files
    (out / "run.json").write_text(json.dumps({"vehicle": bool(args.vehicle), "end_time": end_time, "step": step}))
    t0 = time.perf_counter()
    mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    wall = time.perf_counter() - t0
    print(f"{'M1A1 vehicle' if args.vehicle else 'two-wheel rig'}: {end_time:g} s simulated in {wall:.2f} s wall")
    for name in ("tension_min", "tension_max", "max_sinkage", "max_pressure"):
        d = mbs.GetSensorStoredData(sensors[name])
        print(f"  sensor {name:12s}: {d.shape[0]} rows, last {d[-1, 1]:.6g}")
    print(f"  wheel loads [N]    : last {np.round(mbs.GetSensorStoredData(wheel_sensor)[-1, 1:], 1)}")

    for p in plot_sensors(mbs, sensors, wheel_sensor, wheel_labels, out):
        print(f"  wrote {p}")

    # replay from the stored files: solution (wheel coordinates) + track_shape sensor file
    replay = AddTrackReplay(mbs, handle, str(out / "track_track_shape.txt"))
    solution = LoadSolutionFile(str(solution_file), verbose=False)
    if args.view and has_display():
        SC.visualizationSettings.general.autoFitScene = True
        SC.visualizationSettings.openGL.lineWidth = 2
        print("opening SolutionViewer (close the window to end)")
        mbs.SolutionViewer(solution)
    else:
        why = "no --view" if not args.view else "no display (DISPLAY / WAYLAND_DISPLAY unset)"
        print(f"SolutionViewer not opened ({why}); checking the replay headless instead")
    check = headless_replay_check(mbs, replay, handle, solution, out)
    print(f"  replay: {check['rows']} solution rows, drawn track = recorded element nodes within "
          f"{check['worst_node_difference']:.2e} m; wrote {check['png']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
