"""Tangent points of the track segment on its first and last wheel, with derivatives.

The segment runs along the lower (ground-side) common external tangent of the first
wheel (point A) and the last wheel (point B). Both tangent points have the same
outward unit normal ``n`` (pointing away from the wheel centres, i.e. downwards for
wheels side by side), so A = c_1 + r_1 n and B = c_N + r_N n, and their polar
angle on the wheels is beta = atan2(n_z, n_x).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_ROT90 = np.array([[0.0, -1.0], [1.0, 0.0]])


@dataclass
class Tangent:
    """Tangent geometry for given centres; derivatives are with respect to d = c_N - c_1."""

    A: np.ndarray          # (2,) tangent point on the first wheel [m]
    B: np.ndarray          # (2,) tangent point on the last wheel [m]
    normal: np.ndarray     # (2,) outward unit normal n at A and B
    beta: float            # polar angle of n [rad]
    chord: float           # |B - A| [m]
    dnormal_dd: np.ndarray  # (2, 2) dn / d(c_N - c_1)
    dbeta_dd: np.ndarray   # (2,) d beta / d(c_N - c_1)


def lower_tangent(c_first: np.ndarray, r_first: float, c_last: np.ndarray, r_last: float) -> Tangent:
    """Lower common external tangent of two circles.

    Parameters
    ----------
    c_first, c_last : array_like, shape (2,)
        Centres (X, Z) of the first and last wheel [m]; ``c_last`` must lie ahead in X.
    r_first, r_last : float
        Their radii [m].

    Returns
    -------
    Tangent
        Tangent points, common normal, polar angle and their derivatives.
    """
    x1, z1 = float(c_first[0]), float(c_first[1])
    dx, dz = float(c_last[0]) - x1, float(c_last[1]) - z1
    D = math.hypot(dx, dz)
    dr = r_first - r_last
    if not D > abs(dr) * (1.0 + 1e-9) + 1e-12:
        raise ValueError(
            f"wheel centres {np.asarray(c_first).tolist()} and {np.asarray(c_last).tolist()} are too close "
            f"(distance {D:.6g} m) for an external tangent of radii {r_first} and {r_last} m")
    ex, ez = dx / D, dz / D
    rex, rez = -ez, ex                              # R90 e
    sg = dr / D
    cg = math.sqrt(1.0 - sg * sg)
    nx, nz = sg * ex - cg * rex, sg * ez - cg * rez
    # dn/dd = e dsg^T + sg P - (R90 e) dcg^T - cg R90 P, P = (I - e e^T) / D
    p00, p01, p11 = (1.0 - ex * ex) / D, -ex * ez / D, (1.0 - ez * ez) / D
    k = -dr / (D * D)                               # dsg/dd = k e^T
    kc = -(sg / cg) * k                             # dcg/dd = kc e^T
    a = k * ex, k * ez
    c = kc * ex, kc * ez
    dn = np.array([
        [ex * a[0] + sg * p00 - rex * c[0] + cg * p01, ex * a[1] + sg * p01 - rex * c[1] + cg * p11],
        [ez * a[0] + sg * p01 - rez * c[0] - cg * p00, ez * a[1] + sg * p11 - rez * c[1] - cg * p01],
    ])
    A = np.array([x1 + r_first * nx, z1 + r_first * nz])
    B = np.array([x1 + dx + r_last * nx, z1 + dz + r_last * nz])
    dbeta = np.array([-nz * dn[0, 0] + nx * dn[1, 0], -nz * dn[0, 1] + nx * dn[1, 1]])
    return Tangent(A=A, B=B, normal=np.array([nx, nz]), beta=math.atan2(nz, nx),
                   chord=math.sqrt(D * D - dr * dr), dnormal_dd=dn, dbeta_dd=dbeta)


def wrap_angle(angle: float) -> float:
    """Map an angle difference to (-pi, pi] [rad]."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
