"""Spec three-d.md Sec. 4 check 3: the moment of turning resistance in a pivot turn.

One track of the M1A1 (7 wheels, per side: 0.635 m wide, LETE sand with c = 0) whose wheels
roll backward over a ground run at rest (the belt's ground run has no longitudinal velocity
over the ground) while every point slides sideways at omega x (x from the track's centre):
the element's yaw moment sum F_y,i x_i

- equals the independent quadrature of its own lateral shear records, sum b tau_y w x
  (w the length each point stands for), to 1e-6 (measured 1e-16: the lever rule is exact);
- equals the full-mobilisation quadrature of its own pressure, sum mu p b w |x|, to 2 %
  (measured 98.9 %: the shear builds up over K at the entry, and behind the reversal at the
  centre the old shear is undone over the elastic range c K of docs/theory.md "Lateral shear");
- exceeds the uniform-pressure closed form mu W_g L / 4 (Steeds; Wong ch. 7) with the
  track's own ground load W_g by what the pressure distribution explains (the loads peak at
  the end wheels, at the largest lever arms): both printed; measured 1.12;
- and the net lateral force is below what the reversal zone explains: behind the centre, over
  x < x_c = sqrt(c K B) (where j_y = x^2 / B has undone the elastic range c K), the shear still
  acts the old way, which at most moves twice the zone's full-mobilisation force (the quadrature
  of the element's own pressure over it) from one side to the other (measured 22.8 kN, 13.1 % of
  mu W_g, against the bound 24.0 kN); where a reversal did not
  discard the plastic displacement (j_y accumulated through it) the track slid sideways as a
  whole with no moment (787 N m).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import exudyn_twt as twt
from exudyn_twt.element._fast import LATERAL_ELASTIC_RANGE
from exudyn_twt.element.segment import TrackSegment
from exudyn_twt.element.statics import settle_wheels
from exudyn_twt.terramechanics import soils
from exudyn_twt.terramechanics.closed_forms import pivot_turn_resisting_moment
from exudyn_twt.terramechanics.terrain import Terrain

RADIUS, SPACING, N = 0.3175, 0.76, 7
WEIGHT = 561e3                 # the 3D M1A1's weight [N]
GAUGE = 2.90


@pytest.fixture(scope="module")
def pivot():
    soil = soils.get("LETE sand").scaled(cohesion=0.0)
    track = twt.Track(EA=4e7, mass_per_length=190.0, width=0.635, pitch=None)
    wheel = twt.Wheel(RADIUS, 1.5e8)
    q0 = np.column_stack([np.arange(N) * SPACING, np.full(N, RADIUS - 0.03), np.zeros(N)])
    probe = TrackSegment([wheel] * N, track, q0, soil=soil, terrain=Terrain.flat(), elements=48, pretension=4e4)
    qs, _ = settle_wheels(probe, q0, np.full(N, WEIGHT / 2 / N))
    seg = TrackSegment([wheel] * N, track, qs, soil=soil, terrain=Terrain.flat(), elements=48, pretension=4e4)
    omega, dt = 0.5, 2e-3
    u = omega * GAUGE / 2              # the left track's backward speed in the pivot
    q = qs.copy()
    qd = np.column_stack([np.full(N, -u), np.zeros(N), np.full(N, u / RADIUS)])
    for _ in range(int(1.6 * SPACING * (N - 1) / u / dt)):     # the contact passed through 1.6 times
        q[:, 0] -= u * dt
        q[:, 2] += u / RADIUS * dt
        sol = seg.solve(q, qd, dt, lateral_velocity=omega * (q[:, 0] - q[:, 0].mean()))
        seg.commit(sol)
    return soil, track, q, sol


def test_pivot_moment_against_quadratures_and_closed_form(pivot, record_property):
    soil, track, q, sol = pivot
    xc = q[:, 0].mean()
    lat = sol.lateral
    M = float(lat.forces @ (q[:, 0] - xc))
    g = sol.ground
    x = g.x - xc
    b = track.width
    mu = math.tan(soil.friction_angle)
    own = float(np.sum(b * lat.shear * g.weight * x))
    full = float(np.sum(mu * g.pressure * b * g.weight * np.abs(x)))
    load = float(np.sum(g.pressure * b * g.weight))
    L = SPACING * (N - 1)
    uniform = pivot_turn_resisting_moment(mu, 2 * load, L) / 2      # one track's share
    # both printed (spec Sec. 4 check 3) where the suite keeps its output: the junit XML report's
    # properties (``pytest --junitxml``) and every failing assertion's message
    report = (f"pivot, one track: element {-M:.1f} N m, own shear quadrature {-own:.1f}, full mobilisation "
              f"{full:.1f}, uniform closed form mu W L / 4 {uniform:.1f} (ratio {-M / uniform:.3f}); net lateral "
              f"force {lat.forces.sum():.0f} N of mu W {mu * load:.0f} N")
    record_property("pivot_turn", report)
    assert M < 0.0, report                                # resists the yaw (omega > 0)
    assert abs(M - own) <= 1e-6 * abs(M), report
    assert 0.98 * full <= -M <= full * (1 + 1e-9), report
    assert 1.0 < -M / uniform < 1.25, report
    x_c = math.sqrt(LATERAL_ELASTIC_RANGE * soil.shear_modulus * GAUGE)
    zone = max(float(np.sum((mu * g.pressure * b * g.weight)[(x > 0) & (x < x_c)])),
               float(np.sum((mu * g.pressure * b * g.weight)[(x < 0) & (x > -x_c)])))
    record_property("pivot_turn_zone", f"x_c {x_c:.3f} m, net lateral force bound 2 x zone {2 * zone:.0f} N")
    assert abs(lat.forces.sum()) < 2.0 * zone, report
