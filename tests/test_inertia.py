"""Track inertia (lumped node masses, backward Euler over the step dt)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import exudyn_twt as twt
from conftest import RADIUS, fd_jacobians, seven_wheel_states
from exudyn_twt.terramechanics.terrain import Terrain


def test_taut_string_first_mode_period():
    # a weightless taut string between two fixed wheels, given the first mode's velocity
    # shape, swings at f = sqrt(T / mu) / 2L. Measured period error -8.7e-5 (40 elements:
    # beaded-string error -2.6e-4; backward Euler's phase error -(omega dt)^2 / 3 = -3.3e-4
    # at 200 steps per period, the two partly cancel)
    T, mu, span, n = 1e4, 10.0, 4.0, 40
    r = 0.3
    q = np.array([[0.0, r, 0.0], [span, r, 0.0]])
    seg = twt.TrackSegment([twt.Wheel(r, 1e8)] * 2, twt.Track(EA=1e9, mass_per_length=mu, width=0.5, bending_stiffness=0.0), q,
                           elements=n, pretension=T, gravity=0.0, inertia=True)
    sol = seg.solve(q)
    seg.commit(sol)
    seg._committed.velocities[:, 1] = 0.01 * np.sin(np.pi * sol.s / sol.length)
    period = 2 * span * math.sqrt(mu / T)
    dt = period / 200
    z = np.empty(500)
    for k in range(z.size):
        sol = seg.solve(q, None, dt)
        seg.commit(sol)
        z[k] = sol.nodes[n // 2, 1]
    t = (np.arange(z.size) + 1) * dt
    i = np.flatnonzero(np.diff(np.sign(z)) != 0)
    crossings = t[i] - z[i] * dt / (z[i + 1] - z[i])
    assert crossings.size >= 4
    assert 2 * np.mean(np.diff(crossings)) == pytest.approx(period, rel=1e-3)
    amplitude = 0.01 * period / (2 * math.pi)                          # v0 / omega
    assert 0.9 * amplitude < np.abs(z).max() < amplitude             # backward Euler decays it


@pytest.mark.parametrize("pitch,adaptive", [(None, False), (0.19, True)])
def test_jacobian_and_damping_with_inertia_match_finite_differences(pitch, adaptive):
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=1.27, pitch=pitch, bending_stiffness=50.0,
                      pin_stiffness=1000.0)
    q0 = seven_wheel_states()
    seg = twt.TrackSegment([twt.Wheel(RADIUS, 2e8)] * 7, track, q0, soil="LETE sand",
                           terrain=Terrain.trapezoid(1.3, 0.04, 0.4, 1.0), adaptive=adaptive, elements=24,
                           pretension=2e4, inertia=True)
    qd = np.zeros_like(q0)
    qd[:, 0], qd[:, 2] = 2.0, -2.2 / RADIUS
    step = np.array([0.002, 0.0, -0.0022 / RADIUS])
    seg.commit(seg.solve(q0))
    seg.commit(seg.solve(q0 + step, qd, 1e-3))
    q = q0 + 2 * step
    q[0, 1] += 0.005
    q[5, 1] += 0.003
    sol = seg.solve(q, qd, 1e-3)
    static = seg.solve(q, qd, 0.0)
    # a 2 m/s start within 1 ms: the track's inertia changes the wheel forces visibly
    assert np.abs(sol.forces - static.forces).max() > 1e-2 * np.abs(static.forces).max()
    J, Dm = fd_jacobians(seg, q, qd, 1e-3)
    assert np.abs(sol.jacobian - J).max() < 5e-6 * np.abs(sol.jacobian).max()      # measured 1.5e-6
    assert np.abs(sol.damping - Dm).max() < 2e-5 * np.abs(sol.damping).max()       # measured 5e-6
    balance = sol.forces[:, :2].sum(axis=0) - sol.ground_force - sol.weight_force
    assert np.abs(balance).max() > 1.0      # the wheels also accelerate the track: no static balance


def test_static_solve_is_unchanged_by_the_inertia_option():
    q = seven_wheel_states()
    kw = dict(soil="LETE sand", terrain=Terrain.flat(), elements=24, pretension=2e4)
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=1.27)
    a = twt.TrackSegment([twt.Wheel(RADIUS, 2e8)] * 7, track, q, inertia=True, **kw)
    b = twt.TrackSegment([twt.Wheel(RADIUS, 2e8)] * 7, track, q, **kw)
    a.commit(a.solve(q))
    assert np.array_equal(a.solve(q, None, 0.0).forces, b.solve(q, None, 0.0).forces)
