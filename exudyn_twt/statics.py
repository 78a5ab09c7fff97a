"""Static problems solved with the segment's analytic Jacobian."""
from __future__ import annotations

import numpy as np

from .segment import SegmentSolution, TrackSegment, TrackSolveError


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
    rows = 3 * np.arange(segment.n_wheels) + 1
    scale = max(float(loads.max()), 1.0)
    for it in range(max_iterations + 1):
        sol = segment.solve(q)
        imbalance = sol.forces[:, 1] - loads
        if np.max(np.abs(imbalance)) <= tolerance * scale:
            return q, sol
        Kz = sol.jacobian[np.ix_(rows, rows)]
        dz = np.linalg.solve(Kz, -imbalance)
        limit = 0.02                      # at most 2 cm per iteration while far from balance
        big = np.max(np.abs(dz))
        if big > limit:
            dz *= limit / big
        q[:, 1] += dz
    raise TrackSolveError(f"{segment.name}: wheel loads did not balance after {max_iterations} iterations, "
                          f"worst imbalance {np.max(np.abs(imbalance)):.4g} N")
