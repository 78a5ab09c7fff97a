"""Shared pieces of the parameter sweeps (``examples/sweep_*.py``, docs/sweeps.md).

The sweeps run the physics core only (`TrackSegment`, no Exudyn model) on one
representative case: the M1A1's 7-wheel ground segment (vehicle file
``models/vehicles/m1a1.toml``: wheel centres, roadwheel radius and contact stiffness,
track EA, mass, width, pitch, pin and bending stiffness, static track tension) on flat
LETE sand, each roadwheel carrying the static load the hull puts on it.

Static load per wheel: the vehicle's weight without the ground run of the track (which
the soil carries directly), divided by the 7 stations,
``(total_mass - mass_per_length * ground_length) g / 7`` = 77.7 kN for the M1A1; the same
total as the settling of `exudyn_twt.vehicles.vehicle_model.build_vehicle_model`.

Also here: best-of-N CPU timing (`best_process_time`), the observed order of convergence
(`observed_order`), and the output-file helpers of the scripts (`claim_outputs`,
`write_csv`, `format_table`).
"""
from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from exudyn_twt.element.segment import SegmentSolution, TrackSegment
from exudyn_twt.element.statics import settle_wheels
from exudyn_twt.terramechanics.terrain import Terrain
from exudyn_twt.element.track import Track, Wheel
from exudyn_twt.vehicles.vehicle import GRAVITY, Vehicle, load_vehicle

__all__ = ["GroundCase", "ground_case", "best_process_time", "observed_order", "claim_outputs", "write_csv",
           "format_table", "wheel_sinkage", "mid_bay_sinkage"]

START_DEPTH = 0.005
"""Wheel bottoms this far below the surface [m] at the reference state (where the
unstretched length is fixed by the static pretension), as in the vehicle model's settle."""


@dataclass(frozen=True)
class GroundCase:
    """The ground segment of a vehicle on flat soil under its static load.

    Attributes
    ----------
    vehicle : Vehicle
    wheel : Wheel
        Roadwheel (radius [m], contact stiffness [N/m^2]), the same at all stations.
    q_start : numpy.ndarray, shape (N, 3)
        Reference wheel states, rear to front (X from 0 [m], Z [m], phi = 0): wheel bottoms
        `START_DEPTH` below the surface Z = 0.
    load : float
        Static load per wheel [N].
    pretension : float
        Static track tension [N] (defines the unstretched length at ``q_start``).
    soil : BekkerSoil
    terrain : Terrain
        Flat, Z = 0.
    """

    vehicle: Vehicle
    wheel: Wheel
    q_start: np.ndarray
    load: float
    pretension: float
    soil: Any
    terrain: Terrain

    @property
    def n_wheels(self) -> int:
        return int(self.q_start.shape[0])

    @property
    def ground_length(self) -> float:
        """Rear-to-front wheel centre distance [m]."""
        return float(self.q_start[-1, 0] - self.q_start[0, 0])

    def band(self, bending_stiffness: float | None = None) -> Track:
        """Band track with the vehicle's EA, mass, width; EI [N m^2] (default: the file's)."""
        tr = self.vehicle.track
        ei = tr.bending_stiffness if bending_stiffness is None else bending_stiffness
        return Track(EA=tr.EA, mass_per_length=tr.mass_per_length, width=tr.width, bending_stiffness=ei)

    def pitch_track(self, pitch: float | None = None, pin_stiffness: float | None = None) -> Track:
        """Pitch track with the vehicle's EA, mass, width; pitch [m] and pin stiffness
        [N m/rad] default to the file's."""
        tr = self.vehicle.track
        return Track(EA=tr.EA, mass_per_length=tr.mass_per_length, width=tr.width,
                     pitch=tr.pitch if pitch is None else pitch,
                     pin_stiffness=tr.pin_stiffness if pin_stiffness is None else pin_stiffness)

    def segment(self, track: Track, elements: int = 150, *, adaptive: bool = True, warm_start: bool = True,
                name: str | None = None) -> TrackSegment:
        """A fresh ground segment of ``track`` at ``q_start`` (``elements``: band only)."""
        kind = f"pitch {track.pitch:g} m" if track.is_pitch else f"band, {elements} elements"
        return TrackSegment([self.wheel] * self.n_wheels, track, self.q_start, soil=self.soil,
                            terrain=self.terrain, elements=elements, adaptive=adaptive,
                            pretension=self.pretension, gravity=GRAVITY, warm_start=warm_start,
                            name=name or f"{self.vehicle.name} ground segment ({kind})")

    def settle(self, segment: TrackSegment) -> tuple[np.ndarray, SegmentSolution]:
        """Wheel heights at which every wheel carries `load` (X, phi held), and the solution."""
        return settle_wheels(segment, self.q_start, np.full(self.n_wheels, self.load))

    def fixed_and_settled(self, track: Track, elements: int, q_fix: np.ndarray
                          ) -> tuple[SegmentSolution, np.ndarray, SegmentSolution]:
        """The solve of a fresh segment at the fixed wheel states ``q_fix``, and a second fresh
        segment settled under the load: (fixed solution, settled q, settled solution).
        Raises `TrackSolveError` as the solves do."""
        fixed = self.segment(track, elements).solve(q_fix)
        q_set, settled = self.settle(self.segment(track, elements))
        return fixed, q_set, settled


def ground_case(vehicle: Vehicle | str = "m1a1", soil: Any = None) -> GroundCase:
    """The `GroundCase` of ``vehicle`` (name, path or Vehicle) on flat ``soil``
    (default: the vehicle file's soil)."""
    v = load_vehicle(vehicle) if isinstance(vehicle, (str, Path)) else vehicle
    if not isinstance(v, Vehicle):
        raise ValueError(f"vehicle must be a Vehicle or a vehicle name/path, got {type(vehicle).__name__}")
    if soil is None:
        soil = v.soil.law
    elif isinstance(soil, str):
        from exudyn_twt.terramechanics import soils
        soil = soils.get(soil)
    centres = np.array([a.wheel_centre for a in v.stations_rear_to_front])
    rw = v.roadwheel
    n = centres.shape[0]
    q = np.column_stack([centres[:, 0] - centres[0, 0], np.full(n, rw.radius - START_DEPTH), np.zeros(n)])
    ground_length = float(q[-1, 0] - q[0, 0])
    load = (v.total_mass - v.track.mass_per_length * ground_length) * GRAVITY / n
    return GroundCase(vehicle=v, wheel=Wheel(rw.radius, rw.contact_stiffness), q_start=q, load=float(load),
                      pretension=float(v.static_track_tension()), soil=soil, terrain=Terrain.flat())


def wheel_sinkage(case: GroundCase, q: np.ndarray) -> np.ndarray:
    """Depth of each wheel's bottom below the (flat) surface [m], + into the soil."""
    return np.asarray(case.terrain.height(q[:, 0]), float) - (q[:, 1] - case.wheel.radius)


def mid_bay_sinkage(case: GroundCase, q: np.ndarray, sol: SegmentSolution, bay: int = 3) -> float:
    """Depth [m] of the track below the surface half way between wheels ``bay`` and
    ``bay + 1`` (+ into the soil; the track rises between the wheels)."""
    x_mid = 0.5 * (q[bay, 0] + q[bay + 1, 0])
    z = float(np.interp(x_mid, sol.nodes[:, 0], sol.nodes[:, 1]))
    return float(case.terrain.height(np.array([x_mid]))[0]) - z


# ---------------------------------------------------------------------------- numerics
def best_process_time(fn: Callable[[], Any], repeats: int = 5, min_time: float = 0.02) -> float:
    """CPU time of one call of ``fn`` [s]: best of ``repeats`` batches.

    A batch repeats ``fn`` until it has used at least ``min_time`` seconds of process CPU
    time (`time.process_time`, so waiting for a shared core does not count) and yields the
    mean per call; the best (smallest) batch mean is returned. On a shared, noisy machine
    the best of a few is the most reproducible estimate of the cost itself.
    """
    if int(repeats) < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats!r}")
    best = math.inf
    for _ in range(int(repeats)):
        calls = 0
        t0 = time.process_time()
        while True:
            fn()
            calls += 1
            used = time.process_time() - t0
            if used >= min_time:
                break
        best = min(best, used / calls)
    return best


def observed_order(n: Sequence[float], error: Sequence[float]) -> float:
    """Observed order p of ``error ~ C n^-p``: least-squares slope of -log(error) over
    log(n) (all points given; pick the asymptotic range before calling). NaN if fewer
    than two points have a positive error."""
    n = np.asarray(n, float)
    e = np.asarray(error, float)
    ok = (e > 0.0) & np.isfinite(e) & (n > 0.0)
    if np.count_nonzero(ok) < 2:
        return math.nan
    slope = np.polyfit(np.log(n[ok]), np.log(e[ok]), 1)[0]
    return float(-slope)


# ---------------------------------------------------------------------------- outputs
def claim_outputs(folder: str | Path, names: Iterable[str], overwrite: bool = False) -> dict[str, Path]:
    """Paths ``folder/name`` for the outputs, checked before any work is done.

    Creates ``folder`` (and parents). Raises ValueError naming the first existing file
    unless ``overwrite`` is True, and if ``folder`` exists and is not a directory.
    """
    out = Path(folder)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r} exists and is not a folder")
    paths = {name: out / name for name in names}
    if not overwrite:
        for p in paths.values():
            if p.exists():
                raise ValueError(f"{str(p)!r} exists; pass --overwrite to replace it (or choose another --out)")
    out.mkdir(parents=True, exist_ok=True)
    return paths


def write_csv(path: str | Path, rows: Sequence[dict], columns: Sequence[str] | None = None) -> Path:
    """Write ``rows`` (dicts) as a CSV file with a header; floats with 10 significant digits."""
    columns = list(columns or rows[0].keys())
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            w.writerow([f"{r[c]:.10g}" if isinstance(r.get(c), float) else r.get(c, "") for c in columns])
    return Path(path)


def format_table(rows: Sequence[dict], columns: Sequence[tuple[str, str, str]]) -> str:
    """A fixed-width text table: ``columns`` are (key, heading, format spec), e.g.
    ``("F_z", "F_z kN", ".2f")``; a value that is None or NaN prints as ``-``."""
    heads = [h for _, h, _ in columns]
    cells = []
    for r in rows:
        line = []
        for key, _, spec in columns:
            v = r.get(key)
            if v is None or (isinstance(v, float) and not math.isfinite(v)):
                line.append("-")
            else:
                line.append(format(v, spec))
        cells.append(line)
    widths = [max(len(h), *(len(c[i]) for c in cells)) if cells else len(h) for i, h in enumerate(heads)]
    fmt = "  ".join(f"{{:>{w}}}" for w in widths)
    return "\n".join([fmt.format(*heads)] + [fmt.format(*c) for c in cells])
