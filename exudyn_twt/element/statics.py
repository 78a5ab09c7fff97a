"""Static problems solved with the segment's analytic Jacobian."""
from __future__ import annotations

import math

import numpy as np

from exudyn_twt.terramechanics.closed_forms import plate_sinkage
from exudyn_twt.element.segment import SegmentSolution, TrackSegment, TrackSolveError


def check_soil_carries(soil, load: float, width: float, length: float, radius: float, what: str = "the load") -> None:
    """Refuse a soil that cannot carry ``load`` on a track of ``width`` x ``length``.

    The Bekker plate sinkage z0 = (W / (b l) / (kc / b + kphi))^(1/n) of the loaded track
    must stay below the roadwheel ``radius`` [m]: deeper, the hull would rest on the soil,
    which the model does not represent (and the wheels lose the track). Soils without
    Bekker parameters (``n``, ``kc``, ``kphi``) are not checked.

    Raises
    ------
    ValueError
        Naming the soil, the sinkage and the radius.
    """
    if not (all(hasattr(soil, a) for a in ("n", "kc", "kphi"))
            or all(hasattr(soil, a) for a in ("n", "kc_prime", "kphi_prime", "unit_weight"))):
        return
    try:
        z0 = plate_sinkage(soil, load, width, length)
    except OverflowError:            # a load of, say, 1e308 N: deeper than any float
        z0 = math.inf
    if z0 >= radius:
        name = getattr(soil, "name", type(soil).__name__)
        raise ValueError(f"soil {name!r} cannot carry {what}: the Bekker plate sinkage under {load / 1e3:.4g} kN "
                         f"on {width:g} m x {length:g} m of track is {z0:.3f} m, more than the roadwheel radius "
                         f"{radius:g} m (the hull would rest on the soil, which this model does not represent)")


def settle_wheels(segment: TrackSegment, q: np.ndarray, loads: np.ndarray, *, tolerance: float = 1e-9,
                  max_iterations: int = 40) -> tuple[np.ndarray, SegmentSolution]:
    """Find the wheel heights at which each wheel carries a given vertical load.

    Newton on the wheel heights Z_i with the element's Jacobian block dF_Z/dZ, wheel X
    and phi held: the static "vehicle sitting on the ground" problem of one segment.

    Parameters
    ----------
    segment : TrackSegment
        The segment (must have ground contact, or the heights are undetermined).
    q : array_like, shape (N, 3)
        Starting wheel states (X [m], Z [m], phi [rad]); the Z values are a guess.
    loads : array_like, shape (N,)
        Downward load each wheel applies to the track [N] (positive), i.e. the track
        pushes back with F_Z = +load at equilibrium.
    tolerance : float
        Relative tolerance on the load balance.
    max_iterations : int
        Outer Newton iteration limit.

    Returns
    -------
    q : numpy.ndarray, shape (N, 3)
        Wheel states at equilibrium.
    sol : SegmentSolution
        The segment solution there.

    Raises
    ------
    TrackSolveError
        If the load balance does not converge.
    """
    q = np.array(q, dtype=float)
    loads = np.asarray(loads, dtype=float)
    if loads.shape != (segment.n_wheels,) or np.any(~np.isfinite(loads)) or np.any(loads < 0):
        raise ValueError(f"loads must be {segment.n_wheels} non-negative finite values in N, got {loads!r}")
    if segment.has_ground:
        chord = float(np.hypot(*(q[-1, :2] - q[0, :2])))
        check_soil_carries(segment.soil, float(loads.sum()), segment.track.width, chord, float(segment.radii.min()),
                           f"the {loads.sum() / 1e3:.4g} kN on {segment.name!r}")
    rows = 3 * np.arange(segment.n_wheels) + 1
    scale = max(float(loads.max()), 1.0)
    for it in range(max_iterations + 1):
        sol = segment.solve(q)
        imbalance = sol.forces[:, 1] - loads
        if np.max(np.abs(imbalance)) <= tolerance * scale:
            return q, sol
        Kz = sol.jacobian[np.ix_(rows, rows)]
        try:
            dz = np.linalg.solve(Kz, -imbalance)
        except np.linalg.LinAlgError:
            free = [i for i in range(segment.n_wheels) if not np.any(Kz[i])]
            raise TrackSolveError(f"{segment.name}: wheel loads cannot balance: wheels {free} carry no load at "
                                  f"Z = {np.round(q[free, 1], 4).tolist()} m (off the track)") from None
        limit = 0.02                      # at most 2 cm per iteration while far from balance
        big = np.max(np.abs(dz))
        if big > limit:
            dz *= limit / big
        q[:, 1] += dz
    raise TrackSolveError(f"{segment.name}: wheel loads did not balance after {max_iterations} iterations, "
                          f"worst imbalance {np.max(np.abs(imbalance)):.4g} N")
