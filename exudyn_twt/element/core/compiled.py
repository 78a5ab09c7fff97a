"""The compiled path of the segment: the whole solve in one call of `exudyn_twt.element._fast`
(geometry, predictor, Newton, banded factorisation, condensation, ground samples) on work
arrays kept per node count, its constants packed once (docs/theory.md Sec. 9b).
"""
from __future__ import annotations

import math
import sys
import warnings
from typing import Any

import numpy as np

from exudyn_twt.element import _fast
from exudyn_twt.terramechanics import _soil_laws
from exudyn_twt.element.core.laws import _GAUSS_WHEEL
from exudyn_twt.element.core.records import (_EMPTY_1D, _EMPTY_2D, _EMPTY_NODES, _EMPTY_Q, LateralSolution, SegmentSolution,
                      TrackSolveError, _Base, _FastSolution, _FastState)
from exudyn_twt.element.core.soil import _GAUSS_GROUND


_POOL_SIZE = 4

#: Why a compiled solve handed over to the reference path: `_fast.solve_kernel`'s status code ->
#: the key it is counted under in ``segment.stats.fallbacks``.
FALLBACK_REASONS: dict[int, str] = {
    _fast.FAIL_GEOMETRY: "geometry",     # the end wheels too close for an external tangent
    _fast.FAIL_LENGTH: "length",         # unstretched length L <= 0
    _fast.FAIL_ELEMENT: "element",       # an element of (near) zero unstretched length
    _fast.FAIL_NEWTON: "newton",         # neither the compiled Newton nor its continuation converged
    _fast.FAIL_PIVOT: "pivot",           # the band LU without pivoting met a small pivot
    _fast.FAIL_CONDENSE: "condense",     # the condensation's LU failed
    _fast.FAIL_MEMORY_WINDOW: "memory_window",  # the solution left the soil memory's window (moved > 1 m)
}
FAIL_MEMORY_WINDOW = _fast.FAIL_MEMORY_WINDOW

#: Margin of the soil memory's window around the committed track [m]: far more than a step moves it.
MEMORY_WINDOW_MARGIN = 1.0


def compiled_soil_law(soil: Any, width: float) -> tuple[int, np.ndarray] | None:
    """The soil law as the compiled path takes it (`soils.BekkerSoil.compiled_law`: kind and
    constants slab at the track width), or None if it has no compiled form of a known kind."""
    pack = getattr(soil, "compiled_law", None)
    if pack is None:
        return None
    kind, slab = pack(width)
    if kind not in _soil_laws.KIND_NAMES or np.shape(slab) != (_soil_laws.PRESSURE_SLAB,):
        return None
    return int(kind), np.asarray(slab, dtype=float)


_WARNED_SOILS: set = set()


def _warn_reference_soil(soil: Any) -> None:
    """Say once per soil type that a soil law without a compiled form runs on the reference path."""
    key = type(soil)
    if key in _WARNED_SOILS:
        return
    _WARNED_SOILS.add(key)
    warnings.warn(f"soil {getattr(soil, 'name', soil)!r} ({key.__name__}) has no compiled form (compiled_law): "
                  f"its segments solve on the Python reference path, about {REFERENCE_PATH_COST} slower than the "
                  f"compiled path (docs/user-guide.md, 'A soil law of your own')", RuntimeWarning, stacklevel=4)


#: Measured cost of the reference path against the compiled path: `twt run --course flat --duration
#: 12 --soil-memory` took 71.7 s on the reference path against 6.7 s compiled without memory (issue 16).
REFERENCE_PATH_COST = "10x"


class MemoryWindow:
    """The cells of a `SoilMemory` around the segment, copied behind the terrain in the compiled
    solve's ``terr`` (z_max, then the settled z_max; `_fast.I_NMEM` cells each), refreshed when
    the memory or the leading wheel changes (a commit of this or another segment)."""

    def __init__(self, offset: int, cells: int) -> None:
        self.offset = offset
        self.cells = cells
        self.stamp: tuple | None = None
        self.x_lo = self.x_hi = 0.0

    def refresh(self, segment: Any, cst: np.ndarray, terr: np.ndarray) -> None:
        mem = segment._memory
        cm = segment._committed
        sp = mem.spacing
        x_lo = float(min(cm.A[0], cm.B[0]) if cm.nodes is None else min(cm.A[0], cm.B[0], np.min(cm.nodes[:, 0])))
        k_lo = math.floor((x_lo - MEMORY_WINDOW_MARGIN) / sp)
        n = self.cells
        o = self.offset
        full = terr[o:o + n]
        settled = terr[o + n:o + 2 * n]
        full[:] = 0.0
        settled[:] = 0.0
        a = max(k_lo, mem.first)
        b = min(k_lo + n, mem.first + mem.max_sinkage.size)
        if b > a:
            full[a - k_lo:b - k_lo] = mem.max_sinkage[a - mem.first:b - mem.first]
            settled[a - k_lo:b - k_lo] = mem.settled_sinkage[a - mem.first:b - mem.first]
        cst[_fast.C_MFIRST] = k_lo
        cst[_fast.C_MSP] = sp
        lead_x, lead_sign = segment._lead
        cst[_fast.C_LEADX] = lead_x
        cst[_fast.C_LEADS] = lead_sign
        cst[_fast.C_RAMP] = segment.radii[-1 if lead_sign > 0 else 0]
        self.x_lo = k_lo * sp
        self.x_hi = (k_lo + n - 1) * sp
        self.stamp = (mem.commits, segment._lead)


def _free_buffer(pool: list, size: int) -> np.ndarray:
    """An output array of the compiled solve: one of ``pool`` that nothing references any more
    (no solution, view or predictor base: its reference count is the pool's alone), else a
    new one (kept in the pool while it has room). Reusing them spares the allocator and the
    page faults of a fresh large array per solve (band 600: about 0.9 MB)."""
    for buf in pool:
        if sys.getrefcount(buf) == 3:        # the pool, ``buf`` and getrefcount's argument
            return buf
    buf = np.empty(size)
    if len(pool) < _POOL_SIZE:
        pool.append(buf)
    return buf


def _lateral_solution(lout: np.ndarray, N: int, cap: int, npt: int, jacobian: bool,
                      velocity: np.ndarray) -> LateralSolution:
    """The `LateralSolution` on the kernel's lateral output array (`_fast.lateral_size` layout)."""
    nq = 3 * N
    o = 2 * N
    sizes = ((N, N), (N, nq), (N, nq), (nq, N))
    mats = []
    for shp in sizes:
        k = shp[0] * shp[1]
        mats.append(lout[o:o + k].reshape(shp) if jacobian else None)
        o += k
    return LateralSolution(velocity=velocity, forces=lout[0:N], moments=lout[N:2 * N], damping=mats[0],
                           jacobian=mats[1], qdot_jacobian=mats[2], coupling=mats[3], shear=lout[o:o + npt],
                           shear_displacement=lout[o + cap:o + cap + npt])


class CompiledSolve:
    """One-call compiled solve of `TrackSegment` (`_fast.solve_kernel`)."""

    def _setup_fast(self) -> None:
        """Constants of the compiled path (`_fast.solve_kernel`), packed once."""
        law = None
        if self.has_ground:
            law = compiled_soil_law(self.soil, self.track.width)
            if law is None and self.fast:
                _warn_reference_soil(self.soil)
        self._fast_ok = self.fast and (not self.has_ground or law is not None)
        if not self._fast_ok:
            return
        tr = self.track
        cst = np.zeros(_fast.N_CST)
        cst[_fast.C_EA] = tr.EA
        cst[_fast.C_EPS] = tr.compression_ratio
        cst[_fast.C_WIDTH_TR] = tr.compression_transition
        cst[_fast.C_WEIGHT] = tr.mass_per_length * self.gravity
        cst[_fast.C_B] = tr.width
        cst[_fast.C_BETA_REF] = self.beta_ref
        cst[_fast.C_LREF] = self.length_ref
        cst[_fast.C_SIGA_REF] = self.sigma_A_ref
        cst[_fast.C_TOL] = self.tolerance
        cst[_fast.C_MU] = tr.mass_per_length
        cst[_fast.C_GRAV] = self.gravity
        cst[_fast.C_EI] = tr.bending_stiffness
        cst[_fast.C_PIN] = tr.pin_stiffness
        cst[_fast.C_SPACING] = self._committed.shear.spacing
        icst = np.zeros(_fast.N_ICST, dtype=np.int64)
        icst[_fast.I_MAXIT] = self.max_iterations
        icst[_fast.I_BEND] = int(self._bend)
        icst[_fast.I_PITCH] = int(tr.is_pitch)
        icst[_fast.I_GROUND] = int(self.has_ground)
        icst[_fast.I_KL] = self._kl
        if self.has_ground:
            soil = self.soil
            kind, slab = law
            icst[_fast.I_KIND] = kind
            cst[_fast.C_SK] = slab[_soil_laws.P_K]
            cst[_fast.C_SN] = slab[_soil_laws.P_N]
            cst[_fast.C_SD0] = slab[_soil_laws.P_D0]
            cst[_fast.C_COH] = soil.cohesion
            cst[_fast.C_TANPHI] = math.tan(soil.friction_angle)
            cst[_fast.C_SK_SHEAR] = soil.shear_modulus
            cst[_fast.C_RDAMP] = self._vertical_damping
            terr = (self._tx, self._tslope, self._tinter, self._levels)
            self._commit_terrain = (np.asarray(self.terrain.x, float), self._tslope,
                                    np.asarray(self.terrain._x0, float), np.asarray(self.terrain._z0, float))
        else:
            cst[_fast.C_SD0] = 1.0
            cst[_fast.C_SK_SHEAR] = 1.0
            cst[_fast.C_SN] = 1.0
            terr = (np.array([-np.inf, 0.0, np.inf]), np.zeros(2), np.zeros(2), np.zeros(1))
        cst[_fast.C_PHI1_REF] = self.q_ref[0, 2]
        cst[_fast.C_PHIN_REF] = self.q_ref[-1, 2]
        icst[_fast.I_NGW] = _GAUSS_WHEEL[0].size
        icst[_fast.I_NGG] = _GAUSS_GROUND[0].size
        icst[_fast.I_NB] = terr[0].size - 2
        icst[_fast.I_NLEV] = terr[3].size
        gauss = np.zeros((4, max(_GAUSS_WHEEL[0].size, _GAUSS_GROUND[0].size)))
        for i, g in enumerate((*_GAUSS_WHEEL, *_GAUSS_GROUND)):
            gauss[i, :g.size] = g
        terr = np.concatenate(terr)
        self._memory_window = None
        if self._memory is not None:
            terr = self._setup_memory_window(cst, icst, terr)
        self._fast_const = (cst, icst, np.ascontiguousarray(np.stack([self.radii, self.k_wheel])), terr, gauss)
        self._fast_work: dict = {}     # node count -> work arrays, output size and the fields' places
        self._weight_per_length = self.track.mass_per_length * self.gravity

    def _setup_memory_window(self, cst: np.ndarray, icst: np.ndarray, terr: np.ndarray) -> np.ndarray:
        """Room for the soil memory's window behind the terrain in ``terr``; its constants."""
        mem = self._memory
        k0, Au = self._unload
        cst[_fast.C_K0] = k0
        cst[_fast.C_AU] = Au
        q = self.q_ref
        reach = abs(float(q[-1, 0] - q[0, 0])) + float(self.radii[0] + self.radii[-1])
        cells = int(math.ceil((1.5 * reach + 2.0 * MEMORY_WINDOW_MARGIN) / mem.spacing)) + 4
        icst[_fast.I_MEM] = 1
        icst[_fast.I_NMEM] = cells
        window = MemoryWindow(terr.size, cells)
        terr = np.concatenate([terr, np.zeros(2 * cells)])
        self._memory_window = window
        return terr

    def _solve_fast(self, q: np.ndarray, qdot: np.ndarray, dt: float, jacobian: bool,
                    base: _Base | None, lateral: np.ndarray | None = None) -> SegmentSolution | None:
        """The whole solve in one compiled call (`_fast.solve_kernel`); None where it falls back.
        ``lateral``: the wheels' lateral velocities [m/s] (checked) for a solve with lateral shear,
        None for the planar model."""
        cm = self._committed
        mesh = cm.mesh
        s0, ma, mb = mesh.affine()
        Y0 = _EMPTY_NODES
        if base is None:
            # cold start (no sensitivities yet): the Python guess, then the compiled solve
            try:
                ctx = self._context(q, qdot, dt, mesh)
            except TrackSolveError:
                return None
            Y0 = self._initial_nodes(ctx, None)
            mode = 0
            bq = bqd = _EMPTY_Q
            bnodes = _EMPTY_NODES
            bSq = bSqd = _EMPTY_2D
            same, labels = True, _EMPTY_1D
        else:
            mode = 1
            bq, bqd, bnodes, bSq, bSqd = base.q, base.qdot, base.nodes, base.du_dq, base.du_dqdot
            same = base.same_topology
            labels = base.labels if base.labels is not None else _EMPTY_1D
        inertia = self.inertia and dt > 0.0 and cm.velocities is not None
        if inertia:
            lab_c, nodes_c, vel_c = cm.labels, cm.nodes, cm.velocities
        else:
            lab_c, nodes_c, vel_c = _EMPTY_1D, _EMPTY_NODES, _EMPTY_NODES
            if self._damped(dt):                # the soil's damping reads the committed track
                nodes_c = cm.nodes
        shear = cm.shear
        cst, icst, wheel, terr, gauss = self._fast_const
        icst[_fast.I_NC1] = 0
        if self.damping_rate_order == 2 and nodes_c is cm.nodes:
            rate_nodes = self._rate_nodes(dt)
            if rate_nodes is not None:      # the second-order rate of the soil's damping (Sec. 17)
                nodes_c = rate_nodes
                icst[_fast.I_NC1] = cm.nodes.shape[0]
        window = self._memory_window
        if window is not None and window.stamp != (self._memory.commits, self._lead):
            window.refresh(self, cst, terr)
        icst[_fast.I_MAXIT] = self.max_iterations      # public attributes, may be changed between solves
        icst[_fast.I_NCONT] = self.continuation_steps
        cst[_fast.C_TOL] = self.tolerance
        m = s0.size
        nf = 2 * (m - 2)
        work = self._fast_work.get(m)
        if work is None:
            work = self._fast_work[m] = self._fast_work_arrays(m, max(64, 12 * (m - 1)))
        if lateral is None:
            lat = lout = _EMPTY_1D
        else:
            ys = self._lateral_shear
            lat = np.concatenate((lateral, (float(ys.first),), ys.values))
        for _ in range(8):
            wf, wi, cap, size, views, pool, places = work
            out = _free_buffer(pool, size)     # owned by the solution (no copies of the outputs)
            if lateral is not None:
                lout = np.empty(_fast.lateral_size(self.n_wheels, cap))
            status, it, res, npt, tmin, definite = _fast.solve_kernel(
                q, qdot, dt, cst, icst, wheel, terr, gauss, s0, ma, mb, shear.values, shear.first, mode, Y0, bq,
                bqd, bnodes, bSq, bSqd, same, labels, inertia, lab_c, nodes_c, vel_c, jacobian, wf, wi, out, cap,
                lat, lout)
            if status != _fast.FAIL_WORK:
                break
            work = self._fast_work[m] = self._fast_work_arrays(m, max(2 * cap, npt))
        if status == _fast.OK and window is not None:
            a, b, _ = views["forces"]
            F = out[a:b].reshape(self.n_wheels, 3)
            a, b, shape = views["jacobian"]
            J = out[a:b].reshape(shape)
            a, b, shape = views["damping"]
            Dm = out[a:b].reshape(shape)
            a, b, shape = views["nodes"]
            Y = out[a:b].reshape(shape)
            g = views["ground_force"][0]
            if not _fast.memory_end_forces(q, qdot, wheel[0], cst, icst, terr, jacobian, F, J, Dm, out[g:g + 2], Y,
                                           window.x_lo + 0.1, window.x_hi - 0.1):
                status = FAIL_MEMORY_WINDOW
        if wi[-1]:              # `_fast.solve_kernel`'s flag: Newton alone did not converge
            self.stats.continuations += int(status == _fast.OK)
        if status != _fast.OK:
            self._newton_failed = status == _fast.FAIL_NEWTON
            reason = FALLBACK_REASONS.get(status, f"status {status}")
            fb = self.stats.fallbacks
            fb[reason] = fb.get(reason, 0) + 1
            return None
        # the fields' places in ``out`` (`_fast_work_arrays`): no dictionary look-ups per solve
        ctx_a, nodes_a, nodes_b, nodes_shape, dq_a, dq_b, dqd_b, du_shape = places
        if jacobian and nf:
            du_dq = out[dq_a:dq_b].reshape(du_shape)
            du_dqdot = out[dq_b:dqd_b].reshape(du_shape)
        elif jacobian:
            du_dq = du_dqdot = None
        else:
            du_dq = base.du_dq if base is not None else None
            du_dqdot = base.du_dqdot if base is not None else None
        state = _FastState(cm.serial, du_dq, du_dqdot, q, qdot, dt, out[ctx_a:ctx_a + 10], self._weight_per_length)
        sol = _FastSolution.of_output(out, views, npt, jacobian, it, res, state, tmin, definite)
        if lateral is not None:
            sol.lateral = _lateral_solution(lout, self.n_wheels, cap, npt, jacobian, lateral)
        if du_dq is not None:
            nodes = sol.__dict__["nodes"] = out[nodes_a:nodes_b].reshape(nodes_shape)   # what `sol.nodes` gives
            self._remember_trial(q, qdot, nodes, du_dq, du_dqdot)
        return sol

    def _fast_work_arrays(self, m: int, cap: int) -> tuple:
        """Work arrays of `_fast.solve_kernel` for m nodes and ``cap`` ground points, the size
        of its output array, the fields' places in it (`_fast.out_layout`) by name, the pool of
        output arrays and the places `_solve_fast` reads (context, nodes, du/dq, du/dqdot)."""
        N = self.n_wheels
        nfl, nin = _fast.work_size(m, N, cap)
        lay = [int(v) for v in _fast.out_layout(m, N, cap)]
        nf = 2 * max(m - 2, 0)
        names = ("forces", "jacobian", "damping", "nodes", "tension", "wheel_contact_forces", "ground_force", "s",
                 "context", "samples", "du_dq", "du_dqdot")
        shapes = ((N, 3), (3 * N, 3 * N), (3 * N, 3 * N), (m, 2), (m - 1,), (N, 2), (2,), (m,), (10,), (8, cap),
                  (nf, 3 * N), (nf, 3 * N))
        views = {nm: (lay[i], lay[i + 1], sh) for i, (nm, sh) in enumerate(zip(names, shapes))}
        views["length"] = lay[8] + 8
        # what `_solve_fast` reads after each solve: the context, nodes and sensitivities
        places = (lay[8], lay[3], lay[4], shapes[3], lay[10], lay[11], lay[12], shapes[10])
        return np.zeros(nfl), np.zeros(nin, dtype=np.int64), cap, lay[12], views, [], places
