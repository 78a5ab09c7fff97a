"""Drawbar pull vs slip: a track segment held under a load at prescribed slip (physics core).

The rig (:class:`DrawbarRig`) holds a :class:`~exudyn_twt.element.segment.TrackSegment` (by default
the M1A1's 7 roadwheels on its 24-pitch track, ``models/vehicles/m1a1.toml``) on flat soil.
The wheels are mounted on a rigid frame: they keep their spacing and a common height Z.
The frame moves forward at speed v and the wheels turn at angular speed omega (clockwise,
phi decreasing), so that the slip

    i = 1 - v / (omega r)

is prescribed (r the roadwheel radius; omega r is the speed of the track relative to the
frame, since the track does not slip on the first and last wheel). Each step an outer Newton
iteration on Z, with the segment's exact Jacobian (the sum of its dF_Z/dZ block), makes the
vertical force of the track on the wheels equal to the load. Material enters the contact at
the front with j = 0 and is sheared by the slip velocity v - omega r = -i omega r, so after
it has travelled a distance x from the front, j = -i x (Wong's j = i x; the element's j is
negative when the track slides backwards). The rig marches until all the material in contact
has entered since the start (a travel of ``contact_lengths`` contact lengths) and the
window averages are steady, and reports (window means over one pitch passage):

- thrust: the integral of the shear stress, b sum(tau W) over the contact;
- motion resistance: the horizontal component of the normal pressure on the track's loading
  faces (the parts that press the soil deeper as the material moves back), if the pressure
  acted normal to the inclined track (see :class:`DrawbarPoint` for this and the two
  bounds reported with it);
- drawbar pull = thrust - resistance, and the sinkage.

The segment is quasi-static (no track inertia) and the soil is rate-independent, so the
results do not depend on the speed; ``track_speed`` only sets the time scale. No Exudyn.
SI units throughout.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from exudyn_twt.terramechanics import closed_forms as cf
from exudyn_twt.terramechanics import soils as _soils
from exudyn_twt.element.segment import SegmentSolution, TrackSegment, TrackSolveError
from exudyn_twt.element.statics import check_soil_carries
from exudyn_twt.terramechanics.terrain import Terrain
from exudyn_twt.element.track import Track, Wheel

__all__ = ["TRACK_CHOICES", "BAND_ELEMENTS", "DrawbarPoint", "DrawbarRig", "wong_thrust_at_points"]

TRACK_CHOICES = ("adaptive", "fixed", "band")
"""Track models of the rig: the vehicle file's pitch track with adaptive or fixed mesh, or a band."""
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_BAND_WINDOW = 0.2   # [m] window length for a vehicle whose track has no pitch

BAND_ELEMENTS = 150
"""Elements of the band variant over the 7-wheel segment (as the main job's band)."""


def wong_thrust_at_points(soil: Any, width: float, pressure: np.ndarray, sinkage: np.ndarray,
                          distance_from_front: np.ndarray, weight: np.ndarray, slip: float) -> float:
    """Wong's tractive effort for a given pressure, evaluated at quadrature points.

    ``F = b sum_k W_k (c h(delta_k) + p_k tan(phi)) (1 - exp(-i x_k / K))``: Janosi-Hanamoto
    with Wong's shear displacement j = i x (x from the front of the contact) instead of the
    element's history, at the element's own points and weights, so that the comparison
    with the element's thrust isolates its shear displacement. h is the element's cohesion
    ramp (`soils.BekkerSoil`), 1 beyond the onset sinkage.

    Parameters
    ----------
    soil : BekkerSoil
    width : float
        Track width b [m].
    pressure, sinkage, distance_from_front, weight : numpy.ndarray
        Per point: p [Pa], delta [m], x [m] (>= 0), W [m] (track length it stands for).
    slip : float
        Slip i [-].

    Returns
    -------
    float
        Thrust [N] (positive for i > 0).
    """
    if not slip:
        return 0.0
    # Janosi-Hanamoto at j = -i x (the track slides backwards under a driven wheel): the soil law
    # itself (`soils.BekkerSoil.shear_stress`), whose tau opposes j
    tau = soil.shear_stress(np.asarray(pressure, float), -slip * np.asarray(distance_from_front, float),
                            np.asarray(sinkage, float))[0]
    return float(width * np.sum(np.asarray(weight) * tau))


@dataclass(frozen=True)
class DrawbarPoint:
    """Steady state of the rig at one slip (means over the last window of one pitch passage).

    Attributes
    ----------
    slip : float
        i = 1 - v / (omega r) [-].
    soil : str
        Soil name.
    load : float
        Prescribed vertical load on the wheels [N].
    vertical_force : float
        Sum of the track's vertical forces on the wheels [N] (held equal to ``load``).
    load_error : float
        Largest |vertical force - load| / load over the steps of the window [-].
    thrust : float
        b sum(tau W): the integral of the shear stress over the contact [N]. On flat soil
        also the horizontal force of the ground on the segment (the element applies the
        pressure along the terrain normal, so it reports no motion resistance itself).
    resistance : float
        Compaction (motion) resistance of the track if the soil gave no work back where it
        unloads [N]: ``R_entry + b sum(p t_z W)`` over the points whose element rises towards
        the front (t the unit tangent towards the front), i.e. the horizontal component of
        the normal pressure, taken normal to the inclined track, on its loading faces (where
        the sinkage grows as the material moves back): b * integral of p d(delta) there.
        ``R_entry = b integral_0^delta_B p d(delta)``: the segment's contact starts at the
        tangent point B under the front wheel, already at the sinkage delta_B; the soil
        ahead of B is pressed by the front wheel's rim, which the element does not model.
        The element's soil has no memory, so every wheel (and every pitch) presses it afresh.
    resistance_first_loading : float
        The same, counted only where the sinkage exceeds its largest value ahead (first
        loading: a soil that remembered its compaction and rebounded rigidly); Bekker's
        compaction resistance b k z^(n+1)/(n+1) for the deepest sinkage z, computed along
        the produced sinkage profile [N].
    drawbar_pull : float
        thrust - resistance [N].
    sinkage_max, sinkage_mean : float
        Largest sinkage of the track (at its quadrature points and nodes) and the
        length-weighted mean sinkage of the track in contact [m].
    thrust_wong : float
        Wong's integral for the produced pressure with j = i x (`wong_thrust_at_points`) [N].
    thrust_limit : float
        b sum(W (c h + p tan(phi))): the Coulomb limit A c + W_soil tan(phi) of the produced
        pressure, which the thrust approaches at large slip [N].
    contact_length : float
        Horizontal extent of the contact, front edge to rear edge [m].
    contact_fraction : float
        Track length in contact over ``contact_length`` [-]: below 1 where the track lifts
        off between wheels; there the element resets j to 0 (it has no shear memory), so
        the thrust falls below Wong's j = i x at small slip.
    ground_force_z : float
        Vertical force of the soil on the segment [N] (load + the segment's weight).
    travel : float
        Track material travel omega r t of the run [m].
    steps, solves : int
        Time steps and segment solves of the run.
    window_spread : float
        (max - min) / |mean| of the thrust over the window [-] (pitch passage).
    """

    slip: float
    soil: str
    load: float
    vertical_force: float
    load_error: float
    thrust: float
    resistance: float
    resistance_first_loading: float
    drawbar_pull: float
    sinkage_max: float
    sinkage_mean: float
    thrust_wong: float
    thrust_limit: float
    contact_length: float
    contact_fraction: float
    ground_force_z: float
    travel: float
    steps: int
    solves: int
    window_spread: float

    def as_dict(self) -> dict:
        """The fields as a dict (CSV rows)."""
        return dataclasses.asdict(self)


def _check_slip(slip: Any) -> float:
    try:
        i = float(slip)
    except (TypeError, ValueError):
        raise ValueError(f"slip must be a number, got {slip!r}") from None
    if not (math.isfinite(i) and 0.0 <= i < 1.0):
        raise ValueError(f"slip must satisfy 0 <= slip < 1 (i = 1 - v / (omega r)), got {slip!r}")
    return i


class DrawbarRig:
    """A track segment on a rigid frame, under a vertical load, at prescribed slip on flat soil.

    Parameters
    ----------
    soil : BekkerSoil or str
        Soil (a registered name works).
    load : float or None
        Vertical load the wheels press on the track [N], > 0. Default: the vehicle's
        weight (combat mass times g; the vehicle file lumps both sides).
    vehicle : str or path
        Vehicle file (``models/vehicles/<name>.toml``) giving roadwheels, their spacing,
        the track and its pretension.
    track : {"adaptive", "fixed", "band"}
        The vehicle file's pitch track with the adaptive (paper) or fixed mesh, or a
        band of `BAND_ELEMENTS` elements (scaled with the wheel count).
    wheels : int or None
        Number of roadwheels, 2 up to the vehicle's; fewer than all are the rear-most
        ones at the vehicle's spacing. Default: all.
    step : float or None
        Track travel per time step [m]; default pitch / 8 (24 mm for the M1A1).
    contact_lengths : float
        Travel before the steady-state window, in contact lengths (>= 1: every point in
        contact must have entered since the start).
    max_contact_lengths : float
        Travel after which a run that is not steady raises.
    steady_tolerance : float
        Relative change of the window-mean thrust between two successive windows
        accepted as steady.
    load_tolerance : float
        Relative tolerance of the vertical force on the load.
    track_speed : float
        omega r [m/s] (sets only the time scale).
    soil_memory : bool
        Give the segment a soil memory (`exudyn_twt.terramechanics.soil_memory`, Wong's repeated
        loading; the soil needs ``unload_k0``/``unload_Au``): the shear displacement then
        continues across the gaps where a pitch track lifts off between wheels (the thrust
        follows Wong's j = i x there too) and a wheel meets soil compacted by the one in
        front. The segment then solves on the Python reference path (about 5 x slower).

    Raises
    ------
    ValueError
        For bad inputs, and for a soil that cannot carry the load
        (`statics.check_soil_carries`), before any solve.
    """

    def __init__(self, soil: Any, load: float | None = None, *, vehicle: Any = "m1a1", track: str = "adaptive",
                 wheels: int | None = None, step: float | None = None, contact_lengths: float = 1.5,
                 max_contact_lengths: float = 5.0, steady_tolerance: float = 2e-3, load_tolerance: float = 1e-6,
                 track_speed: float = 1.0, soil_memory: bool = False):
        from exudyn_twt.vehicles.vehicle import GRAVITY, load_vehicle
        self.soil_memory = bool(soil_memory)
        if self.soil_memory:
            from exudyn_twt.terramechanics.soil_memory import SoilMemory
            SoilMemory().stiffness(_soils.get(soil) if isinstance(soil, str) else soil)   # the parameters exist

        self.soil = _soils.get(soil) if isinstance(soil, str) else soil
        if not isinstance(self.soil, (_soils.BekkerSoil, _soils.ReeceSoil)):
            raise ValueError(f"soil must be a BekkerSoil, a ReeceSoil or a registered soil name, got "
                             f"{type(soil).__name__}")
        if track not in TRACK_CHOICES:
            raise ValueError(f"track must be one of {', '.join(TRACK_CHOICES)}, got {track!r}")
        self.vehicle = load_vehicle(vehicle)
        v = self.vehicle
        x_all = np.sort([arm.wheel_centre[0] for arm in v.stations_rear_to_front])
        n_all = x_all.size
        if wheels is None:
            wheels = n_all
        if isinstance(wheels, bool) or not isinstance(wheels, (int, np.integer)) or not 2 <= wheels <= n_all:
            raise ValueError(f"wheels must be an integer from 2 to {n_all} ({v.name}), got {wheels!r}")
        try:
            self.load = float(v.total_mass * GRAVITY if load is None else load)
        except (TypeError, ValueError):
            raise ValueError(f"load must be a number in N, got {load!r}") from None
        if not (math.isfinite(self.load) and self.load > 0.0):
            raise ValueError(f"load must be a finite number > 0 N, got {load!r}")
        for name, value, lo in (("contact_lengths", contact_lengths, 1.0), ("steady_tolerance", steady_tolerance, 0.0),
                                ("load_tolerance", load_tolerance, 0.0), ("track_speed", track_speed, 0.0)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= lo and value > 0.0):
                raise ValueError(f"{name} must be a finite number >= {lo:g} (and > 0), got {value!r}")
        if not (isinstance(max_contact_lengths, (int, float)) and max_contact_lengths >= contact_lengths + 0.5):
            raise ValueError(f"max_contact_lengths must be >= contact_lengths + 0.5 = {contact_lengths + 0.5:g}, "
                             f"got {max_contact_lengths!r}")
        tr = v.track
        x = x_all[:wheels] - x_all[0]
        self.spacing_chord = float(x[-1])
        pitch = None if track == "band" else tr.pitch
        if pitch is None and tr.pitch is None and track != "band":
            raise ValueError(f"{v.name}'s track has no pitch: use track='band'")
        self.track = Track(EA=tr.EA, mass_per_length=tr.mass_per_length, width=tr.width, pitch=pitch,
                           pin_stiffness=tr.pin_stiffness, bending_stiffness=tr.bending_stiffness)
        self.track_model = track
        self.radius = float(v.roadwheel.radius)
        # the averaging window is one pitch passage (a band vehicle: a nominal 0.2 m)
        self.pitch_length = float(tr.pitch if tr.pitch else _BAND_WINDOW)
        if step is None:
            step = self.pitch_length / 8.0
        if not (isinstance(step, (int, float)) and math.isfinite(step) and 0.0 < step <= 0.25 * self.pitch_length):
            raise ValueError(f"step must be a track travel per step in (0, pitch/4 = {0.25 * self.pitch_length:g}] m, "
                             f"got {step!r}")
        self.step = float(step)
        self.window_steps = max(1, int(round(self.pitch_length / self.step)))
        self.contact_lengths = float(contact_lengths)
        self.max_contact_lengths = float(max_contact_lengths)
        self.steady_tolerance = float(steady_tolerance)
        self.load_tolerance = float(load_tolerance)
        self.track_speed = float(track_speed)
        check_soil_carries(self.soil, self.load, self.track.width, self.spacing_chord, self.radius,
                           f"the {self.load / 1e3:.4g} kN on the {wheels}-wheel segment")
        self.n_wheels = int(wheels)
        self._x = x
        self._wheels = [Wheel(self.radius, v.roadwheel.contact_stiffness) for _ in x]
        self._elements = max(10, round(BAND_ELEMENTS * self.spacing_chord / (x_all[-1] - x_all[0])))
        self._adaptive = track == "adaptive"
        self._pretension = float(v.static_track_tension())
        self._terrain = Terrain.flat()
        self._rows = 3 * np.arange(self.n_wheels) + 1

    # ------------------------------------------------------------------ closed forms
    def plate_sinkage(self) -> float:
        """Bekker sinkage of a uniform-pressure track of the same length and load [m]."""
        return cf.plate_sinkage(self.soil, self.load, self.track.width, self.spacing_chord)

    def wong(self, slip: float | Sequence[float]) -> dict:
        """Wong's closed form for a uniform-pressure track of the rig's length and load.

        Contact length l = the distance of the first and last wheel centres, width b, load W.

        Returns
        -------
        dict
            ``thrust`` (A c + W tan phi)(1 - (1 - exp(-a))/a), a = i l / K [N];
            ``resistance`` Bekker's compaction resistance at the plate sinkage [N];
            ``drawbar_pull`` their difference [N]; ``sinkage`` the plate sinkage [m].
        """
        b, l = self.track.width, self.spacing_chord
        thrust = cf.tractive_effort_uniform(self.soil, self.load, b, l, slip)
        z0 = self.plate_sinkage()
        res = cf.compaction_resistance(self.soil, b, z0)
        return {"thrust": thrust, "resistance": res, "drawbar_pull": thrust - res, "sinkage": z0}

    # ------------------------------------------------------------------ the rig
    def _segment(self) -> tuple[TrackSegment, np.ndarray]:
        z_guess = self.radius - max(self.plate_sinkage(), 1e-3)
        q = np.column_stack([self._x, np.full(self._x.size, z_guess), np.zeros(self._x.size)])
        seg = TrackSegment(self._wheels, self.track, q, soil=self.soil, terrain=self._terrain,
                           elements=self._elements, adaptive=self._adaptive, pretension=self._pretension,
                           soil_memory=True if self.soil_memory else None,
                           name=f"{self.vehicle.name} drawbar rig ({self.n_wheels} wheels, {self.track_model})")
        return seg, q

    def _hold_load(self, seg: TrackSegment, q: np.ndarray, qdot: np.ndarray, dt: float) -> tuple[np.ndarray, SegmentSolution, int]:
        """Newton on the common wheel height Z until sum F_Z = load (the segment's exact dF_Z/dZ)."""
        rows = self._rows
        step_limit = 0.02 * self.radius
        imbalance = math.nan
        for n in range(1, 41):
            sol = seg.solve(q, qdot, dt)
            imbalance = float(sol.forces[:, 1].sum()) - self.load
            if abs(imbalance) <= self.load_tolerance * self.load:
                return q, sol, n
            stiffness = float(sol.jacobian[np.ix_(rows, rows)].sum())
            if not (stiffness < 0.0):
                raise TrackSolveError(f"{seg.name}: the vertical force does not rise as the frame is lowered "
                                      f"(dF_Z/dZ = {stiffness:.4g} N/m at Z = {q[0, 1]:.4f} m): no ground contact?")
            dz = -imbalance / stiffness
            q = q.copy()
            q[:, 1] += max(-step_limit, min(step_limit, dz))
        raise TrackSolveError(f"{seg.name}: the load {self.load:.6g} N was not held within {self.load_tolerance:g} "
                              f"after 40 iterations (imbalance {imbalance:.4g} N)")

    def _measure(self, seg: TrackSegment, sol: SegmentSolution, slip: float) -> dict:
        g = sol.ground
        if g.x.size == 0:
            raise TrackSolveError(f"{seg.name}: no ground contact")
        b = self.track.width
        nodes = sol.nodes
        e = g.element
        tangent = nodes[e + 1] - nodes[e]
        tangent /= np.hypot(tangent[:, 0], tangent[:, 1])[:, None]
        front, rear, front_sinkage = self._contact_edges(nodes, g)
        x_front = np.maximum(front - g.x, 0.0)
        face = b * g.pressure * tangent[:, 1] * g.weight          # horizontal pressure component, + backwards
        loading = tangent[:, 1] > 0.0
        order = np.argsort(x_front, kind="stable")
        running = np.maximum.accumulate(g.sinkage[order])
        ahead = np.empty_like(running)
        ahead[0] = -np.inf
        ahead[1:] = running[:-1]
        first = np.zeros(g.x.size, dtype=bool)
        first[order] = g.sinkage[order] >= ahead
        tan_phi = math.tan(self.soil.friction_angle)
        d0 = self.soil.onset_sinkage
        s = np.clip(g.sinkage / d0, 0.0, 1.0)
        entry = b * self._pressure_work(front_sinkage)
        limit = b * float(np.sum(g.weight * (self.soil.cohesion * s * s * (3.0 - 2.0 * s) + g.pressure * tan_phi)))
        return {
            "vertical_force": float(sol.forces[:, 1].sum()),
            "thrust": b * float(np.sum(g.shear * g.weight)),
            "resistance": entry + float(face[loading].sum()),
            "resistance_first_loading": entry + float(face[loading & first & (g.sinkage > front_sinkage)].sum()),
            "sinkage_max": max(float(g.sinkage.max()),
                               float(np.max(self._terrain.height(nodes[:, 0]) - nodes[:, 1]))),
            "sinkage_mean": float(np.sum(g.sinkage * g.weight) / np.sum(g.weight)),
            "thrust_wong": wong_thrust_at_points(self.soil, b, g.pressure, g.sinkage, x_front, g.weight, slip),
            "thrust_limit": limit,
            "contact_length": float(front - rear),
            "contact_fraction": float(np.sum(g.weight) / max(front - rear, 1e-300)),
            "ground_force_z": float(sol.ground_force[1]),
        }

    def _pressure_work(self, sinkage: float) -> float:
        """integral_0^sinkage p d(delta) of the soil law [N/m] (Gauss-Legendre, split at delta_0)."""
        if sinkage <= 0.0:
            return 0.0
        d0 = self.soil.onset_sinkage
        total = 0.0
        for lo, hi in ((0.0, min(sinkage, d0)), (min(sinkage, d0), sinkage)):
            if hi > lo:
                xg = lo + 0.5 * (hi - lo) * (_GL_X + 1.0)
                total += 0.5 * (hi - lo) * float(np.sum(_GL_W * self.soil.pressure(xg, self.track.width)[0]))
        return total

    def _contact_edges(self, nodes: np.ndarray, g) -> tuple[float, float, float]:
        """X of the front and rear edge of the contact (where the sinkage crosses 0, else B or
        A), and the sinkage at the front edge (delta_B if B is in contact, else 0)."""
        edges = []
        front_sinkage = 0.0
        for k, towards in ((int(np.argmax(g.x)), 1), (int(np.argmin(g.x)), 0)):
            e = int(g.element[k])
            ya, yb = nodes[e], nodes[e + 1]
            da = float(self._terrain.height(ya[0])) - ya[1]
            db = float(self._terrain.height(yb[0])) - yb[1]
            end = yb if towards else ya
            d_end = db if towards else da
            if d_end > 0.0:
                edges.append(float(end[0]))
                if towards:
                    front_sinkage = d_end
            else:
                xi = da / (da - db)
                edges.append(float(ya[0] + xi * (yb[0] - ya[0])))
        return edges[0], edges[1], front_sinkage

    def run(self, slip: float, *, keep_solution: bool = False) -> DrawbarPoint | tuple[DrawbarPoint, SegmentSolution]:
        """March the rig at slip ``slip`` to steady state.

        Parameters
        ----------
        slip : float
            i = 1 - v / (omega r), 0 <= i < 1.
        keep_solution : bool
            Also return the last segment solution (for plots and checks).

        Returns
        -------
        DrawbarPoint, or (DrawbarPoint, SegmentSolution) with ``keep_solution``.

        Raises
        ------
        TrackSolveError
            A segment solve or the load balance failed, or the window averages were not
            steady within ``max_contact_lengths``.
        """
        slip = _check_slip(slip)
        seg, q = self._segment()
        q, sol, solves = self._hold_load(seg, q, np.zeros_like(q), 0.0)
        seg.commit(sol)
        u = self.track_speed
        dt = self.step / u
        qdot = np.zeros_like(q)
        qdot[:, 0] = (1.0 - slip) * u
        qdot[:, 2] = -u / self.radius
        w = self.window_steps
        first_window_end = int(math.ceil(self.contact_lengths * self.spacing_chord / self.step / w)) * w
        max_steps = int(math.ceil(self.max_contact_lengths * self.spacing_chord / self.step))
        records: list[dict] = []
        previous_mean = None
        steps = 0
        while True:
            qn = q + qdot * dt
            qn[:, 1] = q[:, 1]
            q, sol, n = self._hold_load(seg, qn, qdot, dt)
            seg.commit(sol)
            solves += n
            steps += 1
            records.append(self._measure(seg, sol, slip))
            if steps >= first_window_end and steps % w == 0:
                window = records[-w:]
                mean = float(np.mean([r["thrust"] for r in window]))
                scale = max(abs(mean), 1e-3 * self.load)        # at zero slip the thrust is zero
                if previous_mean is not None and abs(mean - previous_mean) <= self.steady_tolerance * scale:
                    break
                previous_mean = mean
                records = records[-w:]
            if steps >= max_steps:
                raise TrackSolveError(f"{seg.name}: slip {slip:g} not steady after a travel of "
                                      f"{steps * self.step:.2f} m (window-mean thrust {previous_mean} -> "
                                      f"{float(np.mean([r['thrust'] for r in records[-w:]]))} N)")
        window = records[-w:]
        mean = {k: float(np.mean([r[k] for r in window])) for k in window[0]}
        thrust = np.array([r["thrust"] for r in window])
        load_error = max(abs(r["vertical_force"] - self.load) for r in window) / self.load
        point = DrawbarPoint(slip=slip, soil=self.soil.name, load=self.load, vertical_force=mean["vertical_force"],
                             load_error=load_error, thrust=mean["thrust"], resistance=mean["resistance"],
                             resistance_first_loading=mean["resistance_first_loading"],
                             drawbar_pull=mean["thrust"] - mean["resistance"], sinkage_max=mean["sinkage_max"],
                             sinkage_mean=mean["sinkage_mean"], thrust_wong=mean["thrust_wong"],
                             thrust_limit=mean["thrust_limit"], contact_length=mean["contact_length"],
                             contact_fraction=mean["contact_fraction"],
                             ground_force_z=mean["ground_force_z"],
                             travel=steps * self.step, steps=steps, solves=solves,
                             window_spread=float((thrust.max() - thrust.min()) / max(abs(thrust.mean()), 1e-300)))
        return (point, sol) if keep_solution else point

    def sweep(self, slips: Sequence[float]) -> list[DrawbarPoint]:
        """`run` at each slip (a fresh segment each, so the runs are independent)."""
        slips = [_check_slip(s) for s in slips]
        return [self.run(s) for s in slips]
