"""Seeded robustness campaign of `TrackSegment.solve` (issue 7, robustness part).

Generates wheel states of five kinds, each state from its own fixed seed, solves the
track segment there through the public API only and classifies every solve:

``slack``
    cold solve of a segment built at a resting reference with some pretension, at wheels
    moved closer together so that the A-B span is shortened by a random 0-10 %;
``lifted``
    cold solve with one wheel lifted 2-40 cm above its resting position (the segment is
    built at the lifted state, so an end wheel's lift does not stretch the track);
``slip``
    three solve + commit steps (dt = 1 or 2 ms) from a cold start, the wheels rolling at
    1-10 m/s (either direction) with -100 % (locked) .. +100 % (spinning in place) slip;
``deep``
    cold solve with every wheel pressed 5-25 cm into the soil;
``rolling``
    a mild rolling trajectory: a static settle, then 50-200 solve + commit steps of 1 or
    2 ms at 1-10 m/s with -5 .. +10 % slip over flat, trapezoid or rough terrain (the
    wheels follow the smoothed profile with a small bounce); a failed step is not
    committed and the trajectory goes on.

Variants (cycled in a seeded order, so every variant gets count / 32 states): mesh band 20,
band 150, pitch 0.19 m adaptive, pitch 0.19 m fixed (``adaptive=False``); 2, 3, 5 or 7
wheels (radius 0.3175 m, contact stiffness 2e8 .. 1e9 N/m^2, spacing 0.7 .. 0.8 m); soil
LETE sand or heavy clay. Track EA 2e7 .. 8e7 N, 110 kg/m, width 1.27 m. Static kinds stand
on flat, trapezoid or rough terrain as well.

Each solve is one of: ``ok`` (returned, finite, force balance holds), ``track_error``
(`TrackSolveError`, or ``converged = False`` with ``on_failure='return'``), ``garbage``
(a returned solution with a non-finite output or with the global balance
``sum forces[:, :2] = ground_force + weight_force`` violated by more than 1e-6 of the
largest force) and ``other`` (any other exception: a bug; the first few are printed with
their state and a replay command).
A converged solve with an element heading more than 90 degrees off the A-B chord
(`max_heading`: the track runs backwards somewhere) is also counted as ``fold``: balanced
and finite, but not a shape a tensioned track takes.

New keyword options of `Track` and `TrackSegment` go through ``--track-option key=value``
and ``--segment-option key=value`` (repeatable; values are Python literals, else strings),
so the same campaign measures a new solver, e.g.::

    python3 benchmarks/robustness_campaign.py --track-option bending_stiffness=300 \\
        --segment-option inertia=True

Track inertia (``inertia=True``) adds the track's inertial force to the global balance; the
solution does not expose it today, so either name its attribute with ``--balance-extra ATTR``
or check the balance of static solves only (``--balance-static-only``).

Run: ``python3 benchmarks/robustness_campaign.py [--seed N] [--count N] [--kinds slack,...]
[--quick] [--json PATH]``; 256 states per kind by default (2-4 min on one core, most of it in
the rolling trajectories), ``--quick`` 96 (about a minute); ``--replay slack:17`` re-runs one
state verbosely (``make_state(kind, seed, index)`` rebuilds it in Python). Filters
``--meshes``, ``--wheels``, ``--soils`` keep the states of the selected variants (a state's
variant and parameters depend only on kind, seed and index). Exit status 1 if any solve
returned garbage or raised anything but `TrackSolveError`.
"""
from __future__ import annotations

import argparse
import ast
import json
import math
import sys
import time
import traceback
from pathlib import Path
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import exudyn_twt as twt
from exudyn_twt.support.errors import caused_by_interrupt
from exudyn_twt.terramechanics import soils
from exudyn_twt.terramechanics.terrain import Terrain

KINDS = ("slack", "lifted", "slip", "deep", "rolling")
_KIND_ID = {k: i + 1 for i, k in enumerate(KINDS)}
MESHES = {                       # label: (pitch, elements, adaptive); pitch tracks mesh by pitch
    "band20": (None, 20, True),
    "band150": (None, 150, True),
    "pitch-adaptive": (0.19, 20, True),
    "pitch-fixed": (0.19, 20, False),
}
WHEEL_COUNTS = (2, 3, 5, 7)
SOILS = ("LETE sand", "heavy clay")
VARIANTS = tuple((m, n, s) for m in MESHES for n in WHEEL_COUNTS for s in SOILS)

RADIUS = 0.3175                  # M1A1 roadwheel [m]
MASS_PER_LENGTH = 110.0          # [kg/m]
WIDTH = 1.27                     # [m]
BALANCE_RTOL = 1e-6
OUTCOMES = ("ok", "track_error", "garbage", "other")


# ====================================================================== states
@dataclass
class Step:
    """One solve: wheel states, velocities, step size; commit the solution afterwards?"""

    q: np.ndarray
    qdot: np.ndarray | None = None
    dt: float = 0.0
    commit: bool = False


@dataclass
class State:
    """A reproducible campaign state: ``make_state(kind, seed, index)`` rebuilds it."""

    kind: str
    seed: int
    index: int
    mesh: str
    n_wheels: int
    soil: str
    terrain: tuple                 # ("flat", h) | ("trapezoid", start, height, ramp, top) | ("points", x, z)
    EA: float
    contact_stiffness: float
    pretension: float
    q_ref: np.ndarray
    steps: list[Step]
    info: dict = field(default_factory=dict)   # kind-specific parameters (slack fraction, lift, slip ...)

    @property
    def variant(self) -> tuple[str, int, str]:
        return (self.mesh, self.n_wheels, self.soil)

    def describe(self) -> str:
        t = self.terrain if self.terrain[0] != "points" else ("points", f"{len(self.terrain[1])} points")
        info = ", ".join(f"{k}={_fmt(v)}" for k, v in self.info.items())
        return (f"{self.kind}:{self.index} (seed {self.seed}): {self.mesh}, {self.n_wheels} wheels, {self.soil}, "
                f"terrain {t}, EA {self.EA:.3g} N, k_w {self.contact_stiffness:.3g} N/m^2, "
                f"pretension {self.pretension:.4g} N, {len(self.steps)} solve(s); {info}\n"
                f"    q_ref = {np.array2string(self.q_ref, precision=5, separator=', ')}\n"
                f"    q     = {np.array2string(self.steps[0].q, precision=5, separator=', ')}")


def _fmt(v: Any) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def make_terrain(spec: tuple) -> Terrain:
    if spec[0] == "flat":
        return Terrain.flat(spec[1])
    if spec[0] == "trapezoid":
        return Terrain.trapezoid(*spec[1:])
    if spec[0] == "points":
        return Terrain.from_points(spec[1], spec[2])
    raise ValueError(f"unknown terrain spec {spec!r}")


def _random_terrain(rng: np.random.Generator, x0: float, x1: float, choices=("flat", "trapezoid", "rough")) -> tuple:
    """A terrain spec covering [x0, x1] (the wheels' range, with travel)."""
    kind = choices[int(rng.integers(len(choices)))]
    if kind == "flat":
        return ("flat", 0.0)
    if kind == "trapezoid":
        height = float(rng.uniform(-0.06, 0.08))
        return ("trapezoid", float(rng.uniform(x0 - 0.5, x1 - 0.3)), height,
                float(rng.uniform(0.3, 1.0)), float(rng.uniform(0.0, 1.2)))
    h = float(rng.uniform(0.08, 0.2))
    x = np.arange(x0 - 2.0, x1 + 2.0 + h, h)
    amp = float(rng.uniform(0.003, 0.015))
    z = np.convolve(rng.normal(0.0, amp, x.size + 2), np.ones(3) / 3.0 * math.sqrt(3.0), mode="valid")
    return ("points", [round(float(v), 6) for v in x], [round(float(v), 6) for v in z])


def _smoothed_height(terrain: Terrain, X: np.ndarray) -> np.ndarray:
    """Mean terrain height over +-0.2 m about each X (where a wheel of r = 0.32 m rests)."""
    off = np.linspace(-0.2, 0.2, 9)
    return np.asarray(terrain.height(np.asarray(X)[..., None] + off)).mean(axis=-1)


def _variant(kind: str, seed: int, index: int) -> tuple[str, int, str]:
    order = np.random.default_rng([seed, _KIND_ID[kind], 999_999]).permutation(len(VARIANTS))
    return VARIANTS[int(order[index % len(VARIANTS)])]


def _resting(rng, n, spacing_range, terrain_choices=("flat", "trapezoid", "rough"), sink=(0.0, 0.05), travel=0.0):
    """Wheel centres at random spacing, bottoms 0..5 cm into the (smoothed) terrain surface."""
    x = np.concatenate([[0.0], np.cumsum(rng.uniform(*spacing_range, n - 1))])
    spec = _random_terrain(rng, x[0], x[-1] + travel, terrain_choices)
    sinkage = rng.uniform(*sink, n)
    z = _smoothed_height(make_terrain(spec), x) + RADIUS - sinkage
    return x, z, sinkage, spec


def make_state(kind: str, seed: int, index: int) -> State:
    """The campaign state ``index`` of ``kind`` for ``seed`` (independent of filters and counts)."""
    if kind not in _KIND_ID:
        raise ValueError(f"unknown kind {kind!r}; kinds are {', '.join(KINDS)}")
    mesh, n, soil = _variant(kind, seed, index)
    rng = np.random.default_rng([seed, _KIND_ID[kind], index])
    EA = float(math.exp(rng.uniform(math.log(2e7), math.log(8e7))))
    kw = float(math.exp(rng.uniform(math.log(2e8), math.log(1e9))))
    info: dict = {}
    if kind == "slack":
        # spacing >= 0.73 m: shortened by 10 % the wheels still do not overlap (2 r = 0.635 m)
        x, _, sinkage, spec = _resting(rng, n, (0.73, 0.8))
        terrain = make_terrain(spec)
        pretension = float(rng.uniform(1e3, 3e4))
        q_ref = np.column_stack([x, _smoothed_height(terrain, x) + RADIUS - sinkage, np.zeros(n)])
        frac = float(rng.uniform(0.0, 0.1))
        xc = 0.5 * (x[0] + x[-1])
        xs = xc + (x - xc) * (1.0 - frac)
        q = np.column_stack([xs, _smoothed_height(terrain, xs) + RADIUS - sinkage, np.zeros(n)])
        L = float(np.hypot(*(q_ref[-1, :2] - q_ref[0, :2]))) / (1.0 + pretension / EA)
        chord = float(np.hypot(*(q[-1, :2] - q[0, :2])))
        info = {"shortening": frac, "excess_length": L / chord - 1.0}
        steps = [Step(q)]
    elif kind == "lifted":
        x, z, _, spec = _resting(rng, n, (0.7, 0.8))
        pretension = float(rng.uniform(1e3, 3e4))
        k = int(rng.integers(n))
        lift = float(rng.uniform(0.02, 0.4))
        z[k] += lift
        q_ref = np.column_stack([x, z, np.zeros(n)])
        info = {"wheel": k, "lift": lift}
        steps = [Step(q_ref.copy())]
    elif kind == "deep":
        x = np.concatenate([[0.0], np.cumsum(rng.uniform(0.7, 0.8, n - 1))])
        spec = _random_terrain(rng, x[0], x[-1])
        depth = rng.uniform(0.05, 0.25, n)
        pretension = float(rng.uniform(1e3, 5e4))
        q_ref = np.column_stack([x, _smoothed_height(make_terrain(spec), x) + RADIUS - depth, np.zeros(n)])
        info = {"depth_min": float(depth.min()), "depth_max": float(depth.max())}
        steps = [Step(q_ref.copy())]
    elif kind == "slip":
        x, z, _, spec = _resting(rng, n, (0.7, 0.8), sink=(0.0, 0.06), travel=0.1)
        pretension = float(rng.uniform(5e3, 5e4))
        slip = float(rng.uniform(-1.0, 1.0))
        speed = float(rng.uniform(1.0, 10.0))
        direction = 1.0 if rng.random() < 0.7 else -1.0
        # Wong: driving slip i = 1 - v / (r w) (1: spinning in place), skid 1 - r w / v (1: locked)
        v, rim = (speed * (1.0 - slip), speed) if slip >= 0.0 else (speed, speed * (1.0 + slip))
        dt = float(rng.choice([1e-3, 2e-3]))
        qdot = np.zeros((n, 3))
        qdot[:, 0] = direction * v
        qdot[:, 1] = rng.normal(0.0, 0.05, n)
        qdot[:, 2] = -direction * rim / RADIUS
        q_ref = np.column_stack([x, z, np.zeros(n)])
        steps = [Step(q_ref + qdot * dt * (i + 1), qdot.copy(), dt, commit=True) for i in range(3)]
        info = {"slip": slip, "v": direction * v, "rim_speed": direction * rim, "dt": dt}
    else:   # rolling
        speed = float(rng.uniform(1.0, 10.0))
        dt = float(rng.choice([1e-3, 2e-3]))
        nsteps = int(rng.integers(50, 201))
        travel = speed * dt * nsteps
        x, _, sinkage, spec = _resting(rng, n, (0.7, 0.8), sink=(0.01, 0.04), travel=travel)
        if spec[0] == "trapezoid":      # a bump the wheels reach during the run
            spec = ("trapezoid", float(x[-1] + rng.uniform(-0.5, 0.6) * travel),) + spec[2:]
        terrain = make_terrain(spec)
        pretension = float(rng.uniform(1e4, 5e4))
        slip = float(rng.uniform(-0.05, 0.1))
        omega = -speed / (RADIUS * (1.0 - slip))
        bounce, freq, phase = float(rng.uniform(0.0, 0.01)), float(rng.uniform(1.0, 3.0)), float(rng.uniform(0, 2 * math.pi))

        def q_at(t: float) -> np.ndarray:
            X = x + speed * t
            Z = _smoothed_height(terrain, X) + RADIUS - sinkage + bounce * math.sin(2 * math.pi * freq * t + phase)
            return np.column_stack([X, Z, np.full(n, omega * t)])

        q_ref = q_at(0.0)
        steps = [Step(q_ref.copy(), commit=True)]
        for i in range(1, nsteps + 1):
            t = i * dt
            qdot = (q_at(t + 0.5 * dt) - q_at(t - 0.5 * dt)) / dt
            steps.append(Step(q_at(t), qdot, dt, commit=True))
        info = {"speed": speed, "slip": slip, "dt": dt, "steps": nsteps, "bounce": bounce}
    return State(kind=kind, seed=seed, index=index, mesh=mesh, n_wheels=n, soil=soil, terrain=spec, EA=EA,
                 contact_stiffness=kw, pretension=pretension, q_ref=q_ref, steps=steps, info=info)


def build_segment(state: State, track_options: dict | None = None, segment_options: dict | None = None):
    """The `TrackSegment` of ``state`` (public API only)."""
    pitch, elements, adaptive = MESHES[state.mesh]
    track = twt.Track(EA=state.EA, mass_per_length=MASS_PER_LENGTH, width=WIDTH, pitch=pitch,
                      **(track_options or {}))
    wheels = [twt.Wheel(radius=RADIUS, contact_stiffness=state.contact_stiffness) for _ in range(state.n_wheels)]
    kwargs = dict(soil=soils.get(state.soil), terrain=make_terrain(state.terrain), elements=elements,
                  adaptive=adaptive, pretension=state.pretension)
    kwargs.update(segment_options or {})
    return twt.TrackSegment(wheels, track, state.q_ref, **kwargs)


# ====================================================================== checks
def check_solution(sol, balance_extra: tuple[str, ...] = (), check_balance: bool = True) -> tuple[str, float, str]:
    """('ok' | 'garbage', relative balance error, reason) of a returned solution.

    ``balance_extra``: names of solution attributes (2-vectors, e.g. a future inertial force
    of the track) added to ground + weight; ``check_balance=False`` checks finiteness only.
    """
    arrays = {"forces": sol.forces, "jacobian": sol.jacobian, "damping": sol.damping, "nodes": sol.nodes,
              "s": sol.s, "tension": sol.tension, "ground_force": sol.ground_force,
              "weight_force": sol.weight_force, "length": sol.length, "residual": sol.residual}
    g = sol.ground
    for name in ("x", "z", "sinkage", "pressure", "shear", "shear_displacement", "weight"):
        arrays["ground." + name] = getattr(g, name)
    for name in balance_extra:
        arrays[name] = getattr(sol, name)
    for name, a in arrays.items():
        a = np.asarray(a, dtype=float)
        if not np.all(np.isfinite(a)):
            return "garbage", math.nan, f"non-finite {name}"
    total = np.asarray(sol.forces, float)[:, :2].sum(axis=0)
    expected = np.asarray(sol.ground_force, float) + np.asarray(sol.weight_force, float)
    for name in balance_extra:
        expected = expected + np.asarray(getattr(sol, name), float)
    scale = max(float(np.abs(sol.forces[:, :2]).max()), float(np.abs(sol.ground_force).max()),
                float(np.abs(sol.weight_force).max()), 1e-300)
    err = float(np.abs(total - expected).max()) / scale
    if check_balance and not err <= BALANCE_RTOL:
        return "garbage", err, f"unbalanced: sum of wheel forces {total} vs ground + weight {expected} (rel {err:.2e})"
    return "ok", err, ""


def max_heading(nodes) -> float:
    """The largest angle [rad] between an element of a solution's node chain and the chord from
    its first to its last node (0: along the chord, pi: pointing back). Above pi/2 the track
    runs backwards somewhere, a fold (for example a curl inside a wheel's penalty contact):
    not a shape a tensioned track takes, so the campaign counts those solves (``fold``) apart
    from the garbage checks."""
    Y = np.asarray(nodes, float)
    chord = Y[-1] - Y[0]
    e = np.diff(Y, axis=0)
    cross = chord[0] * e[:, 1] - chord[1] * e[:, 0]
    dot = e @ chord
    return float(np.max(np.abs(np.arctan2(cross, dot)))) if e.size else 0.0


@dataclass
class SolveRecord:
    kind: str
    index: int
    step: int
    mesh: str
    n_wheels: int
    soil: str
    terrain: str
    outcome: str
    iterations: int
    seconds: float
    balance: float = math.nan
    min_strain: float = math.nan
    max_heading: float = math.nan
    message: str = ""


def run_state(state: State, track_options=None, segment_options=None, balance_extra=(),
              on_other=None, balance_static_only=False) -> list[SolveRecord]:
    """Solve every step of ``state``; a solve that raises or returns garbage is not committed."""
    records: list[SolveRecord] = []
    base = dict(kind=state.kind, index=state.index, mesh=state.mesh, n_wheels=state.n_wheels, soil=state.soil,
                terrain="rough" if state.terrain[0] == "points" else state.terrain[0])
    try:
        seg = build_segment(state, track_options, segment_options)
    except Exception as exc:        # a valid state must build: a bug
        if caused_by_interrupt(exc):
            raise KeyboardInterrupt from exc
        rec = SolveRecord(step=-1, outcome="other", iterations=0, seconds=0.0,
                          message=f"building the segment: {type(exc).__name__}: {exc}", **base)
        if on_other:
            on_other(state, -1, exc)
        return [rec] + [SolveRecord(step=i, outcome="other", iterations=0, seconds=0.0, message="not built", **base)
                        for i in range(len(state.steps))]
    for i, st in enumerate(state.steps):
        t0 = time.perf_counter()
        try:
            sol = seg.solve(st.q, st.qdot, st.dt)
        except twt.TrackSolveError as exc:
            records.append(SolveRecord(step=i, outcome="track_error", iterations=int(getattr(exc, "iterations", 0)),
                                       seconds=time.perf_counter() - t0, message=str(exc), **base))
            continue
        except Exception as exc:
            if caused_by_interrupt(exc):     # Ctrl-C inside a compiled kernel can come as a SystemError
                raise KeyboardInterrupt from exc
            records.append(SolveRecord(step=i, outcome="other", iterations=0, seconds=time.perf_counter() - t0,
                                       message=f"{type(exc).__name__}: {exc}", **base))
            if on_other:
                on_other(state, i, exc)
            continue
        dt_solve = time.perf_counter() - t0
        if not bool(sol.converged):          # on_failure='return': an honest failure, not checked
            records.append(SolveRecord(step=i, outcome="track_error", iterations=int(sol.iterations),
                                       seconds=dt_solve, message=f"converged = False (residual {sol.residual:.3e})",
                                       **base))
            continue
        try:
            outcome, err, why = check_solution(sol, balance_extra, not (balance_static_only and st.dt > 0.0))
        except Exception as exc:    # an output missing or of the wrong shape
            outcome, err, why = "garbage", math.nan, f"checking the solution: {type(exc).__name__}: {exc}"
        try:
            strain = float(np.min(sol.tension)) / state.EA if np.size(sol.tension) else math.nan
        except Exception:
            strain = math.nan
        try:
            heading = max_heading(sol.nodes)
        except Exception:
            heading = math.nan
        rec = SolveRecord(step=i, outcome=outcome, iterations=int(sol.iterations), seconds=dt_solve, balance=err,
                          min_strain=strain, max_heading=heading, message=why, **base)
        records.append(rec)
        if outcome == "ok" and st.commit:
            try:
                seg.commit(sol)
            except Exception as exc:
                rec.outcome, rec.message = "other", f"commit: {type(exc).__name__}: {exc}"
                if on_other:
                    on_other(state, i, exc)
    return records


def states_for(kind: str, seed: int, count: int, variants=None, start: int = 0):
    """The first ``count`` states of ``kind`` whose variant is in ``variants`` (all if None)."""
    found, index = 0, start
    while found < count:
        if variants is None or _variant(kind, seed, index) in variants:
            yield make_state(kind, seed, index)
            found += 1
        index += 1
        if index - start > 1000 * (count + 1) and found == 0:
            raise ValueError("no variant selected")


def run_kind(kind: str, seed: int, count: int, variants=None, track_options=None, segment_options=None,
             balance_extra=(), on_other=None, progress=None, balance_static_only=False,
             sink: list | None = None) -> list[SolveRecord]:
    """The records of ``count`` states of ``kind``; appended to ``sink`` state by state if given
    (so that an interrupted campaign keeps the states it finished)."""
    out: list[SolveRecord] = [] if sink is None else sink
    for state in states_for(kind, seed, count, variants):
        out.extend(run_state(state, track_options, segment_options, balance_extra, on_other, balance_static_only))
        if progress:
            progress(state)
    return out


# ====================================================================== summary
def summarise(records: list[SolveRecord]) -> dict:
    n = len(records)
    counts = {o: sum(r.outcome == o for r in records) for o in OUTCOMES}
    it = np.array([r.iterations for r in records if r.outcome == "ok"], float)
    states = {(r.kind, r.index) for r in records}
    bad_states = {(r.kind, r.index) for r in records if r.outcome != "ok"}
    strains = [r.min_strain for r in records if r.outcome == "ok" and math.isfinite(r.min_strain)]
    balance = [r.balance for r in records if r.outcome == "ok" and math.isfinite(r.balance)]
    headings = [r.max_heading for r in records if r.outcome == "ok" and math.isfinite(r.max_heading)]
    # failure streaks: a failed solve whose predecessor in its state succeeded (or that is the first)
    streaks = sum(1 for a, b in zip([None] + records[:-1], records)
                  if b.outcome != "ok" and (a is None or (a.kind, a.index) != (b.kind, b.index) or a.outcome == "ok"))
    return {
        "states": len(states), "solves": n, "converged": counts["ok"],
        "rate": counts["ok"] / n if n else math.nan,
        "track_errors": counts["track_error"], "garbage": counts["garbage"], "other": counts["other"],
        "states_with_failure": len(bad_states), "failure_streaks": streaks,
        "iterations_median": float(np.median(it)) if it.size else math.nan,
        "iterations_p95": float(np.percentile(it, 95)) if it.size else math.nan,
        "min_strain": float(min(strains)) if strains else math.nan,
        "max_balance_error": float(max(balance)) if balance else math.nan,
        "max_heading": float(max(headings)) if headings else math.nan,
        "folds": sum(h > 0.5 * math.pi for h in headings),
        "seconds": float(sum(r.seconds for r in records)),
    }


def group_rows(records: list[SolveRecord], kind: str) -> list[tuple[str, dict]]:
    mine = [r for r in records if r.kind == kind]
    rows = [("all", summarise(mine))]
    for label, key, values in (("", "mesh", list(MESHES)), ("wheels ", "n_wheels", list(WHEEL_COUNTS)),
                               ("", "soil", list(SOILS)), ("terrain ", "terrain", ["flat", "trapezoid", "rough"])):
        for v in values:
            sub = [r for r in mine if getattr(r, key) == v]
            if sub:
                rows.append((f"{label}{v}", summarise(sub)))
    return rows


def table(records: list[SolveRecord], kinds) -> str:
    head = (f"{'kind':<8}{'group':<19}{'states':>7}{'solves':>7}{'conv %':>8}{'TSE':>6}{'streak':>7}{'garb':>5}"
            f"{'other':>6}{'it med':>7}{'it p95':>7}{'min eps':>9}{'bal max':>9}{'head':>6}{'fold':>5}{'wall s':>8}")
    lines = [head, "-" * len(head)]
    for kind in kinds:
        for label, s in group_rows(records, kind):
            if not s["solves"]:
                continue
            lines.append(f"{kind if label == 'all' else '':<8}{label:<19}{s['states']:>7}{s['solves']:>7}"
                         f"{100 * s['rate']:>8.1f}{s['track_errors']:>6}{s['failure_streaks']:>7}{s['garbage']:>5}"
                         f"{s['other']:>6}{s['iterations_median']:>7.0f}{s['iterations_p95']:>7.0f}"
                         f"{s['min_strain']:>9.1e}{s['max_balance_error']:>9.1e}{math.degrees(s['max_heading']):>6.0f}"
                         f"{s['folds']:>5}{s['seconds']:>8.1f}")
        lines.append("")
    return "\n".join(lines)


# ====================================================================== CLI
def _option(text: str) -> tuple[str, Any]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected key=value, got {text!r}")
    key, value = text.split("=", 1)
    try:
        return key.strip(), ast.literal_eval(value)
    except (ValueError, SyntaxError):
        return key.strip(), value


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--count", type=int, default=None,
                    help="states per kind (default 256; --quick 96); rolling: trajectories")
    ap.add_argument("--kinds", default=",".join(KINDS), help=f"comma-separated subset of {','.join(KINDS)}")
    ap.add_argument("--quick", action="store_true", help="96 states per kind (about a minute)")
    ap.add_argument("--meshes", default=",".join(MESHES), help="comma-separated subset of the meshes")
    ap.add_argument("--wheels", default=",".join(map(str, WHEEL_COUNTS)), help="comma-separated wheel counts")
    ap.add_argument("--soils", default=",".join(SOILS), help="comma-separated soil names")
    ap.add_argument("--track-option", action="append", type=_option, default=[], metavar="KEY=VALUE",
                    help="extra keyword of Track(...) (repeatable)")
    ap.add_argument("--segment-option", action="append", type=_option, default=[], metavar="KEY=VALUE",
                    help="extra keyword of TrackSegment(...) (repeatable)")
    ap.add_argument("--balance-extra", action="append", default=[], metavar="ATTR",
                    help="solution attribute (2-vector) added to ground + weight in the balance check")
    ap.add_argument("--balance-static-only", action="store_true",
                    help="check the force balance only for static solves (dt = 0), e.g. with track inertia "
                         "whose inertial force the solution does not expose")
    ap.add_argument("--show-other", type=int, default=5, help="print the first N non-TrackSolveError exceptions")
    ap.add_argument("--show-garbage", type=int, default=5, help="print the first N garbage results")
    ap.add_argument("--replay", metavar="KIND:INDEX", help="run one state verbosely and exit")
    ap.add_argument("--json", metavar="PATH", help="write the summary (and the failures) as JSON")
    ap.add_argument("--overwrite", action="store_true", help="replace an existing --json file")
    args = ap.parse_args(argv)
    track_options = dict(args.track_option)
    segment_options = dict(args.segment_option)
    balance_extra = tuple(args.balance_extra)
    if not balance_extra and (segment_options.get("inertia") or track_options.get("inertia")):
        # the track's inertial force is not part of the solution: dynamic solves cannot balance
        args.balance_static_only = True
        print("note: inertia on and no --balance-extra: force balance checked for static solves only")

    if args.replay:
        kind, index = args.replay.split(":")
        state = make_state(kind, args.seed, int(index))
        print(state.describe())
        for r in run_state(state, track_options, segment_options, balance_extra,
                           on_other=lambda s, i, e: traceback.print_exception(e),
                           balance_static_only=args.balance_static_only):
            print(f"  step {r.step}: {r.outcome}, {r.iterations} it, {1e3 * r.seconds:.1f} ms"
                  f"{', ' + r.message if r.message else ''}")
        return 0

    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
    for k in kinds:
        if k not in KINDS:
            ap.error(f"unknown kind {k!r}; kinds are {', '.join(KINDS)}")
    count = args.count if args.count is not None else (96 if args.quick else 256)
    if count < 1:
        ap.error(f"--count must be >= 1, got {count}")
    if args.json and Path(args.json).exists() and not args.overwrite:
        ap.error(f"--json {args.json} exists; choose another path or pass --overwrite")
    meshes = [m.strip() for m in args.meshes.split(",")]
    try:
        wheels = [int(w) for w in args.wheels.split(",")]
    except ValueError:
        ap.error(f"--wheels must be comma-separated wheel counts, got {args.wheels!r}")
    soil_sel = [s.strip().lower() for s in args.soils.split(",")]
    variants = {v for v in VARIANTS if v[0] in meshes and v[1] in wheels and v[2].lower() in soil_sel}
    if not variants:
        ap.error("no variant selected by --meshes/--wheels/--soils")
    variants = None if len(variants) == len(VARIANTS) else variants

    others: list[dict] = []
    garbage: list[dict] = []

    def on_other(state, step, exc):
        if len(others) < args.show_other:
            print(f"\n*** {type(exc).__name__} (not TrackSolveError) at step {step} of {state.describe()}\n"
                  f"    replay: python3 benchmarks/robustness_campaign.py --seed {state.seed} "
                  f"--replay {state.kind}:{state.index}", file=sys.stderr)
            traceback.print_exception(exc, file=sys.stderr)
        others.append({"kind": state.kind, "index": state.index, "step": step,
                       "error": f"{type(exc).__name__}: {exc}"})

    print(f"robustness campaign: seed {args.seed}, {count} states per kind, kinds {','.join(kinds)}"
          + (f", track options {track_options}" if track_options else "")
          + (f", segment options {segment_options}" if segment_options else ""), flush=True)
    records: list[SolveRecord] = []
    wall = {}
    interrupted = False
    for kind in kinds:
        t0 = time.perf_counter()
        recs: list[SolveRecord] = []
        try:
            run_kind(kind, args.seed, count, variants, track_options, segment_options, balance_extra, on_other,
                     balance_static_only=args.balance_static_only, sink=recs)
        except KeyboardInterrupt:
            interrupted = True
        wall[kind] = time.perf_counter() - t0
        for r in recs:
            if r.outcome == "garbage":
                if len(garbage) < args.show_garbage:
                    print(f"\n*** garbage at step {r.step} of {make_state(kind, args.seed, r.index).describe()}\n"
                          f"    {r.message}\n    replay: python3 benchmarks/robustness_campaign.py --seed "
                          f"{args.seed} --replay {kind}:{r.index}", file=sys.stderr)
                garbage.append({"kind": kind, "index": r.index, "step": r.step, "reason": r.message})
        s = summarise(recs)
        print(f"  {kind:<8} {s['solves']:>6} solves, {100 * s['rate']:5.1f} % converged, {s['garbage']} garbage, "
              f"{s['other']} other, {s['folds']} folded, {wall[kind]:.1f} s"
              + (" (interrupted: the states finished so far)" if interrupted else ""), flush=True)
        records.extend(recs)
        if interrupted:
            kinds = kinds[:kinds.index(kind) + 1]
            break
    print()
    print(table(records, kinds))
    print("conv %: solves that returned a finite, balanced solution; TSE: TrackSolveError (or converged=False);\n"
          "streak: runs of consecutive failed solves within a state (rolling: a failed step is not committed, so\n"
          "failures may cascade); garb: non-finite or unbalanced result; other: any other exception (a bug);\n"
          "it: Newton iterations of converged solves; min eps: most compressive element strain T/EA; bal max: largest\n"
          f"relative force-balance error (limit {BALANCE_RTOL:g}); head: largest angle between an element and\n"
          "the A-B chord [deg]; fold: converged solves with an element heading more than 90 deg off the chord\n"
          "(the track runs backwards: a fold, counted apart from garbage); wall s: time spent in solve().")
    print(f"total wall time {sum(wall.values()):.1f} s")
    if args.json:
        out = {"seed": args.seed, "count": count, "kinds": kinds, "interrupted": interrupted, "track_options": repr(track_options),
               "segment_options": repr(segment_options), "wall_seconds": wall,
               "summary": {k: {label: s for label, s in group_rows(records, k)} for k in kinds},
               "by_variant": {}, "other": others, "garbage": garbage,
               "failed_states": sorted({f"{r.kind}:{r.index}" for r in records if r.outcome != "ok"},
                                       key=lambda t: (t.split(":")[0], int(t.split(":")[1])))}
        for k in kinds:
            for v in VARIANTS:
                sub = [r for r in records if r.kind == k and (r.mesh, r.n_wheels, r.soil) == v]
                if sub:
                    out["by_variant"][f"{k}|{v[0]}|{v[1]}|{v[2]}"] = summarise(sub)
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1, default=float)
        print(f"wrote {args.json}")
    if interrupted:
        print("interrupted (Ctrl-C): the table covers the states finished before it")
        return 130
    return 1 if (others or garbage) else 0


if __name__ == "__main__":
    sys.exit(main())
