"""The track element's constitutive laws, each written once (docs/theory.md Sec. 3, 4, 13, 15).

Each law is one scalar compiled function returning its value with its derivatives. The
compiled path (`exudyn_twt.element._fast`), the reference path's loops (`exudyn_twt.element._kernels`,
`exudyn_twt.element.core.laws`) and the free span (`exudyn_twt.element.core.span`, `_fast.span_kernel`)
all call these, so a law changed here changes everywhere. SI units.

Each decorator states its fastmath flags (False or `_CONTRACT`): numba compiles a callee
that says nothing with its first caller's flags and keeps that version for all callers, so
a law's rounding would depend on which kernel compiled it first.

numba caches a kernel by its own source file only: `_fast.py` and `_kernels.py` declare
their ``_LAW_MODULES`` (this one among them; `exudyn_twt.element._law_modules`), whose
source stamps join theirs, so a change here recompiles them.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

# LLVM's "contract" only (one rounding per a * b + c), as the compiled path's kernels (_fast._CONTRACT)
_CONTRACT = {"contract"}


# ---------------------------------------------------------------- Sec. 3: track law
@njit(cache=True, error_model="numpy", fastmath=False)
def tension(lam, EA, eps, width):
    """Tension of the track with a C1 compression blend (docs/theory.md Sec. 3).

    Parameters
    ----------
    lam : float
        Stretch (stretched / unstretched length).
    EA : float
        Axial stiffness [N].
    eps : float
        Compression stiffness as a fraction of EA (0 < eps <= 1).
    width : float
        Strain over which the stiffness blends from EA to eps EA.

    Returns
    -------
    T : float
        Tension [N] (negative in compression).
    dT_dlam : float
        Its derivative by the stretch [N].
    """
    e = lam - 1.0
    if e >= 0.0:
        return EA * e, EA
    if e > -width:
        return EA * (e + (1.0 - eps) * e * e / (2.0 * width)), EA * (1.0 + (1.0 - eps) * e / width)
    return EA * (eps * (e + width) - width * (1.0 + eps) / 2.0), eps * EA


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT)
def string_pull(dx, dz, d, EA, eps, width):
    """One straight track element (a string element or a free span) under the law `tension`.

    Parameters
    ----------
    dx, dz : float
        Chord from its first to its second node [m].
    d : float
        Unstretched length [m].
    EA, eps, width : float
        The law's constants (`tension`).

    Returns
    -------
    ln : float
        Chord length [m] (the other values are not finite if it is 0).
    ex, ez : float
        Unit chord.
    lam : float
        Stretch ln / d.
    T, dT_dlam : float
        Tension [N] and its derivative by the stretch [N].
    k00, k01, k11 : float
        Stiffness of the pull T e on the first node by its chord [N/m] (symmetric):
        dT/dlam / d e e^T + T / ln (I - e e^T).
    g00, g01, g11 : float
        Its geometric part T / ln (I - e e^T) [N/m].
    """
    ln = math.sqrt(dx * dx + dz * dz)
    ex = dx / ln
    ez = dz / ln
    lam = ln / d
    t, tp = tension(lam, EA, eps, width)
    ax = tp / d
    tr = t / ln
    k00 = ax * ex * ex + tr * (1.0 - ex * ex)
    k01 = ax * ex * ez - tr * ex * ez
    k11 = ax * ez * ez + tr * (1.0 - ez * ez)
    return ln, ex, ez, lam, t, tp, k00, k01, k11, tr * (1.0 - ex * ex), -tr * ex * ez, tr * (1.0 - ez * ez)


# ---------------------------------------------------------------- Sec. 4-5: radial wheel contact
@njit(cache=True, error_model="numpy", fastmath=_CONTRACT)
def wheel_contact_point(kw, radius, rx, rz, weight):
    """Radial penalty contact of a wheel rim at one Gauss point of a track element (Sec. 4-5).

    Parameters
    ----------
    kw : float
        Contact stiffness [N/m^2] (force per unit track length per unit penetration).
    radius : float
        Wheel radius [m].
    rx, rz : float
        The point's offset from the wheel centre [m] (inside the rim: penetration radius - rho).
    weight : float
        The point's quadrature weight [m] (unstretched length it stands for).

    Returns
    -------
    f0, f1 : float
        Force on the track at the point [N] (along the radius, outwards).
    g00, g01, g11 : float
        Its derivative by the point's position [N/m] (symmetric).
    """
    rho = math.sqrt(rx * rx + rz * rz)
    erx = rx / rho
    erz = rz / rho
    pen = radius - rho
    kp = kw * pen
    iso = kp / rho
    an = kw + iso
    f0 = weight * kp * erx
    f1 = weight * kp * erz
    g00 = weight * (iso - an * erx * erx)
    g01 = -weight * an * erx * erz
    g11 = weight * (iso - an * erz * erz)
    return f0, f1, g00, g01, g11


# ---------------------------------------------------------------- Sec. 13: kink springs
@njit(cache=True, error_model="numpy", fastmath=False)
def kink_stiffness(is_pitch, EI, pin, lbar):
    """Rotational spring of one node of the polygon (docs/theory.md Sec. 13).

    Parameters
    ----------
    is_pitch : bool
        A pitch track (pins) or a band.
    EI : float
        Band bending stiffness [N m^2].
    pin : float
        Pin stiffness [N m/rad].
    lbar : float
        Unstretched length the node stands for [m] (the mean of its two elements').

    Returns
    -------
    k : float
        Stiffness [N m/rad]: the pin's, or EI / l_bar (the discrete elastica).
    dk_dlbar : float
        Its derivative by l_bar [N/rad].
    """
    if is_pitch:
        return pin, 0.0
    return EI / lbar, -EI / lbar ** 2


@njit(cache=True, error_model="numpy", fastmath=False)
def kink_moment(k, psi):
    """Moment of a kink spring of stiffness k [N m/rad] at the kink angle psi [rad] (energy
    k psi^2 / 2): (M [N m], dM/dpsi [N m/rad])."""
    return k * psi, k


# ---------------------------------------------------------------- Sec. 15: node inertia
@njit(cache=True, error_model="numpy", fastmath=False)
def node_inertia(mu, lbar, dt):
    """Backward-Euler inertia of a node (docs/theory.md Sec. 15): its force is
    -k (y - y_hat) with y_hat from `predicted_position`.

    Parameters
    ----------
    mu : float
        Track mass per length [kg/m].
    lbar : float
        Unstretched length the node stands for [m].
    dt : float
        Time step [s] (> 0).

    Returns
    -------
    k : float
        m_i / dt^2 = mu l_bar / dt^2 [N/m].
    dk_dlbar : float
        Its derivative by l_bar [N/m^2].
    """
    h2 = dt ** 2
    return mu * lbar / h2, mu / h2


@njit(cache=True, error_model="numpy", fastmath=False)
def predicted_position(label, lab_c, nodes_c, vel_c, dt):
    """Predicted position y_c + dt v_c of the track point of material label ``label`` [m],
    interpolated linearly between the committed nodes (labels lab_c, ascending; positions
    nodes_c, velocities vel_c) and held at the committed ends (Sec. 15).

    Returns
    -------
    y0, y1 : float
        Predicted position [m].
    slope0, slope1 : float
        d(y_hat)/d(label) (0 beyond the committed ends).
    """
    nc = lab_c.size
    k = np.searchsorted(lab_c, label, side="right") - 1
    k = min(max(k, 0), nc - 2)
    span = lab_c[k + 1] - lab_c[k]
    tt = (label - lab_c[k]) / span
    inside = tt >= 0.0 and tt <= 1.0
    t = min(max(tt, 0.0), 1.0)
    p0 = nodes_c[k, 0] + dt * vel_c[k, 0]
    p1 = nodes_c[k + 1, 0] + dt * vel_c[k + 1, 0]
    y0 = (1.0 - t) * p0 + t * p1
    s0 = (p1 - p0) / span if inside else 0.0
    p0 = nodes_c[k, 1] + dt * vel_c[k, 1]
    p1 = nodes_c[k + 1, 1] + dt * vel_c[k + 1, 1]
    y1 = (1.0 - t) * p0 + t * p1
    s1 = (p1 - p0) / span if inside else 0.0
    return y0, y1, s0, s1


# ---------------------------------------------------------------- Sec. 17: committed track profile
@njit(cache=True, error_model="numpy", fastmath=False)
def polygon_height(X, nodes):
    """Height Z [m] and slope dZ/dX [-] of the polygon through ``nodes`` (m, 2) at X [m]:
    linear between nodes, held at the end nodes' Z beyond them (slope 0). The nodes' X may
    run either way; the segment is found by bisection (largest i with X_i <= X along the
    direction of the ends), so the answer depends on X and the nodes only."""
    m = nodes.shape[0]
    asc = nodes[m - 1, 0] >= nodes[0, 0]
    sg = 1.0 if asc else -1.0
    if sg * (X - nodes[0, 0]) <= 0.0:
        return nodes[0, 1], 0.0
    if sg * (X - nodes[m - 1, 0]) >= 0.0:
        return nodes[m - 1, 1], 0.0
    lo = 0
    hi = m - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if sg * (X - nodes[mid, 0]) >= 0.0:
            lo = mid
        else:
            hi = mid
    dx = nodes[lo + 1, 0] - nodes[lo, 0]
    if dx == 0.0:
        return nodes[lo, 1], 0.0
    slope = (nodes[lo + 1, 1] - nodes[lo, 1]) / dx
    return nodes[lo, 1] + slope * (X - nodes[lo, 0]), slope


@njit(cache=True, error_model="numpy", fastmath=False)
def polygon_height_array(X, nodes):
    """`polygon_height` over a 1-D array of positions: (Z, dZ/dX)."""
    z = np.empty_like(X)
    dz = np.empty_like(X)
    for i in range(X.size):
        z[i], dz[i] = polygon_height(X[i], nodes)
    return z, dz
