"""Compiled inner loops of the track segment's residual and tangent (numba).

The element runs thousands of times per simulated second; written as numpy array
expressions its cost is dominated by per-call overhead (about 150 small array
operations per Newton iterate). These loops do the same arithmetic element by element.
The soil law stays a Python object (pluggable), called once per iterate on all
quadrature points between `ground_parts` and `ground_assemble`. The element's laws (track
law, wheel contact, kink springs) are those of `exudyn_twt.element._element_laws`, which the compiled
path calls too; these loops are the reference path's own.

Conventions as in `segment.py`: P (m, 2) nodal forces; D[k] = dP_k/dy_k, U[e] =
dP_e/dy_{e+1}, Lo[e] = dP_{e+1}/dy_e (2x2 blocks); element e joins nodes e and e + 1.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from exudyn_twt.element._law_modules import declare_law_modules

# the law modules the kernels below call (their stamps join this file's in numba's cache index)
_LAW_MODULES = ("exudyn_twt.element._element_laws",)
declare_law_modules(__file__, _LAW_MODULES)

from exudyn_twt.element._element_laws import kink_moment, string_pull, wheel_contact_point  # noqa: E402


@njit(cache=True, error_model="numpy")
def string_and_wheels(Y, d, EA, eps, width, weight, centres, radii, kwheel, gx, gw):
    """Internal pulls, self weight and radial wheel contact of all elements.

    Returns P, D, U, Lo, T, Tp, lam, unit, kneg, any_negative, and the wheel-contact pairs
    (element, wheel, Fa, Fb, Ga, Gb) with Fa/Fb the loads lumped to the element's nodes
    and Ga/Gb = sum W phi_a/b G. ``status`` is the first element of zero length + 1, or 0.
    """
    m = Y.shape[0]
    n = m - 1
    N = centres.shape[0]
    P = np.zeros((m, 2))
    D = np.zeros((m, 2, 2))
    U = np.zeros((n, 2, 2))
    Lo = np.zeros((n, 2, 2))
    T = np.empty(n)
    Tp = np.empty(n)
    lam = np.empty(n)
    unit = np.empty((n, 2))
    kneg = np.zeros((n, 2, 2))
    any_negative = False
    cap = n * N
    pe = np.empty(cap, np.int64)
    pw = np.empty(cap, np.int64)
    Fa = np.empty((cap, 2))
    Fb = np.empty((cap, 2))
    Ga = np.empty((cap, 2, 2))
    Gb = np.empty((cap, 2, 2))
    npair = 0
    status = 0
    ng = gx.size
    for e in range(n):
        dx = Y[e + 1, 0] - Y[e, 0]
        dz = Y[e + 1, 1] - Y[e, 1]
        ln, ex, ez, lm, t, tp, k00, k01, k11, kg00, kg01, kg11 = string_pull(dx, dz, d[e], EA, eps, width)
        if ln <= 0.0:
            status = e + 1
            break
        T[e] = t
        Tp[e] = tp
        lam[e] = lm
        unit[e, 0] = ex
        unit[e, 1] = ez
        P[e, 0] += t * ex
        P[e, 1] += t * ez
        P[e + 1, 0] -= t * ex
        P[e + 1, 1] -= t * ez
        D[e, 0, 0] -= k00
        D[e, 0, 1] -= k01
        D[e, 1, 0] -= k01
        D[e, 1, 1] -= k11
        D[e + 1, 0, 0] -= k00
        D[e + 1, 0, 1] -= k01
        D[e + 1, 1, 0] -= k01
        D[e + 1, 1, 1] -= k11
        U[e, 0, 0] += k00
        U[e, 0, 1] += k01
        U[e, 1, 0] += k01
        U[e, 1, 1] += k11
        Lo[e, 0, 0] += k00
        Lo[e, 0, 1] += k01
        Lo[e, 1, 0] += k01
        Lo[e, 1, 1] += k11
        if t < 0.0:
            any_negative = True
            kneg[e, 0, 0] = kg00
            kneg[e, 0, 1] = kg01
            kneg[e, 1, 0] = kg01
            kneg[e, 1, 1] = kg11
        if weight != 0.0:
            P[e, 1] -= 0.5 * weight * d[e]
            P[e + 1, 1] -= 0.5 * weight * d[e]
        for w in range(N):
            rax = Y[e, 0] - centres[w, 0]
            raz = Y[e, 1] - centres[w, 1]
            bq = 2.0 * (rax * dx + raz * dz)
            aq = ln * ln
            cq = rax * rax + raz * raz - radii[w] * radii[w]
            disc = bq * bq - 4.0 * aq * cq
            if disc <= 0.0:
                continue
            sq = math.sqrt(disc)
            x1 = max((-bq - sq) / (2.0 * aq), 0.0)
            x2 = min((-bq + sq) / (2.0 * aq), 1.0)
            if x2 <= x1:
                continue
            half = 0.5 * (x2 - x1)
            kw = kwheel[w]
            fs0 = fs1 = fa0 = fa1 = 0.0
            gs00 = gs01 = gs11 = 0.0
            gaa00 = gaa01 = gaa11 = 0.0
            gab00 = gab01 = gab11 = 0.0
            for k in range(ng):
                xi = x1 + half * (1.0 + gx[k])
                Wk = half * d[e] * gw[k]
                f0, f1, g00, g01, g11 = wheel_contact_point(kw, radii[w], rax + xi * dx, raz + xi * dz, Wk)
                pa = 1.0 - xi
                fs0 += f0
                fs1 += f1
                fa0 += pa * f0
                fa1 += pa * f1
                gs00 += g00
                gs01 += g01
                gs11 += g11
                gaa00 += pa * pa * g00
                gaa01 += pa * pa * g01
                gaa11 += pa * pa * g11
                gab00 += pa * xi * g00
                gab01 += pa * xi * g01
                gab11 += pa * xi * g11
            ga00 = gaa00 + gab00
            ga01 = gaa01 + gab01
            ga11 = gaa11 + gab11
            gb00 = gs00 - ga00
            gb01 = gs01 - ga01
            gb11 = gs11 - ga11
            P[e, 0] += fa0
            P[e, 1] += fa1
            P[e + 1, 0] += fs0 - fa0
            P[e + 1, 1] += fs1 - fa1
            D[e, 0, 0] += gaa00
            D[e, 0, 1] += gaa01
            D[e, 1, 0] += gaa01
            D[e, 1, 1] += gaa11
            D[e + 1, 0, 0] += gb00 - gab00
            D[e + 1, 0, 1] += gb01 - gab01
            D[e + 1, 1, 0] += gb01 - gab01
            D[e + 1, 1, 1] += gb11 - gab11
            U[e, 0, 0] += gab00
            U[e, 0, 1] += gab01
            U[e, 1, 0] += gab01
            U[e, 1, 1] += gab11
            Lo[e, 0, 0] += gab00
            Lo[e, 0, 1] += gab01
            Lo[e, 1, 0] += gab01
            Lo[e, 1, 1] += gab11
            pe[npair] = e
            pw[npair] = w
            Fa[npair, 0] = fa0
            Fa[npair, 1] = fa1
            Fb[npair, 0] = fs0 - fa0
            Fb[npair, 1] = fs1 - fa1
            Ga[npair, 0, 0] = ga00
            Ga[npair, 0, 1] = ga01
            Ga[npair, 1, 0] = ga01
            Ga[npair, 1, 1] = ga11
            Gb[npair, 0, 0] = gb00
            Gb[npair, 0, 1] = gb01
            Gb[npair, 1, 0] = gb01
            Gb[npair, 1, 1] = gb11
            npair += 1
    return (P, D, U, Lo, T, Tp, lam, unit, kneg, any_negative, pe[:npair], pw[:npair], Fa[:npair],
            Fb[:npair], Ga[:npair], Gb[:npair], status)


@njit(cache=True, error_model="numpy")
def _piece_range(txp, p):
    return txp[p], txp[p + 1]


@njit(cache=True, error_model="numpy")
def ground_parts(Y, d, txp, tslope, tinter, levels, gx, gw):
    """Split every element at terrain breakpoints and sinkage levels; Gauss points on the
    loaded parts.

    ``txp`` is the breakpoint array padded with -inf/+inf, ``levels`` the sinkage levels
    where the law changes (0 and the onset delta_0). Returns per Gauss point: element,
    xi, weight W [m], piece slope, sinkage, d(sinkage)/dxi, t in (0, 1) within its part,
    part index; per part: element, length in xi, d(xi_lo)/d(Xa, Za, Xb, Zb), d(xi_hi)/d(.).
    """
    n = Y.shape[0] - 1
    nb = txp.size - 2
    nlev = levels.size
    ncut = 2 + nlev
    ng = gx.size
    cnt = np.empty(n, np.int64)
    lo = np.empty(n, np.int64)
    kinked = np.zeros(n, np.bool_)
    total = 0
    for e in range(n):
        pa = np.searchsorted(txp[1:nb + 1], Y[e, 0], side="right")
        pb = np.searchsorted(txp[1:nb + 1], Y[e + 1, 0], side="right")
        dX = Y[e + 1, 0] - Y[e, 0]
        if pa != pb and abs(dX) > 1e-12:
            kinked[e] = True
            lo[e] = min(pa, pb)
            cnt[e] = abs(pb - pa) + 1
        else:
            lo[e] = pa
            cnt[e] = 1
        total += cnt[e]
    cap_parts = total * (ncut - 1)
    part_e = np.empty(cap_parts, np.int64)
    part_span = np.empty(cap_parts)
    part_slo = np.empty((cap_parts, 4))
    part_shi = np.empty((cap_parts, 4))
    cap_pts = cap_parts * ng
    ep = np.empty(cap_pts, np.int64)
    xi = np.empty(cap_pts)
    W = np.empty(cap_pts)
    slope_p = np.empty(cap_pts)
    sink = np.empty(cap_pts)
    dsink = np.empty(cap_pts)
    tpos = np.empty(cap_pts)
    pid = np.empty(cap_pts, np.int64)
    cv = np.empty(ncut)
    cs = np.empty((ncut, 4))
    npart = 0
    npt = 0
    for e in range(n):
        Xa = Y[e, 0]
        Za = Y[e, 1]
        dX = Y[e + 1, 0] - Xa
        dZ = Y[e + 1, 1] - Za
        for j in range(cnt[e]):
            piece = lo[e] + j
            for c in range(ncut):
                for q in range(4):
                    cs[c, q] = 0.0
            if kinked[e]:
                left, right = _piece_range(txp, piece)
                t1 = (left - Xa) / dX
                t2 = (right - Xa) / dX
                xl = max(min(t1, t2), 0.0)
                xr = min(max(t1, t2), 1.0)
                if xl > 0.0:
                    cs[0, 0] = (xl - 1.0) / dX
                    cs[0, 2] = -xl / dX
                if xr < 1.0:
                    cs[1, 0] = (xr - 1.0) / dX
                    cs[1, 2] = -xr / dX
            else:
                xl = 0.0
                xr = 1.0
            if xr <= xl:
                continue
            s = tslope[piece]
            d0 = tinter[piece] + s * Xa - Za
            kk = s * dX - dZ
            cv[0] = xl
            cv[1] = xr
            for c in range(nlev):
                i = 2 + c
                if kk != 0.0:
                    xc = (levels[c] - d0) / kk
                else:
                    xc = -1.0
                if kk != 0.0 and xl < xc < xr:
                    cv[i] = xc
                    cs[i, 0] = -s * (1.0 - xc) / kk
                    cs[i, 1] = (1.0 - xc) / kk
                    cs[i, 2] = -s * xc / kk
                    cs[i, 3] = xc / kk
                elif xc <= xl:
                    cv[i] = xl
                    for q in range(4):
                        cs[i, q] = cs[0, q]
                else:
                    cv[i] = xr
                    for q in range(4):
                        cs[i, q] = cs[1, q]
            # insertion sort of the cuts (at most 4) with their sensitivities
            for a in range(1, ncut):
                b = a
                while b > 0 and cv[b - 1] > cv[b]:
                    tmp = cv[b - 1]
                    cv[b - 1] = cv[b]
                    cv[b] = tmp
                    for q in range(4):
                        tq = cs[b - 1, q]
                        cs[b - 1, q] = cs[b, q]
                        cs[b, q] = tq
                    b -= 1
            for c in range(ncut - 1):
                x1 = cv[c]
                x2 = cv[c + 1]
                if not x2 > x1:
                    continue
                if not d0 + kk * 0.5 * (x1 + x2) > 0.0:
                    continue
                span = x2 - x1
                part_e[npart] = e
                part_span[npart] = span
                for q in range(4):
                    part_slo[npart, q] = cs[c, q]
                    part_shi[npart, q] = cs[c + 1, q]
                for k in range(ng):
                    tk = 0.5 * (1.0 + gx[k])
                    x = x1 + span * tk
                    ep[npt] = e
                    xi[npt] = x
                    W[npt] = 0.5 * span * d[e] * gw[k]
                    slope_p[npt] = s
                    sink[npt] = d0 + kk * x
                    dsink[npt] = kk
                    tpos[npt] = tk
                    pid[npt] = npart
                    npt += 1
                npart += 1
    return (ep[:npt], xi[:npt], W[:npt], slope_p[:npt], sink[:npt], dsink[:npt], tpos[:npt], pid[:npt],
            part_e[:npart], part_span[:npart], part_slo[:npart], part_shi[:npart])


@njit(cache=True, error_model="numpy")
def ground_assemble(P, D, U, Lo, ep, xi, W, slope, f, fd, fxi, tpos, pid, part_e, part_span, part_slo,
                    part_shi):
    """Add the soil loads and their position derivatives (including the motion of each
    part's end points) to P, D, U, Lo in place. Returns the ground force and the loads
    lumped to each element's two nodes E (n_el, 4)."""
    n = U.shape[0]
    npart = part_e.size
    force = np.zeros(2)
    E = np.zeros((n, 4))
    clo = np.zeros((npart, 4))
    chi = np.zeros((npart, 4))
    nf = np.empty(4)
    dn = np.empty(4)
    for g in range(ep.size):
        e = ep[g]
        pa = 1.0 - xi[g]
        pb = xi[g]
        Wg = W[g]
        w0 = Wg * f[g, 0]
        w1 = Wg * f[g, 1]
        force[0] += w0
        force[1] += w1
        E[e, 0] += pa * w0
        E[e, 1] += pa * w1
        E[e, 2] += pb * w0
        E[e, 3] += pb * w1
        P[e, 0] += pa * w0
        P[e, 1] += pa * w1
        P[e + 1, 0] += pb * w0
        P[e + 1, 1] += pb * w1
        # df/dy at fixed xi = fd (x) (slope, -1)
        s = slope[g]
        g00 = Wg * fd[g, 0] * s
        g01 = -Wg * fd[g, 0]
        g10 = Wg * fd[g, 1] * s
        g11 = -Wg * fd[g, 1]
        aa = pa * pa
        ab = pa * pb
        bb = pb * pb
        D[e, 0, 0] += aa * g00
        D[e, 0, 1] += aa * g01
        D[e, 1, 0] += aa * g10
        D[e, 1, 1] += aa * g11
        D[e + 1, 0, 0] += bb * g00
        D[e + 1, 0, 1] += bb * g01
        D[e + 1, 1, 0] += bb * g10
        D[e + 1, 1, 1] += bb * g11
        U[e, 0, 0] += ab * g00
        U[e, 0, 1] += ab * g01
        U[e, 1, 0] += ab * g10
        U[e, 1, 1] += ab * g11
        Lo[e, 0, 0] += ab * g00
        Lo[e, 0, 1] += ab * g01
        Lo[e, 1, 0] += ab * g10
        Lo[e, 1, 1] += ab * g11
        # moving end points of the part: d/dxi of phi_n f at this Gauss point
        nf[0] = pa * f[g, 0]
        nf[1] = pa * f[g, 1]
        nf[2] = pb * f[g, 0]
        nf[3] = pb * f[g, 1]
        dn[0] = -f[g, 0] + pa * fxi[g, 0]
        dn[1] = -f[g, 1] + pa * fxi[g, 1]
        dn[2] = f[g, 0] + pb * fxi[g, 0]
        dn[3] = f[g, 1] + pb * fxi[g, 1]
        p = pid[g]
        t = tpos[g]
        r = Wg / part_span[p]
        for q in range(4):
            A = Wg * dn[q]
            B = r * nf[q]
            clo[p, q] += A * (1.0 - t) - B
            chi[p, q] += A * t + B
    for p in range(npart):
        e = part_e[p]
        for row in range(4):
            for col in range(4):
                v = clo[p, row] * part_slo[p, col] + chi[p, row] * part_shi[p, col]
                if row < 2:
                    if col < 2:
                        D[e, row, col] += v
                    else:
                        U[e, row, col - 2] += v
                else:
                    if col < 2:
                        Lo[e, row - 2, col] += v
                    else:
                        D[e + 1, row - 2, col - 2] += v
    return force, E


@njit(cache=True, error_model="numpy")
def bending(Y, k, tx, tz, P, D, U, Lo):
    """Rotational springs on the kink angles of the polygon (docs/theory.md Sec. 13).

    Node i (0 < i < m - 1) carries U_i = k_i / 2 psi_i^2 with psi_i the angle from element
    i - 1 to element i; the end nodes carry springs between the rim tangent (tx, tz) (the
    A-B tangent direction) and the end elements: psi_0 = angle(t, e_0),
    psi_{m-1} = angle(e_{n-1}, t). Adds -dU/dy to P and its derivative to D, U, Lo in
    place and returns the second-neighbour blocks U2[i] = dP_i/dy_{i+2},
    Lo2[i] = dP_{i+2}/dy_i, with psi (m,) and grad (m, 3, 2) = dpsi_i/d(y_{i-1}, y_i, y_{i+1}).
    """
    m = Y.shape[0]
    n = m - 1
    U2 = np.zeros((max(m - 2, 0), 2, 2))
    Lo2 = np.zeros((max(m - 2, 0), 2, 2))
    psi = np.zeros(m)
    grad = np.zeros((m, 3, 2))
    g = np.empty((n, 2))
    H = np.empty((n, 3))          # Hessian of theta_e in Delta_e: [h00, h01, h11]
    ex = np.empty(n)
    ez = np.empty(n)
    for e in range(n):
        dx = Y[e + 1, 0] - Y[e, 0]
        dz = Y[e + 1, 1] - Y[e, 1]
        l2 = dx * dx + dz * dz
        ln = math.sqrt(l2)
        ex[e] = dx / ln
        ez[e] = dz / ln
        g[e, 0] = -dz / l2
        g[e, 1] = dx / l2
        l4 = l2 * l2
        H[e, 0] = 2.0 * dx * dz / l4
        H[e, 1] = (dz * dz - dx * dx) / l4
        H[e, 2] = -2.0 * dx * dz / l4
    loc = np.empty((6, 6))
    a = np.empty(6)
    for i in range(m):
        if k[i] == 0.0:
            continue
        # local dofs: y_{i-1} (0:2), y_i (2:4), y_{i+1} (4:6)
        for r in range(6):
            a[r] = 0.0
            for c in range(6):
                loc[r, c] = 0.0
        if i == 0:
            ps = math.atan2(tx * ez[0] - tz * ex[0], tx * ex[0] + tz * ez[0])
            a[2] = -g[0, 0]
            a[3] = -g[0, 1]
            a[4] = g[0, 0]
            a[5] = g[0, 1]
            _add_theta_hessian(loc, 2, H, 0, 1.0)
        elif i == m - 1:
            e = n - 1
            ps = math.atan2(ex[e] * tz - ez[e] * tx, ex[e] * tx + ez[e] * tz)
            a[0] = g[e, 0]
            a[1] = g[e, 1]
            a[2] = -g[e, 0]
            a[3] = -g[e, 1]
            _add_theta_hessian(loc, 0, H, e, -1.0)
        else:
            p = i - 1
            ps = math.atan2(ex[p] * ez[i] - ez[p] * ex[i], ex[p] * ex[i] + ez[p] * ez[i])
            a[0] = g[p, 0]
            a[1] = g[p, 1]
            a[2] = -g[p, 0] - g[i, 0]
            a[3] = -g[p, 1] - g[i, 1]
            a[4] = g[i, 0]
            a[5] = g[i, 1]
            _add_theta_hessian(loc, 2, H, i, 1.0)
            _add_theta_hessian(loc, 0, H, p, -1.0)
        psi[i] = ps
        for b in range(3):
            grad[i, b, 0] = a[2 * b]
            grad[i, b, 1] = a[2 * b + 1]
        mo, kk = kink_moment(k[i], ps)
        for b in range(3):
            node = i - 1 + b
            if node < 0 or node > n:
                continue
            P[node, 0] -= mo * a[2 * b]
            P[node, 1] -= mo * a[2 * b + 1]
        # dP/dz = -k (a a^T + psi d2psi)
        for bi in range(3):
            ni = i - 1 + bi
            if ni < 0 or ni > n:
                continue
            for bj in range(3):
                nj = i - 1 + bj
                if nj < 0 or nj > n:
                    continue
                for r in range(2):
                    for c in range(2):
                        v = -kk * (a[2 * bi + r] * a[2 * bj + c] + ps * loc[2 * bi + r, 2 * bj + c])
                        if nj == ni:
                            D[ni, r, c] += v
                        elif nj == ni + 1:
                            U[ni, r, c] += v
                        elif nj == ni - 1:
                            Lo[nj, r, c] += v
                        elif nj == ni + 2:
                            U2[ni, r, c] += v
                        else:
                            Lo2[nj, r, c] += v
    return U2, Lo2, psi, grad


@njit(cache=True, error_model="numpy")
def _add_theta_hessian(loc, o, H, e, sign):
    """Add sign * d2(theta_e)/dz2 for element e whose first node is local block o / 2."""
    h00 = sign * H[e, 0]
    h01 = sign * H[e, 1]
    h11 = sign * H[e, 2]
    for bi in range(2):
        for bj in range(2):
            s = 1.0 if bi == bj else -1.0
            r0 = o + 2 * bi
            c0 = o + 2 * bj
            loc[r0, c0] += s * h00
            loc[r0, c0 + 1] += s * h01
            loc[r0 + 1, c0] += s * h01
            loc[r0 + 1, c0 + 1] += s * h11
