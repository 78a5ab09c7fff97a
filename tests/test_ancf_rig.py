"""Exudyn's own ANCF track route on the two-wheel rig (exudyn_twt.studies.ancf_rig), against the
super-element and Irvine's elastic catenary. Small meshes: the whole file runs in a few seconds."""
from __future__ import annotations

import math

import numpy as np
import pytest

from exudyn_twt.terramechanics import soils
from exudyn_twt.studies import two_wheel
from exudyn_twt.studies.ancf_rig import (
    AncfRigParameters, AncfSolveError, AncfTwoWheelRig, SegmentTwoWheelRig, normal_only, solve_segment_pressed,
)
from exudyn_twt.terramechanics.closed_forms import elastic_catenary

WEIGHT = two_wheel.MASS * 9.81 * two_wheel.LENGTH


@pytest.fixture(scope="module")
def law():
    return normal_only(soils.get(two_wheel.SOIL))


@pytest.fixture(scope="module")
def super_element_reference(law):
    """The super-element's pressed state with 100 elements (0.25 % from 400, docs/vs-ancf.md)."""
    return solve_segment_pressed(100, law)[2]


@pytest.fixture(scope="module")
def pressed(law):
    return {n: AncfTwoWheelRig(n, -two_wheel.SINKAGE, soil=law).solve_static() for n in (8, 16, 32)}


def test_hanging_ancf_matches_the_elastic_catenary():
    cat = elastic_catenary(two_wheel.SPAN, 0.0, two_wheel.LENGTH, two_wheel.EA, WEIGHT / two_wheel.LENGTH)
    r = AncfTwoWheelRig(16, two_wheel.HANG_CLEARANCE).solve_static()
    # 16 cubic elements: measured 2.2e-6 m (the floor of EI = 1e-2 N m^2; 8 elements: 1.2e-7 m)
    assert r.mid_span_sag == pytest.approx(cat.sag_at_midspan(), abs=1e-5)
    # the wheel carries H and half the weight; EI = 1e-2 N m^2 biases H by 7e-5 (measured)
    assert r.forces[0, 0] == pytest.approx(cat.H, rel=2e-4)
    assert r.forces[0, 1] == pytest.approx(-0.5 * WEIGHT, rel=1e-9)
    assert r.forces[1, 0] == pytest.approx(-cat.H, rel=2e-4)


def test_pressed_force_balance_holds(pressed):
    """Sum of the wheel forces = ground reaction - weight. Exudyn's older ObjectContactCircleCable2D
    fails this by 40 % here (its reaction on the circle counts the force at a point shared by two
    contacting segments twice); the rig uses ObjectContactFrictionCircleCable2D (friction 0)."""
    for n, r in pressed.items():
        total = r.forces[:, :2].sum(axis=0)
        scale = np.abs(r.forces[:, :2]).max()
        assert abs(total[1] - (r.ground_force[1] - WEIGHT)) < 1e-6 * scale, n
        assert abs(total[0] - r.ground_force[0]) < 1e-6 * scale, n
        assert r.forces[0, 1] == pytest.approx(r.forces[1, 1], rel=1e-6)          # symmetric rig
        assert r.min_tension > 0.0                         # in tension everywhere: ANCF's compression unused


def test_pressed_ancf_converges_to_the_super_element(pressed, super_element_reference):
    ref = super_element_reference
    scale = np.abs(ref.forces[0, :2]).max()
    errors = {n: np.abs(r.forces[0, :2] - ref.forces[0, :2]).max() / scale for n, r in pressed.items()}
    tension_errors = {n: abs(r.tension - ref.tension.max()) / ref.tension.max() for n, r in pressed.items()}
    # measured: forces 18 %, 5.7 %, 1.8 %; tensions 19 %, 5.3 %, 1.8 % (order about 1.7)
    assert errors[8] > errors[16] > errors[32]
    assert tension_errors[8] > tension_errors[16] > tension_errors[32]
    assert errors[16] / errors[32] > 2.5
    assert errors[32] < 0.025 and tension_errors[32] < 0.025
    assert errors[8] > 0.1                     # and the coarse ANCF mesh is measurably off


def test_symbolic_and_python_ground_laws_agree(law):
    a = AncfTwoWheelRig(8, -two_wheel.SINKAGE, soil=law, symbolic=True).solve_static(steps=10)
    b = AncfTwoWheelRig(8, -two_wheel.SINKAGE, soil=law, symbolic=False).solve_static(steps=10)
    assert np.allclose(a.forces, b.forces, rtol=1e-9, atol=1e-6)
    assert a.max_sinkage == pytest.approx(b.max_sinkage, rel=1e-9)


def test_dynamic_runs_start_at_the_static_state_and_follow_the_motion(law):
    def motion(t):
        return -0.01 * 0.5 * (1.0 - math.cos(2.0 * math.pi * 2.0 * t))

    ancf = AncfTwoWheelRig(8, -two_wheel.SINKAGE, soil=law, wheel_motion=motion)
    static = ancf.solve_static()
    t, F, cpu = ancf.simulate(0.25, 5e-3)
    assert t[0] == 0.0 and t[-1] == pytest.approx(0.25) and cpu > 0.0
    assert np.allclose(F[0], static.forces[:, :2], rtol=1e-6)          # the sensors' sign and start state
    se = SegmentTwoWheelRig(10, soil=law, wheel_motion=motion)
    ts, Fs, _ = se.simulate(0.25, 5e-3)
    assert np.allclose(Fs[0], se.static_solution.forces[:, :2], rtol=1e-6)
    # at t = 0.25 s the wheels are 1 cm deeper and at rest: both carry more, each its own static
    # state there. The super-element is quasi-static: to the wheel's inertia, 1 kg x 0.8 m/s^2
    # (5e-6); the ANCF track has mass: at 2 Hz its inertia moves the forces by 1e-4 (measured)
    seg, q, _ = solve_segment_pressed(10, law)
    q[:, 1] += motion(0.25)
    quasi = seg.solve(q).forces[0, :2]
    assert np.allclose(Fs[-1, 0], quasi, rtol=2e-5)
    assert Fs[-1, 0, 1] > 1.1 * Fs[0, 0, 1] and F[-1, 0, 1] > 1.1 * F[0, 0, 1]
    ancf_static = AncfTwoWheelRig(8, -two_wheel.SINKAGE + motion(0.25), soil=law).solve_static()
    assert np.allclose(F[-1, 0], ancf_static.forces[0, :2], rtol=1e-3)


def test_bad_inputs_are_refused(law):
    with pytest.raises(ValueError, match="elements"):
        AncfTwoWheelRig(1, 0.0)
    with pytest.raises(ValueError, match="soil"):
        AncfTwoWheelRig(8, 0.0, soil="LETE sand")
    with pytest.raises(ValueError, match="wheel_bottom"):
        AncfTwoWheelRig(8, float("nan"))
    with pytest.raises(ValueError, match="bending_stiffness"):
        AncfRigParameters(bending_stiffness=0.0)
    with pytest.raises(ValueError, match="overlap"):
        AncfRigParameters(span=0.5)


def test_a_wheel_entering_an_element_without_contact_is_reported(law):
    # contacts only within 0.30 m of the wheel centres: the track wraps further round the rim
    with pytest.raises(AncfSolveError, match="contact_reach"):
        AncfTwoWheelRig(16, -two_wheel.SINKAGE, soil=law, contact_reach=0.30).solve_static(steps=10)


def test_soil_on_gauss_points_removes_most_of_the_coarse_mesh_error(pressed, super_element_reference, law):
    ref = super_element_reference
    scale = np.abs(ref.forces[0, :2]).max()
    gauss = AncfTwoWheelRig(8, -two_wheel.SINKAGE, soil=law, ground_points=3).solve_static()
    error_gauss = np.abs(gauss.forces[0, :2] - ref.forces[0, :2]).max() / scale
    error_nodes = np.abs(pressed[8].forces[0, :2] - ref.forces[0, :2]).max() / scale
    # measured: 0.29 % (soil integrated on 3 Gauss points per element) against 18 % (at the nodes)
    assert error_gauss < 0.01 < 0.1 < error_nodes
    total = gauss.forces[:, :2].sum(axis=0)
    assert abs(total[1] - (gauss.ground_force[1] - WEIGHT)) < 1e-6 * np.abs(gauss.forces[:, :2]).max()
    assert 0.04 < gauss.max_sinkage < 0.06        # at the Gauss points (super-element: 50 mm)
