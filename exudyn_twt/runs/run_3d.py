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

Snapshots and the GIF draw the left track in its plane (the frame's ``side``).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

import exudyn as exu

from exudyn_twt.runs.run import Sample, SideValues, _base_row, _segment_centre

__all__ = ["SidesProbe", "turning_radius", "STRAIGHT_RADIUS", "DRAWN_SIDE"]

STRAIGHT_RADIUS = 1e6
"""A turning radius above this [m] is written as ``inf`` (a straight run: the yaw rate is round-off)."""
DRAWN_SIDE = "left"
"""The side the snapshots and the GIF of a 3D run draw."""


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
        self._drawn: dict | None = None

    @property
    def track_EA(self) -> float:
        """The lumped track's axial stiffness [N] (Exudyn's Newton tolerance as in 2D)."""
        return float(self.model.info["track"].EA)

    @property
    def drawn_segment(self):
        """The drawn side's ground segment (:data:`DRAWN_SIDE`)."""
        return self.model.ground_pieces[DRAWN_SIDE].segment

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
            if side == DRAWN_SIDE:
                self._drawn = {"loop": loop, "qa": qa, "wq": wq, "sol": sol, "hull": p, "speed": speed,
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

    def frame(self, tr: float) -> dict:
        """The last sample's state of the drawn side in its plane, for drawing (the keys of
        :func:`exudyn_twt.runs.run._frame`, plus ``side``)."""
        m, d = self.model, self._drawn
        veh = m.vehicle
        loop, sol, wq = d["loop"], d["sol"], d["wq"]
        others = d["qa"][self._index[DRAWN_SIDE]["others"]]
        radii = [veh.idler.radius, veh.sprocket.radius] + [r.radius for r in veh.support_rollers]
        fr = loop.frame                              # the side's plane at the last accepted step
        hull = np.array([float((d["hull"][:2] - fr.origin) @ fr.heading), float(d["hull"][2]), d["pitch"]])
        seg = self.drawn_segment
        spans = [np.asarray(h.last_solution.nodes, float).copy() for _, h in m.spans[DRAWN_SIDE]
                 if h.last_solution is not None]
        return {"t": tr, "q": wq.copy(), "nodes": np.asarray(sol.nodes, float).copy(),
                "gx": sol.ground.x.copy(), "gp": sol.ground.pressure.copy(), "gs": sol.ground.sinkage.copy(),
                "others": np.array(others), "radii": np.array(radii), "hull": hull, "speed": float(d["speed"]),
                "spans": spans, "seg_radii": np.asarray(seg.radii, float).copy(), "pins": seg.track.pitch is not None,
                "xc": _segment_centre(wq), "side": DRAWN_SIDE}

    def summary(self, d: dict[str, np.ndarray], lumped_soil_width: bool = False) -> dict:
        """What a 3D run's summary adds, from its timeseries columns ``d``: ``roll_max`` [rad]
        (largest |roll|), ``yaw_rate_max`` [rad/s] (largest |yaw rate|), ``lateral_drift`` [m]
        (world y of the hull CoM at the end minus at t = 0), ``final_yaw`` [rad], the soil
        law's width (``lumped_soil_width``) and which side the snapshots and GIF draw."""
        t = d.get("t", np.zeros(0))
        some = t.size > 0
        nan = float("nan")
        return {"roll_max": float(np.max(np.abs(d["roll"]))) if some else nan,
                "yaw_rate_max": float(np.max(np.abs(d["yaw_rate"]))) if some else nan,
                "lateral_drift": float(d["lateral_position"][-1] - d["lateral_position"][0]) if some else nan,
                "final_yaw": float(d["yaw"][-1]) if some else nan,
                "lumped_soil_width": bool(lumped_soil_width),
                "drawn_side": f"{DRAWN_SIDE} (snapshots and track.gif draw the {DRAWN_SIDE} track in its plane)"}


def _heading(R: np.ndarray) -> np.ndarray:
    """The hull's heading: the horizontal projection of its x axis, unit length (world x, y)."""
    hx = np.asarray(R, float)[:2, 0]
    return hx / max(math.hypot(hx[0], hx[1]), 1e-12)
