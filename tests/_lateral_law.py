"""Helpers of the 3D checks (tests/test_side_slope.py, tests/test_twist_roll.py): a parked 3D
M1A1 and the lateral shear commit without the restart at a reversal."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from exudyn_twt.vehicles.vehicle import load_vehicle
from exudyn_twt.vehicles.vehicle_3d import speed_ratio_steering

PARK_DAMPING = 1e6            # N m s/rad per side: the sprockets held to the hull (a parking brake's damper)


def parked_vehicle():
    """The 3D M1A1 with its sprockets held to the hull (speed-ratio servos at zero speed)."""
    v = load_vehicle("m1a1_3d")
    return replace(v, steering=speed_ratio_steering([0.0, 60.0], [0.0, 0.0], [1.0, 1.0], PARK_DAMPING))


def accumulating_commit():
    """`_fast.commit_lateral_shear` without the restart at a reversal (j_y + v_y dt always): the
    pure displacement law of the spec (three-d.md Sec. 3), for the comparison in the creep test."""
    from numba import njit
    from exudyn_twt.element import _fast

    bracket, advance = _fast._bracket, _fast.advance_labels

    @njit(cache=False)
    def commit(sigA, L, dt, vA, vB, s_nodes, nodes, sp, sfirst, svals, yfirst, yvals, q, vlat, tx, tslope, tx0, tz0):
        k0 = math.floor(sigA / sp) - 1
        k1 = math.ceil((sigA + L) / sp) + 1
        nk = k1 - k0 + 1
        X = np.empty(nk)
        contact = np.empty(nk, dtype=np.bool_)
        jx = np.empty(nk)
        advance(sigA, L, dt, vA, vB, s_nodes, nodes, sp, sfirst, svals, k0, tx, tslope, tx0, tz0, X, contact, jx)
        out = np.zeros(nk)
        ny = yvals.size
        for ii in range(nk):
            if not contact[ii]:
                continue
            idx = k0 + ii - yfirst
            j = yvals[idx] if (idx >= 0 and idx < ny) else 0.0
            vy = bracket(X[ii], q, vlat)[3]
            out[ii] = j + vy * dt
        return k0, out

    return commit
