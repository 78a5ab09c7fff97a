"""Input checks and reference geometry shared by `TrackSegment` and `TrackSpan`
(docs/theory.md Sec. 2: L_ref and the lower tangent at q_ref)."""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from exudyn_twt.element.geometry import lower_tangent
from exudyn_twt.support.checks import require_number


def fast_path_default() -> bool:
    """The module switch `exudyn_twt.element.segment.FAST_PATH` (the default of ``fast``), read when a
    segment or span is made; it lives on the public module so that setting it there works."""
    from exudyn_twt.element import segment
    return bool(segment.FAST_PATH)


def _check_states(q: Any, n_wheels: int, name: str) -> np.ndarray:
    """Wheel states ``q`` as a finite (n_wheels, 3) float array (X [m], Z [m], phi [rad])."""
    a = np.asarray(q, dtype=float)
    if a.shape != (n_wheels, 3):
        raise ValueError(f"{name} must have shape ({n_wheels}, 3) (X, Z, phi per wheel), got {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ValueError(f"{name}[{bad[0]}, {bad[1]}] is not finite: {a[bad[0], bad[1]]!r}")
    return a


def _check_no_overlap(q_ref: np.ndarray, radii: np.ndarray) -> None:
    """ValueError if consecutive wheels overlap at ``q_ref`` (centre spacing < r_i + r_{i+1})."""
    gap = np.hypot(np.diff(q_ref[:, 0]), np.diff(q_ref[:, 1])) - (radii[:-1] + radii[1:])
    if np.any(gap < 0.0):
        i = int(np.argmax(gap < 0.0))
        raise ValueError(f"wheels {i} and {i + 1} overlap in q_ref: centre spacing "
                         f"{gap[i] + radii[i] + radii[i + 1]:.6g} m < r_{i} + r_{i + 1} = "
                         f"{radii[i] + radii[i + 1]:.6g} m")


def _check_gravity_pretension(owner: str, gravity: Any, pretension: Any) -> tuple[float, float]:
    """``gravity`` [m/s^2] and ``pretension`` [N] as finite floats, pretension >= 0."""
    gravity = require_number(owner, "gravity", gravity)
    pretension = require_number(owner, "pretension", pretension)
    for nm, val in (("gravity", gravity), ("pretension", pretension)):
        if not math.isfinite(val):
            raise ValueError(f"{nm} must be finite, got {val!r}")
    return gravity, pretension


def _reference_length(owner: str, q_ref: np.ndarray, r_first: float, r_last: float, EA: float,
                      length: Any, pretension: float):
    """The lower tangent from the first to the last wheel at ``q_ref`` and the unstretched
    length L_ref [m] there: ``length``, or chord / (1 + pretension / EA) if it is None
    (theory.md Sec. 3, the paper's Eq. 21-22 measure L from this reference)."""
    tan = lower_tangent(q_ref[0, :2], r_first, q_ref[-1, :2], r_last)
    if length is None:
        L_ref = tan.chord / (1.0 + pretension / EA)
    else:
        L_ref = require_number(owner, "length", length)
        if not math.isfinite(L_ref) or L_ref <= 0.0:
            raise ValueError(f"length must be a positive number of metres, got {length!r}")
    return tan, L_ref
