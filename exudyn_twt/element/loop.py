"""A track loop: several track pieces (ground segment, free spans) as one force element.

Each piece (a `TrackSegment` or `TrackSpan`) acts on its own wheels; a `TrackLoop` acts on
the union of them and sums the pieces' forces, Jacobians and damping matrices into the
union's coordinates. Registered in Exudyn as one `ObjectGenericODE2`, the whole loop costs
one force and one Jacobian callback per Newton iteration instead of one per piece (the
M1A1 loop has six pieces). Physics core: no Exudyn import.

Cost (the loop is called three times per time step of the vehicle run): the free spans'
closed-form solves go straight to their compiled kernel (checked at construction to give
bit-identical forces, Jacobian and tension to `TrackSpan.solve`, else `TrackSpan.solve` is
used), their full `SegmentSolution` is built only if somebody reads it
(``LoopSolution.pieces``), and the union Jacobian and damping are summed only when they
are read (Exudyn asks for the Jacobian once per step with modified Newton).
"""
from __future__ import annotations

import math
import operator
import time as _time
from collections.abc import Sequence as _SequenceABC
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np
from numba import njit

from exudyn_twt.element._fast import span_kernel
from exudyn_twt.element.core.records import LateralForces
from exudyn_twt.element.core.segment import lateral_velocity_array
from exudyn_twt.element.segment import TrackSolveError, TrackSpan

__all__ = ["TrackLoop", "LoopSolution", "PieceStats"]

_perf = _time.perf_counter


def prepared_solve(piece: Any) -> Callable | None:
    """The pre-validated entry ``piece._solve_prepared(q, qdot, dt, jacobian)`` of a piece whose
    ``solve`` is the one that entry stands for (`TrackSegment`, `TrackLoop`), else None: a
    subclass that overrides ``solve`` keeps it. A ``solve`` set on the instance (a wrapper, a
    test's counter) is looked for at each call (``"solve" in piece.__dict__``), not here.

    The entry takes q, qdot as float64 C-contiguous (n, 3) arrays the piece may keep, dt as a
    finite float >= 0 [s] and jacobian as a bool, and gives bitwise the solution of ``solve``.
    """
    cls = type(piece)
    for klass in cls.__mro__:
        if "_solve_prepared" in klass.__dict__:
            if klass.__dict__.get("solve") is not getattr(cls, "solve", None):
                return None
            return getattr(piece, "_solve_prepared")
    return None


def _prepared_inputs(dt: Any, jacobian: Any) -> bool:
    """Whether ``dt`` and ``jacobian`` are what a pre-validated entry takes (a finite float >=
    0, a bool); else the pieces' own ``solve`` checks (and refuses) them."""
    return type(dt) is float and 0.0 <= dt < math.inf and type(jacobian) is bool


@dataclass
class PieceStats:
    """Calls of one piece inside a loop: solves and the wall time inside them [s]."""

    solves: int = 0
    solve_time: float = 0.0


class _CompiledSpan:
    """The compiled closed-form solve of one `TrackSpan` (no Python solution object).

    ``out`` of the kernel: F (2, 3) [0:6], J (6, 6) [6:42], tension [84]; the layout is
    checked against `TrackSpan.solve` once (`compiled_span`), bit for bit.
    """

    __slots__ = ("kernel", "args", "ok")

    def __init__(self, kernel, args, ok):
        self.kernel, self.args, self.ok = kernel, args, ok


def compiled_span(piece: Any) -> _CompiledSpan | None:
    """The compiled path of a `TrackSpan` if it reproduces ``piece.solve`` exactly, else None.

    Checked at the span's reference state and at two displaced states: forces, Jacobian,
    damping (zero) and tension must be bit-identical to those of ``piece.solve``.
    """
    if type(piece) is not TrackSpan or not getattr(piece, "fast", False):
        return None
    try:
        from exudyn_twt.element import _fast
        kernel, ok = _fast.span_kernel, _fast.OK
        q0 = np.array(piece.q_ref, dtype=float)
        piece.solve(q0.copy())                     # sets up the span's kernel arguments
        args = piece.__dict__.get("_span_args")
        if args is None:
            return None
        for dq in (np.zeros((2, 3)), np.array([[0.01, -0.004, 0.02], [-0.003, 0.006, -0.015]]),
                   np.array([[-0.02, 0.01, -0.05], [0.015, -0.02, 0.04]])):
            q = q0 + dq
            ref = piece.solve(q.copy())
            status, out = kernel(q, *args)
            if (status != ok or not np.array_equal(out[0:6], ref.forces.ravel())
                    or not np.array_equal(out[6:42], ref.jacobian.ravel())
                    or np.any(ref.damping) or not np.array_equal(out[84:85], ref.tension)):
                return None
    except Exception:  # noqa: BLE001 - any mismatch: use TrackSpan.solve
        return None
    return _CompiledSpan(kernel, args, ok)


@njit(cache=True, error_model="numpy")
def _spans_forces(q, dofs, radii, pars, forces, raw):
    """All compiled spans of a loop in one call: ``raw[s]`` = `_fast.span_kernel`'s output
    for span s at the union coordinates ``q[dofs[s]]``, its forces added to
    ``forces[dofs[s]]``. Returns -1, or the first span whose kernel refused the state."""
    qs = np.empty((2, 3))
    for s in range(dofs.shape[0]):
        for j in range(6):
            qs[j // 3, j % 3] = q[dofs[s, j]]
        status, out = span_kernel(qs, radii[s], pars[s, 0], pars[s, 1], pars[s, 2], pars[s, 3],
                                  pars[s, 4], pars[s, 5], pars[s, 6], pars[s, 7])
        if status != 0:
            return s
        raw[s, :] = out
        for j in range(6):
            forces[dofs[s, j]] += out[j]
    return -1


@njit(cache=True, error_model="numpy")
def _assemble_blocks(J, D, off, Jp, Dp, raw, dofs):
    """Add one piece's (n x n) Jacobian and damping at rows/columns ``off`` .. ``off + n`` and
    the compiled spans' Jacobians (``raw[s, 6:42]``) at ``dofs[s]`` into J and D, in this
    order (the order of `TrackLoop._assemble`)."""
    n = Jp.shape[0]
    for i in range(n):
        for j in range(n):
            J[off + i, off + j] += Jp[i, j]
            D[off + i, off + j] += Dp[i, j]
    for s in range(raw.shape[0]):
        for i in range(6):
            for j in range(6):
                J[dofs[s, i], dofs[s, j]] += raw[s, 6 + 6 * i + j]


class _SpanGroup:
    """The loop's compiled spans, solved together by one compiled call (`_spans_forces`).

    ``rows[k]`` is the row of piece k in the group's outputs. Built only if the group call
    reproduces each span's `TrackSpan.solve` bit for bit at three states.
    """

    def __init__(self, kernel, pieces: list, members: list[int], dofs: np.ndarray, radii: np.ndarray,
                 pars: np.ndarray):
        self.kernel = kernel
        self.pieces = pieces                 # the span objects (replacing one disables the group)
        self.members = members               # their piece indices in the loop
        self.rows = {k: i for i, k in enumerate(members)}
        self.dofs, self.radii, self.pars = dofs, radii, pars
        self._pairs = tuple(zip(members, pieces))
        self.size = len(members)
        self.pending_solves = 0              # group calls not yet in the members' PieceStats
        self.pending_time = 0.0

    def intact(self, loop_pieces: list) -> bool:
        for k, p in self._pairs:
            if loop_pieces[k][0] is not p:
                return False
        return True


def _span_group(loop: "TrackLoop", compiled: list) -> _SpanGroup | None:
    """The compiled span group of ``loop`` (spans with a checked compiled path), or None."""
    members = [k for k, c in enumerate(compiled) if c is not None]
    if not members:
        return None
    try:
        radii = np.array([np.asarray(compiled[k].args[0], dtype=float).reshape(2) for k in members])
        pars = np.array([[float(a) for a in compiled[k].args[1:]] for k in members])
        if pars.shape[1] != 8:
            return None
        dofs = np.array([(3 * loop.pieces[k][1][:, None] + np.arange(3)[None, :]).ravel() for k in members],
                        dtype=np.int64)
        group = _SpanGroup(_spans_forces, [loop.pieces[k][0] for k in members], members, dofs, radii,
                           pars)
        # the group call must give each span's own solve exactly, at three loop states
        rng = np.random.default_rng(7)
        q0 = np.zeros(3 * loop.n_wheels)
        for k in members:
            p, idx = loop.pieces[k]
            for i, w in enumerate(idx):
                q0[3 * w:3 * w + 3] = p.q_ref[i]
        for scale in (0.0, 0.005, 0.02):
            q = q0 + scale * rng.standard_normal(q0.size)
            f = np.zeros(q.size)
            raw = np.empty((len(members), 93))
            if group.kernel(q, dofs, radii, pars, f, raw) != -1:
                if scale == 0.0:
                    return None
                continue                    # a displaced state without a tangent: not a test
            expect = np.zeros(q.size)
            for i, k in enumerate(members):
                p, idx = loop.pieces[k]
                ref = p.solve(q.reshape(-1, 3)[idx].copy())
                if (not np.array_equal(raw[i, 0:6], ref.forces.ravel())
                        or not np.array_equal(raw[i, 6:42], ref.jacobian.ravel())
                        or not np.array_equal(raw[i, 84:85], ref.tension)):
                    return None
                expect[dofs[i]] += ref.forces.ravel()
            if not np.array_equal(f, expect):
                return None
    except Exception:  # noqa: BLE001 - numba or a changed span kernel: solve the spans one by one
        return None
    return group


class _Pieces(_SequenceABC):
    """The pieces' solutions of a `LoopSolution`; a compiled span's is built on first read
    (``piece.solve`` at the same state: the same numbers)."""

    __slots__ = ("_items", "_loop", "_q", "_qdot", "_dt")

    def __init__(self, items: list, loop: "TrackLoop", q: np.ndarray, qdot: np.ndarray, dt: float):
        self._items = items
        self._loop, self._q, self._qdot, self._dt = loop, q, qdot, dt

    def __len__(self) -> int:
        return len(self._items)

    def __getitem__(self, k):
        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(len(self._items)))]
        s = self._items[k]
        if s is None:
            piece, idx = self._loop.pieces[k]
            s = self._items[k] = piece.solve(self._q[idx], self._qdot[idx], self._dt)
        return s


class LoopSolution:
    """Result of `TrackLoop.solve`: union forces (U, 3), Jacobian and damping (3U, 3U)
    (summed on first read), the pieces' own solutions in ``pieces``, and the worst internal
    status over the pieces.

    ``nodes``, ``s``, ``length``, ``tension``, ``ground_force``, ``ground`` and
    ``wheel_contact_forces`` are those of the first piece (the ground segment), so that a
    recorder of the loop records the ground segment's track shape and pressure.
    """

    __slots__ = ("forces", "flat_forces", "converged", "iterations", "residual", "pieces", "_loop", "_raws",
                 "_group_raw", "_group_rows", "_jacobian", "_damping", "_has_jacobian", "lateral")

    def __init__(self, loop: "TrackLoop", flat_forces: np.ndarray, pieces: _Pieces, group_raw: np.ndarray | None,
                 group_rows: dict, converged: bool, iterations: int, residual: float, has_jacobian: bool):
        self._loop = loop
        self.flat_forces = flat_forces
        self.forces = flat_forces.reshape(loop.n_wheels, 3)
        self.pieces = pieces
        self._group_raw = group_raw          # the compiled spans' kernel outputs (rows: group_rows)
        self._group_rows = group_rows        # piece index -> its row in group_raw
        self._raws = None
        self.converged = converged
        self.iterations = iterations
        self.residual = residual
        self._has_jacobian = has_jacobian
        self._jacobian = self._damping = None
        self.lateral = None     # a UnionLateral with lateral_velocity (a track side of a 3D vehicle)

    @property
    def _raw(self) -> list:
        """Per piece: its row of the compiled spans' output (`_spans_forces`), or None (a piece
        solved by its own ``solve``)."""
        if self._raws is None:
            raws = [None] * len(self.pieces._items)
            gr = self._group_raw
            for k, i in self._group_rows.items():
                raws[k] = gr[i]
            self._raws = raws
        return self._raws

    def __getattr__(self, name: str) -> Any:
        if name in ("nodes", "s", "length", "tension", "ground_force", "ground", "wheel_contact_forces",
                    "weight_force"):
            return getattr(self.pieces[0], name)
        raise AttributeError(name)

    @property
    def jacobian(self) -> np.ndarray | None:
        """dF/dq of the union (3U, 3U) [N/m, N, N m/rad ...]; None if solved without it."""
        if self._jacobian is None and self._has_jacobian:
            self._jacobian, self._damping = self._loop._assemble(self)
        return self._jacobian

    @property
    def damping(self) -> np.ndarray | None:
        """dF/dqdot of the union (3U, 3U); None if solved without the Jacobian."""
        if self._jacobian is None and self._has_jacobian:
            self._jacobian, self._damping = self._loop._assemble(self)
        return self._damping

    def tension_range(self) -> tuple[float, float]:
        """(min, max) element tension over all pieces [N] (without building span solutions)."""
        lo, hi = np.inf, -np.inf
        for k, raw in enumerate(self._raw):
            if raw is not None:
                t = float(raw[84])
                lo, hi = min(lo, t), max(hi, t)
            else:
                ten = self.pieces[k].tension
                if np.size(ten):
                    lo, hi = min(lo, float(np.min(ten))), max(hi, float(np.max(ten)))
        return lo, hi


class TrackLoop:
    """Track pieces acting together on the union of their wheels.

    Parameters
    ----------
    pieces : sequence of (piece, wheel indices) or (piece, wheel indices, name)
        Each piece has ``n_wheels``, ``solve(q, qdot, dt, jacobian)`` and ``commit(sol)``;
        its wheel indices (length ``piece.n_wheels``, in the piece's order) point into the
        loop's wheel list 0 .. n_wheels - 1, which they must cover. The name (default: the
        piece's ``name``) prefixes its errors.
    name : str
        Name used in error messages.

    Notes
    -----
    A `TrackSpan` (closed form, no history: its ``commit`` only checks where the solution
    came from) is solved by its compiled kernel directly when that reproduces
    ``TrackSpan.solve`` bit for bit (:func:`compiled_span`); it is then not committed.
    Replacing ``loop.pieces[k]`` later is honoured (the replacement's ``solve`` is called).
    """

    def __init__(self, pieces: Sequence[tuple[Any, Sequence[int]]], name: str = "track loop"):
        self.pieces = []
        self.piece_names = []
        self.name = str(name)
        used: set[int] = set()
        for k, entry in enumerate(pieces):
            piece, idx = entry[0], entry[1]
            self.piece_names.append(str(entry[2]) if len(entry) > 2 else str(getattr(piece, "name", f"piece {k}")))
            idx = [int(i) for i in idx]
            if len(idx) != piece.n_wheels:
                raise ValueError(f"{self.name}: piece {k} ({getattr(piece, 'name', piece)!r}) has "
                                 f"{piece.n_wheels} wheels but {len(idx)} indices were given")
            if min(idx) < 0 or len(set(idx)) != len(idx):
                raise ValueError(f"{self.name}: piece {k} wheel indices {idx} must be distinct and >= 0")
            used.update(idx)
            self.pieces.append((piece, np.asarray(idx, dtype=np.int64)))
        if not self.pieces:
            raise ValueError(f"{self.name}: a loop needs at least one piece")
        self.n_wheels = max(used) + 1
        if used != set(range(self.n_wheels)):
            missing = sorted(set(range(self.n_wheels)) - used)
            raise ValueError(f"{self.name}: wheel indices {missing} belong to no piece")
        self._stats = [PieceStats() for _ in self.pieces]
        # how each piece's rows/columns land in the union's (X, Z, phi) vector: slices where
        # its wheels are consecutive (the ground segment), else flat index arrays (a span)
        nq = 3 * self.n_wheels
        self._rows = []
        self._blocks = []
        for _, idx in self.pieces:
            dofs = (3 * idx[:, None] + np.arange(3)[None, :]).ravel()
            if np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
                sl = slice(int(3 * idx[0]), int(3 * idx[0] + dofs.size))
                self._rows.append((sl, slice(int(idx[0]), int(idx[0] + idx.size))))
                self._blocks.append((sl, sl))
            else:
                self._rows.append((dofs, idx))
                self._blocks.append((dofs[:, None] * nq + dofs[None, :]).ravel())
        self._group = _span_group(self, [compiled_span(p) for p, _ in self.pieces])
        self._plan: _CallPlan | None = None

    @property
    def stats(self) -> list[PieceStats]:
        """Per piece: solves and the wall time inside them [s] (the compiled spans share
        their group call's time equally)."""
        grp = self._group
        if grp is not None and grp.pending_solves:
            share = grp.pending_time / len(grp.members)
            for k in grp.members:
                st = self._stats[k]
                st.solves += grp.pending_solves
                st.solve_time += share
            grp.pending_solves, grp.pending_time = 0, 0.0
        return self._stats

    def solve(self, q: Any, qdot: Any = None, dt: float = 0.0, jacobian: bool = True,
              lateral_velocity: Any = None) -> LoopSolution:
        """Solve every piece at its wheels' states and sum the results.

        Parameters
        ----------
        q, qdot : array_like, shape (n_wheels, 3)
            Wheel states and velocities of the union [m, m, rad] and [m/s, m/s, rad/s].
        dt : float
            Step size passed to each piece [s].
        jacobian : bool
            Also the summed Jacobian and damping matrix (assembled when first read).
        lateral_velocity : array_like, shape (n_wheels,), optional
            The wheels' velocities across the track's plane [m/s] (a track side of a 3D
            vehicle): passed to the pieces with lateral shear (`TrackSegment`), whose lateral
            outputs the solution sums over the union (`LoopSolution.lateral_forces` ...).
        """
        nw = self.n_wheels
        # own copies: a piece may keep its trial state (warm start) beyond this call
        q = np.array(q, dtype=float)
        q.shape = (nw, 3)
        if qdot is None:
            qdot = np.zeros_like(q)
        else:
            qdot = np.array(qdot, dtype=float)
            qdot.shape = (nw, 3)
        if lateral_velocity is not None:
            lateral_velocity = lateral_velocity_array(self.name, lateral_velocity, nw)
        return self._solve(q, qdot, dt, jacobian, _prepared_inputs(dt, jacobian), lateral_velocity)

    def _solve_prepared(self, q: np.ndarray, qdot: np.ndarray, dt: float, jacobian: bool,
                        lateral_velocity: np.ndarray | None = None) -> LoopSolution:
        """`solve` for a caller that prepared its inputs (the Exudyn adapter): q, qdot float64
        C-contiguous (n_wheels, 3) arrays [m, m, rad], [m/s, m/s, rad/s] that the loop and its
        pieces may keep, dt a finite float >= 0 [s], jacobian a bool, lateral_velocity None or a
        float64 (n_wheels,) array [m/s]. No copies; the pieces' pre-validated entries are called
        where they have one (`prepared_solve`). Bitwise the solution of ``solve(q, qdot, dt,
        jacobian, lateral_velocity)``."""
        return self._solve(q, qdot, dt, jacobian, True, lateral_velocity)

    def _call_plan(self) -> "_CallPlan":
        """The per-call plan of `_solve` (rebuilt when an entry of ``pieces`` or the span group was
        replaced)."""
        plan = self.__dict__.get("_plan")
        pieces = self.pieces
        if (plan is None or plan.group_of is not self._group or len(pieces) != len(plan.entries)
                or not all(map(operator.is_, pieces, plan.entries))):
            plan = self._plan = _CallPlan(self)
        return plan

    def _solve(self, q: np.ndarray, qdot: np.ndarray, dt: float, jacobian: bool, prepared: bool,
               lateral: np.ndarray | None = None) -> LoopSolution:
        """Both entries' solve on the loop's own (n_wheels, 3) float arrays q, qdot; ``prepared``:
        dt and jacobian are of the pre-validated entries' types (`_prepared_inputs`)."""
        plan = self._call_plan()
        forces = np.zeros(3 * self.n_wheels)
        items: list = [None] * plan.n
        done: dict = plan.no_rows
        group_raw = None
        grp = plan.group
        if grp is not None:
            raw = np.empty((grp.size, 93))
            t0 = _perf()
            bad = grp.kernel(q.reshape(-1), grp.dofs, grp.radii, grp.pars, forces, raw)
            if bad == -1:
                grp.pending_solves += 1          # added to the members' stats when read
                grp.pending_time += _perf() - t0
                done = grp.rows
                group_raw = raw
            else:
                forces[:] = 0.0     # one by one below: the refusing span's solve names the error
        converged, iterations, residual = True, 0, 0.0
        for k, piece, pdict, entry, rows, wheels, st, name in plan.calls:
            if k in done:
                continue
            t0 = _perf()
            extra = {} if lateral is None or k not in plan.lateral else {"lateral_velocity": lateral[wheels]}
            try:
                if prepared and entry is not None and "solve" not in pdict:
                    s = entry(q[wheels], qdot[wheels], dt, jacobian, **extra)
                else:
                    s = piece.solve(q[wheels], qdot[wheels], dt, jacobian=jacobian, **extra)
            except TrackSolveError as exc:
                raise TrackSolveError(f"{name}: {exc}", residual=exc.residual, iterations=exc.iterations,
                                      worst_node=exc.worst_node) from exc
            finally:
                st.solve_time += _perf() - t0
            st.solves += 1
            items[k] = s
            forces[rows] += s.forces.ravel()
            if not s.converged:
                converged = False
            if s.iterations > iterations:
                iterations = int(s.iterations)
            if s.residual > residual:
                residual = float(s.residual)
        sol = LoopSolution(self, forces, _Pieces(items, self, q, qdot, dt), group_raw, done, converged, iterations,
                           residual, bool(jacobian))
        if lateral is not None:
            sol.lateral = _union_lateral(self, plan, items, lateral)
        return sol

    def _assemble(self, sol: LoopSolution) -> tuple[np.ndarray, np.ndarray]:
        """The union Jacobian and damping matrix of ``sol`` (sum of the pieces' blocks)."""
        nq = 3 * self.n_wheels
        J = np.zeros((nq, nq))
        D = np.zeros((nq, nq))
        items = sol.pieces._items
        gr = sol._group_raw
        if gr is not None and gr.shape[0] == len(items) - 1 and self._group.members[0] == 1:
            # the common layout (the M1A1 loop): piece 0 on consecutive wheels, then the spans
            s0 = items[0]
            blk = self._blocks[0]
            Jp, Dp = s0.jacobian, s0.damping
            if (isinstance(blk, tuple) and type(Jp) is np.ndarray and type(Dp) is np.ndarray
                    and Jp.dtype == np.float64 and Dp.dtype == np.float64 and Jp.flags.c_contiguous
                    and Dp.flags.c_contiguous and Jp.shape == Dp.shape == (blk[0].stop - blk[0].start,) * 2):
                _assemble_blocks(J, D, blk[0].start, Jp, Dp, gr, self._group.dofs)
                return J, D
        Jf, Df = J.reshape(-1), D.reshape(-1)
        for k, raw in enumerate(sol._raw):
            blk = self._blocks[k]
            if raw is not None:                       # a compiled span: no damping
                if isinstance(blk, tuple):
                    J[blk] += raw[6:42].reshape(6, 6)
                else:
                    Jf[blk] += raw[6:42]
                continue
            s = items[k]
            if isinstance(blk, tuple):
                J[blk] += s.jacobian
                if s.damping is not None:
                    D[blk] += s.damping
            else:
                Jf[blk] += s.jacobian.ravel()
                if s.damping is not None:
                    Df[blk] += s.damping.ravel()
        return J, D

    def commit(self, sol: LoopSolution) -> None:
        """Commit every piece's solution (end of an accepted step); compiled spans have no
        history and are skipped."""
        if not isinstance(sol, LoopSolution) or len(sol.pieces) != len(self.pieces):
            raise ValueError(f"{self.name}: commit() needs a solution of this loop")
        compiled = sol._group_rows
        for k, (piece, _) in enumerate(self.pieces):
            if k not in compiled:
                piece.commit(sol.pieces[k])


UnionLateral = LateralForces
"""The lateral shear outputs of a loop's pieces over the union's wheels (`TrackLoop.solve` with
``lateral_velocity``): `~exudyn_twt.element.core.records.LateralForces`, summed, in the union's
wheel order; the Jacobian blocks None where a piece gave none."""


def _union_lateral(loop: TrackLoop, plan: "_CallPlan", items: list, velocity: np.ndarray) -> UnionLateral:
    nw = loop.n_wheels
    F = np.zeros(nw)
    M = np.zeros(nw)
    with_jacobian = []
    full = True
    for k, w in plan.lateral.items():
        lat = getattr(items[k], "lateral", None)
        if lat is None:
            continue
        F[w] += lat.forces
        M[w] += lat.moments
        if lat.damping is None or lat.jacobian is None or lat.qdot_jacobian is None or lat.coupling is None:
            full = False
        elif full:
            with_jacobian.append((k, lat))
    if not full:            # a force call (no Jacobian blocks): no matrices allocated
        return UnionLateral(velocity, F, M, None, None, None, None)
    D = np.zeros((nw, nw))
    J = np.zeros((nw, 3 * nw))
    Jd = np.zeros((nw, 3 * nw))
    C = np.zeros((3 * nw, nw))
    for k, lat in with_jacobian:
        ww, wc, cw = plan.lateral_blocks[k]
        D[ww] += lat.damping
        J[wc] += lat.jacobian
        Jd[wc] += lat.qdot_jacobian
        C[cw] += lat.coupling
    return UnionLateral(velocity, F, M, D, J, Jd, C)


class _CallPlan:
    """What `TrackLoop._solve` reads per call, made once for the loop's current pieces: the
    compiled span group if it is intact, and per other piece (index, piece, its ``__dict__``,
    its pre-validated entry (`prepared_solve`) or None, its rows and wheels in the union, its
    `PieceStats` and name)."""

    __slots__ = ("entries", "group_of", "n", "group", "calls", "no_rows", "lateral", "lateral_blocks")

    def __init__(self, loop: TrackLoop) -> None:
        self.entries = list(loop.pieces)
        self.n = len(self.entries)
        grp = self.group_of = loop._group
        self.group = grp if grp is not None and grp.intact(self.entries) else None
        self.no_rows: dict = {}
        self.calls = tuple((k, piece, getattr(piece, "__dict__", {}), prepared_solve(piece), loop._rows[k][0],
                            loop._rows[k][1], loop._stats[k], loop.piece_names[k])
                           for k, (piece, _) in enumerate(self.entries))
        # the pieces with lateral shear (a ground segment; the free spans have none): index -> wheels
        self.lateral = {k: np.asarray(idx, dtype=np.int64) for k, (piece, idx) in enumerate(self.entries)
                        if hasattr(piece, "lateral_shear_field")}
        # their blocks in the union's lateral matrices (`_union_lateral`): (wheels x wheels,
        # wheels x their coordinates, their coordinates x wheels), as np.ix_ index tuples
        self.lateral_blocks = {}
        for k, w in self.lateral.items():
            cols = (3 * w[:, None] + np.arange(3)).ravel()
            self.lateral_blocks[k] = (np.ix_(w, w), np.ix_(w, cols), np.ix_(cols, w))
