"""``twt turn``: steady skid-steered turning of the 3D M1A1 on a soil, beside Wong's theory.

For each sprocket speed ratio K (right / left belt speed: K > 1 turns left) the 3D model
(``models/vehicles/m1a1_3d.toml`` with :class:`~exudyn_twt.vehicles.vehicle_3d.SpeedRatio`
steering) settles, accelerates straight to the target speed (the mean belt speed) over
``ramp`` seconds, turns the ratio from 1 to K over the next ``ramp`` seconds and holds it
to ``duration``; the last ``window`` seconds are averaged: turning radius |V| / |yaw rate|,
yaw rate, the two sprocket torques (outer = right), each side's largest sinkage.

Beside each point: Wong's steady-state skid-steering theory
(:func:`exudyn_twt.terramechanics.closed_forms.skid_steer_steady_state`, Wong, Theory of
Ground Vehicles ch. 7) for the same soil, the same sprocket speeds (the servos' actual
ones), the vehicle's mass (centrifugal force), each track's pressure distribution taken
from the element at the end of the run, and the motion resistance coefficient the model
shows on the straight run (K = 1); and the kinematic (no-slip) radius B (K + 1) / (2 (K - 1)).

Files: ``turn.csv`` (one row per ratio), ``turn.json`` (settings, rows, timing), ``turn.png``.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from exudyn_twt.support.errors import InputError, RunFailure
from exudyn_twt.vehicles.vehicle_3d import SERVO_DAMPING   # the sprocket servo rate (its reasoning there)

__all__ = ["TURN_COLUMNS", "turn_point", "turn_study", "add_arguments", "main"]

TURN_COLUMNS = ("speed_ratio", "radius_m", "yaw_rate_rad_s", "torque_outer_Nm", "torque_inner_Nm",
                "theory_radius_m", "theory_yaw_rate_rad_s", "theory_torque_outer_Nm", "theory_torque_inner_Nm",
                "kinematic_radius_m", "speed_m_s", "sinkage_outer_m", "sinkage_inner_m", "belt_ratio",
                "yaw_rate_drift", "newton_iterations", "wall_s")
"""``turn.csv``'s columns (SI units in the names). ``belt_ratio``: the ratio of the servos' actual
belt speeds (the target's less the servo's speed error); ``yaw_rate_drift``: the relative change of
the yaw rate between the two halves of the averaging window (a steady turn: small)."""


TURN_FILES = ("turn.csv", "turn.json", "turn.png")


def _side_of(model, side: str) -> dict:
    sol = model.ground_pieces[side].last_solution
    return {"sinkage": float(np.max(sol.ground.sinkage)) if sol.ground.sinkage.size else 0.0,
            "x": np.asarray(sol.ground.x, float).copy(), "pressure": np.asarray(sol.ground.pressure, float).copy()}


def turn_point(ratio: float, *, soil: str = "LETE sand", speed: float = 2.0, duration: float = 10.0,
               ramp: float = 2.0, window: float = 2.0, settle_time: float = 0.8, step: float = 2e-3,
               vehicle: str = "m1a1_3d") -> dict[str, Any]:
    """Run one steady turn at sprocket speed ratio ``ratio`` (right / left) and measure it.

    Parameters
    ----------
    ratio : right / left belt speed [-], >= 1
    soil, speed, vehicle : soil name, target speed [m/s] (mean belt speed), 3D vehicle
    duration : run time after settling [s]; ramp : speed ramp, then ratio ramp [s] each;
    window : averaging window at the end [s]; settle_time, step : [s]

    Returns
    -------
    dict
        The measured values (see :data:`TURN_COLUMNS`) and ``pressure`` (x [m] from the hull
        centre, pressure per side [Pa]) for the theory, ``mass`` [kg], ``weight`` [N].
    """
    from exudyn_twt.vehicles.model_3d import build_vehicle_model_3d, release_settling_3d, solver_settings_3d
    from exudyn_twt.vehicles.vehicle import load_vehicle
    from exudyn_twt.vehicles.vehicle_3d import speed_ratio_steering
    from exudyn_twt.vehicles.vehicle_model import newton_absolute_tolerance, simulation_settings

    v = load_vehicle(vehicle)
    steer = speed_ratio_steering([0.0, ramp, 2.0 * ramp], [0.0, speed, speed], [1.0, 1.0, ratio], SERVO_DAMPING)
    v = dataclasses.replace(v, steering=steer)
    samples: list[tuple] = []
    state = {"released": False, "model": None}

    def post(mbs_, t):
        m = state["model"]
        if m is None:
            return True
        tr = t - settle_time
        if not state["released"] and tr >= -1e-9:
            release_settling_3d(m)
            state["released"] = True
        if tr >= duration - window - 1e-9:
            st = m.hull_state()
            R = st["rotation"]
            hx = R[:2, 0] / math.hypot(R[0, 0], R[1, 0])
            tq = m.side_torques()
            samples.append((tr, float(st["angular_velocity"][2]), float(math.hypot(*st["velocity"][:2])),
                            float(st["velocity"][:2] @ hx), tq["right"], tq["left"],
                            _side_of(m, "right")["sinkage"], _side_of(m, "left")["sinkage"],
                            _servo_rates(m)))
        return True

    t0 = time.perf_counter()
    model = build_vehicle_model_3d(v, course="flat", soil=soil, settle_time=settle_time, post_step=post)
    state["model"] = model
    ss = simulation_settings(settle_time + duration, step,
                             absolute_tolerance=newton_absolute_tolerance(model.info["track"].EA))
    solver_settings_3d(ss)
    import exudyn.solver as exu_solver
    # Exudyn's warning about per-step allocations (the track items' user functions' results, as
    # in `twt run`, which counts them in its summary instead) would print once per point
    threshold = exu_solver.solverCheckMemoryAllocationsThreshold
    exu_solver.solverCheckMemoryAllocationsThreshold = float("inf")
    try:
        model.mbs.SolveDynamic(ss, storeSolver=True)
    finally:
        exu_solver.solverCheckMemoryAllocationsThreshold = threshold
    wall = time.perf_counter() - t0
    a = np.array([s[:8] for s in samples])
    rates = np.array([s[8] for s in samples])
    half = len(a) // 2
    yaw = float(np.mean(a[:, 1]))
    drift = (float(abs(np.mean(a[half:, 1]) - np.mean(a[:half, 1])) / abs(yaw)) if half and abs(yaw) > 1e-6
             else math.nan)
    V = float(np.mean(a[:, 2]))
    left, right = _side_of(model, "left"), _side_of(model, "right")
    x_hull = _hull_x_in_plane(model)
    g = v.running_gear
    mass = float(model.info["body_mass"] + g.track.mass)
    return {
        "speed_ratio": float(ratio), "radius_m": V / abs(yaw) if abs(yaw) > 1e-9 else math.inf,
        "yaw_rate_rad_s": yaw, "torque_outer_Nm": float(np.mean(a[:, 4])), "torque_inner_Nm": float(np.mean(a[:, 5])),
        "speed_m_s": float(np.mean(a[:, 3])), "sinkage_outer_m": float(np.mean(a[:, 6])),
        "sinkage_inner_m": float(np.mean(a[:, 7])),
        "belt_ratio": float(np.mean(rates[:, 1]) / np.mean(rates[:, 0])),
        "belt_speeds": (float(np.mean(rates[:, 0])), float(np.mean(rates[:, 1]))),
        "yaw_rate_drift": drift, "newton_iterations": int(model.mbs.sys["dynamicSolver"].it.newtonStepsCount),
        "wall_s": wall, "mass": mass, "weight": mass * 9.81,
        "pressure": (left["x"] - x_hull["left"], left["pressure"], right["x"] - x_hull["right"], right["pressure"]),
    }


def _servo_rates(model) -> tuple[float, float]:
    """The left and right belt speeds [m/s]: each sprocket's rate relative to the hull times its radius."""
    import exudyn as exu
    mbs = model.mbs
    ov = exu.OutputVariableType
    R = model.hull_state()["rotation"]
    w_h = model.hull_state()["angular_velocity"]
    r = model.vehicle.running_gear.sprocket.radius
    out = []
    for side in ("left", "right"):
        w = np.asarray(mbs.GetNodeOutput(model.nodes[side]["sprocket"], ov.AngularVelocity))
        out.append(float((w - w_h) @ R[:, 1]) * r)
    return out[0], out[1]


def _hull_x_in_plane(model) -> dict[str, float]:
    """The hull centre's X in each side's plane (the theory's x = 0)."""
    st = model.hull_state()
    out = {}
    for side in model.sides:
        fr = model.loops[side].frame
        out[side] = float((st["position"][:2] - fr.origin) @ fr.heading)
    return out


def theory_for(point: dict, *, soil: Any, gauge: float, contact_length: float, width: float,
               sprocket_radius: float, motion_resistance: float) -> dict[str, float]:
    """Wong's steady state at the point's actual belt speeds, mass and pressure distribution."""
    from exudyn_twt.terramechanics.closed_forms import skid_steer_steady_state
    xl, pl, xr, pr = point["pressure"]
    x = np.linspace(-0.5 * contact_length, 0.5 * contact_length, 241)
    p_left = np.interp(x, xl, pl, left=0.0, right=0.0) if xl.size else np.zeros_like(x)
    p_right = np.interp(x, xr, pr, left=0.0, right=0.0) if xr.size else np.zeros_like(x)
    u_left, u_right = point["belt_speeds"]
    K = u_right / u_left
    if abs(K - 1.0) < 1e-6:
        return {"theory_radius_m": math.inf, "theory_yaw_rate_rad_s": 0.0, "theory_torque_outer_Nm": math.nan,
                "theory_torque_inner_Nm": math.nan}
    st = skid_steer_steady_state(soil, point["weight"], contact_length, width, gauge, K, outer_speed=u_right,
                                 turn="left", pressure=(x, p_left, p_right), sprocket_radius=sprocket_radius,
                                 motion_resistance=motion_resistance, mass=point["mass"])
    return {"theory_radius_m": float(st.radius), "theory_yaw_rate_rad_s": float(st.yaw_rate),
            "theory_torque_outer_Nm": float(st.torque[1]), "theory_torque_inner_Nm": float(st.torque[0])}


def _ratios_input(ratios: Any) -> list[float]:
    try:
        vals = [float(r) for r in (ratios.split(",") if isinstance(ratios, str) else ratios)]
    except (TypeError, ValueError):
        raise InputError(f"--ratios: expected numbers separated by commas, got {ratios!r}") from None
    if not vals:
        raise InputError("--ratios: give at least one speed ratio")
    for r in vals:
        if not (math.isfinite(r) and 1.0 <= r <= 10.0):
            raise InputError(f"--ratios: {r!r} is not a speed ratio between 1 (straight) and 10")
    if 1.0 not in vals:
        vals = [1.0] + vals              # the straight run gives the theory its motion resistance
    return sorted(set(vals))


def turn_study(out: str | Path = "twt-turn", *, soil: str = "LETE sand", speed: float = 2.0,
               ratios: Any = (1.0, 1.5, 2.0, 2.5, 3.0), duration: float = 10.0, ramp: float = 2.0,
               window: float = 2.0, processes: int = 1, overwrite: bool = False,
               progress: bool = True) -> dict[str, Any]:
    """Run the turning table (see the module) into ``out``; returns ``rows`` and ``files``."""
    from exudyn_twt.support.folders import check_out_folder, files_in
    from exudyn_twt.terramechanics import soils
    from exudyn_twt.vehicles.vehicle import load_vehicle

    vals = _ratios_input(ratios)
    try:
        law = soils.get(soil)
    except ValueError as exc:
        raise InputError(f"--soil: {exc}") from None
    for name, x in (("--speed", speed), ("--duration", duration), ("--ramp", ramp), ("--window", window)):
        if not (isinstance(x, (int, float)) and math.isfinite(x) and x > 0):
            raise InputError(f"{name} must be a finite number > 0, got {x!r}")
    if not duration >= 2.0 * ramp + window:
        raise InputError(f"--duration {duration:g} s must cover the two ramps and the window "
                         f"({2 * ramp + window:g} s)")
    v = load_vehicle("m1a1_3d")
    try:
        v.check_soil_carries(law)
    except ValueError as exc:
        raise InputError(f"--soil: {exc}") from None
    out = check_out_folder(out, overwrite, earlier=lambda p: files_in(p, TURN_FILES), what="an earlier turning table")
    for p in files_in(out, TURN_FILES) if overwrite else []:
        p.unlink()
    out.mkdir(parents=True, exist_ok=True)
    kw = dict(soil=soil, speed=float(speed), duration=float(duration), ramp=float(ramp), window=float(window))
    t0 = time.perf_counter()
    from exudyn_twt.element.precompile import ensure_compiled
    ensure_compiled(progress=(lambda text: print(f"twt turn: {text}", flush=True)) if progress else None,
                    three_d=True)
    points: dict[float, dict] = {}
    errors: dict[float, str] = {}
    try:
        _run_points(vals, kw, processes, points, errors, progress, t0)
    except KeyboardInterrupt:
        if not points:
            raise                     # nothing to write: the command's Ctrl-C exit (130)
        # Ctrl-C: the table of the points done so far is written below; the rest say so
        for r in vals:
            if r not in points and r not in errors:
                errors[r] = "interrupted (Ctrl-C)"
        if progress:
            print("twt turn: Ctrl-C: writing the points done so far", flush=True)
    if not points:
        raise RunFailure(f"twt turn: every point failed, e.g. ratio {vals[0]:g}: {errors[vals[0]]}")
    return _write(out, vals, points, errors, law, v, soil, speed, duration, ramp, window, processes, t0)


def _run_points(vals: list[float], kw: dict, processes: int, points: dict, errors: dict, progress: bool,
                t0: float) -> None:
    """Run the points (in ``processes`` processes), filling ``points`` and ``errors`` by ratio."""
    if processes > 1 and len(vals) > 1:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor
        with ProcessPoolExecutor(max_workers=processes, mp_context=mp.get_context("spawn")) as pool:
            futs = {r: pool.submit(turn_point, r, **kw) for r in vals}
            for r, f in futs.items():
                try:
                    points[r] = f.result()
                except Exception as exc:  # noqa: BLE001 - one point's failure is reported in its row
                    errors[r] = f"{type(exc).__name__}: {exc}"
                if progress:
                    print(f"twt turn: ratio {r:g} {'done' if r in points else 'FAILED'} "
                          f"({time.perf_counter() - t0:.0f} s)", flush=True)
    else:
        for r in vals:
            try:
                points[r] = turn_point(r, **kw)
            except Exception as exc:  # noqa: BLE001
                errors[r] = f"{type(exc).__name__}: {exc}"
            if progress:
                print(f"twt turn: ratio {r:g} {'done' if r in points else 'FAILED'} "
                      f"({time.perf_counter() - t0:.0f} s)", flush=True)


def _write(out: Path, vals: list[float], points: dict, errors: dict, law: Any, v: Any, soil: str, speed: float,
           duration: float, ramp: float, window: float, processes: int, t0: float) -> dict[str, Any]:
    """The table with the theory beside each point: turn.csv, turn.json, turn.png."""
    g = v.running_gear
    L = float(v.ground_segment_length)
    width = 0.5 * g.track.width
    f_r = math.nan
    if 1.0 in points:
        p1 = points[1.0]
        f_r = (p1["torque_outer_Nm"] + p1["torque_inner_Nm"]) / g.sprocket.radius / p1["weight"]
    rows = []
    for r in vals:
        row = {k: math.nan for k in TURN_COLUMNS}
        row["speed_ratio"] = r
        if r in points:
            p = points[r]
            row.update({k: p[k] for k in TURN_COLUMNS if k in p})
            row.update(theory_for(p, soil=law, gauge=v.hull_3d.gauge, contact_length=L, width=width,
                                  sprocket_radius=g.sprocket.radius, motion_resistance=max(f_r, 0.0)))
        row["kinematic_radius_m"] = (0.5 * v.hull_3d.gauge * (r + 1.0) / (r - 1.0)) if r > 1.0 else math.inf
        row["status"] = "ok" if r in points else "failed"
        row["error"] = errors.get(r, "")
        rows.append(row)
    csv = out / "turn.csv"
    with open(csv, "w") as fh:
        fh.write(",".join(list(TURN_COLUMNS) + ["status", "error"]) + "\n")
        for row in rows:
            fh.write(",".join([format(row[k], ".9g") for k in TURN_COLUMNS]
                              + [row["status"], '"' + row["error"].replace('"', "'") + '"']) + "\n")
    settings = {"soil": soil, "speed": speed, "ratios": vals, "duration": duration, "ramp": ramp, "window": window,
                "servo_damping": SERVO_DAMPING, "motion_resistance_coefficient": f_r, "gauge": v.hull_3d.gauge,
                "contact_length": L, "track_width": width, "processes": processes,
                "wall_time": time.perf_counter() - t0}
    (out / "turn.json").write_text(json.dumps({"settings": settings, "rows": rows}, indent=2, default=float))
    files = [csv, out / "turn.json", _figure(rows, out / "turn.png", soil, speed)]
    return {"rows": rows, "files": files, "settings": settings}


def _figure(rows: Sequence[dict], path: Path, soil: str, speed: float) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    K = np.array([r["speed_ratio"] for r in rows])
    turn = K > 1.0
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    for key, label, style in (("radius_m", "model", "o-k"), ("theory_radius_m", "Wong's theory", "s--C0"),
                              ("kinematic_radius_m", "kinematic (no slip)", ":C7")):
        a1.plot(K[turn], [r[key] for r, t in zip(rows, turn) if t], style, label=label)
    a1.set_xlabel("sprocket speed ratio K = outer / inner [-]")
    a1.set_ylabel("turning radius [m]")
    a1.set_yscale("log")
    a1.grid(alpha=0.3, which="both")
    a1.legend()
    for key, label, style in (("torque_outer_Nm", "outer (model)", "o-C3"), ("torque_inner_Nm", "inner (model)", "o-C0"),
                              ("theory_torque_outer_Nm", "outer (Wong)", "s--C3"),
                              ("theory_torque_inner_Nm", "inner (Wong)", "s--C0")):
        a2.plot(K, [r[key] / 1e3 for r in rows], style, label=label)
    a2.set_xlabel("sprocket speed ratio K [-]")
    a2.set_ylabel("sprocket torque [kN m]")
    a2.grid(alpha=0.3)
    a2.legend(fontsize=8)
    fig.suptitle(f"M1A1 3D: steady skid-steered turns on {soil} at {speed:g} m/s mean belt speed", fontsize=11)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``twt turn`` to ``parser``."""
    parser.epilog = "Exit status: 0 done, 1 a point failed (its row says why), 2 bad input (nothing written)."
    parser.add_argument("--soil", default="LETE sand", help="soil name (default: LETE sand)")
    parser.add_argument("--speed", type=float, default=2.0,
                        help="target speed, the mean belt speed [m/s] (default: 2)")
    parser.add_argument("--ratios", default="1,1.5,2,2.5,3",
                        help="sprocket speed ratios outer / inner, comma separated, each in [1, 10]; 1 is always "
                             "run (default: 1,1.5,2,2.5,3)")
    parser.add_argument("--duration", type=float, default=10.0,
                        help="run time of each point after settling [s] (default: 10)")
    parser.add_argument("--ramp", type=float, default=2.0, help="speed ramp, then ratio ramp [s] (default: 2)")
    parser.add_argument("--window", type=float, default=2.0, help="averaging window at the end [s] (default: 2)")
    parser.add_argument("--processes", type=int, default=min(2, os.cpu_count() or 1),
                        help="points run at a time (default: min(2, cores))")
    parser.add_argument("--out", default="twt-turn", help="results folder (default: twt-turn)")
    parser.add_argument("--overwrite", action="store_true", help="replace an earlier turning table in --out")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")


def main(args: argparse.Namespace) -> int:
    """``twt turn``: run the table, print it; 0 if every point completed, else 1."""
    res = turn_study(args.out, soil=args.soil, speed=args.speed, ratios=args.ratios, duration=args.duration,
                     ramp=args.ramp, window=args.window, processes=max(1, int(args.processes)),
                     overwrite=args.overwrite, progress=not args.quiet)
    print(f"{'K':>5} {'R model':>9} {'R Wong':>9} {'R kin':>8} {'yaw':>8} {'T out':>8} {'T in':>8} [m, rad/s, kN m]")
    for r in res["rows"]:
        print(f"{r['speed_ratio']:5.2f} {r['radius_m']:9.2f} {r['theory_radius_m']:9.2f} {r['kinematic_radius_m']:8.2f} "
              f"{r['yaw_rate_rad_s']:8.4f} {r['torque_outer_Nm'] / 1e3:8.2f} {r['torque_inner_Nm'] / 1e3:8.2f}")
    print(f"results in {args.out}/ ({res['settings']['wall_time']:.0f} s)")
    return 0 if all(r["status"] == "ok" for r in res["rows"]) else 1
