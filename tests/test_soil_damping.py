"""The soil's vertical damping (docs/theory.md Sec. 17): the law and the committed track profile
against closed forms, the segment's pressure against an independent evaluation at every ground
point, compiled and reference paths, the finite-difference Jacobian, the soil file key."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import exudyn_twt as twt
from exudyn_twt.element import _element_laws
from exudyn_twt.terramechanics import _soil_laws, soils
from exudyn_twt.terramechanics.terrain import Terrain

from conftest import RADIUS, fd_jacobians, seven_wheel_states

R = 3.0e4          # Pa s/m, the shipped soils' value (models/soils/README.md)
DT = 2e-3          # s, the main job's step


def damped(p, z, zs, zf=0.0, c=R / DT):
    """docs/theory.md Sec. 17 written out: the rate from the soil's last sinkage or its floor, no pull."""
    return np.maximum(p + c * (z - np.maximum(np.maximum(zs, zf), 0.0)), 0.0)


def test_viscous_pressure_is_r_times_the_sinkage_rate_and_never_pulls():
    p, dp, px = 8.0e4, 3.0e6, 1.0e5
    c = R / DT
    law = _soil_laws.viscous_pressure
    # the soil sank to zs = 20 mm at the commit, now z = 21 mm: rate 0.5 m/s, 15 kPa more
    assert law(p, dp, px, 0.021, 0.020, 0.1, 0.0, 0.0, R, 1 / DT) == pytest.approx((p + c * 0.001, dp + c, px - c * 0.1),
                                                                                 rel=1e-14)
    # untouched soil (zs <= 0) counts from its surface and has no X slope
    assert law(p, dp, px, 0.004, -0.002, 0.3, 0.0, 0.0, R, 1 / DT) == pytest.approx((p + c * 0.004, dp + c, px),
                                                                                  rel=1e-14)
    # over a rut (soil memory): the track above the rebounded floor zf = 15 mm touches nothing; it
    # counts from the floor, with the floor's X slope
    assert law(0.0, 0.0, 0.0, 0.012, 0.010, 0.1, 0.015, -0.2, R, 1 / DT) == (0.0, 0.0, 0.0)
    assert law(p, dp, px, 0.016, 0.010, 0.1, 0.015, -0.2, R, 1 / DT) == pytest.approx((p + c * 0.001, dp + c,
                                                                                    px + c * 0.2), rel=1e-14)
    # unloading much faster than the law's pressure falls: the soil lets go, it does not pull
    assert law(p, dp, px, 0.010, 0.020, 0.1, 0.0, 0.0, R, 1 / DT) == (0.0, 0.0, 0.0)
    # no damping: the law's pressure unchanged, bitwise
    assert law(p, dp, px, 0.021, 0.020, 0.1, 0.0, 0.0, 0.0, 1 / DT) == (p, dp, px)


def test_the_rebound_floor_is_where_the_repeated_loading_pressure_starts():
    soil = soils.get("LETE sand")
    kind, slab = soil.compiled_law(1.27)
    for zm in (0.004, 0.03, 0.08):
        zf, dzf = _soil_laws.rebound_floor(kind, zm, slab, soil.unload_k0, soil.unload_Au)
        z = np.linspace(0.0, zm, 20001)
        p = np.array([_soil_laws.repeated_loading(kind, zz, zm, slab, soil.unload_k0, soil.unload_Au)[0] for zz in z])
        first = z[np.argmax(p > 0.0)]
        assert first == pytest.approx(zf, abs=2 * zm / 20000)
        h = 1e-7
        fd = (_soil_laws.rebound_floor(kind, zm + h, slab, soil.unload_k0, soil.unload_Au)[0]
              - _soil_laws.rebound_floor(kind, zm - h, slab, soil.unload_k0, soil.unload_Au)[0]) / (2 * h)
        assert dzf == pytest.approx(fd, rel=1e-5, abs=1e-9)


@pytest.mark.parametrize("reverse", [False, True])
def test_polygon_height_is_linear_interpolation_held_at_the_ends(reverse):
    rng = np.random.default_rng(3)
    X = np.cumsum(rng.uniform(0.05, 0.3, 25))
    Z = rng.normal(0.0, 0.02, 25)
    nodes = np.column_stack([X, Z])[::-1].copy() if reverse else np.column_stack([X, Z])
    x = np.concatenate([rng.uniform(X[0] - 0.5, X[-1] + 0.5, 400), X])
    z, dz = _element_laws.polygon_height_array(x, nodes)
    assert np.allclose(z, np.interp(x, X, Z), rtol=0, atol=1e-15)
    inside = (x > X[0]) & (x < X[-1]) & ~np.isin(x, X)
    i = np.searchsorted(X, x[inside]) - 1
    assert np.allclose(dz[inside], np.diff(Z)[i] / np.diff(X)[i], rtol=1e-12)
    assert np.all(dz[(x < X[0]) | (x > X[-1])] == 0.0)


def seven_wheels(R_soil, fast=True, order=1):
    soil = dataclasses.replace(soils.get("LETE sand"), vertical_damping=R_soil)
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=1.27, pitch=0.19)
    return twt.TrackSegment([twt.Wheel(RADIUS, 2e8) for _ in range(7)], track, seven_wheel_states(), soil=soil,
                            terrain=Terrain.trapezoid(2.0, 0.02, 1.0, 1.0), pretension=5e4, fast=fast,
                            damping_rate_order=order)


def roll(seg, steps, dt=DT, bounce=1e-4):
    """Roll the segment over the trapezoid at 2 m/s, its 4th wheel bouncing; commit each step."""
    q = seven_wheel_states()
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 2.0, -2.1 / RADIUS
    forces = []
    for k in range(steps):
        q[:, 0] += qd[:, 0] * dt
        q[:, 2] += qd[:, 2] * dt
        q[3, 1] += bounce * np.sin(k)
        sol = seg.solve(q, qd, dt)
        forces.append(sol.forces.copy())
        seg.commit(sol)
    return np.array(forces), q, qd


@pytest.mark.parametrize("fast", [True, False])
def test_every_ground_points_pressure_is_the_law_plus_r_times_its_rate(fast):
    # independent of the kernel: the committed track by np.interp, the rate by hand
    seg = seven_wheels(R, fast=fast)
    _, q, qd = roll(seg, 12)
    committed = seg._committed.nodes.copy()
    q[3, 1] -= 5e-4                                       # the 4th wheel presses on
    sol = seg.solve(q, qd, DT)
    assert (seg.stats.fast > 0) == fast
    g = sol.ground
    order = np.argsort(committed[:, 0])
    h = seg.terrain.height(g.x)
    zs = np.maximum(h - np.interp(g.x, committed[order, 0], committed[order, 1]), 0.0)
    p, _ = seg.soil.pressure(g.sinkage, seg.track.width)
    expected = damped(p, g.sinkage, zs)
    assert np.abs(g.pressure - expected).max() < 1e-9 * expected.max()
    rate = (g.sinkage - zs) / DT
    assert rate.max() > 0.1 and rate.min() < -0.01          # loading and unloading points both


def test_compiled_and_reference_paths_agree_and_the_jacobian_is_exact():
    # 30 committed steps (rolling, the 4th wheel bouncing), then central differences with
    # h = 1e-7 m, hv = 1e-6 m/s. Measured: paths 3.9e-12 of the largest force; Jacobian
    # 1.2e-6, damping matrix 5.9e-6 of their largest entries (undamped soil on the same
    # states: 7.3e-7 and 7.5e-6, the truncation and round-off of the differences).
    fa, q, qd = roll(seven_wheels(R, fast=True), 30)
    seg = seven_wheels(R, fast=False)
    fb, _, _ = roll(seg, 30)
    assert seg.stats.reference == 30
    assert np.abs(fa - fb).max() < 1e-10 * np.abs(fb).max()
    seg_fast = seven_wheels(R, fast=True)
    roll(seg_fast, 30)
    sol = seg_fast.solve(q, qd, DT)
    J, Dm = fd_jacobians(seg_fast, q, qd, DT)
    assert np.abs(sol.jacobian - J).max() < 5e-6 * np.abs(sol.jacobian).max()
    assert np.abs(sol.damping - Dm).max() < 2e-5 * np.abs(sol.damping).max()
    # the damping changes the forces (a missing term would leave them at the undamped values)
    f0, _, _ = roll(seven_wheels(0.0, fast=True), 30)
    assert np.abs(fa - f0).max() > 1e-3 * np.abs(f0).max()


def test_with_soil_memory_both_paths_agree_and_the_jacobian_is_exact():
    # the three-wheel rig of tests/test_soil_memory.py over a seeded rut, its middle wheel
    # bouncing: the rate counts from the rut's floor (rebound_floor) with its X slope.
    # Measured: paths 1e-12 of the largest force, Jacobian 3.0e-6 of its largest entry
    from test_soil_memory import roll_over_seeded_rut
    runs = []
    for fast in (True, False):
        seg, q, qd, forces, _ = roll_over_seeded_rut(fast, 20, bounce=3e-4)
        assert seg.soil.vertical_damping > 0 and (seg.stats.fast if fast else seg.stats.reference) == 20
        runs.append((np.array(forces), seg, q, qd))
    (fa, seg, q, qd), (fb, _, _, _) = runs
    assert np.abs(fa - fb).max() < 1e-10 * np.abs(fb).max()
    q[1, 1] += 2e-4
    sol = seg.solve(q, qd, 1e-3)
    J, _ = fd_jacobians(seg, q, qd, 1e-3)
    assert np.abs(sol.jacobian - J).max() < 1e-5 * np.abs(sol.jacobian).max()


def test_a_static_solve_has_no_damping_bitwise():
    a = seven_wheels(R).solve(seven_wheel_states(), np.zeros((7, 3)), 0.0)
    b = seven_wheels(0.0).solve(seven_wheel_states(), np.zeros((7, 3)), 0.0)
    assert np.array_equal(a.forces, b.forces) and np.array_equal(a.jacobian, b.jacobian)


def test_vertical_damping_key_and_value_checks(tmp_path):
    lete = soils.get("LETE sand")
    assert lete.vertical_damping == R and "vertical_damping" in lete.uncertain
    for bad in (-1.0, float("nan"), "3e4", True):
        with pytest.raises(ValueError, match="vertical_damping"):
            dataclasses.replace(lete, vertical_damping=bad)
    text = (soils.soils_dir() / "lete_sand.toml").read_text()
    f = tmp_path / "soil.toml"
    f.write_text(text.replace("vertical_damping = 3.0e4", "vertical_damping = -5.0"))
    with pytest.raises(ValueError, match=r"soil\.toml: key 'vertical_damping'.*-5\.0"):
        soils.load(f)
    f.write_text(text.replace("vertical_damping = 3.0e4", "vertical_damping = 1.0e4"))
    assert soils.load(f).vertical_damping == 1.0e4
    assert lete.scaled(vertical_damping=0).vertical_damping == 0.0
    with pytest.raises(ValueError, match="vertical_damping"):
        twt.TrackSegment([twt.Wheel(RADIUS, 2e8)] * 7, twt.Track(EA=2e7, mass_per_length=100.0, width=1.27),
                         seven_wheel_states(), soil=_NoDamping(), terrain=Terrain.flat())


class _NoDamping:
    """A user's soil law whose vertical_damping is not a number."""
    vertical_damping = "a lot"
    onset_sinkage = 2e-3

    def pressure(self, z, b):
        return soils.get("LETE sand").pressure(z, b)

    def shear_stress(self, p, j, z):
        return soils.get("LETE sand").shear_stress(p, j, z)


# ------------------------------------------------------------------ the second-order rate (damping_rate_order=2)
def seven_wheels_bdf2(fast=True, order=2):
    return seven_wheels(R, fast=fast, order=order)


def test_the_second_order_rate_is_bdf2_and_exact_for_a_steady_sinking():
    p, dp, px = 8.0e4, 3.0e6, 1.0e5
    law = _soil_laws.viscous_pressure_bdf2
    # sinking steadily 1 mm per step (20, 21, 22 mm): the rate 0.5 m/s, as the backward difference
    a = law(p, dp, px, 0.022, 0.021, 0.1, 0.020, 0.3, 0.0, 0.0, R, 1 / DT)
    b = _soil_laws.viscous_pressure(p, dp, px, 0.022, 0.021, 0.1, 0.0, 0.0, R, 1 / DT)
    assert a[0] == pytest.approx(b[0], rel=1e-14) == pytest.approx(p + R * 0.5, rel=1e-14)
    # accelerating (20, 20, 21 mm): (3 z - 4 z_r + z_r2) / (2 dt) = 0.75 m/s, not the backward 0.5;
    # d/dz 1.5 R / dt; d/dX through both references, -1.5 R / dt (4 dz_r - dz_r2) / 3
    c = 1.5 * R / DT
    assert law(p, dp, px, 0.021, 0.020, 0.1, 0.020, 0.3, 0.0, 0.0, R, 1 / DT) == pytest.approx(
        (p + R * 0.75, dp + c, px - c * (4 * 0.1 - 0.3) / 3), rel=1e-14)
    # the same references as the first order: untouched soil counts from its surface, a rut from its floor
    assert law(p, dp, px, 0.004, -0.002, 0.3, -0.003, 0.2, 0.0, 0.0, R, 1 / DT) == pytest.approx(
        (p + c * 0.004, dp + c, px), rel=1e-14)
    assert law(p, dp, px, 0.016, 0.010, 0.1, 0.011, 0.1, 0.015, -0.2, R, 1 / DT) == pytest.approx(
        (p + c * 0.001, dp + c, px + c * 0.2), rel=1e-14)
    # it does not pull, and without damping it is the law bitwise
    assert law(p, dp, px, 0.010, 0.020, 0.1, 0.030, 0.1, 0.0, 0.0, R, 1 / DT) == (0.0, 0.0, 0.0)
    assert law(p, dp, px, 0.021, 0.020, 0.1, 0.019, 0.1, 0.0, 0.0, 0.0, 1 / DT) == (p, dp, px)


@pytest.mark.parametrize("fast", [True, False])
def test_with_the_second_order_rate_every_ground_points_pressure_is_bdf2_of_the_last_two_tracks(fast):
    # independent of the kernel: both committed tracks by np.interp, the rate by hand
    seg = seven_wheels_bdf2(fast=fast)
    q = seven_wheel_states()
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 2.0, -2.1 / RADIUS
    tracks = []
    for k in range(12):
        q[:, 0] += qd[:, 0] * DT
        q[:, 2] += qd[:, 2] * DT
        q[3, 1] += 1e-4 * np.sin(k)
        seg.commit(seg.solve(q, qd, DT))
        tracks.append(seg._committed.nodes.copy())
    q[3, 1] -= 5e-4
    sol = seg.solve(q, qd, DT)
    assert (seg.stats.fast > 0) == fast
    g = sol.ground
    h = seg.terrain.height(g.x)
    zs = [np.maximum(h - np.interp(g.x, *tr[np.argsort(tr[:, 0])].T), 0.0) for tr in tracks[-2:][::-1]]
    p, _ = seg.soil.pressure(g.sinkage, seg.track.width)
    expected = np.maximum(p + R * (3.0 * g.sinkage - 4.0 * zs[0] + zs[1]) / (2.0 * DT), 0.0)
    assert np.abs(g.pressure - expected).max() < 1e-9 * expected.max()
    # and it differs from the first-order rate's pressure
    first = damped(p, g.sinkage, zs[0])
    assert np.abs(first - expected).max() > 1e-3 * expected.max()
    # a step of another dt has one committed step of its own size at most: the first-order rate
    sol = seg.solve(q, qd, 0.5 * DT)
    p, _ = seg.soil.pressure(sol.ground.sinkage, seg.track.width)
    zs0 = np.maximum(seg.terrain.height(sol.ground.x)
                     - np.interp(sol.ground.x, *tracks[-1][np.argsort(tracks[-1][:, 0])].T), 0.0)
    expected = damped(p, sol.ground.sinkage, zs0, c=R / (0.5 * DT))
    assert np.abs(sol.ground.pressure - expected).max() < 1e-9 * expected.max()


def test_the_second_order_rate_on_both_paths_and_its_jacobian():
    # 30 committed steps as above; measured: paths 2.3e-14 of the largest force, Jacobian 2.2e-6,
    # damping matrix 1.7e-6 of their largest entries (central differences, h = 1e-7 m, 1e-6 m/s)
    fa, q, qd = roll(seven_wheels_bdf2(fast=True), 30)
    seg = seven_wheels_bdf2(fast=False)
    fb, _, _ = roll(seg, 30)
    assert seg.stats.reference == 30
    assert np.abs(fa - fb).max() < 1e-10 * np.abs(fb).max()
    f1, _, _ = roll(seven_wheels_bdf2(order=1), 30)
    assert np.abs(fa - f1).max() > 1e-4 * np.abs(f1).max()        # the order changes the forces
    seg_fast = seven_wheels_bdf2()
    roll(seg_fast, 30)
    sol = seg_fast.solve(q, qd, DT)
    J, Dm = fd_jacobians(seg_fast, q, qd, DT)
    assert np.abs(sol.jacobian - J).max() < 5e-6 * np.abs(sol.jacobian).max()
    assert np.abs(sol.damping - Dm).max() < 2e-5 * np.abs(sol.damping).max()


def test_switching_the_damping_rate_order_back_takes_effect_at_the_next_solve():
    a = seven_wheels_bdf2(order=2)
    _, q, qd = roll(a, 10)
    a.damping_rate_order = 1                 # the history holds both tracks; order 1 reads one
    g = a.solve(q, qd, DT).ground
    tr = a._committed.nodes
    zs = np.maximum(a.terrain.height(g.x) - np.interp(g.x, *tr[np.argsort(tr[:, 0])].T), 0.0)
    p, _ = a.soil.pressure(g.sinkage, a.track.width)
    expected = damped(p, g.sinkage, zs)
    assert np.abs(g.pressure - expected).max() < 1e-9 * expected.max()


@pytest.mark.parametrize("bad", [0, 3, 1.5, True, "2"])
def test_the_damping_rate_order_is_checked(bad):
    with pytest.raises(ValueError, match="damping_rate_order must be 1 .* or 2 .*got"):
        seven_wheels_bdf2(order=bad)
