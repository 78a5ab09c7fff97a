"""Helpers of the 3D checks (tests/test_side_slope.py, tests/test_twist_roll.py): a parked 3D
M1A1."""
from __future__ import annotations

from dataclasses import replace

from exudyn_twt.vehicles.vehicle import load_vehicle
from exudyn_twt.vehicles.vehicle_3d import speed_ratio_steering

PARK_DAMPING = 1e6            # N m s/rad per side: the sprockets held to the hull (a parking brake's damper)


def parked_vehicle():
    """The 3D M1A1 with its sprockets held to the hull (speed-ratio servos at zero speed)."""
    v = load_vehicle("m1a1_3d")
    return replace(v, steering=speed_ratio_steering([0.0, 60.0], [0.0, 0.0], [1.0, 1.0], PARK_DAMPING))
