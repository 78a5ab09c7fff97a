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
    d = np.asarray(c_last, float) - np.asarray(c_first, float)
    D = math.hypot(d[0], d[1])
    dr = r_first - r_last
    if not D > abs(dr) * (1.0 + 1e-9) + 1e-12:
        raise ValueError(
            f"wheel centres {np.asarray(c_first).tolist()} and {np.asarray(c_last).tolist()} are too close "
            f"(distance {D:.6g} m) for an external tangent of radii {r_first} and {r_last} m")
    e = d / D
    Re = _ROT90 @ e
    sg = dr / D
    cg = math.sqrt(1.0 - sg * sg)
    n = sg * e - cg * Re
    P = (np.eye(2) - np.outer(e, e)) / D
    dsg = -(dr / D**2) * e
    dcg = -(sg / cg) * dsg
    dn = np.outer(e, dsg) + sg * P - np.outer(Re, dcg) - cg * (_ROT90 @ P)
    A = np.asarray(c_first, float) + r_first * n
    B = np.asarray(c_last, float) + r_last * n
    beta = math.atan2(n[1], n[0])
    dbeta = (_ROT90 @ n) @ dn
    return Tangent(A=A, B=B, normal=n, beta=beta, chord=math.sqrt(D * D - dr * dr),
                   dnormal_dd=dn, dbeta_dd=dbeta)


def wrap_angle(angle: float) -> float:
    """Map an angle difference to (-pi, pi] [rad]."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
