"""Soil memory (repeated loading, Wong): the law against its closed form, the segment with a
memory (exact Jacobian, shear continuation, multi-pass behaviour) and memory off unchanged."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import exudyn_twt as twt
from exudyn_twt.terramechanics import soils
from exudyn_twt.terramechanics.soil_memory import SoilMemory, compaction_work, repeated_loading_pressure, roll
from exudyn_twt.terramechanics.terrain import Terrain

from conftest import RADIUS, fd_jacobians, make_segment, seven_wheel_states, undamped_soil

B = 1.27          # lumped M1A1 track width [m]


def closed_form(soil, d, zm, b=B):
    """Wong's repeated-loading pressure written out for delta_0 < z_max (plain Bekker there),
    with the line blended into the rut over z_e -+ w, w = min(delta_0, z_e): (l + e)^2 / (4 e),
    e = k_u w (docs/theory.md Sec. 16)."""
    k = soil.kc / b + soil.kphi
    pm = k * zm ** soil.n
    ku = max(soil.unload_k0 + soil.unload_Au * zm, pm / zm)
    if d >= zm:
        return k * d ** soil.n
    line = pm - ku * (zm - d)
    e = ku * min(soil.onset_sinkage, zm - pm / ku)
    if line >= e:
        return line
    return (line + e) ** 2 / (4.0 * e) if line > -e else 0.0


# ------------------------------------------------------------------ the law
@pytest.mark.parametrize("name", ["LETE sand", "clayey soil", "heavy clay"])
def test_reload_below_the_previous_maximum_follows_the_unloading_line(name):
    soil = soils.get(name)
    zm = 0.06
    d = np.linspace(0.0, zm, 61)[1:-1]
    p, dp, dz = soil.repeated_loading_pressure(d, B, np.full(d.size, zm))
    expected = np.array([closed_form(soil, x, zm) for x in d])
    assert np.allclose(p, expected, rtol=1e-12, atol=1e-9)
    k = soil.pressure_coefficient(B)
    pm = k * zm ** soil.n
    ku = soil.unload_k0 + soil.unload_Au * zm
    assert ku > pm / zm                          # Wong's line, not the secant bound, at 6 cm
    ze = zm - pm / ku
    on = d >= ze + soil.onset_sinkage
    assert np.allclose(dp[on], ku, rtol=1e-12)   # a straight line of slope k_u
    rut = d <= ze - soil.onset_sinkage
    assert np.all(p[rut] == 0.0) and np.any(rut)  # ... ending at the rebound z_e > 0, blended over -+ delta_0
    assert np.all(p <= k * d ** soil.n + 1e-9) or name == "LETE sand"
    # derivatives: central differences (h = 1e-8 m; the law is smooth away from its kinks)
    h = 1e-8
    fd_d = (soil.repeated_loading_pressure(d + h, B, zm)[0] - soil.repeated_loading_pressure(d - h, B, zm)[0]) / (2 * h)
    fd_z = (soil.repeated_loading_pressure(d, B, zm + h)[0] - soil.repeated_loading_pressure(d, B, zm - h)[0]) / (2 * h)
    near_kink = np.abs(d - (zm - pm / ku)) < 1e-6
    assert np.allclose(dp[~near_kink], fd_d[~near_kink], rtol=1e-6, atol=1e-6 * ku)
    assert np.allclose(dz[~near_kink], fd_z[~near_kink], rtol=1e-6, atol=1e-6 * ku)


@pytest.mark.parametrize("zm", [0.06, 0.012])
def test_the_rut_edge_is_blended_c1_with_exact_derivatives(lete, zm):
    # z_e = z_max - p_max / k_u, blended over z_e -+ w, w = min(delta_0, z_e): at 6 cm
    # w = delta_0 = 2 mm; at 1.2 cm the secant bound makes z_e = 0 and w = z_e = 0 keeps p = 0
    # at the original surface (no pressure above it)
    k = lete.pressure_coefficient(B)
    pm = k * zm ** lete.n
    ku = max(lete.unload_k0 + lete.unload_Au * zm, pm / zm)
    ze = zm - pm / ku
    w = min(lete.onset_sinkage, ze)
    if w <= 0.0:
        assert lete.repeated_loading_pressure(np.array([-1e-3, 0.0]), B, zm)[0].tolist() == [0.0, 0.0]
        return
    d = np.linspace(ze - 1.5 * w, ze + 1.5 * w, 41)
    p, dp, dz = lete.repeated_loading_pressure(d, B, zm)
    assert np.allclose(p, [closed_form(lete, x, zm) for x in d], rtol=1e-12, atol=1e-9)
    h = 1e-9
    fd_d = (lete.repeated_loading_pressure(d + h, B, zm)[0] - lete.repeated_loading_pressure(d - h, B, zm)[0]) / (2 * h)
    fd_z = (lete.repeated_loading_pressure(d, B, zm + h)[0] - lete.repeated_loading_pressure(d, B, zm - h)[0]) / (2 * h)
    assert np.allclose(dp, fd_d, rtol=1e-5, atol=1e-5 * ku)
    assert np.allclose(dz, fd_z, rtol=1e-5, atol=1e-5 * ku)
    # C1 at the blend's edges: value and slope continuous
    for edge in (ze - w, ze + w):
        lo, hi = lete.repeated_loading_pressure(np.array([edge - 1e-12, edge + 1e-12]), B, zm)[:2]
        assert abs(lo[1] - lo[0]) < 1e-9 * ku and abs(hi[1] - hi[0]) < 1e-6 * ku


def test_reload_above_the_previous_maximum_rejoins_the_virgin_curve(lete):
    d = np.linspace(0.031, 0.1, 50)
    p, dp, dz = lete.repeated_loading_pressure(d, B, 0.03)
    pv, dpv = lete.pressure(d, B)
    assert np.array_equal(p, pv) and np.array_equal(dp, dpv) and np.all(dz == 0.0)
    k = lete.pressure_coefficient(B)
    assert np.allclose(p, k * d ** lete.n, rtol=1e-12)
    # continuous at z_max: the line meets the virgin curve there
    below = lete.repeated_loading_pressure(0.03 - 1e-12, B, 0.03)[0]
    assert below == pytest.approx(k * 0.03 ** lete.n, rel=1e-9)


def test_small_maximum_uses_the_secant_so_the_soil_never_rises(lete):
    # at 1 cm Wong's k_u = A_u z_max is softer than the secant p_max/z_max: the reload line
    # then runs through the origin (no rebound above the original surface, p(0) = 0)
    zm = 0.01
    k = lete.pressure_coefficient(B)
    pm = k * zm ** lete.n
    assert lete.unload_Au * zm < pm / zm
    d = np.array([0.0, 0.0025, 0.005, 0.0075])
    p = lete.repeated_loading_pressure(d, B, zm)[0]
    assert np.allclose(p, pm * d / zm, rtol=1e-12, atol=1e-9)


def test_bad_unloading_parameters_are_refused_by_name(lete):
    with pytest.raises(ValueError, match="unload_k0"):
        dataclasses.replace(lete, unload_k0=-1.0)
    with pytest.raises(ValueError, match="unload_Au"):
        dataclasses.replace(lete, unload_Au=-5e8)
    with pytest.raises(ValueError, match="unload_Au"):
        dataclasses.replace(lete, unload_Au=None)             # k_0 without A_u
    with pytest.raises(ValueError, match="unload_Au"):
        SoilMemory(unload_k0=0.0, unload_Au=-1.0)
    with pytest.raises(ValueError, match="unload_k0"):
        SoilMemory(unload_k0=float("nan"), unload_Au=1.0)
    with pytest.raises(ValueError, match="spacing"):
        SoilMemory(spacing=0.0)
    with pytest.raises(ValueError, match="unload_k0"):
        lete.repeated_loading_pressure(0.01, B, 0.02, unload_k0=-3.0)
    bare = dataclasses.replace(lete, unload_k0=None, unload_Au=None)
    with pytest.raises(ValueError, match="unload_k0"):
        make_segment(soil=bare, soil_memory=True)
    with pytest.raises(ValueError, match="ground contact"):
        twt.TrackSegment([twt.Wheel(RADIUS, 2e8)] * 2, twt.Track(EA=2e7, mass_per_length=100.0, width=1.0),
                         [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], soil_memory=True)
    with pytest.raises(ValueError, match="soil_memory"):
        make_segment(soil_memory="yes")
    seg = make_segment(soil_memory=True)
    with pytest.raises(ValueError, match="loads"):
        roll(seg, [8e4] * 3, 2.0, 1.0, 0.01)              # 7 wheels
    with pytest.raises(ValueError, match="slip"):
        roll(seg, [8e4] * 7, 2.0, 1.0, 0.01, slip=1.0)


def test_soil_file_unloading_keys(tmp_path, lete):
    text = (soils.soils_dir() / "lete_sand.toml").read_text()
    assert soils.load(soils.soils_dir() / "lete_sand.toml").unload_Au == 5.03e8
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("unload_Au = 5.03e8", "unload_Au = -5.03e8"))
    with pytest.raises(ValueError, match="unload_Au"):
        soils.load(bad)
    for name in soils.names():                 # every shipped soil has the pair
        s = soils.get(name)
        assert s.unload_k0 is not None and s.unload_Au > 0.0


# ------------------------------------------------------------------ in the segment
def seeded_memory(x_lo=-0.5, x_hi=2.6, settled=1.0):
    """A record with z_max varying along x (so dz_max/dX enters the Jacobian), left by an
    earlier pass (``settled`` = 1: settled everywhere; < 1: the leading wheel's ramp acts)."""
    mem = SoilMemory(0.01)
    mem._ensure(int(x_lo / 0.01) - 10, int(x_hi / 0.01) + 10)
    x = mem.x
    mem.max_sinkage[:] = np.clip(0.03 + 0.015 * np.sin(7.0 * x), 0.0, None) * ((x > x_lo) & (x < x_hi))
    mem.settled_sinkage[:] = settled * mem.max_sinkage
    mem._dirty = (mem.first, mem.first + mem.x.size - 1)     # written outside record(): all cells may settle
    return mem


def three_wheels(memory, soil="LETE sand", x0=0.113, depth=(0.03, 0.035, 0.03), fast=True):
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=0.635, pitch=0.19)
    q = np.array([[x0 + 0.76 * i, RADIUS - depth[i], 0.0] for i in range(3)])
    seg = twt.TrackSegment([twt.Wheel(RADIUS, 2e8)] * 3, track, q, soil=soil, terrain=Terrain.flat(),
                           pretension=2e4, soil_memory=memory, fast=fast)
    return seg, q


def test_segment_pressure_is_the_repeated_loading_law_at_every_point(lete):
    mem = seeded_memory()
    seg, q = three_wheels(mem)
    sol = seg.solve(q)
    g = sol.ground
    zm = mem.max_sinkage_at(g.x)[0]
    expected = np.array([closed_form(lete, d, z, 0.635) for d, z in zip(g.sinkage, zm)])
    assert np.allclose(g.pressure, expected, rtol=1e-9, atol=1e-6)
    # all three branches are present: virgin, reload line, rut
    assert np.sum(g.sinkage >= zm) >= 3 and np.sum((g.sinkage < zm) & (g.pressure > 0)) >= 3
    assert np.sum(g.pressure == 0.0) >= 3
    assert seg.stats.fast == 1 and seg.stats.reference == 0      # memory runs compiled
    # the reference path (LAPACK, continuation) from the same state: the same law, the same shape
    ref = three_wheels(seeded_memory(), fast=False)[0].solve(q)
    assert np.allclose(ref.ground.pressure, g.pressure, rtol=1e-9, atol=1e-3)
    assert np.allclose(ref.forces, sol.forces, rtol=1e-9, atol=1e-6 * np.abs(sol.forces).max())


def test_jacobian_with_memory_matches_finite_differences():
    # settled 0.6 z_max: under the leading wheel the switch-on ramp (its X derivative) acts
    seg, q = three_wheels(seeded_memory(settled=0.6))
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 2.0, -2.2 / RADIUS
    sol = seg.solve(q, qd, 1e-3)
    assert seg.stats.fast == 1 and seg.stats.reference == 0      # the compiled path's Jacobian
    J, Dm = fd_jacobians(seg, q, qd, 1e-3)
    # central differences with h = 1e-7 m: truncation and round-off ~1e-6 of the largest
    # entry (measured 2.0e-6; 6e-9 with h = 1e-6 m). The law's kinks (z_max, the rebound
    # z_e, the 1 cm grid of z_max) are crossed by no Gauss point within +-h here; a missing
    # dz_max/dX term shows as 2.5e-4.
    assert np.abs(sol.jacobian - J).max() < 5e-6 * np.abs(sol.jacobian).max()
    assert np.abs(sol.damping - Dm).max() < 5e-6 * np.abs(sol.damping).max()
    # slowly (v = 0.05 m/s, slip 0.1: within the fade-in of the entry/exit forces, whose
    # speed dependence then enters the damping matrix; velocity step 1e-4 m/s, as the
    # solver noise of 1e-10 relative is 3e-4 of the damping entries at 1e-6 m/s;
    # measured 5e-7)
    qd[:, 0], qd[:, 2] = 0.05, -0.055 / RADIUS
    sol = seg.solve(q, qd, 1e-3)
    J, Dm = fd_jacobians(seg, q, qd, 1e-3, hv=1e-4)
    assert np.abs(sol.jacobian - J).max() < 5e-6 * np.abs(sol.jacobian).max()
    assert np.abs(sol.damping - Dm).max() < 5e-6 * np.abs(sol.damping).max()


# ------------------------------------------------------------------ memory off
# Forces after 10 committed steps of the reference path, recorded with the code before soil
# memory existed (commit c3070a3), where they were reproduced bitwise. Since then the
# compiled kernels contract multiply-adds (FMA; docs/theory.md Sec. 9b), which moves the
# last bits: held to 1e-12 relative to the largest force here, and the three ways of
# saying "no memory" bitwise equal to each other.
_GOLDEN_FORCES = [314015.76031274867, 101850.5375835816, 102468.35750265943, -9551.677429649175,
                  205430.74735397365, 0.0, -35112.12450726962, 326255.30030797806, 0.0, -7217.366113482429,
                  511699.5815477788, 0.0, 2417.7950927790043, 225578.30216404112, 0.0, -10911.734981328413,
                  179777.15834140687, 0.0, -109048.22898946893, 79651.41449255665, -37515.59312188457]
_GOLDEN_SUMS = [80308452.58199327, -0.1952124837193151]     # sum |J|, sum of the samples' j


@pytest.mark.parametrize("option", [{}, {"soil_memory": None}, {"soil_memory": False}])
def test_memory_off_gives_the_old_results(option):
    # recorded on the soil without its vertical damping (it did not exist then)
    seg = make_segment(fast=False, soil=undamped_soil(), **option)
    q = seven_wheel_states()
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 2.0, -2.1 / RADIUS
    for _ in range(10):
        q = q + qd * 2e-3
        sol = seg.solve(q, qd, 2e-3)
        seg.commit(sol)
    scale = max(abs(f) for f in _GOLDEN_FORCES)
    np.testing.assert_allclose(sol.forces.ravel(), _GOLDEN_FORCES, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(float(np.abs(sol.jacobian).sum()), _GOLDEN_SUMS[0], rtol=1e-12)
    np.testing.assert_allclose(float(sol.ground.shear_displacement.sum()), _GOLDEN_SUMS[1], rtol=1e-9)
    if option:                                   # bitwise the same as giving no option
        seg0 = make_segment(fast=False, soil=undamped_soil())
        q0 = seven_wheel_states()
        for _ in range(10):
            q0 = q0 + qd * 2e-3
            sol0 = seg0.solve(q0, qd, 2e-3)
            seg0.commit(sol0)
        assert np.array_equal(sol.forces, sol0.forces) and np.array_equal(sol.jacobian, sol0.jacobian)


@pytest.mark.parametrize("fast", [False, True])
def test_an_empty_memory_is_virgin_soil_bitwise(fast):
    q = seven_wheel_states()
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 2.0, -2.1 / RADIUS
    plain = make_segment(fast=fast)
    with_memory = make_segment(soil_memory=SoilMemory(), fast=fast)
    a = plain.solve(q, qd, 2e-3)
    b = with_memory.solve(q, qd, 2e-3)
    assert plain.stats.fast == with_memory.stats.fast == int(fast)
    # the track's equilibrium is bitwise the same (the law reduces exactly to Bekker's)...
    for key in ("nodes", "tension"):
        assert np.array_equal(getattr(a, key), getattr(b, key))
    assert np.array_equal(a.ground.pressure, b.ground.pressure)
    assert np.array_equal(a.forces[1:-1], b.forces[1:-1]) and np.array_equal(a.forces[:, 1], b.forces[:, 1])
    assert np.array_equal(a.jacobian[3:-3], b.jacobian[3:-3])
    # ... and only the end wheels get the entry / exit work of the soil (moving forward:
    # resistance at the leading wheel B, the rebound's push at A)
    assert b.forces[-1, 0] < a.forces[-1, 0] and b.forces[0, 0] > a.forces[0, 0]


def roll_over_seeded_rut(fast: bool, steps: int, bounce: float = 0.0):
    """The three-wheel rig over `seeded_memory(settled=0.6)` at 2 m/s, 1 ms steps, each solved
    and committed (the middle wheel moving vertically by ``bounce`` sin(1.3 k) [m] per step).
    Returns (segment, q, qdot, forces per step, Jacobians per step)."""
    seg, q = three_wheels(seeded_memory(settled=0.6), fast=fast)
    q = q.copy()
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 2.0, -2.2 / RADIUS
    forces, jac = [], []
    for k in range(steps):
        q[:, 0] += 2.0 * 1e-3
        q[:, 2] += -2.2 / RADIUS * 1e-3
        q[1, 1] += bounce * math.sin(1.3 * k)
        sol = seg.solve(q, qd, 1e-3)
        forces.append(sol.forces.copy())
        jac.append(sol.jacobian.copy())
        seg.commit(sol)
    return seg, q, qd, forces, jac


def test_compiled_and_reference_paths_agree_with_memory_over_a_pass():
    # 40 committed steps over a seeded record (virgin, reload and rut branches, the leading
    # wheel's switch-on ramp, the entry/exit work): the compiled solve against the reference
    # path. They differ by the solvers' rounding only (measured 1.4e-13 of the largest force,
    # 5.7e-14 of the largest Jacobian entry, z_max 1.4e-17 m).
    runs = []
    for fast in (True, False):
        seg, q, qd, forces, jac = roll_over_seeded_rut(fast, 40)
        assert seg.stats.fast == (40 if fast else 0)
        runs.append((np.array(forces), np.array(jac), seg.soil_memory.max_sinkage.copy()))
    (fa, ja, za), (fb, jb, zb) = runs
    assert np.abs(fa - fb).max() < 1e-11 * np.abs(fb).max()
    assert np.abs(ja - jb).max() < 1e-11 * np.abs(jb).max()
    assert np.abs(za - zb).max() < 1e-12


# ------------------------------------------------------------------ passes
def rig(memory, soil=None, n=3):
    # the closed forms below (compaction work, elastic virgin soil) have no rate term: the soil
    # without its vertical damping (docs/theory.md Sec. 17)
    soil = undamped_soil() if soil is None else soil
    track = twt.Track(EA=8e7, mass_per_length=380.0, width=B)
    q = np.column_stack([np.arange(n) * 0.76 + 0.05, np.full(n, RADIUS - 0.01), np.zeros(n)])
    return twt.TrackSegment([twt.Wheel(RADIUS, 3e8)] * n, track, q, soil=soil, terrain=Terrain.flat(),
                            elements=12, pretension=4e4, soil_memory=memory)


def test_multi_pass_sinkage_grows_less_than_the_first_pass_and_resistance_falls(lete):
    mem = SoilMemory()
    window = np.linspace(2.0, 2.6, 31)        # ground the whole track crossed in steady motion
    zmax, Rc, R = [np.zeros(window.size)], [], []
    for _ in range(3):
        before = mem.copy()
        out = roll(rig(mem), [8e4] * 3, 2.0, 2.8, 0.01)
        steady = (out["x"] > 2.0) & (out["x"] < 2.6)
        R.append(out["resistance"][steady].mean())
        zmax.append(mem.max_sinkage_at(window)[0])
        # motion resistance of the pass: the soil's compaction work per metre (closed form)
        w = compaction_work(lete, B, zmax[-1], lete.unload_k0, lete.unload_Au) - \
            compaction_work(lete, B, before.max_sinkage_at(window)[0], lete.unload_k0, lete.unload_Au)
        Rc.append(B * w.mean())
    growth = [float(np.mean(zmax[i + 1] - zmax[i])) for i in range(3)]
    assert np.ptp(zmax[1]) < 0.1 * zmax[1].mean()     # steady: a level rut over the window
    assert growth[0] > 0.02                           # first pass: a rut of some cm
    assert 0.0 < growth[2] < growth[1] < 0.5 * growth[0]
    assert Rc[0] > Rc[1] > Rc[2] > 0.0
    assert Rc[0] > 1e3
    # the element's own resistance (the wheels' work per metre, with the entry/exit work of
    # the soil outside the segment): positive, falling, below the compaction work
    assert 0.0 < R[2] < R[0] < Rc[0]
    # without memory every pass meets virgin soil: elastic, no resistance, the same sinkage
    plain = [roll(rig(None), [8e4] * 3, 2.0, 1.0, 0.01) for _ in range(2)]
    assert np.array_equal(plain[0]["z"], plain[1]["z"])
    assert abs(plain[0]["resistance"][-20:]).max() < 1e-3


def test_shear_continues_across_passes():
    mem = SoilMemory()
    window = np.linspace(1.0, 1.5, 26)
    recorded = []
    for _ in range(2):
        roll(rig(mem), [8e4] * 3, 2.0, 2.0, 0.01, slip=0.1)
        recorded.append(mem.shear_at(window))
    j1, j2 = -recorded[0], -recorded[1]       # driven: the track slips backwards, j < 0
    assert j1.min() > 0.08                    # slip 0.1 over a ~1.6 m contact
    # the second pass continues from the first pass's j: the record roughly doubles
    assert np.all(j2 > 1.8 * j1) and np.all(j2 < 2.2 * j1)
    # without memory the second pass starts again from zero
    seg = rig(None)
    roll(seg, [8e4] * 3, 2.0, 2.0, 0.01, slip=0.1)
    assert np.abs(seg._committed.shear.values).max() < 1.2 * j1.max()


# ------------------------------------------------------------------ main job option
def test_main_job_option_is_checked_before_anything_is_written(tmp_path, lete):
    import argparse

    from exudyn_twt.runs import run as run_mod
    from exudyn_twt.support.errors import InputError
    parser = argparse.ArgumentParser()
    run_mod.add_arguments(parser)
    assert parser.parse_args(["--soil-memory"]).soil_memory is True
    assert parser.parse_args([]).soil_memory is False
    bare = dataclasses.replace(lete, unload_k0=None, unload_Au=None)
    out = tmp_path / "run"
    with pytest.raises(InputError, match="unload_k0"):
        run_mod.run(soil=bare, out=out, duration=0.1, soil_memory=True, progress=False)
    assert not out.exists()


def test_a_solve_beyond_the_memory_window_falls_back_and_says_so():
    # the compiled solve reads a window of the record around the committed track (1 m margin);
    # a trial state 3 m away is solved by the reference path, counted as "memory_window"
    seg, q = three_wheels(seeded_memory())
    seg.commit(seg.solve(q))
    far = q.copy()
    far[:, 0] += 3.0
    sol = seg.solve(far)
    ref = three_wheels(seeded_memory(), fast=False)[0]
    ref.commit(ref.solve(q))
    expected = ref.solve(far)
    assert seg.stats.fallbacks == {"memory_window": 1}
    assert np.allclose(sol.forces, expected.forces, rtol=1e-9, atol=1e-6 * np.abs(expected.forces).max())
