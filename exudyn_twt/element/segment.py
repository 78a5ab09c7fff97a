"""The track-wheel-terrain super-element (Ma & Perkins 2005), physics core.

A `TrackSegment` is the part of a track between its first and last roadwheel. Given
the wheel states it solves the quasi-static equilibrium of a nonlinear finite-element
string (extensible, large deflection; tension-only as the paper's string, or carrying
compression through the bending stiffness of the pins or the band, the shipped default,
docs/theory.md Sec. 13) pressed by the wheels (radial penalty) onto deformable soil, and returns the forces and torques on the wheels with
their exact derivatives (implicit function theorem on the converged internal solve).

Conventions (see docs/theory.md): X forward, Z up, phi counter-clockwise; wheels are
listed from A (first, smallest X) to B (last); forces are those exerted BY the track
ON the wheels, in the global frame, with the torque about the wheel centre.

The code lives in the package `exudyn_twt.element.core` (one module per part: `records`,
`inputs`, `laws`, `soil`, `newton`, `history`, `condensation`, `compiled`, `segment`,
`span`); this module is the public path and re-exports every name it held before the
split.
"""
from __future__ import annotations

FAST_PATH = True
"""Default of `TrackSegment`'s ``fast`` option (read when a segment is made): solve in one
compiled call (`_fast`) where possible, else (and as reference) the Python orchestration."""

from exudyn_twt.element.core.records import (  # noqa: F401
    _Base, _Committed, _Context, _EMPTY_1D, _EMPTY_2D, _EMPTY_GROUND, _EMPTY_NODES, _EMPTY_Q, FastPathStats,
    _FastSolution, _FastState, _GroundLoads, GroundSamples, _Inertia, _OutputView, SegmentSolution, _SPAN_VIEWS,
    _SpanState, _StepContext, TrackSolveError, _TrialState)
from exudyn_twt.element.core.inputs import (  # noqa: F401
    _check_gravity_pretension, _check_no_overlap, _check_states, _reference_length)
from exudyn_twt.element.core.laws import (  # noqa: F401
    _cross, _element_sums, _GAUSS_WHEEL, _node_lengths)
from exudyn_twt.element.core.soil import (  # noqa: F401
    _GAUSS_GROUND)
from exudyn_twt.element.core.newton import (  # noqa: F401
    _KL, _KL_BEND)
from exudyn_twt.element.core.compiled import (  # noqa: F401
    _free_buffer, _POOL_SIZE)
from exudyn_twt.element.core.segment import (  # noqa: F401
    TrackSegment)
from exudyn_twt.element.core.span import (  # noqa: F401
    _SpanKernelArgs, TrackSpan)
