"""What ``twt run --vehicle m1a1_3d`` reads of the 3D model at a sample.

:class:`SidesProbe` is the 3D counterpart of :class:`exudyn_twt.runs.run.PlanarProbe`: the
run (:class:`~exudyn_twt.runs.run.VehicleRun`) is the same, only what a sample reads and
what the summary adds differ. A row holds the 2D columns over both sides, meaning what they
mean in 2D (docs/vehicle-run.md, "The 3D run"):

- hull_x, hull_z: world x, z of the hull CoM [m]; pitch: atan2(R_zx, R_xx) [rad], nose up
  positive as in 2D; speed: the CoM velocity along the heading (the horizontal projection
  of the hull's x axis) [m/s];
- wheel4_z, idler_x: the mean of the two sides [m] (idler_x along the heading, relative to
  the hull CoM); Fz_station1..7, ground_Fx, ground_Fz, sprocket_torque: the sums [N, N m];
  tension_min / tension_max: the sums of the two loops' minima / maxima [N], the tension of
  the pair of tracks as the 2D model's lumped track carries it (each side has half its
  EA and pretension; exact for a symmetric run, the widest the pair's range can be
  otherwise; each side's own largest tension is ``tension_max_left`` / ``_right``);
  max_sinkage, max_pressure: the larger side's [m, Pa] (a pressure does not add up: the
  lumped track is twice as wide);

then per side (``_left``, ``_right``) the station forces, the largest tension, the sprocket
torque and the largest pressure, and the hull's roll, yaw (unwrapped), yaw rate, lateral
position and turning radius (:func:`turning_radius`).

Snapshots and the GIF draw both tracks, each in its own plane (the frame's ``sides``, left first).

:func:`choose_steering` is the run's steering selection (``--path``, ``--lookahead``,
``--speed-ratio``, ``--torque-split``; docs/vehicle-run.md "Steering"), checked before any work.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

import exudyn as exu

from exudyn_twt.runs.run import Sample, SideValues, _base_row, _segment_centre

__all__ = ["SidesProbe", "turning_radius", "STRAIGHT_RADIUS", "DRAWN_SIDE", "choose_steering", "STEERING_OPTIONS",
           "DEFAULT_LOOKAHEAD", "RUN_IN_TIME", "RUN_IN_SPEED", "STEER_RAMP", "path_summary"]

STRAIGHT_RADIUS = 1e6
"""A turning radius above this [m] is written as ``inf`` (a straight run: the yaw rate is round-off)."""
DRAWN_SIDE = "left"
"""The side the snapshots and the GIF of a 3D run draw first (above the other; its state is the frame's top level)."""


STEERING_OPTIONS = ("path", "speed_ratio", "torque_split")
"""The run's steering choices (``--path``, ``--speed-ratio``, ``--torque-split``): at most one."""
DEFAULT_LOOKAHEAD = 8.0
"""``--path``'s lookahead [m] unless ``--lookahead``: about the hull's length (7.9 m, the box of
models/vehicles/README.md [2]); a shorter one follows a bend more closely but weaves more (the skid
steering answers late: the belts' slip), a longer one cuts corners more (docs/vehicle-run.md "Steering")."""
RUN_IN_TIME = 4.0
"""The run-in [s] of the speed-setting choices: the speed rises linearly from 0 to
:data:`RUN_IN_SPEED` over it, straight (``--speed-ratio``, ``--torque-split`` steer after it)."""
RUN_IN_SPEED = 4.0
"""Target speed [m/s] (the mean belt speed) after the run-in, 14.4 km/h: 1 m/s^2 over the run-in, within
the M1A1's traction on LETE sand (the turn study drives its turns at 2 m/s)."""
STEER_RAMP = 1.0
"""``--speed-ratio`` / ``--torque-split`` ramp from straight to their value over this [s] after the run-in."""


def choose_steering(veh: Any, steering: Any, *, drive: str = "file", torque_scale: float = 1.0) -> tuple[Any, str]:
    """The 3D vehicle ``veh`` with the run's steering, and where the steering came from.

    Parameters
    ----------
    veh : Vehicle3D or a planar vehicle
        The loaded vehicle (a steering choice with a planar one is refused).
    steering : None, dict or a steering record
        None: the vehicle file's ``[steering]``. A dict of the options, each None when not
        given: ``path`` (a CSV file, :func:`~exudyn_twt.vehicles.vehicle_3d.read_path_csv`:
        pure pursuit), ``lookahead`` [m] (> 0; with ``path``, or with a vehicle file whose steering
        is PurePursuit), ``speed_ratio`` [-] (> 0, right / left belt speed after the run-in),
        ``torque_split`` [-] (in [-1, 1], after the run-in); at most one of the last three. A
        :class:`~exudyn_twt.vehicles.vehicle_3d.TorqueSplit`, ``SpeedRatio`` or ``PurePursuit``
        is used as it is.
    drive, torque_scale : the run's ``--drive`` and ``--torque-scale``: the speed-setting
        steerings (path, speed ratio) do not use the drive torque, so they refuse
        ``--drive speed`` and ``--torque-scale``.

    Returns
    -------
    (vehicle, source)
        ``source``: ``"vehicle file"``, ``"--path"``, ``"--speed-ratio"``, ``"--torque-split"``
        or ``"given"`` (a steering record).

    Raises
    ------
    InputError
        One line naming the option: two choices at once, a bad value, an unreadable or bad path
        file, a choice with a 2D vehicle, ``--lookahead`` without pure pursuit.
    """
    import dataclasses

    from exudyn_twt.support.errors import InputError, number_input
    from exudyn_twt.vehicles import vehicle_3d as v3
    from exudyn_twt.vehicles.vehicle_3d import SERVO_DAMPING

    if steering is None:
        return veh, "vehicle file"
    is_3d = getattr(veh, "model", "2d") == "3d"
    if isinstance(steering, (v3.TorqueSplit, v3.SpeedRatio, v3.PurePursuit)):
        if not is_3d:
            raise InputError(f"steering: {veh.name} is a 2D (lumped) model; steering needs a 3D vehicle")
        return dataclasses.replace(veh, steering=steering), "given"
    if not isinstance(steering, dict):
        raise InputError(f"steering must be None, a dict of the steering options or a steering record, "
                         f"got {steering!r}")
    unknown = set(steering) - set(STEERING_OPTIONS) - {"lookahead"}
    if unknown:
        raise InputError(f"steering: unknown option(s) {', '.join(sorted(unknown))}; known: path, lookahead, "
                         "speed_ratio, torque_split")
    given = [k for k in STEERING_OPTIONS if steering.get(k) is not None]
    lookahead = steering.get("lookahead")
    flag = {k: "--" + k.replace("_", "-") for k in (*STEERING_OPTIONS, "lookahead")}
    if len(given) > 1:
        raise InputError(f"{flag[given[0]]} and {flag[given[1]]} are two steerings; give one")
    named = [flag[k] for k in given] + (["--lookahead"] if lookahead is not None else [])
    if not named:
        return veh, "vehicle file"
    if not is_3d:
        raise InputError(f"{named[0]}: steering applies to a 3D vehicle; the {veh.name} is a 2D (lumped) model "
                         "(try --vehicle m1a1_3d)")
    file_steering = veh.steering
    if lookahead is not None:
        lookahead = number_input("--lookahead", lookahead)
        if not lookahead > 0.0:
            raise InputError(f"--lookahead must be > 0 m, got {steering['lookahead']!r}")
        if "path" not in given and not isinstance(file_steering, v3.PurePursuit):
            raise InputError("--lookahead applies to pure pursuit: give --path FILE.csv (or a vehicle file whose "
                             "steering is PurePursuit)")
    choice = given[0] if given else "lookahead"
    servo = choice != "torque_split"              # path, speed ratio, a pursuit file's lookahead
    if servo and (drive != "file" or torque_scale != 1.0):
        what = "--drive speed" if drive != "file" else "--torque-scale"
        raise InputError(f"{what}: {flag[choice]} steers through the sprocket speed servos, which set the torques "
                         "(no drive torque to control or scale); drop it")
    if isinstance(file_steering, (v3.SpeedRatio, v3.PurePursuit)):
        times, speeds, damping = file_steering.time, file_steering.speed, file_steering.damping
    else:
        times, speeds, damping = (0.0, RUN_IN_TIME), (0.0, RUN_IN_SPEED), SERVO_DAMPING
    gauge = veh.hull_3d.gauge
    if choice == "lookahead":
        pp = dataclasses.replace(file_steering, lookahead=lookahead)
        return dataclasses.replace(veh, steering=pp), "vehicle file, --lookahead"
    if choice == "path":
        try:
            st = v3.pure_pursuit_steering(str(v3.path_file(steering["path"])),
                                          DEFAULT_LOOKAHEAD if lookahead is None else lookahead,
                                          times, speeds, damping, gauge,
                                          getattr(file_steering, "max_ratio", v3.DEFAULT_MAX_RATIO))
        except ValueError as exc:
            raise InputError(f"--path: {exc}") from None
        return dataclasses.replace(veh, steering=st), "--path"
    t1, t2 = RUN_IN_TIME, RUN_IN_TIME + STEER_RAMP
    if choice == "speed_ratio":
        K = number_input("--speed-ratio", steering["speed_ratio"])
        if not K > 0.0:
            raise InputError(f"--speed-ratio must be > 0 (right / left belt speed; 1 straight, > 1 turns left), "
                             f"got {steering['speed_ratio']!r}")
        st = v3.speed_ratio_steering((0.0, t1, t2), (0.0, RUN_IN_SPEED, RUN_IN_SPEED), (1.0, 1.0, K), SERVO_DAMPING)
        return dataclasses.replace(veh, steering=st), "--speed-ratio"
    S = number_input("--torque-split", steering["torque_split"])
    if not -1.0 <= S <= 1.0:
        raise InputError(f"--torque-split must lie in [-1, 1] ((T_left - T_right) / (T_left + T_right); > 0 turns "
                         f"right), got {steering['torque_split']!r}")
    st = v3.TorqueSplit("TorqueSplit", (0.0, t1, t2), (0.0, 0.0, S))
    return dataclasses.replace(veh, steering=st), "--torque-split"


def path_summary(steering: Any, d: dict) -> dict:
    """A pure-pursuit run's tracking, from its timeseries columns ``d``: the hull CoM's signed
    cross-track error from the target path [m] (positive left of it,
    :func:`~exudyn_twt.vehicles.vehicle_3d.cross_track_error`) at t = 0, at the end and its
    largest magnitude, and the largest after the first 25 % of the rows (the approach done)."""
    from exudyn_twt.vehicles.vehicle_3d import cross_track_error
    t = d.get("t", np.zeros(0))
    if t.size == 0:
        return {}
    e = cross_track_error(steering.path, d["hull_x"], d["lateral_position"])
    return {"path_error_initial": float(e[0]), "path_error_final": float(e[-1]),
            "path_error_max": float(np.max(np.abs(e))),
            "path_error_max_after_approach": float(np.max(np.abs(e[len(e) // 4:])))}


def turning_radius(speed: float, yaw_rate: float) -> float:
    """The hull's turning radius [m]: ``speed`` [m/s] / ``yaw_rate`` [rad/s], signed (positive
    turning left, as the yaw rate); ``inf`` where it would exceed :data:`STRAIGHT_RADIUS` (a
    straight run, or at rest), never NaN."""
    if abs(speed) >= STRAIGHT_RADIUS * abs(yaw_rate):
        return math.inf
    return float(speed) / float(yaw_rate)


class SidesProbe:
    """What a run reads of a :class:`~exudyn_twt.vehicles.model_3d.VehicleModel3D` at a sample.

    Parameters
    ----------
    model : VehicleModel3D
        The built 3D model (two sides, ``left`` and ``right``).
    """

    kind = "3d"

    def __init__(self, model) -> None:
        self.model = model
        self.sides = tuple(model.sides)
        nodes = model.nodes
        self._index = {}
        for side in self.sides:
            order = [int(n) for n in model.loops[side].wheel_nodes]
            nd = nodes[side]
            self._index[side] = {"wheels": [order.index(int(n)) for n in nd["wheels"]],
                                 "others": [order.index(int(n)) for n in (nd["idler"], nd["sprocket"], *nd["rollers"])]}
        self._yaw: float | None = None
        self._drawn: dict = {}

    @property
    def track_EA(self) -> float:
        """The lumped track's axial stiffness [N] (Exudyn's Newton tolerance as in 2D)."""
        return float(self.model.info["track"].EA)

    @property
    def drawn_segment(self):
        """The first drawn side's ground segment (:data:`DRAWN_SIDE`)."""
        return self.model.ground_pieces[DRAWN_SIDE].segment

    def side_segment(self, side: str):
        """The ground segment of ``side`` (``"left"`` or ``"right"``)."""
        return self.model.ground_pieces[side].segment

    def release(self) -> None:
        """Switch the settling dashpot off (t = 0)."""
        from exudyn_twt.vehicles.model_3d import release_settling_3d
        release_settling_3d(self.model)

    def hull_speed(self) -> float:
        """The hull CoM's speed along the heading now [m/s]."""
        st = self.model.hull_state()
        return float(st["velocity"][:2] @ _heading(st["rotation"]))

    def solves(self) -> tuple[list, list, Any]:
        """(the two loop handles, the two ground segments, the lumped track record)."""
        m = self.model
        return ([m.loops[s] for s in self.sides], [m.ground_pieces[s].segment for s in self.sides],
                m.info["track"])

    def sample(self, tr: float) -> Sample:
        """The state at run time ``tr`` [s] (one row of :func:`~exudyn_twt.runs.run._columns` ``"3d"``)."""
        m = self.model
        st = m.hull_state()
        R, p = st["rotation"], st["position"]
        hx = _heading(R)
        speed = float(st["velocity"][:2] @ hx)
        yaw_rate = float(st["angular_velocity"][2])
        yaw = math.atan2(R[1, 0], R[0, 0])
        if self._yaw is not None:                  # unwrapped: continuous through +/- pi
            yaw = self._yaw + math.remainder(yaw - self._yaw, 2.0 * math.pi)
        self._yaw = yaw
        values, sides, wheel4, idler = {}, [], [], []
        for side in self.sides:
            loop = m.loops[side]
            qa, va = loop.current_state()
            ix = self._index[side]
            wq, wv = qa[ix["wheels"]], va[ix["wheels"]]
            sol = m.ground_pieces[side].last_solution
            values[side] = SideValues.of(sol, loop.last_solution.tension_range())
            sides.append((f"_{side}", wq, wv, sol))
            wheel4.append(wq[3, 1])
            p_idler = np.asarray(m.mbs.GetNodeOutput(m.nodes[side]["idler"], exu.OutputVariableType.Position))
            idler.append(float((p_idler - p)[:2] @ hx))
            self._drawn[side] = {"loop": loop, "qa": qa, "wq": wq, "sol": sol, "hull": p, "speed": speed,
                                 "pitch": math.atan2(R[2, 0], R[0, 0])}
        both = list(values.values())
        total = SideValues(fz=sum(v.fz for v in both), tension_min=sum(v.tension_min for v in both),
                           tension_max=sum(v.tension_max for v in both),
                           max_sinkage=max(v.max_sinkage for v in both), max_pressure=max(v.max_pressure for v in both),
                           ground_fx=sum(v.ground_fx for v in both), ground_fz=sum(v.ground_fz for v in both))
        pitch = math.atan2(R[2, 0], R[0, 0])
        row = _base_row(tr, (p[0], p[2], pitch, speed), float(np.mean(wheel4)), total, m.drive_torque,
                        float(np.mean(idler)))
        torques = m.side_torques()
        for side in self.sides:
            row += list(values[side].fz)
        for name in ("tension_max", "sprocket_torque", "max_pressure"):
            for side in self.sides:
                row.append(torques[side] if name == "sprocket_torque" else getattr(values[side], name))
        row += [math.atan2(R[2, 1], R[2, 2]), yaw, yaw_rate, p[1], turning_radius(speed, yaw_rate)]
        drawn = next(s for s in sides if s[0] == f"_{DRAWN_SIDE}")
        return Sample(row=row, speed=speed, xc=_segment_centre(drawn[1]), sides=sides)

    def _side_frame(self, tr: float, side: str) -> dict:
        """The last sample's state of ``side`` in its plane (the keys of
        :func:`exudyn_twt.runs.run._frame`, plus ``side``)."""
        m, d = self.model, self._drawn[side]
        veh = m.vehicle
        loop, sol, wq = d["loop"], d["sol"], d["wq"]
        others = d["qa"][self._index[side]["others"]]
        radii = [veh.idler.radius, veh.sprocket.radius] + [r.radius for r in veh.support_rollers]
        fr = loop.frame                              # the side's plane at the last accepted step
        hull = np.array([float((d["hull"][:2] - fr.origin) @ fr.heading), float(d["hull"][2]), d["pitch"]])
        seg = self.side_segment(side)
        spans = [np.asarray(h.last_solution.nodes, float).copy() for _, h in m.spans[side]
                 if h.last_solution is not None]
        return {"t": tr, "q": wq.copy(), "nodes": np.asarray(sol.nodes, float).copy(),
                "gx": sol.ground.x.copy(), "gp": sol.ground.pressure.copy(), "gs": sol.ground.sinkage.copy(),
                "others": np.array(others), "radii": np.array(radii), "hull": hull, "speed": float(d["speed"]),
                "spans": spans, "seg_radii": np.asarray(seg.radii, float).copy(), "pins": seg.track.pitch is not None,
                "xc": _segment_centre(wq), "side": side}

    def frame(self, tr: float) -> dict:
        """The last sample's state for drawing: the first drawn side's (:data:`DRAWN_SIDE`) in
        its plane (the keys of :func:`exudyn_twt.runs.run._frame`, plus ``side``), with every
        side's (left first) under ``sides``."""
        sides = [self._side_frame(tr, side) for side in sorted(self.sides, key=lambda s: s != DRAWN_SIDE)]
        return {**sides[0], "sides": sides}

    def summary(self, d: dict[str, np.ndarray], lumped_soil_width: bool = False) -> dict:
        """What a 3D run's summary adds, from its timeseries columns ``d``: ``roll_max`` [rad]
        (largest |roll|), ``yaw_rate_max`` [rad/s] (largest |yaw rate|), ``lateral_drift`` [m]
        (world y of the hull CoM at the end minus at t = 0), ``final_yaw`` [rad], the soil
        law's width (``lumped_soil_width``) and which sides the snapshots and GIF draw."""
        t = d.get("t", np.zeros(0))
        some = t.size > 0
        nan = float("nan")
        return {"roll_max": float(np.max(np.abs(d["roll"]))) if some else nan,
                "yaw_rate_max": float(np.max(np.abs(d["yaw_rate"]))) if some else nan,
                "lateral_drift": float(d["lateral_position"][-1] - d["lateral_position"][0]) if some else nan,
                "final_yaw": float(d["yaw"][-1]) if some else nan,
                "lumped_soil_width": bool(lumped_soil_width),
                "drawn_side": "both (snapshots and track.gif draw each track in its own plane, left above right)"}


def _heading(R: np.ndarray) -> np.ndarray:
    """The hull's heading: the horizontal projection of its x axis, unit length (world x, y)."""
    hx = np.asarray(R, float)[:2, 0]
    return hx / max(math.hypot(hx[0], hx[1]), 1e-12)
