"""Compiled map of a 3D state to a track side's plane (`exudyn_twt.adapter.three_d`).

One call per force or Jacobian evaluation: the element runs thousands of times per
simulated second, and the same map in small numpy calls cost 440 us per call (2.3 s of a
6.6 s run of the 3D M1A1, measured); this is a few microseconds.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

NC = 7


@njit(cache=True, error_model="numpy", fastmath=False)
def _rotation(e0, e1, e2, e3, A):
    A[0, 0] = 1.0 - 2.0 * (e2 * e2 + e3 * e3)
    A[0, 1] = 2.0 * (e1 * e2 - e0 * e3)
    A[0, 2] = 2.0 * (e1 * e3 + e0 * e2)
    A[1, 0] = 2.0 * (e1 * e2 + e0 * e3)
    A[1, 1] = 1.0 - 2.0 * (e1 * e1 + e3 * e3)
    A[1, 2] = 2.0 * (e2 * e3 - e0 * e1)
    A[2, 0] = 2.0 * (e1 * e3 - e0 * e2)
    A[2, 1] = 2.0 * (e2 * e3 + e0 * e1)
    A[2, 2] = 1.0 - 2.0 * (e1 * e1 + e2 * e2)


@njit(cache=True, error_model="numpy", fastmath=False)
def plane_map(c, ct, n, y_s, origin_c, heading_c, body_vector, alpha_c, phi_c, qa, va, gn, gx, lat, frame):
    """In-plane states ``qa`` (n, 3) and rates ``va`` of the wheels, the Euler-parameter rows
    ``gn`` (n, 4) of the map (d phi / d ep = n^T G) and ``gx`` (n, 4) = e_x^T G, the wheels'
    lateral velocities ``lat`` (n) along e_y, and ``frame`` = (origin (2), heading (2), alpha (n),
    phi (n)) of this state. Returns False if the hull's x axis is vertical."""
    A = np.empty((3, 3))
    h = n * NC
    # the rotations of the unit Euler parameters: Exudyn's iterates satisfy |ep| = 1 only at
    # convergence, and the map's Jacobian (the rate map n^T G) says the state does not change
    # along ep itself; with the raw ep in the rotation matrix phi and X did, and Exudyn's Newton
    # converged linearly (2.83 instead of 2.14 iterations per step, docs/three-d.md)
    u = 1.0 / math.sqrt(c[h + 3] * c[h + 3] + c[h + 4] * c[h + 4] + c[h + 5] * c[h + 5] + c[h + 6] * c[h + 6])
    _rotation(c[h + 3] * u, c[h + 4] * u, c[h + 5] * u, c[h + 6] * u, A)
    hx0 = A[0, 0]
    hx1 = A[1, 0]
    norm = math.sqrt(hx0 * hx0 + hx1 * hx1)
    if not norm > 1e-9:
        return False
    ex0 = hx0 / norm
    ex1 = hx1 / norm
    P0 = c[h] + y_s * A[0, 1]
    P1 = c[h + 1] + y_s * A[1, 1]
    XP = (P0 - origin_c[0]) * heading_c[0] + (P1 - origin_c[1]) * heading_c[1]
    O0 = P0 - XP * ex0
    O1 = P1 - XP * ex1
    frame[0] = O0
    frame[1] = O1
    frame[2] = ex0
    frame[3] = ex1
    n0 = ex1                      # n = e_x x e_z = -e_y
    n1 = -ex0
    for i in range(n):
        k = i * NC
        e0 = c[k + 3]
        e1 = c[k + 4]
        e2 = c[k + 5]
        e3 = c[k + 6]
        qa[i, 0] = (c[k] - O0) * ex0 + (c[k + 1] - O1) * ex1
        qa[i, 1] = c[k + 2]
        u = 1.0 / math.sqrt(e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
        _rotation(e0 * u, e1 * u, e2 * u, e3 * u, A)
        b0 = A[0, 0] * body_vector[i, 0] + A[0, 1] * body_vector[i, 1] + A[0, 2] * body_vector[i, 2]
        b1 = A[1, 0] * body_vector[i, 0] + A[1, 1] * body_vector[i, 1] + A[1, 2] * body_vector[i, 2]
        b2 = A[2, 0] * body_vector[i, 0] + A[2, 1] * body_vector[i, 1] + A[2, 2] * body_vector[i, 2]
        alpha = math.atan2(b2, b0 * ex0 + b1 * ex1)
        turn = alpha - alpha_c[i] + math.pi
        turn = turn - 2.0 * math.pi * math.floor(turn / (2.0 * math.pi)) - math.pi
        phi = phi_c[i] + turn
        qa[i, 2] = phi
        frame[4 + i] = alpha
        frame[4 + n + i] = phi
        # n^T G with G = 2 [[-e1, e0, -e3, e2], [-e2, e3, e0, -e1], [-e3, -e2, e1, e0]] (n_z = 0)
        gn[i, 0] = 2.0 * (-e1 * n0 - e2 * n1)
        gn[i, 1] = 2.0 * (e0 * n0 + e3 * n1)
        gn[i, 2] = 2.0 * (-e3 * n0 + e0 * n1)
        gn[i, 3] = 2.0 * (e2 * n0 - e1 * n1)
        # e_x^T G: the roll moment's action on the Euler parameters
        gx[i, 0] = 2.0 * (-e1 * ex0 - e2 * ex1)
        gx[i, 1] = 2.0 * (e0 * ex0 + e3 * ex1)
        gx[i, 2] = 2.0 * (-e3 * ex0 + e0 * ex1)
        gx[i, 3] = 2.0 * (e2 * ex0 - e1 * ex1)
        lat[i] = -ct[k] * ex1 + ct[k + 1] * ex0            # v . e_y, e_y = (-ex1, ex0, 0)
        va[i, 0] = ct[k] * ex0 + ct[k + 1] * ex1
        va[i, 1] = ct[k + 2]
        va[i, 2] = gn[i, 0] * ct[k + 3] + gn[i, 1] * ct[k + 4] + gn[i, 2] * ct[k + 5] + gn[i, 3] * ct[k + 6]
    return True


@njit(cache=True, error_model="numpy", fastmath=False)
def map_forces(f, n, ex0, ex1, gn, out):
    """Generalized forces ``out`` (7 (n + 1)) = B^T f of the planar forces ``f`` (3 n)."""
    out[:] = 0.0
    for i in range(n):
        k = i * NC
        out[k] = f[3 * i] * ex0
        out[k + 1] = f[3 * i] * ex1
        out[k + 2] = f[3 * i + 1]
        for j in range(4):
            out[k + 3 + j] = f[3 * i + 2] * gn[i, j]


@njit(cache=True, error_model="numpy", fastmath=False)
def map_jacobian(J, D, a, b, n, ex0, ex1, gn, out):
    """``out`` (7 (n + 1))^2 = B^T (a J + b D) B with B the map of :func:`plane_map`
    (rows: X = e_x . p, Z = p_z, phi = n^T G ep of each wheel); D may be empty (b ignored)."""
    m = 3 * n
    M = a * J
    if D.shape[0] == m and b != 0.0:
        M = M + b * D
    # C = M B (m x 7(n+1)), column by column of B's non-zeros
    out[:, :] = 0.0
    C = np.zeros((m, NC * (n + 1)))
    for i in range(n):
        k = i * NC
        for r in range(m):
            mx = M[r, 3 * i]
            C[r, k] = mx * ex0
            C[r, k + 1] = mx * ex1
            C[r, k + 2] = M[r, 3 * i + 1]
            mp = M[r, 3 * i + 2]
            for j in range(4):
                C[r, k + 3 + j] = mp * gn[i, j]
    for i in range(n):
        k = i * NC
        for col in range(NC * (n + 1)):
            cx = C[3 * i, col]
            out[k, col] = cx * ex0
            out[k + 1, col] = cx * ex1
            out[k + 2, col] = C[3 * i + 1, col]
            cp = C[3 * i + 2, col]
            for j in range(4):
                out[k + 3 + j, col] = cp * gn[i, j]


@njit(cache=True, error_model="numpy", fastmath=False)
def map_lateral_forces(Fy, Mx, n, ex0, ex1, gx, out):
    """Add the lateral forces ``Fy`` (n) along e_y on the wheel centres and the roll moments ``Mx``
    (n) about e_x to the generalized forces ``out`` (7 (n + 1))."""
    for i in range(n):
        k = i * NC
        out[k] += -Fy[i] * ex1
        out[k + 1] += Fy[i] * ex0
        for j in range(4):
            out[k + 3 + j] += Mx[i] * gx[i, j]


@njit(cache=True, error_model="numpy", fastmath=False)
def map_lateral_jacobian(Jl, Jdl, Dl, Cl, a, b, n, ex0, ex1, gn, out):
    """Add to ``out`` the lateral shear's Jacobian terms, B_y^T (a Jl + b Jdl) B + b B_y^T Dl B_y
    + b B^T Cl B_y, with B the in-plane map (:func:`plane_map`) and B_y the rows v . e_y of the
    wheels (Jl, Jdl (n, 3n) d F_y / d q, d qdot; Dl (n, n) d F_y / d v_y; Cl (3n, n) d f / d v_y)."""
    ey0 = -ex1
    ey1 = ex0
    for i in range(n):
        ki = i * NC
        for jw in range(n):
            kj = jw * NC
            # B_y^T (a Jl + b Jdl) B: row block of wheel i (its x, y columns), columns of wheel jw
            mx = a * Jl[i, 3 * jw] + b * Jdl[i, 3 * jw]
            mz = a * Jl[i, 3 * jw + 1] + b * Jdl[i, 3 * jw + 1]
            mp = a * Jl[i, 3 * jw + 2] + b * Jdl[i, 3 * jw + 2]
            d = b * Dl[i, jw]
            for r, e in ((0, ey0), (1, ey1)):
                out[ki + r, kj] += e * (mx * ex0 + d * ey0)
                out[ki + r, kj + 1] += e * (mx * ex1 + d * ey1)
                out[ki + r, kj + 2] += e * mz
                for j in range(4):
                    out[ki + r, kj + 3 + j] += e * mp * gn[jw, j]
            # b B^T Cl B_y: rows of wheel i's in-plane coordinates, columns of wheel jw's x, y
            cx = b * Cl[3 * i, jw]
            cz = b * Cl[3 * i + 1, jw]
            cp = b * Cl[3 * i + 2, jw]
            for cc, e in ((0, ey0), (1, ey1)):
                out[ki, kj + cc] += cx * ex0 * e
                out[ki + 1, kj + cc] += cx * ex1 * e
                out[ki + 2, kj + cc] += cz * e
                for j in range(4):
                    out[ki + 3 + j, kj + cc] += cp * gn[i, j] * e
