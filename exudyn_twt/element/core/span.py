"""`TrackSpan`: a free span of the track loop, a straight tension-only band in closed form
(docs/theory.md Sec. 2 for its length, Sec. 3 for the law; Sec. 9b for the compiled
`_fast.span_kernel`, which `exudyn_twt.element.loop` calls for all spans of a loop at once).
"""
from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from exudyn_twt.element import _fast
from exudyn_twt.element._element_laws import string_pull
from exudyn_twt.element.geometry import lower_tangent, wrap_angle
from exudyn_twt.element.mesh import UniformMesh
from exudyn_twt.element.track import STRING_COMPRESSION_RATIO, Track, Wheel
from exudyn_twt.element.core.inputs import _check_gravity_pretension, _check_no_overlap, _check_states, _reference_length, fast_path_default
from exudyn_twt.element.core.records import _SPAN_VIEWS, GroundSamples, SegmentSolution, TrackSolveError, _FastSolution, _SpanState, _TrialState


class _SpanKernelArgs(NamedTuple):
    """Constants of `_fast.span_kernel` after q (`TrackSpan.solve`; `loop` reads them too)."""

    radii: np.ndarray              # (2,) [m]
    phi_from_ref: float            # [rad]
    phi_to_ref: float              # [rad]
    beta_ref: float                # [rad]
    length_ref: float              # [m]
    EA: float                      # [N]
    compression_ratio: float
    compression_transition: float
    half_weight_per_length: float  # [N/m]


class TrackSpan:
    """A free span of the track loop: a straight, elastic, tension-only band.

    It runs from wheel ``wheel_from`` to wheel ``wheel_to`` along their common external
    tangent on the right-hand side of the direction of travel (the outside of a loop
    traversed counter-clockwise, i.e. with the ground run going forward), with no slip on
    either wheel, so its unstretched length follows the wheel rotations exactly as for a
    `TrackSegment`. One element, no soil; its weight is lumped half on each wheel. Same
    API as `TrackSegment` (``n_wheels``, ``solve``/``commit``, forces, Jacobian), so the
    Exudyn adapter registers it the same way; it is not a `TrackSegment` (no internal
    unknowns, no mesh, no history): it shares the segment's input checks and reference
    geometry (`_reference_length`) and solves in closed form.

    Parameters
    ----------
    wheel_from, wheel_to : Wheel
        The wheels the span leaves and reaches (any direction, e.g. idler -> roller).
    track : Track
        Track properties; a pitch track's spans are modelled as band (no pins).
    q_ref : array_like, shape (2, 3)
        Reference states of the two wheels.
    length, pretension, gravity : see `TrackSegment`.
    """

    has_ground = False      # no soil contact: the attributes a `TrackSegment` reader may look at
    soil = None
    terrain = None

    def __init__(self, wheel_from: Wheel, wheel_to: Wheel, track: Track, q_ref: Any,
                 length: float | None = None, pretension: float = 0.0, gravity: float = 9.81,
                 name: str = "track span"):
        for i, w in enumerate((wheel_from, wheel_to)):
            if not isinstance(w, Wheel):
                raise ValueError(f"wheels[{i}] must be a Wheel, got {type(w).__name__}")
        if not isinstance(track, Track):
            raise ValueError(f"track must be a Track, got {type(track).__name__}")
        # one straight element: in compression a real span buckles at a negligible load, so
        # it stays the paper's tension-only string whatever the track's bending stiffness
        band = Track(EA=track.EA, mass_per_length=track.mass_per_length, width=track.width, pitch=None,
                     compression_ratio=STRING_COMPRESSION_RATIO,
                     compression_transition=track.compression_transition, bending_stiffness=0.0)
        self.wheels = [wheel_from, wheel_to]
        self.track = band
        self.name = str(name)
        self.n_wheels = 2
        self.radii = np.array([wheel_from.radius, wheel_to.radius])
        self.k_wheel = np.array([wheel_from.contact_stiffness, wheel_to.contact_stiffness])
        q_ref = _check_states(q_ref, 2, "q_ref")
        _check_no_overlap(q_ref, self.radii)
        self.q_ref = q_ref.copy()          # the caller may move its own array on
        gravity, pretension = _check_gravity_pretension("TrackSpan", gravity, pretension)
        if pretension < 0.0:
            raise ValueError(f"pretension must be >= 0 N, got {pretension!r}")
        self.gravity = float(gravity)
        self.fast = fast_path_default()
        tan, self.length_ref = _reference_length("TrackSpan", q_ref, self.radii[0], self.radii[-1], band.EA,
                                                 length, pretension)
        self.beta_ref = tan.beta
        self.sigma_A_ref = 0.0
        self._serial = 0          # a span has no history: its solutions never go stale
        self.mesh = UniformMesh(1)    # one element (sensors size a loop's track shape by the meshes' nodes)
        self._span_args = _SpanKernelArgs(self.radii, float(q_ref[0, 2]), float(q_ref[1, 2]), self.beta_ref,
                                          self.length_ref, band.EA, band.compression_ratio,
                                          band.compression_transition,
                                          0.5 * band.mass_per_length * self.gravity)

    def _check_q(self, q: Any, name: str) -> np.ndarray:
        return _check_states(q, 2, name)

    def solve(self, q: Any, qdot: Any = None, dt: float = 0.0, jacobian: bool = True) -> SegmentSolution:
        """Closed-form forces and Jacobian of the span (no internal unknowns).

        Same results as the general one-element `TrackSegment.solve`, at a fraction of
        its cost; the span has no history, so qdot and dt do not enter (damping is 0).
        Compiled (`_fast.span_kernel`) unless ``fast`` is False; ``jacobian`` is accepted
        for API compatibility (the closed-form Jacobian costs nothing extra).
        """
        if self.fast and type(q) is np.ndarray and q.shape == (2, 3) and q.dtype == np.float64:
            status, o = _fast.span_kernel(q, *self._span_args)
            if status == _fast.OK:
                return _FastSolution.of_output(o, _SPAN_VIEWS, 0, True, 0, 0.0, _SpanState(self._serial, o))
        return self._solve_reference(q)

    def _solve_reference(self, q: Any) -> SegmentSolution:
        """`solve` in numpy (the reference of `_fast.span_kernel`; raises the input errors)."""
        q = self._check_q(q, "q")
        r0, r1 = self.radii
        tan = lower_tangent(q[0, :2], r0, q[1, :2], r1)
        n = tan.normal
        dn = np.zeros((2, 6))
        dn[:, 0:2] = -tan.dnormal_dd
        dn[:, 3:5] = tan.dnormal_dd
        dbeta = np.zeros(6)
        dbeta[0:2] = -tan.dbeta_dd
        dbeta[3:5] = tan.dbeta_dd
        db = wrap_angle(tan.beta - self.beta_ref)
        L = self.length_ref + r0 * (q[0, 2] - self.q_ref[0, 2] - db) - r1 * (q[1, 2] - self.q_ref[1, 2] - db)
        if not L > 0.0:
            raise TrackSolveError(f"{self.name}: unstretched length L = {L:.6g} m is not positive")
        dL = (r1 - r0) * dbeta
        dL[2] += r0
        dL[5] -= r1
        dDelta = (r1 - r0) * dn                   # d(B - A)/dq
        dDelta[0, 0] -= 1.0
        dDelta[1, 1] -= 1.0
        dDelta[0, 3] += 1.0
        dDelta[1, 4] += 1.0
        delta = tan.B - tan.A
        _, e0, e1, lam, T, Tp, k00, k01, k11 = string_pull(
            float(delta[0]), float(delta[1]), L, self.track.EA, self.track.compression_ratio,
            self.track.compression_transition)[:9]
        e = np.array([e0, e1])
        ke = np.array([[k00, k01], [k01, k11]])
        half_w = 0.5 * self.track.mass_per_length * self.gravity
        weight = np.array([0.0, -half_w * L])
        pull = T * e
        dpull = ke @ dDelta + np.outer(e, -Tp * lam / L * dL)
        dweight = np.outer([0.0, -half_w], dL)
        F = np.zeros((2, 3))
        J = np.zeros((2, 3, 6))
        for i, (sign, r) in enumerate(((1.0, r0), (-1.0, r1))):
            P = sign * pull + weight
            dP = sign * dpull + dweight
            F[i, :2] = P
            F[i, 2] = r * (n[0] * P[1] - n[1] * P[0])
            J[i, :2] = dP
            J[i, 2] = r * (dn[0] * P[1] + n[0] * dP[1] - dn[1] * P[0] - n[1] * dP[0])
        state = _TrialState(ctx=None, serial=self._serial, weight_force=2.0 * weight)
        return SegmentSolution(forces=F, jacobian=J.reshape(6, 6), damping=np.zeros((6, 6)),
                               nodes=np.stack([tan.A, tan.B]), s=np.array([0.0, L]), length=L,
                               tension=np.array([T]), ground_force=np.zeros(2), ground=GroundSamples.empty(),
                               converged=True, iterations=0, residual=0.0, wheel_contact_forces=np.zeros((2, 2)),
                               _state=state)

    def commit(self, sol: SegmentSolution) -> None:
        """A span has no history: nothing to commit."""
        if sol._state is None or sol._state.serial != self._serial:
            raise ValueError("commit() needs a solution of this span")
