"""The soil laws, each written once: compiled scalar functions with their derivatives.

Every user of a soil law calls these: the compiled segment solve (`_fast._soil_contact`,
`_fast.memory_end_forces`), the reference path through the public law objects
(`soils.BekkerSoil.pressure`, `soils.ReeceSoil.pressure`, `shear_stress`,
`repeated_loading_pressure`), the soil memory (`soil_memory`), the drawbar rig and the
closed-form checks of the ANCF rig. docs/theory.md Sec. 5-7 and 16.

Pressure-sinkage laws reach the kernels as a *kind* plus a constants slab at the track
width (`PRESSURE_SLAB` entries). Bekker's ``p = (k_c/b + k_phi) z^n`` and Reece's
``p = (c k_c' + gamma b k_phi') (z/b)^n`` are both power laws in the sinkage at a fixed
width, so both pack into the kind `KIND_POWER` with ``k`` their coefficient at that width
(`soils.BekkerSoil.compiled_law`, `soils.ReeceSoil.compiled_law`); a law of another form
gets a kind of its own in `virgin_pressure`.

The functions are compiled without FMA contraction (unlike the heavy kernels, `_fast._CONTRACT`):
each operation rounds on its own wherever the law is inlined, so the kernels, the reference
path and the law objects give bitwise the same numbers for the same inputs
(tests/test_soil_laws.py). ``fastmath=False`` is explicit on purpose: numba compiles a callee
whose decorator does not say otherwise with its first caller's fastmath flags and keeps that
version for every later caller, so the rounding of a law would depend on which kernel happened
to compile it first. SI units throughout. No Exudyn import.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Pressure-sinkage kinds of the compiled path.
KIND_POWER = 0
KIND_NAMES = {KIND_POWER: "power law in the sinkage (Bekker, Reece)"}

#: Slab of a power-law pressure at one track width: k [N/m^(n+2)], n [-], the onset sinkage
#: delta_0 [m] and the onset quadratic's coefficients a [N/m^3], c2 [N/m^4] (`onset_quadratic`).
P_K, P_N, P_D0, P_A, P_C2 = range(5)
PRESSURE_SLAB = 5


@njit(cache=True, error_model="numpy", fastmath=False)
def onset_quadratic(k, n, d0):
    """Coefficients (a, c2) of ``p = a delta + c2 delta^2`` below delta_0, which matches the power
    law ``k delta^n`` in value and slope at delta_0 (used when n < 1, where the power law's slope
    is infinite at delta = 0)."""
    p0 = k * d0 ** n
    return (2.0 - n) * p0 / d0, (n - 1.0) * p0 / (d0 * d0)


def power_slab(k: float, n: float, d0: float) -> np.ndarray:
    """The constants slab (`PRESSURE_SLAB` floats) of ``p = k delta^n`` with onset sinkage d0 [m]."""
    a, c2 = onset_quadratic(float(k), float(n), float(d0))
    slab = np.empty(PRESSURE_SLAB)
    slab[P_K], slab[P_N], slab[P_D0], slab[P_A], slab[P_C2] = k, n, d0, a, c2
    return slab


@njit(cache=True, error_model="numpy", fastmath=False)
def power_pressure(z, k, n, d0, a, c2):
    """Power-law pressure p [Pa] = k z^n and dp/dz [Pa/m] at sinkage z [m]; 0 for z <= 0, NaN for
    NaN; below d0 the onset quadratic ``z (a + c2 z)`` when n < 1 (C1 at d0)."""
    if math.isnan(z):
        return math.nan, math.nan
    if z <= 0.0:
        return 0.0, 0.0
    if n < 1.0 and z < d0:
        return z * (a + c2 * z), a + 2.0 * c2 * z
    p = k * z ** n
    return p, n * p / z                  # n k z^(n - 1)


@njit(cache=True, error_model="numpy", fastmath=False)
def virgin_pressure(kind, z, slab):
    """Virgin pressure p [Pa] and dp/dz [Pa/m] of the law ``kind`` with constants ``slab``."""
    if kind == KIND_POWER:
        return power_pressure(z, slab[P_K], slab[P_N], slab[P_D0], slab[P_A], slab[P_C2])
    return math.nan, math.nan


@njit(cache=True, error_model="numpy", fastmath=False)
def janosi_hanamoto(p, j, z, cohesion, tan_phi, inv_K, d0):
    """Janosi-Hanamoto shear stress ``tau = -sgn(j) (c h(z) + p tan phi)(1 - exp(-|j|/K))`` [Pa]
    with the smoothstep cohesion ramp h over the onset sinkage d0 [m]; returns tau, dtau/dp [-],
    dtau/dj [Pa/m] (slope -(c h + p tan phi)/K at j = 0) and dtau/dz [Pa/m] at fixed p.
    ``inv_K`` is 1/K [1/m]."""
    x = min(max(z / d0, 0.0), 1.0)
    h = x * x * (3.0 - 2.0 * x)
    dh = (6.0 / d0) * x * (1.0 - x)
    strength = cohesion * h + p * tan_phi
    em = math.expm1(-abs(j) * inv_K)      # exp(-|j|/K) - 1
    mob = math.copysign(-em, j)           # sgn(j) (1 - exp(-|j|/K))
    return -strength * mob, -tan_phi * mob, -strength * (1.0 + em) * inv_K, -cohesion * dh * mob


#: Below this |j|/K [-] `resultant_shear` takes the tangential stiffness from a series: the
#: truncation error x^3/24 of ``(e^x - 1)/x = 1 + x/2 + x^2/6`` is below 4.2e-17 relative there.
RESULTANT_SERIES_X = 1e-5


@njit(cache=True, error_model="numpy", fastmath=False)
def resultant_shear(p, jx, jy, z, cohesion, tan_phi, inv_K, d0):
    """Janosi-Hanamoto shear along the resultant slip (Wong, Theory of Ground Vehicles, ch. 7;
    spec three-d.md Sec. 3): ``tau = -(c h(z) + p tan phi)(1 - exp(-|j|/K)) j/|j|``.

    Parameters
    ----------
    p : float
        Normal pressure [Pa].
    jx, jy : float
        Longitudinal and lateral shear displacement [m] (finite; NaN propagates).
    z : float
        Sinkage [m] (the cohesion ramp h over the onset sinkage ``d0`` [m], as `janosi_hanamoto`).
    cohesion, tan_phi, inv_K : float
        c [Pa], tan(phi) [-], 1/K [1/m].

    Returns
    -------
    tuple of 10 floats
        tau_x, tau_y [Pa]; dtau_x/dp, dtau_y/dp [-]; dtau_x/djx, dtau_x/djy, dtau_y/djx,
        dtau_y/djy [Pa/m] (the symmetric matrix ``A u u^T + B (I - u u^T)``, u = j/|j|);
        dtau_x/dz, dtau_y/dz [Pa/m] at fixed p.

    Notes
    -----
    One source: the magnitude and its derivatives are `janosi_hanamoto` at |j| (``hypot``,
    exact for jy = 0), so ``A = dtau/d|j|`` is that law's slope, and ``B = tau(|j|)/|j|`` is
    ``-(c h + p tan phi) g(|j|)``, g(r) = -expm1(-r/K)/r. Below |j|/K = `RESULTANT_SERIES_X`
    B is ``A (1 + x/2 + x^2/6)`` (``A = -(c h + p tan phi) e^(-x)/K``, so ``B -> A`` and the
    Jacobian tends to the isotropic ``-(c h + p tan phi)/K I``: no 0/0 at j = 0). The stress
    is magnitude times direction; at j = 0 the magnitude is 0 and the direction is taken as
    (sgn jx, 0). At jy = 0, u = (sgn jx, 0) exactly, so tau_x and its derivatives are
    `janosi_hanamoto`'s bitwise (a product by +-1 is exact; tests/test_resultant_shear.py).
    """
    r = math.hypot(jx, jy)
    tau, t_p, a, t_z = janosi_hanamoto(p, r, z, cohesion, tan_phi, inv_K, d0)
    if r > 0.0:
        ux = jx / r
        uy = jy / r
    else:
        ux = math.copysign(1.0, jx)
        uy = 0.0
    x = r * inv_K
    if x < RESULTANT_SERIES_X:
        b = a * (1.0 + x * (0.5 + x / 6.0))
    else:
        b = tau / r
    cross = (a - b) * ux * uy
    return (tau * ux, tau * uy, t_p * ux, t_p * uy,
            a * ux * ux + b * uy * uy, cross, cross, a * uy * uy + b * ux * ux,
            t_z * ux, t_z * uy)


@njit(cache=True, error_model="numpy", fastmath=False)
def unloading_stiffness(zm, pm, dpm, k0, Au):
    """Wong's unloading/reloading stiffness ``k_u = max(k_0 + A_u z_max, p_max / z_max)`` [N/m^3]
    and dk_u/dz_max [N/m^4] for z_max > 0 (the secant bound keeps the rebound inside the
    original surface)."""
    wong = k0 + Au * zm
    secant = pm / zm
    if wong >= secant:
        return wong, Au
    return secant, (dpm * zm - pm) / (zm * zm)


@njit(cache=True, error_model="numpy", fastmath=False)
def reload_line(z, zm, pv, dpv, pm, dpm, k0, Au, d0):
    """Repeated loading (Wong): p [Pa], dp/dz [Pa/m] and dp/dz_max [Pa/m] at sinkage z of soil
    loaded before to z_max, given the virgin law's p_v, p_v' at z (pv, dpv) and at z_max (pm,
    dpm): virgin above z_max, the line ``p_max - k_u (z_max - z)`` below it, 0 in the rut.

    The rut's edge z_e = z_max - p_max / k_u, where the rebounded soil meets the track again,
    is a contact onset like the original surface's: the slope jumps from 0 to k_u. As the
    virgin law's onset is regularised over delta_0 (``d0``, `onset_sinkage`), the line is
    blended into the rut over z_e -+ w, w = min(delta_0, z_e): ``p = (l + e)^2 / (4 e)``,
    l the line's value, e = k_u w (C1; w = z_e keeps p = 0 at and above the original
    surface). Without it Newton stalls where the track lies along the rut's edge between the
    wheels (measured: 87 compiled solves of 25 000 in a 12 s run with memory fell back to
    the continuation; the blend over delta_0 = 2 mm let all the captured cases converge in
    5-6 iterations)."""
    if not (zm > 0.0 and z < zm):
        return pv, dpv, 0.0
    ku, dku = unloading_stiffness(zm, pm, dpm, k0, Au)
    gap = zm - z
    line = pm - ku * gap
    dline_zm = dpm - ku - dku * gap
    ze = zm - pm / ku
    if ze < d0:
        w = ze
        dw = 1.0 - (dpm * ku - pm * dku) / (ku * ku)      # dz_e/dz_max
    else:
        w = d0
        dw = 0.0
    e = ku * w
    if line >= e:
        return line, ku, dline_zm
    if line <= -e or not e > 0.0:
        return 0.0, 0.0, 0.0
    r = (line + e) / (2.0 * e)                # dp/dl in the blend
    de = dku * w + ku * dw
    return (line + e) * r * 0.5, r * ku, r * dline_zm + (r - r * r) * de


@njit(cache=True, error_model="numpy", fastmath=False)
def repeated_loading(kind, z, zm, slab, k0, Au):
    """`reload_line` on the virgin law ``kind``/``slab``: p [Pa], dp/dz, dp/dz_max [Pa/m]."""
    pv, dpv = virgin_pressure(kind, z, slab)
    if not (zm > 0.0 and z < zm):
        return pv, dpv, 0.0
    pm, dpm = virgin_pressure(kind, zm, slab)
    return reload_line(z, zm, pv, dpv, pm, dpm, k0, Au, slab[P_D0])


@njit(cache=True, error_model="numpy", fastmath=False)
def floor_of(zm, pm, dpm, k0, Au, d0):
    """`rebound_floor` from the virgin law's p_max, p_max' at z_max > 0 (pm, dpm) and the onset
    sinkage d0 [m]: (floor [m], dfloor/dz_max [-])."""
    ku, dku = unloading_stiffness(zm, pm, dpm, k0, Au)
    ze = zm - pm / ku
    if ze < d0:
        return 0.0, 0.0
    return ze - d0, 1.0 - (dpm * ku - pm * dku) / (ku * ku)


@njit(cache=True, error_model="numpy", fastmath=False)
def rebound_floor(kind, zm, slab, k0, Au):
    """The sinkage [m] below which soil loaded before to z_max carries nothing (the rebounded rut
    floor where `reload_line`'s blend starts, z_e - w; 0 for virgin soil), and its derivative
    by z_max [-]."""
    if not zm > 0.0:
        return 0.0, 0.0
    pm, dpm = virgin_pressure(kind, zm, slab)
    return floor_of(zm, pm, dpm, k0, Au, slab[P_D0])


@njit(cache=True, error_model="numpy", fastmath=False)
def repeated_loading_floor(kind, z, zm, slab, k0, Au):
    """`repeated_loading` and `rebound_floor` at one point, the virgin law at z_max evaluated once:
    (p [Pa], dp/dz [Pa/m], dp/dz_max [Pa/m], floor [m], dfloor/dz_max [-])."""
    pv, dpv = virgin_pressure(kind, z, slab)
    if not zm > 0.0:
        return pv, dpv, 0.0, 0.0, 0.0
    pm, dpm = virgin_pressure(kind, zm, slab)
    zf, dzf = floor_of(zm, pm, dpm, k0, Au, slab[P_D0])
    if not z < zm:
        return pv, dpv, 0.0, zf, dzf
    p, dp, dpz = reload_line(z, zm, pv, dpv, pm, dpm, k0, Au, slab[P_D0])
    return p, dp, dpz, zf, dzf


@njit(cache=True, error_model="numpy", fastmath=False)
def rate_reference(zs, dzs, zf, dzf):
    """Where the soil was at a ground point at a commit, z_r = max(z_s, z_f, 0), and its slope
    dz_r/dX: z_s [m] the soil's sinkage there (the committed track's), z_f [m] the floor below
    which the soil carries nothing (`viscous_pressure`)."""
    if zs >= zf and zs > 0.0:
        return zs, dzs
    if zf > 0.0:
        return zf, dzf
    return 0.0, 0.0


@njit(cache=True, error_model="numpy", fastmath=False)
def damped_pressure(p, dp, px, z, zr, dzr, c):
    """``max(p + c (z - z_r), 0)`` with its derivatives d/dz and d/dX at fixed z (c = R times the
    rate formula's weight over dt; `viscous_pressure`)."""
    x = p + c * (z - zr)
    if not x > 0.0:
        return 0.0, 0.0, 0.0
    return x, dp + c, px - c * dzr


@njit(cache=True, error_model="numpy", fastmath=False)
def viscous_pressure(p, dp, px, z, zs, dzs, zf, dzf, R, inv_dt):
    """Normal pressure with the soil's vertical damping, ``max(p + R (z - z_r) / dt, 0)`` with
    z_r = max(z_s, z_f, 0), with its derivatives.

    The damping term is Chrono SCM's (SCMTerrain, ``damping_R``: a pressure R [Pa s/m] times the
    soil's vertical speed), the speed taken over the step as (z - z_r)/dt at a fixed ground
    point: z [m] the sinkage now, z_s [m] the soil's sinkage at the same X at the last commit,
    z_f [m] the floor below which the soil carries nothing (0 for virgin soil; the rebounded
    rut floor with soil memory, `rebound_floor`), so that the rate counts from where the soil
    was or from where it begins: a track over a rut's floor touches nothing and is not damped.
    dzs, dzf are their slopes d/dX. p, dp [Pa, Pa/m] are the law's pressure and dp/dz, px
    [Pa/m] its dp/dX at fixed sinkage (soil memory; 0 without). Soil does not pull: where
    unloading is faster than the law's pressure falls the pressure is 0 (the kink lies where
    the track lifts off, as the law's own contact onset; a C1 blend of it was tried and made
    Newton stall in the soil-memory run). Returns (pressure [Pa], d/dz [Pa/m], d/dX at fixed z
    [Pa/m]); R = 0 returns the law's values unchanged. docs/theory.md Sec. 17."""
    c = R * inv_dt
    if c == 0.0:
        return p, dp, px
    zr, dzr = rate_reference(zs, dzs, zf, dzf)
    return damped_pressure(p, dp, px, z, zr, dzr, c)


@njit(cache=True, error_model="numpy", fastmath=False)
def viscous_pressure_bdf2(p, dp, px, z, zs, dzs, zs2, dzs2, zf, dzf, R, inv_dt):
    """`viscous_pressure` with the rate by the second-order backward difference over two steps
    of the same dt (BDF2): dz/dt = (3 z - 4 z_r + z_r2) / (2 dt) = 1.5 (z - (4 z_r - z_r2) / 3) / dt,
    z_r from the last commit (z_s, as in `viscous_pressure`) and z_r2 from the one before
    (z_s2 [m], its slope dzs2; the same floor z_f). docs/theory.md Sec. 17."""
    c = 1.5 * R * inv_dt
    if c == 0.0:
        return p, dp, px
    zr1, dzr1 = rate_reference(zs, dzs, zf, dzf)
    zr2, dzr2 = rate_reference(zs2, dzs2, zf, dzf)
    return damped_pressure(p, dp, px, z, (4.0 * zr1 - zr2) / 3.0, (4.0 * dzr1 - dzr2) / 3.0, c)


@njit(cache=True, error_model="numpy", fastmath=False)
def grid_value(values, first, spacing, X):
    """Linear interpolation of a terrain grid ``values[i]`` at ``x = (first + i) spacing`` [m]:
    the value at X [m] and its slope d/dX; 0 and 0 outside the grid."""
    nv = values.size
    if nv < 2:
        return 0.0, 0.0
    t = X / spacing - first
    if not (t >= 0.0 and t <= nv - 1):
        return 0.0, 0.0
    i = int(min(max(math.floor(t), 0.0), nv - 2))
    v0 = values[i]
    dv = values[i + 1] - v0
    return v0 + (t - i) * dv, dv / spacing


@njit(cache=True, error_model="numpy", fastmath=False)
def shear_from_memory(k0, sp, sigma_A, L, A0, B0, X, contact, jc, recorded, first, spacing):
    """The shear field of the next step with soil memory (`core.soil.SoilContact._commit_memory`): labels
    k0, k0 + 1, ... in ground contact keep their advanced j (``jc``); the others take the j the
    memory records at their position X, unrolled beyond A and B (s < 0, s > L)."""
    out = np.empty(X.size)
    for i in range(X.size):
        if contact[i]:
            out[i] = jc[i]
            continue
        s = (k0 + i) * sp - sigma_A
        x = A0 + s if s < 0.0 else (B0 + (s - L) if s > L else X[i])
        out[i] = grid_value(recorded, first, spacing, x)[0]
    return out


@njit(cache=True, error_model="numpy", fastmath=False)
def ramped_max_sinkage(X, full, settled, first, spacing, lead_x, lead_sign, ramp):
    """z_max [m] the pressure law uses at X [m] and d/dX [-] (`soil_memory.SoilMemory`, Notes):
    the settled record ahead of the leading wheel's switch-on ramp, the full record behind it,
    a smoothstep between half a ramp and 1.5 ramps behind the leading tangent point."""
    zf, dzf = grid_value(full, first, spacing, X)
    zo, dzo = grid_value(settled, first, spacing, X)
    u = lead_sign * (lead_x - X) / ramp - 0.5
    c = min(max(u, 0.0), 1.0)
    h = c * c * (3.0 - 2.0 * c)
    dh = -(lead_sign / ramp) * 6.0 * c * (1.0 - c)
    return zo + h * (zf - zo), dzo + h * (dzf - dzo) + dh * (zf - zo)


@njit(cache=True, error_model="numpy", fastmath=False)
def power_work(z, k, n, d0, a, c2):
    """integral_0^z of `power_pressure` [J/m^2], closed form (z > 0)."""
    if not z > 0.0:
        return 0.0
    if n >= 1.0:
        return k * z ** (n + 1.0) / (n + 1.0)
    if z <= d0:
        return 0.5 * a * z * z + c2 * z ** 3 / 3.0
    return 0.5 * a * d0 * d0 + c2 * d0 ** 3 / 3.0 + k * (z ** (n + 1.0) - d0 ** (n + 1.0)) / (n + 1.0)


@njit(cache=True, error_model="numpy", fastmath=False)
def virgin_work(kind, z, slab):
    """integral_0^z p_v dz [J/m^2] of the law ``kind``/``slab``."""
    if kind == KIND_POWER:
        return power_work(z, slab[P_K], slab[P_N], slab[P_D0], slab[P_A], slab[P_C2])
    return math.nan


@njit(cache=True, error_model="numpy", fastmath=False)
def end_work_of(z, zm, entry, pz, dpz, pm, dpm, wz, wzm, k0, Au):
    """Soil-memory work per unit area at a segment end [J/m^2] and its derivatives by z and z_max
    (`soil_memory.end_work`), given the virgin law at z (p, p') and at z_max, and its work
    integrals wz, wzm from 0 to z and to z_max: at the leading end (``entry``) the work of
    pressing the soil from its rut to z along the repeated-loading law, at the trailing end
    the elastic energy ``p^2 / (2 k_u)`` the soil still holds (z > 0, z_max >= 0)."""
    if z <= 0.0:
        return 0.0, 0.0, 0.0
    if entry:
        if zm <= 0.0:
            return wz, pz, 0.0
        ku, dku = unloading_stiffness(zm, pm, dpm, k0, Au)
        if z > zm:
            return pm * pm / (2.0 * ku) + wz - wzm, pz, pm * dpm / ku - pm * pm * dku / (2.0 * ku * ku) - pm
    elif z >= zm:
        ku, dku = unloading_stiffness(z, pz, dpz, k0, Au)
        return pz * pz / (2.0 * ku), pz * dpz / ku - pz * pz * dku / (2.0 * ku * ku), 0.0
    else:
        ku, dku = unloading_stiffness(zm, pm, dpm, k0, Au)
    p = pm - ku * (zm - z)
    if p <= 0.0:
        return 0.0, 0.0, 0.0
    dp_dz = dpm - ku - dku * (zm - z)
    return p * p / (2.0 * ku), p, p * dp_dz / ku - p * p * dku / (2.0 * ku * ku)


@njit(cache=True, error_model="numpy", fastmath=False)
def end_work(kind, z, zm, entry, slab, k0, Au):
    """`end_work_of` on the law ``kind``/``slab``: (w [J/m^2], dw/dz, dw/dz_max)."""
    if z <= 0.0:
        return 0.0, 0.0, 0.0
    pz, dpz = virgin_pressure(kind, z, slab)
    pm, dpm = virgin_pressure(kind, zm, slab)
    wz = virgin_work(kind, z, slab) if entry else 0.0
    wzm = virgin_work(kind, zm, slab) if entry else 0.0
    return end_work_of(z, zm, entry, pz, dpz, pm, dpm, wz, wzm, k0, Au)


# ------------------------------------------------------------------ elementwise forms (law objects)
@njit(cache=True, error_model="numpy", fastmath=False)
def pressure_array(kind, z, slab):
    """`virgin_pressure` over a 1-D array of sinkages: (p, dp/dz)."""
    p = np.empty_like(z)
    dp = np.empty_like(z)
    for i in range(z.size):
        p[i], dp[i] = virgin_pressure(kind, z[i], slab)
    return p, dp


@njit(cache=True, error_model="numpy", fastmath=False)
def shear_array(p, j, z, cohesion, tan_phi, inv_K, d0):
    """`janosi_hanamoto` over 1-D arrays: (tau, dtau/dp, dtau/dj, dtau/dz)."""
    tau = np.empty_like(p)
    t_p = np.empty_like(p)
    t_j = np.empty_like(p)
    t_d = np.empty_like(p)
    for i in range(p.size):
        tau[i], t_p[i], t_j[i], t_d[i] = janosi_hanamoto(p[i], j[i], z[i], cohesion, tan_phi, inv_K, d0)
    return tau, t_p, t_j, t_d


@njit(cache=True, error_model="numpy", fastmath=False)
def resultant_shear_array(p, jx, jy, z, cohesion, tan_phi, inv_K, d0):
    """`resultant_shear` over 1-D arrays: a (10, n) array, rows in its order (tau_x, tau_y,
    d/dp x2, dtau_x/djx, dtau_x/djy, dtau_y/djx, dtau_y/djy, d/dz x2)."""
    out = np.empty((10, p.size))
    for i in range(p.size):
        v = resultant_shear(p[i], jx[i], jy[i], z[i], cohesion, tan_phi, inv_K, d0)
        for k in range(10):
            out[k, i] = v[k]
    return out


@njit(cache=True, error_model="numpy", fastmath=False)
def reload_array(z, zm, pv, dpv, pm, dpm, k0, Au, d0):
    """`reload_line` over 1-D arrays: (p, dp/dz, dp/dz_max)."""
    p = np.empty_like(z)
    dp = np.empty_like(z)
    dz = np.empty_like(z)
    for i in range(z.size):
        p[i], dp[i], dz[i] = reload_line(z[i], zm[i], pv[i], dpv[i], pm[i], dpm[i], k0, Au, d0)
    return p, dp, dz


@njit(cache=True, error_model="numpy", fastmath=False)
def viscous_array(p, dp, px, z, zs, dzs, zf, dzf, R, inv_dt, zs2, dzs2):
    """`viscous_pressure` over 1-D arrays: (p, dp/dz, dp/dX); with ``zs2``, ``dzs2`` not empty
    `viscous_pressure_bdf2`."""
    pt = np.empty_like(p)
    dpt = np.empty_like(p)
    pxt = np.empty_like(p)
    bdf2 = zs2.size > 0
    for i in range(p.size):
        if bdf2:
            pt[i], dpt[i], pxt[i] = viscous_pressure_bdf2(p[i], dp[i], px[i], z[i], zs[i], dzs[i], zs2[i], dzs2[i],
                                                          zf[i], dzf[i], R, inv_dt)
        else:
            pt[i], dpt[i], pxt[i] = viscous_pressure(p[i], dp[i], px[i], z[i], zs[i], dzs[i], zf[i], dzf[i], R,
                                                     inv_dt)
    return pt, dpt, pxt


@njit(cache=True, error_model="numpy", fastmath=False)
def rebound_floor_array(kind, zm, slab, k0, Au):
    """`rebound_floor` over a 1-D array of z_max: (floor, dfloor/dz_max)."""
    f = np.empty_like(zm)
    df = np.empty_like(zm)
    for i in range(zm.size):
        f[i], df[i] = rebound_floor(kind, zm[i], slab, k0, Au)
    return f, df


@njit(cache=True, error_model="numpy", fastmath=False)
def grid_value_array(X, values, first, spacing):
    """`grid_value` over a 1-D array of positions: (value, slope d/dX)."""
    v = np.empty_like(X)
    dv = np.empty_like(X)
    for i in range(X.size):
        v[i], dv[i] = grid_value(values, first, spacing, X[i])
    return v, dv


@njit(cache=True, error_model="numpy", fastmath=False)
def ramped_max_sinkage_array(X, full, settled, first, spacing, lead_x, lead_sign, ramp):
    """`ramped_max_sinkage` over a 1-D array of positions: (z_max, dz_max/dX)."""
    z = np.empty_like(X)
    dz = np.empty_like(X)
    for i in range(X.size):
        z[i], dz[i] = ramped_max_sinkage(X[i], full, settled, first, spacing, lead_x, lead_sign, ramp)
    return z, dz
