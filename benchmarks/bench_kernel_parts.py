"""Where the time of one compiled segment solve goes (`_fast.solve_kernel`), block by block.

`bench_segment.py` times whole solves; this script times the compiled blocks one solve is
made of, each called directly with the inputs of one real warm solve (the bench_segment case
after 40 steps of rolling): the solve is captured and run once more, its work and output
arrays are read through the kernel's own views (`kernel_views`: solve_kernel's lines that
carve them, run in Python on the captured arrays), the converged nodes are evaluated again
(`_evaluate`) and condensed (`_condense`) so that every block's inputs are those of that
solve, then each block is repeated in a compiled loop:

- the evaluation (`_evaluate`) and its blocks: clearing the slot, string and wheel contact,
  kink springs, inertia (when the case has it), soil contact;
- the Newton matrix, its block LU and one solve (`_kband`, `_block_lu`, `_block_solve`);
- the condensation (`_condense`) and its stages: wheel forces, direct partials, the soil's
  context coefficients, the node partials, the wheels' partials, the right-hand sides, the LU
  and solve of the right-hand sides (their values restored before each solve), the scatter
  into du/dq and du/dqdot, and F_u du/dq into the Jacobian;
- the context, the node lengths with the kink springs, and the predictor.

The condensation's stages change its scratch arrays: the whole `_condense` runs once before
each stage is timed, so each stage starts from that solve's values. Times are thread CPU
time, the best of many repeats of the difference between R + 1 and 1 calls, divided by R
(the Python call into the loop cancels).

    python benchmarks/bench_kernel_parts.py                 # pitch 24 and band 150
    python benchmarks/bench_kernel_parts.py --case band --elements 600
"""
from __future__ import annotations

import argparse
import inspect
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_segment  # noqa: E402  (puts this checkout first on sys.path)
from exudyn_twt.element import _fast  # noqa: E402
import exudyn_twt.element.core.compiled as compiled  # noqa: E402

CLOCK = time.thread_time
_FALSE = np.bool_(False)


@njit
def _repeat(fn, args, R):
    for _ in range(R):
        fn(*args)


@njit
def _call(fn, args):
    """fn(*args) for a kernel without a Python entry (_fast's internal kernels: no_cpython_wrapper)."""
    return fn(*args)


@njit
def _newton_solve(D, U, Lo, U2, Lo2, kneg, use_kneg, bend, KF, nb, bw, P, du2):
    """The Newton matrix of `_newton_step`, its block LU and one solve."""
    ks = _fast._kband(D, U, Lo, U2, Lo2, kneg, use_kneg, bend, KF, nb)
    _fast._block_lu(KF, nb, bw, ks, np.bool_(False))
    for f in range(nb):
        du2[2 * f, 0] = P[f + 1, 0]
        du2[2 * f + 1, 0] = P[f + 1, 1]
    _fast._block_solve(KF, nb, bw, du2, np.int64(1))


@njit
def _condensed_solve(D, U, Lo, U2, Lo2, kneg, bend, K, nb, bw, R, R0, nact):
    """The condensation's LU of K and its solve with the right-hand sides R0 (copied into R)."""
    for i in range(R.shape[0]):
        for j in range(R.shape[1]):
            R[i, j] = R0[i, j]
    ks = _fast._kband(D, U, Lo, U2, Lo2, kneg, np.bool_(False), bend, K, nb)
    _fast._block_lu(K, nb, bw, ks, np.bool_(False))
    _fast._block_solve(K, nb, bw, R, nact)


@njit
def _lengths_and_kinks(d, dd, lbar, dlbar, bend, is_pitch, EI, pin, kb, dkb):
    _fast._node_lengths(d, dd, lbar, dlbar)
    _fast._kinks(lbar, dlbar, bend, is_pitch, EI, pin, kb, dkb)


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


_PARAMETERS = ("q", "qdot", "dt", "cst", "icst", "wheel", "terr", "gauss", "s0", "ma", "mb", "svals", "sfirst",
               "mode", "Y0", "bq", "bqd", "bnodes", "bSq", "bSqd", "same_top", "blabels", "inertia", "lab_c",
               "nodes_c", "vel_c", "jac", "wf", "wi", "of", "cap", "lat", "lout")


def kernel_views(args: list) -> dict:
    """The names solve_kernel gives its work and output arrays' views (slots, context, scratch,
    outputs, the Bekker constants), made by its own lines (its source from the sizes up to the
    context, without the size check), run in Python on the captured arguments: the views share
    the captured arrays' memory."""
    src = inspect.getsource(_fast.solve_kernel.py_func)
    start, end = "    N = q.shape[0]\n", "    # --- context (Sec. 1-2)"
    if start not in src or end not in src or list(inspect.signature(_fast.solve_kernel.py_func).parameters) != list(
            _PARAMETERS):
        raise RuntimeError("bench_kernel_parts: solve_kernel changed, cannot find its views (update kernel_views)")
    lines = src[src.index(start):src.index(end)].split("\n")
    check = next(i for i, line in enumerate(lines) if line.startswith("    if wf.size < nfl"))
    del lines[check:check + 2]                     # the size check and its return
    ns = dict(vars(_fast))
    ns.update(_slot=lambda *a: _call(_fast._slot, a), _take=lambda *a: _call(_fast._take, a))
    ns.update(zip(_PARAMETERS, args))
    exec(compile(textwrap.dedent("\n".join(lines)), "<solve_kernel's views>", "exec"), ns)
    return ns


class Blocks:
    """The block functions of one captured warm solve with their inputs (`kernel_views` of its
    work arrays, the converged nodes evaluated and condensed again)."""

    def __init__(self, args: list):
        (q, qdot, dt, cst, icst, wheel, terr, gauss, s0, ma, mb, svals, sfirst, mode, Y0, bq, bqd, bnodes, bSq,
         bSqd, same_top, blabels, inertia, lab_c, nodes_c, vel_c, jac, wf, wi, of, cap, lat, lout) = args
        self.args = args
        _fast.solve_kernel(*args)
        v = kernel_views(args)
        m, N = v["m"], v["N"]
        F, J, Dm, Yo, Co, Xq, Xd = (v[k] for k in ("F", "J", "Dm", "Yo", "Co", "Xq", "Xd"))
        (evA, YA, YB, cx, ce, d, dd, lbar, dlbar, kb, dkb, istiff, dstiff, yhat, dyhat, bscr, sm, bk, K, KF, du, dqs,
         cw, s, radii, kwheel) = (v[k] for k in ("evA", "YA", "YB", "cx", "ce", "d", "dd", "lbar", "dlbar", "kb",
                                                "dkb", "istiff", "dstiff", "yhat", "dyhat", "bscr", "sm", "bk", "K",
                                                "KF", "du", "dqs", "cw", "s", "radii", "kwheel"))
        YA[:] = Yo
        self.evaluate = (YA, evA, d, s, cx, dt, q, radii, kwheel, cst, icst, kb, inertia, istiff, yhat, terr, gauss,
                         svals, sfirst, lat, bk, bscr, sm, nodes_c)
        _call(_fast._evaluate, self.evaluate)
        (P, D, U, Lo, U2, Lo2, T, Tp, lam, unit, kneg, psi, grad, pe, pw, Fa, Fb, Ga, Gb, E, gforce, gi, gf,
         isc) = evA
        if not np.array_equal(T, v["To"]):          # the views are the kernel's: its tensions again
            raise RuntimeError("bench_kernel_parts: the re-evaluated tensions differ from the solve's")
        self.condense = (YA, evA, cx, ce, dt, s, d, dd, ma, mb, kb, dkb, inertia, istiff, dstiff, yhat, dyhat, radii,
                         cst, icst, jac, F, J, Dm, Co, Xq, Xd, cw, K, lat.size > 0)
        _call(_fast._condense, self.condense)
        dPdd, Pe, Pd, Pn, C4, Rf, cmap, cinv, Gf = cw
        bend = icst[_fast.I_BEND] != 0
        bw = 2 if bend else 1
        nb = m - 2
        npt = int(isc[2])
        n0, n1 = cx[_fast.X_N0], cx[_fast.X_N1]
        nq = 3 * N
        # the stages' own results that the next ones take (as _condense passes them on)
        has_mid = _call(_fast._direct_partials, (Tp, lam, unit, d, dd, ce, cst, pe, pw, Fa, Fb, Ga, Gb, isc[1], E,
                                                 dPdd, Pe, Pd, Pn, J, Dm))
        self.restore()
        anyd = np.bool_(npt > 0 and dt != 0.0)
        nact = _call(_fast._right_hand_sides, (Pe, Pd, pe, pw, Ga, Gb, isc[1], has_mid, anyd, nq, cmap, cinv, Rf))
        R0 = Rf[:2 * nb * nact].reshape((2 * nb, nact)).copy()      # the right-hand sides
        R = np.empty_like(R0)
        self.restore()
        Rs = Rf[:2 * nb * nact].reshape((2 * nb, nact))             # the solved columns (restored each time)
        self.stages = {
            "evaluation": [
                ("  clear the slot", _fast._clear_slot, (P, D, U, Lo, U2, Lo2, kneg, psi, grad, E, gforce, isc)),
                ("  string and wheel contact", _fast._string_and_contact,
                 (YA, d, q, radii, kwheel, cst, icst, gauss, P, D, U, Lo, T, Tp, lam, unit, kneg, pe, pw, Fa, Fb, Ga,
                  Gb, isc)),
            ],
            "condensation": [
                ("  wheel forces", _fast._wheel_forces, (P, kb, psi, pw, Fa, Fb, isc[1], n0, n1, radii, bend, F, Co)),
                ("  direct partials", _fast._direct_partials,
                 (Tp, lam, unit, d, dd, ce, cst, pe, pw, Fa, Fb, Ga, Gb, isc[1], E, dPdd, Pe, Pd, Pn, J, Dm)),
                ("  node partials (ends, kinks, inertia, lengths)", _fast._node_partials,
                 (YA, D, U, Lo, U2, Lo2, psi, grad, kb, dkb, dPdd, dd, ce, bend, icst[_fast.I_PITCH] != 0, inertia,
                  istiff, dstiff, yhat, dyhat, Pe)),
                ("  wheel partials", _fast._wheel_partials,
                 (P, Pe, Pd, Pn, psi, grad, kb, dkb, ce, n0, n1, radii, bend, J, Dm)),
                ("  right-hand sides", _fast._right_hand_sides,
                 (Pe, Pd, pe, pw, Ga, Gb, isc[1], has_mid, anyd, nq, cmap, cinv, Rf)),
                ("  LU and solve (right-hand sides copied in)", _condensed_solve,
                 (D, U, Lo, U2, Lo2, kneg, bend, K, nb, bw, R, R0, nact)),
                ("  du/dq scatter", _fast._scatter_sensitivities, (Rs, cmap, nact, nq, Xq, Xd)),
                ("  F_u du/dq", _fast._add_fu_x,
                 (D, U, Lo, U2, Lo2, grad, kb, pe, pw, Ga, Gb, isc[1], n0, n1, radii, bend, Rs, cmap, nact, Gf, J,
                  Dm)),
            ],
        }
        ev_stages = self.stages["evaluation"]
        if bend:
            ev_stages.append(("  kink springs", _fast._kink_springs,
                              (YA, cx, kb, P, D, U, Lo, U2, Lo2, psi, grad, bscr, sm)))
        if inertia:
            ev_stages.append(("  inertia", _fast._inertia_forces, (YA, istiff, yhat, P, D)))
        if icst[_fast.I_GROUND]:
            ev_stages.append(("  soil contact", _fast._soil_contact,
                              (YA, P, D, U, Lo, E, gforce, gi, gf, isc, m - 1, d, s, cx, dt, cst, icst, terr, gauss,
                               svals, sfirst, bk, sm, nodes_c, q, lat)))
        if npt:
            self.stages["condensation"].insert(2, ("  soil context coefficients", _fast._soil_coefficients,
                                                   (gi, gf, isc[2], s, d, ma, mb, cx[_fast.X_L], dt, ce, C4, Pe,
                                                    Pd, lat.size > 0)))
        du2 = du[:2 * nb].reshape((2 * nb, 1))
        self.newton = (D, U, Lo, U2, Lo2, kneg, np.bool_(isc[3] != 0), bend, KF, nb, bw, P, du2)
        self.context = (q, qdot, radii, cst, s0, ma, mb, cx, ce, s, d, dd)
        self.kinks = (d, dd, lbar, dlbar, bend, icst[_fast.I_PITCH] != 0, cst[_fast.C_EI], cst[_fast.C_PIN], kb, dkb)
        # the predictor writes slot B's nodes (slot A keeps the converged state)
        self.predict = ((q, qdot, cx, s, bq, bqd, bnodes, bSq, bSqd, same_top, blabels, YB, dqs, cmap, cinv)
                        if mode == 1 else None)

    def restore(self) -> None:
        """The converged slot and the condensation's scratch as the captured solve left them."""
        _call(_fast._evaluate, self.evaluate)
        _call(_fast._condense, self.condense)


def per_call(fn, args, R: int = 100, repeats: int = 120, before=None) -> float:
    """us per call of the compiled ``fn(*args)`` (best of ``repeats``)."""
    best1 = bestR = float("inf")
    _repeat(fn, args, 1)
    for _ in range(repeats):
        if before is not None:
            before()
        t0 = CLOCK()
        _repeat(fn, args, 1)
        t1 = CLOCK()
        _repeat(fn, args, R + 1)
        t2 = CLOCK()
        best1, bestR = min(best1, t1 - t0), min(bestR, t2 - t1)
    return 1e6 * (bestR - best1) / R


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
    ap.add_argument("--repeats", type=bench_segment.positive_int, default=120, help="best of this many (default 120)")
    a = ap.parse_args(argv)
    cases = [("pitch", 24), ("band", 150)] if a.case == "both" else [(a.case, a.elements or (24 if a.case == "pitch"
                                                                                             else 150))]
    print("compiling the timing loops (a few seconds a block on a cold start) ...", flush=True)
    for kind, n in cases:
        pitch = 0.16 if kind == "pitch" else None
        args, out = captured_arguments(pitch, n)
        status, iters, res, npt = out[:4]
        b = Blocks(args)
        rep = a.repeats
        print(f"\n{kind} {n}: {args[8].size} nodes, {npt} ground points, {iters} Newton iterations in the "
              f"captured solve (status {status}, residual {res:.1e})")
        print(f"  {'whole kernel call (as captured)':48s} {whole_call(args):8.2f} us")
        print(f"  {'evaluation':48s} {per_call(_fast._evaluate, b.evaluate, repeats=rep):8.2f} us")
        for label, fn, fargs in b.stages["evaluation"]:
            print(f"  {label:48s} {per_call(fn, fargs, repeats=rep, before=b.restore):8.2f} us")
        b.restore()
        print(f"  {'Newton matrix + block LU + solve':48s} {per_call(_newton_solve, b.newton, repeats=rep):8.2f} us")
        b.restore()
        print(f"  {'condensation':48s} {per_call(_fast._condense, b.condense, repeats=rep):8.2f} us")
        for label, fn, fargs in b.stages["condensation"]:
            print(f"  {label:48s} {per_call(fn, fargs, repeats=rep, before=b.restore):8.2f} us")
        print(f"  {'context':48s} {per_call(_fast._context, b.context, repeats=rep):8.2f} us")
        print(f"  {'node lengths + kink springs':48s} {per_call(_lengths_and_kinks, b.kinks, repeats=rep):8.2f} us")
        if b.predict is not None:
            print(f"  {'predictor':48s} {per_call(_fast._predict, b.predict, repeats=rep):8.2f} us")


if __name__ == "__main__":
    main()
