"""Main job: M1A1 full vehicle on the Profile-4-like course (paper Sec. 4.2, Figs. 10-18).

The full vehicle (hull, arms, wheels, idler on its adjuster, sprocket, rollers) is an
Exudyn model (:mod:`exudyn_twt.vehicle_model`); the 7-wheel track segment and the five
free spans close the track loop. The vehicle settles (damped, not recorded), then
the vehicle file's sprocket torque drives it. Results are written AS THE RUN GOES
into the results folder:

- ``timeseries.csv``: one row per sample (appended and flushed each sample);
- ``pressure.npz``: ground-pressure samples (rewritten every few seconds and at the end);
- ``wheels.npz``: the roadwheel states (t, q (n, 7, 3) X, Z, phi rear to front, qdot) at
  every sample, the input of the one-way mode (:func:`exudyn_twt.vehicle_model.one_way`);
- ``snapshot_tXX.X.png``: ground-pressure snapshots (drawn when the run passes them);
- at the end (also after a failure): ``speed.png`` (Fig. 10), ``displacement.png``
  (Fig. 11), ``wheel4_force.png`` (Fig. 17), ``wheel4_spectrum.png`` (Fig. 18),
  ``track.gif`` (animation), ``summary.json`` and ``summary.txt``.

A failure of the super-element or of Exudyn's solver stops the run with a message
naming the time, the element and the residual, after saving what was computed.
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
import time as _time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

__all__ = ["run", "RunResult", "add_arguments", "main", "spectrum", "CSV_COLUMNS"]

DEFAULT_DURATION = 30.0
DEFAULT_STEP = 2e-3
DEFAULT_SAMPLE = 4e-3
PAPER_SNAPSHOTS = (6.0, 10.0, 11.5, 16.0, 17.0, 24.0, 25.5)


def _columns(n_wheels: int) -> list[str]:
    cols = ["t", "hull_x", "hull_z", "pitch", "speed", "wheel4_z"]
    cols += [f"Fz_station{k}" for k in range(1, n_wheels + 1)]
    cols += ["tension_min", "tension_max", "sprocket_torque", "max_sinkage", "ground_Fx", "ground_Fz",
             "idler_x", "max_pressure"]
    return cols


CSV_COLUMNS = _columns(7)


class RunResult(dict):
    """Summary of a run (a dict, also written to summary.json)."""


def spectrum(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum of ``y`` (mean removed, Hann window) -> (f [Hz], |Y|)."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    if y.size < 4:
        return np.zeros(0), np.zeros(0)
    dt = float(np.median(np.diff(t)))
    y = y - np.mean(y)
    w = np.hanning(y.size)
    Y = np.fft.rfft(y * w) * 2.0 / np.sum(w)
    f = np.fft.rfftfreq(y.size, dt)
    return f, np.abs(Y)


class _Progress:
    def __init__(self, total: float, enabled: bool, stream=None):
        self.total = total
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.t0 = _time.perf_counter()
        self.last = -1e9

    def update(self, t: float, speed: float, force: bool = False) -> None:
        if not self.enabled:
            return
        now = _time.perf_counter()
        if not force and now - self.last < 0.5:
            return
        self.last = now
        frac = min(max(t / self.total, 0.0), 1.0) if self.total > 0 else 1.0
        n = 30
        bar = "#" * int(round(frac * n)) + "." * (n - int(round(frac * n)))
        wall = now - self.t0
        rtf = wall / t if t > 0 else float("nan")
        self.stream.write(f"\r[{bar}] t = {t:6.2f} / {self.total:g} s  v = {speed:5.2f} m/s  "
                          f"wall {wall:7.1f} s  ({rtf:5.1f} x real time) ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


def _snapshot_times(duration: float, times) -> list[float]:
    if times is not None:
        return sorted(float(x) for x in times if 0.0 <= float(x) <= duration)
    ts = [x for x in PAPER_SNAPSHOTS if x <= duration]
    if not ts:
        ts = [0.5 * duration, duration]
    return ts


def run(vehicle: Any = "m1a1", course: Any = "profile4_like", soil: Any = None, track: str = "adaptive", *,
        duration: float = DEFAULT_DURATION, out: str | Path = "twt-results", sample_interval: float = DEFAULT_SAMPLE,
        step: float = DEFAULT_STEP, settle_time: float = 0.8, snapshot_times=None, gif: bool = True,
        gif_interval: float = 0.2, pressure_interval: float = 0.05, progress: bool = True,
        spectrum_window: tuple[float, float] | None = None, figures: bool = True,
        drive: str = "file", torque_scale: float = 1.0, x_start: float = 0.0, adaptive_step: bool = True,
        accept_residual: float | None = 0.01, model_hook=None) -> RunResult:
    """Run the full vehicle and write the results folder (see the module docstring).

    drive: ``"file"`` (the vehicle file's drive, torque profile times ``torque_scale``)
    or ``"speed"`` (:data:`SPEED_DRIVE`: PI speed controller on the planned speed
    history of the course, 0.367 m/s^2 up to 11 m/s).

    Returns the summary (also in ``summary.json``); ``summary["status"]`` is ``"ok"``
    or ``"failed"`` (with ``summary["error"]``).
    """
    import exudyn as exu

    from .vehicle import load_vehicle
    from .vehicle_model import build_vehicle_model, release_settling, simulation_settings

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for old in list(out.glob("snapshot_t*.png")):
        old.unlink()
    veh = load_vehicle(vehicle) if isinstance(vehicle, (str, Path)) else vehicle
    veh = _drive_variant(veh, drive, torque_scale)
    n_w = len(veh.stations)
    cols = _columns(n_w)
    csv_path = out / "timeseries.csv"
    fh = open(csv_path, "w", newline="")
    writer = csv.writer(fh)
    writer.writerow(cols)
    fh.flush()

    snaps = _snapshot_times(duration, snapshot_times)
    state: dict[str, Any] = {"released": False, "next_sample": 0.0, "next_press": 0.0, "next_gif": 0.0,
                             "next_npz": 5.0, "rows": 0, "t_run": -settle_time, "snap_i": 0,
                             "press": {"t": [], "x": [], "pressure": [], "sinkage": [], "nodes": []},
                             "gif": [], "ref": None, "error": None,
                             "wheels": {"t": [], "q": [], "qdot": []}}
    prog = _Progress(duration, progress)
    holder: dict[str, Any] = {}

    def write_npz():
        w = state["wheels"]
        if w["t"]:
            np.savez_compressed(out / "wheels.npz", t=np.asarray(w["t"]), q=np.asarray(w["q"]),
                                qdot=np.asarray(w["qdot"]))
        p = state["press"]
        if not p["t"]:
            return
        from .exudyn import _pad_stack
        np.savez_compressed(out / "pressure.npz", t=np.asarray(p["t"]), x=_pad_stack(p["x"]),
                            pressure=_pad_stack(p["pressure"]), sinkage=_pad_stack(p["sinkage"]),
                            nodes=_pad_stack(p["nodes"], (2,)))

    def post_step(mbs, t):
        model = holder.get("model")
        if model is None:
            return True
        tr = t - settle_time
        state["t_run"] = tr
        if not state["released"] and tr >= -1e-9:
            release_settling(model)
            state["released"] = True
        model.update_controller(t)
        if tr < state["next_sample"] - 1e-9:
            return True
        state["next_sample"] += sample_interval
        while state["next_sample"] <= tr + 1e-9:
            state["next_sample"] += sample_interval
        _sample(model, tr)
        return True

    def _sample(model, tr):
        qh, vh = model.hull_state()
        wq = model.wheel_states()
        sol = model.segment.last_solution
        if state["ref"] is None:
            state["ref"] = {"hull_z": qh[1], "wheel4_z": wq[3, 1]}
        F = sol.forces
        fz_station = F[::-1, 1]                      # rear-to-front -> station 1 (front) first
        tmin, tmax = model.loop_tensions()
        g = sol.ground
        smax = float(np.max(g.sinkage)) if g.sinkage.size else 0.0
        pmax = float(np.max(g.pressure)) if g.pressure.size else 0.0
        idler_x = model.node_state(model.nodes["idler"])[0][0] - qh[0]
        row = [round(tr, 9), qh[0], qh[1], qh[2], vh[0], wq[3, 1], *fz_station, tmin, tmax, model.drive_torque, smax,
               sol.ground_force[0], sol.ground_force[1], idler_x, pmax]
        writer.writerow([f"{x:.9g}" for x in row])
        fh.flush()
        ws = state["wheels"]
        ws["t"].append(tr)
        ws["q"].append(wq.copy())
        ws["qdot"].append(np.array([model.node_state(n)[1] for n in model.nodes["wheels"]]))
        state["rows"] += 1
        if tr >= state["next_press"] - 1e-9:
            state["next_press"] += pressure_interval
            p = state["press"]
            p["t"].append(tr)
            p["x"].append(g.x.copy())
            p["pressure"].append(g.pressure.copy())
            p["sinkage"].append(g.sinkage.copy())
            p["nodes"].append(np.asarray(sol.nodes, float).copy())
        if gif and tr >= state["next_gif"] - 1e-9:
            state["next_gif"] += gif_interval
            state["gif"].append(_frame(model, tr, wq, sol))
        while state["snap_i"] < len(snaps) and tr >= snaps[state["snap_i"]] - 1e-9:
            if figures:
                _draw_snapshot(out, model, tr, wq, sol)
            state["snap_i"] += 1
        if tr >= state["next_npz"]:
            state["next_npz"] += 5.0
            write_npz()
        prog.update(tr, vh[0])

    t_wall0 = _time.perf_counter()
    model = build_vehicle_model(veh, course, soil, track_variant=track, settle_time=settle_time,
                                record_interval=max(sample_interval, 0.05), post_step=post_step, x_start=x_start,
                                accept_residual=accept_residual)
    holder["model"] = model
    if model_hook is not None:
        model_hook(model)
    mbs = model.mbs
    ss = simulation_settings(settle_time + duration, step, adaptive=adaptive_step)
    status, error = "ok", None
    try:
        mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    except BaseException as exc:  # noqa: BLE001 - report, save, stop
        if isinstance(exc, KeyboardInterrupt):
            status, error = "interrupted", "interrupted by the user (KeyboardInterrupt)"
        else:
            status, error = "failed", _failure_message(model, exc, settle_time)
    finally:
        prog.close()
        fh.close()
    wall = _time.perf_counter() - t_wall0
    write_npz()
    summary = _summarise(out, model, veh, status, error, wall, duration, track, course, step, settle_time)
    summary["drive"] = drive if torque_scale == 1.0 else f"{drive} x {torque_scale:g}"
    if summary["simulated_time"] >= 3.0 and summary["distance"] < 0.1:
        summary["warning"] = (
            f"the vehicle did not break away from rest (moved {summary['distance']:.3f} m in "
            f"{summary['simulated_time']:.1f} s): with the pitch track the roadwheels sit between pins and the "
            "drive must exceed the cogging resistance; try --drive speed or --torque-scale 1.5")
    try:
        it = mbs.sys["dynamicSolver"].it
        summary["steps"] = int(round((state["t_run"] + settle_time) / step))
        summary["newton_per_step"] = float(it.newtonStepsCount) / max(1, summary["steps"])
    except Exception:  # noqa: BLE001
        pass
    if figures:
        try:
            _figures(out, veh, summary, spectrum_window)
            if gif and state["gif"]:
                _gif(out, model, state["gif"])
        except Exception as exc:  # noqa: BLE001 - figures must not hide the results
            summary["figure_error"] = f"{type(exc).__name__}: {exc}"
    _write_summary(out, summary)
    if error:
        print(f"twt run: {error}", file=sys.stderr)
    if summary.get("warning"):
        print(f"twt run: warning: {summary['warning']}", file=sys.stderr)
    return summary


SPEED_DRIVE = {"template": "SpeedController", "time": [0.0, 30.0, 600.0], "speed": [0.0, 11.0, 11.0],
               "kp": 2.0e4, "ki": 1.0e4, "torque_limit": 2.0e4}
"""The ``--drive speed`` controller: the course's planned speed history (a = 0.367 m/s^2)."""


def _drive_variant(veh, drive: str, torque_scale: float):
    if drive == "speed":
        return veh.with_drive(dict(SPEED_DRIVE))
    if drive != "file":
        raise ValueError(f"drive must be 'file' or 'speed', got {drive!r}")
    if torque_scale != 1.0:
        d = veh.drive
        if not hasattr(d, "torque"):
            raise ValueError("torque_scale needs a TorqueProfile drive")
        return veh.with_drive({"template": "TorqueProfile", "time": list(d.time),
                               "torque": [float(x) * torque_scale for x in d.torque]})
    return veh


def _failure_message(model, exc: BaseException, settle_time: float) -> str:
    """Name the time, the element and the residual of a failure."""
    for h in model.handles():
        err = h.last_error
        if err is not None:
            return (f"track element '{err.name}' failed at t = {err.time - settle_time:.4f} s "
                    f"(Exudyn time {err.time:.4f} s), residual = "
                    f"{'unknown' if err.residual is None else format(err.residual, '.3e')}: {err}")
    mbs = model.mbs
    try:
        t = float(mbs.systemData.GetTime())
    except Exception:  # noqa: BLE001
        t = float("nan")
    res = None
    solver = mbs.sys.get("dynamicSolver")
    for attr in ("newton", "conv"):
        obj = getattr(solver, attr, None)
        for name in ("residual", "lastResidual", "errorCoordinate"):
            val = getattr(obj, name, None) if obj is not None else None
            if isinstance(val, (int, float)):
                res = float(val)
                break
        if res is not None:
            break
    text = str(exc).strip().splitlines()
    head = text[-1] if text else type(exc).__name__
    return (f"Exudyn solver failed at t = {t - settle_time:.4f} s (Exudyn time {t:.4f} s), element: "
            f"the Exudyn system (Newton), residual = {'unknown' if res is None else format(res, '.3e')}: "
            f"{type(exc).__name__}: {head[:400]}")


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    with open(path) as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        return {c: np.zeros(0) for c in rows[0]} if rows else {}
    data = np.array(rows[1:], dtype=float)
    return {c: data[:, i] for i, c in enumerate(rows[0])}


def _summarise(out, model, veh, status, error, wall, duration, track, course, step, settle_time) -> RunResult:
    d = _read_csv(out / "timeseries.csv")
    t = d.get("t", np.zeros(0))
    st = model.element_stats()
    simulated = float(t[-1]) if t.size else 0.0
    fz4 = d.get("Fz_station4", np.zeros(0))
    s = RunResult(
        status=status, error=error, vehicle=veh.name, course=str(course if isinstance(course, str) else "custom"),
        soil=getattr(model.soil, "name", str(model.soil)), track=track, duration_requested=duration,
        simulated_time=simulated, samples=int(t.size), step=step, settle_time=settle_time,
        max_speed=float(np.max(d["speed"])) if t.size else float("nan"),
        final_speed=float(d["speed"][-1]) if t.size else float("nan"),
        distance=float(d["hull_x"][-1] - d["hull_x"][0]) if t.size else float("nan"),
        wheel4_peak_force=float(np.max(fz4)) if t.size else float("nan"),
        wheel4_rms_force=float(np.sqrt(np.mean(fz4 ** 2))) if t.size else float("nan"),
        wheel4_rms_fluctuation=float(np.std(fz4)) if t.size else float("nan"),
        max_sinkage=float(np.max(d["max_sinkage"])) if t.size else float("nan"),
        tension_min=float(np.min(d["tension_min"])) if t.size else float("nan"),
        tension_max=float(np.max(d["tension_max"])) if t.size else float("nan"),
        wall_time=wall, real_time_factor=(wall / simulated if simulated > 0 else float("nan")),
        element_calls=int(st["segment_solves"]), element_time=float(st["segment_time"]),
        span_calls=int(st["span_solves"]), span_time=float(st["span_time"]),
        static_tension=float(model.info["static_tension"]),
        accepted_inexact_solves=int(sum(getattr(h.segment, "accepted", 0) for h in model.handles())),
        repeated_steps=int(model.info.get("step_control", {}).get("repeats", 0)),
        fallback_solves=int(sum(getattr(h.segment, "fallbacks", 0) for h in model.handles())),
        retried_solves=int(sum(getattr(h.segment, "retries", 0) for h in model.handles())),
        worst_accepted_residual=float(max([getattr(h.segment, "worst_residual", 0.0) for h in model.handles()])),
    )
    return s


def _write_summary(out: Path, s: dict) -> None:
    (out / "summary.json").write_text(json.dumps(s, indent=2, default=float))
    lines = [f"{k:24s} {v}" for k, v in s.items()]
    nice = [
        f"status                   {s['status']}" + (f": {s['error']}" if s.get("error") else "")
        + (f" (warning: {s['warning']})" if s.get("warning") else ""),
        f"simulated                {s['simulated_time']:.3f} s of {s['duration_requested']:g} s "
        f"({s['vehicle']}, {s['track']} track, {s['soil']}, course {s['course']})",
        f"max speed                {s['max_speed']:.3f} m/s ({s['max_speed'] / 0.44704:.2f} mph)",
        f"4th-wheel F_Z            peak {s['wheel4_peak_force'] / 1e3:.1f} kN, RMS {s['wheel4_rms_force'] / 1e3:.1f} kN"
        f" (fluctuation RMS {s['wheel4_rms_fluctuation'] / 1e3:.1f} kN)",
        f"max sinkage              {1e3 * s['max_sinkage']:.1f} mm",
        f"track tension            {s['tension_min'] / 1e3:.1f} .. {s['tension_max'] / 1e3:.1f} kN "
        f"(static {s['static_tension'] / 1e3:.1f} kN)",
        f"wall time                {s['wall_time']:.1f} s, real-time factor {s['real_time_factor']:.1f}",
        f"super-element            {s['element_calls']} solves, {s['element_time']:.1f} s; "
        f"spans {s['span_calls']} solves, {s['span_time']:.1f} s",
    ]
    (out / "summary.txt").write_text("\n".join(nice) + "\n\nall values:\n" + "\n".join(lines) + "\n")


# ---------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------

def _frame(model, tr, wq, sol) -> dict:
    others = [model.node_state(model.nodes[k])[0] for k in ("idler", "sprocket")]
    others += [model.node_state(n)[0] for n in model.nodes["rollers"]]
    radii = [model.vehicle.idler.radius, model.vehicle.sprocket.radius] + [r.radius for r in model.vehicle.support_rollers]
    hull = model.hull_state()[0]
    spans = [np.asarray(h.last_solution.nodes, float).copy() for _, h in model.spans if h.last_solution is not None]
    return {"t": tr, "q": wq.copy(), "nodes": np.asarray(sol.nodes, float).copy(),
            "gx": sol.ground.x.copy(), "gp": sol.ground.pressure.copy(), "others": np.array(others),
            "radii": np.array(radii), "hull": hull.copy(), "spans": spans}


def _draw_snapshot(out: Path, model, tr, wq, sol) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plotting import plot_segment
    fig, ax = plt.subplots(figsize=(10, 3.4))
    plot_segment(ax, model.segment.segment, sol, wq, label=f"t = {tr:.2f} s")
    g = sol.ground
    ax.set_title(f"ground pressure at t = {tr:.2f} s (peak {np.max(g.pressure, initial=0) / 1e3:.0f} kPa)")
    ax.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(out / f"snapshot_t{tr:05.2f}.png", dpi=110)
    plt.close(fig)


def _figures(out: Path, veh, summary, spectrum_window) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = _read_csv(out / "timeseries.csv")
    t = d.get("t", np.zeros(0))
    if t.size < 2:
        return
    mph = 1.0 / 0.44704
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(t, d["speed"] * mph)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("vehicle speed [mph]")
    ax.set_title("vehicle speed (cf. paper Fig. 10)")
    ax.grid(True)
    fig.tight_layout()
    fig.savefig(out / "speed.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(t, d["wheel4_z"] - d["wheel4_z"][0], label="4th roadwheel")
    ax.plot(t, d["hull_z"] - d["hull_z"][0], label="hull CoM")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("vertical displacement [m]")
    ax.set_title("vertical displacement (cf. paper Fig. 11)")
    ax.legend()
    ax.grid(True)
    fig.tight_layout()
    fig.savefig(out / "displacement.png", dpi=110)
    plt.close(fig)

    fz = d["Fz_station4"]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(t, fz / 1e3, lw=0.7)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("vertical force on 4th roadwheel [kN]")
    ax.set_title("4th-roadwheel vertical force (cf. paper Fig. 17)")
    ax.grid(True)
    fig.tight_layout()
    fig.savefig(out / "wheel4_force.png", dpi=110)
    plt.close(fig)

    if spectrum_window is None:
        spectrum_window = (15.0, 20.0) if t[-1] >= 20.0 else (0.5 * t[-1], t[-1])
    sel = (t >= spectrum_window[0]) & (t <= spectrum_window[1])
    f, A = spectrum(t[sel], fz[sel])
    vbar = float(np.mean(d["speed"][sel])) if np.any(sel) else 0.0
    spacing = abs(veh.stations[0].wheel_centre[0] - veh.stations[1].wheel_centre[0])
    fig, ax = plt.subplots(figsize=(7, 4))
    if f.size:
        ax.semilogy(f[1:], A[1:] / 1e3 + 1e-9, lw=0.8)
    for fr, lab, c in ((vbar / veh.track.pitch, "v / pitch", "r"), (vbar / spacing, "v / spacing", "g")):
        if fr > 0:
            ax.axvline(fr, color=c, ls="--", label=f"{lab} = {fr:.1f} Hz")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("amplitude [kN]")
    ax.set_title(f"4th-roadwheel force spectrum, t = {spectrum_window[0]:.1f}-{spectrum_window[1]:.1f} s, "
                 f"mean v = {vbar:.2f} m/s (cf. Fig. 18)", fontsize=9)
    if f.size:
        ax.set_xlim(0, min(f[-1], max(100.0, 1.5 * vbar / veh.track.pitch)))
    ax.legend()
    ax.grid(True)
    fig.tight_layout()
    fig.savefig(out / "wheel4_spectrum.png", dpi=110)
    plt.close(fig)
    summary["spectrum_window"] = list(spectrum_window)
    summary["spectrum_mean_speed"] = vbar
    if f.size and vbar > 0:
        fp = vbar / veh.track.pitch
        band = (f > 0.85 * fp) & (f < 1.15 * fp)
        summary["spectrum_energy_near_pitch_frequency"] = float(np.sum(A[band] ** 2))


def _gif(out: Path, model, frames: list[dict]) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Circle

    from .plotting import plot_segment
    seg = model.segment.segment
    pmax = max((float(np.max(fr["gp"], initial=0.0)) for fr in frames), default=0.0)
    scale = 0.3 / pmax if pmax > 0 else None
    fig, ax = plt.subplots(figsize=(9, 3.6))

    def draw(i):
        fr = frames[i]
        ax.clear()
        sol = SimpleNamespace(nodes=fr["nodes"], ground=SimpleNamespace(x=fr["gx"], pressure=fr["gp"]))
        plot_segment(ax, seg, sol, fr["q"], pressure_scale=scale, margin=1.4)
        for (x, z, _), r in zip(fr["others"], fr["radii"]):
            ax.add_patch(Circle((x, z), r, fill=False, color="0.35", lw=1.0))
        for nd in fr["spans"]:
            ax.plot(nd[:, 0], nd[:, 1], "k-", lw=1.2)
        xc = fr["hull"][0]
        ax.set_xlim(xc - 4.5, xc + 4.5)
        ax.set_ylim(fr["hull"][1] - 1.9, fr["hull"][1] + 0.4)
        ax.set_title(f"t = {fr['t']:.2f} s   ground pressure (yellow)")
        return []

    anim = FuncAnimation(fig, draw, frames=len(frames), blit=False)
    anim.save(out / "track.gif", writer=PillowWriter(fps=10))
    plt.close(fig)


# ---------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------

def add_arguments(parser: argparse.ArgumentParser) -> None:
    from . import soils
    from .vehicle_model import TRACK_VARIANTS
    parser.add_argument("--vehicle", default="m1a1", help="vehicle name or TOML path (default: m1a1)")
    parser.add_argument("--course", default="profile4_like", help="course name or CSV path (default: profile4_like)")
    parser.add_argument("--soil", default=None, help=f"soil name (default: the vehicle file's), one of: "
                        f"{', '.join(soils.names())}")
    parser.add_argument("--track", choices=TRACK_VARIANTS, default="adaptive", help="track model (default: adaptive)")
    parser.add_argument("--duration", type=float, default=DEFAULT_DURATION, help="simulated time [s] (default: 30)")
    parser.add_argument("--out", default="twt-results", help="results folder (default: twt-results)")
    parser.add_argument("--sample-interval", type=float, default=DEFAULT_SAMPLE,
                        help="time-series sample interval [s] (default: 0.004)")
    parser.add_argument("--step", type=float, default=DEFAULT_STEP, help="fixed time step [s] (default: 0.002)")
    parser.add_argument("--settle-time", type=float, default=0.8, help="damped settling phase before t = 0 [s]")
    parser.add_argument("--drive", choices=["file", "speed"], default="file",
                        help="file: the vehicle file's drive (default); speed: PI speed controller on the "
                             "planned speed history (0.367 m/s^2 to 11 m/s)")
    parser.add_argument("--torque-scale", type=float, default=1.0,
                        help="scale the vehicle file's torque profile (default 1)")
    parser.add_argument("--x-start", type=float, default=0.0, help="hull CoM X at t = 0 [m] (default 0)")
    parser.add_argument("--fixed-step", action="store_true",
                        help="fixed steps (default: Exudyn halves a step whose Newton fails, then grows it back)")
    parser.add_argument("--accept-residual", type=float, default=0.01,
                        help="accept internal track solves that stop short of their tolerance up to this "
                             "relative residual; Exudyn's Newton then judges the step (default 0.01; 0: never)")
    parser.add_argument("--snapshots", type=float, nargs="*", default=None, help="snapshot times [s]")
    parser.add_argument("--no-gif", action="store_true", help="skip the animated GIF")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def main(args: argparse.Namespace) -> int:
    s = run(args.vehicle, args.course, args.soil, args.track, duration=args.duration, out=args.out,
            sample_interval=args.sample_interval, step=args.step, settle_time=args.settle_time,
            snapshot_times=args.snapshots, gif=not args.no_gif, progress=not args.quiet, drive=args.drive,
            torque_scale=args.torque_scale, x_start=args.x_start, adaptive_step=not args.fixed_step,
            accept_residual=args.accept_residual or None)
    print((Path(args.out) / "summary.txt").read_text().split("\n\nall values:")[0])
    print(f"results in {args.out}/")
    return 0 if s["status"] == "ok" else 1
