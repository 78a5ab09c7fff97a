"""Bitwise check of the compiled segment solve: capture every solve's outputs, compare later.

A change that should not move a single bit of the results (a kernel split into functions,
a compile-time change) is checked by running this script before it (``--save``) and after
it (``--compare``): it rolls the `bench_segment.py` cases (the 24-pitch track and the
150-element band, 7 wheels on LETE sand over a bump, 5 m/s with 0.2 % slip; the pitch
track's mesh moves with its pins, so its solves re-mesh) for 60 steps of 1 ms, each step
one forces-only solve at a perturbed trial state and one full solve that is committed, and
keeps the forces, Jacobian, damping, nodes, tension, ground force and ground samples of
every solve (and its Newton iterations and residual). ``--compare`` checks every field with
`np.array_equal` (NaNs equal) and prints the first one that differs, with its largest
relative change. A third case, the pitch track with its inertia, covers the inertia block;
the pitch and band cases again on the Python reference path (``fast=False``, without the
forces-only solves) and a free span
(`TrackSpan`, compiled and reference, at 40 states) cover the other callers of the element laws.

    python benchmarks/check_bitwise.py --save /tmp/before.npz      # on the old code
    python benchmarks/check_bitwise.py --compare /tmp/before.npz   # on the new code

Run it from the checkout under test (it imports the package of the checkout it is in) and
give each checkout its own ``NUMBA_CACHE_DIR``.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_segment  # noqa: E402  (puts this checkout first on sys.path)

STEPS = 60
DT = 1e-3
SPEED = 5.0
SLIP = 0.002
CASES = (("pitch24", 0.19, 24, False, True), ("band150", None, 150, False, True),
         ("pitch24_inertia", 0.19, 24, True, True), ("pitch24_reference", 0.19, 24, True, False),
         ("band150_reference", None, 150, False, False))
FIELDS = ("forces", "jacobian", "damping", "nodes", "tension", "ground_force", "s", "wheel_contact_forces")
GROUND = ("x", "z", "sinkage", "pressure", "shear", "shear_displacement", "weight", "element")


def _record(rows: dict, sol, jacobian: bool) -> None:
    for name in FIELDS:
        if name in ("jacobian", "damping") and not jacobian:
            continue
        rows.setdefault(name, []).append(np.asarray(getattr(sol, name), dtype=float).copy())
    for name in GROUND:
        rows.setdefault("ground_" + name, []).append(np.asarray(sol.ground[name], dtype=float).copy())
    rows.setdefault("iterations_residual", []).append(np.array([sol.iterations, sol.residual], dtype=float))


def capture(steps: int = STEPS) -> dict[str, np.ndarray]:
    """Every solve's outputs of the cases, as flat arrays keyed '<case>/<field>' (each field's
    solves concatenated, with '<case>/<field>_sizes' their lengths)."""
    out: dict[str, np.ndarray] = {}
    for label, pitch, elements, inertia, fast in CASES:
        seg, q = bench_segment.make(pitch, elements, fast=fast)
        seg.inertia = inertia
        qd = np.zeros_like(q)
        qd[:, 0] = SPEED
        qd[:, 2] = -SPEED / (bench_segment.RADIUS * (1.0 - SLIP))
        rows: dict[str, list] = {}
        sol = seg.solve(q)
        _record(rows, sol, True)
        seg.commit(sol)
        for k in range(steps):
            q = q + qd * DT
            if fast:      # the reference path's full solve after a forces-only one fails across a re-mesh
                trial = seg.solve(q + 1e-5 * np.sin(np.arange(q.size) + k).reshape(q.shape), qd, DT, jacobian=False)
                _record(rows, trial, False)
            sol = seg.solve(q, qd, DT)
            _record(rows, sol, True)
            seg.commit(sol)
        for name, parts in rows.items():
            out[f"{label}/{name}"] = np.concatenate([p.ravel() for p in parts])
            out[f"{label}/{name}_sizes"] = np.array([p.size for p in parts])
        out[f"{label}/reference_solves"] = np.array([seg.stats.reference])
    for fast in (True, False):
        label = "span" if fast else "span_reference"
        span, q = bench_segment.make_span(fast)
        rows = {}
        for k in range(40):
            qk = q + 0.01 * np.sin(np.arange(q.size) * (k + 1)).reshape(q.shape)
            _record(rows, span.solve(qk), True)
        for name, parts in rows.items():
            out[f"{label}/{name}"] = np.concatenate([p.ravel() for p in parts])
            out[f"{label}/{name}_sizes"] = np.array([p.size for p in parts])
    return out



def compare(saved: dict, now: dict) -> list[str]:
    """Names of the fields that differ (missing ones included), in the cases' order."""
    bad = []
    for key in list(saved) + [k for k in now if k not in saved]:
        if key not in saved or key not in now:
            bad.append(f"{key}: only in {'the saved run' if key in saved else 'this run'}")
        elif not np.array_equal(saved[key], now[key], equal_nan=True):
            a, b = saved[key], now[key]
            if a.shape != b.shape:
                bad.append(f"{key}: shape {a.shape} -> {b.shape}")
            else:
                scale = max(float(np.nanmax(np.abs(a))) if a.size else 0.0, 1e-300)
                diff = float(np.nanmax(np.abs(a - b)))
                bad.append(f"{key}: {int(np.sum(a != b))} of {a.size} values differ, max |change| {diff:.3g} "
                           f"({diff / scale:.3g} of the largest |value|)")
    return bad


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--save", metavar="FILE", help="capture and write the outputs (.npz)")
    g.add_argument("--compare", metavar="FILE", help="capture and compare with a saved run")
    ap.add_argument("--steps", type=bench_segment.positive_int, default=STEPS)
    a = ap.parse_args(argv)
    import exudyn_twt
    print(f"package: {Path(exudyn_twt.__file__).parent}")
    now = capture(a.steps)
    solves = {c[0]: now[f"{c[0]}/forces_sizes"].size for c in CASES}
    print("solves: " + ", ".join(f"{k} {v}" for k, v in solves.items()))
    if a.save:
        np.savez_compressed(a.save, **now)
        print(f"saved {len(now)} fields to {a.save}")
        return 0
    with np.load(a.compare) as f:
        saved = {k: f[k] for k in f.files}
    bad = compare(saved, now)
    if not bad:
        print(f"bitwise equal: all {len(saved)} fields of {a.compare}")
        return 0
    print(f"first differing field: {bad[0]}")
    for line in bad[1:]:
        print(f"  also: {line}")
    return 1


if __name__ == "__main__":
    sys.exit(main())
