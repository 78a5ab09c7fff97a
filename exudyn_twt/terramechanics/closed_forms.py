"""Closed-form terramechanics and cable results (test oracles and design estimates).

These are independent of the track element: they restate textbook results for the
laws the element uses, so that simulated results can be checked against them.

- :func:`plate_sinkage`: sinkage of a rigid plate on Bekker soil.
- :func:`tractive_effort_uniform`: Wong's tractive effort for uniform pressure.
- :func:`tractive_effort`: Wong's integral for a given pressure distribution.
- :func:`compaction_resistance`: Bekker's compaction (motion) resistance.
- :func:`elastic_catenary`: Irvine's elastic catenary between two supports.

All plain Bekker (no onset regularisation, no cohesion ramp): the closed forms are
what the regularised laws tend to as the onset sinkage goes to zero.
SI units throughout.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy import integrate, optimize

__all__ = [
    "plate_sinkage",
    "tractive_effort_uniform",
    "tractive_effort",
    "compaction_resistance",
    "elastic_catenary",
    "ElasticCatenary",
]


def _positive(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return v


def _finite(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def _bekker_k(soil, width: float) -> float:
    """k of ``p = k z^n`` at width b [N/m^(n+2)]: Bekker's kc/b + kphi, or for Reece's law
    (a soil with ``kc_prime``, ``kphi_prime``, ``unit_weight``) (c kc' + gamma b kphi') / b^n."""
    if hasattr(soil, "kc_prime"):
        return (soil.cohesion * soil.kc_prime + soil.unit_weight * width * soil.kphi_prime) / width ** soil.n
    return soil.kc / width + soil.kphi


def plate_sinkage(soil, load: float, width: float, length: float) -> float:
    """Static sinkage of a rigid rectangular plate on Bekker soil (or Reece's law).

    ``z0 = (W / (b l) / (kc/b + kphi))^(1/n)`` (plain Bekker, no regularisation); for Reece's
    law ``z0 = b (W / (b l) / (c kc' + gamma b kphi'))^(1/n)``.

    Parameters
    ----------
    soil : BekkerSoil
        Soil with attributes ``n``, ``kc`` [N/m^(n+1)], ``kphi`` [N/m^(n+2)].
    load : float
        Normal load W [N], >= 0.
    width, length : float
        Plate width b and length l [m], > 0.

    Returns
    -------
    float
        Sinkage z0 [m].
    """
    w = _finite("load", load)
    if w < 0.0:
        raise ValueError(f"load must be >= 0 N, got {load!r}")
    b = _positive("width", width)
    l = _positive("length", length)
    return float((w / (b * l) / _bekker_k(soil, b)) ** (1.0 / soil.n))


def _slip_factor(a: np.ndarray) -> np.ndarray:
    """``1 - (1 - exp(-a))/a`` for a >= 0, with the limit a/2 at a -> 0."""
    a = np.asarray(a, dtype=float)
    small = a < 1e-6
    safe = np.where(small, 1.0, a)
    f = 1.0 + np.expm1(-safe) / safe
    return np.where(small, a * (0.5 - a / 6.0), f)


def tractive_effort_uniform(
    soil, load: float, width: float, length: float, slip: ArrayLike
) -> float | np.ndarray:
    """Wong's tractive effort of a track with uniform pressure and ``j = i x``.

    ``F = (A c + W tan(phi)) [1 - (1 - exp(-a)) / a]`` with ``A = b l``,
    ``a = |i| l / K``; F is odd in the slip i (negative slip, braking, gives a
    negative F).

    Parameters
    ----------
    soil : BekkerSoil
        Soil with ``cohesion`` [Pa], ``friction_angle`` [rad], ``shear_modulus`` K [m].
    load : float
        Normal load W [N], >= 0.
    width, length : float
        Contact width b and length l [m], > 0.
    slip : float or array_like
        Slip ratio i [-].

    Returns
    -------
    float or numpy.ndarray
        Tractive effort F [N] (float for scalar slip).
    """
    w = _finite("load", load)
    if w < 0.0:
        raise ValueError(f"load must be >= 0 N, got {load!r}")
    b = _positive("width", width)
    l = _positive("length", length)
    i = np.asarray(slip, dtype=float)
    if not np.all(np.isfinite(i)):
        raise ValueError(f"slip must be finite, got {slip!r}")
    fmax = b * l * soil.cohesion + w * math.tan(soil.friction_angle)
    f = np.sign(i) * fmax * _slip_factor(np.abs(i) * l / soil.shear_modulus)
    return float(f) if i.ndim == 0 else f


_GL_X, _GL_W = np.polynomial.legendre.leggauss(10)


def tractive_effort(
    soil,
    pressure_of_x: Callable[[float], float] | tuple[ArrayLike, ArrayLike] | Sequence,
    width: float,
    length: float,
    slip: float,
    *,
    points: Sequence[float] | None = None,
    rtol: float = 1e-10,
) -> float:
    """Wong's tractive effort for a given pressure distribution along the contact.

    ``F = b * integral_0^l (c + p(x) tan(phi)) (1 - exp(-i x / K)) dx``, x measured
    from the front of the contact (where ``j = i x = 0``), plain cohesion (no ramp).

    Parameters
    ----------
    soil : BekkerSoil
        Soil with ``cohesion`` [Pa], ``friction_angle`` [rad], ``shear_modulus`` K [m].
    pressure_of_x : callable or (x, p) pair
        Either a function ``p(x)`` [Pa] of x [m] (called with scalars), integrated
        with adaptive quadrature (``scipy.integrate.quad``); or sampled arrays
        ``(x, p)``: x [m] strictly increasing inside ``[0, length]``, p [Pa]; p is
        interpolated linearly between the samples and is zero outside
        ``[x[0], x[-1]]`` (put samples at the contact edges), and the integral is
        evaluated with 10-point Gauss-Legendre on every interval (subdivided to at
        most K/|i| long), which is exact to rounding for this integrand.
    width, length : float
        Contact width b and length l [m], > 0.
    slip : float
        Slip ratio i [-]; the result is odd in i.
    points : sequence of float, optional
        Breakpoints of a callable ``p`` (kinks, jumps) passed to the quadrature.
    rtol : float, optional
        Relative tolerance of the adaptive quadrature.

    Returns
    -------
    float
        Tractive effort F [N].

    Raises
    ------
    ValueError
        For invalid inputs.
    RuntimeError
        If the adaptive quadrature does not reach the tolerance.
    """
    b = _positive("width", width)
    l = _positive("length", length)
    i = _finite("slip", slip)
    if i == 0.0:
        return 0.0
    sgn = math.copysign(1.0, i)
    lam = soil.shear_modulus / abs(i)  # decay length K/|i| [m]
    c = soil.cohesion
    tan_phi = math.tan(soil.friction_angle)
    # Cohesion over the whole contact, exact: c [l - lam (1 - exp(-l/lam))].
    cohesion_part = c * (l + lam * np.expm1(-l / lam))

    if callable(pressure_of_x):
        def integrand(x: float) -> float:
            return float(pressure_of_x(x)) * -math.expm1(-x / lam)

        pts = None
        if points is not None:
            pts = [float(p) for p in points if 0.0 < float(p) < l]
        scale = max(abs(float(pressure_of_x(0.5 * l))), 1.0) * l
        val, err, info = integrate.quad(
            integrand, 0.0, l, points=pts, limit=500, epsabs=rtol * scale * 1e-3,
            epsrel=rtol, full_output=True,
        )[:3]
        if not math.isfinite(val) or err > max(100 * rtol * abs(val), rtol * scale):
            raise RuntimeError(
                f"tractive_effort: adaptive quadrature did not converge "
                f"(value {val!r} N/m, error estimate {err!r})"
            )
        return float(sgn * b * (cohesion_part + tan_phi * val))

    try:
        xs, ps = pressure_of_x
    except (TypeError, ValueError):
        raise ValueError(
            "pressure_of_x must be a callable p(x) or a pair (x, p) of sampled arrays"
        ) from None
    xs = np.asarray(xs, dtype=float)
    ps = np.asarray(ps, dtype=float)
    if xs.ndim != 1 or xs.shape != ps.shape or xs.size < 2:
        raise ValueError(
            f"sampled x and p must be 1-D of equal length >= 2, got shapes "
            f"{xs.shape} and {ps.shape}"
        )
    for label, arr in (("x", xs), ("p", ps)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise ValueError(f"{label}[{bad[0]}] = {float(arr[bad[0]])!r} is not finite")
    bad = np.flatnonzero(np.diff(xs) <= 0.0)
    if bad.size:
        k = int(bad[0]) + 1
        raise ValueError(
            f"sampled x must be strictly increasing: x[{k}] = {float(xs[k])!r} <= "
            f"x[{k - 1}] = {float(xs[k - 1])!r}"
        )
    tol = 1e-12 * l
    if xs[0] < -tol or xs[-1] > l + tol:
        raise ValueError(
            f"sampled x must lie in [0, length] = [0, {l!r}] m, got "
            f"[{float(xs[0])!r}, {float(xs[-1])!r}]"
        )
    # Subdivide each interval to at most lam long, then Gauss-Legendre.
    h = np.diff(xs)
    m = np.clip(np.ceil(h / lam), 1, 10000).astype(int)
    seg = np.repeat(np.arange(h.size), m)
    sub = np.arange(seg.size) - np.repeat(np.cumsum(m) - m, m)  # sub-interval number
    a = xs[seg] + h[seg] * sub / m[seg]
    hh = h[seg] / m[seg]
    xq = a[:, None] + 0.5 * hh[:, None] * (_GL_X[None, :] + 1.0)
    t = (xq - xs[seg][:, None]) / h[seg][:, None]
    pq = ps[seg][:, None] * (1.0 - t) + ps[seg + 1][:, None] * t
    wq = 0.5 * hh[:, None] * _GL_W[None, :]
    val = float(np.sum(wq * pq * -np.expm1(-xq / lam)))
    return float(sgn * b * (cohesion_part + tan_phi * val))


def compaction_resistance(soil, width: float, sinkage: float) -> float:
    """Bekker's compaction resistance of a track or plate.

    ``R_c = b (kc/b + kphi) z0^(n+1) / (n+1)``, the work per unit travel of pressing a
    rut of width b to depth z0 (plain Bekker law).

    Parameters
    ----------
    soil : BekkerSoil
        Soil with ``n``, ``kc`` [N/m^(n+1)], ``kphi`` [N/m^(n+2)].
    width : float
        Width b [m], > 0.
    sinkage : float
        Sinkage z0 [m], >= 0.

    Returns
    -------
    float
        Resistance R_c [N].
    """
    b = _positive("width", width)
    z0 = _finite("sinkage", sinkage)
    if z0 < 0.0:
        raise ValueError(f"sinkage must be >= 0 m, got {sinkage!r}")
    n = soil.n
    return float(b * _bekker_k(soil, b) * z0 ** (n + 1.0) / (n + 1.0))


@dataclass(frozen=True)
class ElasticCatenary:
    """Solved elastic catenary (Irvine, Cable Structures, 1981).

    Left support at the origin, right support at ``(span, height_difference)``, z up,
    s the unstretched arc length from the left support.

    Attributes
    ----------
    span : float
        Horizontal distance l between the supports [m].
    height_difference : float
        Height h of the right support above the left one [m].
    unstretched_length : float
        Unstretched cable length L0 [m].
    EA : float
        Axial stiffness [N].
    weight_per_length : float
        Weight w per unstretched length [N/m].
    H : float
        Horizontal tension component [N] (constant along the cable).
    V : float
        Upward reaction at the left support [N] (the cable leaves the left support
        with slope dz/dx = -V/H).
    """

    span: float
    height_difference: float
    unstretched_length: float
    EA: float
    weight_per_length: float
    H: float
    V: float

    def x(self, s: ArrayLike) -> float | np.ndarray:
        """Horizontal coordinate x(s) [m] of the material point s [m].

        ``x = H s / EA + (H / w) [asinh(V / H) - asinh((V - w s) / H)]``.
        """
        s = np.asarray(s, dtype=float)
        H, V, w = self.H, self.V, self.weight_per_length
        r = H * s / self.EA + (H / w) * (np.arcsinh(V / H) - np.arcsinh((V - w * s) / H))
        return float(r) if r.ndim == 0 else r

    def z(self, s: ArrayLike) -> float | np.ndarray:
        """Vertical coordinate z(s) [m] of the material point s [m].

        ``z = (w s^2 / 2 - V s) / EA + (1 / w) [sqrt(H^2 + (w s - V)^2) - sqrt(H^2 + V^2)]``.
        """
        s = np.asarray(s, dtype=float)
        H, V, w = self.H, self.V, self.weight_per_length
        r = (0.5 * w * s * s - V * s) / self.EA + (
            np.hypot(H, w * s - V) - math.hypot(H, V)
        ) / w
        return float(r) if r.ndim == 0 else r

    def tension(self, s: ArrayLike) -> float | np.ndarray:
        """Cable tension T(s) = sqrt(H^2 + (V - w s)^2) [N]."""
        s = np.asarray(s, dtype=float)
        r = np.hypot(self.H, self.V - self.weight_per_length * s)
        return float(r) if r.ndim == 0 else r

    def sag_at_midspan(self) -> float:
        """Vertical distance [m] of the point s = L0/2 below the chord between supports."""
        sm = 0.5 * self.unstretched_length
        xm = self.x(sm)
        return float(self.height_difference * xm / self.span - self.z(sm))


def elastic_catenary(
    span: float,
    height_difference: float,
    unstretched_length: float,
    EA: float,
    weight_per_length: float,
) -> ElasticCatenary:
    """Solve Irvine's elastic catenary for the support reactions.

    Solves ``x(L0) = l`` and ``z(L0) = h`` for (H, V) with ``scipy.optimize.root``
    (unknowns ``log H`` and ``V``, so that H stays positive), from the parabolic
    (shallow, inextensible-sag plus elastic-stretch) estimate.

    Parameters
    ----------
    span : float
        Horizontal distance l between the supports [m], > 0.
    height_difference : float
        Height h of the right support above the left one [m].
    unstretched_length : float
        Unstretched length L0 [m], > 0.
    EA : float
        Axial stiffness [N], > 0.
    weight_per_length : float
        Weight w per unstretched length [N/m], > 0.

    Returns
    -------
    ElasticCatenary

    Raises
    ------
    ValueError
        For invalid inputs.
    RuntimeError
        If the solve does not converge.
    """
    l = _positive("span", span)
    h = _finite("height_difference", height_difference)
    L0 = _positive("unstretched_length", unstretched_length)
    ea = _positive("EA", EA)
    w = _positive("weight_per_length", weight_per_length)
    chord = math.hypot(l, h)

    # Parabolic initial guess: shallow parabola of mid-span sag f = w L0 l / (8 H)
    # and length chord + 8 f^2 / (3 l), stretched length L0 (1 + H / EA); the length
    # balance is increasing in H and has one root (slack and taut cables alike).
    def length_gap(log_H: float) -> float:
        H = math.exp(log_H)
        f = w * L0 * l / (8.0 * H)
        return L0 * (1.0 + H / ea) - chord - 8.0 * f * f / (3.0 * l)

    lo, hi = math.log(1e-9 * w * L0), math.log(1e3 * (ea + w * L0))
    H0 = math.exp(optimize.brentq(length_gap, lo, hi, xtol=1e-12))
    V0 = 0.5 * w * L0 - H0 * h / l

    def residual(u: np.ndarray) -> np.ndarray:
        H = math.exp(u[0])
        V = u[1]
        cat = ElasticCatenary(l, h, L0, ea, w, H, V)
        return np.array([cat.x(L0) - l, cat.z(L0) - h]) / chord

    sol = optimize.root(residual, np.array([math.log(H0), V0]), method="hybr", tol=1e-14)
    res = residual(sol.x) if np.all(np.isfinite(sol.x)) else np.array([np.inf])
    if not (np.all(np.isfinite(res)) and np.max(np.abs(res)) < 1e-9):
        raise RuntimeError(
            f"elastic_catenary did not converge (span={l!r}, height_difference={h!r}, "
            f"unstretched_length={L0!r}, EA={ea!r}, w={w!r}): {sol.message} "
            f"(residual {res})"
        )
    return ElasticCatenary(l, h, L0, ea, w, float(math.exp(sol.x[0])), float(sol.x[1]))
