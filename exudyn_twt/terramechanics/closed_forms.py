"""Closed-form terramechanics and cable results (test oracles and design estimates).

These are independent of the track element: they restate textbook results for the
laws the element uses, so that simulated results can be checked against them.

- :func:`plate_sinkage`: sinkage of a rigid plate on Bekker soil.
- :func:`tractive_effort_uniform`: Wong's tractive effort for uniform pressure.
- :func:`tractive_effort`: Wong's integral for a given pressure distribution.
- :func:`compaction_resistance`: Bekker's compaction (motion) resistance.
- :func:`elastic_catenary`: Irvine's elastic catenary between two supports.
- :func:`pivot_turn_resisting_moment`, :func:`pivot_turn_moment_quadrature`,
  :func:`kinematic_turning_radius`, :func:`skid_steer_steady_state`: skid steering of a
  two-track vehicle (Steeds; Wong, Theory of Ground Vehicles, ch. 7; spec three-d.md Sec. 4).
- :func:`side_slope_creep_shift`, :func:`side_slope_critical_angle`,
  :func:`side_slope_slide_acceleration`: a tracked vehicle at rest on a side slope, lateral
  Janosi-Hanamoto shear (spec three-d.md Sec. 4 check 5).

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

from exudyn_twt.terramechanics import _soil_laws as laws

__all__ = [
    "plate_sinkage",
    "tractive_effort_uniform",
    "tractive_effort",
    "compaction_resistance",
    "elastic_catenary",
    "ElasticCatenary",
    "pivot_turn_resisting_moment",
    "pivot_turn_moment_quadrature",
    "kinematic_turning_radius",
    "skid_steer_steady_state",
    "SkidSteerState",
    "side_slope_lateral_resistance",
    "side_slope_creep_shift",
    "side_slope_critical_angle",
    "side_slope_slide_acceleration",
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


# ---------------------------------------------------------------------------
# Skid steering (spec three-d.md Sec. 4, checks 3 and 4)
# ---------------------------------------------------------------------------

def pivot_turn_resisting_moment(mu: float, weight: float, contact_length: float) -> float:
    """Moment of turning resistance of a pivot turn, uniform pressure: ``M_r = mu W L / 4`` [N m].

    Both tracks, the shear fully mobilised and acting against the purely lateral sliding of
    every ground point (Steeds; Wong, *Theory of Ground Vehicles*, ch. 7): a track carrying W/2
    on a contact of length L has lateral stress mu p = mu W / (2 b L) and moment
    ``b int |x| mu p dx = mu W L / 8`` about its centre.

    Parameters
    ----------
    mu : float
        Coefficient of lateral resistance [-], >= 0 (tan(phi) for a cohesionless soil).
    weight : float
        Vehicle weight W [N], >= 0.
    contact_length : float
        Contact length L of each track [m], > 0.
    """
    m = _finite("mu", mu)
    w = _finite("weight", weight)
    if m < 0.0:
        raise ValueError(f"mu must be >= 0, got {mu!r}")
    if w < 0.0:
        raise ValueError(f"weight must be >= 0 N, got {weight!r}")
    return m * w * _positive("contact_length", contact_length) / 4.0


def _sampled_pressure(x: ArrayLike, pressure: ArrayLike, name: str = "pressure") -> tuple[np.ndarray, np.ndarray]:
    """x (n,) strictly increasing and p (..., n) finite, >= 0: checked float arrays."""
    xs = np.asarray(x, dtype=float)
    ps = np.asarray(pressure, dtype=float)
    if xs.ndim != 1 or xs.size < 2:
        raise ValueError(f"x must be 1-D with at least 2 samples, got shape {xs.shape}")
    if ps.shape[-1:] != xs.shape or ps.ndim > 2:
        raise ValueError(f"{name} must have shape (n,) or (2, n) with n = len(x) = {xs.size}, got {ps.shape}")
    for label, arr in (("x", xs), (name, ps)):
        bad = np.argwhere(~np.isfinite(arr))
        if bad.size:
            k = tuple(int(v) for v in bad[0])
            raise ValueError(f"{label}[{', '.join(map(str, k))}] = {float(arr[k])!r} is not finite")
    bad = np.flatnonzero(np.diff(xs) <= 0.0)
    if bad.size:
        k = int(bad[0]) + 1
        raise ValueError(f"x must be strictly increasing: x[{k}] = {float(xs[k])!r} <= x[{k - 1}] = {float(xs[k - 1])!r}")
    bad = np.argwhere(ps < 0.0)
    if bad.size:
        k = tuple(int(v) for v in bad[0])
        raise ValueError(f"{name}[{', '.join(map(str, k))}] = {float(ps[k])!r} is negative")
    return xs, ps


def pivot_turn_moment_quadrature(x: ArrayLike, pressure: ArrayLike, width: float, mu: float,
                                 cohesion: float = 0.0) -> float:
    """Pivot-turn moment of turning resistance of both tracks for a given pressure distribution.

    In a pivot turn the sprockets turn so that each belt's ground run has no longitudinal
    velocity over the ground (left belt backward, right belt forward at Omega B/2 relative to
    the hull), so a ground point at (x, y_s) slides purely sideways at Omega x: its shear, fully
    mobilised, is ``c + mu p(x)`` along ``-e_y sgn(x)`` and its moment about the centre x = 0 is
    ``|x| (c + mu p) b dx``. The gauge does not enter (no longitudinal stress acts).

    Parameters
    ----------
    x : array_like, shape (n,)
        Sample positions along each track [m], hull frame (x = 0 the turning centre's abscissa),
        strictly increasing; the contact is [x[0], x[-1]].
    pressure : array_like, shape (n,) or (2, n)
        Pressure p [Pa], >= 0, at the samples: one distribution for both tracks, or the left's
        and the right's; linear between samples.
    width : float
        Track width b [m], > 0.
    mu : float
        Friction coefficient tan(phi) [-], >= 0.
    cohesion : float, optional
        Cohesion c [Pa], >= 0 (acts over the whole contact).

    Returns
    -------
    float
        M_r [N m], ``sum_s b int |x| (c + mu p_s(x)) dx``, integrated exactly for the piecewise
        linear p (two-point Gauss on each interval, split at x = 0: the integrand is a quadratic
        there), so to rounding.
    """
    xs, ps = _sampled_pressure(x, pressure)
    b = _positive("width", width)
    m = _finite("mu", mu)
    c = _finite("cohesion", cohesion)
    if m < 0.0 or c < 0.0:
        raise ValueError(f"mu and cohesion must be >= 0, got mu={mu!r}, cohesion={cohesion!r}")
    ps = np.broadcast_to(ps, (2, xs.size))
    if xs[0] < 0.0 < xs[-1] and 0.0 not in xs:
        k = int(np.searchsorted(xs, 0.0))
        p0 = ps[:, k - 1] + (ps[:, k] - ps[:, k - 1]) * (0.0 - xs[k - 1]) / (xs[k] - xs[k - 1])
        xs = np.insert(xs, k, 0.0)
        ps = np.insert(ps, k, p0, axis=1)
    g = 0.5 / math.sqrt(3.0)
    h = np.diff(xs)
    total = 0.0
    for node in (0.5 - g, 0.5 + g):
        xq = xs[:-1] + node * h
        pq = ps[:, :-1] * (1.0 - node) + ps[:, 1:] * node
        total += float(np.sum(0.5 * h * np.abs(xq) * (2.0 * c + m * pq.sum(axis=0))))
    return b * total


# ---------------------------------------------------------------------------
# Side slope (spec three-d.md Sec. 4, check 5)
# ---------------------------------------------------------------------------

def _slope_angle(alpha: float) -> float:
    a = _finite("alpha", alpha)
    if not abs(a) < 0.5 * math.pi:
        raise ValueError(f"alpha must be an angle in rad with |alpha| < pi/2, got {alpha!r}")
    return a


def _nonnegative(name: str, value: float) -> float:
    v = _finite(name, value)
    if v < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return v


def side_slope_lateral_resistance(alpha: float, weight: float, cohesion: float, friction_angle: float,
                                  contact_area: float) -> float:
    """Fully mobilised lateral resistance of a tracked vehicle on a side slope [N]:
    ``F_max = c A + W cos(alpha) tan(phi)``.

    A vehicle at rest on a plane tilted by alpha about its x axis that shifts sideways as a
    rigid body shears every ground point by the same lateral displacement j, so with the
    Janosi-Hanamoto law ``tau = (c + p tan phi)(1 - exp(-j/K))`` the lateral resistance is
    ``F_max (1 - exp(-j/K))`` whatever the pressure distribution: the pressures integrate to
    the normal load W cos(alpha), the cohesion to c A.

    Parameters
    ----------
    alpha : float
        Slope angle [rad], |alpha| < pi/2.
    weight : float
        Vehicle weight W = m g [N], >= 0.
    cohesion : float
        Soil cohesion c [Pa], >= 0.
    friction_angle : float
        Soil friction angle phi [rad], in [0, pi/2).
    contact_area : float
        A [m^2], >= 0: the contact area of both tracks (2 b L for two tracks of width b and
        contact length L).
    """
    a = _slope_angle(alpha)
    W = _nonnegative("weight", weight)
    c = _nonnegative("cohesion", cohesion)
    phi = _nonnegative("friction_angle", friction_angle)
    if not phi < 0.5 * math.pi:
        raise ValueError(f"friction_angle must be < pi/2 rad, got {friction_angle!r}")
    A = _nonnegative("contact_area", contact_area)
    return c * A + W * math.cos(a) * math.tan(phi)


def side_slope_creep_shift(alpha: float, weight: float, cohesion: float, friction_angle: float,
                           contact_area: float, shear_modulus: float) -> float:
    """Static lateral shift of a tracked vehicle at rest on a side slope [m] (creep regime):
    ``j* = -K ln(1 - W sin|alpha| / (c A + W cos(alpha) tan(phi)))``.

    The equilibrium ``F_max (1 - exp(-j/K)) = W sin|alpha|`` of the downhill weight and the
    lateral Janosi-Hanamoto resistance of a rigid lateral shift j (every ground point sheared by
    j; `side_slope_lateral_resistance`). The shift is downhill, its magnitude returned.

    Parameters
    ----------
    alpha, weight, cohesion, friction_angle, contact_area
        As `side_slope_lateral_resistance` (rad, N, Pa, rad, m^2).
    shear_modulus : float
        Janosi-Hanamoto shear deformation modulus K [m], > 0.

    Raises
    ------
    ValueError
        At or above the critical angle (`side_slope_critical_angle`): no static shift, the
        vehicle slides.
    """
    F = side_slope_lateral_resistance(alpha, weight, cohesion, friction_angle, contact_area)
    K = _positive("shear_modulus", shear_modulus)
    r = _nonnegative("weight", weight) * math.sin(abs(float(alpha)))
    if not r < F:
        raise ValueError(f"alpha = {alpha!r} rad: W sin(alpha) = {r:.6g} N >= c A + W cos(alpha) tan(phi) = "
                         f"{F:.6g} N, at or above the critical angle: the vehicle slides, no static shift")
    return -K * math.log1p(-r / F)


def side_slope_critical_angle(weight: float, cohesion: float, friction_angle: float, contact_area: float) -> float:
    """The side slope above which a tracked vehicle slides [rad]: the root of
    ``W sin(alpha) = c A + W cos(alpha) tan(phi)``, ``alpha_c = phi + asin(c A cos(phi) / W)``.

    Parameters as `side_slope_lateral_resistance` (N, Pa, rad, m^2), ``weight`` > 0.

    Returns
    -------
    float
        alpha_c [rad] in [phi, pi/2]; pi/2 where c A >= W (it holds on any slope short of the
        vertical). For c = 0 it is phi.
    """
    W = _positive("weight", weight)
    side_slope_lateral_resistance(0.0, W, cohesion, friction_angle, contact_area)   # the checks
    phi = float(friction_angle)
    k = float(cohesion) * float(contact_area) / W
    if k >= 1.0:
        return 0.5 * math.pi
    return min(phi + math.asin(k * math.cos(phi)), 0.5 * math.pi)


def side_slope_slide_acceleration(alpha: float, mass: float, cohesion: float, friction_angle: float,
                                  contact_area: float, gravity: float = 9.81) -> float:
    """Downhill acceleration of a tracked vehicle sliding sideways on a side slope [m/s^2], the
    lateral shear fully mobilised (j >> K): ``a = g (sin|alpha| - cos(alpha) tan(phi)) - c A / m``.

    Parameters
    ----------
    alpha : float
        Slope angle [rad], |alpha| < pi/2.
    mass : float
        Vehicle mass m [kg], > 0 (everything the soil carries: hull, running gear, tracks).
    cohesion, friction_angle, contact_area
        c [Pa], phi [rad], A [m^2] (both tracks), as `side_slope_lateral_resistance`.
    gravity : float
        g [m/s^2], > 0.

    Returns
    -------
    float
        a [m/s^2]; > 0 above the critical angle (`side_slope_critical_angle`), <= 0 below it
        (no slide: the value is then only the fully mobilised force balance per unit mass).
    """
    m = _positive("mass", mass)
    g = _positive("gravity", gravity)
    F = side_slope_lateral_resistance(alpha, m * g, cohesion, friction_angle, contact_area)
    return g * math.sin(abs(float(alpha))) - F / m


def kinematic_turning_radius(speed_ratio: float, gauge: float) -> float:
    """Turning radius without slip, ``R = (B/2) (K + 1)/(K - 1)`` [m], K the ratio of the outer
    to the inner sprocket speed (inf for K = 1, 0 for the pivot K = -1).

    `skid_steer_steady_state` tends to it where the turn needs no thrust (a short contact,
    L/B -> 0), not as the soil's shear modulus K -> 0: there it tends to its Coulomb limit, a
    larger radius (tests/test_skid_steer.py::test_limits_of_the_radius)."""
    k = _finite("speed_ratio", speed_ratio)
    B = _positive("gauge", gauge)
    if k == 1.0:
        return math.inf
    return 0.5 * B * abs((k + 1.0) / (k - 1.0))


@dataclass(frozen=True)
class SkidSteerState:
    """Steady turning of a two-track vehicle (`skid_steer_steady_state`). Hull frame: x forward,
    y left, z up; left track at y = +B/2 (index 0), right at -B/2 (index 1).

    Attributes
    ----------
    radius : float
        Turning radius [m], the hull centre's distance from the turn centre, ``|V| / |Omega|``
        (inf on a straight run).
    yaw_rate : float
        Omega [rad/s], > 0 turning left.
    forward_speed, lateral_speed : float
        The hull centre's velocity (u, v) [m/s] in the hull frame.
    turn_centre_offset : float
        Longitudinal position of the turn centre [m] in the hull frame, ``-v / Omega`` (0 on a
        straight run).
    belt_speed : tuple of float
        Each belt's ground-run speed backward relative to the hull, r omega [m/s] (left, right).
    slip : tuple of float
        Longitudinal slip ``i = 1 - (u - Omega y_s) / (r omega_s)`` [-] (left, right).
    force_x, force_y : tuple of float
        Ground shear force on each track [N], hull frame (left, right); force_x is the track's
        thrust.
    torque : tuple of float or None
        Sprocket torques ``r F_x`` [N m] (left, right); None without a sprocket radius.
    resisting_moment : float
        Moment of turning resistance [N m]: the lateral shear's moment about the hull centre,
        opposing the yaw (positive); 0 on a straight run.
    thrust_moment : float
        The yaw moment of the tracks' thrusts ``-sum y_s F_x,s`` [N m], signed as the yaw.
    normal_load : tuple of float
        The load each track's pressure carries, ``b int p dx`` [N].
    external_moment : float
        Yaw moment [N m] applied to the hull from outside to hold a prescribed yaw rate
        (``yaw_rate`` given); 0 for free steady turning.
    residual : float
        Largest equilibrium residual, relative to the soil's strength force
        (c 2 b L + W tan phi) and moment (that times L).
    """

    radius: float
    yaw_rate: float
    forward_speed: float
    lateral_speed: float
    turn_centre_offset: float
    belt_speed: tuple[float, float]
    slip: tuple[float, float]
    force_x: tuple[float, float]
    force_y: tuple[float, float]
    torque: tuple[float, float] | None
    resisting_moment: float
    thrust_moment: float
    normal_load: tuple[float, float]
    external_moment: float
    residual: float


_GAUSS10_X, _GAUSS10_W = np.polynomial.legendre.leggauss(10)


def _motion_integrals(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """int_0^1 (cos, sin, u cos, u sin)(theta u) du, with series for |theta| < 1e-3 (first
    neglected term theta^6 / 5040 < 2e-22)."""
    small = np.abs(theta) < 1e-3
    th = np.where(small, 1.0, theta)
    t2 = theta * theta
    c0 = np.where(small, 1.0 - t2 / 6.0 + t2 * t2 / 120.0, np.sin(th) / th)
    s0 = np.where(small, theta * (0.5 - t2 / 24.0 + t2 * t2 / 720.0), 2.0 * np.sin(0.5 * th) ** 2 / th)
    c1 = np.where(small, 0.5 - t2 / 8.0 + t2 * t2 / 144.0, (th * np.sin(th) + np.cos(th) - 1.0) / (th * th))
    s1 = np.where(small, theta * (1.0 / 3.0 - t2 / 30.0 + t2 * t2 / 840.0), (np.sin(th) - th * np.cos(th)) / (th * th))
    return c0, s0, c1, s1


def _track_nodes(L: float, focus: Sequence[float], samples: np.ndarray, panels: int):
    """Gauss-Legendre nodes and weights on [-L/2, L/2]: ``panels`` uniform panels, the pressure
    samples, and panels refined geometrically (down to 1e-13 L) at the focus points (the contact
    ends, where |j| -> 0, and the point of zero lateral slip, where the sliding direction turns)."""
    half = 0.5 * L
    edges = [np.linspace(-half, half, panels + 1), samples]
    steps = L * 0.5 ** np.arange(1, 44)
    for f in focus:
        if -half <= f <= half:
            edges += [[f], f + steps, f - steps]
    e = np.concatenate(edges)
    e = np.unique(e[(e >= -half) & (e <= half)])
    h = np.diff(e)
    xq = (e[:-1, None] + 0.5 * h[:, None] * (_GAUSS10_X[None, :] + 1.0)).ravel()
    wq = (0.5 * h[:, None] * _GAUSS10_W[None, :]).ravel()
    return xq, wq


def skid_steer_steady_state(
    soil,
    weight: float,
    contact_length: float,
    width: float,
    gauge: float,
    speed_ratio: float,
    *,
    outer_speed: float = 1.0,
    turn: str = "left",
    pressure: tuple | None = None,
    sprocket_radius: float | None = None,
    motion_resistance: float = 0.0,
    mass: float | None = None,
    displacement: str = "world",
    shear_direction: str = "sliding",
    panels: int = 200,
    yaw_rate: float | None = None,
) -> SkidSteerState:
    """Wong's steady-state skid steering on soft ground from the shear stress-shear displacement
    relation (Wong, *Theory of Ground Vehicles*, ch. 7): turning radius, yaw rate, slips, track
    forces, sprocket torques and moment of turning resistance for given sprocket speeds.

    Parameters
    ----------
    soil : BekkerSoil or ReeceSoil
        Soil with ``cohesion`` c [Pa], ``friction_angle`` phi [rad], ``shear_modulus`` K [m].
    weight : float
        Vehicle weight W [N], > 0 (half on each track, uniform, unless ``pressure`` is given).
    contact_length, width, gauge : float
        Track contact length L, width b and gauge B (centre to centre) [m], > 0.
    speed_ratio : float
        K_s = omega_outer / omega_inner of the sprocket speeds, |K_s| >= 1: 1 a straight run,
        -1 a pivot turn (counter-rotating sprockets).
    outer_speed : float, optional
        The outer belt's ground-run speed relative to the hull, r omega_outer [m/s], > 0.
    turn : {"left", "right"}, optional
        Direction of the turn: the inner track is on that side.
    pressure : tuple, optional
        ``(x, p)`` or ``(x, p_left, p_right)``: samples x [m] in [-L/2, L/2] (hull frame, x = 0 the
        vehicle centre), pressure [Pa] linear between them, 0 outside; default uniform
        W / (2 b L). The loads are used as given (`SkidSteerState.normal_load` reports them).
    sprocket_radius : float, optional
        r [m], > 0, for the sprocket torques.
    motion_resistance : float, optional
        Coefficient f_r [-], >= 0, of an external resistance ``f_r`` times each track's load,
        against that track's direction of travel (compaction, bulldozing; default 0).
    mass : float, optional
        Vehicle mass [kg] > 0: include the centrifugal (inertial) force ``m a`` of the steady
        turn, a = (-Omega v, Omega u), in the force balance (no load transfer: the pressure stays
        as given). Default None: neglected.
    displacement : {"world", "hull"}, optional
        How a ground point's shear displacement since it entered the contact is accumulated:
        ``"world"`` (default, Wong) the point's displacement over the ground, expressed in the
        hull axes now (exact for the rigid, rotating hull); ``"hull"`` the integral of its
        hull-frame sliding velocity (spec three-d.md Sec. 3, the element's j_x, j_y, without the
        frame's rotation).
    shear_direction : {"sliding", "displacement"}, optional
        Direction of the shear stress: ``"sliding"`` (default, Wong) against the point's present
        sliding velocity; ``"displacement"`` against the shear displacement j (spec three-d.md
        Sec. 3's law as written). The magnitude is the Janosi-Hanamoto law of |j| either way,
        evaluated by `_soil_laws.resultant_shear` (one source; the cohesion fully switched on).
    panels : int, optional
        Uniform quadrature panels per track (10-point Gauss each, plus geometric refinement at
        the contact ends and at the point of zero lateral slip), >= 10.
    yaw_rate : float, optional
        Prescribe Omega [rad/s] (the hull's yaw driven from outside, spec three-d.md Sec. 4,
        check 3): (u, v) then solve the two force balances and the yaw moment the hull needs is
        returned as `SkidSteerState.external_moment`. Default None: free steady turning, the
        yaw moment balanced by the tracks' thrusts.

    Returns
    -------
    SkidSteerState

    Notes
    -----
    Kinematics (hull frame, steady): the hull centre moves at (u, v) and yaws at Omega; a ground
    point of track s at (x, y_s) is a belt element that moves relative to the hull at the belt
    speed w_s = r omega_s backward, entering the contact at x_e = L/2 (w_s > 0) or -L/2 (w_s < 0),
    at time t = (x_e - x) / w_s before now. Its sliding velocity over the (fixed) ground is its
    world velocity, ``(a_s, v + Omega x)``, a_s = u - Omega y_s - w_s. Its shear displacement is
    ``j = int_0^t Rot(-Omega sigma) (a_s, v + Omega (x + w_s sigma)) d sigma`` (``"world"``; the
    rotation dropped for ``"hull"``), in closed form. The shear stress has the Janosi-Hanamoto
    magnitude ``(c + p tan phi)(1 - exp(-|j|/K))``; the unknowns (u, v, Omega) solve the balance of
    the longitudinal and lateral forces and the yaw moment about the centre (three equations,
    ``scipy.optimize.root``, from the kinematic guess). A run with equal belt speeds and equal
    pressure on both sides is straight by symmetry: Omega = v = 0 is imposed, u solved alone.

    Assumptions: level, rigid-in-plane hull, flat contact of length L centred at the hull centre,
    centre of gravity at the hull centre; the pressure is given (no slip sinkage, no load transfer,
    no bulldozing of the track's side faces); soil under each track virgin (no multi-pass);
    the sprocket torque is r times the track's ground thrust (no internal losses); the
    centrifugal force only with ``mass``, as a lateral (and longitudinal) force.

    With the stress against the sliding velocity and |j| >> K the pivot turn gives
    `pivot_turn_resisting_moment`; against the displacement it does not (a point entering at the
    rear slides out and back, j_y keeps one sign along the track): tests/test_skid_steer.py shows
    both.
    """
    c = _finite("soil.cohesion", soil.cohesion)
    tan_phi = math.tan(_finite("soil.friction_angle", soil.friction_angle))
    K = _positive("soil.shear_modulus", soil.shear_modulus)
    W = _positive("weight", weight)
    L = _positive("contact_length", contact_length)
    b = _positive("width", width)
    B = _positive("gauge", gauge)
    ks = _finite("speed_ratio", speed_ratio)
    if not abs(ks) >= 1.0:
        raise ValueError(f"speed_ratio must satisfy |K_s| >= 1 (outer over inner sprocket speed), got {speed_ratio!r}")
    vo = _positive("outer_speed", outer_speed)
    if turn not in ("left", "right"):
        raise ValueError(f"turn must be 'left' or 'right', got {turn!r}")
    if displacement not in ("world", "hull"):
        raise ValueError(f"displacement must be 'world' or 'hull', got {displacement!r}")
    if shear_direction not in ("sliding", "displacement"):
        raise ValueError(f"shear_direction must be 'sliding' or 'displacement', got {shear_direction!r}")
    r_s = None if sprocket_radius is None else _positive("sprocket_radius", sprocket_radius)
    fr = _finite("motion_resistance", motion_resistance)
    if fr < 0.0:
        raise ValueError(f"motion_resistance must be >= 0, got {motion_resistance!r}")
    m = 0.0 if mass is None else _positive("mass", mass)
    om_fixed = None if yaw_rate is None else _finite("yaw_rate", yaw_rate)
    if isinstance(panels, bool) or not isinstance(panels, (int, np.integer)) or panels < 10:
        raise ValueError(f"panels must be an integer >= 10, got {panels!r}")

    half = 0.5 * L
    if pressure is None:
        xs = np.array([-half, half])
        ps = np.full((2, 2), W / (2.0 * b * L))
    else:
        if not isinstance(pressure, (tuple, list)) or len(pressure) not in (2, 3):
            raise ValueError("pressure must be (x, p) or (x, p_left, p_right) of sampled arrays")
        xs, ps = _sampled_pressure(pressure[0], np.array(pressure[1:]) if len(pressure) == 3 else pressure[1])
        ps = np.array(np.broadcast_to(ps, (2, xs.size)))
        tol = 1e-12 * L
        if xs[0] < -half - tol or xs[-1] > half + tol:
            raise ValueError(f"pressure samples x must lie in [-L/2, L/2] = [{-half!r}, {half!r}] m, got "
                             f"[{float(xs[0])!r}, {float(xs[-1])!r}]")
    loads = tuple(float(b * np.sum(0.5 * np.diff(xs) * (p[1:] + p[:-1]))) for p in ps)

    inner = vo / ks
    belt = (inner, vo) if turn == "left" else (vo, inner)         # (left, right) r omega
    ys = (0.5 * B, -0.5 * B)

    force_scale = c * 2.0 * b * L + W * tan_phi
    if not force_scale > 0.0:
        raise ValueError("the soil has no strength (cohesion = 0 and friction_angle = 0): no turn can be resisted")

    def tracks(u: float, v: float, om: float):
        out = []
        for s in (0, 1):
            w = belt[s]
            x_e = half if w > 0.0 else -half
            a = u - om * ys[s] - w
            zero_lateral = -v / om if om != 0.0 else math.nan
            xq, wq = _track_nodes(L, (-half, half, zero_lateral), xs, panels)
            t = (x_e - xq) / w
            b0 = v + om * xq
            if displacement == "world":
                c0, s0, c1, s1 = _motion_integrals(om * t)
            else:
                c0, s0, c1, s1 = np.ones_like(t), np.zeros_like(t), np.full_like(t, 0.5), np.zeros_like(t)
            jx = t * (a * c0 + b0 * s0) + om * w * t * t * s1
            jy = t * (-a * s0 + b0 * c0) + om * w * t * t * c1
            jm = np.hypot(jx, jy)
            if shear_direction == "sliding":
                vm = np.hypot(a, b0)
                moving = vm > 0.0
                ex = np.where(moving, a / np.where(moving, vm, 1.0), 0.0)
                ey = np.where(moving, b0 / np.where(moving, vm, 1.0), 0.0)
                ex = np.where(moving, ex, np.where(jm > 0.0, jx / np.where(jm > 0.0, jm, 1.0), 0.0))
                ey = np.where(moving, ey, np.where(jm > 0.0, jy / np.where(jm > 0.0, jm, 1.0), 0.0))
                jx, jy = jm * ex, jm * ey
            p = np.interp(xq, xs, ps[s], left=0.0, right=0.0)
            law = laws.resultant_shear_array(np.ascontiguousarray(p), np.ascontiguousarray(jx),
                                             np.ascontiguousarray(jy), np.ones_like(p), c, tan_phi, 1.0 / K, 1.0)
            tx, ty = law[0], law[1]
            fx = b * float(np.sum(wq * tx))
            fy = b * float(np.sum(wq * ty))
            mz_lat = b * float(np.sum(wq * xq * ty))
            out.append((fx, fy, mz_lat, a))
        return out

    def resistance(u: float, om: float):
        rx = [-fr * loads[s] * math.copysign(1.0, u - om * ys[s]) if u - om * ys[s] != 0.0 else 0.0
              for s in (0, 1)]
        return rx, -sum(ys[s] * rx[s] for s in (0, 1))

    def residual(q: np.ndarray) -> np.ndarray:
        u, v, om = float(q[0]), float(q[1]), float(q[2])
        tr = tracks(u, v, om)
        rx, mr = resistance(u, om)
        fx = sum(t[0] for t in tr) + sum(rx) + m * om * v
        fy = sum(t[1] for t in tr) - m * om * u
        mz = sum(t[2] - ys[s] * tr[s][0] for s, t in enumerate(tr)) + mr
        return np.array([fx / force_scale, fy / force_scale, mz / (force_scale * L)])

    straight = belt[0] == belt[1] and np.array_equal(ps[0], ps[1]) and om_fixed is None
    u0 = 0.5 * (belt[0] + belt[1])
    om0 = (belt[1] - belt[0]) / B
    if om_fixed is not None:
        sol = optimize.root(lambda q: residual(np.array([q[0], q[1], om_fixed]))[:2], np.array([u0, 0.0]),
                            method="hybr", tol=1e-14)
        q = np.array([float(sol.x[0]), float(sol.x[1]), om_fixed])
    elif straight:
        sol = optimize.root(lambda q: residual(np.array([q[0], 0.0, 0.0]))[:1], np.array([u0]), method="hybr",
                            tol=1e-14)
        q = np.array([float(sol.x[0]), 0.0, 0.0])
    else:
        sol = optimize.root(residual, np.array([u0, 0.0, om0]), method="hybr", tol=1e-14)
        q = sol.x
        if not np.max(np.abs(residual(q))) < 1e-9:
            sol = optimize.root(residual, np.array([u0, 0.0, om0]), method="lm", tol=1e-14)
            q = sol.x
    res = residual(q)
    external = 0.0
    if om_fixed is not None:
        external = -float(res[2]) * force_scale * L
        res = res[:2]
    worst = float(np.max(np.abs(res)))
    if not worst < 1e-9:
        raise RuntimeError(f"skid_steer_steady_state did not converge (speed_ratio={speed_ratio!r}): "
                           f"{sol.message}; residual {res}")
    u, v, om = (float(val) for val in q)
    tr = tracks(u, v, om)
    speed = math.hypot(u, v)
    radius = math.inf if om == 0.0 else speed / abs(om)
    lateral = sum(t[2] for t in tr)
    return SkidSteerState(
        radius=radius, yaw_rate=om, forward_speed=u, lateral_speed=v,
        turn_centre_offset=0.0 if om == 0.0 else -v / om,
        belt_speed=(float(belt[0]), float(belt[1])),
        slip=tuple(1.0 - (u - om * ys[s]) / belt[s] for s in (0, 1)),
        force_x=(tr[0][0], tr[1][0]), force_y=(tr[0][1], tr[1][1]),
        torque=None if r_s is None else (r_s * tr[0][0], r_s * tr[1][0]),
        resisting_moment=0.0 if om == 0.0 else -math.copysign(1.0, om) * lateral,
        thrust_moment=-sum(ys[s] * tr[s][0] for s in (0, 1)),
        normal_load=loads, external_moment=external, residual=worst)
