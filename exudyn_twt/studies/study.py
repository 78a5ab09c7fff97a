"""Studies: named variants of the vehicle run, run together (in parallel), compared.

In the spirit of PyBaMM's ``BatchStudy``: a :class:`Study` holds named
:class:`Variant` specs (the vehicle file plus overrides: track model, band element
count, EA factor, adaptive mesh on/off, pin and bending stiffness, soil, course, drive,
coupled or one-way), runs them, and returns a :class:`StudyResults` with, per variant,
the time series of the 4th (central) roadwheel's vertical force, the speed, the wall
time and the status; :meth:`StudyResults.table` computes the comparison table (peak,
RMS, pitch-passage band content) and :meth:`StudyResults.plot_forces` /
:meth:`StudyResults.plot_spectra` draw the variants together::

    from exudyn_twt.studies.study import Study, Variant
    study = Study([Variant("adaptive"), Variant("band", track="band"),
                   Variant("band_ow", track="band", mode="one-way", wheel_motion="adaptive",
                           window=(15.0, 20.0))], duration=20.0)
    res = study.run("study-results", processes=2)
    for row in res.table(window=(15.0, 20.0), reference="adaptive"):
        print(row["variant"], row["peak"], row["rms"])

Modes
-----
- ``coupled``: a full vehicle run (:func:`exudyn_twt.runs.run.run`) with that track; its
  results folder (``timeseries.csv``, ``wheels.npz``, ``summary.json``, ...) is the
  sub-folder ``<out>/<name>``.
- ``one-way`` (the paper's method, Sec. 4.2): the roadwheel motion recorded by a run
  (``wheels.npz``: a results folder, the file, or the name of a coupled variant of the
  same study, run first) is fed to a fresh 7-wheel ground segment of the variant's track
  (:func:`exudyn_twt.vehicles.vehicle_model.one_way`) over ``window`` (default: all of it).

Parallel runs
-------------
``Study.run(processes=N)`` runs the variants through Exudyn's
``exudyn.processing.ParameterVariation`` with ``useMultiProcessing=True`` (a
``multiprocessing.Pool`` of N processes; the worker :func:`run_variant` is a module-level
function, its inputs plain dicts). ``use_mpi=True`` passes ``useMPI=True``: the variants
go to an ``mpi4py.futures.MPIPoolExecutor``, across machines when started as::

    mpiexec -n 5 python -m mpi4py.futures examples/compare_track_models.py --mpi ...

(one process runs the script, 4 are workers; ``pip install exudyn-twt[mpi]`` installs
mpi4py; an MPI runtime comes with the system or from the package index, e.g.
``pip install mpich``).

Every spec is checked before anything runs (:func:`validate_variant`, a ``ValueError``
naming the variant, the field and the bad value), and a results folder that holds an
earlier study's results is refused unless ``overwrite``.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import socket
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

__all__ = ["Variant", "Study", "StudyResults", "VariantResult", "MODES", "validate_variant", "run_variant",
           "band_mean_square", "pitch_band_mean_square", "series_metrics", "earlier_study_results",
           "STUDY_FILES", "STUDY_PATTERNS", "mpi_available", "run_study"]

MODES = ("coupled", "one-way")
"""How a variant is run: a full coupled vehicle run, or one-way (recorded wheel motion fed to a segment)."""

WHEEL = 3
"""Index of the 4th (central) roadwheel of the 7 (the same from the rear and from the front)."""

STUDY_FILES = ("study.json", "series.npz", "table.csv", "table.json", "members.csv", "ratios.csv", "ratios.json",
               "conclusions.txt")
"""Files a study writes into its results folder (``twt compare``'s tables among them)."""
STUDY_PATTERNS = ("fig19*.png", "fig20*.png", "fig21*.png", "spectra*.png", "forces*.png", "ratios*.png")
"""Figures of a study (``twt compare``) in its results folder."""

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")


# ---------------------------------------------------------------------------
# variant specs
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Variant:
    """One named variant of a study.

    Attributes
    ----------
    name : str
        Unique in the study; letters, digits, ``_ . -`` (it names the variant's folder).
    track : str
        Track model: ``adaptive``, ``band``, ``fixed`` or ``stiff`` (10 x EA, adaptive),
        see :func:`exudyn_twt.vehicles.vehicle_model.make_track`.
    vehicle : str
        Vehicle file: a shipped name (``m1a1``) or a TOML path.
    mode : str
        ``coupled`` or ``one-way`` (:data:`MODES`).
    elements : int or None
        Element count of the band track (band only; None: 150).
    ea_factor : float
        Factor on the vehicle file's track EA, > 0 (on top of the stiff model's 10 x).
    adaptive : bool or None
        Adaptive pitch mesh on/off (pitch tracks; None: the track model's own).
    pin_stiffness : float or None
        Torsional stiffness of a pin's bushings, both sides [N m/rad], >= 0 (None: the file's).
    bending_stiffness : float or None
        Bending stiffness EI of the band, both sides [N m^2], >= 0 (None: the file's).
    soil : str or None
        Shipped soil name (None: the vehicle file's soil).
    course : str
        Course name or CSV path.
    drive : str
        ``file`` (the vehicle file's torque profile times ``torque_scale``) or ``speed``
        (PI speed controller), as ``twt run --drive``; coupled only.
    torque_scale : float
        Factor on the file's torque profile, > 0 (``drive="file"``).
    wheel_motion : str or None
        One-way only: the recorded wheel motion: a ``wheels.npz`` file, a results folder
        holding one, or the name of a coupled variant of the same study.
    window : (float, float) or None
        One-way only: the time range [s] of the recorded motion fed to the segment
        (None: all of it).
    x_start : float
        Coupled only: the hull CoM's X on the course at t = 0 [m] (``twt run --x-start``;
        an ensemble's perturbation, :mod:`exudyn_twt.studies.ensemble`).
    segment_tolerance : float or None
        The ground segment's internal Newton tolerance on the relative residual, in (0, 1)
        (``twt run --segment-tolerance``; None: the segment's default 1e-10).
    overrides : dict
        Further vehicle-file values by dotted key (``{"track.pitch": 0.2}``), see
        :meth:`exudyn_twt.vehicles.vehicle.Vehicle.with_overrides`.
    """

    name: str
    track: str = "adaptive"
    vehicle: str = "m1a1"
    mode: str = "coupled"
    elements: int | None = None
    ea_factor: float = 1.0
    adaptive: bool | None = None
    pin_stiffness: float | None = None
    bending_stiffness: float | None = None
    soil: str | None = None
    course: str = "profile4_like"
    drive: str = "file"
    torque_scale: float = 1.0
    wheel_motion: str | None = None
    window: tuple[float, float] | None = None
    x_start: float = 0.0
    segment_tolerance: float | None = None
    overrides: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["overrides"] = dict(self.overrides)
        d["window"] = None if self.window is None else [float(x) for x in self.window]
        return d


def _number(variant: str, key: str, value: Any, *, minimum: float | None = None, strict: bool = False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"variant {variant!r}: {key} must be a number, got {value!r}") from None
    if isinstance(value, bool) or not math.isfinite(x):
        raise ValueError(f"variant {variant!r}: {key} must be a finite number, got {value!r}")
    if minimum is not None and (x <= minimum if strict else x < minimum):
        raise ValueError(f"variant {variant!r}: {key} must be {'>' if strict else '>='} {minimum:g}, got {value!r}")
    return x


def build_vehicle(v: Variant):
    """The :class:`~exudyn_twt.vehicles.vehicle.Vehicle` of a variant: its file with the overrides applied.

    Raises
    ------
    ValueError
        A bad file or override (the message names the variant and the key).
    """
    from exudyn_twt.vehicles.vehicle import load_vehicle
    try:
        veh = load_vehicle(v.vehicle)
        changes: dict[str, Any] = {}
        if v.ea_factor != 1.0:
            changes["track.EA"] = float(veh.track.EA) * float(v.ea_factor)
        if v.pin_stiffness is not None:
            changes["track.pin_stiffness"] = float(v.pin_stiffness)
        if v.bending_stiffness is not None:
            changes["track.bending_stiffness"] = float(v.bending_stiffness)
        changes.update(dict(v.overrides))
        return veh.with_overrides(changes) if changes else veh
    except (ValueError, OSError, KeyError, TypeError) as exc:
        raise ValueError(f"variant {v.name!r}: vehicle {v.vehicle!r}: {exc}") from None


def validate_variant(v: Variant) -> Variant:
    """Check a variant spec without running anything; return it with normalised values.

    Raises
    ------
    ValueError
        The first bad field, naming the variant, the field and the value (an unknown
        track model, a negative EA factor, an unknown soil, ...).
    """
    from exudyn_twt.runs.run import segment_tolerance_input
    from exudyn_twt.terramechanics import soils as _soils
    from exudyn_twt.terramechanics.courses import get_course
    from exudyn_twt.vehicles.vehicle_model import TRACK_VARIANTS, make_track

    if not isinstance(v, Variant):
        raise ValueError(f"a study variant must be a Variant, got {type(v).__name__}")
    if not isinstance(v.name, str) or not _NAME.match(v.name):
        raise ValueError(f"variant name {v.name!r}: use letters, digits, '_', '.', '-' (it names a folder)")
    n = v.name
    if v.track not in TRACK_VARIANTS:
        raise ValueError(f"variant {n!r}: unknown track model {v.track!r}; one of {', '.join(TRACK_VARIANTS)}")
    if v.mode not in MODES:
        raise ValueError(f"variant {n!r}: unknown mode {v.mode!r}; one of {', '.join(MODES)}")
    ea = _number(n, "ea_factor", v.ea_factor, minimum=0.0, strict=True)
    if v.elements is not None and (isinstance(v.elements, bool) or not isinstance(v.elements, (int, np.integer))
                                   or v.elements < 2):
        raise ValueError(f"variant {n!r}: elements must be an integer >= 2, got {v.elements!r}")
    if v.adaptive is not None and not isinstance(v.adaptive, bool):
        raise ValueError(f"variant {n!r}: adaptive must be True, False or None, got {v.adaptive!r}")
    for key in ("pin_stiffness", "bending_stiffness"):
        if getattr(v, key) is not None:
            _number(n, key, getattr(v, key), minimum=0.0)
    if v.soil is not None:
        try:
            _soils.get(v.soil)
        except (ValueError, TypeError) as exc:
            raise ValueError(f"variant {n!r}: soil: {exc}") from None
    try:
        get_course(v.course)
    except (ValueError, OSError) as exc:
        raise ValueError(f"variant {n!r}: course: {exc}") from None
    if v.drive not in ("file", "speed"):
        raise ValueError(f"variant {n!r}: drive must be 'file' or 'speed', got {v.drive!r}")
    ts = _number(n, "torque_scale", v.torque_scale, minimum=0.0, strict=True)
    x_start = _number(n, "x_start", v.x_start)
    tol = segment_tolerance_input(f"variant {n!r}: segment_tolerance", v.segment_tolerance)
    if v.drive == "speed" and ts != 1.0:
        raise ValueError(f"variant {n!r}: torque_scale applies to drive 'file' only, got {v.torque_scale!r}")
    if not isinstance(v.overrides, Mapping):
        raise ValueError(f"variant {n!r}: overrides must be a mapping of dotted keys, got {v.overrides!r}")
    window = None
    if v.window is not None:
        try:
            a, b = (float(x) for x in v.window)
        except (TypeError, ValueError):
            raise ValueError(f"variant {n!r}: window must be (start, end) in s, got {v.window!r}") from None
        if not (math.isfinite(a) and math.isfinite(b) and 0.0 <= a < b):
            raise ValueError(f"variant {n!r}: window must be (start, end) with 0 <= start < end, got {v.window!r}")
        window = (a, b)
    if v.mode == "coupled":
        if v.wheel_motion is not None:
            raise ValueError(f"variant {n!r}: wheel_motion is for one-way variants only")
        if window is not None:
            raise ValueError(f"variant {n!r}: window is for one-way variants (a coupled run starts at rest; "
                             "choose the analysed window in StudyResults.table)")
    elif x_start != 0.0:
        raise ValueError(f"variant {n!r}: x_start is for coupled variants (a one-way segment follows the "
                         f"recorded wheel motion), got {v.x_start!r}")
    elif not isinstance(v.wheel_motion, str) or not v.wheel_motion:
        raise ValueError(f"variant {n!r}: a one-way variant needs wheel_motion (a wheels.npz, a results folder "
                         "or the name of a coupled variant of the study)")
    veh = build_vehicle(v)
    try:
        make_track(veh, v.track, elements=v.elements, adaptive=v.adaptive)
    except ValueError as exc:
        raise ValueError(f"variant {n!r}: {exc}") from None
    if v.mode == "coupled":
        # the run's own check (twt run --soil), here so it fails before any variant runs
        law = _soils.get(v.soil) if v.soil is not None else veh.soil.law
        try:
            veh.check_soil_carries(law)
        except ValueError as exc:
            raise ValueError(f"variant {n!r}: soil: {exc}") from None
    return dataclasses.replace(v, ea_factor=ea, torque_scale=ts, window=window, x_start=x_start,
                               segment_tolerance=tol, overrides=dict(v.overrides))


def _wheels_file(ref: str | Path) -> Path:
    p = Path(ref)
    return p / "wheels.npz" if p.is_dir() else p


def _finish_figure(fig, ax, xlabel: str, ylabel: str, title: str, path: str | Path, grid: str = "major") -> Path:
    """Label and grid ``ax``, put the legend below it (outside the data), write ``fig``
    (constrained layout) to ``path`` (110 dpi) and close it."""
    import matplotlib.pyplot as plt

    from exudyn_twt.runs.plotting import legend_below
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3, which=grid)
    legend_below(fig, [ax], ncols=4)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def earlier_study_results(out: str | Path, names: Iterable[str] = ()) -> list[Path]:
    """Files of an earlier study in ``out``: :data:`STUDY_FILES`, :data:`STUDY_PATTERNS` and
    the run results in the sub-folders ``names`` (empty if there are none)."""
    from exudyn_twt.runs.run import earlier_results
    from exudyn_twt.support.folders import files_in
    out = Path(out)
    found = files_in(out, STUDY_FILES, STUDY_PATTERNS)
    for name in names:
        found += earlier_results(out / name)
    return found


def mpi_available() -> tuple[bool, str]:
    """(True, "") if ``mpi4py.futures`` imports, else (False, the reason)."""
    try:
        import mpi4py.futures  # noqa: F401
    except Exception as exc:  # noqa: BLE001 - ImportError or a missing MPI library (RuntimeError)
        return False, f"{type(exc).__name__}: {exc}"
    return True, ""


# ---------------------------------------------------------------------------
# spectral content and the table's numbers
# ---------------------------------------------------------------------------

def band_mean_square(t: np.ndarray, y: np.ndarray, f_lo: float, f_hi: float) -> float:
    """Mean square of the part of ``y`` with frequencies in [f_lo, f_hi] [unit of y ^ 2].

    Hann-windowed periodogram of ``y`` (mean removed), normalised by Parseval so that a
    sinusoid of amplitude ``a`` well inside the band gives ``a^2 / 2`` (the window's
    main lobe is 2 bins wide each side: a band narrower than that takes the nearest
    bins; a tone within about 2 bins of a band edge is counted in part).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    n = y.size
    if n < 8:
        return float("nan")
    dt = float(np.median(np.diff(t)))
    w = np.hanning(n)
    Y = np.fft.rfft((y - np.mean(y)) * w)
    f = np.fft.rfftfreq(n, dt)
    sel = (f >= f_lo) & (f <= f_hi)
    if not np.any(sel):
        sel = np.zeros(f.size, bool)
        sel[int(np.argmin(np.abs(f - 0.5 * (f_lo + f_hi))))] = True
    weight = np.where((f == 0) | ((n % 2 == 0) & (np.arange(f.size) == f.size - 1)), 1.0, 2.0)
    return float(np.sum(weight[sel] * np.abs(Y[sel]) ** 2) / (n * np.sum(w * w)))


def pitch_band_mean_square(t: np.ndarray, y: np.ndarray, speed: np.ndarray, pitch: float, *,
                           relative: float = 0.15, block: float = 1.0) -> float:
    """Mean square of ``y`` within ``relative`` (15 %) of the pitch-passage frequency v / pitch.

    The series is cut into blocks of about ``block`` seconds; in each, the band is
    ``(1 -+ relative) |mean speed| / pitch`` and :func:`band_mean_square` its content;
    the result is the time-weighted mean over the blocks (so a speed that changes over
    the window is followed). Blocks in which the band's lower edge lies below two
    frequency bins (about 2 / block Hz; the vehicle nearly at rest) are left out; NaN
    if none is left.

    Parameters
    ----------
    t : (n,) times [s]; y : (n,) the signal; speed : (n,) speed [m/s]
    pitch : track pitch [m], > 0
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    v = np.asarray(speed, float)
    if pitch is None or not pitch > 0:
        raise ValueError(f"pitch must be > 0 m, got {pitch!r}")
    if t.size < 8:
        return float("nan")
    T = float(t[-1] - t[0])
    k = max(1, int(T / block + 1e-9))
    edges = np.linspace(t[0], t[-1], k + 1)
    total, weight = 0.0, 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (t >= a) & (t <= b)
        if np.count_nonzero(sel) < 8:
            continue
        fp = abs(float(np.mean(v[sel]))) / pitch
        if (1.0 - relative) * fp < 2.0 / (b - a):
            continue
        ms = band_mean_square(t[sel], y[sel], (1.0 - relative) * fp, (1.0 + relative) * fp)
        total += ms * (b - a)
        weight += b - a
    return total / weight if weight > 0 else float("nan")


def series_metrics(t: np.ndarray, force: np.ndarray, speed: np.ndarray, pitch: float, *,
                   window: tuple[float, float] | None = None, relative: float = 0.15,
                   block: float = 1.0) -> dict:
    """The table's numbers of one 4th-wheel force series within ``window`` (None: all).

    Returns a dict: ``samples``, ``t_start``, ``t_end`` [s], ``peak``, ``rms``,
    ``fluctuation_rms`` [N], ``pitch_band_energy`` (mean square within ``relative`` of
    v / pitch, :func:`pitch_band_mean_square`) [N^2], ``pitch_band_rms`` [N],
    ``mean_speed`` [m/s], ``pitch_frequency`` (at the mean speed) [Hz]. NaN where the
    window holds no samples.
    """
    t = np.asarray(t, float)
    f = np.asarray(force, float)
    v = np.asarray(speed, float)
    sel = np.ones(t.size, bool) if window is None else (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    t, f, v = t[sel], f[sel], v[sel]
    nan = float("nan")
    if t.size == 0:
        return dict(samples=0, t_start=nan, t_end=nan, peak=nan, rms=nan, fluctuation_rms=nan,
                    pitch_band_energy=nan, pitch_band_rms=nan, mean_speed=nan, pitch_frequency=nan)
    e = pitch_band_mean_square(t, f, v, pitch, relative=relative, block=block)
    vm = float(np.mean(v))
    return dict(samples=int(t.size), t_start=float(t[0]), t_end=float(t[-1]), peak=float(np.max(f)),
                rms=float(np.sqrt(np.mean(f * f))), fluctuation_rms=float(np.std(f)), pitch_band_energy=e,
                pitch_band_rms=float(math.sqrt(e)) if math.isfinite(e) else nan, mean_speed=vm,
                pitch_frequency=abs(vm) / pitch)


# ---------------------------------------------------------------------------
# the worker (module level: picklable for multiprocessing and MPI)
# ---------------------------------------------------------------------------

def run_variant(parameters: Mapping[str, Any]) -> dict:
    """Run one job of a study: ``ParameterVariation``'s parameter function.

    Parameters
    ----------
    parameters : dict
        ``{"job": index, "functionData": {"jobs": [job, ...]}}``; a job is a plain dict
        (``spec``: :meth:`Variant.to_dict`, ``settings``, ``folder``, ``wheel_motion``).

    Returns
    -------
    dict
        ``name``, ``status`` (``"ok"``/``"failed"``), ``error``, ``wall_time`` and
        ``cpu_time`` (this process's CPU time for the job) [s],
        ``t``, ``force`` (4th-wheel F_Z [N]), ``speed`` [m/s] (arrays), ``info`` (what
        the model was built with), ``pid``, ``host``. Never raises for a failed run.
    """
    job = parameters["functionData"]["jobs"][int(parameters["job"])]
    spec = dict(job["spec"])
    spec["window"] = None if spec.get("window") is None else tuple(spec["window"])
    v = Variant(**spec)
    t0, c0 = time.perf_counter(), time.process_time()
    out: dict[str, Any] = {"name": v.name, "mode": v.mode, "track": v.track, "status": "ok", "error": None,
                           "pid": os.getpid(), "host": socket.gethostname(), "info": {}, "mpi_rank": _mpi_rank(),
                           "t": np.zeros(0), "force": np.zeros(0), "speed": np.zeros(0)}
    try:
        if v.mode == "coupled":
            _run_coupled(v, job, out)
        else:
            _run_one_way(v, job, out)
    except Exception as exc:  # noqa: BLE001 - a failed variant is a result, reported with its message
        out["status"] = "failed"
        out["error"] = f"{type(exc).__name__}: {' '.join(str(exc).split())[:600]}"
    out["wall_time"] = time.perf_counter() - t0
    out["cpu_time"] = time.process_time() - c0
    return out


def _mpi_rank() -> int | None:
    """This process's rank in MPI_COMM_WORLD if MPI is initialised here (an MPI worker), else None."""
    mpi = sys.modules.get("mpi4py.MPI")
    try:
        return int(mpi.COMM_WORLD.Get_rank()) if mpi is not None and mpi.Is_initialized() else None
    except Exception:  # noqa: BLE001 - informational only
        return None


def _track_info(model_info: Mapping[str, Any], soil: Any) -> dict:
    tr = model_info["track"]
    return {"elements": int(model_info["elements"]), "adaptive": bool(model_info["adaptive"]), "EA": float(tr.EA),
            "pitch": None if tr.pitch is None else float(tr.pitch), "pin_stiffness": float(tr.pin_stiffness),
            "bending_stiffness": float(tr.bending_stiffness), "soil": getattr(soil, "name", str(soil))}


def _run_coupled(v: Variant, job: Mapping[str, Any], out: dict) -> None:
    from exudyn_twt.runs.run import read_timeseries, run

    s = job["settings"]
    veh = build_vehicle(v)

    def hook(model):
        out["info"] = _track_info(model.info, model.soil)

    summary = run(veh, v.course, v.soil, v.track, duration=s["duration"], out=job["folder"], step=s["step"],
                  settle_time=s["settle_time"], sample_interval=s["sample_interval"], progress=False,
                  figures=bool(s.get("run_figures", False)), gif=False, paper_snapshots=False, drive=v.drive,
                  torque_scale=v.torque_scale, overwrite=bool(job.get("overwrite", False)), model_hook=hook,
                  track_elements=v.elements, track_adaptive=v.adaptive, x_start=v.x_start,
                  segment_tolerance=v.segment_tolerance)
    d = read_timeseries(Path(job["folder"]) / "timeseries.csv")
    out["t"] = d.get("t", np.zeros(0))
    out["force"] = d.get(f"Fz_station{WHEEL + 1}", np.zeros(0))
    out["speed"] = d.get("speed", np.zeros(0))
    out["info"]["real_time_factor"] = float(summary.get("real_time_factor", float("nan")))
    out["info"]["simulated_time"] = float(summary.get("simulated_time", 0.0))
    if summary["status"] != "ok":
        out["status"] = "failed"
        out["error"] = str(summary.get("error"))


def _refine(t: np.ndarray, a: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Linear interpolation of the rows of ``a`` (n, ...) onto ``k`` sub-steps per sample."""
    if k <= 1:
        return t, a
    tf = np.linspace(t[0], t[-1], (t.size - 1) * k + 1)
    flat = a.reshape(a.shape[0], -1)
    res = np.column_stack([np.interp(tf, t, flat[:, j]) for j in range(flat.shape[1])])
    return tf, res.reshape((tf.size,) + a.shape[1:])


def _run_one_way(v: Variant, job: Mapping[str, Any], out: dict) -> None:
    from exudyn_twt.terramechanics import soils as _soils
    from exudyn_twt.terramechanics.courses import get_course
    from exudyn_twt.element.segment import TrackSegment
    from exudyn_twt.element.track import Wheel
    from exudyn_twt.vehicles.vehicle_model import make_track, one_way, one_way_start_length

    s = job["settings"]
    path = Path(job["wheel_motion"])
    if not path.is_file():
        raise FileNotFoundError(f"the wheel motion {path} does not exist (did its reference run fail?)")
    w = np.load(path)
    t, q, qd = np.asarray(w["t"], float), np.asarray(w["q"], float), np.asarray(w["qdot"], float)
    first = 0
    if v.window is not None:
        sel = (t >= v.window[0] - 1e-9) & (t <= v.window[1] + 1e-9)
        first = int(np.argmax(sel)) if np.any(sel) else 0
        t, q, qd = t[sel], q[sel], qd[sel]
    recorded = ("segment_length" in w.files and "segment_tension" in w.files
                and np.asarray(w["segment_length"]).size > first)
    if t.size < 2:
        raise ValueError(f"the wheel motion {path} has {t.size} sample(s) in the window {v.window} "
                         f"(recorded: {float(w['t'][0]) if w['t'].size else 0:g} .. "
                         f"{float(w['t'][-1]) if w['t'].size else 0:g} s)")
    k = int(s.get("substeps", 1))
    _, qd = _refine(t, qd, k)
    t, q = _refine(t, q, k)
    veh = build_vehicle(v)
    soil = _soils.get(v.soil) if v.soil is not None else veh.soil.law
    terrain = get_course(v.course)
    wheel = Wheel(veh.roadwheel.radius, veh.roadwheel.contact_stiffness)
    track, elements, adaptive = make_track(veh, v.track, elements=v.elements, adaptive=v.adaptive)
    if recorded:
        # the reference run's amount of track and tension at the first row (a recording
        # without them, from an older run: the adjuster preload on the chord, as before)
        L0 = one_way_start_length(float(w["segment_length"][first]), float(w["segment_tension"][first]),
                                  float(w["segment_EA"]) if "segment_EA" in w.files else veh.track.EA, track.EA)
        start = {"length": L0}
    else:
        start = {"pretension": float(veh.static_track_tension())}
    tol = {} if v.segment_tolerance is None else {"tolerance": v.segment_tolerance}
    seg = TrackSegment([wheel] * q.shape[1], track, q[0], soil=soil, terrain=terrain, elements=elements,
                       adaptive=adaptive, min_pitch_fraction=0.25, name=f"{v.name} segment", **start, **tol)
    out["info"] = _track_info({"track": track, "elements": elements, "adaptive": adaptive}, soil)
    out["info"]["start"] = {k: float(x) for k, x in start.items()}
    out["info"]["wheel_motion"] = str(path)
    ts, fs = [], []

    def record(i, ti, qi, sol):
        ts.append(ti)
        fs.append(float(sol.forces[WHEEL, 1]))

    try:
        one_way(seg, t, q, qdot_table=qd, callback=record)
    finally:
        n = len(ts)
        out["t"] = np.asarray(ts, float)
        out["force"] = np.asarray(fs, float)
        out["speed"] = qd[:n, WHEEL, 0].copy()
        # the fresh segment's start-up (it starts from its own static state at the
        # first recorded row) is not part of the comparison
        skip = out["t"] >= out["t"][0] + float(s.get("transient", 0.2)) if n else np.zeros(0, bool)
        out["t"], out["force"], out["speed"] = out["t"][skip], out["force"][skip], out["speed"][skip]


# ---------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------

@dataclass
class VariantResult:
    """Outputs of one variant: the 4th-wheel force series and how the run went.

    ``t`` [s], ``force`` (4th roadwheel F_Z [N]) and ``speed`` [m/s] are arrays at the
    recorded samples (one-way: after the fresh segment's start-up transient).
    """

    variant: Variant
    status: str
    error: str | None
    wall_time: float
    t: np.ndarray
    force: np.ndarray
    speed: np.ndarray
    info: dict
    pid: int
    host: str
    folder: str | None = None
    mpi_rank: int | None = None
    cpu_time: float = float("nan")

    @property
    def name(self) -> str:
        return self.variant.name

    @property
    def ok(self) -> bool:
        return self.status == "ok"


class StudyResults:
    """The results of a :class:`Study`: ``results[name]`` is a :class:`VariantResult`."""

    def __init__(self, results: Mapping[str, VariantResult], pitch: float, wall_time: float = float("nan"),
                 processes: int = 1, out: Path | None = None) -> None:
        self.results = dict(results)
        self.pitch = float(pitch)
        self.wall_time = float(wall_time)
        self.processes = int(processes)
        self.out = out

    def __getitem__(self, name: str) -> VariantResult:
        return self.results[name]

    def __iter__(self):
        return iter(self.results.values())

    def table(self, names: Sequence[str] | None = None, *, window: tuple[float, float] | None = None,
              reference: str | None = None, relative: float = 0.15, block: float = 1.0) -> list[dict]:
        """One row per variant (:func:`series_metrics` within ``window``) plus ``variant``,
        ``mode``, ``track``, ``status``, ``error``, ``wall_time``; with ``reference``
        (a variant name) also ``peak_ratio``, ``rms_ratio`` and ``energy_ratio`` to it.
        The pitch-passage frequency uses the vehicle file's pitch (:attr:`pitch`) for
        every variant (the band has none of its own)."""
        names = list(self.results) if names is None else list(names)
        rows = []
        for n in names:
            r = self.results[n]
            m = series_metrics(r.t, r.force, r.speed, self.pitch, window=window, relative=relative, block=block)
            rows.append(dict(variant=n, mode=r.variant.mode, track=r.variant.track, status=r.status,
                             error=r.error, wall_time=r.wall_time, **m))
        if reference is not None:
            ref = next((row for row in rows if row["variant"] == reference), None)
            if ref is None:
                ref = self.table([reference], window=window, relative=relative, block=block)[0]
            for row in rows:
                for key, col in (("peak", "peak_ratio"), ("rms", "rms_ratio"), ("pitch_band_energy", "energy_ratio")):
                    a, b = row[key], ref[key]
                    row[col] = a / b if (math.isfinite(a) and math.isfinite(b) and b != 0) else float("nan")
        return rows

    def plot_forces(self, path: str | Path, names: Sequence[str] | None = None, *,
                    window: tuple[float, float] | None = None, reference: str | None = None,
                    title: str = "4th-roadwheel vertical force") -> Path:
        """Overlay the 4th-wheel force of ``names`` and save a PNG: each variant in its colour
        (:meth:`colours`, the same in :meth:`plot_spectra`), the ``reference`` drawn on top; a
        long series as its min/max envelope (:func:`exudyn_twt.runs.plotting.plot_dense_series`)."""
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from exudyn_twt.runs.plotting import plot_dense_series, series_style
        names = _reference_last(list(self.results) if names is None else list(names), reference)
        colours = self.colours()
        fig, ax = plt.subplots(figsize=(9, 4.4), layout="constrained")
        for n in names:
            r = self.results[n]
            sel = _in(r.t, window)
            lab = n + (" (reference)" if n == reference else "") + ("" if r.ok else f" ({r.status})")
            plot_dense_series(ax, r.t[sel], r.force[sel] / 1e3, label=lab, bins=700, fill=n != reference,
                              **series_style(colours[n], n == reference))
        return _finish_figure(fig, ax, "time [s]", "F_Z, 4th roadwheel [kN]", title, path)

    def colours(self) -> dict[str, str]:
        """The colour of each variant in :meth:`plot_forces` and :meth:`plot_spectra`
        (:func:`exudyn_twt.runs.plotting.model_colours` of the variant names in the study's order)."""
        from exudyn_twt.runs.plotting import model_colours
        return model_colours(self.results)

    def plot_spectra(self, path: str | Path, names: Sequence[str] | None = None, *,
                     window: tuple[float, float] | None = None, relative: float = 0.15,
                     title: str = "spectrum of the 4th-roadwheel force", f_max: float = 80.0,
                     reference: str | None = None) -> Path:
        """Overlay the amplitude spectra (Hann, mean removed) of ``names`` within ``window``,
        each variant in its colour (:meth:`colours`), the ``reference`` on top; the band
        within ``relative`` of v / pitch at the mean speed of the reference (default: the
        first variant) is shaded."""
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from exudyn_twt.runs.plotting import series_style
        from exudyn_twt.support.spectra import spectrum
        names = list(self.results) if names is None else list(names)
        first = reference if reference in names else (names[0] if names else None)
        colours = self.colours()
        fig, ax = plt.subplots(figsize=(9, 4.4), layout="constrained")
        fp = None
        for n in _reference_last(names, reference):
            r = self.results[n]
            sel = _in(r.t, window)
            if np.count_nonzero(sel) < 8:
                continue
            f, A = spectrum(r.t[sel], r.force[sel])
            keep = f <= f_max
            ax.semilogy(f[keep], np.maximum(A[keep], 1e-3) / 1e3, label=n + (" (reference)" if n == reference else ""),
                        **series_style(colours[n], n == reference))
            if n == first:
                fp = abs(float(np.mean(r.speed[sel]))) / self.pitch
        if fp:
            ax.axvspan((1 - relative) * fp, (1 + relative) * fp, color="0.85", zorder=0,
                       label=f"v/pitch +-{relative:.0%} ({fp:.1f} Hz)")
        return _finish_figure(fig, ax, "frequency [Hz]", "amplitude [kN]", title, path, grid="both")

    def save_series(self, path: str | Path) -> Path:
        """All variants' series into one ``.npz`` (``<name>__t``, ``<name>__force``, ``<name>__speed``)."""
        arrays = {}
        for n, r in self.results.items():
            arrays[f"{n}__t"], arrays[f"{n}__force"], arrays[f"{n}__speed"] = r.t, r.force, r.speed
        path = Path(path)
        np.savez_compressed(path, **arrays)
        return path

    def summary(self) -> dict:
        """Specs, status, error, wall time, process and model info of every variant (JSON-ready)."""
        return {"pitch": self.pitch, "wall_time": self.wall_time, "processes": self.processes,
                "variants": {n: {"spec": r.variant.to_dict(), "status": r.status, "error": r.error,
                                 "wall_time": r.wall_time, "cpu_time": r.cpu_time, "samples": int(r.t.size), "pid": r.pid, "host": r.host,
                                 "mpi_rank": r.mpi_rank,
                                 "folder": r.folder, "info": r.info} for n, r in self.results.items()}}


def _reference_last(names: list[str], reference: str | None) -> list[str]:
    """``names`` with ``reference`` moved to the end (drawn last, on top)."""
    return [n for n in names if n != reference] + [n for n in names if n == reference]


def _in(t: np.ndarray, window: tuple[float, float] | None) -> np.ndarray:
    return np.ones(t.size, bool) if window is None else (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)


def write_table(rows: Sequence[Mapping[str, Any]], csv_path: str | Path, json_path: str | Path | None = None) -> None:
    """Write table rows (dicts with the same keys) as CSV and, optionally, JSON."""
    import csv
    rows = list(rows)
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(csv_path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in keys})
    if json_path is not None:
        Path(json_path).write_text(json.dumps(rows, indent=2, default=float))


# ---------------------------------------------------------------------------
# the study
# ---------------------------------------------------------------------------

class Study:
    """Named variants of the vehicle run, run together (see the module docstring).

    Parameters
    ----------
    variants : sequence of Variant (or a mapping name -> Variant)
    duration : simulated time of the coupled runs after settling [s], > 0
    step : largest time step of the coupled runs [s], > 0
    settle_time : damped settling phase before t = 0 [s], >= 0
    sample_interval : recorded sample spacing of the coupled runs [s], > 0
    substeps : one-way: linear sub-steps per recorded sample, >= 1
    transient : one-way: the fresh segment's start-up left out of the series [s], >= 0
    run_figures : coupled runs also draw ``twt run``'s figures (speed, force, spectrum)

    Raises
    ------
    ValueError
        A bad variant or setting (see :func:`validate_variant`), duplicate names, a
        one-way variant whose ``wheel_motion`` is neither a coupled variant of the study
        nor an existing file, or a one-way window beyond the reference run's duration.
    """

    def __init__(self, variants: Sequence[Variant] | Mapping[str, Variant], *, duration: float = 30.0,
                 step: float = 2e-3, settle_time: float = 2.5, sample_interval: float = 4e-3, substeps: int = 1,
                 transient: float = 0.2, run_figures: bool = False) -> None:
        vs = list(variants.values()) if isinstance(variants, Mapping) else list(variants)
        if not vs:
            raise ValueError("a study needs at least one variant")
        checked = [validate_variant(v) for v in vs]
        names = [v.name for v in checked]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"variant names must be unique, repeated: {', '.join(dup)}")
        self.duration = _number("study", "duration", duration, minimum=0.0, strict=True)
        self.step = _number("study", "step", step, minimum=0.0, strict=True)
        self.settle_time = _number("study", "settle_time", settle_time, minimum=0.0)
        self.sample_interval = _number("study", "sample_interval", sample_interval, minimum=0.0, strict=True)
        if any(v.mode == "coupled" for v in checked):
            from exudyn_twt.runs.run import check_step_count
            check_step_count(self.duration, self.step, self.settle_time)
        if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1:
            raise ValueError(f"study: substeps must be an integer >= 1, got {substeps!r}")
        self.substeps = int(substeps)
        self.transient = _number("study", "transient", transient, minimum=0.0)
        self.run_figures = bool(run_figures)
        coupled = {v.name for v in checked if v.mode == "coupled"}
        for v in checked:
            if v.mode != "one-way":
                continue
            if v.wheel_motion in coupled:
                if v.window is not None and v.window[0] >= self.duration:
                    raise ValueError(f"variant {v.name!r}: window {v.window} starts after the reference run "
                                     f"{v.wheel_motion!r} ends (duration {self.duration:g} s)")
                continue
            p = _wheels_file(v.wheel_motion)
            if not p.is_file():
                raise ValueError(f"variant {v.name!r}: wheel_motion {v.wheel_motion!r} is neither a coupled variant "
                                 f"of the study ({', '.join(sorted(coupled)) or 'none'}) nor an existing wheels.npz "
                                 "or results folder")
            try:
                with np.load(p) as z:
                    missing = [k for k in ("t", "q", "qdot") if k not in z.files]
            except Exception as exc:  # noqa: BLE001 - any unreadable file is a bad input
                raise ValueError(f"variant {v.name!r}: wheel_motion {p}: not readable: {exc}") from None
            if missing:
                raise ValueError(f"variant {v.name!r}: wheel_motion {p}: missing arrays {missing}")
        self.variants = {v.name: v for v in checked}
        self.pitch = float(build_vehicle(checked[0]).track.pitch)

    def _settings(self) -> dict:
        return {"duration": self.duration, "step": self.step, "settle_time": self.settle_time,
                "sample_interval": self.sample_interval, "substeps": self.substeps, "transient": self.transient,
                "run_figures": self.run_figures}

    def check_out(self, out: str | Path, overwrite: bool = False) -> Path:
        """Check that the study may write into ``out`` (nothing is touched).

        Raises
        ------
        ValueError
            ``out`` is a file, or holds an earlier study's results and not ``overwrite``.
        """
        out = Path(out)
        if out.exists() and not out.is_dir():
            raise ValueError(f"out {out}: exists and is not a folder")
        old = earlier_study_results(out, self.variants)
        if old and not overwrite:
            shown = ", ".join(str(p.relative_to(out)) for p in old[:3]) + (", ..." if len(old) > 3 else "")
            raise ValueError(f"out {out} already holds the results of an earlier study ({shown}); choose another "
                             "folder or pass overwrite=True (--overwrite) to replace them")
        return out

    def run(self, out: str | Path, *, processes: int = 1, use_mpi: bool = False, overwrite: bool = False,
            progress: bool = False) -> StudyResults:
        """Run every variant; coupled ones (and one-way ones with a file) first, then the
        one-way variants that use a coupled variant's recorded wheel motion.

        Parameters
        ----------
        out : results folder (created; coupled variants in ``<out>/<name>``)
        processes : local processes (``ParameterVariation`` with multiprocessing) if > 1
        use_mpi : run the variants on MPI workers (``useMPI=True``; start the script
            under ``mpiexec ... python -m mpi4py.futures``); needs mpi4py
        overwrite : replace an earlier study's results in ``out``
        progress : print a line per stage

        Returns
        -------
        StudyResults (also written: ``study.json``, ``series.npz``)
        """
        if isinstance(processes, bool) or not isinstance(processes, (int, np.integer)) or processes < 1:
            raise ValueError(f"processes must be an integer >= 1, got {processes!r}")
        if use_mpi:
            ok, why = mpi_available()
            if not ok:
                raise ValueError(f"use_mpi needs mpi4py and an MPI library (pip install exudyn-twt[mpi] mpich): {why}")
        out = self.check_out(out, overwrite)
        out.mkdir(parents=True, exist_ok=True)
        if overwrite:
            for p in earlier_study_results(out):
                p.unlink()
        settings = self._settings()
        t0 = time.perf_counter()
        coupled = {n for n, v in self.variants.items() if v.mode == "coupled"}
        first = [v for v in self.variants.values() if not (v.mode == "one-way" and v.wheel_motion in coupled)]
        second = [v for v in self.variants.values() if v.mode == "one-way" and v.wheel_motion in coupled]
        results: dict[str, VariantResult] = {}
        for stage, vs in ((1, first), (2, second)):
            if not vs:
                continue
            jobs = []
            for v in vs:
                job = {"spec": v.to_dict(), "settings": settings, "overwrite": overwrite, "folder": None,
                       "wheel_motion": None}
                if v.mode == "coupled":
                    job["folder"] = str(out / v.name)
                elif v.wheel_motion in coupled:
                    job["wheel_motion"] = str(out / v.wheel_motion / "wheels.npz")
                else:
                    job["wheel_motion"] = str(_wheels_file(v.wheel_motion))
                jobs.append(job)
            if progress:
                print(f"study: stage {stage}: {len(jobs)} variant(s) ({', '.join(v.name for v in vs)}) on "
                      f"{'MPI workers' if use_mpi else f'{min(processes, len(jobs))} process(es)'} ...", flush=True)
            for v, raw in zip(vs, _map(jobs, processes, use_mpi)):
                results[v.name] = VariantResult(variant=v, status=raw["status"], error=raw["error"],
                                                wall_time=float(raw["wall_time"]), t=np.asarray(raw["t"], float),
                                                force=np.asarray(raw["force"], float),
                                                speed=np.asarray(raw["speed"], float), info=raw["info"],
                                                pid=int(raw["pid"]), host=str(raw["host"]),
                                                mpi_rank=raw.get("mpi_rank"),
                                                cpu_time=float(raw.get("cpu_time", float("nan"))),
                                                folder=str(out / v.name) if v.mode == "coupled" else None)
                if progress:
                    r = results[v.name]
                    print(f"study:   {v.name}: {r.status} in {r.wall_time:.1f} s"
                          + (f" ({r.error})" if r.error else ""), flush=True)
        res = StudyResults({n: results[n] for n in self.variants}, self.pitch, time.perf_counter() - t0,
                           processes, out)
        res.save_series(out / "series.npz")
        (out / "study.json").write_text(json.dumps({"settings": settings, **res.summary()}, indent=2,
                                                   default=float))
        return res


def run_study(study: Study, out: str | Path, *, command: str, processes: int = 1, use_mpi: bool = False,
              overwrite: bool = False, progress: bool = True) -> StudyResults:
    """A command's study run: the kernels compiled once here (not in every worker process),
    then :meth:`Study.run`.

    Ctrl-C (also as an error raised because of it inside a compiled kernel) prints one line,
    ``twt <command>: interrupted; no table written``, naming the variants whose
    ``timeseries.csv`` is kept in ``out``, and raises ``KeyboardInterrupt``.
    """
    from exudyn_twt.element.precompile import ensure_compiled
    from exudyn_twt.support.errors import caused_by_interrupt
    try:
        ensure_compiled(progress=(lambda text: print(f"twt {command}: {text}", file=sys.stderr)) if progress
                        else None)
        return study.run(out, processes=processes, use_mpi=use_mpi, overwrite=overwrite, progress=progress)
    except BaseException as exc:
        if not caused_by_interrupt(exc):   # Ctrl-C inside a compiled kernel may come as a SystemError
            raise
        kept = sorted(p.parent.name for p in Path(out).glob("*/timeseries.csv"))
        print(f"twt {command}: interrupted; no table written"
              + (f"; the rows computed so far are kept in {out}/<variant>/timeseries.csv ({', '.join(kept)})"
                 if kept else ""), file=sys.stderr)
        if isinstance(exc, KeyboardInterrupt):
            raise
        raise KeyboardInterrupt from exc


def _map(jobs: list[dict], processes: int, use_mpi: bool) -> list[dict]:
    """Run the jobs through ``exudyn.processing.ParameterVariation`` (serial, Pool or MPI)."""
    from exudyn.processing import ParameterVariation

    parallel = use_mpi or (processes > 1 and len(jobs) > 1)
    kwargs: dict[str, Any] = {"useMPI": True} if use_mpi else {}
    _, values = ParameterVariation(run_variant, {"job": list(range(len(jobs)))}, useMultiProcessing=parallel,
                                   numberOfThreads=min(processes, len(jobs)), showProgress=False,
                                   parameterFunctionData={"jobs": jobs}, **kwargs)
    return list(values)
