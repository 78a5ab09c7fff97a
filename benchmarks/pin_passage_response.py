"""The linearised M1A1's response to the pin-passage force, against v / pitch.

1. The vehicle settles on flat LETE sand (`exudyn_twt.studies.modes.settled_vehicle`, 1 s) and is
   linearised (`linear_system`, shear as stiffness).
2. A ground segment alone with the same track, wheels and wheel heights (the settled ones)
   rolls at constant height (`remesh_continuity.roll`: 2 mm per solve and commit, 4 m/s,
   adaptive pitch mesh) over 10 pitches: the first harmonic (at v / pitch) of every wheel's
   force, X, Z and torque, with its phase. The pattern is spatial (the force is a function
   of the travel, remesh_continuity (b)), so it is the excitation at every speed.
3. ``harmonic_response`` of the linear vehicle to that force pattern at each frequency
   f = v / pitch: the 4th wheel's force amplitude, f4 - (K_track x)_4, against the
   excitation's own at that wheel (the amplification), and against the static wheel load.

Run: ``python benchmarks/pin_passage_response.py`` (about 10 s of CPU).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import exudyn_twt as twt  # noqa: E402
from exudyn_twt.studies.modes import harmonic_response, linear_system, settled_vehicle, vehicle_modes  # noqa: E402
from exudyn_twt.terramechanics.terrain import Terrain  # noqa: E402
from exudyn_twt.vehicles.vehicle_model import make_track  # noqa: E402
from remesh_continuity import STATION_4, roll  # noqa: E402


def pin_passage_harmonics(model, speed: float = 4.0, travel: float = 0.002, pitches: int = 10) -> np.ndarray:
    """(7, 3) complex first-harmonic amplitudes [N, N, N m] of the wheel forces of a fresh
    ground segment at the model's settled wheel states, rolled at constant height."""
    v = model.vehicle
    track, elements, adaptive = make_track(v, model.track_variant)
    q = model.wheel_states()
    rw = v.roadwheel
    seg = twt.TrackSegment([twt.Wheel(rw.radius, rw.contact_stiffness) for _ in range(q.shape[0])], track, q,
                           soil=model.soil, terrain=Terrain.flat(), elements=elements, adaptive=adaptive,
                           pretension=v.static_track_tension(), min_pitch_fraction=0.25)
    steps = int(round(pitches * track.pitch / travel))
    r = roll(seg, q, rw.radius, speed, travel, steps)
    F = r["F"]
    x = r["q"][:, 0, 0] - r["q"][0, 0, 0]
    phase = np.exp(-2j * math.pi * x / track.pitch)
    return 2.0 * np.einsum("k,kwc->wc", phase, F - F.mean(axis=0)) / x.size


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmin", type=float, default=5.0, help="lowest v / pitch [Hz]")
    ap.add_argument("--fmax", type=float, default=40.0, help="highest v / pitch [Hz]")
    ap.add_argument("--df", type=float, default=0.002, help="frequency step [Hz]")
    args = ap.parse_args(argv)
    if not (0.0 < args.fmin < args.fmax and args.df > 0.0):
        ap.error(f"need 0 < --fmin < --fmax and --df > 0, got {args.fmin}, {args.fmax}, {args.df}")
    model = settled_vehicle("m1a1", "flat", settle_time=1.0)
    system = linear_system(model.mbs)
    table = vehicle_modes(model)
    sd = model.mbs.systemData
    harmonics = pin_passage_harmonics(model)
    f = np.zeros(system.size, dtype=complex)
    for w, node in enumerate(model.nodes["wheels"]):
        f[list(sd.GetNodeLTGODE2(node))] += harmonics[w]
    ltg, Kb, _ = system.track_blocks[0]
    row = int(np.flatnonzero(ltg == list(sd.GetNodeLTGODE2(model.nodes["wheels"][STATION_4]))[1])[0])
    pitch = model.ground_segment.track.pitch
    static = float(model.ground_piece.last_solution.forces[STATION_4, 1])
    f4 = abs(harmonics[STATION_4, 1])
    print(f"pin-passage force at constant height, first harmonic (rear to front wheel): |F_Z| "
          + ", ".join(f"{abs(h):.0f}" for h in harmonics[:, 1]) + " N; phase of F_Z [deg] "
          + ", ".join(f"{math.degrees(np.angle(h)):.0f}" for h in harmonics[:, 1]))
    print(f"4th wheel: static load {static / 1e3:.1f} kN, excitation {f4 / 1e3:.2f} kN "
          f"({100 * f4 / static:.1f} %)")
    freqs = np.arange(args.fmin, args.fmax + 0.5 * args.df, args.df)
    x = harmonic_response(system, f, freqs)
    amp = np.abs(f[ltg[row]] - x[:, ltg] @ Kb[row])
    peaks = [i for i in range(1, amp.size - 1) if amp[i] >= amp[i - 1] and amp[i] > amp[i + 1] and amp[i] > 2 * f4]
    print(f"resonance peaks of the 4th wheel's force amplitude (grid {args.df:g} Hz):")
    for i in peaks:
        mode = table.near(freqs[i])
        print(f"  {freqs[i]:.3f} Hz (v = {freqs[i] * pitch:.2f} m/s): {amp[i] / 1e3:.1f} kN = {amp[i] / f4:.0f} x the "
              f"excitation = {amp[i] / static:.2f} x static (nearest mode {mode.frequency:.3f} Hz, damping ratio "
              f"{mode.damping_ratio:.4f}; an undamped mode's peak is as high as the grid lets it be)")
    print(f"{'v/pitch [Hz]':>12}{'v [m/s]':>9}{'|dF4| [kN]':>11}{'/ excitation':>13}{'/ static':>9}")
    for fr in (8.8, 15.1, 19.1, 19.5, 20.0, 20.5, 20.9, 25.0, 30.0):
        i = int(np.argmin(np.abs(freqs - fr)))
        print(f"{freqs[i]:>12.2f}{freqs[i] * pitch:>9.2f}{amp[i] / 1e3:>11.2f}{amp[i] / f4:>13.2f}{amp[i] / static:>9.3f}")
    print()
    print(table.to_markdown(40.0))


if __name__ == "__main__":
    main()
