"""Soil contact of the segment: ground quadrature and its loads with their derivatives,
the shear displacement advanced over a step and the soil memory's commit and end work.

docs/theory.md Sec. 5 (distributed loads), Sec. 6 (soil laws), Sec. 7 (shear displacement
j), Sec. 16 (soil memory: repeated loading). The soil laws themselves are `exudyn_twt.terramechanics.soils`.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from exudyn_twt.element import _fast, _kernels
from exudyn_twt.element import _element_laws
from exudyn_twt.terramechanics import _soil_laws
from exudyn_twt.terramechanics._soil_laws import shear_from_memory
from exudyn_twt.element.mesh import ShearField
from exudyn_twt.element.core.laws import _element_sums
from exudyn_twt.element.core.records import GroundSamples, SegmentSolution, _Context, _GroundLoads, _GroundPoints


_GAUSS_GROUND = np.polynomial.legendre.leggauss(3)


def lateral_velocity_at(X: np.ndarray, Xw: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lateral velocity v_y(X) [m/s] at points X [m] and dv_y/dX [1/s]: linear between the two wheels
    around X (wheel centres Xw ascending, their v_y ``v``), the end wheel's outside (`_fast._bracket`)."""
    a = np.clip(np.searchsorted(Xw, X, side="left") - 1, 0, Xw.size - 2)
    h = Xw[a + 1] - Xw[a]
    slope = (v[a + 1] - v[a]) / h
    t = (X - Xw[a]) / h
    vy = v[a] + t * (v[a + 1] - v[a])
    out = (X <= Xw[0]) | (X >= Xw[-1])
    vy = np.where(X <= Xw[0], v[0], np.where(X >= Xw[-1], v[-1], vy))
    return vy, np.where(out, 0.0, slope)


def lateral_outputs(samples_x: np.ndarray, samples_z: np.ndarray, W: np.ndarray, tau_y: np.ndarray, width: float,
                    q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lateral forces (N,) [N] and roll moments about the wheel centres (N,) [N m] of ground points at
    (x, z) [m] with weights W [m] and lateral shear tau_y [Pa] (`_fast._lateral`'s lever rule)."""
    Xw = q[:, 0]
    N = Xw.size
    a = np.clip(np.searchsorted(Xw, samples_x, side="left") - 1, 0, N - 2)
    tf = (samples_x - Xw[a]) / (Xw[a + 1] - Xw[a])
    f = width * W * tau_y
    F = np.zeros(N)
    M = np.zeros(N)
    for k, w in ((a, 1.0 - tf), (a + 1, tf)):
        np.add.at(F, k, w * f)
        np.add.at(M, k, -(samples_z - q[k, 1]) * w * f)
    return F, M


class SoilContact:
    """Track-terrain contact of `TrackSegment` (needs ``soil`` and ``terrain``)."""

    def _setup_memory(self, soil_memory: Any):
        """Validate the ``soil_memory`` option; prime the committed shear field from the record."""
        if soil_memory is None or soil_memory is False:
            return None
        from exudyn_twt.terramechanics.soil_memory import SoilMemory
        if soil_memory is True:
            soil_memory = SoilMemory()
        if not isinstance(soil_memory, SoilMemory):
            raise ValueError(f"soil_memory must be a SoilMemory, True, False or None, got "
                             f"{type(soil_memory).__name__}")
        if not self.has_ground:
            raise ValueError("soil_memory needs ground contact (a soil and a terrain)")
        self._unload = soil_memory.stiffness(self.soil)
        cm = self._committed
        # material of the first step starts with the soil's recorded shear under it (track
        # laid along the chord at q_ref; the first commit places it exactly)
        k = cm.shear.labels_covering(cm.sigma_A, cm.sigma_A + cm.L)
        s = k * cm.shear.spacing - cm.sigma_A
        X = cm.A[0] + (s / cm.L) * (cm.B[0] - cm.A[0])
        cm.shear = ShearField(cm.shear.spacing, int(k[0]), soil_memory.shear_at(X))
        self._lead = (float(cm.B[0]), 1.0)    # leading tangent point X [m], direction of travel
        return soil_memory

    def _damped(self, dt: float) -> bool:
        """Whether the soil's vertical damping acts in a solve over ``dt`` [s]: it needs a damping
        rate, a step and a committed track shape (docs/theory.md Sec. 17)."""
        return self._vertical_damping > 0.0 and dt > 0.0 and self._committed.nodes is not None

    @property
    def soil_memory(self):
        """The `SoilMemory` this segment reads and writes, or None."""
        return self._memory

    def _ground(self, Y, ctx: _Context, shear: ShearField, P, D, U, Lo):
        """Soil loads on the elements, integrated over the loaded part of each terrain piece.

        Each element is split at terrain breakpoints and where the sinkage crosses 0 and
        delta_0; every loaded part gets Gauss-Legendre points. The position derivatives
        are those of this quadrature, including the motion of the part's end points.
        """
        (ep, xi, W, slope, sink, dsink, tpos, pid, part_e, part_span, part_slo, part_shi) = \
            _kernels.ground_parts(Y, ctx.d, self._tx, self._tslope, self._tinter, self._levels, *_GAUSS_GROUND)
        if ep.size == 0:
            return _GroundLoads(force=np.zeros(2), samples=None, points=None)
        Delta = Y[ep + 1] - Y[ep]
        damped = self._damped(ctx.dt)
        lat = getattr(ctx, "lateral", None)
        X = Y[ep, 0] + xi * Delta[:, 0] if (self._memory is not None or damped or lat is not None) else None
        f, fd, fj, pts = self._ground_points(ctx, shear, ep, xi, slope, sink, X,
                                             Y[ep, 1] + xi * Delta[:, 1] if damped else None)
        djdxi = ctx.d[ep] * (pts.jslope + ctx.dt * pts.dvt / ctx.L)
        fxi = fd * dsink[:, None] + fj * djdxi[:, None]
        gX = pts.gX
        if gX is not None:
            fxi += gX * Delta[:, 0:1]            # z_max(X) moves with the point along the element
        if lat is not None:
            # lateral shear: j_y moves with the label and with X (v_y(X) dt) along the element, and
            # with the X of the element's nodes at fixed xi (`_fast._soil_contact`)
            fxi += pts.fjy * (ctx.d[ep] * pts.jys + ctx.dt * pts.dvy * Delta[:, 0])[:, None]
            gl = pts.fjy * (ctx.dt * pts.dvy)[:, None]
            gX = gl if gX is None else gX + gl
        force, E = _kernels.ground_assemble(P, D, U, Lo, ep, xi, W, slope, f, fd, fxi, tpos, pid, part_e,
                                            part_span, part_slo, part_shi)
        if gX is not None:
            # df/dX at fixed sinkage (through z_max(X)) on the X columns of the element's nodes
            wa, wb = W * (1.0 - xi), W * xi
            np.add.at(D, (ep, slice(None), 0), (wa * (1.0 - xi))[:, None] * gX)
            np.add.at(D, (ep + 1, slice(None), 0), (wb * xi)[:, None] * gX)
            np.add.at(U, (ep, slice(None), 0), (wa * xi)[:, None] * gX)
            np.add.at(Lo, (ep, slice(None), 0), (wb * (1.0 - xi))[:, None] * gX)
        pts.W, pts.E = W, E
        if lat is not None:
            pts.X = X
        samples = GroundSamples(x=Y[ep, 0] + xi * Delta[:, 0], z=Y[ep, 1] + xi * Delta[:, 1], sinkage=sink,
                                pressure=pts.p, shear=pts.tau, shear_displacement=pts.j,
                                weight=W, element=ep)
        return _GroundLoads(force=force, samples=samples, points=pts)

    def _ground_sensitivities(self, pt: _GroundPoints, ctx: _Context, dPdd: np.ndarray, dPdq_j: np.ndarray,
                              dPdqd_j: np.ndarray) -> None:
        """Add the soil loads' derivatives at fixed node positions (theory.md Sec. 5, 7, 10):
        by the element lengths d to ``dPdd`` and, through the shear displacement j, by q and
        qdot to ``dPdq_j`` and ``dPdqd_j`` (all in place)."""
        d = ctx.d
        n_el = d.size
        nq = dPdq_j.shape[2]
        dPdd += pt.E[:, 0:4].reshape(-1, 2, 2) / d[:, None, None]
        ep, x = pt.ep, pt.xi
        co = ctx.coords
        alpha = (1.0 - x) * co.a[ep] + x * co.a[ep + 1]
        betac = (1.0 - x) * co.b[ep] + x * co.b[ep + 1]
        dt, L = ctx.dt, ctx.L
        dvt, ratio = pt.dvt, pt.ratio
        cL = pt.jslope * alpha + dt * dvt * (alpha / L - pt.s / L ** 2)
        cS = pt.jslope * (1.0 + betac) + dt * dvt * betac / L
        tt = pt.tt
        fjy = getattr(pt, "fjy", None)
        wA = dt * (1.0 - ratio)
        wB = dt * ratio
        # dj/dq = coefficients (ng, 6) @ basis rows (6, nq): sum the coefficients per
        # element first, then multiply by the basis
        coef = np.empty((x.size, 6))
        coef[:, 0] = cL
        coef[:, 1] = cS
        coef[:, 2:4] = wA[:, None] * tt
        coef[:, 4:6] = wB[:, None] * tt
        basis = np.empty((6, nq))
        basis[0] = ctx.dL_dq
        basis[1] = ctx.dsigma_dq
        basis[2:4] = ctx.dvA_dq
        basis[4:6] = ctx.dvB_dq
        Wfj = pt.W[:, None] * pt.fj
        nodal = np.empty((x.size, 4))
        nodal[:, 0:2] = (1.0 - x)[:, None] * Wfj
        nodal[:, 2:4] = x[:, None] * Wfj
        prod = nodal[:, :, None] * coef[:, None, :]
        if fjy is not None:
            # lateral shear: tau_x through j_y's label (L, sigma_A)
            Wfy = pt.W[:, None] * fjy
            ny = np.empty((x.size, 4))
            ny[:, 0:2] = (1.0 - x)[:, None] * Wfy
            ny[:, 2:4] = x[:, None] * Wfy
            prod[:, :, 0] += ny * (pt.jys * alpha)[:, None]
            prod[:, :, 1] += ny * (pt.jys * (1.0 + betac))[:, None]
        C4 = _element_sums(ep, prod.reshape(x.size, 24), n_el)
        Ej = C4.reshape(n_el, 4, 6) @ basis
        dPdq_j[:-1] += Ej[:, 0:2]
        dPdq_j[1:] += Ej[:, 2:4]
        if dt:
            basis_d = np.empty((4, nq))
            basis_d[0:2] = ctx.dvA_dqdot
            basis_d[2:4] = ctx.dvB_dqdot
            Ejd = C4.reshape(n_el, 4, 6)[:, :, 2:6] @ basis_d
            dPdqd_j[:-1] += Ejd[:, 0:2]
            dPdqd_j[1:] += Ejd[:, 2:4]

    _ENTRY_SPEED = 0.1   # m/s: the entry/exit forces fade in as tanh(v / _ENTRY_SPEED)

    def _entry_exit(self, ctx: _Context, F: np.ndarray, J, Dm) -> np.ndarray:
        """Soil memory: the work done on the soil outside the segment, as forces on the end wheels.

        The segment ends at the bottoms of its end wheels, so soil enters it at the leading
        wheel's depth and leaves it at the trailing wheel's with no work path. The leading
        end gets the horizontal force -s w_entry b (the work per metre of pressing the soil
        from its rut to the end's sinkage, Bekker's compaction resistance with memory), the
        trailing end +s w_exit b (the elastic energy the soil returns as it rebounds),
        s = tanh(v / 0.1 m/s), v the mean X velocity of the end wheels; applied at the wheel
        centres (a drag on the vehicle: at A or B, the rim points that do not move on a
        rolling wheel, it would do no work). Adds to F, J and Dm in place (exact
        derivatives) and returns the added force (2,) [N].
        """
        from exudyn_twt.terramechanics.soil_memory import end_work
        N = self.n_wheels
        nq = 3 * N
        v = 0.5 * (float(ctx.qdot[0, 0]) + float(ctx.qdot[-1, 0]))
        s = math.tanh(v / self._ENTRY_SPEED)
        total = np.zeros(2)
        if s == 0.0:
            return total
        ds = 0.5 * (1.0 - s * s) / self._ENTRY_SPEED     # ds / d(qdot_X) of each end wheel
        b = self.track.width
        for w, P, dP in ((0, ctx.A, ctx.dA_dq), (N - 1, ctx.B, ctx.dB_dq)):
            leads = (w == N - 1) == (s > 0.0)
            piece = int(np.searchsorted(self._tx[1:-1], P[0], side="right"))
            slope = float(self._tslope[piece])
            delta = float(self._tinter[piece] + slope * P[0] - P[1])
            zm, dzm = self._memory.effective_max_sinkage(np.array([P[0]]), *self._lead,
                                                         self.radii[-1 if self._lead[1] > 0 else 0])
            e, de_dd, de_dz = end_work(self.soil, b, delta, float(zm[0]), *self._unload, entry=leads)
            if e == 0.0 and de_dd == 0.0:
                continue
            sign = -1.0 if leads else 1.0
            fx = sign * s * b * e
            F[w, 0] += fx
            total[0] += fx
            if J is not None:
                dfx = sign * s * b * (de_dd * (slope * dP[0] - dP[1]) + de_dz * float(dzm[0]) * dP[0])
                J[3 * w] += dfx
                dfv = np.zeros(nq)
                dfv[0] = dfv[nq - 3] = sign * ds * b * e
                Dm[3 * w] += dfv
        return total

    def _ground_points(self, ctx: _Context, shear: ShearField, ep, xi, slope, sink, X=None, Z=None):
        """Soil load per unit length at points (element ep, local xi) and its derivatives
        df/dsinkage and df/dj, plus the point data the sensitivities and samples need.

        With soil memory, ``X`` [m] are the points' positions: the pressure follows the
        repeated-loading law for the frozen z_max(X), and ``pts.gX`` is df/dX at fixed
        sinkage and j. With the soil's vertical damping, ``Z`` [m] are the points' heights
        too: the pressure adds R times the soil's sinkage rate since the commit (Sec. 17)."""
        b = self.track.width
        inv = 1.0 / np.sqrt(1.0 + slope * slope)
        sinv = slope * inv
        s_g = ctx.coords.s[ep] + xi * ctx.d[ep]
        jc, jslope = shear.sample(ctx.sigma_A + s_g)
        ratio = s_g / ctx.L
        vA, vB = ctx.vA, ctx.vB
        vAt = vA[0] * inv + vA[1] * sinv            # rim velocities along the terrain tangent
        dvt = (vB[0] - vA[0]) * inv + (vB[1] - vA[1]) * sinv
        j = jc + (vAt + ratio * dvt) * ctx.dt
        px = None
        if self._memory is None:
            p, dp = self.soil.pressure(sink, b)
        else:
            from exudyn_twt.terramechanics.soil_memory import repeated_loading_pressure
            zmax, dzmax_dX = self._memory.effective_max_sinkage(X, *self._lead, self.radii[-1 if self._lead[1] > 0 else 0])
            p, dp, dp_dzmax = repeated_loading_pressure(self.soil, sink, b, zmax, *self._unload)
            px = dp_dzmax * dzmax_dX                 # dp/dX at fixed sinkage
        if Z is not None:
            # the soil's sinkage at the points' X at the last commit: h(X) - Z_c(X) = sink + Z - Z_c(X);
            # with memory the rut's floor (docs/theory.md Sec. 17)
            zc, dzc = _element_laws.polygon_height_array(X, np.ascontiguousarray(self._committed.nodes, dtype=float))
            zf = np.zeros_like(sink)
            dzf = np.zeros_like(sink)
            if self._memory is not None:
                kind, slab = self.soil.compiled_law(b)
                zf, dzf = _soil_laws.rebound_floor_array(kind, zmax, slab, *self._unload)
                dzf = dzf * dzmax_dX
            zs2 = dzs2 = np.zeros(0)
            rate_nodes = self._rate_nodes(ctx.dt)
            if rate_nodes is not None:          # the second-order rate: the commit before's track too
                zp, dzp = _element_laws.polygon_height_array(X, rate_nodes[self._committed.nodes.shape[0]:])
                zs2, dzs2 = sink + Z - zp, slope - dzp
            p, dp, px = _soil_laws.viscous_array(p, dp, np.zeros_like(p) if px is None else px, sink, sink + Z - zc,
                                                 slope - dzc, zf, dzf, self._vertical_damping, 1.0 / ctx.dt, zs2, dzs2)
        lat = getattr(ctx, "lateral", None)
        if lat is None:
            tau, tau_p, tau_j, tau_d = self.soil.shear_stress(p, j, sink)
        else:
            # lateral shear (docs/theory.md "Lateral shear"): j_y = j_y,c(label) + v_y(X) dt, the shear
            # along the resultant of (j_x, j_y)
            jyc, jys = self._lateral_shear.sample(ctx.sigma_A + s_g)
            vy, dvy = lateral_velocity_at(X, ctx.q[:, 0], lat)
            jy = jyc + vy * ctx.dt
            rs = self.soil.resultant_shear_stress(p, j, jy, sink)
            tau, tau_p, tau_j, tau_d = rs.tau_x, rs.dtaux_dp, rs.dtaux_djx, rs.dtaux_dsinkage
        n = ep.size
        f = np.empty((n, 2))
        f[:, 0] = b * (-p * sinv + tau * inv)
        f[:, 1] = b * (p * inv + tau * sinv)
        td = tau_p * dp + tau_d
        fd = np.empty((n, 2))
        fd[:, 0] = b * (-dp * sinv + td * inv)
        fd[:, 1] = b * (dp * inv + td * sinv)
        tt = np.empty((n, 2))
        tt[:, 0] = inv
        tt[:, 1] = sinv
        fj = (b * tau_j)[:, None] * tt
        pts = _GroundPoints(ep=ep, xi=xi, s=s_g, jslope=jslope, dvt=dvt, ratio=ratio, tt=tt, fj=fj, p=p, tau=tau,
                            j=j)
        if lat is not None:
            pts.fjy = (b * rs.dtaux_djy)[:, None] * tt
            pts.jys, pts.dvy, pts.jy, pts.tau_y = jys, dvy, jy, rs.tau_y
        if px is not None:
            gX = np.empty((n, 2))
            gX[:, 0] = b * (-sinv + tau_p * inv) * px
            gX[:, 1] = b * (inv + tau_p * sinv) * px
            pts.gX = gX
        return f, fd, fj, pts

    def _commit_memory(self, sol: SegmentSolution, ctx, shear: ShearField) -> ShearField:
        """The shear field of the next step with soil memory; writes the memory.

        As the reference commit for material in ground contact (j grows by the slip of
        the step); the memory then records the largest sinkage at every terrain grid
        point under the track and the contact material's j there. Material off the ground
        (and the cells ahead of B and behind A, where the track is laid and lifted) takes
        the j recorded for the ground beneath it, so shear continues where the previous
        wheel or pass left it.
        """
        margin = 4                       # cells beyond the ends: room for the track laid in the next step
        sp = shear.spacing
        sigma_A, L = float(ctx.sigma_A), float(ctx.L)
        k0 = math.floor(sigma_A / sp) - 1 - margin
        nk = math.ceil((sigma_A + L) / sp) + 1 + margin - k0 + 1
        mem = self._memory
        if self._fast_ok:
            X, contact, jc = np.empty(nk), np.empty(nk, dtype=bool), np.empty(nk)
            _fast.advance_labels(sigma_A, L, float(ctx.dt), np.asarray(ctx.vA, float), np.asarray(ctx.vB, float),
                                 sol.s, sol.nodes, sp, shear.first, shear.values, k0, *self._commit_terrain, X,
                                 contact, jc)
        else:
            _, X, contact, jc = self._advanced_shear(ctx, sol, shear, np.arange(k0, k0 + nk))
        mem.record(sol.nodes, self.terrain, X[contact], jc[contact])
        # the leading wheel: the last one moving towards +X, else the first (SoilMemory, Notes)
        advance = 0.5 * (ctx.A[0] + ctx.B[0]) - 0.5 * (self._committed.A[0] + self._committed.B[0])
        sign = self._lead[1] if advance == 0.0 else math.copysign(1.0, advance)
        self._lead = (float(ctx.B[0] if sign > 0 else ctx.A[0]), sign)
        mem.activate(*self._lead, self.radii[-1 if sign > 0 else 0])
        # off the ground (and where the material will be laid / was lifted, unrolled beyond A
        # and B): the j the memory holds for the ground beneath
        jnew = shear_from_memory(k0, sp, sigma_A, L, float(ctx.A[0]), float(ctx.B[0]), X, contact, jc,
                                 mem.shear_displacement, float(mem.first), mem.spacing)
        return ShearField._of(sp, k0, jnew)

    def _advanced_shear(self, ctx, sol: SegmentSolution, shear, k: np.ndarray):
        """Material labels ``k`` of the shear grid advanced over the step: their position X,
        whether they are in ground contact, and their committed j plus the slip of the
        rim along the terrain over dt (theory.md Sec. 7). Returns (s, X, contact, j)."""
        sig = k * shear.spacing
        s = sig - ctx.sigma_A
        # material behind A has left for the first wheel; its grid values still shape j in
        # the cell that straddles A, so it keeps growing as if at A. Ahead of B: fresh track
        # (a grid point at B, to 1e-9 L, is on the track: at rest the end of the first
        # segment length lies on a grid point, and round-off must not decide its history)
        inside = s <= ctx.L * (1.0 + 1e-9)
        X = np.interp(s, sol.s, sol.nodes[:, 0])
        Z = np.interp(s, sol.s, sol.nodes[:, 1])
        contact = inside & (np.asarray(self.terrain.height(X)) - Z > 0.0)
        jc = shear.committed_at(k)
        if ctx.dt:
            piece = np.searchsorted(self._tx[1:-1], X, side="right")
            sl = self._tslope[piece]
            inv = 1.0 / np.sqrt(1.0 + sl * sl)
            ratio = np.clip(s / ctx.L, 0.0, 1.0)
            vs = (1.0 - ratio)[:, None] * ctx.vA[None, :] + ratio[:, None] * ctx.vB[None, :]
            vt = (vs[:, 0] + sl * vs[:, 1]) * inv
            jc = jc + vt * ctx.dt
        return s, X, contact, jc
