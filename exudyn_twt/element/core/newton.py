"""Internal solve of the segment: banded tangent, Newton with line search and
Levenberg-Marquardt, pseudo-time continuation and the stability check of compressed states.

docs/theory.md Sec. 9 (internal solve), Sec. 14 (pseudo-time continuation).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack

from exudyn_twt.element.mesh import ShearField
from exudyn_twt.element.core.laws import _node_lengths
from exudyn_twt.element.core.records import SegmentSolution, TrackSolveError, _Context, _Evaluation


_KL = 3  # band half-width of the interleaved (X, Z) node ordering (string)
_KL_BEND = 5   # with kink springs a node couples to its second neighbours


class NewtonSolver:
    """Band linear algebra and the nonlinear solves of `TrackSegment`."""

    def _band_index(self, m: int) -> tuple[np.ndarray, np.ndarray]:
        idx = self._band_cache.get(m)
        if idx is None:
            nf = m - 2
            rows, cols = [], []
            rr, cc = np.meshgrid(np.arange(2), np.arange(2), indexing="ij")
            # blocks D (dP_f/dy_f), U (dP_f/dy_{f+1}), Lo (dP_{f+1}/dy_f), then with kink
            # springs U2 (dP_f/dy_{f+2}) and Lo2 (dP_{f+2}/dy_f), in the order of _stiffness_band
            offsets = [(0, 0), (0, 1), (1, 0)] + ([(0, 2), (2, 0)] if self._bend else [])
            for orow, ocol in offsets:
                for f in range(nf - max(orow, ocol)):
                    rows.append(2 * (f + orow) + rr.ravel())
                    cols.append(2 * (f + ocol) + cc.ravel())
            r = np.concatenate(rows) if rows else np.zeros(0, int)
            cl = np.concatenate(cols) if cols else np.zeros(0, int)
            idx = (2 * self._kl + r - cl, cl)
            self._band_cache[m] = idx
        return idx

    def _stiffness_band(self, ev: _Evaluation, newton: bool = False) -> np.ndarray:
        """K = -dR/du of the free nodes in LAPACK band storage (with room for the LU)."""
        D, U, Lo = ev.D, ev.U, ev.Lo
        kneg = ev.kneg if newton else None
        if kneg is not None:
            D = D.copy()
            D[:-1] += kneg
            D[1:] += kneg
            U = U - kneg
            Lo = Lo - kneg
        m = D.shape[0]
        n = 2 * (m - 2)
        kl = self._kl
        ab = np.zeros((3 * kl + 1, n))
        parts = [D[1:-1].ravel(), U[1:-1].ravel(), Lo[1:-1].ravel()]
        if self._bend:
            U2, Lo2 = ev.bend[0], ev.bend[1]
            parts += [U2[1:-1].ravel(), Lo2[1:-1].ravel()]
        ab[self._band_index(m)] = -np.concatenate(parts)
        return ab

    def _band_solve(self, ab: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        _, _, x, info = lapack.dgbsv(self._kl, self._kl, ab, rhs, overwrite_ab=1, overwrite_b=0)
        if info != 0:
            raise np.linalg.LinAlgError(f"singular track stiffness matrix (LAPACK dgbsv info = {info})")
        return x

    def _force_scale(self, ev: _Evaluation, ctx: _Context) -> float:
        w = self.track.mass_per_length * max(abs(self.gravity), 1e-9) * ctx.L
        return max(float(np.max(np.abs(ev.T))), float(np.max(np.abs(ev.P[[0, -1]]))), w, 1e-9)

    def _roundoff_floor(self, Y: np.ndarray, ctx: _Context) -> float:
        """Force noise of one element [N]: EA times the rounding of lambda = |y_b - y_a| / d."""
        return 64.0 * np.finfo(float).eps * self.track.EA * float(np.max(np.abs(Y))) / float(ctx.d.min())

    def _residual_norm(self, Y: np.ndarray, ev: _Evaluation, ctx: _Context) -> tuple[float, bool]:
        """Relative max-norm of the free nodes' force imbalance, and whether it is converged."""
        R = ev.P[1:-1]
        scale = self._force_scale(ev, ctx)
        res = float(np.max(np.abs(R))) / scale if R.size else 0.0
        return res, res <= max(self.tolerance, self._roundoff_floor(Y, ctx) / scale)

    def _newton(self, Y: np.ndarray, ctx: _Context, shear: ShearField, max_iterations: int | None = None):
        """Newton with a backtracking line search, then Levenberg-Marquardt (theory.md Sec. 9).

        Returns (Y, evaluation, converged, iterations, relative residual).
        """
        ev = self._evaluate(Y, ctx, shear)
        it = 0
        res = math.inf
        mu = 0.0
        converged = False
        while True:
            R = ev.P[1:-1].ravel()
            res, converged = self._residual_norm(Y, ev, ctx)
            if converged:
                break
            if it >= (self.max_iterations if max_iterations is None else max_iterations):
                break
            it += 1
            # Newton with a backtracking line search (the step must reduce ||R||); if even a
            # 1/1024 step does not, Levenberg-Marquardt: mu * I added to the tangent, mu growing
            # tenfold per retry from a fraction of the stiffest diagonal entry
            ab = self._stiffness_band(ev, newton=True)
            mu_unit = 1e-9 * float(np.max(np.abs(ab[2 * self._kl])))
            rn = float(np.linalg.norm(R))
            accepted = False
            for _ in range(14):
                abm = ab.copy()
                if mu:
                    abm[2 * self._kl] += mu
                try:
                    du = self._band_solve(abm, R)
                except np.linalg.LinAlgError:
                    du = None
                if du is not None and np.all(np.isfinite(du)):
                    step = du.reshape(-1, 2)
                    alpha = 1.0
                    while alpha >= 1.0 / 1024.0:
                        Yt = Y.copy()
                        Yt[1:-1] += alpha * step
                        step_small = alpha * float(np.max(np.abs(du))) < 1e-7 * ctx.L
                        try:
                            evt = self._evaluate(Yt, ctx, shear)
                            rt = float(np.linalg.norm(evt.P[1:-1]))
                        except TrackSolveError:
                            rt = math.inf
                        if rt < (1.0 - 1e-4 * alpha) * rn or (step_small and rt <= 10.0 * rn):
                            accepted = True
                            break
                        if mu:
                            break                 # damped steps are not searched
                        alpha *= 0.5
                    if accepted:
                        break
                mu = max(10.0 * mu, mu_unit)
            if not accepted:
                break
            Y, ev = Yt, evt
            mu = 0.0 if mu <= mu_unit else 0.1 * mu
        return Y, ev, converged, it, res

    def _continuation(self, Y: np.ndarray, ctx: _Context, shear: ShearField):
        """Pseudo-time continuation to a stable equilibrium (theory.md Sec. 14).

        Implicit, fully damped pseudo-time steps (the proximal point method): each step
        solves R(Y) - c M (Y - Y_prev) = 0 with a lumped isotropic pseudo-mass M (node
        weights l_bar / mean l_bar), by Newton on the exact tangent K + c M, and is taken
        only if it converges to a point where the symmetric part of K + c M is positive
        definite: a minimum of the step's energy, never a saddle. c starts at the stiffest
        diagonal entry of K and falls fourfold per step taken (rises fourfold per step
        refused); once the residual is small a plain Newton from the step's end finishes
        at a true root of R.

        Returns (Y, evaluation, converged, linear solves, relative residual).
        """
        kl = self._kl
        lbar = _node_lengths(ctx.d)
        mass = np.repeat(lbar[1:-1] / lbar.mean(), 2)
        ev = self._evaluate(Y, ctx, shear)
        res, converged = self._residual_norm(Y, ev, ctx)
        c = float(np.max(np.abs(self._stiffness_band(ev)[2 * kl])))
        solves = 0
        polish_res = math.inf
        while not converged and solves < self.continuation_steps:
            Yp = Y
            R0 = float(np.linalg.norm(ev.P[1:-1]))
            Yt, evt, ok = Y, ev, False
            for inner in range(8):                       # Newton on the pseudo-time step
                G = evt.P[1:-1].ravel() - c * mass * (Yt[1:-1] - Yp[1:-1]).ravel()
                ab = self._stiffness_band(evt)
                ab[2 * kl] += c * mass
                solves += 1
                if not self._symmetric_part_is_definite(ab, kl):
                    break
                if float(np.linalg.norm(G)) <= 1e-2 * R0:
                    ok = True
                    break
                try:
                    du = self._band_solve(ab, G)
                except np.linalg.LinAlgError:
                    break
                if not np.all(np.isfinite(du)):
                    break
                Yn = Yt.copy()
                Yn[1:-1] += du.reshape(-1, 2)
                try:
                    evt = self._evaluate(Yn, ctx, shear)
                except TrackSolveError:
                    break
                Yt = Yn
            if not ok:
                c *= 4.0
                if c > 1e30:
                    break
                continue
            Y, ev = Yt, evt
            res, converged = self._residual_norm(Y, ev, ctx)
            c *= (0.1, 0.1, 0.25, 0.25)[inner] if inner < 4 else 0.5     # easy steps: a longer next one
            if not converged and res < min(1e-3, 0.1 * polish_res):
                polish_res = res                         # one polish per decade of residual
                Yn, evn, conv_n, it_n, res_n = self._newton(Y, ctx, shear, max_iterations=10)
                solves += it_n
                if conv_n:
                    return Yn, evn, True, solves, res_n
        return Y, ev, converged, solves, res

    @staticmethod
    def _symmetric_part_is_definite(ab: np.ndarray, kl: int) -> bool:
        """True if (A + A^T) / 2 of the general band matrix ``ab`` is positive definite."""
        n = ab.shape[1]
        ub = np.zeros((kl + 1, n))
        for o in range(min(kl, n - 1) + 1):
            ub[kl - o, o:] = 0.5 * (ab[2 * kl - o, o:] + ab[2 * kl + o, :n - o])
        _, info = lapack.dpbtrf(ub, lower=0)
        return info == 0

    def _stable(self, sol: SegmentSolution, q: np.ndarray, qdot: np.ndarray, dt: float, jacobian: bool,
                base, ctx: _Context | None = None) -> SegmentSolution:
        """A converged compressed state must be stable (theory.md Sec. 14).

        With bending, a track pushed into compression (strain below -1e-4) can have
        converged to a saddle: the straight, compressed shape that buckles. Its tangent then
        has a negative eigenvalue. From that state displaced along the eigenvector (the
        buckling mode, arching upwards) the pseudo-time continuation walks to a stable
        equilibrium, which is returned instead. Tensioned states cost nothing here.
        """
        m = sol.nodes.shape[0]
        if not self._bend or m < 3 or float(sol.tension.min()) > -1e-4 * self.track.EA:
            return sol
        self.stats.stability_checks += 1
        # the compiled solve decided it already (1 stable, 0 not; -1: not checked there)
        definite = getattr(sol, "_definite", -1)
        if definite == 1:
            return sol
        if ctx is None:
            ctx = self._context(q, qdot, dt, self._committed.mesh)
        shear = self._committed.shear
        Y = np.array(sol.nodes, dtype=float)
        ev = self._evaluate(Y, ctx, shear)
        ab = self._stiffness_band(ev)
        kl = self._kl
        if definite == -1 and self._symmetric_part_is_definite(ab, kl):
            return sol
        mode = self._softest_mode(ab, kl).reshape(-1, 2)
        if mode[:, 1].sum() < 0.0:
            mode = -mode
        Yp = Y.copy()
        Yp[1:-1] += 0.1 * float(ctx.d.min()) * mode / float(np.abs(mode).max())
        Yc, evc, conv, it_c, res_c = self._continuation(Yp, ctx, shear)
        if not conv or not self._symmetric_part_is_definite(self._stiffness_band(evc), kl):
            self.stats.saddles_kept += 1
            return sol
        self.stats.saddles_left += 1
        new = self._finish(Yc, evc, ctx, True, sol.iterations + it_c, res_c, jacobian, base)
        st = new._state
        self._remember_trial(q, qdot, Yc, st.du_dq, st.du_dqdot)
        return new

    @staticmethod
    def _softest_mode(ab: np.ndarray, kl: int) -> np.ndarray:
        """Eigenvector of the smallest eigenvalue of (A + A^T) / 2 of the band matrix ``ab``."""
        n = ab.shape[1]
        A = np.zeros((n, n))
        for o in range(-kl, kl + 1):              # general band storage: ab[2 kl + i - j, j]
            j = np.arange(max(0, o), min(n, n + o))
            A[j - o, j] = ab[2 * kl - o, j]
        w, V = np.linalg.eigh(0.5 * (A + A.T))
        return V[:, 0]
