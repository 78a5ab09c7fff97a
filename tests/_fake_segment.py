"""A stand-in with the TrackSegment API, for testing the Exudyn adapter.

Physics (smooth, nonlinear, with history, analytic derivatives):

- ground contact under each wheel: sinkage delta_i = z_g - (Z_i - r); vertical force
  F_Z = k_g * s(delta)^1.5 + c_g * sigma(delta) * (-Zdot), with s the smooth ramp
  s(x) = (x + sqrt(x^2 + e^2)) / 2 and sigma = s';
- shear: j_i = j_committed_i + v_slip_i * dt, v_slip = Xdot + r * phidot (rim velocity
  at the contact point); F_X = -mu * k_g s^1.5 * tanh(j / K); torque M = r * F_X;
- a tension-only-ish link between consecutive wheels: T = (EA / L0) s(X_{i+1} - X_i - L0),
  pulling the wheels together.

History: the committed shear displacement j per wheel and a commit counter; ``solve``
never changes it.  ``fail_if`` (callable(q) -> bool) makes ``solve`` raise
:class:`FakeSolveError` (with a ``residual``) to test error reporting.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


class FakeSolveError(RuntimeError):
    def __init__(self, msg, residual):
        super().__init__(msg)
        self.residual = residual


@dataclass
class FakeSolution:
    forces: np.ndarray
    jacobian: np.ndarray
    damping: np.ndarray
    nodes: np.ndarray
    tension: np.ndarray
    ground: dict
    ground_force: np.ndarray
    converged: bool = True
    iterations: int = 1
    residual: float = 0.0
    j_trial: np.ndarray = field(default=None)
    dt: float = 0.0


def _ramp(x, e):
    r = np.sqrt(x * x + e * e)
    s = 0.5 * (x + r)
    ds = 0.5 * (1.0 + x / r)
    d2s = 0.5 * e * e / r ** 3
    return s, ds, d2s


class FakeSegment:
    def __init__(self, n_wheels=2, radius=0.3, z_ground=0.0, k_g=2e6, c_g=2e3, mu=0.5, K=0.02,
                 EA=1e6, L0=None, eps=1e-4, q_ref=None, fail_if=None):
        self.n_wheels = int(n_wheels)
        self.r = float(radius)
        self.zg = float(z_ground)
        self.k_g, self.c_g, self.mu, self.K = float(k_g), float(c_g), float(mu), float(K)
        self.EA = float(EA)
        self.eps = float(eps)
        if L0 is None:
            L0 = 1.0 if q_ref is None else float(np.min(np.diff(np.asarray(q_ref)[:, 0])))
        self.L0 = float(L0)
        self.j = np.zeros(self.n_wheels)
        self.commits = 0
        self.commit_log = []       # (dt, j) at each commit
        self.solve_log = []        # dt of each solve
        self.fail_if = fail_if

    # the API -----------------------------------------------------------------
    def solve(self, q, qdot=None, dt=0.0):
        q = np.asarray(q, dtype=float).reshape(self.n_wheels, 3)
        v = np.zeros_like(q) if qdot is None else np.asarray(qdot, dtype=float).reshape(self.n_wheels, 3)
        dt = float(dt)
        self.solve_log.append(dt)
        if self.fail_if is not None and self.fail_if(q):
            raise FakeSolveError("fake Newton diverged", residual=1.5e3)
        N, r, e = self.n_wheels, self.r, self.eps
        F = np.zeros((N, 3))
        J = np.zeros((3 * N, 3 * N))
        D = np.zeros((3 * N, 3 * N))
        j_trial = np.zeros(N)
        p = np.zeros(N)
        sink = np.zeros(N)
        for i in range(N):
            X, Z, _ = q[i]
            Xd, Zd, phid = v[i]
            delta = self.zg - (Z - r)
            s, ds, d2s = _ramp(delta, e)
            # elastic normal force and derivative d/dZ (d delta / dZ = -1)
            fn = self.k_g * s ** 1.5
            dfn_dZ = -1.5 * self.k_g * np.sqrt(s) * ds
            # contact damping
            fd = -self.c_g * ds * Zd
            dfd_dZ = self.c_g * d2s * Zd
            dfd_dZd = -self.c_g * ds
            F[i, 1] = fn + fd
            J[3 * i + 1, 3 * i + 1] += dfn_dZ + dfd_dZ
            D[3 * i + 1, 3 * i + 1] += dfd_dZd
            # shear
            vs = Xd + r * phid
            jj = self.j[i] + vs * dt
            j_trial[i] = jj
            th = np.tanh(jj / self.K)
            dth = (1.0 - th * th) / self.K
            fx = -self.mu * fn * th
            F[i, 0] += fx
            F[i, 2] += r * fx
            dfx_dZ = -self.mu * dfn_dZ * th
            dfx_dj = -self.mu * fn * dth
            for row, fac in ((3 * i, 1.0), (3 * i + 2, r)):
                J[row, 3 * i + 1] += fac * dfx_dZ
                D[row, 3 * i + 0] += fac * dfx_dj * dt
                D[row, 3 * i + 2] += fac * dfx_dj * dt * r
            p[i] = fn
            sink[i] = delta
        T = np.zeros(max(N - 1, 0))
        for i in range(N - 1):
            d = q[i + 1, 0] - q[i, 0] - self.L0
            s, ds, _ = _ramp(d, 1e-4)
            Ti = self.EA / self.L0 * s
            dT = self.EA / self.L0 * ds
            T[i] = Ti
            F[i, 0] += Ti
            F[i + 1, 0] -= Ti
            a, b = 3 * i, 3 * (i + 1)
            J[a, a] += -dT
            J[a, b] += dT
            J[b, a] += dT
            J[b, b] += -dT
        nodes = np.column_stack([q[:, 0], q[:, 1] - r])
        ground = {"x": nodes[:, 0].copy(), "sinkage": sink, "pressure": p / 0.1,
                  "shear": -self.mu * p * np.tanh(j_trial / self.K) / 0.1}
        return FakeSolution(forces=F, jacobian=J, damping=D, nodes=nodes, tension=T, ground=ground,
                            ground_force=-np.array([F[:, 0].sum(), F[:, 1].sum()]),
                            j_trial=j_trial, dt=dt)

    def commit(self, sol):
        self.j = np.array(sol.j_trial, dtype=float)
        self.commits += 1
        self.commit_log.append((sol.dt, self.j.copy()))


class WrongSign:
    """Wrap a segment and flip the sign of its Jacobian and damping (guard test)."""

    def __init__(self, seg):
        self.seg = seg
        self.n_wheels = seg.n_wheels

    def solve(self, q, qdot=None, dt=0.0):
        sol = self.seg.solve(q, qdot, dt)
        sol.jacobian = -np.asarray(sol.jacobian)
        sol.damping = -np.asarray(sol.damping)
        return sol

    def commit(self, sol):
        self.seg.commit(sol)
