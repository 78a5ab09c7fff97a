"""The element's laws are written once (exudyn_twt.element._element_laws): their derivatives, the compiled
and the reference path calling the same law, and the cache guard that recompiles the kernels
when a law module changes (numba itself only looks at a kernel's own file)."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from exudyn_twt.element import _element_laws as laws
from exudyn_twt.element import _fast, _kernels
from exudyn_twt.element._law_modules import declare_law_modules


# -------------------------------------------------------------------- the cache guard

_KERNEL = """
import sys
from numba import njit
from exudyn_twt.element._law_modules import declare_law_modules
declare_law_modules(__file__, ("_law",) if len(sys.argv) < 2 else ())
from _law import step

@njit(cache=True)
def kernel(x):
    return step(x)

print(kernel(1.0), kernel.stats.cache_hits.total())
"""


def _run_kernel(folder, cache, *args):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache),
               PYTHONPATH=os.pathsep.join([str(folder), str(Path(laws.__file__).parents[2])]))
    out = subprocess.run([sys.executable, str(folder / "kern.py"), *args], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    value, hits = out.stdout.split()
    return float(value), int(hits)


@pytest.mark.parametrize("guarded", [True, False])
def test_a_changed_law_module_recompiles_the_kernels_that_inline_it(tmp_path, guarded):
    # a cached kernel calling a compiled law of another file: after the law changes, the next
    # process must not load the old machine code (numba itself keys the cache on the kernel's file)
    (tmp_path / "kern.py").write_text(_KERNEL)
    (tmp_path / "_law.py").write_text("from numba import njit\n@njit(cache=True)\ndef step(x):\n    return x + 1.0\n")
    args = () if guarded else ("unguarded",)
    assert _run_kernel(tmp_path, tmp_path / "cache", *args) == (2.0, 0)
    assert _run_kernel(tmp_path, tmp_path / "cache", *args) == (2.0, 1)          # cached
    (tmp_path / "_law.py").write_text("from numba import njit\n@njit(cache=True)\ndef step(x):\n    return x + 2.0\n")
    value, _ = _run_kernel(tmp_path, tmp_path / "cache", *args)
    assert value == (3.0 if guarded else 2.0)            # unguarded: numba's stale kernel


def test_a_misspelt_law_module_is_an_error(tmp_path):
    with pytest.raises(ModuleNotFoundError, match="_no_such_law"):
        declare_law_modules(str(tmp_path / "kernel.py"), ("exudyn_twt._no_such_law",))
    with pytest.raises(ModuleNotFoundError, match="_gone"):
        declare_law_modules(str(tmp_path / "kernel.py"), ("_gone",))


@pytest.mark.parametrize("module", [_fast, _kernels])
def test_the_kernel_modules_declare_the_law_modules_they_call(module):
    import importlib
    from exudyn_twt.element import _element_laws
    from exudyn_twt.terramechanics import _soil_laws
    from exudyn_twt.element import _law_modules
    found = [importlib.import_module(name) for name in module._LAW_MODULES]
    assert _element_laws in found and (_soil_laws in found) == (module is _fast)
    files = _law_modules._LAWS_OF[os.path.realpath(module.__file__)]
    assert {os.path.realpath(f) for f in files} == {os.path.realpath(m.__file__) for m in found}


# -------------------------------------------------------------------- the laws' derivatives

def test_string_pull_stiffness_is_the_derivative_of_the_pull():
    EA, eps, width, d = 2e7, 1e-3, 1e-4, 0.19
    for chord in ((0.19 * 1.001, 0.003), (0.1, -0.15), (0.19 * (1 - 5e-5), 0.0)):   # taut, taut, in the blend
        out = laws.string_pull(*chord, d, EA, eps, width)
        ln, ex, ez, lam, T, Tp, k00, k01, k11 = out[:9]
        assert ln == pytest.approx(np.hypot(*chord)) and lam == pytest.approx(ln / d)
        assert (T, Tp) == laws.tension(lam, EA, eps, width)
        h = 1e-9
        for c, (kc0, kc1) in enumerate(((k00, k01), (k01, k11))):
            plus, minus = list(chord), list(chord)
            plus[c] += h
            minus[c] -= h
            pp = laws.string_pull(*plus, d, EA, eps, width)
            pm = laws.string_pull(*minus, d, EA, eps, width)
            dpull = (np.array([pp[4] * pp[1], pp[4] * pp[2]]) - np.array([pm[4] * pm[1], pm[4] * pm[2]])) / (2 * h)
            assert dpull == pytest.approx([kc0, kc1], rel=1e-5, abs=1e-6 * EA)
        g00, g01, g11 = out[9:]
        assert g00 == pytest.approx(T / ln * (1 - ex * ex)) and g01 == pytest.approx(-T / ln * ex * ez)
        assert g11 == pytest.approx(T / ln * (1 - ez * ez))


def test_wheel_contact_point_stiffness_is_the_derivative_of_its_force():
    kw, radius, weight = 2e8, 0.32, 0.01
    r = np.array([0.1, -0.29])               # inside the rim
    f0, f1, g00, g01, g11 = laws.wheel_contact_point(kw, radius, *r, weight)
    rho = np.hypot(*r)
    assert np.array([f0, f1]) == pytest.approx(weight * kw * (radius - rho) * r / rho)
    h = 1e-8
    for c, row in enumerate(((g00, g01), (g01, g11))):
        dr = np.zeros(2)
        dr[c] = h
        fp = np.array(laws.wheel_contact_point(kw, radius, *(r + dr), weight)[:2])
        fm = np.array(laws.wheel_contact_point(kw, radius, *(r - dr), weight)[:2])
        assert (fp - fm) / (2 * h) == pytest.approx(row, rel=1e-6)


def test_kink_and_inertia_laws():
    assert laws.kink_stiffness(True, 5.0, 4000.0, 0.19) == (4000.0, 0.0)
    k, dk = laws.kink_stiffness(False, 5.0, 4000.0, 0.2)
    assert k == pytest.approx(25.0) and dk == pytest.approx(-125.0)
    assert laws.kink_moment(25.0, 0.1) == (25.0 * 0.1, 25.0)
    assert laws.node_inertia(100.0, 0.2, 1e-3) == pytest.approx((2e7, 1e8))
    lab_c = np.array([0.0, 1.0, 2.0])
    nodes_c = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 0.0]])
    vel_c = np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0]])
    assert laws.predicted_position(0.5, lab_c, nodes_c, vel_c, 0.1) == pytest.approx((0.6, 0.25, 1.0, 0.5))
    assert laws.predicted_position(3.0, lab_c, nodes_c, vel_c, 0.1) == pytest.approx((2.1, 0.0, 0.0, 0.0))


# -------------------------------------------------------------------- one source

@njit(cache=True)
def _string_and_contact(*args):
    _fast._string_and_contact(*args)      # a kernel without a Python entry (no_cpython_wrapper)


def test_compiled_and_reference_string_share_the_track_law():
    """The compiled evaluation's string block and the reference path's loop give the element
    tensions, stretches and compressed elements' geometric stiffness of `string_pull`, to the bit."""
    Y = np.array([[0.0, 0.0], [0.19, 0.001], [0.3799, 0.0], [0.57, -0.002], [0.76, 0.0]])
    d = np.full(4, 0.19)
    EA, eps, width, weight = 2e7, 1e-3, 1e-4, 981.0
    centres = np.array([[0.0, 0.5], [0.76, 0.5]])
    radii = np.array([0.3, 0.3])
    kwheel = np.array([2e8, 2e8])
    gx, gw = np.polynomial.legendre.leggauss(4)
    ref = _kernels.string_and_wheels(Y, d, EA, eps, width, weight, centres, radii, kwheel, gx, gw)
    m, n = Y.shape[0], Y.shape[0] - 1
    cst = np.zeros(_fast.N_CST)
    cst[_fast.C_EA], cst[_fast.C_EPS], cst[_fast.C_WIDTH_TR], cst[_fast.C_WEIGHT] = EA, eps, width, weight
    icst = np.zeros(_fast.N_ICST, dtype=np.int64)
    icst[_fast.I_NGW] = gx.size
    gauss = np.stack([gx, gw])
    P, D, U, Lo = np.zeros((m, 2)), np.zeros((m, 2, 2)), np.zeros((n, 2, 2)), np.zeros((n, 2, 2))
    T, Tp, lam, unit, kneg = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros((n, 2)), np.zeros((n, 2, 2))
    cp = n * 2
    pairs = (np.zeros(cp, np.int64), np.zeros(cp, np.int64), np.zeros((cp, 2)), np.zeros((cp, 2)),
             np.zeros((cp, 2, 2)), np.zeros((cp, 2, 2)))
    isc = np.zeros(4, np.int64)
    q = np.column_stack([centres, np.zeros(2)])
    _string_and_contact(Y, d, q, radii, kwheel, cst, icst, gauss, P, D, U, Lo, T, Tp, lam, unit, kneg, *pairs, isc)
    assert isc[0] == 0 and isc[3] == 1 and ref[9]         # an element in compression
    for e in range(n):
        dx, dz = Y[e + 1] - Y[e]
        law = laws.string_pull(float(dx), float(dz), float(d[e]), EA, eps, width)
        for got in ((ref[4][e], ref[6][e]), (T[e], lam[e])):
            assert got == (law[4], law[3])
        if law[4] < 0.0:
            expected = np.array([[law[9], law[10]], [law[10], law[11]]])
            assert np.array_equal(ref[8][e], expected) and np.array_equal(kneg[e], expected)
