"""Shared fixtures: an M1A1-like 7-wheel segment on LETE sand."""
from __future__ import annotations

import numpy as np
import pytest

import exudyn_twt as twt
from exudyn_twt.terramechanics import soils
from exudyn_twt.terramechanics.terrain import Terrain

RADIUS = 0.3175          # M1A1 roadwheel radius [m]
SPACING = 0.76           # roadwheel spacing [m]


def load_example(name: str):
    """The script ``examples/<name>.py`` as a module (its ``main`` not run)."""
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parents[1] / "examples" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def seven_wheel_states(sinkage: float = 0.04, centre_extra: float = 0.02) -> np.ndarray:
    """Wheel states with the wheel bottoms ``sinkage`` below Z = 0 (centre wheel deeper)."""
    x = np.arange(7) * SPACING
    q = np.column_stack([x, np.full(7, RADIUS - sinkage), np.zeros(7)])
    q[3, 1] -= centre_extra
    return q


def make_segment(pitch: float | None = 0.19, adaptive: bool = True, elements: int = 24, terrain=None,
                 soil="LETE sand", EA: float = 2e7, pretension: float = 2e4, **kw) -> twt.TrackSegment:
    track = twt.Track(EA=EA, mass_per_length=100.0, width=1.27, pitch=pitch)
    wheels = [twt.Wheel(RADIUS, 2e8) for _ in range(7)]
    if terrain is None:
        terrain = Terrain.trapezoid(1.3, 0.04, 0.4, 1.0)
    return twt.TrackSegment(wheels, track, seven_wheel_states(), soil=soil, terrain=terrain,
                            adaptive=adaptive, elements=elements, pretension=pretension, **kw)


def fd_jacobians(seg, q, qdot, dt, h=1e-7, hv=1e-6):
    """Central finite differences of seg.solve(...).forces w.r.t. q and qdot."""
    nq = q.size
    J = np.zeros((nq, nq))
    Dm = np.zeros((nq, nq))
    for k in range(nq):
        dq = np.zeros(nq)
        dq[k] = 1.0
        dq = dq.reshape(q.shape)
        J[:, k] = (seg.solve(q + h * dq, qdot, dt).forces - seg.solve(q - h * dq, qdot, dt).forces).ravel() / (2 * h)
        Dm[:, k] = (seg.solve(q, qdot + hv * dq, dt).forces
                    - seg.solve(q, qdot - hv * dq, dt).forces).ravel() / (2 * hv)
    return J, Dm


def undamped_soil(name: str = "LETE sand"):
    """A shipped soil without its vertical damping (the paper's elastic soil): for checks against
    closed forms and values recorded before the soils had one (docs/theory.md Sec. 17)."""
    return soils.get(name).scaled(name=f"{name} (undamped)", vertical_damping=0)


@pytest.fixture
def lete():
    return soils.get("LETE sand")


def kernel_interrupt(function: str = "solve_kernel") -> SystemError:
    """What Ctrl-C inside a numba kernel can raise: a SystemError chained to the interrupt."""
    exc = SystemError(f"CPUDispatcher(<function {function}>) returned a result with an exception set")
    exc.__cause__ = KeyboardInterrupt()
    return exc
