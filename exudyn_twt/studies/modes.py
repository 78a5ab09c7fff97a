"""Linear modes of an Exudyn model with track super-elements, and of the settled M1A1.

``linear_system(mbs)`` linearises an assembled ``MainSystem`` about its current state at rest:
mass matrix M, stiffness K = -dF/dq, damping C = -dF/dqdot (Exudyn's static solver:
``ComputeMassMatrix``, ``ComputeJacobianODE2RHS``) and the constraint Jacobian. Two terms
that Exudyn's own ``ComputeODE2Eigenvalues`` leaves out are added:

- the constraint forces' geometric stiffness d(C_q^T lambda)/dq (central differences of the
  constraint Jacobian at the current Lagrange multipliers): Exudyn's ODE2 Jacobian does not
  contain it, so a pendulum held by a ``RevoluteJoint2D`` would have no stiffness at all;
- the track elements' shear. In a step the element's shear displacement is
  j = j_committed + v_slip dt (docs/theory.md Sec. 7), so its ``damping`` matrix dF/dqdot is
  exactly proportional to dt (dF/dj dv_slip/dqdot dt): over many steps j follows the rim
  displacement, i.e. the soil's shear acts as a stiffness -dF/dqdot / dt, not as a damper
  (``shear="stiffness"``, the default). ``shear="damping"`` keeps it as the damper the
  integrator's step ``step`` sees (dt-dependent, for comparison); ``"none"`` freezes j.
- the soil's vertical damping (docs/theory.md Sec. 17): the element's pressure
  ``R (z - z_r) / dt`` enters its Jacobian at a step as R/dt; at rest that part is the damper
  ``-(J_T - J_0) T``, taken over a long probe step T = ``_PROBE_STEP`` (where the track's nodes
  condense statically), independent of the integrator's step; the shear's stiffness comes
  from the same probe.

The elements are evaluated with dt = 0 (their static forces and Jacobian) through
:meth:`exudyn_twt.adapter.exudyn.TrackSegmentHandle.fixed_step`; the model's time base and its
initial state are left as they were, so a simulation can continue afterwards.

``modes(system)`` projects onto the constraints' null space and solves the damped (complex,
first-order) eigenproblem; ``vehicle_modes(model)`` names the bodies of a
:class:`~exudyn_twt.vehicles.vehicle_model.VehicleModel` and returns a :class:`ModeTable`;
``settled_vehicle(...)`` builds the vehicle and lets it settle at rest (the state to
linearise about).
"""
from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
import scipy.linalg as sla

import exudyn as exu

__all__ = ["LinearSystem", "Mode", "ModeTable", "linear_system", "modes", "harmonic_response", "vehicle_modes",
           "vehicle_bodies",
           "settled_vehicle", "SHEAR_MODELS"]

SHEAR_MODELS = ("stiffness", "damping", "none")
"""How :func:`linear_system` treats the track elements' shear history (module docstring)."""

_HANDLES_KEY = "exudyn_twt.handles"


@dataclass
class LinearSystem:
    """Linearisation of an Exudyn system at rest (all matrices over the ODE2 coordinates).

    Attributes
    ----------
    mass : (n, n) M [kg, kg m]
    stiffness : (n, n) K = -dF/dq [N/m, N, N m/rad], geometric stiffness of the constraints
        and the track elements' shear included (see :func:`linear_system`)
    damping : (n, n) C = -dF/dqdot [N s/m, N s, N m s/rad]
    constraints : (n, n_AE) constraint Jacobian transposed, C_q^T (Exudyn's layout)
    coordinates : (n,) current ODE2 coordinates (displacements from the reference) [m, rad]
    track_blocks : one (ODE2 indices, K block, C block) per track element: its own part of
        the stiffness and damping (static Jacobian and shear term), -dF/dq and -dF/dqdot of
        the forces it exerts on its wheels
    """

    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    constraints: np.ndarray
    coordinates: np.ndarray
    track_blocks: list = field(default_factory=list)

    @property
    def size(self) -> int:
        return int(self.mass.shape[0])


@dataclass
class Mode:
    """One mode of :func:`modes`.

    Attributes
    ----------
    eigenvalue : complex lambda [1/s] (Im > 0 for an oscillating mode)
    frequency : undamped natural frequency |lambda| / 2 pi [Hz]
    damping_ratio : -Re(lambda) / |lambda| [-]
    shape : (n,) complex displacement shape over the ODE2 coordinates, scaled so that its
        largest component is 1 (real)
    energy : (n,) share of each coordinate in the mode's kinetic energy (sums to 1) [-]
    participation : body name -> share of the kinetic energy [-] (:func:`vehicle_modes`;
        empty from :func:`modes` without body names)
    """

    eigenvalue: complex
    frequency: float
    damping_ratio: float
    shape: np.ndarray
    energy: np.ndarray
    participation: dict = field(default_factory=dict)

    @property
    def damped_frequency(self) -> float:
        """Im(lambda) / 2 pi [Hz]."""
        return float(self.eigenvalue.imag) / (2.0 * math.pi)

    @property
    def quality_factor(self) -> float:
        """Q = 1 / (2 zeta) [-] (inf for an undamped mode)."""
        return math.inf if self.damping_ratio <= 0.0 else 1.0 / (2.0 * self.damping_ratio)

    def dominant(self, share: float = 0.05) -> list[tuple[str, float]]:
        """Bodies with at least ``share`` of the kinetic energy, largest first."""
        return sorted(((b, e) for b, e in self.participation.items() if e >= share), key=lambda be: -be[1])


@dataclass
class ModeTable:
    """Oscillating modes of a linearised system, lowest frequency first.

    ``modes`` (list of :class:`Mode`), ``bodies`` (name -> ODE2 coordinate indices),
    ``decay_rates`` (the non-oscillating eigenvalues -lambda [1/s]: overdamped or
    relaxation motions), ``zero_eigenvalues`` (how many eigenvalues are zero: free
    motions such as the spin of a middle roadwheel, two each), ``shear`` (the shear model
    used).
    """

    modes: list
    bodies: dict
    decay_rates: np.ndarray
    zero_eigenvalues: int
    shear: str = "stiffness"

    def below(self, frequency: float) -> list[Mode]:
        """The modes with a natural frequency below ``frequency`` [Hz]."""
        return [m for m in self.modes if m.frequency < frequency]

    def near(self, frequency: float) -> Mode:
        """The mode whose natural frequency is closest to ``frequency`` [Hz]."""
        if not self.modes:
            raise ValueError("ModeTable.near: the table has no oscillating mode")
        return min(self.modes, key=lambda m: abs(m.frequency - frequency))

    def body_motion(self, mode: Mode, body: str) -> np.ndarray:
        """(3,) share of ``mode``'s kinetic energy in the X, Z and rotation of ``body`` [-]."""
        idx = self.bodies[body]
        return np.array([mode.energy[i] for i in idx])

    def to_markdown(self, max_frequency: float = math.inf, share: float = 0.05) -> str:
        """The table as Markdown: frequency, damping ratio, Q and the bodies with at least
        ``share`` of the kinetic energy (hull: split into X / Z / pitch)."""
        lines = ["| f [Hz] | damping ratio [-] | Q [-] | kinetic energy by body (>= {:.0%}) |".format(share),
                 "|---:|---:|---:|---|"]
        for m in self.below(max_frequency):
            parts = []
            for b, e in m.dominant(share):
                if b == "hull":
                    x, z, p = self.body_motion(m, b)
                    parts.append(f"hull {e:.2f} (X {x:.2f}, Z {z:.2f}, pitch {p:.2f})")
                else:
                    parts.append(f"{b} {e:.2f}")
            q = m.quality_factor
            q_text = "> 1000" if q > 1000.0 else f"{q:.0f}"
            lines.append(f"| {m.frequency:.2f} | {m.damping_ratio:.4f} | {q_text} | {', '.join(parts)} |")
        return "\n".join(lines)


# ---------------------------------------------------------------------------
# linearisation
# ---------------------------------------------------------------------------

def _quiet_settings() -> Any:
    """Static-solver settings that write no file and print nothing."""
    settings = exu.SimulationSettings()
    settings.solution.file.write = False
    settings.staticSolver.verboseMode = 0
    return settings


def _system_jacobians(mbs) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(M, K, C, C_q^T) from Exudyn's static solver at the initial state."""
    solver = exu.MainSolverStatic()
    settings = _quiet_settings()
    solver.InitializeSolver(mbs, settings)
    try:
        n = solver.GetODE2size()
        solver.ComputeMassMatrix(mbs)
        M = np.array(solver.GetSystemMassMatrix(), dtype=float)
        solver.ComputeJacobianODE2RHS(mbs, scalarFactor_ODE2=-1.0, scalarFactor_ODE2_t=0.0, scalarFactor_ODE1=0.0)
        solver.ComputeJacobianAE(mbs, scalarFactor_ODE2=1.0, scalarFactor_ODE2_t=0.0, scalarFactor_ODE1=0.0,
                                 velocityLevel=False)
        jac = np.array(solver.GetSystemJacobian(), dtype=float)
        K, Gt = jac[:n, :n].copy(), jac[:n, n:].copy()
        solver.ComputeJacobianODE2RHS(mbs, scalarFactor_ODE2=0.0, scalarFactor_ODE2_t=-1.0, scalarFactor_ODE1=0.0)
        C = np.array(solver.GetSystemJacobian(), dtype=float)[:n, :n].copy()
    finally:
        solver.FinalizeSolver(mbs, settings)
    return M, K, C, Gt


def _constraint_jacobian(mbs) -> np.ndarray:
    """C_q^T at the initial state (ODE2 rows, AE columns)."""
    solver = exu.MainSolverStatic()
    settings = _quiet_settings()
    solver.InitializeSolver(mbs, settings)
    try:
        n = solver.GetODE2size()
        # ComputeJacobianAE adds to the system Jacobian's storage, which outlives the solver;
        # the ODE2 part (zero factors) zeroes it first
        solver.ComputeJacobianODE2RHS(mbs, scalarFactor_ODE2=0.0, scalarFactor_ODE2_t=0.0, scalarFactor_ODE1=0.0)
        solver.ComputeJacobianAE(mbs, scalarFactor_ODE2=1.0, scalarFactor_ODE2_t=0.0, scalarFactor_ODE1=0.0,
                                 velocityLevel=False)
        return np.array(solver.GetSystemJacobian(), dtype=float)[:n, n:].copy()
    finally:
        solver.FinalizeSolver(mbs, settings)


@contextlib.contextmanager
def _initial_state_at_rest(mbs):
    """Copy the current coordinates (velocities 0) to Exudyn's initial state; restore it after."""
    sd = mbs.systemData
    init, cur = exu.ConfigurationType.Initial, exu.ConfigurationType.Current
    saved = (np.array(sd.GetODE2Coordinates(init)), np.array(sd.GetODE2Coordinates_t(init)),
             np.array(sd.GetAECoordinates(init)))
    q = np.array(sd.GetODE2Coordinates(cur))
    lam = np.array(sd.GetAECoordinates(cur))
    try:
        sd.SetODE2Coordinates(q, configuration=init)
        sd.SetODE2Coordinates_t(np.zeros_like(q), configuration=init)
        sd.SetAECoordinates(lam, configuration=init)
        yield q, lam
    finally:
        sd.SetODE2Coordinates(saved[0], configuration=init)
        sd.SetODE2Coordinates_t(saved[1], configuration=init)
        sd.SetAECoordinates(saved[2], configuration=init)


def _geometric_stiffness(mbs, q: np.ndarray, lam: np.ndarray, step: float) -> np.ndarray:
    """d(C_q^T lambda)/dq [N/m ...] by central differences of the constraint Jacobian."""
    sd = mbs.systemData
    init = exu.ConfigurationType.Initial
    n = q.size
    Kg = np.zeros((n, n))
    if lam.size == 0:
        return Kg
    for k in range(n):
        dq = np.zeros(n)
        dq[k] = step
        sd.SetODE2Coordinates(q + dq, configuration=init)
        plus = _constraint_jacobian(mbs) @ lam
        sd.SetODE2Coordinates(q - dq, configuration=init)
        minus = _constraint_jacobian(mbs) @ lam
        Kg[:, k] = (plus - minus) / (2.0 * step)
    sd.SetODE2Coordinates(q, configuration=init)
    return Kg


_PROBE_STEP = 100.0     # s, the step of the element solves that give the shear stiffness and soil damping


def linear_system(mbs, *, shear: str = "stiffness", step: float = 2e-3, geometric_step: float = 1e-7) -> LinearSystem:
    """Linearise the assembled ``mbs`` about its current coordinates at rest.

    Parameters
    ----------
    mbs : exudyn MainSystem (assembled; its current state an equilibrium at rest, e.g. after
        a settling run)
    shear : one of :data:`SHEAR_MODELS`: the track elements' shear history as a stiffness
        (default), as the damper a time step ``step`` gives it, or frozen
    step : time step [s] of ``shear="damping"`` (the run's step; 2 ms in ``twt run``)
    geometric_step : coordinate step of the constraints' geometric stiffness [m, rad]

    Returns
    -------
    LinearSystem
        K and C include every item's Jacobian (the track elements' user Jacobians at
        dt = 0), the constraints' geometric stiffness and the shear term.
    """
    if shear not in SHEAR_MODELS:
        raise ValueError(f"shear must be one of {SHEAR_MODELS}, got {shear!r}")
    step = float(step)
    if not (math.isfinite(step) and step > 0.0):
        raise ValueError(f"step must be a positive number of seconds, got {step!r}")
    if not mbs.systemIsConsistent:
        raise ValueError("linear_system: the system is not assembled (call mbs.Assemble() first)")
    handles = list(mbs.sys.get(_HANDLES_KEY, []))
    sd = mbs.systemData
    with contextlib.ExitStack() as stack:
        for h in handles:
            stack.enter_context(h.fixed_step(0.0))
        q, lam = stack.enter_context(_initial_state_at_rest(mbs))
        M, K, C, Gt = _system_jacobians(mbs)
        K = K + _geometric_stiffness(mbs, q, lam, float(geometric_step))
        blocks = []
        for h in handles:
            ltg = np.asarray(sd.GetObjectLTGODE2(h.object_number), dtype=np.int64)
            qa, _ = h.absolute(q[ltg], np.zeros(ltg.size))
            zero = np.zeros_like(qa)
            J0 = np.asarray(h.segment.solve(qa, zero, 0.0).jacobian, dtype=float)
            # a long probe step: the soil's vertical damping R (z - z_c)/dt (docs/theory.md Sec. 17)
            # puts R/dt into the Jacobian and into the condensation of the track's nodes; over
            # _PROBE_STEP that is 3e-5 of the soil's stiffness (R = 3e4 Pa s/m), so the nodes condense
            # statically and, at rest (z = z_c), (J_T - J_0) T is the damper the soil adds (first
            # order in R / (T dp/dz)), and the shear's dF/dqdot / T its stiffness (exactly linear
            # in dt, docs/theory.md Sec. 7)
            probe = h.segment.solve(qa, zero, _PROBE_STEP)
            Kb = -J0
            Cb = -(np.asarray(probe.jacobian, dtype=float) - J0) * _PROBE_STEP
            if shear == "stiffness":
                Kb = Kb - np.asarray(probe.damping, dtype=float) / _PROBE_STEP
            elif shear == "damping":
                Cb = Cb - np.asarray(probe.damping, dtype=float) * (step / _PROBE_STEP)
            block = np.ix_(ltg, ltg)
            K[block] += Kb + J0     # Exudyn's K holds -jacobian (at dt = 0) already
            C[block] += Cb
            blocks.append((ltg, Kb, Cb))
    return LinearSystem(mass=M, stiffness=K, damping=C, constraints=Gt, coordinates=q, track_blocks=blocks)


# ---------------------------------------------------------------------------
# eigenproblem
# ---------------------------------------------------------------------------

def _null_space(Gt: np.ndarray, tolerance: float = 1e-10) -> np.ndarray:
    """Orthonormal basis (n, n - rank) of the motions the constraints allow (C_q T = 0)."""
    n = Gt.shape[0]
    if Gt.size == 0:
        return np.eye(n)
    U, S, _ = sla.svd(Gt)
    rank = int(np.sum(S > tolerance * max(S.max(), 1.0)))
    return U[:, rank:]


def modes(system: LinearSystem, *, zero_tolerance: float = 1e-2) -> tuple[list[Mode], np.ndarray, int]:
    """Damped modes of ``system`` on the constraints' null space.

    Solves [[I, 0], [0, M_r]] z' = [[0, I], [-K_r, -C_r]] z with M_r = T^T M T etc., T an
    orthonormal basis of the null space of C_q.

    Returns
    -------
    (oscillating modes (Im lambda > 0), lowest natural frequency first; the decay rates
    -lambda [1/s] of the real eigenvalues; the number of zero eigenvalues, |lambda| <
    ``zero_tolerance`` [1/s]: free motions, whose double zero numerically splits into a
    tiny pair)
    """
    T = _null_space(system.constraints)
    M, K, C = (T.T @ X @ T for X in (system.mass, system.stiffness, system.damping))
    r = M.shape[0]
    eye, zero = np.eye(r), np.zeros((r, r))
    A = np.block([[zero, eye], [-K, -C]])
    B = np.block([[eye, zero], [zero, M]])
    lam, vec = sla.eig(A, B)
    finite = np.isfinite(lam)
    lam, vec = lam[finite], vec[:, finite]
    out: list[Mode] = []
    decay = []
    zeros = 0
    Mfull = system.mass
    for k, lk in enumerate(lam):
        mag = abs(lk)
        if mag < zero_tolerance:
            zeros += 1
            continue
        if abs(lk.imag) <= 1e-9 * mag:
            decay.append(-lk.real)
            continue
        if lk.imag < 0.0:
            continue
        x = T @ vec[:r, k]
        x = x / x[np.argmax(np.abs(x))]
        kinetic = np.real(np.conj(x) * (Mfull @ x))
        total = kinetic.sum()
        energy = kinetic / total if total > 0.0 else np.zeros_like(kinetic)
        out.append(Mode(eigenvalue=complex(lk), frequency=mag / (2.0 * math.pi),
                        damping_ratio=float(-lk.real / mag), shape=x, energy=energy))
    out.sort(key=lambda m: m.frequency)
    return out, np.sort(np.array(decay)), zeros


def harmonic_response(system: LinearSystem, force: np.ndarray, frequencies: Sequence[float]) -> np.ndarray:
    """Steady-state displacement amplitudes under a harmonic generalized force.

    Solves (K_r - Omega^2 M_r + i Omega C_r) y = T^T f, x = T y on the constraints' null
    space for each frequency.

    Parameters
    ----------
    system : LinearSystem
    force : (n,) complex amplitudes of the generalized force f e^{i Omega t} [N, N m]
    frequencies : excitation frequencies Omega / 2 pi [Hz]

    Returns
    -------
    (len(frequencies), n) complex displacement amplitudes [m, rad]
    """
    f = np.asarray(force, dtype=complex)
    if f.shape != (system.size,):
        raise ValueError(f"force must have shape ({system.size},), got {f.shape}")
    T = _null_space(system.constraints)
    M, K, C = (T.T @ X @ T for X in (system.mass, system.stiffness, system.damping))
    fr = T.T @ f
    out = np.empty((len(frequencies), system.size), dtype=complex)
    for i, freq in enumerate(frequencies):
        om = 2.0 * math.pi * float(freq)
        out[i] = T @ np.linalg.solve(K - om * om * M + 1j * om * C, fr)
    return out


# ---------------------------------------------------------------------------
# the vehicle
# ---------------------------------------------------------------------------

def vehicle_bodies(model) -> dict[str, list[int]]:
    """Body name -> ODE2 coordinate indices (X, Z, phi) of a
    :class:`~exudyn_twt.vehicles.vehicle_model.VehicleModel`: ``hull``, ``arm k`` and ``wheel k``
    (station k, numbered from the front as in the vehicle file), ``idler carriage``,
    ``idler``, ``sprocket``, ``roller k``."""
    sd = model.mbs.systemData
    nodes = model.nodes

    def idx(n: int) -> list[int]:
        return [int(i) for i in sd.GetNodeLTGODE2(int(n))]

    bodies = {"hull": idx(nodes["hull"])}
    stations = model.vehicle.stations_rear_to_front
    for arm, na, nw in zip(stations, nodes["arms"], nodes["wheels"]):
        bodies[f"arm {arm.station}"] = idx(na)
        bodies[f"wheel {arm.station}"] = idx(nw)
    bodies["idler carriage"] = idx(nodes["carriage"])
    bodies["idler"] = idx(nodes["idler"])
    bodies["sprocket"] = idx(nodes["sprocket"])
    for k, n in enumerate(nodes["rollers"], start=1):
        bodies[f"roller {k}"] = idx(n)
    return bodies


def vehicle_modes(model: Any, *, shear: str = "stiffness", step: float = 2e-3) -> ModeTable:
    """Modes of a vehicle model about its current state at rest.

    Parameters
    ----------
    model : :class:`~exudyn_twt.vehicles.vehicle_model.VehicleModel` or a
        :class:`~exudyn_twt.runs.run.VehicleRun` (its ``model``), settled at rest (see
        :func:`settled_vehicle`); its settling dashpot is switched off first
        (:func:`~exudyn_twt.vehicles.vehicle_model.release_settling`)
    shear, step : see :func:`linear_system`

    Returns
    -------
    ModeTable
        Every oscillating mode with the kinetic-energy share of each body.
    """
    from exudyn_twt.vehicles.vehicle_model import release_settling

    model = getattr(model, "model", model)
    if model is None or not hasattr(model, "mbs"):
        raise ValueError("vehicle_modes: needs a built VehicleModel (or a VehicleRun that built one)")
    release_settling(model)
    system = linear_system(model.mbs, shear=shear, step=step)
    found, decay, zeros = modes(system)
    bodies = vehicle_bodies(model)
    for m in found:
        m.participation = {b: float(sum(m.energy[i] for i in idx)) for b, idx in bodies.items()}
    return ModeTable(modes=found, bodies=bodies, decay_rates=decay, zero_eigenvalues=zeros, shear=shear)


def settled_vehicle(vehicle: Any = "m1a1", course: Any = "flat", soil: Any = None, *, track: str = "adaptive",
                    settle_time: float = 1.0, step: float = 2e-3, **build_options: Any):
    """The vehicle built on ``course`` and settled at rest for ``settle_time`` [s].

    :func:`~exudyn_twt.vehicles.vehicle_model.build_vehicle_model` with its damped settling phase
    (no drive), integrated with the run's settings (:func:`~exudyn_twt.vehicles.vehicle_model.
    simulation_settings`, step ``step`` [s]); the settling dashpot is then switched off.
    ``build_options`` go to ``build_vehicle_model``. Returns the
    :class:`~exudyn_twt.vehicles.vehicle_model.VehicleModel` (its state: the end of the settling).
    """
    from exudyn_twt.vehicles.vehicle_model import build_vehicle_model, newton_absolute_tolerance, release_settling, simulation_settings

    settle_time, step = float(settle_time), float(step)
    if not (math.isfinite(settle_time) and settle_time > 0.0):
        raise ValueError(f"settle_time must be a positive number of seconds, got {settle_time!r}")
    if not (math.isfinite(step) and 0.0 < step <= settle_time):
        raise ValueError(f"step must be a positive number of seconds up to settle_time, got {step!r}")
    model = build_vehicle_model(vehicle, course, soil, track_variant=track, settle_time=settle_time, **build_options)
    ss = simulation_settings(settle_time, step,
                             absolute_tolerance=newton_absolute_tolerance(model.ground_segment.track.EA))
    model.mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    release_settling(model)
    return model



# ---------------------------------------------------------------------------
# twt modes
# ---------------------------------------------------------------------------

def add_arguments(parser) -> None:
    """Options of ``twt modes``."""
    from exudyn_twt.vehicles.vehicle import soil_choices_help
    from exudyn_twt.vehicles.vehicle_model import TRACK_VARIANTS

    parser.add_argument("--vehicle", default="m1a1", help="vehicle name or TOML file (default: m1a1)")
    parser.add_argument("--track", default="adaptive", choices=TRACK_VARIANTS, help="track model (default: adaptive)")
    parser.add_argument("--soil", default=None, help=f"soil (default: the vehicle file's); {soil_choices_help()}")
    parser.add_argument("--course", default="flat", help="course the vehicle stands on (default: flat)")
    parser.add_argument("--settle-time", type=float, default=1.0,
                        help="damped settling at rest before the linearisation [s] (default: 1.0)")
    parser.add_argument("--step", type=float, default=2e-3, help="time step of the settling [s] (default: 0.002)")
    parser.add_argument("--max-frequency", type=float, default=40.0,
                        help="list the modes below this natural frequency [Hz] (default: 40)")
    parser.add_argument("--shear", default="stiffness", choices=SHEAR_MODELS,
                        help="the track's soil shear as a stiffness (default), as the damper of one --step, or "
                             "frozen")


def main(args) -> int:
    """``twt modes``: settle the vehicle at rest, linearise it, print its mode table.

    Raises
    ------
    InputError
        A bad number, an unknown vehicle, course or soil, or a soil that cannot carry the
        vehicle; before anything is computed.
    RunFailure
        The settling run or the eigenproblem failed.
    """
    from exudyn_twt.terramechanics import soils as _soils
    from exudyn_twt.support.errors import InputError, RunFailure, caused_by_interrupt
    from exudyn_twt.terramechanics.courses import get_course
    from exudyn_twt.vehicles.vehicle import load_vehicle

    for name, value, unit in (("--settle-time", args.settle_time, "s"), ("--step", args.step, "s"),
                              ("--max-frequency", args.max_frequency, "Hz")):
        if not (math.isfinite(value) and value > 0.0):
            raise InputError(f"{name} must be a finite number > 0 {unit}, got {value!r}")
    if args.step > args.settle_time:
        raise InputError(f"--step {args.step:g} s is longer than --settle-time {args.settle_time:g} s")
    try:
        vehicle = load_vehicle(args.vehicle)
    except (ValueError, OSError) as exc:
        raise InputError(f"--vehicle {args.vehicle}: {exc}") from None
    try:
        terrain = get_course(args.course)
    except (ValueError, OSError) as exc:
        raise InputError(f"--course {args.course}: {exc}") from None
    soil = None
    if args.soil is not None:
        try:
            soil = _soils.get(args.soil)
        except ValueError as exc:
            raise InputError(f"--soil {args.soil}: {exc}") from None
    try:
        vehicle.check_soil_carries(soil if soil is not None else vehicle.soil.law)
    except ValueError as exc:
        raise InputError(f"--soil: {exc}") from None
    soil_name = getattr(soil if soil is not None else vehicle.soil.law, "name", "the vehicle file's soil")
    print(f"twt modes: {vehicle.name}, {args.track} track on {soil_name}, course {args.course}: settling at rest for "
          f"{args.settle_time:g} s ...", flush=True)
    try:
        model = settled_vehicle(vehicle, terrain, soil, track=args.track, settle_time=args.settle_time,
                                step=args.step)
        table = vehicle_modes(model, shear=args.shear, step=args.step)
    except BaseException as exc:  # noqa: BLE001 - one line for the user; the cause is chained
        if caused_by_interrupt(exc):
            raise KeyboardInterrupt from exc
        if not isinstance(exc, Exception):
            raise
        raise RunFailure(f"the linearisation of the settled {vehicle.name} failed: {type(exc).__name__}: {exc}") \
            from exc
    print(f"modes below {args.max_frequency:g} Hz (shear as {args.shear}; kinetic energy shares; {table.zero_eigenvalues} "
          f"zero eigenvalues: free motions such as the spin of the middle roadwheels):")
    print(table.to_markdown(args.max_frequency))
    slow = table.decay_rates[table.decay_rates < 2.0 * math.pi * args.max_frequency]
    if slow.size:
        print("non-oscillating (overdamped) motions, decay rates [1/s]: " + ", ".join(f"{r:.1f}" for r in slow))
    return 0
