"""String, wheel contact, bending and inertia laws of the segment's nodal forces with
their position derivatives (residual and tangent, `StringWheelLaws._evaluate`) and their
derivatives at fixed node positions (`StringWheelLaws._sensitivities`).

docs/theory.md Sec. 3 (track law, paper Eq. 1, 2, 4), Sec. 4 (corrected element equations,
paper Eq. 18-19), Sec. 5 (distributed loads: weight, wheel penalty contact), Sec. 13
(bending: kink springs), Sec. 15 (inertia). The soil's share is `soil.SoilContact`.
"""
from __future__ import annotations

import numpy as np

from exudyn_twt.element import _kernels
from exudyn_twt.element._element_laws import kink_stiffness, node_inertia, predicted_position
from exudyn_twt.element.mesh import NodeCoordinates, ShearField
from exudyn_twt.element.core.records import TrackSolveError, _Context, _Evaluation, _Inertia


_GAUSS_WHEEL = np.polynomial.legendre.leggauss(4)


def _node_lengths(d: np.ndarray) -> np.ndarray:
    """Length each node stands for: the mean of its two elements' ``d`` (rows), half the
    end element at A and B (also for the rows of d's derivatives)."""
    out = np.empty((d.shape[0] + 1,) + d.shape[1:])
    out[0], out[-1] = 0.5 * d[0], 0.5 * d[-1]
    out[1:-1] = 0.5 * (d[:-1] + d[1:])
    return out


def _element_sums(index: np.ndarray, values: np.ndarray, n_el: int) -> np.ndarray:
    """Sum rows of ``values`` that share an element ``index`` (sorted ascending)."""
    out = np.zeros((n_el, values.shape[1]))
    if index.size:
        starts = np.flatnonzero(np.concatenate(([True], index[1:] != index[:-1])))
        out[index[starts]] = np.add.reduceat(values, starts, axis=0)
    return out


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


class StringWheelLaws:
    """Track law, wheel contact, kink springs and node inertia of `TrackSegment`."""

    def _inertia(self, coords: NodeCoordinates, sigma_A: float, dL: np.ndarray, dsig: np.ndarray,
                 d: np.ndarray, dd_dq: np.ndarray, dt: float) -> _Inertia:
        """Lumped node masses and the backward-Euler predicted positions of this step
        (`_element_laws.node_inertia`, `_element_laws.predicted_position` per node)."""
        cm = self._committed
        mu = self.track.mass_per_length
        m = d.size + 1
        lbar, dlbar = _node_lengths(d), _node_lengths(dd_dq)
        labels = sigma_A + coords.s
        dlabel = (coords.a[:, None] * dL[None, :] + (1.0 + coords.b)[:, None] * dsig[None, :])
        lab_c = np.ascontiguousarray(cm.labels, dtype=float)
        nodes_c = np.ascontiguousarray(cm.nodes, dtype=float)
        vel_c = np.ascontiguousarray(cm.velocities, dtype=float)
        yhat = np.empty((m, 2))
        slope = np.empty((m, 2))
        stiff = np.empty(m)
        dstiff = np.empty(m)
        for i in range(m):
            yhat[i, 0], yhat[i, 1], slope[i, 0], slope[i, 1] = predicted_position(float(labels[i]), lab_c, nodes_c,
                                                                                  vel_c, dt)
            stiff[i], dstiff[i] = node_inertia(mu, float(lbar[i]), dt)
        return _Inertia(stiffness=stiff, dstiffness_dq=dstiff[:, None] * dlbar, yhat=yhat,
                        dyhat_dq=slope[:, :, None] * dlabel[:, None, :])

    def _kink_stiffness(self, d: np.ndarray, dd_dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rotational spring per node [N m/rad] and its derivative by q (theory.md Sec. 13).

        Pitch track: the pin stiffness at every node. Band: EI / l_bar with l_bar the mean
        unstretched length of the node's two elements (half the end element at A and B),
        the discrete elastica.
        """
        tr = self.track
        lbar, dlbar = _node_lengths(d), _node_lengths(dd_dq)
        k = np.empty(lbar.size)
        dk = np.empty(lbar.size)
        for i in range(lbar.size):
            k[i], dk[i] = kink_stiffness(tr.is_pitch, tr.bending_stiffness, tr.pin_stiffness, float(lbar[i]))
        return k, dk[:, None] * dlbar

    def _evaluate(self, Y: np.ndarray, ctx: _Context, shear: ShearField) -> _Evaluation:
        """Nodal forces P (m, 2) with their position derivatives as 2x2 blocks.

        ``D[k] = dP_k/dy_k``, ``U[e] = dP_e/dy_{e+1}``, ``Lo[e] = dP_{e+1}/dy_e``. The
        intermediate per-point data are kept so that `_sensitivities` can add the
        derivatives with respect to q and qdot at the converged state without
        evaluating again.
        """
        tr = self.track
        (P, D, U, Lo, T, Tp, lam, unit, kneg, any_negative, pe, pw, Fa, Fb, Ga, Gb, status) = \
            _kernels.string_and_wheels(Y, ctx.d, tr.EA, tr.compression_ratio, tr.compression_transition,
                                       tr.mass_per_length * self.gravity, ctx.centres, self.radii,
                                       self.k_wheel, *_GAUSS_WHEEL)
        if status:
            raise TrackSolveError(f"{self.name}: nodes {status - 1} and {status} coincide (element of zero length)")
        # Newton uses a tangent without the negative geometric stiffness of compressed
        # (slack) elements; the condensed Jacobian uses the exact one
        out = _Evaluation(P=P, D=D, U=U, Lo=Lo, T=T, Tp=Tp, lam=lam, e=unit, kneg=kneg if any_negative else None,
                          wheel=(pe, pw, Fa, Fb, Ga, Gb) if pe.size else None)
        if self._bend:
            out.bend = _kernels.bending(Y, ctx.kb, ctx.t[0], ctx.t[1], P, D, U, Lo)
        if ctx.inertia is not None:
            inr = ctx.inertia
            P[1:-1] -= inr.stiffness[1:-1, None] * (Y[1:-1] - inr.yhat[1:-1])
            D[1:-1, 0, 0] -= inr.stiffness[1:-1]
            D[1:-1, 1, 1] -= inr.stiffness[1:-1]
        if self.has_ground:
            out.ground = self._ground(Y, ctx, shear, P, D, U, Lo)
        return out

    def _sensitivities(self, ev: _Evaluation, ctx: _Context) -> None:
        """Add to ``ev`` the derivatives of the nodal and wheel forces with respect to the
        element lengths d, the wheel centres c and, through the shear displacement, q
        and qdot (all at fixed node positions)."""
        d = ctx.d
        n_el = d.size
        m = n_el + 1
        N = self.n_wheels
        nq = 3 * N
        dPdd = np.zeros((n_el, 2, 2))    # [e, node a/b, component]
        dTdd = -ev.Tp * ev.lam / d
        dPdd[:, 0, :] += dTdd[:, None] * ev.e
        dPdd[:, 1, :] -= dTdd[:, None] * ev.e
        w = self.track.mass_per_length * self.gravity
        dPdd[:, :, 1] -= 0.5 * w
        dPdc = np.zeros((m, 2, N, 2))
        C = np.zeros((N, 2))
        dCdY = np.zeros((N, 2, m, 2))
        dCdc = np.zeros((N, 2, N, 2))
        dCdd = np.zeros((N, 2, n_el))
        wheel = ev.wheel
        if wheel is not None:
            ei, wi, Fa, Fb, Ga, Gb = wheel
            de = d[ei][:, None]
            Fs = Fa + Fb
            np.add.at(dPdd, (ei, 0), Fa / de)
            np.add.at(dPdd, (ei, 1), Fb / de)
            np.add.at(dPdc, (ei, slice(None), wi), -Ga)
            np.add.at(dPdc, (ei + 1, slice(None), wi), -Gb)
            np.add.at(C, wi, -Fs)
            np.add.at(dCdY, (wi, slice(None), ei), -Ga)
            np.add.at(dCdY, (wi, slice(None), ei + 1), -Gb)
            np.add.at(dCdc, (wi, slice(None), wi), Ga + Gb)
            np.add.at(dCdd, (wi, slice(None), ei), -Fs / de)
        dPdq_j = np.zeros((m, 2, nq))
        dPdqd_j = np.zeros((m, 2, nq))
        g = ev.ground
        if g is not None and g.points is not None:
            self._ground_sensitivities(g.points, ctx, dPdd, dPdq_j, dPdqd_j)
        ev.dPdd, ev.dPdc, ev.dPdq_j, ev.dPdqd_j = dPdd, dPdc, dPdq_j, dPdqd_j
        ev.C, ev.dCdY, ev.dCdc, ev.dCdd = C, dCdY, dCdc, dCdd

    def _bending_sensitivity(self, ev: _Evaluation, ctx: _Context, dPdq: np.ndarray) -> None:
        """Add the kink springs' dP/dq at fixed node positions to ``dPdq`` (m, 2, 3N) in place
        (theory.md Sec. 13): a band's EI / l_bar follows the element lengths, and the end
        springs act against the rim tangents, which turn with beta."""
        m = dPdq.shape[0]
        bend = ev.bend
        psi, grad = bend[2], bend[3]
        kb = ctx.kb
        if not self.track.is_pitch:          # EI / l_bar follows the element lengths
            G = -psi[:, None, None] * grad
            dk = ctx.dkb_dq
            dPdq[:-1] += G[1:, 0, :, None] * dk[1:, None, :]
            dPdq += G[:, 1, :, None] * dk[:, None, :]
            dPdq[1:] += G[:-1, 2, :, None] * dk[:-1, None, :]
        # the end springs act against the rim tangent, whose angle is beta + pi/2
        dbeta = ctx.dbeta_dq
        dPdq[0] += kb[0] * grad[0, 1][:, None] * dbeta[None, :]
        dPdq[1] += kb[0] * grad[0, 2][:, None] * dbeta[None, :]
        dPdq[m - 2] -= kb[-1] * grad[-1, 0][:, None] * dbeta[None, :]
        dPdq[m - 1] -= kb[-1] * grad[-1, 1][:, None] * dbeta[None, :]

    def _inertia_sensitivity(self, Y: np.ndarray, ctx: _Context, dPdq: np.ndarray) -> None:
        """Add the node inertia's dP/dq at fixed node positions (the predicted positions and
        the lumped masses follow q) to ``dPdq`` in place (theory.md Sec. 15)."""
        inr = ctx.inertia
        dPdq[1:-1] += inr.stiffness[1:-1, None, None] * inr.dyhat_dq[1:-1]
        dPdq[1:-1] -= (Y[1:-1] - inr.yhat[1:-1])[:, :, None] * inr.dstiffness_dq[1:-1, None, :]

    def _end_spring_torques(self, ev: _Evaluation, ctx: _Context, ends: dict, F: np.ndarray, Fq: np.ndarray,
                            Fu: np.ndarray) -> None:
        """The end kink springs' reaction torques on the first and last wheel, added to the
        wheel forces F (N, 3), their q-derivatives Fq (N, 3, 3N) and node-position
        derivatives Fu (N, 3, m, 2) in place (theory.md Sec. 13). ``ends``: prescribed end
        node -> its dy/dq."""
        N = F.shape[0]
        m = Fu.shape[2]
        psi, grad = ev.bend[2], ev.bend[3]
        kb = ctx.kb
        # the end springs' reaction torques on the first and last wheel
        # (wheel, sign of its torque, end node, dpsi/dbeta, dpsi/dy of the end element's nodes)
        torque_end = ((0, 1.0, 0, -1.0, grad[0, 1:], range(0, 2)),
                      (N - 1, -1.0, m - 1, 1.0, grad[-1, :2], range(m - 2, m)))
        for w, sign, i, dpsi_dbeta, gr, nodes in torque_end:
            kw = sign * kb[i]
            F[w, 2] += kw * psi[i]
            Fq[w, 2] += kw * dpsi_dbeta * ctx.dbeta_dq + sign * psi[i] * ctx.dkb_dq[i]
            for gk, node in zip(gr, nodes):
                if node in ends:
                    Fq[w, 2] += kw * (gk @ ends[node])
                else:
                    Fu[w, 2, node] += kw * gk
