"""Are the adaptive pitch mesh's re-mesh events force-continuous? And the pin-passage force.

The M1A1's ground segment alone (the vehicle file's track: EA 8e7 N, 380 kg/m, 1.27 m wide,
24 pitches of 0.19 m, pin stiffness 4000 N m/rad, the static track tension of the adjuster
preload; 7 roadwheels of radius 0.3175 m at the stations' spacing, contact stiffness 3e8
N/m^2) on flat LETE sand, the wheel centres at constant height, their bottoms ``--depth``
(30 mm) below the soil surface, rolled without slip ``--travel`` (2 mm) per solve and
commit, as the Exudyn adapter commits at accepted steps.

(a) ``--speed`` (4 m/s) over ``--events`` (100) re-mesh events (a commit after which the
    set of pins in the segment changed: a pin left at A or entered at B). At each event the
    change of the wheel forces from the last solve on the old mesh to the first on the new
    one, against the same change at the other steps (neither an event nor next to one); the
    second difference F_{k+1} - 2 F_k + F_{k-1}; the jump, the step's change minus the mean
    of its neighbours' (a smooth signal gives h^3 f'''/2, about 2 N here; a step S gives S);
    and the work over the step, sum over wheels (F_{k+1} - F_k) . (q_{k+1} - q_k) [J], of the
    whole change and of the jump alone.
(b) The 4th wheel's force at ``--speeds`` (1, 2, 4, 8 m/s, same travel per solve) over 10
    pitches: mean, half peak-to-peak, and the dominant frequency against v / pitch; with
    the fixed (non-adaptive) mesh for comparison.

Run: ``python benchmarks/remesh_continuity.py`` (about 20 s of CPU).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import exudyn_twt as twt  # noqa: E402
from exudyn_twt.terramechanics.terrain import Terrain  # noqa: E402
from exudyn_twt.vehicles.vehicle import load_vehicle  # noqa: E402
from exudyn_twt.vehicles.vehicle_model import make_track  # noqa: E402

STATION_4 = 3        # rear-to-front index of station 4 (the middle wheel)


def m1a1_segment(depth: float, adaptive: bool = True) -> tuple[twt.TrackSegment, np.ndarray, float]:
    """(segment, wheel states (7, 3), wheel radius [m]) of the M1A1's ground run, wheel
    bottoms ``depth`` [m] below flat ground."""
    v = load_vehicle("m1a1")
    track, elements, _ = make_track(v, "adaptive")
    rw = v.roadwheel
    x = np.array([a.wheel_centre[0] for a in v.stations_rear_to_front])
    q = np.column_stack([x - x[0], np.full(x.size, rw.radius - depth), np.zeros(x.size)])
    wheels = [twt.Wheel(rw.radius, rw.contact_stiffness) for _ in x]
    seg = twt.TrackSegment(wheels, track, q, soil=v.soil.law, terrain=Terrain.flat(), elements=elements,
                           adaptive=adaptive, pretension=v.static_track_tension(), min_pitch_fraction=0.25)
    return seg, q, rw.radius


def roll(seg: twt.TrackSegment, q0: np.ndarray, radius: float, speed: float, travel: float, steps: int,
         stop_after_events: int | None = None) -> dict:
    """Roll the wheels forward (no slip) ``travel`` [m] per solve and commit at ``speed``
    [m/s]. Returns time, wheel states, forces (n, 7, 3) and a flag per step: the mesh changed
    at the commit that ended the step."""
    dt = travel / speed
    qd = np.zeros_like(q0)
    qd[:, 0], qd[:, 2] = speed, -speed / radius
    q = q0.copy()
    seg.commit(seg.solve(q))
    # one pitch to build the shear field before recording
    for _ in range(int(math.ceil(seg.track.pitch / travel))):
        q = q + qd * dt
        seg.commit(seg.solve(q, qd, dt))
    qs, fs, ev = [], [], []
    for _ in range(steps):
        q = q + qd * dt
        sol = seg.solve(q, qd, dt)
        pins = seg.mesh.pins.copy() if seg.mesh.adaptive else None
        seg.commit(sol)
        qs.append(q.copy())
        fs.append(np.asarray(sol.forces, float).copy())
        ev.append(pins is not None and not np.array_equal(pins, seg.mesh.pins))
        if stop_after_events is not None and sum(ev) >= stop_after_events + 1:
            break
    n = len(qs)
    return {"t": np.arange(1, n + 1) * dt, "q": np.array(qs), "F": np.array(fs), "event": np.array(ev), "dt": dt}


def event_table(r: dict, events: int) -> dict:
    """Force steps and work at the first ``events`` re-mesh events against the other steps."""
    F, q, ev = r["F"], r["q"], r["event"]
    dF = F[1:] - F[:-1]                       # change from step k to k + 1
    dq = q[1:] - q[:-1]
    work = np.einsum("kwc,kwc->k", dF, dq)    # force step x displacement, all wheels [J]
    d2 = F[2:] - 2.0 * F[1:-1] + F[:-2]       # second difference centred on step k + 1
    # jump: the step's change minus the mean of its neighbours' (a smooth signal: h^3 f'''/2)
    jump = np.zeros_like(dF)
    jump[1:-1] = dF[1:-1] - 0.5 * (dF[:-2] + dF[2:])
    jump_work = np.einsum("kwc,kwc->k", jump, dq)
    at = np.flatnonzero(ev[:-1])[:events]     # the first solve on the new mesh is k + 1
    at = at[(at >= 1) & (at < d2.shape[0] + 1)]
    at = at[at < dF.shape[0] - 1]
    # the other steps: not an event step nor next to one (a step S shows as -S/2 in its
    # neighbours' jumps)
    other = np.setdiff1d(np.arange(1, dF.shape[0] - 1), np.concatenate([at - 1, at, at + 1]))
    fz4 = dF[:, STATION_4, 1]
    d2z4 = d2[:, STATION_4, 1]
    allw = np.abs(dF[:, :, :2]).max(axis=(1, 2))
    return {"events": at.size, "steps": dF.shape[0],
            "dFz4_event_max": float(np.abs(fz4[at]).max()), "dFz4_event_median": float(np.median(np.abs(fz4[at]))),
            "dFz4_other_max": float(np.abs(fz4[other]).max()), "dFz4_other_median": float(np.median(np.abs(fz4[other]))),
            "d2Fz4_event_max": float(np.abs(d2z4[at - 1]).max()),
            "d2Fz4_other_max": float(np.abs(d2z4[other[other <= d2z4.size] - 1]).max()),
            "dF_all_event_max": float(allw[at].max()), "dF_all_other_max": float(allw[other].max()),
            "work_event_max": float(np.abs(work[at]).max()), "work_event_sum": float(work[at].sum()),
            "work_other_max": float(np.abs(work[other]).max()),
            "work_other_mean_abs": float(np.mean(np.abs(work[other]))),
            "jumpz4_event_max": float(np.abs(jump[at, STATION_4, 1]).max()),
            "jumpz4_other_max": float(np.abs(jump[other, STATION_4, 1]).max()),
            "jump_all_event_max": float(np.abs(jump[at][:, :, :2]).max()),
            "jump_all_other_max": float(np.abs(jump[other][:, :, :2]).max()),
            "jump_work_event_max": float(np.abs(jump_work[at]).max()),
            "jump_work_event_sum": float(jump_work[at].sum()),
            "jump_work_other_max": float(np.abs(jump_work[other]).max()),
            "fz4_min": float(F[:, STATION_4, 1].min()), "fz4_max": float(F[:, STATION_4, 1].max())}


def dominant_frequency(t: np.ndarray, y: np.ndarray) -> float:
    """Frequency of the largest FFT line of y about its mean [Hz] (Hann window, zero padded)."""
    dt = float(np.median(np.diff(t)))
    y = (y - y.mean()) * np.hanning(y.size)
    n = 1 << int(math.ceil(math.log2(y.size)) + 3)
    spec = np.abs(np.fft.rfft(y, n))
    return float(np.fft.rfftfreq(n, dt)[np.argmax(spec[1:]) + 1])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--depth", type=float, default=0.030, help="wheel bottoms below the soil surface [m]")
    ap.add_argument("--travel", type=float, default=0.002, help="wheel travel per solve [m]")
    ap.add_argument("--speed", type=float, default=4.0, help="speed of part (a) [m/s]")
    ap.add_argument("--events", type=int, default=100, help="re-mesh events of part (a)")
    ap.add_argument("--speeds", type=float, nargs="+", default=[1.0, 2.0, 4.0, 8.0], help="speeds of part (b) [m/s]")
    args = ap.parse_args(argv)
    for name, value in (("--depth", args.depth), ("--travel", args.travel), ("--speed", args.speed),
                        *(("--speeds", s) for s in args.speeds)):
        if not (math.isfinite(value) and value > 0.0):
            ap.error(f"{name} must be a positive number, got {value!r}")
    if args.events < 1:
        ap.error(f"--events must be an integer >= 1, got {args.events}")

    seg, q0, radius = m1a1_segment(args.depth)
    pitch = seg.track.pitch
    max_steps = int(math.ceil((args.events + 2) * pitch / args.travel)) + 10
    r = roll(seg, q0, radius, args.speed, args.travel, max_steps, stop_after_events=args.events)
    e = event_table(r, args.events)
    print(f"(a) {e['events']} re-mesh events in {e['steps']} steps at {args.speed:g} m/s, "
          f"{args.travel * 1e3:g} mm per solve (dt {r['dt'] * 1e3:g} ms), wheels {args.depth * 1e3:g} mm deep:")
    print(f"    4th wheel F_Z {e['fz4_min'] / 1e3:.1f} .. {e['fz4_max'] / 1e3:.1f} kN")
    print(f"    |dF_Z| of wheel 4 across a step: events max {e['dFz4_event_max']:.0f} N, median "
          f"{e['dFz4_event_median']:.0f} N; other steps max {e['dFz4_other_max']:.0f} N, median "
          f"{e['dFz4_other_median']:.0f} N")
    print(f"    |second difference| of wheel 4 F_Z: events max {e['d2Fz4_event_max']:.1f} N, other steps max "
          f"{e['d2Fz4_other_max']:.1f} N")
    print(f"    jump (step change minus the mean of its neighbours') of wheel 4 F_Z: events max "
          f"{e['jumpz4_event_max']:.1f} N, other steps max {e['jumpz4_other_max']:.1f} N; any wheel, X or Z: "
          f"events {e['jump_all_event_max']:.1f} N, other steps {e['jump_all_other_max']:.1f} N")
    print(f"    work of the jump over its step, sum over wheels: events max {e['jump_work_event_max']:.4f} J "
          f"(sum over all events {e['jump_work_event_sum']:.4f} J), other steps max {e['jump_work_other_max']:.4f} J")
    print(f"    largest |dF_X|, |dF_Z| of any wheel: events {e['dF_all_event_max']:.0f} N, other steps "
          f"{e['dF_all_other_max']:.0f} N")
    print(f"    work of the force step over the step, sum over wheels: events max {e['work_event_max']:.3f} J "
          f"(sum over all events {e['work_event_sum']:.3f} J); other steps max {e['work_other_max']:.3f} J, "
          f"mean |.| {e['work_other_mean_abs']:.3f} J")

    print(f"(b) 4th wheel F_Z at constant height over 10 pitches ({pitch:g} m):")
    print(f"    {'mesh':<9}{'v [m/s]':>8}{'v/pitch [Hz]':>13}{'dominant [Hz]':>14}{'mean [kN]':>10}"
          f"{'+- [kN]':>9}{'+- [%]':>8}")
    steps = int(round(10 * pitch / args.travel))
    for adaptive in (True, False):
        for v in args.speeds if adaptive else args.speeds[:1]:
            s, q, rad = m1a1_segment(args.depth, adaptive)
            rr = roll(s, q, rad, v, args.travel, steps)
            fz = rr["F"][:, STATION_4, 1]
            half = 0.5 * (fz.max() - fz.min())
            dom = dominant_frequency(rr["t"], fz) if half > 1.0 else float("nan")
            print(f"    {'adaptive' if adaptive else 'fixed':<9}{v:>8.2f}{v / pitch:>13.2f}{dom:>14.2f}"
                  f"{fz.mean() / 1e3:>10.1f}{half / 1e3:>9.2f}{100 * half / fz.mean():>8.2f}")


if __name__ == "__main__":
    main()
