"""Condensation: the forces on the wheels and their exact Jacobian and damping matrix by the
implicit function theorem on the converged internal solve (docs/theory.md Sec. 10; the
end springs of Sec. 13 and the inertia of Sec. 15 included).
"""
from __future__ import annotations

import numpy as np

from exudyn_twt.element.core.laws import _cross
from exudyn_twt.element.core.records import GroundSamples, SegmentSolution, _Base, _Context, _TrialState


class Condensation:
    """Condensed forces, Jacobian and damping of `TrackSegment` (reference path)."""

    def _finish(self, Y, ev, ctx: _Context, converged: bool, it: int, res: float, jacobian: bool = True,
                base: _Base | None = None) -> SegmentSolution:
        self._sensitivities(ev, ctx)
        N = self.n_wheels
        nq = 3 * N
        m = Y.shape[0]
        P = ev.P
        D, U, Lo = ev.D, ev.U, ev.Lo
        bend = ev.bend
        reach = 2 if bend is not None else 1
        ends = {0: ctx.dA_dq, m - 1: ctx.dB_dq}     # prescribed nodes and dy/dq

        def block(j: int, k: int) -> np.ndarray | None:
            """dP_j / dy_k (2x2), None outside the band."""
            if j == k:
                return D[j]
            if k == j + 1:
                return U[j]
            if k == j - 1:
                return Lo[k]
            if bend is not None and k == j + 2:
                return bend[0][j]
            if bend is not None and k == j - 2:
                return bend[1][k]
            return None

        # direct sensitivity of the nodal forces to q (node positions held)
        dPdq = np.zeros((m, 2, nq))
        for k, dY in ends.items():
            for j in range(max(0, k - reach), min(m, k + reach + 1)):
                b = block(j, k)
                if b is not None:
                    dPdq[j] += b @ dY
        if bend is not None:
            self._bending_sensitivity(ev, ctx, dPdq)
        if ctx.inertia is not None:
            self._inertia_sensitivity(Y, ctx, dPdq)
        dPdd = ev.dPdd
        dPdq[:-1] += dPdd[:, 0, :, None] * ctx.dd_dq[:, None, :]
        dPdq[1:] += dPdd[:, 1, :, None] * ctx.dd_dq[:, None, :]
        dPdc = ev.dPdc
        dPdq.reshape(m, 2, N, 3)[:, :, :, 0:2] += dPdc          # wheel centre columns of q
        dPdq += ev.dPdq_j
        dPdqd = ev.dPdqd_j
        C = ev.C
        dCdY = ev.dCdY
        dCdq = np.zeros((N, 2, nq))
        dCdq.reshape(N, 2, N, 3)[:, :, :, 0:2] += ev.dCdc
        dCdq += dCdY[:, :, 0, :] @ ctx.dA_dq + dCdY[:, :, m - 1, :] @ ctx.dB_dq
        dCdq += np.einsum("wke,eq->wkq", ev.dCdd, ctx.dd_dq)

        # forces on the wheels and their partial derivatives
        r1, rN = self.radii[0], self.radii[-1]
        n = ctx.n
        F = np.zeros((N, 3))
        F[:, :2] = C
        F[0, :2] += P[0]
        F[-1, :2] += P[-1]
        F[0, 2] = r1 * _cross(n, P[0])
        F[-1, 2] += rN * _cross(n, P[-1])
        nf = 2 * (m - 2)
        Fq = np.zeros((N, 3, nq))
        Fq[:, :2] += dCdq
        Fq[0, :2] += dPdq[0]
        Fq[-1, :2] += dPdq[-1]
        Fq[0, 2] += r1 * (_cross(n[None, :], dPdq[0].T) + _cross(ctx.dn_dq.T, P[0][None, :]))
        Fq[-1, 2] += rN * (_cross(n[None, :], dPdq[-1].T) + _cross(ctx.dn_dq.T, P[-1][None, :]))
        Fqd = np.zeros((N, 3, nq))
        Fqd[0, :2] += dPdqd[0]
        Fqd[-1, :2] += dPdqd[-1]
        Fqd[0, 2] += r1 * _cross(n[None, :], dPdqd[0].T)
        Fqd[-1, 2] += rN * _cross(n[None, :], dPdqd[-1].T)
        Fu = np.zeros((N, 3, m, 2))
        if bend is not None:
            self._end_spring_torques(ev, ctx, ends, F, Fq, Fu)
        if nf and not jacobian:
            J = Dm = X = None
        elif nf:
            # sensitivity of the wheel forces to the free node positions
            Fu[:, :2] += dCdY
            for w, k, r in ((0, 0, r1), (N - 1, m - 1, rN)):
                for j in range(max(1, k - reach), min(m - 1, k + reach + 1)):
                    b = block(k, j)
                    if b is not None:
                        Fu[w, :2, j] += b
                        Fu[w, 2, j] += r * _cross(n[None, :], b.T)
            Fu = Fu[:, :, 1:-1].reshape(3 * N, nf)
            rhs = np.concatenate([dPdq[1:-1].reshape(nf, nq), dPdqd[1:-1].reshape(nf, nq)], axis=1)
            X = self._band_solve(self._stiffness_band(ev), rhs)
            J = Fq.reshape(3 * N, nq) + Fu @ X[:, :nq]
            Dm = Fqd.reshape(3 * N, nq) + Fu @ X[:, nq:]
        else:
            J = Fq.reshape(3 * N, nq) if jacobian else None
            Dm = Fqd.reshape(3 * N, nq) if jacobian else None
            X = None
        g = ev.ground
        gforce = g.force if g is not None else np.zeros(2)
        if self._memory is not None:
            gforce = gforce + self._entry_exit(ctx, F, J, Dm)
        samples = g.samples if (g is not None and g.samples is not None) else GroundSamples.empty()
        weight = np.array([0.0, -self.track.mass_per_length * self.gravity * ctx.L])
        if X is not None and nf:
            # contiguous, as the fast path's: one compiled signature of `_fast.solve_kernel`
            du_dq, du_dqdot = np.ascontiguousarray(X[:, :nq]), np.ascontiguousarray(X[:, nq:])
        elif nf and base is not None:        # forces only: keep the base's sensitivities
            du_dq, du_dqdot = base.du_dq, base.du_dqdot
        else:
            du_dq = du_dqdot = None
        state = _TrialState(ctx=ctx, serial=self._committed.serial, weight_force=weight,
                            du_dq=du_dq, du_dqdot=du_dqdot)
        lateral = None
        vlat = getattr(ctx, "lateral", None)
        if vlat is not None:
            # lateral shear on the reference path: forces and roll moments (the lateral derivatives
            # are the compiled path's, `_fast._lateral`; here None)
            from exudyn_twt.element.core.records import LateralSolution
            from exudyn_twt.element.core.soil import lateral_outputs
            pts = g.points if g is not None else None
            if pts is not None:
                ty, jy = pts.tau_y, pts.jy
                Fy, My = lateral_outputs(samples.x, samples.z, samples.weight, ty, self.track.width, ctx.q)
            else:
                ty = jy = np.zeros(0)
                Fy, My = np.zeros(N), np.zeros(N)
            lateral = LateralSolution(velocity=vlat, forces=Fy, moments=My, damping=None, jacobian=None,
                                      qdot_jacobian=None, coupling=None, shear=ty, shear_displacement=jy)
        return SegmentSolution(forces=F, jacobian=J, damping=Dm, nodes=Y, s=ctx.coords.s.copy(), length=ctx.L,
                               tension=ev.T, ground_force=gforce, ground=samples, converged=converged,
                               iterations=it, residual=res, wheel_contact_forces=C, _state=state, lateral=lateral)
