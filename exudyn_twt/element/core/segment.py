"""`TrackSegment`: the track between its first and last roadwheel (Ma & Perkins 2005), a
small class composing its parts:

- `laws.StringWheelLaws`: track law, wheel contact, bending, inertia (theory.md Sec. 3-5, 13, 15);
- `soil.SoilContact`: ground quadrature, shear displacement, soil memory (Sec. 5-7, 16);
- `newton.NewtonSolver`: Newton, continuation, stability (Sec. 9, 14);
- `condensation.Condensation`: condensed forces, Jacobian, damping (Sec. 10);
- `history.MeshHistory`: predictor, first guess, commit and re-mesh (Sec. 7, 8);
- `compiled.CompiledSolve`: the one-call compiled solve (Sec. 9b).

This module holds the constructor, the step's kinematics (`_context`, Sec. 2) and `solve`.
The public path is `exudyn_twt.element.segment`.
"""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from exudyn_twt.element import _fast
from exudyn_twt.element.geometry import _ROT90, lower_tangent, wrap_angle
from exudyn_twt.element.mesh import PinMesh, ShearField, UniformMesh
from exudyn_twt.element.track import Track, Wheel
from exudyn_twt.support.checks import require_number
from exudyn_twt.element.core.compiled import CompiledSolve
from exudyn_twt.element.core.condensation import Condensation
from exudyn_twt.element.core.history import MeshHistory
from exudyn_twt.element.core.inputs import _check_gravity_pretension, _check_no_overlap, _check_states, _reference_length, fast_path_default
from exudyn_twt.element.core.laws import StringWheelLaws
from exudyn_twt.element.core.newton import _KL, _KL_BEND, NewtonSolver
from exudyn_twt.element.core.records import FastPathStats, SegmentSolution, TrackSolveError, _Base, _Committed, _Context
from exudyn_twt.element.core.soil import SoilContact


def lateral_velocity_array(name: str, lateral_velocity: Any, n_wheels: int) -> np.ndarray:
    """``lateral_velocity`` as a float array (n_wheels,) [m/s]; ValueError naming ``name`` if it is
    not numbers or not one per wheel."""
    try:
        v = np.array(lateral_velocity, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: lateral_velocity must be {n_wheels} numbers [m/s], got "
                         f"{lateral_velocity!r}") from None
    if np.ndim(lateral_velocity) != 1 or v.size != n_wheels:
        raise ValueError(f"{name}: lateral_velocity must have shape ({n_wheels},) (one per wheel), got "
                         f"shape {np.shape(lateral_velocity)}")
    return v


class TrackSegment(CompiledSolve, SoilContact, StringWheelLaws, NewtonSolver, Condensation, MeshHistory):
    """Track segment between the first and the last of N >= 2 roadwheels.

    Parameters
    ----------
    wheels : sequence of Wheel
        Wheels touched by the segment, ordered from A to B (X increasing).
    track : Track
        Track properties; ``track.pitch`` None means a band track.
    q_ref : array_like, shape (N, 3)
        Reference wheel states (X [m], Z [m], phi [rad]) at which ``length`` applies.
    soil : SoilLaw, str or None
        Soil law (object with ``pressure`` and ``shear_stress``) or a registered soil
        name; None means no ground contact.
    terrain : Terrain or None
        Piecewise-linear terrain profile; None means no ground contact.
    elements : int
        Number of elements of a band track (pitch tracks mesh by pitch).
    adaptive : bool
        Pitch tracks: pins move with the wheel rotation (paper Eq. 21-22); if False
        the nodes stay at fixed fractions of L (the paper's non-adaptive variant).
    length : float or None
        Unstretched A-B length L at ``q_ref`` [m]. Default: derived from ``pretension``.
    pretension : float
        If ``length`` is None, L = chord / (1 + pretension / EA) at ``q_ref`` [N].
    gravity : float
        Gravitational acceleration acting along -Z [m/s^2].
    min_pitch_fraction : float
        Adaptive mesh: partial elements shorter than this fraction of the pitch are
        merged with their neighbour at re-mesh.
    shear_grid : float or None
        Spacing of the material grid that stores the shear displacement [m]; default
        pitch / 4 for a pitch track, about 5 cm (a divisor of the element length) for a band.
    tolerance : float
        Internal Newton tolerance on the relative residual.
    max_iterations : int
        Internal Newton iteration limit.
    on_failure : {"raise", "return"}
        On non-convergence raise `TrackSolveError` (default) or return a solution with
        ``converged = False`` (forces then are those of the last iterate).
    fast : bool or None
        Solve in one compiled call (`exudyn_twt.element._fast`) where possible: no ground, or a
        soil law with a compiled form (`BekkerSoil`, `ReeceSoil`, any law with
        ``compiled_law``; with or without soil memory). A law without one runs on the Python
        reference path (one `RuntimeWarning` says so); a solve the compiled Newton does not
        finish goes on with the reference path's continuation. False forces the reference
        path. Default (None): the module switch `exudyn_twt.element.segment.FAST_PATH`.
    warm_start : bool
        Start the predictor from whichever of the committed state and the last trial
        solution since the commit is closer in q (within a time step an implicit
        integrator calls the element repeatedly at nearly the same state). False: always
        from the committed state.
    soil_memory : SoilMemory, bool or None
        Repeated loading (docs/theory.md, "Soil memory"): a terrain-fixed record of the
        largest sinkage and the shear displacement at each point, read frozen during a
        solve and written at `commit`. Pass a `exudyn_twt.terramechanics.soil_memory.SoilMemory` to share
        it with other segments (the next track, a second pass); True makes a new one
        (1 cm grid). Default None/False: virgin soil everywhere (the results are bitwise
        those without the option). Needs ground contact and the unloading parameters
        (``unload_k0``, ``unload_Au``) from the soil or the memory. With memory the end
        wheels also get the work done on the soil outside the segment (`_entry_exit`);
        the segment solves on the compiled path as without (docs/theory.md Sec. 16).
    damping_rate_order : int
        How the soil's vertical damping takes the sinkage rate (docs/theory.md Sec. 17): 1
        (default) the backward difference over the step, 2 the second-order backward
        difference over the last two commits of the same step (BDF2; the first order where
        the step changed). Without damping (``vertical_damping`` 0) it changes nothing.
    """

    def __init__(self, wheels: Sequence[Wheel], track: Track, q_ref: Any, soil: Any = None,
                 terrain: Any = None, elements: int = 20, adaptive: bool = True,
                 length: float | None = None, pretension: float = 0.0, gravity: float = 9.81,
                 *, min_pitch_fraction: float = 0.1, shear_grid: float | None = None,
                 tolerance: float = 1e-10, max_iterations: int = 60, continuation_steps: int = 2000,
                 inertia: bool = False, on_failure: str = "raise", fast: bool | None = None,
                 warm_start: bool = True, soil_memory: Any = None, damping_rate_order: int = 1,
                 name: str = "track segment", _ordered_along_x: bool = True):
        wheels = list(wheels)
        if len(wheels) < 2:
            raise ValueError(f"a track segment needs at least 2 wheels, got {len(wheels)}")
        for i, w in enumerate(wheels):
            if not isinstance(w, Wheel):
                raise ValueError(f"wheels[{i}] must be a Wheel, got {type(w).__name__}")
        if not isinstance(track, Track):
            raise ValueError(f"track must be a Track, got {type(track).__name__}")
        self.wheels = wheels
        self.track = track
        self.name = str(name)
        self.n_wheels = len(wheels)
        self.radii = np.array([w.radius for w in wheels])
        self.k_wheel = np.array([w.contact_stiffness for w in wheels])
        self._r2 = self.radii ** 2
        q_ref = self._check_q(q_ref, "q_ref")
        dx = np.diff(q_ref[:, 0])
        if _ordered_along_x and np.any(dx <= 0.0):
            i = int(np.argmax(dx <= 0.0))
            raise ValueError(f"wheels must be ordered along X from A to B: q_ref X[{i}] = {q_ref[i, 0]!r} "
                             f">= X[{i + 1}] = {q_ref[i + 1, 0]!r}")
        _check_no_overlap(q_ref, self.radii)
        self.q_ref = q_ref.copy()          # the caller may move its own array on
        if isinstance(soil, str):
            from exudyn_twt.terramechanics import soils as _soils
            soil = _soils.get(soil)
        if soil is not None and not (hasattr(soil, "pressure") and hasattr(soil, "shear_stress")):
            raise ValueError(f"soil must provide pressure() and shear_stress(), got {type(soil).__name__}")
        if terrain is not None and not all(hasattr(terrain, a) for a in
                                           ("x", "height", "piece_index", "piece_slope", "piece_intercept")):
            raise ValueError(f"terrain must be a piecewise-linear Terrain, got {type(terrain).__name__}")
        self.soil = soil
        self.terrain = terrain
        self.has_ground = soil is not None and terrain is not None
        if self.has_ground:
            self._tx = np.concatenate(([-np.inf], np.asarray(terrain.x, float), [np.inf]))
            self._tslope = np.asarray(terrain.piece_slope, float)
            self._tinter = np.asarray(terrain.piece_intercept, float)
            onset = getattr(soil, "onset_sinkage", None)
            self._onset = float(onset) if onset else None
            self._levels = np.array([0.0] if self._onset is None else [0.0, self._onset])
        # the soil's vertical damping R [Pa s/m] (docs/theory.md Sec. 17); a law without one has none
        from exudyn_twt.terramechanics.soils import check_vertical_damping
        try:
            self._vertical_damping = check_vertical_damping(getattr(soil, "vertical_damping", 0.0)) \
                if self.has_ground else 0.0
        except ValueError as exc:
            raise ValueError(f"TrackSegment: soil {exc}") from None
        gravity, pretension = _check_gravity_pretension("TrackSegment", gravity, pretension)
        tolerance = require_number("TrackSegment", "tolerance", tolerance)
        if not (math.isfinite(tolerance) and tolerance > 0.0):
            raise ValueError(f"TrackSegment: tolerance must be a positive relative residual, got {tolerance!r}")
        counts = [("max_iterations", max_iterations, 1), ("continuation_steps", continuation_steps, 0)]
        if track.pitch is None:                   # a pitch track meshes by pitch: elements unused
            counts.append(("elements", elements, 1))
        for nm, val, lo in counts:
            if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or val < lo:
                raise ValueError(f"TrackSegment: {nm} must be an integer >= {lo}, got {val!r}")
        if pretension < 0.0:
            raise ValueError(f"pretension must be >= 0 N, got {pretension!r}")
        if not (0.0 < min_pitch_fraction < 0.5):
            raise ValueError(f"min_pitch_fraction must be in (0, 0.5), got {min_pitch_fraction!r}")
        if on_failure not in ("raise", "return"):
            raise ValueError(f"on_failure must be 'raise' or 'return', got {on_failure!r}")
        if isinstance(damping_rate_order, bool) or damping_rate_order not in (1, 2):
            raise ValueError("TrackSegment: damping_rate_order must be 1 (the soil's rate as a backward difference "
                             "over the step) or 2 (the second-order difference over two steps), got "
                             f"{damping_rate_order!r}")
        self.damping_rate_order = int(damping_rate_order)
        self.gravity = float(gravity)
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self.continuation_steps = int(continuation_steps)
        self.inertia = bool(inertia)
        self.on_failure = on_failure
        self.fast = fast_path_default() if fast is None else bool(fast)
        self.warm_start = bool(warm_start)

        tan, L_ref = _reference_length("TrackSegment", q_ref, self.radii[0], self.radii[-1], track.EA, length,
                                       pretension)
        self.beta_ref = tan.beta
        self.length_ref = L_ref
        self.sigma_A_ref = 0.0

        if track.pitch is not None:
            if adaptive:
                mesh = PinMesh.for_segment(track.pitch, L_ref, self.sigma_A_ref, min_pitch_fraction)
            else:
                mesh = UniformMesh(max(1, round(L_ref / track.pitch)))
            grid = track.pitch / 4.0 if shear_grid is None else float(shear_grid)
        else:
            mesh = UniformMesh(elements)
            el = L_ref / mesh.elements
            grid = el / math.ceil(el / 0.05) if shear_grid is None else float(shear_grid)
        if not grid > 0.0:
            raise ValueError(f"shear_grid must be positive, got {shear_grid!r}")
        self.adaptive = bool(adaptive) and track.pitch is not None
        self._bend = track.has_bending
        self._kl = _KL_BEND if self._bend else _KL
        self._serial = 0
        self._committed = _Committed(q=q_ref.copy(), nodes=None, s=None, L=L_ref, A=tan.A, B=tan.B,
                                     sigma_A=self.sigma_A_ref, mesh=mesh, shear=ShearField(grid), serial=0)
        self._band_cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._trial: _Base | None = None
        self._trial_serial = -1
        self.stats = FastPathStats()
        self._memory = self._setup_memory(soil_memory)
        # the committed lateral shear displacement j_y [m] on the labels of the shear field
        # (docs/theory.md "Lateral shear"): empty (zero) until a solve with lateral velocity commits
        self._lateral_shear = ShearField(grid)
        self._setup_fast()

    def _check_q(self, q: Any, name: str) -> np.ndarray:
        return _check_states(q, self.n_wheels, name)

    def _context(self, q: np.ndarray, qdot: np.ndarray, dt: float, mesh) -> _Context:
        N = self.n_wheels
        nq = 3 * N
        r1, rN = self.radii[0], self.radii[-1]
        tan = lower_tangent(q[0, :2], r1, q[-1, :2], rN)
        n = tan.normal
        # d = c_N - c_1: columns of wheel N get +dn_dd, wheel 1 get -dn_dd
        dn_dq = np.zeros((2, nq))
        dn_dq[:, 0:2] = -tan.dnormal_dd
        dn_dq[:, nq - 3:nq - 1] = tan.dnormal_dd
        dbeta_dq = np.zeros(nq)
        dbeta_dq[0:2] = -tan.dbeta_dd
        dbeta_dq[nq - 3:nq - 1] = tan.dbeta_dd
        dA = r1 * dn_dq
        dA[0, 0] += 1.0
        dA[1, 1] += 1.0
        dB = rN * dn_dq
        dB[0, nq - 3] += 1.0
        dB[1, nq - 2] += 1.0
        dbeta = wrap_angle(tan.beta - self.beta_ref)
        dphi1 = q[0, 2] - self.q_ref[0, 2]
        dphiN = q[-1, 2] - self.q_ref[-1, 2]
        L = self.length_ref + r1 * (dphi1 - dbeta) - rN * (dphiN - dbeta)
        if not L > 0.0:
            raise TrackSolveError(f"{self.name}: unstretched length L = {L:.6g} m is not positive "
                                  f"(wheel rotations dphi_1 = {dphi1:.6g}, dphi_N = {dphiN:.6g} rad)")
        dL = (rN - r1) * dbeta_dq
        dL[2] += r1
        dL[nq - 1] -= rN
        sigma_A = self.sigma_A_ref - r1 * (dphi1 - dbeta)
        dsig = r1 * dbeta_dq
        dsig[2] -= r1
        coords = mesh.coordinates(L, sigma_A)
        d = np.diff(coords.s)
        if np.any(d <= 1e-6 * L):
            i = int(np.argmin(d))
            raise TrackSolveError(f"{self.name}: element {i} has unstretched length {d[i]:.3g} m; the wheels "
                                  f"turned too far within one step for the frozen pitch mesh (take smaller steps)")
        da = np.diff(coords.a)
        db = np.diff(coords.b)
        dd_dq = da[:, None] * dL[None, :] + db[:, None] * dsig[None, :]
        Rn = _ROT90 @ n
        vA = qdot[0, :2] + qdot[0, 2] * r1 * Rn
        vB = qdot[-1, :2] + qdot[-1, 2] * rN * Rn
        dvA_dq = qdot[0, 2] * r1 * (_ROT90 @ dn_dq)
        dvB_dq = qdot[-1, 2] * rN * (_ROT90 @ dn_dq)
        dvA_dqdot = np.zeros((2, nq))
        dvA_dqdot[:, 0:2] = np.eye(2)
        dvA_dqdot[:, 2] = r1 * Rn
        dvB_dqdot = np.zeros((2, nq))
        dvB_dqdot[:, nq - 3:nq - 1] = np.eye(2)
        dvB_dqdot[:, nq - 1] = rN * Rn
        kb = dkb = None
        if self._bend:
            kb, dkb = self._kink_stiffness(d, dd_dq)
        inertia = None
        if self.inertia and dt > 0.0 and self._committed.velocities is not None:
            inertia = self._inertia(coords, sigma_A, dL, dsig, d, dd_dq, dt)
        return _Context(q=q, qdot=qdot, dt=dt, A=tan.A, B=tan.B, n=n, dn_dq=dn_dq, dA_dq=dA, dB_dq=dB,
                        L=L, dL_dq=dL, sigma_A=sigma_A, dsigma_dq=dsig, coords=coords, d=d, dd_dq=dd_dq,
                        vA=vA, vB=vB, dvA_dq=dvA_dq, dvB_dq=dvB_dq, dvA_dqdot=dvA_dqdot,
                        dvB_dqdot=dvB_dqdot, centres=q[:, :2].copy(), dbeta_dq=dbeta_dq, t=Rn,
                        kb=kb, dkb_dq=dkb, inertia=inertia)

    @property
    def lateral_shear_field(self) -> ShearField:
        """The committed lateral shear displacement field j_y [m] (same grid as `shear_field`)."""
        return self._lateral_shear

    def _lateral_input(self, lateral_velocity: Any, q: np.ndarray) -> np.ndarray | None:
        """The checked lateral velocities (N,) [m/s] of a solve with lateral shear, or None for the
        planar model (no velocity, or all zero, with a zero committed lateral field; or no ground).
        Raises ValueError for a wrong shape, a value that is not finite, soil memory, or wheels not
        strictly ascending in X."""
        N = self.n_wheels
        v = None
        if lateral_velocity is not None:
            v = lateral_velocity_array(self.name, lateral_velocity, N)
            if not np.all(np.isfinite(v)):
                raise ValueError(f"{self.name}: lateral_velocity must be finite, got {v!r}")
        if not np.any(self._lateral_shear.values) and (v is None or not np.any(v)):
            return None
        if not self.has_ground:
            return None
        if self._memory is not None:
            raise ValueError(f"{self.name}: lateral shear (lateral_velocity) is not implemented with soil memory "
                             f"(soil_memory=): the memory records j_x only")
        if np.any(np.diff(q[:, 0]) <= 0.0):
            raise ValueError(f"{self.name}: lateral shear needs the wheel centres strictly ascending in X (the "
                             f"lever rule between neighbours), got X = {q[:, 0]!r}")
        return np.zeros(N) if v is None else v

    def solve(self, q: Any, qdot: Any = None, dt: float = 0.0, jacobian: bool = True,
              lateral_velocity: Any = None) -> SegmentSolution:
        """Solve the segment for the given wheel states.

        Parameters
        ----------
        q : array_like, shape (N, 3)
            Wheel states (X [m], Z [m], phi [rad]), absolute.
        qdot : array_like, shape (N, 3), optional
            Wheel velocities [m/s, m/s, rad/s]; needed for the shear displacement
            increment within a step. Default zero.
        dt : float
            Length of the current time step [s]; j = j_committed + v_slip * dt.
            Zero for a static solve.
        jacobian : bool
            False: forces only; ``jacobian`` and ``damping`` of the solution are None
            (the condensation, 6N right-hand sides, is skipped).
        lateral_velocity : array_like, shape (N,), optional
            Velocity of each wheel centre along the side plane's normal e_y = e_z x e_x (to the
            left) [m/s] (docs/theory.md "Lateral shear"). The ground points slide sideways with
            v_y(X), linear in X between the wheels around X (the end wheel's outside), and the
            shear acts along the resultant of (j_x, j_y) (`_soil_laws.resultant_shear`). The
            solution's ``lateral`` (`LateralSolution`) holds the lateral forces, their moments and
            derivatives. None (or all zero with a zero committed lateral field): the planar model,
            bitwise, and ``lateral`` is None. Not with soil memory (ValueError).

        Returns
        -------
        SegmentSolution
            Committed state is not changed. The predictor may start from the last trial
            solution (``warm_start``), so repeated calls agree to the solver tolerance;
            repeating the last call gives the same result.
        """
        dists = None
        shp = (self.n_wheels, 3)
        if (type(q) is np.ndarray and q.dtype == np.float64 and q.shape == shp
                and (qdot is None or (type(qdot) is np.ndarray and qdot.dtype == np.float64 and qdot.shape == shp))):
            # the common call: one compiled pass checks finiteness and measures `_base`'s distances
            if qdot is None:
                qdot = np.zeros_like(q)
            cm = self._committed
            tr = self._trial
            tq = tr.q if tr is not None else q
            fin, dtr, dcm = _fast.input_check(q, qdot, tq, cm.q)
            if fin:
                dists = (dtr, dcm)
        if dists is None:
            q = self._check_q(q, "q")
            qdot = np.zeros_like(q) if qdot is None else self._check_q(qdot, "qdot")
        if type(dt) is not float:
            dt = require_number("TrackSegment.solve", "dt", dt)
        if not (0.0 <= dt < math.inf):
            raise ValueError(f"dt must be a finite non-negative step size in s, got {dt!r}")
        lateral = self._lateral_input(lateral_velocity, q) if (lateral_velocity is not None
                                                                or self._lateral_shear.values.size) else None
        return self._solve_checked(q, qdot, dt, bool(jacobian), dists, lateral)

    def _solve_prepared(self, q: np.ndarray, qdot: np.ndarray, dt: float, jacobian: bool,
                        lateral_velocity: np.ndarray | None = None) -> SegmentSolution:
        """`solve` for a caller that prepared its inputs (the Exudyn adapter, `TrackLoop`).

        Parameters
        ----------
        q, qdot : np.ndarray, shape (N, 3)
            float64 C-contiguous wheel states [m, m, rad] and velocities [m/s, m/s, rad/s],
            owned by the segment from here on (it may keep them as its trial state).
        dt : float
            A Python float >= 0, finite [s].
        jacobian : bool
            A Python bool.
        lateral_velocity : np.ndarray, shape (N,), optional
            As `solve`'s, as a float64 (N,) array [m/s] (the solution keeps a copy); checked
            here (finiteness, wheel order) in one compiled call, its errors those of `solve`.

        Returns
        -------
        SegmentSolution
            Bitwise the solution of ``solve(q, qdot, dt, jacobian, lateral_velocity)``. Only the types and
            shapes are taken on trust: one compiled pass still checks finiteness (and
            measures the predictor's distances, as in `solve`); a state that is not finite
            goes to `solve`, which raises its error.
        """
        tr = self._trial
        fin, dtr, dcm = _fast.input_check(q, qdot, q if tr is None else tr.q, self._committed.q)
        if not fin:
            return self.solve(q, qdot, dt, jacobian, lateral_velocity)
        lateral = None
        if lateral_velocity is not None:
            # the common case in one compiled call; anything else (and every error) as `solve`
            code = _fast.lateral_check(lateral_velocity, q, self._lateral_shear.values)
            if code == _fast.LATERAL_OK and self.has_ground and self._memory is None:
                lateral = lateral_velocity.copy()
            elif code != _fast.LATERAL_PLANAR:
                lateral = self._lateral_input(lateral_velocity, q)
        elif self._lateral_shear.values.size:
            lateral = self._lateral_input(None, q)
        return self._solve_checked(q, qdot, dt, jacobian, (dtr, dcm), lateral)

    def _solve_checked(self, q: np.ndarray, qdot: np.ndarray, dt: float, jacobian: bool,
                       dists: tuple[float, float] | None, lateral: np.ndarray | None = None) -> SegmentSolution:
        """`solve` after its input checks (q, qdot finite (N, 3) float arrays, dt a float >= 0;
        ``dists``: `_base`'s distances if measured; ``lateral``: `_lateral_input`'s)."""
        base = self._base(q, dists, dt)
        newton_failed = False
        if self._fast_ok:
            self._newton_failed = False
            sol = self._solve_fast(q, qdot, dt, jacobian, base, lateral)
            newton_failed = self._newton_failed
            if sol is not None:
                self.stats.fast += 1
                if not self._bend or sol._tmin > -1e-4 * self.track.EA:     # `_stable`'s cheap test
                    return sol
                return self._stable(sol, q, qdot, dt, jacobian, base)
        self.stats.reference += 1
        cm = self._committed
        mesh = cm.mesh
        ctx = self._context(q, qdot, dt, mesh)
        if lateral is not None:
            ctx.lateral = lateral
        Y = self._initial_nodes(ctx, base)
        m = Y.shape[0]
        shear = cm.shear
        Y0 = Y
        if newton_failed and m > 2:
            # the compiled Newton from the same start, on the same laws, did not converge: the
            # reference Newton would retrace it (about half the cost of a fallback); continue
            ev, converged, it, res = None, False, 0, math.inf
        else:
            Y, ev, converged, it, res = self._newton(Y0, ctx, shear)
        if not converged and m > 2:
            Yc, evc, converged_c, it_c, res_c = self._continuation(Y0, ctx, shear)
            it += it_c
            if converged_c or res_c < res:
                Y, ev, converged, res = Yc, evc, converged_c, res_c
        if not converged:
            worst = int(np.argmax(np.abs(ev.P[1:-1]).max(axis=1))) + 1 if m > 2 else -1
            msg = (f"{self.name}: internal solve did not converge after {it} iterations (Newton, then "
                   f"pseudo-time continuation), relative residual "
                   f"{res:.3e} (tolerance {self.tolerance:.1e}), worst at node {worst} of {m} "
                   f"(X = {Y[worst, 0] if worst >= 0 else math.nan:.4f} m)")
            if self.on_failure == "raise":
                raise TrackSolveError(msg, residual=res, iterations=it, worst_node=worst)
        sol = self._finish(Y, ev, ctx, converged, it, res, jacobian, base)
        if converged:
            st = sol._state
            self._remember_trial(q, qdot, Y, st.du_dq, st.du_dqdot)
            sol = self._stable(sol, q, qdot, dt, jacobian, base, ctx)
        return sol
