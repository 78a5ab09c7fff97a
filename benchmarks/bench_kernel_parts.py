"""Where the time of one compiled segment solve goes (`_fast.solve_kernel`), phase by phase.

`bench_segment.py` times whole solves; this script splits one warm solve of its cases
into the kernel's phases, to show what a speed-up has to attack. It captures the
arguments of one real warm solve (the bench_segment case after 40 steps of rolling),
then times, in a fresh compiled copy of the kernel that stops after a chosen phase or
repeats it (``which``):

- call and setup: the numba dispatch of the ~30 arguments, the work-array views, the
  context, the kink springs, the predictor and one evaluation (``which`` = 6);
- one evaluation (`_fast._evaluate`: string, wheel contact, kink springs, soil
  quadrature), and the same with the soil, the kink springs and the wheel contact left
  out one after the other (their cost is the difference);
- the Newton matrix, its block LU and one solve (`_kband`, `_block_lu`, `_block_solve`);
- the condensation (`_fast._condense`), cut after each of its stages: the direct partials,
  the soil's context coefficients (per ground point), the right-hand sides, the LU and the
  solve with the non-zero right-hand sides, the scatter into du/dq and du/dqdot, and
  F_u du/dq into the Jacobian;
- the context and the predictor alone.

A variant is compiled from the kernel's own source with one line changed (a phase cut
off by an early return, a block skipped), so the copies measure exactly the shipped code
up to that point; they are not part of the package and are compiled here (about a minute
per variant group on a cold start). Times are thread CPU time, the best of many repeats:
the difference between R + 1 and 1 calls of a phase, divided by R.

    python benchmarks/bench_kernel_parts.py                 # pitch 24 and band 150
    python benchmarks/bench_kernel_parts.py --case band --elements 600
"""
from __future__ import annotations

import argparse
import inspect
import sys
import time
import types
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_segment  # noqa: E402
from exudyn_twt import _fast  # noqa: E402
import exudyn_twt.core.compiled as compiled  # noqa: E402

CLOCK = time.thread_time
# the phases the copied kernel can repeat (``which``), inserted before its Newton loop
_PHASES = '''    if which == 1:
        for r in range(R):
            _evaluate(YA, evA, d, s, cx, dt, q, radii, kwheel, cst, icst, kb, inertia, istiff, yhat, terr, gauss,
                      svals, sfirst, bk, bscr, sm)
        return 0, 0, 0.0, 0, 0.0, -1
    if which == 2:
        du2 = du[:2 * nb].reshape((2 * nb, 1))
        for r in range(R):
            ks = _kband(evA[1], evA[2], evA[3], evA[4], evA[5], evA[10], evA[23][3] != 0, bend, KF, nb)
            _block_lu(KF, nb, bw, ks)
            for f in range(nb):
                du2[2 * f, 0] = evA[0][f + 1, 0]
                du2[2 * f + 1, 0] = evA[0][f + 1, 1]
            _block_solve(KF, nb, bw, du2, 1)
        return 0, 0, 0.0, 0, 0.0, -1
    if which == 3:
        for r in range(R):
            _condense(YA, evA, cx, ce, dt, s, d, dd, ma, mb, kb, dkb, inertia, istiff, dstiff, yhat, dyhat, radii,
                      cst, icst, jac, F, J, Dm, Co, Xq, Xd, cw, K)
        return 0, 0, 0.0, 0, 0.0, -1
    if which == 4:
        for r in range(R):
            _context(q, qdot, radii, cst, s0, ma, mb, cx, ce, s, d, dd)
            _node_lengths(d, dd, lbar, dlbar)
            _kinks(lbar, dlbar, bend, icst[I_PITCH] != 0, cst[C_EI], cst[C_PIN], kb, dkb)
        return 0, 0, 0.0, 0, 0.0, -1
    if which == 5 and mode == 1:
        for r in range(R):
            _predict(q, qdot, cx, s, bq, bqd, bnodes, bSq, bSqd, same_top, blabels, YA, dqs, cmap, cinv)
        return 0, 0, 0.0, 0, 0.0, -1
    if which == 6:
        return 0, 0, 0.0, 0, 0.0, -1
'''
_BEFORE_NEWTON = "    it = 0\n    mu = 0.0\n"

# one-line edits of _evaluate and _condense (a block skipped or a stage cut off)
_EVALUATE_CUTS = {
    "evaluation": [],
    "  without the soil": [("    if not icst[I_GROUND]:\n        return", "    return")],
    "  ... and the kink springs": [("    if not icst[I_GROUND]:\n        return", "    return"),
                                   ("    if icst[I_BEND]:\n        tx = cx[X_T0]", "    if False:\n        tx = cx[X_T0]")],
    "  ... and the wheel contact": [("    if not icst[I_GROUND]:\n        return", "    return"),
                                    ("    if icst[I_BEND]:\n        tx = cx[X_T0]", "    if False:\n        tx = cx[X_T0]"),
                                    ("        for w in range(N):\n            mg = radii[w]",
                                     "        for w in range(0):\n            mg = radii[w]")],
}
_CONDENSE_CUTS = {
    "condensation": [],
    "  up to the direct partials": [("    anyd = False\n    if npt:", "    return OK\n    anyd = False\n    if npt:")],
    "  ... + soil coefficients": [("    # --- right-hand sides: the non-zero columns",
                                   "    return OK\n    # --- right-hand sides: the non-zero columns")],
    "  ... + right-hand sides": [("    kscale = _kband(D, U, Lo, U2, Lo2, kneg, False, bend, K, nb)\n", "    return OK\n")],
    "  ... + LU and solve": [("    for row in range(nf):\n        for col in range(nq):\n            Xq[row, col] = 0.0",
                              "    return OK\n    for row in range(nf):\n        for col in range(nq):\n"
                              "            Xq[row, col] = 0.0")],
    "  ... + du/dq scatter": [("    G = Gf[:nq * nact].reshape((nq, nact))",
                               "    return OK\n    G = Gf[:nq * nact].reshape((nq, nact))")],
}


def _source(fn, edits=()) -> str:
    src = inspect.getsource(fn.py_func)
    src = "\n".join(line for line in src.splitlines() if not line.startswith("@njit"))
    for old, new in edits:
        if old not in src:
            raise RuntimeError(f"bench_kernel_parts: the kernel changed, cannot find {old!r}")
        src = src.replace(old, new)
    return src


def _compiled(name: str, src: str, namespace: dict):
    ns = dict(namespace)
    exec(compile(src, f"<bench copy of {name}>", "exec"), ns)
    return ns[name]


def kernel_copy(evaluate_edits=(), condense_edits=()):
    """A compiled copy of solve_kernel with the phase switch (``which``, ``R``) and, if
    given, edited copies of _evaluate and _condense."""
    base = dict(vars(_fast))
    ns = dict(base)
    if evaluate_edits:
        ns["_evaluate"] = _fast.njit(error_model="numpy", fastmath=_fast._CONTRACT)(
            _compiled("_evaluate", _source(_fast._evaluate, evaluate_edits), base))
    if condense_edits:
        ns["_condense"] = _fast.njit(error_model="numpy", fastmath=_fast._CONTRACT)(
            _compiled("_condense", _source(_fast._condense, condense_edits), base))
    src = _source(_fast.solve_kernel).replace("jac, wf, wi, of, cap):", "jac, wf, wi, of, cap, which, R):", 1)
    if _BEFORE_NEWTON not in src:
        raise RuntimeError("bench_kernel_parts: the kernel changed, cannot find the Newton loop")
    src = src.replace(_BEFORE_NEWTON, _PHASES + _BEFORE_NEWTON, 1)
    fn = _compiled("solve_kernel", src, ns)
    return _fast.njit(error_model="numpy")(types.FunctionType(fn.__code__, ns))


def captured_arguments(pitch, elements: int) -> tuple[list, tuple]:
    """The arguments (inputs copied) and result of the kernel call of one warm solve."""
    seg, q = bench_segment.make(pitch, elements)
    calls = {}
    kernel = _fast.solve_kernel

    def spy(*args):
        out = kernel(*args)
        calls["args"], calls["out"] = args, out
        return out

    compiled._fast.solve_kernel = spy
    try:
        qd = np.zeros_like(q)
        qd[:, 0] = 5.0
        qd[:, 2] = -5.0 / (bench_segment.RADIUS * 0.998)
        seg.commit(seg.solve(q))
        for _ in range(40):
            q = q + qd * 1e-3
            seg.commit(seg.solve(q, qd, 1e-3))
        q = q + qd * 1e-3
        seg.solve(q, qd, 1e-3)
    finally:
        compiled._fast.solve_kernel = kernel
    args = list(calls["args"])
    work = {27, 28, 29}               # wf, wi, out: scratch and outputs, shared on purpose
    args = [a.copy() if isinstance(a, np.ndarray) and i not in work else a for i, a in enumerate(args)]
    return args, calls["out"]


def per_call(kern, args, which: int, R: int = 20, repeats: int = 120) -> float:
    """us per repetition of phase ``which`` (best of ``repeats``); which 6: one call."""
    best1 = bestR = float("inf")
    for _ in range(repeats):
        t0 = CLOCK()
        kern(*args, which, 1)
        t1 = CLOCK()
        if which != 6:
            kern(*args, which, R + 1)
        t2 = CLOCK()
        best1, bestR = min(best1, t1 - t0), min(bestR, t2 - t1)
    return 1e6 * (best1 if which == 6 else (bestR - best1) / R)


def whole_call(args, repeats: int = 200) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = CLOCK()
        _fast.solve_kernel(*args)
        best = min(best, CLOCK() - t0)
    return 1e6 * best


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", choices=("pitch", "band", "both"), default="both")
    ap.add_argument("--elements", type=int, default=None, help="band elements (default 150) or pitch count (24)")
    a = ap.parse_args(argv)
    cases = [("pitch", 24), ("band", 150)] if a.case == "both" else [(a.case, a.elements or (24 if a.case == "pitch"
                                                                                             else 150))]
    print("compiling the kernel copies (about a minute per group on a cold start) ...", flush=True)
    base = kernel_copy()
    evaluations = {k: kernel_copy(evaluate_edits=e) for k, e in _EVALUATE_CUTS.items() if e}
    condensations = {k: kernel_copy(condense_edits=e) for k, e in _CONDENSE_CUTS.items() if e}
    for kind, n in cases:
        pitch = 0.16 if kind == "pitch" else None
        args, out = captured_arguments(pitch, n)
        status, iters, res, npt = out[:4]
        print(f"\n{kind} {n}: {args[8].size} nodes, {npt} ground points, {iters} Newton iterations in the "
              f"captured solve (status {status}, residual {res:.1e})")
        print(f"  {'whole kernel call (as captured)':48s} {whole_call(args):8.2f} us")
        print(f"  {'call, setup, context, predictor + 1 evaluation':48s} {per_call(base, args, 6):8.2f} us")
        print(f"  {'evaluation':48s} {per_call(base, args, 1):8.2f} us")
        for k, kern in evaluations.items():
            print(f"  {k:48s} {per_call(kern, args, 1):8.2f} us")
        print(f"  {'Newton matrix + block LU + solve':48s} {per_call(base, args, 2):8.2f} us")
        print(f"  {'condensation':48s} {per_call(base, args, 3):8.2f} us")
        for k, kern in condensations.items():
            print(f"  {k:48s} {per_call(kern, args, 3):8.2f} us")
        print(f"  {'context + kink springs':48s} {per_call(base, args, 4):8.2f} us")
        print(f"  {'predictor':48s} {per_call(base, args, 5):8.2f} us")


if __name__ == "__main__":
    main()
