"""Exudyn coupling of the track-wheel-terrain super-element.

``add_ground_track(mbs, wheel_nodes, wheels=..., track=...)`` builds a ground segment over
the wheel nodes (its reference states are theirs) and registers it in one call;
``add_track_segment(mbs, segment, wheel_nodes)`` registers any object with the
segment API (``n_wheels``, ``solve(q, qdot, dt)``, ``commit(sol)``; see
:class:`exudyn_twt.element.segment.TrackSegment`) as an ``ObjectGenericODE2`` over the given
``NodeRigidBody2D`` wheel nodes of an Exudyn ``MainSystem``.

How Exudyn 1.13.6 calls the element (checked by the tests of this module):

- ``forceUserFunction(mbs, t, itemNumber, q, q_t)`` must return the generalized force
  on the right-hand side, i.e. the force the track exerts on the wheels.  ``q`` and
  ``q_t`` are Python lists of DISPLACEMENTS from the nodes' reference coordinates;
  the adapter adds the reference coordinates before calling ``segment.solve``.
- ``jacobianUserFunction(mbs, t, itemNumber, q, q_t, fODE2, fODE2_t)`` must return the
  Jacobian of the LEFT-hand side, ``-(fODE2 * dF/dq + fODE2_t * dF/dqdot)``.
- Exudyn calls the Jacobian at the state of the preceding force call, and the last
  force call of an accepted step is at the accepted state.  The adapter caches the
  last few solutions by ``(q, q_t, dt)`` so each distinct state is solved once.
  With modified Newton and one Jacobian per step, that is the step's first force call:
  ``lazy_jacobian=True`` condenses the Jacobian there only.
- The step size ``dt`` passed to ``segment.solve`` is ``t - t_accepted``: the force
  function is called with ``t`` = end time of the trial step, and the adapter's
  post-step hook records the time of every accepted step.  This needs neither
  ``mbs.sys['dynamicSolver']`` (only present with ``SolveDynamic(storeSolver=True)``)
  nor a pre-step hook; it equals the solver's ``it.currentStepSize``, also after a
  rejected (reduced) step.
- History is committed in a post-step user function: Exudyn calls it only for
  accepted steps (a rejected step gets another pre-step call with a smaller step
  and no post-step call).  One post-step function exists per ``mbs``; the adapter
  installs a composer that runs the commits of all segments of that ``mbs`` and
  then the user's own function (also one set later: it is re-wrapped at the next
  step, with a warning).
- A Python exception inside a user function aborts ``SolveDynamic`` with an
  ``exudyn.ModelError`` whose text contains the original message; the adapter's
  :class:`TrackElementError` names the element, the time and the residual.

This module is named ``exudyn_twt.adapter.exudyn``; ``import exudyn`` below is the Exudyn
library (absolute import).  Do not run this file as a script from inside the package
folder: that would shadow the library.
"""
from __future__ import annotations

import contextlib
import inspect
import math
import time as _time
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from exudyn_twt.element._arrays import nan_padded_stack
from exudyn_twt.adapter.graphics import GraphicsOptions, _graphics_from_snapshot, validate_graphics_data
from exudyn_twt.adapter.model_checks import check_wheel_nodes, unheld_end_wheels

import exudyn as exu
from exudyn.itemInterface import ObjectGenericODE2, VObjectGenericODE2

__all__ = [
    "add_track_segment",
    "add_track_loop",
    "add_ground_track",
    "TrackSegmentHandle",
    "TrackHistory",
    "TrackElementError",
    "GraphicsOptions",
    "validate_graphics_data",
]

_REGISTRY_KEY = "exudyn_twt.postStepComposer"


class TrackElementError(RuntimeError):
    """The super-element's internal solve failed during an Exudyn simulation.

    Attributes: ``name`` (element name), ``object_number``, ``time``, ``dt``,
    ``residual`` (the internal Newton residual if the segment reported one).
    The original exception is chained as ``__cause__``.
    """

    def __init__(self, message: str, *, name: str = "", object_number: int | None = None,
                 time: float | None = None, dt: float | None = None,
                 residual: float | None = None):
        super().__init__(message)
        self.name = name
        self.object_number = object_number
        self.time = time
        self.dt = dt
        self.residual = residual


# ---------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------

def _get(obj: Any, name: str, default: Any = None) -> Any:
    """Attribute or dict item ``name`` of ``obj`` (the ground samples may be either)."""
    if obj is None:
        return default
    if isinstance(obj, dict):
        return obj.get(name, default)
    return getattr(obj, name, default)


def _takes_jacobian_flag(segment: Any) -> bool:
    """Whether ``segment.solve`` accepts ``jacobian=False`` (a forces-only solve)."""
    try:
        return "jacobian" in inspect.signature(segment.solve).parameters
    except (TypeError, ValueError, AttributeError):
        return False


def _has_jacobian(sol: Any) -> bool:
    """Whether ``sol`` carries its Jacobian (a loop's solution assembles it only when read)."""
    has = getattr(sol, "_has_jacobian", None)
    return bool(has) if has is not None else _get(sol, "jacobian") is not None


def _as_float_array(x: Any, ndim: int = 1) -> np.ndarray:
    if x is None:
        return np.zeros((0,) * ndim if ndim == 1 else (0, 2))
    a = np.asarray(x, dtype=float)
    return a


def _float_or_nan(x: Any) -> float:
    try:
        return float(x) if x is not None else float("nan")
    except (TypeError, ValueError):
        return float("nan")


def _sample(g: Any, name: str) -> np.ndarray | None:
    """Copy of ground-sample array ``name`` (None if the segment does not report it)."""
    a = _get(g, name)
    if a is None:
        return None
    return np.atleast_1d(np.asarray(a, dtype=float)).copy()


def _or_nan(a: np.ndarray | None, like: np.ndarray | None) -> np.ndarray:
    if a is not None:
        return a
    n = 0 if like is None else int(np.size(like))
    return np.full(n, np.nan)


_pad_stack = nan_padded_stack   # the name the recorder (and older scripts) use


# ---------------------------------------------------------------------------
# recorder
# ---------------------------------------------------------------------------

@dataclass
class TrackHistory:
    """Recorded element history at accepted steps (numpy arrays, one row per record).

    Variable-length quantities (tension per element, node positions, ground samples)
    are NaN-padded to the longest record.
    """

    time: np.ndarray            # (n,)
    forces: np.ndarray          # (n, N, 3): F_X, F_Z, M on each wheel
    tension: np.ndarray         # (n, m-1) element tensions
    nodes: np.ndarray           # (n, m, 2) node positions (X, Z)
    ground_x: np.ndarray        # (n, k) ground sample X
    ground_z: np.ndarray        # (n, k) track Z at the samples (NaN if not reported)
    ground_sinkage: np.ndarray  # (n, k)
    ground_pressure: np.ndarray  # (n, k)
    ground_shear: np.ndarray    # (n, k)
    ground_shear_displacement: np.ndarray  # (n, k) (NaN if not reported)
    ground_force: np.ndarray    # (n, 2)
    iterations: np.ndarray      # (n,) internal Newton iterations of the committed solve
    residual: np.ndarray        # (n,)

    def __len__(self) -> int:
        return int(self.time.shape[0])

    def as_dict(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


class _Recorder:
    """Keeps snapshots of committed solutions (raw, unpadded)."""

    def __init__(self, interval: float | None):
        if interval is not None:
            interval = float(interval)
            if not math.isfinite(interval) or interval < 0:
                raise ValueError(f"record_interval must be None or >= 0, got {interval!r}")
        self.interval = interval
        self.clear()

    def clear(self) -> None:
        self.times: list[float] = []
        self.rows: list[dict[str, Any]] = []
        self._next_t: float | None = None

    def due(self, t: float) -> bool:
        if not self.interval:           # None or 0: every accepted step
            return True
        if self._next_t is None:
            return True
        return t >= self._next_t - 1e-9 * max(1.0, self.interval, abs(t))

    def record(self, t: float, sol: Any) -> None:
        g = _get(sol, "ground")
        row = {
            "forces": np.array(_get(sol, "forces"), dtype=float, copy=True),
            "tension": np.atleast_1d(_as_float_array(_get(sol, "tension"))).copy(),
            "nodes": np.asarray(_get(sol, "nodes", np.zeros((0, 2))), dtype=float).reshape(-1, 2).copy(),
            "ground_x": _or_nan(_sample(g, "x"), None),
            "ground_z": _sample(g, "z"),
            "ground_sinkage": _or_nan(_sample(g, "sinkage"), None),
            "ground_pressure": _or_nan(_sample(g, "pressure"), None),
            "ground_shear": _or_nan(_sample(g, "shear"), None),
            "ground_shear_displacement": _sample(g, "shear_displacement"),
            "ground_force": np.resize(np.asarray(_get(sol, "ground_force", (np.nan, np.nan)),
                                                 dtype=float).ravel(), 2),
            "iterations": _float_or_nan(_get(sol, "iterations")),
            "residual": _float_or_nan(_get(sol, "residual")),
        }
        self.times.append(float(t))
        self.rows.append(row)
        if self.interval:
            # next record time on a fixed grid starting at the first record
            t0 = self.times[0]
            k = int(math.floor((t - t0) / self.interval + 1e-9)) + 1
            self._next_t = t0 + k * self.interval

    def nearest(self, t: float) -> tuple[float, dict[str, Any]] | None:
        if not self.times:
            return None
        i = int(np.argmin(np.abs(np.asarray(self.times) - t)))
        return self.times[i], self.rows[i]

    def history(self, n_wheels: int) -> TrackHistory:
        rows = self.rows
        forces = (np.stack([r["forces"].reshape(n_wheels, 3) for r in rows])
                  if rows else np.zeros((0, n_wheels, 3)))
        return TrackHistory(
            time=np.asarray(self.times, dtype=float),
            forces=forces,
            tension=_pad_stack([r["tension"] for r in rows]),
            nodes=_pad_stack([r["nodes"] for r in rows], (2,)),
            ground_x=_pad_stack([r["ground_x"] for r in rows]),
            ground_z=_pad_stack([_or_nan(r["ground_z"], r["ground_x"]) for r in rows]),
            ground_sinkage=_pad_stack([r["ground_sinkage"] for r in rows]),
            ground_pressure=_pad_stack([r["ground_pressure"] for r in rows]),
            ground_shear=_pad_stack([r["ground_shear"] for r in rows]),
            ground_shear_displacement=_pad_stack([_or_nan(r["ground_shear_displacement"], r["ground_x"])
                                                  for r in rows]),
            ground_force=(np.stack([r["ground_force"] for r in rows]) if rows else np.zeros((0, 2))),
            iterations=np.asarray([r["iterations"] for r in rows], dtype=float),
            residual=np.asarray([r["residual"] for r in rows], dtype=float),
        )


# ---------------------------------------------------------------------------
# post-step composition (one user function per mbs)
# ---------------------------------------------------------------------------

class _PostStepComposer:
    """Post-step user function: commit all track segments, then call the user's."""

    def __init__(self, previous: Callable | None):
        self.previous = previous
        self.hooks: list[Callable[[Any, float], None]] = []

    def __call__(self, mbs, t):
        for hook in self.hooks:
            hook(mbs, t)
        if self.previous is not None:
            return self.previous(mbs, t)
        return True


def _current_post_step(mbs) -> Callable | None:
    cur = mbs.GetPostStepUserFunction()
    if isinstance(cur, dict):
        fn = cur.get("function", 0)
        if cur.get("type", "Python") != "Python" and not callable(fn):
            raise NotImplementedError(
                "exudyn_twt: the mbs has a non-Python post-step user function "
                f"(type {cur.get('type')!r}); cannot compose the track commit with it")
        cur = fn
    if cur is None or (isinstance(cur, int) and cur == 0):
        return None
    if not callable(cur):
        raise TypeError(f"exudyn_twt: unexpected post-step user function {cur!r}")
    return cur


def _install_hook(mbs, hook: Callable[[Any, float], None]) -> _PostStepComposer:
    prev = _current_post_step(mbs)
    old = mbs.sys.get(_REGISTRY_KEY)
    if isinstance(prev, _PostStepComposer):
        composer = prev
    else:
        # no composer yet, or the user set their own function after an earlier
        # add_track_segment: wrap it and keep the hooks of the earlier segments
        composer = _PostStepComposer(prev)
        mbs.SetPostStepUserFunction(composer)
    if isinstance(old, _PostStepComposer) and old is not composer:
        for h in old.hooks:
            if h not in composer.hooks:
                composer.hooks.append(h)
    if hook not in composer.hooks:
        composer.hooks.append(hook)
    mbs.sys[_REGISTRY_KEY] = composer
    return composer


def _ensure_composer(mbs) -> _PostStepComposer:
    """Re-install the composer if the user replaced the post-step function later."""
    composer = mbs.sys.get(_REGISTRY_KEY)
    cur = _current_post_step(mbs)
    if cur is composer and composer is not None:
        return composer
    hooks = list(composer.hooks) if composer is not None else []
    warnings.warn(
        "exudyn_twt: the post-step user function was replaced after add_track_segment; "
        "re-wrapping it so that the track segments still commit their history "
        "(set your post-step function before add_track_segment to avoid this warning)",
        RuntimeWarning, stacklevel=3)
    if isinstance(cur, _PostStepComposer):
        new = cur
    else:
        new = _PostStepComposer(cur)
        mbs.SetPostStepUserFunction(new)
    for h in hooks:
        if h not in new.hooks:
            new.hooks.append(h)
    mbs.sys[_REGISTRY_KEY] = new
    return new


# ---------------------------------------------------------------------------
# the handle: owns the user functions of one registered segment
# ---------------------------------------------------------------------------

def state_key(q: Any, q_t: Any, dt: float) -> tuple:
    """The solution cache's key of a state: the bytes of q and q_t as float64 (bitwise equal
    coordinates, as Exudyn passes them to every user function of a step and returns them
    after it) and dt. Making it costs 0.6 us where ``(tuple(q), tuple(q_t), dt)`` cost 9 us
    for the 84 coordinates of a 3D track side; a zero of the other sign is another key (one
    more solve, never another state's solution)."""
    return (np.asarray(q, dtype=float).tobytes(), np.asarray(q_t, dtype=float).tobytes(), dt)


class _SolutionCache:
    """The last few solutions by state key (`state_key`), least recently used
    first out: what the ``OrderedDict`` it replaces did (a hit moves to the end, a replaced
    value keeps its place, a new key goes to the end, the oldest leave first).

    A key is found by comparing it with the few kept ones (``==``, most recent first) instead
    of hashing it (hashing the former keys, tuples of 2 x 3N floats, at every look-up and
    insertion was 1.3 % of the main job's instructions, callgrind). Equal keys are the same
    under both (``==`` decides in a dict too)."""

    __slots__ = ("keys", "values")

    def __init__(self) -> None:
        self.keys: list = []
        self.values: list = []

    def __len__(self) -> int:
        return len(self.keys)

    def clear(self) -> None:
        self.keys.clear()
        self.values.clear()

    def find(self, key: tuple) -> int:
        """The place of ``key``, or -1."""
        keys = self.keys
        for i in range(len(keys) - 1, -1, -1):
            if keys[i] == key:
                return i
        return -1

    def get(self, key: tuple) -> Any:
        """The solution kept for ``key`` (its place unchanged), or None."""
        i = self.find(key)
        return None if i < 0 else self.values[i]

    def touch(self, i: int) -> None:
        """Entry ``i`` becomes the most recent."""
        if i != len(self.keys) - 1:
            self.keys.append(self.keys.pop(i))
            self.values.append(self.values.pop(i))

    def put(self, key: tuple, value: Any, size: int) -> None:
        """Keep ``value`` for ``key``, a key not kept, as the most recent (at most ``size``
        entries: the oldest leave)."""
        keys, values = self.keys, self.values
        keys.append(key)
        values.append(value)
        while len(keys) > size:
            del keys[0], values[0]


@dataclass
class ElementStats:
    """Counters of one registered element (reset with ``handle.reset_stats()``)."""

    force_calls: int = 0
    jacobian_calls: int = 0
    solves: int = 0
    cache_hits: int = 0
    commits: int = 0
    commit_resolves: int = 0       # post-step state not in the cache (should stay 0)
    rejected_steps: int = 0        # trial time decreased without an accepted step
    unsolved_trials: int = 0       # calls at trial states the segment could not solve (reject_unsolved)
    solve_time: float = 0.0        # wall time inside segment.solve [s]
    max_iterations: int = 0
    worst_residual: float = 0.0    # largest relative internal residual of a committed solve


class TrackSegmentHandle:
    """What :func:`add_track_segment` returns.

    Attributes
    ----------
    object_number : exudyn ObjectIndex of the ObjectGenericODE2
    segment : the registered segment object
    name : element name (also the Exudyn object name)
    wheel_nodes : list of node numbers
    reference : (N, 3) reference coordinates of the wheel nodes (absolute = ref + q)
    stats : :class:`ElementStats`
    last_solution : the most recently committed solution
    graphics : :class:`GraphicsOptions` (mutable)
    lazy_jacobian : see :func:`add_track_segment`
    end_rotation_constraint : object number of the ``CoordinateConstraint`` that
        :func:`add_ground_track` added for ``couple_end_rotations=True`` (else None)
    """

    def __init__(self, mbs, segment, wheel_nodes, *, name: str, record_interval: float | None,
                 jacobian: bool, cache_size: int, graphics: GraphicsOptions | None,
                 reject_unsolved: bool = False, lazy_jacobian: bool = False):
        self._mbs = mbs
        self.reject_unsolved = bool(reject_unsolved)
        self.segment = segment
        self.name = name
        self.wheel_nodes = [int(n) for n in wheel_nodes]
        self.n_wheels = len(self.wheel_nodes)
        self.reference = np.array([np.asarray(mbs.GetNodeParameter(n, "referenceCoordinates"), dtype=float)
                                   for n in self.wheel_nodes])
        self._ref_flat = self.reference.ravel().copy()
        self._shape = (self.n_wheels, 3)
        self._entry_of: Any = None           # the segment whose pre-validated entry `_entry` is
        self._entry: Callable | None = None
        self.use_jacobian = bool(jacobian)
        self.graphics = graphics if graphics is not None else GraphicsOptions()
        self.stats = ElementStats()
        self.recorder = _Recorder(record_interval)
        self._cache = _SolutionCache()
        self._cache_size = max(1, int(cache_size))
        self._t_accepted: float | None = None
        self._trial_t: float | None = None
        self.last_solution = None
        self.last_solution_time: float | None = None
        self.last_error: TrackElementError | None = None
        self.object_number = None   # set by add_track_segment
        self._jac_out: np.ndarray | None = None
        self._jac_scratch: np.ndarray | None = None
        self._ltg: np.ndarray | None = None      # the item's ODE2 coordinate indices in mbs
        self.lazy_jacobian = bool(lazy_jacobian)
        self._wheel_check_pending = True     # `_warn_unheld_wheels` at the first force call
        self.end_rotation_constraint = None  # the CoordinateConstraint of add_ground_track(couple_end_rotations=True)
        self._fixed_dt: float | None = None  # `fixed_step`: the dt of every call, outside the time base

    # -- public ---------------------------------------------------------------
    def history(self) -> TrackHistory:
        """Recorded history as numpy arrays (see :class:`TrackHistory`)."""
        return self.recorder.history(self.n_wheels)

    def reset_stats(self) -> None:
        self.stats = ElementStats()

    def reset(self) -> None:
        """Forget time base, cache and records (before re-running a simulation).

        The segment's own committed history (shear displacement, mesh) is the
        segment's: reset or rebuild it yourself if the new run starts from scratch.
        """
        self._cache.clear()
        self._t_accepted = None
        self._trial_t = None
        self._ltg = None
        self.recorder.clear()
        self.last_solution = None
        self.last_solution_time = None
        self.reset_stats()

    @contextlib.contextmanager
    def fixed_step(self, dt: float = 0.0):
        """Evaluate the element outside a time integration (a linearisation, a static solver).

        Inside the ``with`` block every force and Jacobian call solves with the step ``dt``
        [s] from the last committed history (dt = 0: the static element, no shear increment),
        whatever time the caller passes; nothing is committed. On exit the time base, the
        trial time and the cache are as before the block, so a later ``SolveDynamic``
        continues from the last accepted step.
        """
        dt = float(dt)
        if not (math.isfinite(dt) and dt >= 0.0):
            raise ValueError(f"fixed_step: dt must be a finite number >= 0 s, got {dt!r}")
        saved = (self._t_accepted, self._trial_t, self._fixed_dt)
        self._fixed_dt = dt
        try:
            yield self
        finally:
            self._t_accepted, self._trial_t, self._fixed_dt = saved
            self._cache.clear()

    def _refresh_reference(self) -> None:
        """Re-read the nodes' reference coordinates (they may change before Assemble)."""
        try:
            ref = np.array([np.asarray(self._mbs.GetNodeParameter(n, "referenceCoordinates"), dtype=float)
                            for n in self.wheel_nodes])
        except Exception:
            return
        self.reference = ref
        self._ref_flat = ref.ravel().copy()

    def absolute(self, q, q_t) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) absolute coordinates and velocities from Exudyn's displacement lists (new
        float64 C-contiguous arrays: what a pre-validated solve entry takes)."""
        qa = np.add(q, self._ref_flat)
        qa.shape = self._shape
        va = np.array(q_t, dtype=float)
        va.shape = self._shape
        return qa, va

    @property
    def element_handle(self) -> TrackSegmentHandle:
        """The handle of the Exudyn item: this one (a loop piece's is the loop's,
        :class:`TrackPieceView`); what the sensors and the replay read."""
        return self

    piece_index = None
    """The index of a loop piece (:class:`TrackPieceView`); None: the whole element."""

    def current_state(self, configuration=exu.ConfigurationType.Current) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) absolute coordinates and velocities of the wheel nodes in mbs (in the element's
        plane: :meth:`absolute` of the item's nodes' coordinates)."""
        mbs = self._mbs
        nodes = getattr(self, "item_nodes", self.wheel_nodes)
        q = np.concatenate([np.asarray(mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates,
                                                         configuration=configuration), dtype=float)
                            for n in nodes])
        v = np.concatenate([np.asarray(mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates_t,
                                                         configuration=configuration), dtype=float)
                            for n in nodes])
        return self.absolute(q, v)

    # -- solving --------------------------------------------------------------
    def _step_size(self, t: float) -> float:
        if self._fixed_dt is not None:
            return self._fixed_dt
        ta = self._t_accepted
        if ta is None or t < ta - 1e-12 * max(1.0, abs(ta)):
            # first call of a run (initial accelerations) or a new run from an earlier time
            if ta is not None:
                self._cache.clear()
            self._ltg = None
            self._refresh_reference()
            self._t_accepted = t
            self._trial_t = None
            return 0.0
        return max(t - ta, 0.0)

    def _prepared_entry(self, segment: Any) -> Callable | None:
        """The segment's pre-validated solve entry (`exudyn_twt.element.loop.prepared_solve`),
        looked up once per segment object; None if it has none or its ``solve`` was replaced
        on the instance (then that ``solve`` is called, as before)."""
        if self._entry_of is not segment:
            from exudyn_twt.element.loop import prepared_solve
            self._entry, self._entry_of = prepared_solve(segment), segment
        entry = self._entry
        if entry is None or "solve" in segment.__dict__:
            return None
        return entry

    def _solve(self, t: float, q, q_t, dt: float, jacobian: bool = True):
        key = state_key(q, q_t, dt)
        cache = self._cache
        kept = cache.find(key)
        if kept >= 0:
            sol = cache.values[kept]
            if not jacobian or _has_jacobian(sol):
                self.stats.cache_hits += 1
                cache.touch(kept)
                return sol
        qa, va = self.absolute(q, q_t)
        extra = self._solve_extra(q, q_t)
        seg = self.segment
        # the adapter's own arrays and step: the segment checks only finiteness (in its one
        # compiled pass); a state it refuses goes through its checked solve, which raises
        entry = self._prepared_entry(seg) if type(dt) is float else None
        t0 = _time.perf_counter()
        try:
            if extra:
                sol = (entry(qa, va, dt, bool(jacobian), **extra) if entry is not None
                       else seg.solve(qa, va, dt, jacobian=bool(jacobian), **extra))
            elif entry is not None:
                sol = entry(qa, va, dt, bool(jacobian))
            else:
                sol = seg.solve(qa, va, dt) if jacobian else seg.solve(qa, va, dt, jacobian=False)
        except Exception as exc:
            err = self._error(t, dt, exc)
            raise err from exc
        finally:
            self.stats.solve_time += _time.perf_counter() - t0
        self.stats.solves += 1
        conv = _get(sol, "converged", True)
        if conv is not None and not bool(conv):
            raise self._error(t, dt, None, sol)
        it = _get(sol, "iterations")
        if it is not None:
            self.stats.max_iterations = max(self.stats.max_iterations, int(it))
        if kept >= 0:
            cache.values[kept] = sol              # kept without its Jacobian: replaced in its place
        else:
            cache.put(key, sol, self._cache_size)
        return sol

    def _solve_extra(self, q, q_t) -> dict:
        """Further keyword inputs of the segment's solve at this state ({} for the planar element;
        a track side on 3D bodies passes its wheels' lateral velocities)."""
        return {}

    def _error(self, t: float, dt: float, exc: BaseException | None, sol=None) -> TrackElementError:
        res = None
        src = exc if exc is not None else sol
        for attr in ("residual", "residual_norm"):
            val = _get(src, attr)
            if val is not None:
                try:
                    res = float(val)
                except (TypeError, ValueError):
                    res = None
                break
        its = _get(src, "iterations")
        msg = (f"track segment '{self.name}' (Exudyn object {self.object_number}): internal solve "
               f"failed at t = {t:.9g} s (dt = {dt:.3g} s), residual = "
               f"{'unknown' if res is None else format(res, '.3e')}"
               + ("" if its is None else f" after {its} iterations"))
        if exc is not None:
            msg += f": {type(exc).__name__}: {exc}"
        else:
            msg += ": solve returned converged = False"
        err = TrackElementError(msg, name=self.name, object_number=self.object_number,
                                time=t, dt=dt, residual=res)
        self.last_error = err
        return err

    def _new_trial(self, mbs, t: float) -> None:
        """First force call at a new trial time: bookkeeping once per (trial) step."""
        if self._fixed_dt is not None:          # `fixed_step`: no time base to keep
            self._trial_t = t
            return
        prev = self._trial_t
        ta = self._t_accepted
        if prev is not None and ta is not None and prev > ta and t < prev:
            self.stats.rejected_steps += 1      # same step retried with a smaller size
        if prev is not None and prev > ta and t != prev:
            self._cache.clear()
        self._trial_t = t
        if t > ta:
            _ensure_composer(mbs)

    def _warn_unheld_wheels(self, mbs) -> None:
        """Warn once (at the first force call, when the model is complete) if nothing but the
        track acts on the rotation or the X of an end wheel (`model_checks.unheld_end_wheels`)."""
        self._wheel_check_pending = False
        try:
            free_phi, free_x = unheld_end_wheels(mbs, self.segment, self.wheel_nodes, self.object_number)
        except Exception:  # noqa: BLE001 - an item this Exudyn reports differently: no check, no failure
            return
        parts = []
        if free_phi:
            parts.append(f"nothing but the track acts on the rotation of end wheel node(s) "
                         f"{', '.join(map(str, free_phi))}: the end tensions turn them until the track is slack "
                         "(couple the end wheels' rotations with a CoordinateConstraint, or drive or brake them; "
                         "add_ground_track(..., couple_end_rotations=True))")
        if free_x:
            parts.append(f"nothing but the track acts on the X of end wheel node(s) {', '.join(map(str, free_x))}: "
                         "the tension pulls them inwards until the track is slack (hold them with springs, joints "
                         "or constraints)")
        if parts:
            warnings.warn(f"exudyn_twt: track element '{self.name}' (Exudyn object {self.object_number}): "
                          + "; ".join(parts) + " (docs/user-guide.md, 'Holding the wheels')",
                          RuntimeWarning, stacklevel=2)

    # -- Exudyn user functions ------------------------------------------------
    def _force_uf(self, mbs, t, itemNumber, q, q_t):
        self.stats.force_calls += 1
        if self._wheel_check_pending:
            self._warn_unheld_wheels(mbs)
        dt = self._step_size(t)
        first = t != self._trial_t
        if first:
            self._new_trial(mbs, t)
        # Exudyn's modified Newton asks for the Jacobian once per step, at the state of the
        # step's first force call: only that solve condenses it (a later request solves again)
        sol = self._trial_solve(t, q, q_t, dt, first or not self.lazy_jacobian)
        if sol is None:
            return np.full(3 * self.n_wheels, np.nan)
        flat = getattr(sol, "flat_forces", None)      # a loop's solution has them flat already
        return flat if flat is not None else np.asarray(sol.forces, dtype=float).ravel()

    def _trial_solve(self, t: float, q, q_t, dt: float, jacobian: bool = True):
        """`_solve`; with ``reject_unsolved`` a trial state (dt > 0) the segment cannot solve
        gives None: the user function then returns NaN, Exudyn's Newton fails and, with
        adaptive steps, the step is retried smaller (counted in ``stats.unsolved_trials``;
        the error stays in ``last_error``). Never a stand-in solution."""
        try:
            return self._solve(t, q, q_t, dt, jacobian)
        except TrackElementError:
            if not (self.reject_unsolved and dt > 0.0):
                raise
            self.stats.unsolved_trials += 1
            return None

    def _jacobian_uf(self, mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        self.stats.jacobian_calls += 1
        dt = self._step_size(t)
        sol = self._trial_solve(t, q, q_t, dt)
        if sol is None:
            return np.full((3 * self.n_wheels, 3 * self.n_wheels), np.nan)
        jac = np.asarray(sol.jacobian, dtype=float)
        # two buffers for every call: Exudyn copies what the function returns
        out = self._jac_out
        if out is None or out.shape != jac.shape:
            out = self._jac_out = np.empty(jac.shape)
            self._jac_scratch = np.empty(jac.shape)
        np.multiply(jac, -fODE2, out=out)
        damp = _get(sol, "damping")
        if damp is not None and fODE2_t != 0.0:
            out -= np.multiply(np.asarray(damp, dtype=float), fODE2_t, out=self._jac_scratch)
        return out

    def _post_step(self, mbs, t) -> None:
        """Commit the solution at the accepted state (called by the composer)."""
        ta = self._t_accepted
        if ta is None or t < ta - 1e-12 * max(1.0, abs(ta)):
            ta = t
        dt = max(t - ta, 0.0)
        lst = self._ltg
        if lst is None:         # fixed once assembled; a new run (`_step_size`) reads it again
            lst = self._ltg = np.asarray(mbs.systemData.GetObjectLTGODE2(self.object_number), dtype=np.int64)
        q = np.asarray(mbs.systemData.GetODE2Coordinates(), dtype=float)[lst]
        v = np.asarray(mbs.systemData.GetODE2Coordinates_t(), dtype=float)[lst]
        self._accepted_coordinates = (q, v)       # the item's coordinates and rates at this step
        sol = self._cache.get(state_key(q, v, dt))
        if sol is None:
            self.stats.commit_resolves += 1
            sol = self._solve(t, q, v, dt)
        try:
            self.segment.commit(sol)
        except Exception as exc:
            err = TrackElementError(
                f"track segment '{self.name}' (Exudyn object {self.object_number}): commit failed at "
                f"t = {t:.9g} s (dt = {dt:.3g} s): {type(exc).__name__}: {exc}",
                name=self.name, object_number=self.object_number, time=t, dt=dt)
            self.last_error = err
            raise err from exc
        self.stats.commits += 1
        res = _get(sol, "residual")
        if res is not None:
            self.stats.worst_residual = max(self.stats.worst_residual, float(res))
        self._t_accepted = t
        self._trial_t = None
        self._cache.clear()           # cached solves used the old history
        self.last_solution = sol
        self.last_solution_time = float(t)
        if self.recorder.due(t):
            self.recorder.record(t, sol)

    # -- graphics -------------------------------------------------------------
    def graphics_data(self, mbs=None, itemNumber=None, configuration=exu.ConfigurationType.Visualization) -> list[dict]:
        """Graphics data (list of exudyn.graphics dicts) of the element.

        This is the ``graphicsDataUserFunction`` of the ObjectGenericODE2 (Exudyn calls
        it from the renderer with ``(mbs, itemNumber)``).  The drawn state is, in this
        order: the last committed solution if its time matches the visualization time
        (live rendering), the recorded snapshot nearest to the visualization time
        (replay in ``mbs.SolutionViewer()``; exact when the element records every step
        and the solution file is written every step), the last committed solution, or,
        before any simulation, a ``solve`` at the visualization state (dt = 0).  The
        renderer thread never solves once a run has started; errors draw nothing.
        """
        mbs = self._mbs if mbs is None else mbs
        try:
            tvis = float(mbs.systemData.GetTime(configuration))
        except Exception:
            tvis = None
        drawn = self._drawn(tvis, configuration)
        if drawn is None:
            return []
        snaps, frame = drawn
        try:
            out: list[dict] = []
            for snap, opt in snaps:
                out += _graphics_from_snapshot(snap["nodes"], snap["ground_x"], snap["ground_sinkage"],
                                               snap["ground_pressure"], opt, snap.get("ground_z"), frame)
            return out
        except Exception:       # never break the renderer
            return []

    def _drawn(self, tvis: float | None, configuration) -> tuple[list, Any] | None:
        """What :meth:`graphics_data` draws: ([(snapshot, options), ...], frame map or None
        for the planar drawing), or None (nothing). A 3D side overrides it (the frame)."""
        snap = self._snapshot_for(tvis)
        if snap is None:
            try:
                qa, va = self.current_state(configuration)
                sol = self.segment.solve(qa, va, 0.0)
            except Exception:
                return None
            snap = self._snapshot_of(sol)
        return [(snap, self.graphics)], None

    @staticmethod
    def _snapshot_of(sol) -> dict[str, Any]:
        g = _get(sol, "ground")
        return {
            "nodes": np.asarray(_get(sol, "nodes", np.zeros((0, 2))), dtype=float).reshape(-1, 2),
            "ground_x": _sample(g, "x"),
            "ground_sinkage": _sample(g, "sinkage"),
            "ground_pressure": _sample(g, "pressure"),
            "ground_z": _sample(g, "z"),
        }

    def _snapshot_for(self, tvis: float | None) -> dict[str, Any] | None:
        if tvis is None:
            return None
        tol = 1e-6 * max(1.0, abs(tvis))
        if self.last_solution is not None and self.last_solution_time is not None \
                and abs(self.last_solution_time - tvis) <= tol:
            return self._snapshot_of(self.last_solution)
        hit = self.recorder.nearest(tvis)
        if hit is not None:
            # exact for replay if records match the solution file's times (record every
            # step, the default); otherwise the nearest record is an approximation.
            # The renderer thread never solves while a run exists (thread safety).
            return hit[1]
        if self.last_solution is not None:
            return self._snapshot_of(self.last_solution)
        return None


# ---------------------------------------------------------------------------
# public entry point
# ---------------------------------------------------------------------------

def _check_nodes(mbs, wheel_nodes) -> None:
    for n in wheel_nodes:
        try:
            node = mbs.GetNode(int(n))
        except Exception as exc:
            raise ValueError(f"add_track_segment: {n!r} is not a node number of this mbs") from exc
        typ = node.get("nodeType", "")
        if typ != "RigidBody2D":
            raise TypeError(f"add_track_segment: node {int(n)} is a {typ!r} node; the track segment "
                            "needs NodeRigidBody2D wheel nodes (pass node numbers, not body numbers)")


def add_track_segment(mbs, segment, wheel_nodes: Sequence[int], *, record_interval: float | None = None,
                      name: str | None = None, jacobian: bool = True, graphics: bool | GraphicsOptions = True,
                      cache_size: int = 4, reject_unsolved: bool = False,
                      lazy_jacobian: bool = False, check_nodes: bool = True, plane: Any = None,
                      _caller: str = "add_track_segment") -> TrackSegmentHandle:
    """Register a track segment as an Exudyn ``ObjectGenericODE2`` over its wheel nodes.

    Parameters
    ----------
    mbs : exudyn MainSystem (before ``mbs.Assemble()``)
    segment : object with ``n_wheels``, ``solve(q, qdot, dt)`` and ``commit(sol)``
        (e.g. :class:`exudyn_twt.element.segment.TrackSegment`)
    wheel_nodes : the ``NodeRigidBody2D`` node numbers of the wheels, in the segment's
        order (A to B, X increasing); each must start (reference + initial coordinates)
        within half its wheel's radius of the segment's ``q_ref`` (X, Z), else ValueError
        naming the node and both positions (a reversed or shuffled list)
    record_interval : record the element state every ``record_interval`` seconds of
        simulated time (None or 0: every accepted step)
    name : element name (Exudyn object name); default ``'trackSegment<k>'``
    jacobian : True: analytic Jacobian (``jacobianUserFunction``); False: leave it to
        Exudyn's numerical differentiation (about 2*3N+1 force calls per Jacobian)
    graphics : True / False or a :class:`GraphicsOptions`
    cache_size : number of distinct (q, qdot, dt) solutions kept between calls
    reject_unsolved : False (default): an internal solve that fails stops ``SolveDynamic``
        with the element, time and residual. True: at a trial state of a step (dt > 0) the
        element returns NaN instead, so that Exudyn's Newton fails and, with
        ``timeIntegration.adaptiveStep``, retries the step smaller (``stats.unsolved_trials``
        counts these; a failure at the accepted state still stops the run)
    lazy_jacobian : False (default): every solve also condenses the Jacobian. True (needs a
        ``segment.solve`` that takes ``jacobian``, as TrackSegment and TrackLoop do): only
        the first force call of a step does; the step's later Newton iterations solve for
        forces only, and a Jacobian request at a state solved without one solves it again.
        For Exudyn's modified Newton with one Jacobian per step
        (``newton.useModifiedNewton`` and ``modifiedNewtonJacUpdatePerStep``), which asks
        for it at the first iteration's state; under full Newton it costs a solve per
        Jacobian instead of saving one condensation per iteration.
    check_nodes : True (default): refuse wheel nodes that do not start at the segment's
        ``q_ref`` or that their bodies draw as circles of another radius (5 %); False skips
        both checks (for a model that starts the wheels away from ``q_ref`` on purpose)
    plane : :class:`~exudyn_twt.adapter.three_d.TrackPlane` or None
        None (default): the wheels are ``NodeRigidBody2D`` nodes of a planar model. A
        TrackPlane: one track side of a 3D model; the wheels are ``NodeRigidBodyEP`` nodes
        and the element works in the side's vertical plane along the hull's heading
        (:mod:`exudyn_twt.adapter.three_d`); the handle is a
        :class:`~exudyn_twt.adapter.three_d.TrackHandle3D`

    Returns
    -------
    TrackSegmentHandle

    Notes
    -----
    At the first force call (the model then is complete) the element warns once
    (RuntimeWarning) if nothing in the model but the track acts on the rotation or the X of
    a TrackSegment's or TrackSpan's end wheel (a loop: of a wheel that ends one piece only):
    such a track unwinds, or pulls its end wheels together, until it is slack.
    """
    n = int(getattr(segment, "n_wheels"))
    wheel_nodes = [int(w) for w in wheel_nodes]
    if len(wheel_nodes) != n:
        raise ValueError(f"add_track_segment: the segment has {n} wheels but {len(wheel_nodes)} nodes were given")
    if len(set(wheel_nodes)) != len(wheel_nodes):
        raise ValueError("add_track_segment: wheel_nodes must be distinct")
    for attr in ("solve", "commit"):
        if not callable(getattr(segment, attr, None)):
            raise TypeError(f"add_track_segment: segment has no method {attr}()")
    if plane is None:
        _check_nodes(mbs, wheel_nodes)
        if check_nodes:
            check_wheel_nodes(mbs, segment, wheel_nodes, _caller)
    else:
        from exudyn_twt.adapter import three_d
        plane = three_d.check_plane(mbs, plane, wheel_nodes, _caller)
        if check_nodes:
            three_d.check_wheel_nodes_3d(mbs, segment, wheel_nodes, plane, _caller)

    count_key = "exudyn_twt.segmentCount"
    k = int(mbs.sys.get(count_key, 0))
    mbs.sys[count_key] = k + 1
    if name is None:
        name = f"trackSegment{k}"

    if lazy_jacobian and not _takes_jacobian_flag(segment):
        raise TypeError("add_track_segment: lazy_jacobian=True needs segment.solve(q, qdot, dt, jacobian)")
    gopt = graphics if isinstance(graphics, GraphicsOptions) else GraphicsOptions()
    options = dict(name=name, record_interval=record_interval, jacobian=jacobian, cache_size=cache_size,
                   graphics=gopt, reject_unsolved=reject_unsolved, lazy_jacobian=lazy_jacobian)
    if plane is None:
        handle = TrackSegmentHandle(mbs, segment, wheel_nodes, **options)
        item_nodes = wheel_nodes
    else:
        handle = three_d.TrackHandle3D(mbs, segment, wheel_nodes, plane=plane, **options)
        item_nodes = handle.item_nodes
    n_coords = len(handle.reference.ravel())
    show = bool(graphics) if not isinstance(graphics, GraphicsOptions) else True
    vis = VObjectGenericODE2(show=show, graphicsDataUserFunction=(handle.graphics_data if show else 0))
    kwargs = dict(name=name, nodeNumbers=item_nodes, massMatrix=np.zeros((n_coords, n_coords)),
                  forceUserFunction=handle._force_uf, visualization=vis)
    if jacobian:
        kwargs["jacobianUserFunction"] = handle._jacobian_uf
    handle.object_number = mbs.AddObject(ObjectGenericODE2(**kwargs))
    _install_hook(mbs, handle._post_step)
    handles = mbs.sys.setdefault("exudyn_twt.handles", [])
    handles.append(handle)
    return handle


@dataclass
class TrackPieceStats:
    """Counters of one piece of a track loop (see :class:`TrackPieceView`): its solves and
    the time in them, and the loop's force and Jacobian callbacks."""

    solves: int = 0
    solve_time: float = 0.0
    force_calls: int = 0
    jacobian_calls: int = 0


class TrackPieceView:
    """One piece of a track loop registered with :func:`add_track_loop`.

    It looks like a :class:`TrackSegmentHandle` where a vehicle model reads one: the
    piece (``segment``), its ``name``, its solution at the last accepted step
    (``last_solution``) and ``stats`` (its solves and the wall time in them; the
    callbacks are the loop's). The Exudyn item is the loop's (``loop``).
    """

    def __init__(self, loop: TrackSegmentHandle, index: int, name: str):
        self.loop = loop
        self.index = int(index)
        self.name = name
        self.segment = loop.segment.pieces[index][0]
        self.wheel_nodes = [loop.wheel_nodes[i] for i in loop.segment.pieces[index][1]]

    @property
    def element_handle(self) -> TrackSegmentHandle:
        """The handle of the Exudyn item this piece belongs to (the loop's)."""
        return self.loop

    @property
    def piece_index(self) -> int:
        """The index of this piece in the loop."""
        return self.index

    @property
    def last_solution(self):
        sol = self.loop.last_solution
        return None if sol is None else sol.pieces[self.index]

    @property
    def stats(self) -> TrackPieceStats:
        st = self.loop.segment.stats[self.index]
        ls = self.loop.stats
        return TrackPieceStats(solves=st.solves, solve_time=st.solve_time, force_calls=ls.force_calls,
                          jacobian_calls=ls.jacobian_calls)

    @property
    def last_error(self):
        return self.loop.last_error


def add_track_loop(mbs, pieces: Sequence[tuple[Any, Sequence[int], str]], *, name: str = "trackLoop",
                   record_interval: float | None = None, graphics: bool | GraphicsOptions = False,
                   cache_size: int = 4, lazy_jacobian: bool = False,
                   check_nodes: bool = True, plane: Any = None) -> tuple[TrackSegmentHandle, list[TrackPieceView]]:
    """Register several track pieces (segment, spans) as ONE ``ObjectGenericODE2``.

    Parameters
    ----------
    mbs : exudyn MainSystem (before ``mbs.Assemble()``)
    pieces : sequence of (piece, wheel nodes, name)
        Each piece has ``n_wheels``, ``solve(q, qdot, dt, jacobian)`` and ``commit(sol)``;
        its ``NodeRigidBody2D`` wheel nodes in the piece's order. Nodes shared by pieces
        (a roadwheel at the end of the ground segment and of a span) are one node.
    name, record_interval, graphics, cache_size, lazy_jacobian, check_nodes, plane : as for
        :func:`add_track_segment` (the recorder records the first piece's track shape and ground
        samples, with the loop's forces on all its nodes; each piece's nodes are checked against
        its own ``q_ref``).

    Returns
    -------
    (loop handle, [one :class:`TrackPieceView` per piece])

    Notes
    -----
    One force and one Jacobian callback per Newton iteration for the whole loop, instead of
    one pair per piece: on the M1A1 (six pieces) this is what the Python side costs most.
    """
    from exudyn_twt.element.loop import TrackLoop

    union: list[int] = []
    for _, nodes, _ in pieces:
        for nd in nodes:
            if int(nd) not in union:
                union.append(int(nd))
    loop = TrackLoop([(p, [union.index(int(nd)) for nd in nodes], nm) for p, nodes, nm in pieces], name=name)
    handle = add_track_segment(mbs, loop, union, record_interval=record_interval, name=name, graphics=graphics,
                               cache_size=cache_size, lazy_jacobian=lazy_jacobian, check_nodes=check_nodes,
                               plane=plane, _caller="add_track_loop")
    return handle, [TrackPieceView(handle, i, nm) for i, (_, _, nm) in enumerate(pieces)]


def _keyword_names(fn: Callable, leave_out: set[str]) -> list[str]:
    return [k for k, par in inspect.signature(fn).parameters.items()
            if par.kind in (par.KEYWORD_ONLY, par.POSITIONAL_OR_KEYWORD) and k not in leave_out
            and not k.startswith("_")]


def add_ground_track(mbs, wheel_nodes: Sequence[int], *, wheels: Any, track: Any, soil: Any = "LETE sand",
                     terrain: Any = None, pretension: float = 0.0, elements: int = 20,
                     couple_end_rotations: bool = False, name: str | None = None,
                     **options: Any) -> TrackSegmentHandle:
    """Build a ground track segment over ``wheel_nodes`` and register it: the common case in one call.

    The segment's reference wheel states ``q_ref`` are the nodes' start states (reference +
    initial coordinates: X, Z, phi), so the unstretched length is that of the model as built
    (with ``pretension``).

    Parameters
    ----------
    mbs : exudyn MainSystem (before ``mbs.Assemble()``)
    wheel_nodes : the wheels' ``NodeRigidBody2D`` node numbers from A (rear) to B (front), X
        increasing at the start (else ValueError naming the nodes); with ``plane=`` (one
        track side of a 3D model, see :func:`add_track_segment`) their ``NodeRigidBodyEP``
        nodes, X along the hull's heading
    wheels : Wheel or sequence of Wheel
        The wheels' radius [m] and contact stiffness [N/m]: one Wheel for all, or one per node.
    track : Track
        Track properties (EA, mass per length, width; ``pitch`` for a multi-pitch track).
    soil : str, soil law or None
        A shipped soil's name (``exudyn_twt.terramechanics.soils.names()``), a soil object
        (``soils.get("LETE sand").scaled(kphi=0.5)``, a ``BekkerSoil``) or None (no ground
        contact). Default ``"LETE sand"`` (the paper's soil).
    terrain : Terrain or None
        The ground profile; default flat at Z = 0 (``Terrain.flat()``).
    pretension : float
        Track tension at the start state [N] (the unstretched length is chord / (1 +
        pretension / EA)).
    elements : int
        Band elements (a pitch track meshes by pitch).
    couple_end_rotations : bool
        True: add a ``CoordinateConstraint`` that turns the end wheels together at equal rim
        speed (phi_A r_A = phi_B r_B), as the return run of a closed track would; the
        segment's end tensions then hold each other, and a drive torque on one wheel drives
        the track. Its object number is ``handle.end_rotation_constraint``. False (default):
        the model must hold the end wheels' rotations itself (else the element warns at the
        first step).
    name : str, optional
        Name of the segment and of its Exudyn object (default ``trackSegment<k>``).
    **options
        Further keyword arguments of :class:`exudyn_twt.element.segment.TrackSegment` (``gravity``,
        ``inertia``, ``adaptive``, ``length``, ``soil_memory``, ``tolerance``, ...) and of
        :func:`add_track_segment` (``record_interval``, ``graphics``, ``jacobian``,
        ``lazy_jacobian``, ``reject_unsolved``, ...); another name raises TypeError.

    Returns
    -------
    TrackSegmentHandle
        As :func:`add_track_segment`; ``AddTrackSensors`` and ``AddTrackReplay`` take it.

    Examples
    --------
    >>> track_elem = add_ground_track(mbs, wheel_nodes, wheels=twt.Wheel(0.3, 2e8),
    ...                               track=twt.Track(EA=2e7, mass_per_length=50.0, width=0.5),
    ...                               pretension=1e4, couple_end_rotations=True)
    """
    from exudyn.itemInterface import CoordinateConstraint, MarkerNodeCoordinate

    from exudyn_twt.adapter.model_checks import node_start
    from exudyn_twt.element.segment import TrackSegment
    from exudyn_twt.terramechanics.terrain import Terrain
    from exudyn_twt.element.track import Wheel

    fixed = {"wheels", "track", "q_ref", "soil", "terrain", "elements", "pretension", "name"}
    segment_keys = _keyword_names(TrackSegment.__init__, fixed | {"self"})
    register_keys = _keyword_names(add_track_segment, {"mbs", "segment", "wheel_nodes", "name"})
    unknown = sorted(set(options) - set(segment_keys) - set(register_keys))
    if unknown:
        raise TypeError(f"add_ground_track: unknown option(s) {', '.join(map(repr, unknown))}; TrackSegment "
                        f"options: {', '.join(segment_keys)}; add_track_segment options: {', '.join(register_keys)}")
    nodes = [int(n) for n in wheel_nodes]
    if len(nodes) < 2:
        raise ValueError(f"add_ground_track: a ground track needs at least 2 wheel nodes, got {len(nodes)}")
    if len(set(nodes)) != len(nodes):
        raise ValueError(f"add_ground_track: wheel_nodes must be distinct, got {nodes}")
    plane = options.get("plane")
    if plane is None:
        _check_nodes(mbs, nodes)
        q_ref = np.array([node_start(mbs, n) for n in nodes])
    else:
        from exudyn_twt.adapter import three_d
        three_d.check_plane(mbs, plane, nodes, "add_ground_track")
        if couple_end_rotations:
            raise ValueError("add_ground_track: couple_end_rotations=True couples NodeRigidBody2D rotation "
                             "coordinates; on 3D bodies (plane=...) hold the end wheels' rotations with joints, "
                             "drives or a TorsionalSpringDamper")
        q_ref = three_d.planar_start(mbs, nodes, plane)
    for i in range(len(nodes) - 1):
        if not q_ref[i + 1, 0] > q_ref[i, 0]:
            raise ValueError(f"add_ground_track: wheel_nodes must be ordered A to B, X increasing: wheel_nodes[{i + 1}] "
                             f"= node {nodes[i + 1]} starts at X = {q_ref[i + 1, 0]:.6g} m, not after wheel_nodes[{i}] "
                             f"= node {nodes[i]} at X = {q_ref[i, 0]:.6g} m")
    if isinstance(wheels, Wheel):
        wheels = [wheels] * len(nodes)
    wheels = list(wheels)
    if len(wheels) != len(nodes):
        raise ValueError(f"add_ground_track: {len(wheels)} wheels for {len(nodes)} wheel nodes (give one Wheel for "
                         "all or one per node)")
    seg_kw = {k: v for k, v in options.items() if k in segment_keys}
    reg_kw = {k: v for k, v in options.items() if k not in segment_keys}
    if name is not None:
        seg_kw["name"] = reg_kw["name"] = str(name)
    segment = TrackSegment(wheels, track, q_ref, soil=soil, terrain=Terrain.flat() if terrain is None else terrain,
                           elements=elements, pretension=pretension, **seg_kw)
    coupling = None
    if couple_end_rotations:
        m_a, m_b = (mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n, coordinate=2)) for n in (nodes[0], nodes[-1]))
        # Exudyn: q_m0 = factor1 * q_m1 (displacements from the reference)
        coupling = mbs.AddObject(CoordinateConstraint(markerNumbers=[m_a, m_b],
                                                      factor1=float(segment.radii[-1] / segment.radii[0])))
    handle = add_track_segment(mbs, segment, nodes, _caller="add_ground_track", **reg_kw)
    handle.end_rotation_constraint = coupling
    return handle


# Exudyn sensors and the SolutionViewer replay of the element (exudyn_twt.adapter.sensors), here
# too so that one import gives the whole adapter; that module does not import this one
from exudyn_twt.adapter.sensors import AddTrackReplay, AddTrackSensors, TrackReplay  # noqa: E402

__all__ += ["AddTrackSensors", "AddTrackReplay", "TrackReplay"]
