"""Soil memory: a terrain-fixed record of repeated loading (Wong's repetitive-loading model).

A :class:`SoilMemory` holds, on a uniform grid of terrain points ``x_k = k * spacing``,
the largest sinkage z_max [m] the soil has reached there and the shear displacement j [m]
it carried when the track last pressed it. A `TrackSegment` given a memory
(``TrackSegment(..., soil_memory=memory)`` or ``soil_memory=True``) reads it during a
solve, where it is frozen at its committed values, and writes it at ``commit``. Share one
memory between segments (the next track, a second pass) so that they meet the soil the
previous ones left::

    from exudyn_twt.terramechanics.soil_memory import SoilMemory
    memory = SoilMemory(spacing=0.01)
    first = TrackSegment(wheels, track, q_ref, soil="LETE sand", terrain=ground, soil_memory=memory)
    ...                                        # drive over the ground, committing each step
    second = TrackSegment(wheels, track, q_ref, soil="LETE sand", terrain=ground, soil_memory=memory)

Pressure below z_max follows the unloading/reloading line
``p = p_max - k_u (z_max - delta)``, ``k_u = k_0 + A_u z_max`` (Wong), the virgin law
above it; see :meth:`exudyn_twt.terramechanics.soils.BekkerSoil.repeated_loading_pressure` and
docs/theory.md, "Soil memory". Points never loaded are virgin (z_max = 0, j = 0). The
record grows as the contact moves; it is physics core (no Exudyn).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from exudyn_twt.terramechanics import _soil_laws as _laws
from exudyn_twt.terramechanics import soils as _soils

__all__ = ["SoilMemory", "repeated_loading_pressure", "compaction_work", "roll"]

_GROW = 1024          # cells added at a time when the contact leaves the stored range
_PAD = 2              # zero cells kept beyond any written cell (z_max stays continuous)


def _optional_stiffness(key: str, value: Any, unit: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
        raise ValueError(f"SoilMemory: {key} must be a real number [{unit}] or None, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v >= 0.0):
        raise ValueError(f"SoilMemory: {key} (unloading stiffness) must be finite and >= 0 [{unit}], got {value!r}")
    return v


class SoilMemory:
    """Largest sinkage and shear displacement reached at each terrain point.

    Parameters
    ----------
    spacing : float
        Grid spacing along X [m], > 0 (default 1 cm). Between grid points z_max is
        interpolated linearly, so the pressure stays continuous in the track position.
    unload_k0 : float or None
        k_0 [N/m^3], >= 0, of ``k_u = k_0 + A_u z_max``; None: the soil's ``unload_k0``.
    unload_Au : float or None
        A_u [N/m^4], >= 0; None: the soil's ``unload_Au``.

    Attributes
    ----------
    first : int
        Grid index of the first stored value (``x = (first + i) * spacing``).
    max_sinkage : numpy.ndarray
        z_max [m] at the stored grid points.
    shear_displacement : numpy.ndarray
        j [m] at the stored grid points (the last value while loaded).
    settled_sinkage : numpy.ndarray
        z_max [m] the pressure law uses ahead of the activation zone of the leading wheel
        (see Notes): the value before the current leading wheel loaded the point.
    commits : int
        Number of segment commits written into the record.

    Notes
    -----
    The leading wheel. A segment ends at the bottom of its leading roadwheel, so the front
    half of that wheel's footprint, where the soil is loaded, lies outside it; behind the
    bottom the soil unloads. With the unloading line acting there at once, the leading
    wheel would stand on the narrow elastic rebound zone only and dig in without bound
    (measured: the clayey soil rut deepened by 6 cm per metre of travel). The soil under
    the leading wheel's rear half therefore keeps the z_max it had before that wheel
    arrived (``settled_sinkage``), as the mirror image of the missing front half, and the
    new z_max switches on over one wheel radius, from half a radius to 1.5 radii behind
    the leading tangent point (a smoothstep ramp in X, so the law stays C1 in the track
    position and its Jacobian exact). Every following wheel meets the full record.
    """

    def __init__(self, spacing: float = 0.01, *, unload_k0: float | None = None,
                 unload_Au: float | None = None) -> None:
        if isinstance(spacing, bool) or not isinstance(spacing, (int, float, np.number)):
            raise ValueError(f"SoilMemory: spacing must be a number of metres, got {spacing!r}")
        if not (math.isfinite(float(spacing)) and float(spacing) > 0.0):
            raise ValueError(f"SoilMemory: spacing must be finite and > 0 m, got {spacing!r}")
        self.spacing = float(spacing)
        self.unload_k0 = _optional_stiffness("unload_k0", unload_k0, "N/m^3")
        self.unload_Au = _optional_stiffness("unload_Au", unload_Au, "N/m^4")
        if (self.unload_k0 is None) != (self.unload_Au is None):
            raise ValueError("SoilMemory: give unload_k0 [N/m^3] and unload_Au [N/m^4] together, or neither "
                             "(then the soil's values are used)")
        self.first = 0
        self.max_sinkage = np.zeros(0)
        self.shear_displacement = np.zeros(0)
        self.settled_sinkage = np.zeros(0)
        self.commits = 0
        self._dirty: tuple[int, int] | None = None    # grid indices written and not yet settled

    # ------------------------------------------------------------------ queries
    @property
    def x(self) -> np.ndarray:
        """Positions of the stored grid points [m]."""
        return (self.first + np.arange(self.max_sinkage.size)) * self.spacing

    def stiffness(self, soil: Any) -> tuple[float, float]:
        """(k_0 [N/m^3], A_u [N/m^4]) for ``soil``: this memory's values, else the soil's.

        Raises
        ------
        ValueError
            If neither gives them (the message names unload_k0 / unload_Au).
        """
        if self.unload_k0 is not None:
            return self.unload_k0, self.unload_Au
        k0 = getattr(soil, "unload_k0", None)
        Au = getattr(soil, "unload_Au", None)
        if k0 is None or Au is None:
            raise ValueError(f"soil memory: soil {getattr(soil, 'name', soil)!r} has no repeated-loading "
                             f"parameters unload_k0 [N/m^3], unload_Au [N/m^4]; give them to SoilMemory(...) "
                             f"or in the soil file (models/soils/README.md)")
        return float(k0), float(Au)

    def _interp(self, values: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The record ``values`` at X [m] and its slope (`_soil_laws.grid_value`, as the compiled solve reads it)."""
        X = np.asarray(X, dtype=float)
        v, dv = _laws.grid_value_array(np.ascontiguousarray(X).ravel(), values, float(self.first), self.spacing)
        return v.reshape(X.shape), dv.reshape(X.shape)

    def max_sinkage_at(self, X: Any) -> tuple[np.ndarray, np.ndarray]:
        """z_max [m] at positions X [m] and its slope dz_max/dX [-] (0 outside the record)."""
        return self._interp(self.max_sinkage, X)

    def effective_max_sinkage(self, X: Any, lead_x: float, lead_sign: float, ramp: float
                              ) -> tuple[np.ndarray, np.ndarray]:
        """z_max [m] the pressure law uses at X [m] and its slope d/dX [-] (see Notes;
        `exudyn_twt.terramechanics._soil_laws.ramped_max_sinkage`, which the compiled solve calls too).

        Parameters
        ----------
        X : array_like
            Positions [m].
        lead_x : float
            X of the leading tangent point of the segment (committed) [m].
        lead_sign : float
            +1 if the segment moves towards +X (its last wheel leads), -1 otherwise.
        ramp : float
            Length of the switch-on ramp [m] (the leading wheel's radius), > 0.
        """
        X = np.asarray(X, dtype=float)
        z, dz = _laws.ramped_max_sinkage_array(np.ascontiguousarray(X).ravel(), self.max_sinkage,
                                               self.settled_sinkage, float(self.first), self.spacing,
                                               float(lead_x), float(lead_sign), float(ramp))
        return z.reshape(X.shape), dz.reshape(X.shape)

    def activate(self, lead_x: float, lead_sign: float, ramp: float) -> None:
        """Settle the record where the switch-on ramp of the leading wheel is complete."""
        # only cells written since they were last settled can differ (``_dirty``, grid indices)
        if self._dirty is None:
            return
        lo, hi = _settle(self.settled_sinkage, self.max_sinkage, self.first, self.spacing, *self._dirty,
                         float(lead_x), float(lead_sign), float(ramp))
        self._dirty = None if lo > hi else (lo, hi)

    def shear_at(self, X: Any) -> np.ndarray:
        """Recorded shear displacement j [m] at positions X [m] (0 outside the record)."""
        return self._interp(self.shear_displacement, X)[0]

    def copy(self) -> "SoilMemory":
        """An independent copy (e.g. to keep the state after a pass)."""
        new = SoilMemory(self.spacing, unload_k0=self.unload_k0, unload_Au=self.unload_Au)
        new.first = self.first
        new.max_sinkage = self.max_sinkage.copy()
        new.shear_displacement = self.shear_displacement.copy()
        new.settled_sinkage = self.settled_sinkage.copy()
        new.commits = self.commits
        new._dirty = self._dirty
        return new

    # ------------------------------------------------------------------ update
    def _ensure(self, k_lo: int, k_hi: int) -> None:
        """Grow the storage to hold grid indices k_lo..k_hi with _PAD zero cells around."""
        k_lo -= _PAD
        k_hi += _PAD
        n = self.max_sinkage.size
        if n == 0:
            self.first = k_lo - _GROW // 2
            size = k_hi - k_lo + 1 + _GROW
            self.max_sinkage = np.zeros(size)
            self.shear_displacement = np.zeros(size)
            self.settled_sinkage = np.zeros(size)
            return
        lo = self.first
        hi = self.first + n - 1
        if k_lo >= lo and k_hi <= hi:
            return
        add_lo = max(lo - k_lo, _GROW) if k_lo < lo else 0
        add_hi = max(k_hi - hi, _GROW) if k_hi > hi else 0
        self.max_sinkage = np.concatenate([np.zeros(add_lo), self.max_sinkage, np.zeros(add_hi)])
        self.shear_displacement = np.concatenate([np.zeros(add_lo), self.shear_displacement, np.zeros(add_hi)])
        self.settled_sinkage = np.concatenate([np.zeros(add_lo), self.settled_sinkage, np.zeros(add_hi)])
        self.first -= add_lo

    def record(self, nodes: np.ndarray, terrain: Any, material_x: np.ndarray | None = None,
               material_j: np.ndarray | None = None) -> None:
        """Write a committed track state into the record.

        Parameters
        ----------
        nodes : (m, 2) numpy.ndarray
            Track polygon [m] (X, Z) from A to B.
        terrain : Terrain
            The original terrain surface (sinkage = terrain height - track Z).
        material_x, material_j : numpy.ndarray, optional
            Positions X [m] of material grid points of the track in ground contact and
            their shear displacement j [m]; the record takes j there.
        """
        X = np.ascontiguousarray(nodes[:, 0], dtype=float)
        Z = np.ascontiguousarray(nodes[:, 1], dtype=float)
        k_lo = math.ceil(float(X.min()) / self.spacing)
        k_hi = math.floor(float(X.max()) / self.spacing)
        self.commits += 1
        if k_hi < k_lo:
            return
        self._ensure(k_lo, k_hi)
        if material_x is None:
            material_x = material_j = _NO_POINTS
        lo, hi = _record(X, Z, k_lo, k_hi, self.spacing, np.asarray(terrain.x, float),
                         np.asarray(terrain.piece_slope, float), np.asarray(terrain._x0, float),
                         np.asarray(terrain._z0, float), self.max_sinkage, self.shear_displacement, self.first,
                         np.ascontiguousarray(material_x, dtype=float), np.ascontiguousarray(material_j, dtype=float))
        if lo <= hi:
            self._dirty = (lo, hi) if self._dirty is None else (min(lo, self._dirty[0]), max(hi, self._dirty[1]))


_NO_POINTS = np.zeros(0)


@njit(cache=True, error_model="numpy")
def _record(X, Z, k_lo, k_hi, sp, tx, tslope, tx0, tz0, zmax, shear, first, mx, mj):
    """`SoilMemory.record` on the grid cells k_lo..k_hi (stored): the sinkage under the lowest
    track point over each cell (the polygon X, Z may fold back on itself) raises z_max there,
    and the loaded cells take the shear displacement of the material points (mx, mj) over
    them (linear between the points). Returns the first and last loaded cell (lo > hi: none)."""
    n = k_hi - k_lo + 1
    ztrack = np.full(n, np.inf)
    for e in range(X.size - 1):
        a = min(X[e], X[e + 1])
        b = max(X[e], X[e + 1])
        if not b > a:
            continue
        dX = X[e + 1] - X[e]
        dZ = Z[e + 1] - Z[e]
        for i in range(max(math.ceil(a / sp) - k_lo, 0), n):
            x = (k_lo + i) * sp
            if x > b:
                break
            if x < a:
                continue
            z = Z[e] + (x - X[e]) / dX * dZ
            if z < ztrack[i]:
                ztrack[i] = z
    order = np.argsort(mx, kind="mergesort")
    xs = mx[order]
    js = mj[order]
    m = 0
    lo = k_hi + 1
    hi = k_lo - 1
    for i in range(n):
        x = (k_lo + i) * sp
        pc = np.searchsorted(tx, x, side="right")
        sink = tz0[pc] + tslope[pc] * (x - tx0[pc]) - ztrack[i]
        if not (math.isfinite(sink) and sink > 0.0):
            continue
        k = k_lo + i
        lo = min(lo, k)
        hi = max(hi, k)
        c = k - first
        if sink > zmax[c]:
            zmax[c] = sink
        if xs.size and xs[0] <= x <= xs[xs.size - 1]:
            while m < xs.size - 2 and xs[m + 1] <= x:
                m += 1
            if xs.size == 1 or x <= xs[0]:
                shear[c] = js[0]
            elif x >= xs[xs.size - 1]:
                shear[c] = js[xs.size - 1]
            else:
                w = (x - xs[m]) / (xs[m + 1] - xs[m])
                shear[c] = js[m] + w * (js[m + 1] - js[m])
    return lo, hi


@njit(cache=True, error_model="numpy")
def _settle(settled, zmax, first, sp, lo, hi, lead_x, lead_sign, ramp):
    """`SoilMemory.activate` on the cells lo..hi (grid indices) written since they were last
    settled: those 1.5 ramps or more behind the leading tangent point take their z_max.
    Returns the first and last cell still unsettled (lo > hi: none)."""
    nlo = hi + 1
    nhi = lo - 1
    for k in range(lo, hi + 1):
        c = k - first
        if lead_sign * (lead_x - k * sp) >= 1.5 * ramp:
            settled[c] = zmax[c]
        else:
            nlo = min(nlo, k)
            nhi = max(nhi, k)
    return nlo, nhi


def repeated_loading_pressure(soil: Any, sinkage: np.ndarray, width: float, max_sinkage: np.ndarray,
                              unload_k0: float, unload_Au: float
                              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Wong's repeated-loading pressure for any soil law with ``pressure(sinkage, width)``.

    Same law as :meth:`exudyn_twt.terramechanics.soils.BekkerSoil.repeated_loading_pressure` with the
    soil's ``pressure`` as the virgin curve. Returns p [Pa], dp/d(delta) [Pa/m] and
    dp/d(z_max) [Pa/m].
    """
    d = np.ascontiguousarray(sinkage, dtype=float)
    zm = np.ascontiguousarray(np.broadcast_to(np.asarray(max_sinkage, float), d.shape))
    pv, dpv = soil.pressure(d, width)
    pm, dpm = soil.pressure(zm, width)
    return _soils._reload_law(d, zm, np.asarray(pv, float), np.asarray(dpv, float), np.asarray(pm, float),
                              np.asarray(dpm, float), float(unload_k0), float(unload_Au),
                              float(getattr(soil, "onset_sinkage", 2e-3)))


_GL20 = np.polynomial.legendre.leggauss(20)


def _virgin_work(soil: Any, width: float, d: float) -> float:
    """integral_0^d p_v(z) dz [J/m^2]: closed form for a compiled law, else 20-point Gauss."""
    if d <= 0.0:
        return 0.0
    if hasattr(soil, "compiled_law"):
        kind, slab = soil.compiled_law(width)
        return float(_laws.virgin_work(kind, float(d), slab))
    x, wq = _GL20
    cuts = [0.0] + ([soil.onset_sinkage] if 0.0 < getattr(soil, "onset_sinkage", 0.0) < d else []) + [d]
    return float(sum(0.5 * (hi - lo) * np.dot(wq, soil.pressure(lo + 0.5 * (hi - lo) * (x + 1.0), width)[0])
                     for lo, hi in zip(cuts[:-1], cuts[1:])))


def end_work(soil: Any, width: float, sinkage: float, max_sinkage: float, unload_k0: float, unload_Au: float,
             entry: bool) -> tuple[float, float, float]:
    """Work per unit area at a segment end [J/m^2] and its derivatives by delta and z_max.

    ``entry`` (the leading end): the work of pressing the soil from its rut (z_max before,
    the rebound level z_e) to ``sinkage`` along the repeated-loading law, which the track
    does ahead of the segment; exit (the trailing end): the elastic energy the soil still
    holds where the track leaves it, ``p^2 / (2 k_u)``, which it returns as it rebounds.
    Returns (w, dw/d(delta), dw/d(z_max)).
    """
    d, zm = float(sinkage), float(max_sinkage)
    k0, Au = float(unload_k0), float(unload_Au)
    if hasattr(soil, "compiled_law"):
        kind, slab = soil.compiled_law(width)
        w, dw_dd, dw_dz = _laws.end_work(kind, d, zm, bool(entry), slab, k0, Au)
        return float(w), float(dw_dd), float(dw_dz)
    if d <= 0.0:
        return 0.0, 0.0, 0.0
    (pd,), (dpd,) = soil.pressure(np.array([d]), width)
    (pm,), (dpm,) = soil.pressure(np.array([max(zm, 0.0)]), width)
    wd = _virgin_work(soil, width, d) if entry else 0.0
    wm = _virgin_work(soil, width, zm) if entry else 0.0
    w, dw_dd, dw_dz = _laws.end_work_of(d, zm, bool(entry), float(pd), float(dpd), float(pm), float(dpm), wd, wm, k0, Au)
    return float(w), float(dw_dd), float(dw_dz)


def compaction_work(soil: Any, width: float, max_sinkage: Any, unload_k0: float, unload_Au: float) -> np.ndarray:
    """Energy the soil absorbs per unit area when loaded to z_max and unloaded [J/m^2].

    ``w(z_max) = integral_0^z_max p_v(z) dz - p_max^2 / (2 k_u)``: the work of virgin
    loading minus the elastic rebound along the unloading line (k_u as in
    :meth:`exudyn_twt.terramechanics.soils.BekkerSoil.repeated_loading_pressure`). Loading paths that
    only reload below an earlier z_max are elastic, so a pass that takes a point from
    z_max = a to b absorbs ``w(b) - w(a)``, and ``width * mean(w(b) - w(a))`` over uniform
    ground is the pass's compaction resistance [N] (Bekker's R_c with Wong's rebound).

    Parameters
    ----------
    soil : SoilLaw
        Virgin pressure law ``pressure(sinkage, width)``.
    width : float
        Width b [m] (enters the pressure law).
    max_sinkage : array_like
        z_max [m] (values <= 0 give 0).
    unload_k0, unload_Au : float
        k_0 [N/m^3] and A_u [N/m^4].

    Returns
    -------
    numpy.ndarray
        w [J/m^2], the shape of ``max_sinkage``.
    """
    zm = np.atleast_1d(np.asarray(max_sinkage, dtype=float))
    out = np.zeros(zm.shape)
    x, wq = _GL20
    d0 = float(getattr(soil, "onset_sinkage", 0.0) or 0.0)
    for idx in np.ndindex(zm.shape):
        z = zm[idx]
        if not z > 0.0:
            continue
        cuts = [0.0] + ([d0] if 0.0 < d0 < z else []) + [z]      # the law changes form at delta_0
        work = 0.0
        for a, b in zip(cuts[:-1], cuts[1:]):
            pts = a + 0.5 * (b - a) * (x + 1.0)
            work += 0.5 * (b - a) * float(np.dot(wq, soil.pressure(pts, width)[0]))
        (pm,), (dpm,) = soil.pressure(np.array([z]), width)
        ku, _ = _laws.unloading_stiffness(z, float(pm), float(dpm), float(unload_k0), float(unload_Au))
        out[idx] = work - pm * pm / (2.0 * ku)
    return out.reshape(np.shape(max_sinkage))


def roll(segment: Any, loads: Any, speed: float, distance: float, dt: float, *, slip: float = 0.0,
         tolerance: float = 1e-8, max_iterations: int = 30) -> dict[str, np.ndarray]:
    """Drive a track segment over its ground under given wheel loads (a test rig).

    The wheels move forward at ``speed`` and turn at ``-speed / (r (1 - slip))``; their
    heights Z are solved every step (Newton with the segment's exact Jacobian) so that
    the vertical force of the track on wheel i balances ``loads[i]``. The segment is
    committed after every step, so a soil memory records the pass. Starts with a static
    solve at the segment's current committed wheel positions.

    Parameters
    ----------
    segment : TrackSegment
        With ground contact; its committed wheel states are the start.
    loads : array_like, shape (N,)
        Downward load on each wheel [N], > 0.
    speed : float
        Forward speed U [m/s], > 0.
    distance : float
        Travel [m], > 0.
    dt : float
        Step [s], > 0.
    slip : float
        Longitudinal slip i [-], 0 <= i < 1 (0: free rolling, towed).
    tolerance : float
        Vertical force balance, relative to the total load.
    max_iterations : int
        Newton iterations per step.

    Returns
    -------
    dict of numpy.ndarray
        ``x`` (steps,) X of the first wheel [m]; ``z`` (steps, N) wheel heights [m];
        ``forces`` (steps, N, 3); ``resistance`` (steps,) the power the wheels deliver to
        the segment per metre of travel [N], ``-(sum F.v + M omega) / U`` (the element's
        motion resistance; with soil memory smaller than the compaction work, see
        docs/theory.md section 16); ``ground_force`` (steps, 2) [N]; ``solution``, the
        last `SegmentSolution`.

    Raises
    ------
    ValueError
        For bad arguments. `TrackSolveError`/RuntimeError if a step does not balance.
    """
    from exudyn_twt.support.checks import require_number
    N = segment.n_wheels
    W = np.asarray(loads, dtype=float)
    if W.shape != (N,) or not np.all(np.isfinite(W)) or np.any(W <= 0.0):
        raise ValueError(f"roll: loads must be {N} finite positive wheel loads [N], got {loads!r}")
    for nm, val in (("speed", speed), ("distance", distance), ("dt", dt)):
        v = require_number("roll", nm, val)
        if not (math.isfinite(v) and v > 0.0):
            raise ValueError(f"roll: {nm} must be finite and > 0, got {val!r}")
    slip = require_number("roll", "slip", slip)
    if not (0.0 <= slip < 1.0):
        raise ValueError(f"roll: slip must satisfy 0 <= slip < 1, got {slip!r}")
    r = segment.radii
    omega = -speed / (r * (1.0 - slip))
    rows = 3 * np.arange(N) + 1

    def balance(q: np.ndarray, z_prev: np.ndarray, step: float):
        qd = np.zeros_like(q)
        qd[:, 0] = speed if step else 0.0
        qd[:, 2] = omega if step else 0.0
        for it in range(max_iterations + 1):
            if step:
                qd[:, 1] = (q[:, 1] - z_prev) / step
            sol = segment.solve(q, qd, step)
            res = sol.forces[:, 1] - W
            if np.max(np.abs(res)) <= tolerance * W.sum():
                return sol, qd
            if it == max_iterations:
                break
            K = sol.jacobian[np.ix_(rows, rows)]
            if step:
                K = K + sol.damping[np.ix_(rows, rows)] / step
            # dF_Z/dZ < 0 on the ground; a wheel with (almost) no support (in the air, in a
            # rut) gets at least the stiffness W_i / 5 cm, so Newton moves it down and on
            diag = np.diagonal(K).copy()
            K[np.diag_indices(N)] = np.minimum(diag, -W / 0.05)
            dz = np.linalg.solve(K, -res)
            limit = 0.02                       # m per iteration: contact onsets are kinks
            big = np.max(np.abs(dz))
            q[:, 1] += dz * (limit / big if big > limit else 1.0)
        raise RuntimeError(f"roll: vertical balance not reached in {max_iterations} iterations "
                           f"(residual {np.max(np.abs(res)):.3e} N)")

    q = segment._committed.q.copy()
    sol, _ = balance(q, q[:, 1].copy(), 0.0)
    segment.commit(sol)
    steps = int(math.ceil(distance / (speed * dt) - 1e-9))
    out = {"x": np.empty(steps), "z": np.empty((steps, N)), "forces": np.empty((steps, N, 3)),
           "resistance": np.empty(steps), "ground_force": np.empty((steps, 2))}
    for k in range(steps):
        z_prev = q[:, 1].copy()
        q[:, 0] += speed * dt
        q[:, 2] += omega * dt
        sol, qd = balance(q, z_prev, dt)
        segment.commit(sol)
        F = sol.forces
        power = float(np.sum(F[:, 0] * qd[:, 0] + F[:, 1] * qd[:, 1] + F[:, 2] * qd[:, 2]))
        out["x"][k] = q[0, 0]
        out["z"][k] = q[:, 1]
        out["forces"][k] = F
        out["resistance"][k] = -power / speed
        out["ground_force"][k] = sol.ground_force
    out["solution"] = sol
    return out
