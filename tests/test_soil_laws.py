"""The soil laws are written once (`exudyn_twt.terramechanics._soil_laws`): the compiled solve, the reference
path and the law objects give bitwise the same pressure and shear for the same inputs; Reece's
law against its closed form, on both paths, with its finite-difference Jacobian; a law without
a compiled form says so once."""
import math
import warnings

import numpy as np
import pytest

import exudyn_twt as twt
from exudyn_twt.terramechanics import closed_forms as cf
from exudyn_twt.terramechanics import soils
from exudyn_twt.element.core import compiled
from exudyn_twt.terramechanics.terrain import Terrain

from conftest import RADIUS, fd_jacobians, seven_wheel_states

REECE = "LETE sand (Reece)"


def seven_wheels(soil, fast=True, width=1.27, **kw):
    track = twt.Track(EA=2e7, mass_per_length=100.0, width=width, pitch=0.19)
    q = seven_wheel_states()
    seg = twt.TrackSegment([twt.Wheel(RADIUS, 2e8) for _ in range(7)], track, q, soil=soil,
                           terrain=Terrain.trapezoid(2.0, 0.02, 1.0, 1.0), pretension=5e4, fast=fast, **kw)
    return seg, q


@pytest.mark.parametrize("name", ["LETE sand", "clayey soil", REECE])
@pytest.mark.parametrize("fast", [True, False])
def test_one_source_the_solves_ground_points_are_the_law_objects_values_bitwise(name, fast):
    soil = soils.get(name)
    seg, q = seven_wheels(soil, fast=fast)
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 2.0, -2.1 / RADIUS
    sol = seg.solve(q, qd, 2e-3)
    assert (seg.stats.fast, seg.stats.reference) == ((1, 0) if fast else (0, 1))
    g = sol.ground
    assert g.sinkage.size > 20 and np.any(g.pressure > 0.0) and np.any(g.shear != 0.0)
    p, _ = soil.pressure(g.sinkage, seg.track.width)
    assert np.array_equal(p, g.pressure)
    tau = soil.shear_stress(g.pressure, g.shear_displacement, g.sinkage)[0]
    assert np.array_equal(tau, g.shear)


def test_reece_pressure_is_reeces_equation():
    soil = soils.get(REECE)
    assert isinstance(soil, soils.ReeceSoil) and soil.unit_weight == 15696.0
    z = np.array([2.5e-3, 0.01, 0.05, 0.2])          # above the 2 mm onset blend
    for b in (0.2, 0.635, 1.5):
        closed = (soil.cohesion * soil.kc_prime + soil.unit_weight * b * soil.kphi_prime) * (z / b) ** soil.n
        assert np.allclose(soil.pressure(z, b)[0], closed, rtol=1e-14)
    # the derivation of the file: Bekker's LETE sand at the track width b0 = 0.635 m (4 digits kept)
    bekker = soils.get("LETE sand")
    assert np.allclose(soil.pressure(z, 0.635)[0], bekker.pressure(z, 0.635)[0], rtol=1e-4)
    # and Reece's width scaling elsewhere: 15 % softer than Bekker's at b = 0.3 m
    assert soil.pressure(z, 0.3)[0][0] / bekker.pressure(z, 0.3)[0][0] == pytest.approx(0.8543, rel=1e-3)


def test_reece_plate_sinkage_closed_form():
    # a rigid plate b x l under W sinks z0 = b (W / (b l (c kc' + gamma b kphi')))^(1/n)
    soil = soils.get(REECE)
    b, l, W = 0.635, 4.0, 2.0e5
    z0 = b * (W / (b * l) / (soil.cohesion * soil.kc_prime + soil.unit_weight * b * soil.kphi_prime)) ** (1 / soil.n)
    assert cf.plate_sinkage(soil, W, b, l) == pytest.approx(z0, rel=1e-13)
    assert soil.pressure(np.array([z0]), b)[0][0] * b * l == pytest.approx(W, rel=1e-13)
    # the element: a stiff, highly tensioned segment on 11 wheels is a plate (tests/test_segment.py)
    nw, R, sp = 11, 0.2, 0.45
    x = np.arange(nw) * sp
    track = twt.Track(EA=1e10, mass_per_length=0.0, width=b)
    q = np.column_stack([x, np.full(nw, R - 0.05), np.zeros(nw)])
    seg = twt.TrackSegment([twt.Wheel(R, 1e10) for _ in x], track, q, soil=soil, terrain=Terrain.flat(),
                           elements=90, pretension=5e6, gravity=0.0)
    sol = seg.solve(q)
    g = sol.ground
    mean = np.sum(g.sinkage * g.weight) / np.sum(g.weight)
    Wt = sol.forces[:, 1].sum()
    # residual waviness between wheels and the 2 mm onset blend: 0.5 % (as for Bekker's plate)
    assert mean == pytest.approx(cf.plate_sinkage(soil, Wt, b, x[-1] - x[0]), rel=5e-3)


def test_reece_fast_and_reference_paths_agree_and_the_jacobian_is_exact():
    soil = soils.get(REECE)
    q = seven_wheel_states()
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 2.0, -2.1 / RADIUS
    fast, _ = seven_wheels(soil)
    ref, _ = seven_wheels(soil, fast=False)
    a = fast.solve(q, qd, 1e-3)
    r = ref.solve(q, qd, 1e-3)
    assert fast.stats.fast == 1 and ref.stats.reference == 1
    assert np.abs(a.forces - r.forces).max() < 1e-9 * np.abs(r.forces).max()
    # central differences with h = 1e-7 m (as the Bekker checks, tests/test_fast_path.py)
    J, Dm = fd_jacobians(fast, q, qd, 1e-3)
    assert np.abs(a.jacobian - J).max() < 5e-6 * np.abs(a.jacobian).max()
    assert np.abs(a.damping - Dm).max() < 5e-6 * np.abs(a.damping).max()


def test_reece_file_errors_name_the_key(tmp_path):
    text = (soils.soils_dir() / "lete_sand_reece.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("unit_weight = 15696.0", "unit_weight = -1.0"))
    with pytest.raises(ValueError, match="unit_weight"):
        soils.load(bad)
    bad.write_text(text.replace('law = "reece"', 'law = "reese"'))
    with pytest.raises(ValueError, match="'law' must be one of 'bekker', 'reece', got 'reese'"):
        soils.load(bad)
    bad.write_text(text.replace("kc_prime = 86.31", "kc = 86.31"))
    with pytest.raises(ValueError, match="unknown key 'kc'"):
        soils.load(bad)


class PlateLaw:
    """A user's own pressure law with no compiled form (p = k z, Janosi-Hanamoto shear)."""

    name = "my linear soil"
    onset_sinkage = 2e-3

    def __init__(self):
        self._shear = soils.get("LETE sand")

    def pressure(self, sinkage, width):
        z = np.asarray(sinkage, float)
        return np.where(z > 0.0, 2e7 * z, 0.0), np.where(z > 0.0, 2e7, 0.0)

    def shear_stress(self, p, j, z):
        return self._shear.shear_stress(p, j, z)


def test_a_law_without_a_compiled_form_says_so_once(monkeypatch):
    monkeypatch.setattr(compiled, "_WARNED_SOILS", set())
    with pytest.warns(RuntimeWarning, match="my linear soil.*no compiled form.*reference path"):
        seg, q = seven_wheels(PlateLaw())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        seg2, _ = seven_wheels(PlateLaw())            # the second segment: no second warning
    sol = seg.solve(q)
    assert seg.stats.reference == 1 and seg.stats.fast == 0 and sol.converged
    assert math.isfinite(sol.forces.sum())


class MyPowerLaw:
    """A user's own power law p = k0 (1 + b) z^n (not a shipped class): compiled through
    `compiled_law`, as docs/user-guide.md "A soil law of your own" describes."""

    name = "my power law"
    n, cohesion, friction_angle, shear_modulus, onset_sinkage = 1.0, 800.0, 0.5, 0.02, 2e-3

    def compiled_law(self, width):
        from exudyn_twt.terramechanics import _soil_laws
        return _soil_laws.KIND_POWER, _soil_laws.power_slab(3e6 * (1.0 + width), self.n, self.onset_sinkage)

    def pressure(self, sinkage, width):
        from exudyn_twt.terramechanics import _soil_laws
        kind, slab = self.compiled_law(width)
        return _soil_laws.pressure_array(kind, np.ascontiguousarray(sinkage, dtype=float), slab)

    def shear_stress(self, p, j, z):
        from exudyn_twt.terramechanics import _soil_laws
        return _soil_laws.shear_array(p, j, z, self.cohesion, math.tan(self.friction_angle),
                                      1.0 / self.shear_modulus, self.onset_sinkage)


def test_a_users_power_law_runs_compiled_with_an_exact_jacobian():
    q = seven_wheel_states()
    qd = np.zeros_like(q)
    qd[:, 0], qd[:, 2] = 2.0, -2.1 / RADIUS
    with warnings.catch_warnings():
        warnings.simplefilter("error")                 # no "no compiled form" warning
        fast, _ = seven_wheels(MyPowerLaw())
    ref, _ = seven_wheels(MyPowerLaw(), fast=False)
    a = fast.solve(q, qd, 1e-3)
    r = ref.solve(q, qd, 1e-3)
    assert fast.stats.fast == 1 and fast.stats.reference == 0
    assert np.abs(a.forces - r.forces).max() < 1e-9 * np.abs(r.forces).max()
    J, _ = fd_jacobians(fast, q, qd, 1e-3)
    assert np.abs(a.jacobian - J).max() < 5e-6 * np.abs(a.jacobian).max()
