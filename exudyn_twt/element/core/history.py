"""Mesh and history of the segment: the predictor from the committed or last trial state,
the cold first guess, and the commit (shear field, node velocities, re-mesh).

docs/theory.md Sec. 7 (shear displacement history), Sec. 8 (meshes, paper Sec. 3,
Eq. 21-22), Sec. 9 (predictor), Sec. 15 (committed node velocities).
"""
from __future__ import annotations

import math

import numpy as np

from exudyn_twt.element import _fast
from exudyn_twt.element.mesh import ShearField
from exudyn_twt.element.core.records import SegmentSolution, _Base, _Committed, _Context


_NO_DRIFT = np.empty((0, 2))


def _same_step(dt: float | None, dt_c: float) -> bool:
    """dt [s] is a time step of the committed step's length dt_c > 0 (to 1e-9: an integrator's
    t_(n+1) - t_n of a fixed step may differ from it in the last bits)."""
    return dt is not None and dt_c > 0.0 and abs(dt - dt_c) <= 1e-9 * dt_c


class MeshHistory:
    """Predictor, first guess and `commit` of `TrackSegment`."""

    history_predictor: bool = True
    """Start a step's first solve from the committed nodes moved by the history drift
    (`_fast.history_drift`); False: from the committed nodes (the first-order predictor alone)."""

    @property
    def mesh(self):
        """The committed mesh (topology fixed until the next `commit`)."""
        return self._committed.mesh

    @property
    def shear_field(self) -> ShearField:
        """The committed shear-displacement field on material points."""
        return self._committed.shear

    def _base(self, q: np.ndarray, dists: tuple[float, float] | None = None,
              dt: float | None = None) -> _Base | None:
        """The state the predictor starts from: the committed solution or, if closer in q
        (max-norm), the last trial solution since the commit; None without sensitivities
        (then a trial within 1e-3 L of q, else the cold guess). ``dists``: the max-norms
        |q - trial q|, |q - committed q| if known (`_fast.input_check`). A step ``dt`` [s]
        equal to the committed one starts from the committed nodes moved by the history
        drift (`_fast.history_drift`), any other from the committed nodes."""
        cm = self._committed
        base = None
        if cm.du_dq is not None:
            cb = self.__dict__.get("_committed_base")
            if cb is None or cb[0] is not cm:       # built once per commit
                plain = _Base(q=cm.q, qdot=cm.qdot, nodes=cm.nodes, du_dq=cm.du_dq, du_dqdot=cm.du_dqdot,
                              labels=cm.labels, same_topology=cm.same_topology)
                cb = self._committed_base = (cm, plain, plain if cm.start is None else plain._replace(nodes=cm.start))
            base = cb[2] if _same_step(dt, cm.dt) else cb[1]
        tr = self._trial
        if self.warm_start and tr is not None and self._trial_serial == cm.serial:
            if dists is None:
                dist = float(np.max(np.abs(q - tr.q)))
            else:
                dist = dists[0]
            # without committed sensitivities the reference start is the cold guess, robust for
            # any q: a first-order trial predictor replaces it only close to the trial
            if base is not None:
                near = dist < (float(np.max(np.abs(q - cm.q))) if dists is None else dists[1])
            else:
                near = dist <= 1e-3 * self.length_ref
            if near:
                base = tr
        return base

    def _remember_trial(self, q, qdot, Y, du_dq, du_dqdot) -> None:
        # a forces-only solve carries its base's sensitivities: after a re-mesh those belong to
        # the old mesh, and a predictor from them would not fit the new nodes
        if du_dq is None or du_dq.shape[0] != 2 * (Y.shape[0] - 2):
            return
        self._trial = _Base(q, qdot, Y, du_dq, du_dqdot, None, True)
        self._trial_serial = self._committed.serial

    def _initial_nodes(self, ctx: _Context, base: _Base | None = None) -> np.ndarray:
        cm = self._committed
        s = ctx.coords.s
        frac = s / ctx.L
        if base is not None:
            # first-order predictor from the base solution's sensitivities
            Y = base.nodes.copy()
            du = base.du_dq @ (ctx.q - base.q).ravel() + base.du_dqdot @ (ctx.qdot - base.qdot).ravel()
            Y[1:-1] += du.reshape(-1, 2)
            if not base.same_topology:
                # a pin entered or left at the last commit: the surviving pins keep their
                # predicted positions, new nodes are placed by material label along the
                # predicted polygon (its ends at the new A and B)
                Y[0], Y[-1] = ctx.A, ctx.B
                lab = base.labels.copy()
                lab[0], lab[-1] = ctx.sigma_A, ctx.sigma_A + ctx.L
                lab = np.maximum.accumulate(lab)
                new_lab = ctx.sigma_A + s
                Y = np.stack([np.interp(new_lab, lab, Y[:, 0]), np.interp(new_lab, lab, Y[:, 1])], axis=1)
        elif cm.nodes is not None:
            fc = cm.s / cm.L
            Y = np.stack([np.interp(frac, fc, cm.nodes[:, 0]), np.interp(frac, fc, cm.nodes[:, 1])], axis=1)
            Y += (1.0 - frac)[:, None] * (ctx.A - cm.A)[None, :] + frac[:, None] * (ctx.B - cm.B)[None, :]
        else:
            chord = ctx.B - ctx.A
            lc = math.hypot(*chord)
            Y = self._hanging_guess(ctx, frac, chord, lc)
            # nodes start on or above the terrain surface (a guess sunk into the soil meets
            # large pressures before the track has any tension to resist them)
            if self.has_ground:
                Y[1:-1, 1] = np.maximum(Y[1:-1, 1], self.terrain.height(Y[1:-1, 0]))
            # nodes inside a wheel start on its rim
            for c, r in zip(ctx.centres, self.radii):
                rel = Y - c
                rho = np.hypot(rel[:, 0], rel[:, 1])
                inside = (rho < r) & (rho > 0.0)
                Y[inside] = c + rel[inside] * (r / rho[inside])[:, None]
        Y[0] = ctx.A
        Y[-1] = ctx.B
        return Y

    def _hanging_guess(self, ctx: _Context, frac: np.ndarray, chord: np.ndarray, lc: float) -> np.ndarray:
        """Nodes of an inextensible catenary (or, without weight, a parabola) from A to B.

        Its length is the stretched length under its own horizontal tension H = w a, so
        the first Newton iterate starts taut and near the answer for a hanging span.
        """
        w = self.track.mass_per_length * self.gravity
        l, h = float(chord[0]), float(chord[1])

        def catenary(arc: float):
            if arc * arc - h * h <= l * l * (1.0 + 1e-12):
                return None, None
            lhs = math.sqrt(arc * arc - h * h)
            lo_a, hi_a = l * 1e-4, l * 1e6               # 2 a sinh(l / 2a) decreases in a
            while hi_a / lo_a > 1.0 + 1e-12:
                a = math.sqrt(lo_a * hi_a)
                if 2.0 * a * math.sinh(min(l / (2.0 * a), 700.0)) > lhs:
                    lo_a = a
                else:
                    hi_a = a
            x0 = 0.5 * l - a * math.atanh(h / arc)
            s_start = a * math.sinh(-x0 / a)
            x = x0 + a * np.arcsinh((s_start + frac * arc) / a)
            z = a * (np.cosh((x - x0) / a) - math.cosh(x0 / a))
            return ctx.A[None, :] + np.column_stack([x, z]), a

        if w > 0.0 and l > 0.0:
            arc = ctx.L
            Y, a = catenary(arc)
            for _ in range(4):
                if Y is None:
                    break
                desired = ctx.L * (1.0 + w * a / self.track.EA)   # stretched under H = w a
                polygon = float(np.sum(np.hypot(*np.diff(Y, axis=0).T)))
                arc += desired - polygon
                Y, a = catenary(arc)
            if Y is not None:
                return Y
        Y = ctx.A[None, :] + frac[:, None] * chord[None, :]
        if ctx.L > lc:
            sag = math.sqrt(3.0 * lc * (ctx.L - lc) / 8.0)
            Y[:, 1] -= 4.0 * sag * frac * (1.0 - frac)
        return Y

    def _commit_terrain_of(self) -> tuple:
        """The terrain as the compiled commit takes it (breakpoints, slopes, piece origins)."""
        ct = getattr(self, "_commit_terrain", None)
        if ct is None:
            ct = (np.asarray(self.terrain.x, float), self._tslope, np.asarray(self.terrain._x0, float),
                  np.asarray(self.terrain._z0, float))
        return ct

    def commit(self, sol: SegmentSolution) -> None:
        """Accept ``sol`` as the end of a time step.

        Advances the shear displacement of the material points in ground contact by
        their slip over the step (reset to zero for points off the ground), stores the
        node positions for the next warm start and, for an adaptive pitch mesh,
        re-meshes: the set of pins inside the segment is updated for the next step.
        With soil memory, also writes the memory (`_commit_memory`).
        """
        st = sol._state
        cm = self._committed
        if st is None or st.serial != cm.serial:
            raise ValueError("commit() needs a solution of this segment computed since its last commit")
        cx = getattr(st, "_cx", None)
        if cx is not None:
            # a fast-path solution: the kernel's context vector (A, B, vA, vB, L, sigma_A),
            # read without building its _StepContext (one commit per step)
            q, qdot, dt = st._q, st._qdot, float(st._dt)
            A, B, vA, vB = cx[0:2], cx[2:4], cx[4:6], cx[6:8]
            L, sigma_A = float(cx[8]), float(cx[9])
        else:
            ctx = st.ctx
            q, qdot, dt, A, B, vA, vB = ctx.q, ctx.qdot, float(ctx.dt), ctx.A, ctx.B, ctx.vA, ctx.vB
            L, sigma_A = float(ctx.L), float(ctx.sigma_A)
        shear = cm.shear
        if self._memory is not None:
            shear = self._commit_memory(sol, st.ctx, shear)
        elif self.has_ground and self._fast_ok:
            first, jnew = _fast.commit_shear(sigma_A, L, dt, vA, vB, sol.s, sol.nodes, shear.spacing, shear.first,
                                             shear.values, *self._commit_terrain)
            shear = ShearField._of(shear.spacing, first, jnew)
        elif self.has_ground:
            k = shear.labels_covering(sigma_A, sigma_A + L)
            _, _, contact, jc = self._advanced_shear(st.ctx, sol, shear, k)
            jnew = np.where(contact, jc, 0.0)
            shear = ShearField(shear.spacing, int(k[0]), jnew)
        lateral = getattr(sol, "lateral", None)
        if lateral is not None and self.has_ground:
            # lateral shear (docs/theory.md "Lateral shear"): j_y advances like j_x, by v_y(X) dt
            ys = self._lateral_shear
            first, jy = _fast.commit_lateral_shear(sigma_A, L, dt, vA, vB, sol.s, sol.nodes, cm.shear.spacing,
                                                   cm.shear.first, cm.shear.values, ys.first, ys.values,
                                                   np.ascontiguousarray(q, dtype=float), lateral.velocity,
                                                   *self._commit_terrain_of(), float(self.soil.shear_modulus))
            self._lateral_shear = ShearField._of(ys.spacing, first, jy)
        elif self._lateral_shear.values.size:
            self._lateral_shear = ShearField(self._lateral_shear.spacing)
        labels = sigma_A + sol.s
        velocities = None
        if self.inertia:
            velocities = np.zeros_like(sol.nodes)
            if dt > 0.0 and cm.velocities is not None and self._fast_ok:
                velocities = _fast.commit_velocities(sol.nodes, labels, cm.labels, cm.nodes, dt)
            elif dt > 0.0 and cm.velocities is not None:
                for c in range(2):
                    velocities[:, c] = (sol.nodes[:, c] - np.interp(labels, cm.labels, cm.nodes[:, c])) / dt
        # the track slid this far through A and B in the step: a frozen pin closer than
        # twice that to an end could reach it within the next step, so it leaves now
        travel = max(abs(sigma_A - cm.sigma_A), abs(sigma_A + L - cm.sigma_A - cm.L))
        mesh = cm.mesh.remeshed(L, sigma_A, margin=2.0 * travel)
        same_topology = mesh is cm.mesh or np.array_equal(mesh.pins, cm.mesh.pins)
        drift, start = self._history_drift(cm, q, qdot, dt, sol.nodes)
        rate_nodes = None
        if self.damping_rate_order == 2 and dt > 0.0 and cm.nodes is not None:
            # the soil's second-order rate (docs/theory.md Sec. 17) reads this track and the last
            rate_nodes = np.concatenate((sol.nodes, cm.nodes))
        self._serial += 1
        self._committed = _Committed(q.copy(), sol.nodes.copy(), sol.s.copy(), L, A, B, sigma_A, mesh, shear,
                                     self._serial, qdot.copy(), st.du_dq, st.du_dqdot, labels, velocities,
                                     same_topology, dt, drift, start, rate_nodes)

    def _rate_nodes(self, dt: float) -> np.ndarray | None:
        """The committed tracks the soil's second-order rate reads for a solve of step ``dt``
        (`_Committed.rate_nodes`: this commit's nodes, then the one before's), or None where the
        rate is the backward difference over the step: order 1, no earlier commit, or a step other
        than the last one's (docs/theory.md Sec. 17)."""
        cm = self._committed
        if self.damping_rate_order != 2 or cm.rate_nodes is None or not _same_step(dt, cm.dt):
            return None
        return cm.rate_nodes

    def _history_drift(self, cm: _Committed, q: np.ndarray, qdot: np.ndarray, dt: float,
                       nodes: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The commit's history drift and the next step's predictor base (`_fast.history_drift`,
        docs/theory.md Sec. 9), or (None, None) where the last two commits do not make one:
        not two time steps of the same dt, no sensitivities, or other nodes (a re-mesh)."""
        if not (self.history_predictor and _same_step(dt, cm.dt) and cm.du_dq is not None
                and cm.qdot is not None and cm.same_topology and cm.nodes is not None
                and nodes.shape == cm.nodes.shape and cm.du_dq.shape[0] == 2 * (nodes.shape[0] - 2)):
            return None, None
        drift_c = cm.drift if cm.drift is not None else _NO_DRIFT
        return _fast.history_drift(nodes, cm.nodes, cm.du_dq, cm.du_dqdot, np.ascontiguousarray(q, dtype=float),
                                   cm.q, np.ascontiguousarray(qdot, dtype=float), cm.qdot, drift_c)
