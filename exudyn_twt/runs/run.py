"""Main job: M1A1 full vehicle on the Profile-4-like course (paper Sec. 4.2, Figs. 10-18).

The full vehicle (hull, arms, wheels, idler on its adjuster, sprocket, rollers) is an
Exudyn model (:mod:`exudyn_twt.vehicles.vehicle_model`); the 7-wheel track segment and the five
free spans close the track loop. The vehicle settles (damped, not recorded), then
the vehicle file's sprocket torque drives it. Results are written AS THE RUN GOES
into the results folder:

- ``timeseries.csv``: one row per sample (buffered by the step callback, appended and
  flushed every second of simulated time and at the end, also after Ctrl-C or a failure);
- ``pressure.npz``: ground-pressure samples (rewritten every few seconds and at the end);
- ``wheels.npz``: the roadwheel states (t, q (n, 7, 3) X, Z, phi rear to front, qdot) at
  every sample, the input of the one-way mode (:func:`exudyn_twt.vehicles.vehicle_model.one_way`);
- at the end (also after a failure): the ground-pressure snapshots of the paper's Figs. 13-16
  (``fig13a_broad_bump_ascending.png`` ... ``fig16_front_wheels_broad_bump_ascending.png``,
  :data:`PAPER_SNAPSHOTS`), each of the state kept when the ground segment's centre first
  passed its position on the course, and ``snapshot_tXX.XX.png`` at the ``--snapshots``
  times, all on one pressure scale (:func:`snapshot_pressure_top`); ``speed.png``
  (Fig. 10), ``displacement.png`` (Fig. 11), ``wheel4_force.png`` (Fig. 17: a long history
  as its min/max envelope, the windows of Figs. 13-15 shaded and zoomed in a second row),
  ``wheel4_spectrum.png`` (Fig. 18: the whole history, and 15-20 s as a second panel;
  pitch-, bump- and wheel-passage frequencies marked), ``track.gif`` (animation),
  ``summary.json`` and ``summary.txt``;
- ``solver.log``: what Exudyn printed during the solve (its report of a failure), if anything.

A failure of the super-element or of Exudyn's solver stops the run with a message
naming the time, the element and the residual, after saving what was computed
(Exudyn's own report, if it printed one, is in ``solver.log``). Ctrl-C stops the solve
after the current step and writes the same files from the rows computed so far, with
status ``interrupted``; Ctrl-C while the snapshots, figures or GIF are written skips the
rest (status ``interrupted``, the summary's ``outputs_skipped`` names them). The arrays,
the GIF and the summary are written under a temporary name and renamed when complete
(:func:`_whole_or_absent`), so no file is left half written.

``timeseries.csv``'s header names each column with its unit (:data:`CSV_COLUMNS`,
``t_s``, ``speed_m_s``, ``Fz_station4_N``, ...); :func:`read_timeseries` reads it back by
the names without the unit (:data:`SAMPLE_COLUMNS`), as :meth:`VehicleRun.samples` gives them.

A 3D vehicle (``--vehicle m1a1_3d``, :mod:`exudyn_twt.vehicles.model_3d`) runs the same way and
writes the same files: the 2D columns over both sides (:data:`SAMPLE_COLUMNS_3D`), then per-side,
roll, yaw, yaw-rate, lateral-position and turning-radius columns (:mod:`exudyn_twt.runs.run_3d`,
docs/vehicle-run.md "The 3D run"); the snapshots and the GIF draw both tracks, left above right. It steers as
its file's ``[steering]`` says, or by ``--path FILE.csv`` (pure pursuit on a target path, with
``--lookahead``), ``--speed-ratio K`` or ``--torque-split S`` (:func:`exudyn_twt.runs.run_3d.choose_steering`,
docs/vehicle-run.md "Steering").

Code: :class:`VehicleRun` owns a run (build -> solve -> outputs); :func:`run` is
``VehicleRun(...).run()``.
What the run reads of the model is its probe (:class:`PlanarProbe`, or
:class:`exudyn_twt.runs.run_3d.SidesProbe` for a 3D model). The step callback only copies the
sampled state into memory;
the summary and the figures are computed from those samples, not by re-reading the files.

Safety: every input is checked before the results folder is created or touched, and a
folder that already holds a run's results is refused unless ``overwrite=True``
(``--overwrite``), so a run never truncates or deletes an earlier run's files.

Exudyn's warning "detected large amount (N) of memory allocations, which seem to occur in
every time step" is not printed: it counts the C++ vectors and matrices Exudyn allocates to
copy what Python user functions return, here the forces and Jacobians of the track pieces'
``ObjectGenericODE2`` items at every call (about 2 vectors per force call and 3 matrices
per Jacobian call). That cost is part of the measured run time and goes away only with
fewer Python callbacks; the count is in the summary as ``exudyn_allocations`` (see
docs/user-guide.md, "Checking a model; performance").
"""
from __future__ import annotations

import argparse
import contextlib
import csv
import json
import math
import os
import signal
import sys
import threading
import time as _time
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Iterable

import numpy as np

from exudyn_twt.element._arrays import nan_padded_stack as _nan_padded
from exudyn_twt.support.errors import InputError, RunFailure, caused_by_interrupt, number_input, positive_input
from exudyn_twt.support.folders import check_out_folder, files_in
from exudyn_twt.support.spectra import spectrum

__all__ = ["run", "VehicleRun", "RunResult", "add_arguments", "main", "CSV_COLUMNS", "check_inputs",
           "check_step_count", "earlier_results", "RESULT_FILES", "MAX_STEPS",
           "SAMPLE_COLUMNS", "SAMPLE_COLUMNS_3D", "CSV_COLUMNS_3D", "read_timeseries", "segment_tolerance_input",
           "time_inputs"]

DEFAULT_DURATION = 30.0
DEFAULT_STEP = 2e-3
DEFAULT_SETTLE = 2.5
"""Damped settling before t = 0 [s]: at 2.5 s the M1A1 rests (hull 0.35 mm/s) with the ground
carrying its weight within 0.12 %; at 0.8 s it still moved 3.7 mm/s and the ground carried
101.2 % of it."""
DEFAULT_SAMPLE = 4e-3
MAX_STEPS = 2**31 - 1
"""The most time steps a run may take: Exudyn counts them in a C++ ``int``."""


_UNITS = {"t": "s", "hull_x": "m", "hull_z": "m", "pitch": "rad", "speed": "m_s", "wheel4_z": "m",
          "Fz_station": "N", "tension_min": "N", "tension_max": "N", "sprocket_torque": "N_m", "max_sinkage": "m",
          "ground_Fx": "N", "ground_Fz": "N", "idler_x": "m", "max_pressure": "Pa",
          # the 3D run's own columns (docs/vehicle-run.md, "The 3D run")
          "roll": "rad", "yaw": "rad", "yaw_rate": "rad_s", "lateral_position": "m", "turning_radius": "m"}
"""Unit suffix of each timeseries column in ``timeseries.csv`` (``Fz_station``: every station;
a 3D run's per-side columns, ``..._left`` / ``..._right``, carry their column's unit)."""

SIDE_SUFFIXES = ("_left", "_right")
"""The suffixes of a 3D run's per-side columns (``Fz_station4_left``, ``tension_max_right``, ...)."""
SIDE_COLUMNS = ("tension_max", "sprocket_torque", "max_pressure")
"""The 3D run's per-side columns besides the station forces (each with both :data:`SIDE_SUFFIXES`)."""
MOTION_3D_COLUMNS = ("roll", "yaw", "yaw_rate", "lateral_position", "turning_radius")
"""The 3D run's hull-motion columns (after the per-side ones)."""


def _columns(n_wheels: int, model: str = "2d") -> list[str]:
    """The names of a run's timeseries columns in memory (:meth:`VehicleRun.samples`,
    :func:`read_timeseries`); ``timeseries.csv`` adds the unit (:func:`_csv_header`).

    ``model`` ``"3d"``: the 2D columns (both sides summed, averaged or the extreme of the two,
    as docs/vehicle-run.md says), then the per-side station forces, :data:`SIDE_COLUMNS`
    per side and :data:`MOTION_3D_COLUMNS`.
    """
    cols = ["t", "hull_x", "hull_z", "pitch", "speed", "wheel4_z"]
    cols += [f"Fz_station{k}" for k in range(1, n_wheels + 1)]
    cols += ["tension_min", "tension_max", "sprocket_torque", "max_sinkage", "ground_Fx", "ground_Fz",
             "idler_x", "max_pressure"]
    if model == "3d":
        cols += [f"Fz_station{k}{side}" for side in SIDE_SUFFIXES for k in range(1, n_wheels + 1)]
        cols += [f"{c}{side}" for c in SIDE_COLUMNS for side in SIDE_SUFFIXES]
        cols += list(MOTION_3D_COLUMNS)
    elif model != "2d":
        raise ValueError(f"model must be '2d' or '3d', got {model!r}")
    return cols


def _unit(column: str) -> str | None:
    """The unit suffix of a timeseries column (None for an unknown name); a per-side column
    (:data:`SIDE_SUFFIXES`) has its column's unit."""
    for side in SIDE_SUFFIXES:
        if column.endswith(side):
            column = column.removesuffix(side)
            break
    return _UNITS.get(column.rstrip("0123456789") if column.startswith("Fz_station") else column)


def _csv_header(columns: Iterable[str]) -> list[str]:
    """``timeseries.csv``'s header: each column name with its unit, ``t`` -> ``t_s``,
    ``Fz_station4`` -> ``Fz_station4_N``, ``speed`` -> ``speed_m_s`` (docs/vehicle-run.md)."""
    return [f"{c}_{_unit(c)}" for c in columns]


SAMPLE_COLUMNS = _columns(7)
"""The timeseries columns of the M1A1's run in memory (:meth:`VehicleRun.samples`, :func:`read_timeseries`)."""
CSV_COLUMNS = _csv_header(SAMPLE_COLUMNS)
"""The header of the M1A1's ``timeseries.csv``: :data:`SAMPLE_COLUMNS` with their units."""
SAMPLE_COLUMNS_3D = _columns(7, "3d")
"""The timeseries columns of the 3D M1A1's run (``--vehicle m1a1_3d``) in memory."""
CSV_COLUMNS_3D = _csv_header(SAMPLE_COLUMNS_3D)
"""The header of the 3D M1A1's ``timeseries.csv``."""


class RunResult(dict):
    """Summary of a run (a dict, also written to summary.json)."""


RESULT_FILES = ("timeseries.csv", "pressure.npz", "wheels.npz", "speed.png", "displacement.png", "wheel4_force.png",
                "wheel4_spectrum.png", "track.gif", "summary.json", "summary.txt", "solver.log")
"""The files a run writes into its results folder (besides the snapshots, :data:`RESULT_PATTERNS`)."""
RESULT_PATTERNS = ("snapshot_t*.png", "fig13*_*.png", "fig14*_*.png", "fig15*_*.png", "fig16*_*.png", "*.partial.*")
FIGURE_FILES = ("speed.png", "displacement.png", "wheel4_force.png", "wheel4_spectrum.png")
"""The figures drawn from the timeseries at the end of a run (besides the snapshots and the GIF)."""


def earlier_results(out: str | Path) -> list[Path]:
    """The files of an earlier run in the folder ``out`` (empty if there are none).

    Parameters
    ----------
    out : str or pathlib.Path
        A results folder (need not exist).

    Returns
    -------
    list of pathlib.Path
        Existing files named as a run names its outputs (:data:`RESULT_FILES`,
        the snapshots :data:`RESULT_PATTERNS`); other files in the folder do not count.
    """
    return files_in(out, RESULT_FILES, RESULT_PATTERNS)


# ---------------------------------------------------------------------------
# progress display
# ---------------------------------------------------------------------------

class _Progress:
    """One status line on stderr: the model build, the solve (bar), the outputs.

    The solve's bar is redrawn every ``interval`` seconds of wall time by a daemon
    thread from the state the solver's user functions leave in :meth:`note` (the thread
    never calls Exudyn), so it keeps moving while a single step takes seconds. Its
    real-time factor is the wall time per simulated second since the solve started
    (settling included; below 1: faster than real time), as the summary's, so it is
    meaningful from the first redraw. Without a terminal (a log file) it writes a
    new line every ``10 * interval`` seconds instead of redrawing.
    """

    def __init__(self, duration: float, settle_time: float, step: float, enabled: bool, stream=None,
                 interval: float = 0.5):
        self.duration = float(duration)
        self.settle = float(settle_time)
        self.step = float(step)
        self.enabled = bool(enabled)
        self.stream = stream or sys.stderr
        try:
            self.tty = bool(self.stream.isatty())
        except Exception:  # noqa: BLE001
            self.tty = False
        self.interval = float(interval) if self.tty else 10.0 * float(interval)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._width = 0
        self.t_solve: float | None = None
        self.t_sim = 0.0          # Exudyn time reached (accepted steps) [s]
        self.t_trial = 0.0        # start of the step being tried [s]
        self.dt = self.step       # size of the step being tried [s]
        self.trials = 0           # trial steps since the last accepted step
        self.speed = 0.0          # hull speed at the last sample [m/s]

    # -- writing -----------------------------------------------------------------
    def _write(self, text: str) -> None:
        with self._lock:
            if self.tty:
                pad = max(0, self._width - len(text))
                self.stream.write("\r" + text + " " * pad)
                self._width = len(text)
            else:
                self.stream.write(text + "\n")
            self.stream.flush()

    def message(self, text: str) -> None:
        """Show a status line (replaced by the next one)."""
        if self.enabled:
            self._write(text)

    def say(self, text: str) -> None:
        """Print a line of its own (the status line continues below it)."""
        if not self.enabled:
            return
        with self._lock:
            if self.tty and self._width:
                self.stream.write("\n")
            self._width = 0
            self.stream.write(text + "\n")
            self.stream.flush()

    # -- the solve -----------------------------------------------------------------
    def start(self) -> None:
        """The solve starts: start the clock and the redraw thread."""
        self.t_solve = _time.perf_counter()
        if self.enabled:
            self._thread = threading.Thread(target=self._loop, name="twt-progress", daemon=True)
            self._thread.start()

    def note(self, t_sim: float | None = None, speed: float | None = None, trial: tuple[float, float] | None = None):
        """Record the solver's state (called from the user functions; cheap)."""
        if t_sim is not None:
            self.t_sim = t_sim
            self.trials = 0
        if speed is not None:
            self.speed = speed
        if trial is not None:
            self.t_trial, self.dt = trial
            self.trials += 1

    def line(self) -> str:
        """The solve's status line for the current state."""
        now = _time.perf_counter()
        wall = now - (self.t_solve if self.t_solve is not None else now)
        total = self.duration + self.settle
        sim = self.t_sim
        frac = min(max(sim / total, 0.0), 1.0) if total > 0 else 1.0
        n = 30
        k = int(frac * n)
        bar = "#" * k + "." * (n - k)
        tr = sim - self.settle
        text = f"[{bar}] t = {tr:6.2f} / {self.duration:g} s"
        if tr < 0:
            text += " (settling)"
        text += f"  v = {self.speed:5.2f} m/s  wall {wall:6.1f} s"
        if sim > 1e-3 and wall > 0.05:
            rate = wall / sim
            text += f"  real-time factor {rate:4.2f} (wall / simulated)  ETA {rate * max(total - sim, 0.0):5.0f} s"
        if self.trials > 1 or self.dt < 0.75 * self.step:
            text += f"  [step {self.dt:.1e} s, try {self.trials}]"
        return text

    def _loop(self) -> None:
        while not self._stop.wait(self.interval):
            self._write(self.line())

    def stop(self) -> None:
        """The solve ended: stop the thread and draw the final state (once)."""
        if self._stop.is_set():
            return
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        if self.enabled and self.t_solve is not None:
            self._write(self.line())

    def newline(self) -> None:
        """Keep the current status line; the next one starts below it."""
        if self.enabled and self.tty and self._width:
            with self._lock:
                self.stream.write("\n")
                self.stream.flush()
                self._width = 0

    def close(self) -> None:
        """End the status line."""
        self.stop()
        if self.enabled and self.tty and self._width:
            with self._lock:
                self.stream.write("\n")
                self.stream.flush()
                self._width = 0


# ---------------------------------------------------------------------------
# Ctrl-C
# ---------------------------------------------------------------------------

class _Interrupt:
    """Ctrl-C (SIGINT) during a run: a flag, not an exception.

    Exudyn catches exceptions raised inside Python user functions and reports them as a
    solver failure, so a ``KeyboardInterrupt`` cannot stop a run cleanly. While this
    context is active, SIGINT only counts the presses; the run's post-step user
    function returns ``False`` once :attr:`requested` is set, which ends Exudyn's solve
    normally after the current step. A press while the outputs are written skips the
    remaining figures (:meth:`VehicleRun.write_figures`). During the solve the third press
    calls the previous handler (``KeyboardInterrupt``: a way out of a step that does not
    end); while the outputs are written (:attr:`escalate` False) presses are only counted,
    so no file is left half written. The previous handler is restored on exit. Outside the
    main thread, or when SIGINT is ignored, nothing is installed.
    """

    def __init__(self) -> None:
        self.presses = 0
        self.escalate = True
        self._previous: Any = None
        self._installed = False

    @property
    def requested(self) -> bool:
        """Whether Ctrl-C was pressed."""
        return self.presses > 0

    def handler(self, signum: int, frame: Any) -> None:
        """The SIGINT handler: count the press (the third one calls the previous handler
        while :attr:`escalate`)."""
        self.presses += 1
        if self.escalate and self.presses >= 3 and callable(self._previous):
            self._previous(signum, frame)

    def __enter__(self) -> "_Interrupt":
        if threading.current_thread() is not threading.main_thread():
            return self
        previous = signal.getsignal(signal.SIGINT)
        if previous in (signal.SIG_IGN, None):
            return self
        signal.signal(signal.SIGINT, self.handler)
        self._previous = previous
        self._installed = True
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)
            self._installed = False


# ---------------------------------------------------------------------------
# inputs
# ---------------------------------------------------------------------------

def check_step_count(duration: float, step: float, settle_time: float = 0.0) -> int:
    """The number of time steps of a run (settling phase included), checked.

    Parameters
    ----------
    duration, step, settle_time : float
        Simulated time after the settling [s], the (largest) time step [s] and the
        settling phase [s], each finite (duration and step > 0, settle_time >= 0).

    Returns
    -------
    int
        round((settle_time + duration) / step), at least 1.

    Raises
    ------
    InputError
        If the count is not finite or exceeds :data:`MAX_STEPS` (``--duration 1e308``);
        the message names ``--duration``, ``--settle-time`` and ``--step``.
    """
    total = float(settle_time) + float(duration)
    n = total / float(step)
    if not (math.isfinite(n) and n <= MAX_STEPS):
        longest = MAX_STEPS * float(step) - float(settle_time)
        hint = f"; at this step --duration at most {longest:.4g} s" if longest > 0 else ""
        raise InputError(f"--duration {duration:g} s (+ --settle-time {settle_time:g} s) at --step {step:g} s "
                         f"is {n:.3g} time steps, more than the {MAX_STEPS} a run can take{hint}")
    return max(1, int(round(n)))


def time_inputs(duration: Any, step: Any, settle_time: Any) -> tuple[float, float, float]:
    """``--duration``, ``--step`` (each > 0) and ``--settle-time`` (>= 0) as floats [s], with
    their step count checked (:func:`check_step_count`); `InputError` naming the option otherwise."""
    duration = positive_input("--duration", duration)
    step = positive_input("--step", step)
    settle_time = number_input("--settle-time", settle_time)
    if settle_time < 0.0:
        raise InputError(f"--settle-time must be >= 0 s, got {settle_time!r}")
    check_step_count(duration, step, settle_time)
    return duration, step, settle_time


def segment_tolerance_input(name: str, value: Any) -> float | None:
    """None, or ``value`` as the ground segment's Newton tolerance on the relative residual,
    a float in (0, 1); `InputError` naming ``name`` (e.g. ``--segment-tolerance``) otherwise."""
    if value is None:
        return None
    x = number_input(name, value)
    if not 0.0 < x < 1.0:
        raise InputError(f"{name} must be a relative residual between 0 and 1 (exclusive), got {value!r}")
    return x


def check_inputs(vehicle: Any = "m1a1", course: Any = "profile4_like", soil: Any = None, track: str = "adaptive", *,
                 duration: float = DEFAULT_DURATION, out: str | Path = "twt-results",
                 sample_interval: float = DEFAULT_SAMPLE, step: float = DEFAULT_STEP, settle_time: float = DEFAULT_SETTLE,
                 snapshot_times: Any = None, gif_interval: float = 0.2, pressure_interval: float = 0.05,
                 spectrum_window: Any = None, drive: str = "file", torque_scale: float = 1.0,
                 x_start: float = 0.0, segment_tolerance: float | None = None,
                 overwrite: bool = False, steering: Any = None) -> SimpleNamespace:
    """Validate the inputs of :func:`run` and load the vehicle, course and soil.

    Nothing is written. The arguments are those of :func:`run`.

    Returns
    -------
    types.SimpleNamespace
        ``vehicle`` (the :class:`~exudyn_twt.vehicles.vehicle.Vehicle` with its drive variant),
        ``terrain``, ``soil`` (a soil law or None for the vehicle file's), ``out``
        (:class:`pathlib.Path`), ``snapshots`` (the explicit snapshot times [s], sorted, or None) and
        the numbers as floats; ``steering_source`` (where a 3D vehicle's steering came from,
        :func:`exudyn_twt.runs.run_3d.choose_steering`; None for a 2D vehicle).

    Raises
    ------
    InputError
        The first bad input; the message is one line and names the option.
    """
    from exudyn_twt.terramechanics import soils as _soils
    from exudyn_twt.terramechanics.courses import get_course
    from exudyn_twt.vehicles.vehicle import load_vehicle
    from exudyn_twt.vehicles.vehicle_model import TRACK_VARIANTS

    duration, step, settle_time = time_inputs(duration, step, settle_time)
    sample_interval = positive_input("--sample-interval", sample_interval)
    gif_interval = positive_input("gif_interval", gif_interval)
    pressure_interval = positive_input("pressure_interval", pressure_interval)
    x_start = number_input("--x-start", x_start)
    segment_tolerance = segment_tolerance_input("--segment-tolerance", segment_tolerance)
    torque_scale = number_input("--torque-scale", torque_scale)
    if torque_scale <= 0.0:
        raise InputError(f"--torque-scale must be > 0 (it scales the vehicle file's sprocket torque), "
                         f"got {torque_scale!r}")
    if drive not in ("file", "speed"):
        raise InputError(f"--drive must be 'file' or 'speed', got {drive!r}")
    if drive == "speed" and torque_scale != 1.0:
        raise InputError("--torque-scale applies to --drive file only (the speed controller sets the torque)")
    if track not in TRACK_VARIANTS:
        raise InputError(f"--track must be one of {', '.join(TRACK_VARIANTS)}, got {track!r}")
    snaps = None
    if snapshot_times is not None:
        snaps = []
        for x in snapshot_times:
            t = number_input("--snapshots", x)
            if not 0.0 <= t <= duration:
                raise InputError(f"--snapshots: {x!r} s is outside the run (0 to {duration:g} s, see --duration)")
            snaps.append(t)
        snaps.sort()
    if spectrum_window is not None:
        try:
            a, b = (float(v) for v in spectrum_window)
        except (TypeError, ValueError):
            raise InputError(f"spectrum_window must be (start, end) in s, got {spectrum_window!r}") from None
        if not (math.isfinite(a) and math.isfinite(b) and a < b):
            raise InputError(f"spectrum_window must be (start, end) with start < end, got {spectrum_window!r}")
    if isinstance(vehicle, (str, Path)):
        try:
            veh = load_vehicle(vehicle)
        except (ValueError, OSError) as exc:
            raise InputError(f"--vehicle {vehicle}: {exc}") from None
    else:
        veh = vehicle
    try:
        veh = _drive_variant(veh, drive, torque_scale)
    except ValueError as exc:
        raise InputError(f"--drive {drive}: {exc}") from None
    from exudyn_twt.runs.run_3d import choose_steering
    veh, steering_source = choose_steering(veh, steering, drive=drive, torque_scale=torque_scale)
    if getattr(veh, "model", "2d") != "3d":
        steering_source = None
    if isinstance(course, (str, Path)):
        try:
            if getattr(veh, "model", "2d") == "3d":
                from exudyn_twt.vehicles.model_3d import course_3d
                terrain = course_3d(course, veh)          # a height field, the twist course or a 2D course
            else:
                from exudyn_twt.terramechanics import height_field as hf
                key = str(course).strip().lower().replace("-", "_").replace(" ", "_")
                if key in hf.height_field_names() or (Path(course).is_file() and hf._is_height_field_csv(Path(course))):
                    raise ValueError(f"a 3D terrain (height field) needs a 3D vehicle (e.g. --vehicle m1a1_3d); "
                                     f"{veh.name} is planar")
                terrain = get_course(course)
        except (ValueError, OSError) as exc:
            raise InputError(f"--course {course}: {exc}") from None
    else:
        terrain = course
    if isinstance(soil, str):
        try:
            soil = _soils.get(soil)
        except ValueError as exc:
            raise InputError(f"--soil {soil}: {exc}") from None
    law = soil if soil is not None else getattr(getattr(veh, "soil", None), "law", None)
    if law is not None:
        try:
            veh.check_soil_carries(law)
        except ValueError as exc:
            raise InputError(f"--soil: {exc}") from None
    out = check_out_folder(out, overwrite, earlier=earlier_results)
    return SimpleNamespace(vehicle=veh, terrain=terrain, soil=soil, out=out, snapshots=snaps, duration=duration,
                           sample_interval=sample_interval, step=step, settle_time=settle_time,
                           gif_interval=gif_interval, pressure_interval=pressure_interval, x_start=x_start,
                           torque_scale=torque_scale, segment_tolerance=segment_tolerance,
                           steering_source=steering_source)


def _check_model_options(veh: Any, soil_law: Any, *, soil_memory: bool, lumped_soil_width: bool) -> None:
    """The options that depend on the vehicle's model (2D or 3D), checked before any work.

    Raises
    ------
    InputError
        ``--soil-memory`` with a 3D vehicle (its sides have no soil memory yet);
        ``--lumped-soil-width`` with a 2D vehicle (it is lumped already) or a soil that is not
        a Bekker soil (the lumped width's law is Bekker's k_c / b).
    """
    from exudyn_twt.terramechanics import soils as _soils
    is_3d = getattr(veh, "model", "2d") == "3d"
    if soil_memory and is_3d:
        raise InputError(f"--soil-memory: the 3D model ({veh.name}) has no soil memory yet; run without it")
    if lumped_soil_width and not is_3d:
        raise InputError(f"--lumped-soil-width applies to a 3D vehicle; the {veh.name} is a 2D (lumped) model "
                         "already")
    if lumped_soil_width and soil_law is not None and not isinstance(soil_law, _soils.BekkerSoil):
        raise InputError(f"--lumped-soil-width: the lumped width's law is Bekker's k_c / b; "
                         f"{getattr(soil_law, 'name', soil_law)!r} is not a Bekker soil")


def _snapshot_plan(course, veh, duration: float, times, paper: bool, features=None) -> tuple[list, float, list]:
    """(course features, ground segment length [m], snapshots) of a run.

    Position snapshots (:data:`PAPER_SNAPSHOTS`) for a course with known features
    (``features``, else :func:`course_features`) unless ``paper`` is False; plus the
    explicit ``times``. Without either (a course without features, no times): two
    snapshots, at half the duration and at its end.
    """
    feats = list(course_features(course) if features is None else features)
    c = np.array([a.wheel_centre for a in veh.stations])
    length = float(np.hypot(*(c[0] - c[-1])))
    snaps = paper_snapshots(feats, length) if paper else []
    if times is not None:
        snaps += time_snapshots(times)
    elif not snaps and paper:
        snaps = time_snapshots([0.5 * duration, duration])
    return feats, length, snaps


# ---------------------------------------------------------------------------
# the run
# ---------------------------------------------------------------------------

class _StateReader:
    """The sampled states of the vehicle from one read of Exudyn's coordinate vectors.

    Equal to ``VehicleModel.node_state`` (reference + current coordinates of the node) for
    the hull, the roadwheels and the idler, at a fraction of its cost (two vector reads per
    sample instead of two node reads per node).
    """

    def __init__(self, model) -> None:
        mbs = model.mbs
        self.model = model
        self.sd = mbs.systemData
        self.loop = model.info.get("loop_handle")

        def idx(n):
            return np.asarray(mbs.systemData.GetNodeLTGODE2(n), dtype=np.int64)

        def ref(n):
            return np.asarray(mbs.GetNodeParameter(n, "referenceCoordinates"), dtype=float)

        nodes = model.nodes
        self.i_hull = idx(nodes["hull"])
        self.i_wheels = np.stack([idx(n) for n in nodes["wheels"]])
        self.i_idler = idx(nodes["idler"])
        self.r_hull = ref(nodes["hull"])
        self.r_wheels = np.stack([ref(n) for n in nodes["wheels"]])
        self.r_idler = ref(nodes["idler"])
        self.q = self.v = None

    def read(self) -> None:
        """Read the current ODE2 coordinates and velocities (once per sample)."""
        self.q = np.asarray(self.sd.GetODE2Coordinates(), dtype=float)
        self.v = np.asarray(self.sd.GetODE2Coordinates_t(), dtype=float)

    def hull(self) -> tuple[np.ndarray, np.ndarray]:
        """Hull (X, Z, phi) and velocities."""
        return self.r_hull + self.q[self.i_hull], self.v[self.i_hull]

    def hull_velocity(self) -> np.ndarray:
        """Hull velocities now (reads only the velocity vector)."""
        return np.asarray(self.sd.GetODE2Coordinates_t(), dtype=float)[self.i_hull]

    def wheels(self) -> tuple[np.ndarray, np.ndarray]:
        """(7, 3) roadwheel states and velocities, rear to front (new arrays)."""
        return self.r_wheels + self.q[self.i_wheels], self.v[self.i_wheels]

    def idler_x(self) -> float:
        return float(self.r_idler[0] + self.q[self.i_idler[0]])


@dataclass
class SideValues:
    """What a row takes of one ground segment (one track side, or the lumped 2D one).

    ``fz`` [N]: the vertical force on each roadwheel, station 1 (front) first; ``tension_min``,
    ``tension_max`` [N]: its loop's tension range; ``max_sinkage`` [m], ``max_pressure`` [Pa]:
    the largest under the segment; ``ground_fx``, ``ground_fz`` [N]: the soil's force on the track.
    """

    fz: np.ndarray
    tension_min: float
    tension_max: float
    max_sinkage: float
    max_pressure: float
    ground_fx: float
    ground_fz: float

    @classmethod
    def of(cls, sol, tension_range: tuple[float, float]) -> "SideValues":
        """The values of a ground segment's solution ``sol`` with its loop's (min, max) tension [N]."""
        g = sol.ground
        return cls(fz=sol.forces[::-1, 1],                 # rear-to-front -> station 1 (front) first
                   tension_min=tension_range[0], tension_max=tension_range[1],
                   max_sinkage=float(np.max(g.sinkage)) if g.sinkage.size else 0.0,
                   max_pressure=float(np.max(g.pressure)) if g.pressure.size else 0.0,
                   ground_fx=sol.ground_force[0], ground_fz=sol.ground_force[1])


def _base_row(t: float, hull: tuple[float, float, float, float], wheel4_z: float, v: SideValues,
              torque: float, idler_x: float) -> list[float]:
    """A row's 2D columns (:func:`_columns`): run time ``t`` [s], ``hull`` (X [m], Z [m], pitch
    [rad], speed [m/s]), the 4th roadwheel's Z [m], the ground segment's values ``v``, the
    sprocket torque [N m] and the idler's X relative to the hull CoM [m]."""
    return [_row_time(t), *hull, wheel4_z, *v.fz, v.tension_min, v.tension_max, torque, v.max_sinkage,
            v.ground_fx, v.ground_fz, idler_x, v.max_pressure]


@dataclass
class Sample:
    """One sample of a run: its timeseries ``row`` (the run's columns), the hull ``speed``
    [m/s], ``xc`` the drawn side's ground-segment centre X [m] (the snapshots' trigger), and
    ``sides``: per ground segment (suffix ``""`` in 2D, ``"_left"`` / ``"_right"`` in 3D), its
    roadwheel states and rates (7, 3) (X, Z, phi in its plane, rear to front) and its solution."""

    row: list
    speed: float
    xc: float
    sides: list


class PlanarProbe:
    """What a run reads of a planar model (:class:`~exudyn_twt.vehicles.vehicle_model.VehicleModel`)
    at a sample (:meth:`sample`), and the model's other run-facing parts: its settling release,
    its track stiffness, its solves for the summary, the drawn state (:meth:`frame`)."""

    kind = "2d"

    def __init__(self, model) -> None:
        self.model = model
        self._reader: _StateReader | None = None
        self._drawn = None

    @property
    def reader(self) -> _StateReader:
        """The model's :class:`_StateReader` (made at the first use)."""
        if self._reader is None:
            self._reader = _StateReader(self.model)
        return self._reader

    @property
    def track_EA(self) -> float:
        """The axial stiffness of the track [N] (Exudyn's Newton tolerance scales with it)."""
        return float(self.model.ground_segment.track.EA)

    @property
    def drawn_segment(self):
        """The ground segment drawn in the GIF."""
        return self.model.ground_segment

    def release(self) -> None:
        """Switch the settling dashpot off (t = 0)."""
        from exudyn_twt.vehicles.vehicle_model import release_settling
        release_settling(self.model)

    def hull_speed(self) -> float:
        """The hull's forward speed now [m/s] (the progress line during the settling)."""
        return float(self.reader.hull_velocity()[0])

    def solves(self) -> tuple[list, list, Any]:
        """(loop handles, ground segments, the track record) for the summary."""
        seg = self.model.ground_segment
        return [self.model.info["loop_handle"]], [seg], seg.track

    def sample(self, tr: float) -> Sample:
        """The state at run time ``tr`` [s]."""
        model, rd = self.model, self.reader
        rd.read()
        qh, vh = rd.hull()
        wq, wv = rd.wheels()
        loop_sol = rd.loop.last_solution
        sol = loop_sol.pieces[0] if hasattr(loop_sol, "pieces") else model.ground_piece.last_solution
        tension = loop_sol.tension_range() if hasattr(loop_sol, "tension_range") else model.loop_tensions()
        row = _base_row(tr, (qh[0], qh[1], qh[2], vh[0]), wq[3, 1], SideValues.of(sol, tension), model.drive_torque,
                        rd.idler_x() - qh[0])
        self._drawn = (wq, sol)
        return Sample(row=row, speed=float(vh[0]), xc=_segment_centre(wq), sides=[("", wq, wv, sol)])

    def frame(self, tr: float) -> dict:
        """The last sample's state for drawing (:func:`_frame`)."""
        wq, sol = self._drawn
        return _frame(self.model, tr, wq, sol)


def _probe(model):
    """The probe of a built model: :class:`PlanarProbe`, or for a 3D model
    :class:`exudyn_twt.runs.run_3d.SidesProbe`."""
    if getattr(model, "model", "2d") == "3d":
        from exudyn_twt.runs.run_3d import SidesProbe
        return SidesProbe(model)
    return PlanarProbe(model)


class VehicleRun:
    """One main-job run: build -> solve -> outputs (in the spirit of PyBaMM's ``Simulation``).

    ``VehicleRun(vehicle, course, soil, track, **options)`` checks every input
    (:func:`check_inputs`; the options are those of :func:`run`) and touches no file.
    Then:

    - :meth:`build`: the Exudyn model (:func:`~exudyn_twt.vehicles.vehicle_model.build_vehicle_model`)
      with the run's step callbacks installed; ``RunFailure`` if it cannot be built;
    - :meth:`solve`: creates the results folder (an earlier run's files only with
      ``overwrite``), integrates, and returns the status (``"ok"``, ``"interrupted"``,
      ``"failed"``); the step callback only copies the sampled state into memory
      (:attr:`rows`, the wheel states, pressure samples, frames); the buffered rows go to
      ``timeseries.csv`` every second of simulated time and at the end, ``wheels.npz`` and
      ``pressure.npz`` every 5 s and at the end, also after Ctrl-C or a failure;
    - :meth:`write_figures`: snapshots, figures and ``track.gif`` from the samples in memory;
    - :meth:`write_summary`: ``summary.json`` / ``summary.txt``.

    :attr:`summary` (computed from the in-memory samples) is available after
    :meth:`solve`; :meth:`run` does all of the above as :func:`run` does.
    """

    csv_flush_interval = 1.0
    """Simulated time between two writes of the buffered rows to timeseries.csv [s]."""
    npz_interval = 5.0
    """Simulated time between two rewrites of wheels.npz and pressure.npz [s]."""

    def __init__(self, vehicle: Any = "m1a1", course: Any = "profile4_like", soil: Any = None,
                 track: str = "adaptive", *, duration: float = DEFAULT_DURATION, out: str | Path = "twt-results",
                 sample_interval: float = DEFAULT_SAMPLE, step: float = DEFAULT_STEP,
                 settle_time: float = DEFAULT_SETTLE, snapshot_times=None, gif: bool = True,
                 gif_interval: float = 0.2, pressure_interval: float = 0.05, progress: bool = True,
                 spectrum_window: tuple[float, float] | None = None, figures: bool = True,
                 drive: str = "file", torque_scale: float = 1.0, x_start: float = 0.0, adaptive_step: bool = True,
                 model_hook=None, overwrite: bool = False, paper_snapshots: bool = True,
                 course_features: list | None = None, track_elements: int | None = None,
                 track_adaptive: bool | None = None, soil_memory: bool = False,
                 segment_tolerance: float | None = None, lumped_soil_width: bool = False,
                 steering: Any = None) -> None:
        inp = check_inputs(vehicle, course, soil, track, duration=duration, out=out, sample_interval=sample_interval,
                           step=step, settle_time=settle_time, snapshot_times=snapshot_times,
                           gif_interval=gif_interval, pressure_interval=pressure_interval,
                           spectrum_window=spectrum_window, drive=drive, torque_scale=torque_scale,
                           x_start=x_start, segment_tolerance=segment_tolerance, overwrite=overwrite,
                           steering=steering)
        self.inputs = inp
        self.out, self.vehicle = inp.out, inp.vehicle
        self.course, self.track, self.drive = course, track, drive
        self.duration, self.sample_interval = inp.duration, inp.sample_interval
        self.step, self.settle_time = inp.step, inp.settle_time
        self.gif, self.figures, self.spectrum_window = gif, figures, spectrum_window
        self.adaptive_step, self.model_hook, self.overwrite = adaptive_step, model_hook, overwrite
        self.track_elements, self.track_adaptive, self.soil_memory = track_elements, track_adaptive, soil_memory
        self.kind = getattr(inp.vehicle, "model", "2d")       # "2d" (pitch plane, lumped) or "3d" (two sides)
        self.lumped_soil_width = bool(lumped_soil_width)
        self.features, self.segment_length, snaps = _snapshot_plan(course, inp.vehicle, inp.duration, inp.snapshots,
                                                                   paper_snapshots, course_features)
        self.schedule = SnapshotSchedule(snaps)
        self.columns = _columns(len(inp.vehicle.stations), self.kind)
        self.progress = _Progress(inp.duration, inp.settle_time, inp.step, progress)
        soil_law = inp.soil if inp.soil is not None else getattr(getattr(inp.vehicle, "soil", None), "law", None)
        self.soil_name = getattr(soil_law, "name", None) or "the vehicle file's soil"
        _check_model_options(inp.vehicle, soil_law, soil_memory=soil_memory, lumped_soil_width=self.lumped_soil_width)
        if soil_memory:
            from exudyn_twt.terramechanics.soil_memory import SoilMemory
            try:
                SoilMemory().stiffness(soil_law)        # the soil's repeated-loading parameters
            except ValueError as exc:
                raise InputError(f"--soil-memory: {exc}") from None
        self.model = None
        self.status: str | None = None
        self.error: str | None = None
        self.summary: RunResult | None = None
        self.rows: list[list[float]] = []          # the timeseries rows as written (SAMPLE_COLUMNS)
        # wheels.npz / pressure.npz by their keys: t, then per ground segment (suffix "" in 2D,
        # "_left" / "_right" in 3D) q, qdot, segment_length, segment_tension / x, pressure, sinkage, nodes
        self.wheels: dict[str, list] = {"t": []}
        self.pressure: dict[str, list] = {"t": []}
        self._centre_x: list[float] = []          # the drawn ground segment's centre X at each row [m]
        self._probe = None
        self.gif_frames: list[dict] = []
        self.snapshot_frames: list = []
        self._csv_buffer: list[list[str]] = []
        self._csv = None
        self._reader: _StateReader | None = None
        self._pre_step_before = None
        self._interrupt = _Interrupt()
        self._released = False
        self._next = {"sample": 0.0, "press": 0.0, "gif": 0.0, "npz": self.npz_interval,
                      "csv": self.csv_flush_interval, "settle_note": -math.inf}
        self._t_run = -inp.settle_time
        self._stop_said = False
        self._t_wall0: float | None = None
        self._build_time: float = float("nan")
        self._compile = None                        # precompile.CompileReport of the build
        self._simulation_wall = math.nan            # the solve's wall time (settling included) [s]
        self._outputs_time = 0.0                    # snapshots, figures, GIF [s]
        self._solve_presses = 0                     # Ctrl-C presses when the solve's status was decided
        self._allocations: int | None = None

    # ------------------------------------------------------------------ build
    def build(self):
        """Build the Exudyn model and install the step callbacks; the model."""
        from exudyn_twt.vehicles.vehicle_model import build_vehicle_model

        inp, veh, track = self.inputs, self.vehicle, self.track
        self._t_wall0 = _time.perf_counter()
        course = self.course
        from exudyn_twt.element.precompile import ensure_compiled
        self._compile = ensure_compiled(progress=lambda text: self.progress.message(f"twt run: {text}"),
                                        three_d=self.kind == "3d")
        self.progress.message(f"twt run: building the {veh.name} model ({track} track, {self.soil_name}, course "
                              f"{course if isinstance(course, (str, Path)) else 'custom'}) ...")
        try:
            model = build_vehicle_model(veh, inp.terrain, inp.soil, track_variant=track,
                                        settle_time=self.settle_time,
                                        record_interval=max(self.sample_interval, 0.05), post_step=self._post_step,
                                        x_start=inp.x_start, track_elements=self.track_elements,
                                        track_adaptive=self.track_adaptive, segment_tolerance=inp.segment_tolerance,
                                        **({"soil_memory": True} if self.soil_memory else {}),
                                        **({"lumped_soil_width": True} if self.lumped_soil_width else {}))
        except Exception as exc:  # noqa: BLE001 - one line for the user; the cause is chained
            self.progress.close()
            raise RunFailure(f"building the {veh.name} model ({track} track on {self.soil_name}) failed: "
                             f"{type(exc).__name__}: {exc}") from exc
        self.model = model
        self._probe = _probe(model)
        # the model build, with the settling probe and (on a first run) the kernels' compilation
        self._build_time = _time.perf_counter() - self._t_wall0
        if self.model_hook is not None:
            self.model_hook(model)
        prev_pre = model.mbs.GetPreStepUserFunction()
        if isinstance(prev_pre, dict):             # Exudyn 1.13 returns {'function': f, 'type': 'Python'}
            prev_pre = prev_pre.get("function")
        self._pre_step_before = prev_pre if callable(prev_pre) else None
        model.mbs.SetPreStepUserFunction(self._pre_step)
        return model

    # ------------------------------------------------------------------ step callbacks
    def _pre_step(self, mbs_, t):
        try:
            dt = float(mbs_.sys["dynamicSolver"].it.currentStepSize)
        except Exception:  # noqa: BLE001
            dt = self.step
        self.progress.note(trial=(t, dt))
        prev = self._pre_step_before
        return True if prev is None else prev(mbs_, t)

    def _post_step(self, mbs, t):
        model = self.model
        if model is None:
            return True
        self.progress.note(t_sim=t)
        tr = t - self.settle_time
        self._t_run = tr
        nxt = self._next
        if not self._released and tr >= -1e-9:
            self._probe.release()
            self._released = True
        model.update_controller(t)
        # the sampling work only at sample times (every second step at the defaults)
        if tr >= nxt["sample"] - 1e-9:
            nxt["sample"] += self.sample_interval
            if nxt["sample"] <= tr + 1e-9:      # a step longer than the interval: a row every step
                nxt["sample"] = tr + self.sample_interval
            self._sample(model, tr)
            # files: the buffered rows every second, the arrays every 5 s of simulated time
            if tr >= nxt["csv"] - 1e-9:
                nxt["csv"] = tr + self.csv_flush_interval
                self._flush_rows()
            if tr >= nxt["npz"]:
                nxt["npz"] += self.npz_interval
                self.write_arrays(final=False)
        elif not self.rows and tr >= nxt["settle_note"]:
            # settling: the hull speed for the progress line, every 0.1 s
            nxt["settle_note"] = tr + 0.1
            self.progress.note(speed=self._probe.hull_speed())
        if self._interrupt.requested:
            if not self._stop_said:
                self._stop_said = True
                self.progress.say(f"twt run: Ctrl-C at t = {tr:.3f} s: stopping; writing the results computed so "
                                  "far (Ctrl-C again: skip the figures not yet drawn)")
            return False
        return True

    def _sample(self, model, tr: float) -> None:
        """Copy the state at run time ``tr`` [s] into the buffers (no file is written here)."""
        inp, probe = self.inputs, self._probe
        smp = probe.sample(tr)
        text = [f"{x:.9g}" for x in smp.row]
        self._csv_buffer.append(text)
        self.rows.append([float(x) for x in text])          # the values as the CSV holds them
        ws = self.wheels
        ws["t"].append(tr)
        for side, wq, wv, sol in smp.sides:
            for key, value in (("q", wq), ("qdot", wv), ("segment_length", float(sol.length)),
                               ("segment_tension", float(np.mean(sol.tension)))):
                ws.setdefault(key + side, []).append(value)
        self._centre_x.append(smp.xc)
        nxt = self._next
        if tr >= nxt["press"] - 1e-9:
            nxt["press"] += inp.pressure_interval
            p = self.pressure
            p["t"].append(tr)
            for side, _, _, sol in smp.sides:
                g = sol.ground
                for key, value in (("x", g.x), ("pressure", g.pressure), ("sinkage", g.sinkage),
                                   ("nodes", np.asarray(sol.nodes, float))):
                    p.setdefault(key + side, []).append(value.copy())
        if self.gif and tr >= nxt["gif"] - 1e-9:
            nxt["gif"] += inp.gif_interval
            self.gif_frames.append(probe.frame(tr))
        due = self.schedule.due(tr, smp.xc) if self.schedule.pending else ()
        if due and self.figures:
            # the state is kept (plain arrays); the drawing is done with the other figures
            frame = probe.frame(tr)
            self.snapshot_frames.extend((frame, snap) for snap in due)
        self.progress.note(speed=smp.speed)

    # ------------------------------------------------------------------ files
    def _open_results(self) -> None:
        """Create the results folder (removing an earlier run's files only with overwrite)
        and write the CSV header."""
        out = self.out
        out.mkdir(parents=True, exist_ok=True)
        if self.overwrite:
            for old in earlier_results(out):
                old.unlink()
        fh = open(out / "timeseries.csv", "w", newline="")
        self._csv = (fh, csv.writer(fh))
        self._csv[1].writerow(_csv_header(self.columns))
        fh.flush()

    def _flush_rows(self) -> None:
        """Append the buffered rows to timeseries.csv."""
        if self._csv is None or not self._csv_buffer:
            return
        fh, writer = self._csv
        writer.writerows(self._csv_buffer)
        fh.flush()
        self._csv_buffer.clear()

    def _close_csv(self) -> None:
        if self._csv is not None:
            self._flush_rows()
            self._csv[0].close()
            self._csv = None

    def write_arrays(self, final: bool = True) -> None:
        """(Re)write wheels.npz and pressure.npz from the samples so far.

        The checkpoints during the run (``final`` False) are written uncompressed: the
        compression of the growing arrays cost about 3 % of the default run's time; the
        last write compresses.
        """
        out = self.out
        savez = np.savez_compressed if final else np.savez
        w = self.wheels
        if w["t"]:
            # segment_length [m] (unstretched A-B length L of the ground segment) and
            # segment_tension [N] (its mean element tension) let a one-way replay start a
            # fresh segment with this run's amount of track and tension
            # (exudyn_twt.vehicles.vehicle_model.one_way_start_length); a 3D run has them per
            # side (q_left, ...) and segment_EA is one side's
            with _whole_or_absent(out / "wheels.npz") as path:
                savez(path, **{k: np.asarray(v) for k, v in w.items()},
                      segment_EA=float(self._probe.drawn_segment.track.EA))
        p = self.pressure
        if not p["t"]:
            return
        with _whole_or_absent(out / "pressure.npz") as path:
            savez(path, **{k: np.asarray(v) if k == "t" else _nan_padded(v, (2,)) if k.startswith("nodes")
                           else _nan_padded(v) for k, v in p.items()})

    def samples(self) -> dict[str, np.ndarray]:
        """The timeseries columns in memory (:data:`SAMPLE_COLUMNS`), equal to timeseries.csv
        (:func:`read_timeseries`)."""
        data = np.array(self.rows, dtype=float).reshape(len(self.rows), len(self.columns))
        return {c: data[:, i] for i, c in enumerate(self.columns)}

    # ------------------------------------------------------------------ solve
    def solve(self) -> str:
        """Integrate (building the model first if needed); the status."""
        import exudyn as exu
        import exudyn.solver as exu_solver

        from exudyn_twt.vehicles.vehicle_model import newton_absolute_tolerance, simulation_settings

        if self.status is not None:
            raise RuntimeError(f"VehicleRun.solve: this run is already solved (status {self.status!r}); "
                               "make a new VehicleRun")
        if self.model is None:
            self.build()
        model, out, prog = self.model, self.out, self.progress
        settle_time, step = self.settle_time, self.step
        ss = simulation_settings(settle_time + self.duration, step, adaptive=self.adaptive_step,
                                 absolute_tolerance=newton_absolute_tolerance(self._probe.track_EA))
        if getattr(model, "model", "2d") == "3d":
            from exudyn_twt.vehicles.model_3d import solver_settings_3d
            solver_settings_3d(ss)                  # sparse LU (the Jacobian stays per step)
        self._open_results()
        status, error = "ok", None
        # Exudyn warns about "large amount (N) of memory allocations" after a solve in which
        # its C++ side allocated more than 1e5 vectors/matrices, one or more per Newton step:
        # here the copies of what the track pieces' ObjectGenericODE2 user functions return
        # (about 2 vectors per force call, 3 matrices per Jacobian call), a cost inside the
        # measured wall time. The count goes to the summary instead.
        threshold = exu_solver.solverCheckMemoryAllocationsThreshold
        alloc0 = _alloc_counts(exu)
        with (contextlib.nullcontext() if self._interrupt._installed else self._interrupt):
            prog.start()
            try:
                exu_solver.solverCheckMemoryAllocationsThreshold = float("inf")
                with _SolverLog(exu, out / "solver.log"):
                    model.mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
            except BaseException as exc:  # noqa: BLE001 - report, save, stop
                # a third Ctrl-C raises inside a user function; Exudyn reports it as its own error
                if caused_by_interrupt(exc) or self._interrupt.presses >= 3:
                    status, error = "interrupted", "interrupted by the user (KeyboardInterrupt)"
                else:
                    status, error = "failed", _failure_message(model, exc, settle_time)
                if (out / "solver.log").exists():
                    error += f" (Exudyn's report: {out / 'solver.log'})"
            finally:
                self._simulation_wall = _time.perf_counter() - prog.t_solve
                exu_solver.solverCheckMemoryAllocationsThreshold = threshold
                prog.stop()
                self._close_csv()
            if status == "ok" and self._interrupt.requested:
                status = "interrupted"
                error = f"interrupted by the user (Ctrl-C) at t = {self._t_run:.3f} s"
            self._solve_presses = self._interrupt.presses
            alloc1 = _alloc_counts(exu)
            self._allocations = (None if alloc0 is None or alloc1 is None
                                 else max(b - a for a, b in zip(alloc0, alloc1)))
            self.write_arrays()
        self.status, self.error = status, error
        self.summary = self._summarise()
        return status

    def _summarise(self) -> RunResult:
        model, inp = self.model, self.inputs
        summary = _summarise(self.samples(), model, self.vehicle, self.status, self.error, self.duration,
                             self.track, self.course, self.step, self.settle_time, solves=self._probe.solves())
        if self.kind == "3d":
            summary.update(self._probe.summary(self.samples(), lumped_soil_width=self.lumped_soil_width))
            from exudyn_twt.runs.run_3d import path_summary
            st = self.vehicle.steering
            summary["steering"] = {**st.describe(), "source": inp.steering_source}
            if getattr(st, "follows_path", False):
                summary.update(path_summary(st, self.samples()))
        summary["drive"] = self.drive if inp.torque_scale == 1.0 else f"{self.drive} x {inp.torque_scale:g}"
        summary.update(self._times())
        # the kernels' compilation (part of the build; 0 when they came from the disk cache)
        rep = self._compile
        summary["compile_time"] = float(rep.seconds) if rep is not None and rep.did_compile else 0.0
        summary["kernels_compiled"] = int(rep.compiled) if rep is not None else 0
        if self.soil_memory:
            summary["soil_memory"] = True
        if summary["simulated_time"] >= 3.0 and summary["distance"] < 0.1:
            summary["warning"] = (
                f"the vehicle did not break away from rest (moved {summary['distance']:.3f} m in "
                f"{summary['simulated_time']:.1f} s): with the pitch track the roadwheels sit between pins and the "
                "drive must exceed the cogging resistance; try --drive speed or --torque-scale 1.5")
        try:
            it = model.mbs.sys["dynamicSolver"].it
            summary["steps"] = int(round((self._t_run + self.settle_time) / self.step))
            summary["newton_per_step"] = float(it.newtonStepsCount) / max(1, summary["steps"])
        except Exception:  # noqa: BLE001
            pass
        if self._allocations is not None:
            summary["exudyn_allocations"] = int(self._allocations)
        return summary

    def _times(self) -> dict[str, float]:
        """The wall times of the run so far [s] and its real-time factor (the summary's)."""
        integrated = max(self._t_run + self.settle_time, 0.0)
        return {"build_time": float(self._build_time), "simulation_wall_time": float(self._simulation_wall),
                "integrated_time": float(integrated),
                "real_time_factor": float(self._simulation_wall / integrated) if integrated > 0 else math.nan,
                "outputs_time": float(self._outputs_time),
                "wall_time": float(self._build_time + self._simulation_wall + self._outputs_time)}

    # ------------------------------------------------------------------ outputs
    def write_figures(self) -> None:
        """Snapshots, figures and track.gif from the samples in memory (after :meth:`solve`).

        Ctrl-C while they are drawn (a press after those the solve saw) skips the rest: the
        run's status becomes ``"interrupted"`` (unless it failed) and the summary names what
        was not written (``outputs_skipped``). A file is whole or absent: track.gif is written
        under a temporary name and renamed when complete.
        """
        if self.summary is None:
            raise RuntimeError("VehicleRun.write_figures: solve() first")
        prog, summary, schedule, out, interrupt = self.progress, self.summary, self.schedule, self.out, self._interrupt
        t_out = _time.perf_counter()

        def stop() -> bool:
            return interrupt.presses > self._solve_presses

        frames = self.snapshot_frames
        skipped, started = [], []

        def drawing(k, n, snap):
            started.append(k)
            prog.message(f"twt run: drawing snapshot {k + 1} / {n} ({snap.name}) ...")

        with (contextlib.nullcontext() if interrupt._installed else interrupt):
            interrupt.escalate = False
            try:
                terrain = getattr(self.model, "terrains", None) or getattr(self.model, "terrain", None) \
                    or self.inputs.terrain
                taken, errors = draw_snapshots(out, terrain, frames, progress=drawing, stop=stop)
                schedule.taken.extend(taken)
                not_drawn = [snap.name for _, snap in frames[len(started):]]
                skipped += [f"{name}.png" for name in not_drawn]
                summary["snapshots"] = schedule.taken
                summary["snapshots_not_taken"] = schedule.not_taken() + [
                    {"name": name, "reason": "skipped (Ctrl-C)"} for name in not_drawn]
                if errors:
                    summary["snapshot_errors"] = errors
                try:
                    if stop():
                        skipped += FIGURE_FILES
                    else:
                        prog.message("twt run: writing the figures ...")
                        centre_x = np.asarray(self._centre_x) if self._centre_x else None
                        _figures(out, self.vehicle, summary, self.spectrum_window, self.features,
                                 self.segment_length, schedule.taken, data=self.samples(), centre_x=centre_x)
                    if self.gif and self.gif_frames:
                        if stop():
                            raise _Skipped()

                        def frame_done(i, total):
                            if stop():
                                raise _Skipped()
                            prog.message(f"twt run: writing track.gif, frame {i + 1} / {total} ...")

                        prog.message(f"twt run: writing track.gif ({len(self.gif_frames)} frames) ...")
                        _gif(out, self.model, self.gif_frames, progress=frame_done)
                except _Skipped:
                    skipped.append("track.gif")
                except Exception as exc:  # noqa: BLE001 - figures must not hide the results
                    summary["figure_error"] = f"{type(exc).__name__}: {exc}"
            finally:
                interrupt.escalate = True
        if skipped:
            summary["outputs_skipped"] = skipped
            summary.setdefault("figure_error", f"skipped after Ctrl-C: {', '.join(skipped)}")
            if self.status == "ok":
                self.status = summary["status"] = "interrupted"
                self.error = summary["error"] = "interrupted by the user (Ctrl-C) while the outputs were written"
        self._outputs_time = _time.perf_counter() - t_out

    def write_summary(self) -> None:
        """summary.json and summary.txt (after :meth:`solve`), with the wall times so far."""
        if self.summary is None:
            raise RuntimeError("VehicleRun.write_summary: solve() first")
        self.summary.update(self._times())
        _write_summary(self.out, self.summary)

    def run(self) -> RunResult:
        """build, solve, figures (if enabled), summary files; the summary."""
        self.build()
        with self._interrupt:        # Ctrl-C counted (not raised) through the outputs too
            self.solve()
            self.progress.newline()
            if self.figures:
                self.write_figures()
            self.write_summary()
            if self.figures:
                skipped = self.summary.get("outputs_skipped")
                self.progress.message(
                    f"twt run: outputs written in {self._outputs_time:.1f} s; not written (Ctrl-C): {', '.join(skipped)}"
                    if skipped else f"twt run: figures{' and track.gif' if self.gif and self.gif_frames else ''}"
                                    f" written in {self._outputs_time:.1f} s")
        self.progress.close()
        return self.summary




def run(vehicle: Any = "m1a1", course: Any = "profile4_like", soil: Any = None, track: str = "adaptive", *,
        duration: float = DEFAULT_DURATION, out: str | Path = "twt-results", sample_interval: float = DEFAULT_SAMPLE,
        step: float = DEFAULT_STEP, settle_time: float = DEFAULT_SETTLE, snapshot_times=None, gif: bool = True,
        gif_interval: float = 0.2, pressure_interval: float = 0.05, progress: bool = True,
        spectrum_window: tuple[float, float] | None = None, figures: bool = True,
        drive: str = "file", torque_scale: float = 1.0, x_start: float = 0.0, adaptive_step: bool = True,
        model_hook=None, overwrite: bool = False, paper_snapshots: bool = True,
        course_features: list | None = None, track_elements: int | None = None,
        track_adaptive: bool | None = None, soil_memory: bool = False,
        segment_tolerance: float | None = None, lumped_soil_width: bool = False,
        steering: Any = None) -> RunResult:
    """Run the full vehicle and write the results folder (see the module docstring).

    Every input is checked (:func:`check_inputs`) before the results folder is created
    or touched; a folder that holds an earlier run's results is refused unless
    ``overwrite`` (then that run's files are deleted first, other files are kept).
    Ctrl-C stops the solve after the current step; the rows computed so far, the
    figures and the summary are written with status ``"interrupted"``.

    Snapshots: the paper's Figs. 13-16 (:data:`PAPER_SNAPSHOTS`) are taken when the ground
    segment's centre first passes their positions on the course (for ``profile4_like``
    or ``course_features``, a list of :class:`~exudyn_twt.terramechanics.courses.Feature`); unless
    ``paper_snapshots`` is False; ``snapshot_times`` [s] add snapshots at those times.
    A snapshot the run does not reach is listed in the summary (``snapshots_not_taken``).

    soil_memory: the ground segment keeps a soil memory (Wong's repeated loading, docs/theory.md
    "Soil memory"; the segment then solves on the slower Python reference path); the soil
    needs ``unload_k0``/``unload_Au``.

    drive: ``"file"`` (the vehicle file's drive, torque profile times ``torque_scale``)
    or ``"speed"`` (:data:`SPEED_DRIVE`: PI speed controller on the planned speed
    history of the course, 0.367 m/s^2 up to 11 m/s).

    track_elements, track_adaptive: overrides of the track variant's band element count
    and mesh mode (:func:`exudyn_twt.vehicles.vehicle_model.make_track`; None: the variant's own).

    segment_tolerance: the ground segment's internal Newton tolerance on the relative
    residual, 0 < value < 1 (None: the segment's default 1e-10); the summary records the one
    used as ``internal_tolerance``.

    A 3D vehicle (``vehicle="m1a1_3d"``, a file with ``[vehicle] model = "3d"``) runs its two
    track sides (:mod:`exudyn_twt.vehicles.model_3d`); its outputs are the 2D run's, summed
    over the sides, plus per-side and hull-motion columns (docs/vehicle-run.md, "The 3D run").
    lumped_soil_width (3D only): each side takes the planar model's soil law at the lumped
    width (k_c / (2 b)), so a straight run equals the 2D run.
    steering (3D only): None (the vehicle file's ``[steering]``), a dict of the options
    ``path``, ``lookahead``, ``speed_ratio``, ``torque_split`` (at most one of ``path``,
    ``speed_ratio``, ``torque_split``; :func:`exudyn_twt.runs.run_3d.choose_steering`) or a
    steering record (``TorqueSplit``, ``SpeedRatio``, ``PurePursuit``); the summary's
    ``steering`` records it, and a pure-pursuit run the hull's error from the path
    (``path_error_initial``, ``path_error_final``, ``path_error_max``, ``path_error_max_after_approach``).

    Returns the summary (also in ``summary.json``); ``summary["status"]`` is ``"ok"``,
    ``"interrupted"`` or ``"failed"`` (with ``summary["error"]``).

    Raises
    ------
    InputError
        A bad input (nothing written).
    RunFailure
        The vehicle model could not be built (e.g. its static equilibrium on the soil
        was not found); nothing written.
    """
    return VehicleRun(vehicle, course, soil, track, duration=duration, out=out, sample_interval=sample_interval,
                      step=step, settle_time=settle_time, snapshot_times=snapshot_times, gif=gif,
                      gif_interval=gif_interval, pressure_interval=pressure_interval, progress=progress,
                      spectrum_window=spectrum_window, figures=figures, drive=drive, torque_scale=torque_scale,
                      x_start=x_start, adaptive_step=adaptive_step, model_hook=model_hook, overwrite=overwrite,
                      paper_snapshots=paper_snapshots, course_features=course_features,
                      track_elements=track_elements, track_adaptive=track_adaptive, soil_memory=soil_memory,
                      segment_tolerance=segment_tolerance, lumped_soil_width=lumped_soil_width,
                      steering=steering).run()


class _Skipped(Exception):
    """A figure skipped at the user's request (Ctrl-C)."""


@contextlib.contextmanager
def _whole_or_absent(path: Path):
    """A temporary name next to ``path`` (``<stem>.partial<suffix>``) to write to: renamed
    to ``path`` when the block completes, removed if it raises, so ``path`` is never left
    half written (an earlier complete ``path`` stays until the new one is whole)."""
    tmp = path.with_name(f"{path.stem}.partial{path.suffix}")
    try:
        yield tmp
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    os.replace(tmp, path)


def _alloc_counts(exu) -> list[int] | None:
    """Exudyn's counts of new arrays, vectors and matrices so far (None if unavailable)."""
    try:
        st = exu.special.InfoStat(False)
        return [int(st[0]), int(st[2]), int(st[4])]
    except Exception:  # noqa: BLE001
        return None


class _SolverLog:
    """Exudyn's console output (its failure report) into ``path`` while active.

    An empty log is removed on exit.
    """

    def __init__(self, exu, path: Path) -> None:
        self.exu, self.path = exu, path
        self._console = None

    def __enter__(self) -> "_SolverLog":
        cfg = getattr(self.exu, "config", None)
        try:
            self.exu.SetWriteToFile(str(self.path), True, False, True)
            if cfg is not None and hasattr(cfg, "printToConsole"):
                self._console = cfg.printToConsole
                cfg.printToConsole = False
        except Exception:  # noqa: BLE001 - the log is a convenience
            pass
        return self

    def __exit__(self, *exc: Any) -> None:
        cfg = getattr(self.exu, "config", None)
        try:
            if self._console is not None:
                cfg.printToConsole = self._console
            self.exu.SetWriteToFile("", False)
        except Exception:  # noqa: BLE001
            pass
        try:
            if self.path.exists() and not self.path.read_text(errors="replace").strip():
                self.path.unlink()
        except OSError:
            pass


SPEED_DRIVE = {"template": "SpeedController", "time": [0.0, 30.0, 600.0], "speed": [0.0, 11.0, 11.0],
               "kp": 2.0e4, "ki": 1.0e4, "torque_limit": 2.0e4}
"""The ``--drive speed`` controller: the course's planned speed history (a = 0.367 m/s^2)."""


def _drive_variant(veh, drive: str, torque_scale: float):
    if drive == "speed":
        return veh.with_drive(dict(SPEED_DRIVE))
    if drive != "file":
        raise ValueError(f"drive must be 'file' or 'speed', got {drive!r}")
    if torque_scale != 1.0:
        d = veh.drive
        if not hasattr(d, "torque"):
            raise ValueError("torque_scale needs a TorqueProfile drive")
        return veh.with_drive({"template": "TorqueProfile", "time": list(d.time),
                               "torque": [float(x) * torque_scale for x in d.torque]})
    return veh


def _failure_message(model, exc: BaseException, settle_time: float) -> str:
    """Name the time, the element and the residual of a failure."""
    for h in model.handles():
        err = h.last_error
        if err is not None:
            return (f"track element '{err.name}' failed at t = {err.time - settle_time:.4f} s "
                    f"(Exudyn time {err.time:.4f} s), residual = "
                    f"{'unknown' if err.residual is None else format(err.residual, '.3e')}: {err}")
    mbs = model.mbs
    try:
        t = float(mbs.systemData.GetTime())
    except Exception:  # noqa: BLE001
        t = float("nan")
    res = None
    solver = mbs.sys.get("dynamicSolver")
    for attr in ("newton", "conv"):
        obj = getattr(solver, attr, None)
        for name in ("residual", "lastResidual", "errorCoordinate"):
            val = getattr(obj, name, None) if obj is not None else None
            if isinstance(val, (int, float)):
                res = float(val)
                break
        if res is not None:
            break
    text = str(exc).strip().splitlines()
    head = text[-1] if text else type(exc).__name__
    return (f"Exudyn solver failed at t = {t - settle_time:.4f} s (Exudyn time {t:.4f} s), element: "
            f"the Exudyn system (Newton), residual = {'unknown' if res is None else format(res, '.3e')}: "
            f"{type(exc).__name__}: {head[:400]}")


def read_timeseries(path: str | Path) -> dict[str, np.ndarray]:
    """The columns of a run's ``timeseries.csv`` by their names without the unit
    (``Fz_station4_N`` -> ``Fz_station4``, as :meth:`VehicleRun.samples` names them).

    Parameters
    ----------
    path : str or pathlib.Path
        The file.

    Returns
    -------
    dict of str to numpy.ndarray
        One array per column, in SI units; a column whose name carries no known unit
        suffix keeps its name (the unitless header of earlier versions reads the same).
    """
    with open(path) as f:
        rows = list(csv.reader(f))
    names = [_column_key(c) for c in rows[0]] if rows else []
    if len(rows) < 2:
        return {c: np.zeros(0) for c in names}
    data = np.array(rows[1:], dtype=float)
    return {c: data[:, i] for i, c in enumerate(names)}


def _column_key(header: str) -> str:
    """The in-memory name of a ``timeseries.csv`` column (its unit suffix removed)."""
    for unit in set(_UNITS.values()):
        name = header.removesuffix("_" + unit)
        if name != header and _unit(name) == unit:
            return name
    return header


def _summarise(d, model, veh, status, error, duration, track, course, step, settle_time,
               solves: tuple[list, list, Any] | None = None) -> RunResult:
    """The summary of a run from its timeseries columns ``d`` (:meth:`VehicleRun.samples`);
    the wall times and the real-time factor are added by :meth:`VehicleRun._times`.

    ``solves``: (loop handles, ground segments, track record) whose counters the summary
    reports (:meth:`PlanarProbe.solves`; default: the planar model's one loop). Over the two
    sides of a 3D model: the worst residual, the most iterations and the rejected steps (each
    loop sees every rejected Exudyn step) are the larger side's, the solve counts the sums.
    """
    t = d.get("t", np.zeros(0))
    st = model.element_stats()
    loops, segs, track_record = PlanarProbe(model).solves() if solves is None else solves
    seg = segs[0]
    fallbacks: dict[str, int] = {}
    for sg in segs:
        for k, v in sg.stats.fallbacks.items():
            fallbacks[str(k)] = fallbacks.get(str(k), 0) + int(v)
    simulated = float(t[-1]) if t.size else 0.0
    fz4 = d.get("Fz_station4", np.zeros(0))
    s = RunResult(
        status=status, error=error, vehicle=veh.name, model=getattr(model, "model", "2d"),
        course=str(course if isinstance(course, str) else "custom"),
        soil=getattr(model.soil, "name", str(model.soil)), track=track, duration_requested=duration,
        simulated_time=simulated, samples=int(t.size), step=step, settle_time=settle_time,
        max_speed=float(np.max(d["speed"])) if t.size else float("nan"),
        final_speed=float(d["speed"][-1]) if t.size else float("nan"),
        distance=float(d["hull_x"][-1] - d["hull_x"][0]) if t.size else float("nan"),
        wheel4_peak_force=float(np.max(fz4)) if t.size else float("nan"),
        wheel4_rms_force=float(np.sqrt(np.mean(fz4 ** 2))) if t.size else float("nan"),
        wheel4_rms_fluctuation=float(np.std(fz4)) if t.size else float("nan"),
        max_sinkage=float(np.max(d["max_sinkage"])) if t.size else float("nan"),
        tension_min=float(np.min(d["tension_min"])) if t.size else float("nan"),
        tension_max=float(np.max(d["tension_max"])) if t.size else float("nan"),
        element_calls=int(st["segment_solves"]), element_time=float(st["segment_time"]),
        span_calls=int(st["span_solves"]), span_time=float(st["span_time"]),
        static_tension=float(model.info["static_tension"]),
        # what lets the ground segment carry compression (tension_min < 0): its bending
        pin_stiffness=None if track_record.pitch is None else float(track_record.pin_stiffness),
        bending_stiffness=None if track_record.pitch is not None else float(track_record.bending_stiffness),
        # every internal solve converges to its tolerance or the run stops: no accepted
        # inexact solves, stand-ins or retries exist; these say how the solves got there
        worst_committed_residual=float(max(lp.stats.worst_residual for lp in loops)),
        internal_tolerance=float(seg.tolerance),
        rejected_steps=int(max(lp.stats.rejected_steps for lp in loops)),
        max_internal_iterations=int(max(lp.stats.max_iterations for lp in loops)),
        segment_fast_solves=int(sum(sg.stats.fast for sg in segs)),
        segment_reference_solves=int(sum(sg.stats.reference for sg in segs)),
        # why compiled solves handed over to the reference path (core.compiled.FALLBACK_REASONS)
        segment_fallbacks=dict(sorted(fallbacks.items())),
        # compiled solves Newton alone did not converge and the compiled continuation did
        segment_continuations=int(sum(sg.stats.continuations for sg in segs)),
        segment_stability_checks=int(sum(sg.stats.stability_checks for sg in segs)),
        segment_saddles_left=int(sum(sg.stats.saddles_left for sg in segs)),
    )
    return s


def _tension_note(s: dict) -> str:
    """Why the track tension's range may be negative (the summary's tension line)."""
    if not s["tension_min"] < 0:
        return ""
    if s.get("pin_stiffness"):
        what = f"the pins' bending stiffness, {s['pin_stiffness']:g} N m/rad"
    elif s.get("bending_stiffness"):
        what = f"the band's bending stiffness, {s['bending_stiffness']:g} N m^2"
    else:
        return "; negative: the slack string's soft compression (a regularisation, docs/theory.md Sec. 3)"
    return f"; negative: compression, which the track carries through {what} (docs/theory.md Sec. 13)"


def _gs(values) -> str:
    """Numbers as ``[a, b, ...]`` in ``%g`` (summary.txt)."""
    return "[" + ", ".join(f"{float(v):g}" for v in values) + "]"


def _write_summary(out: Path, s: dict) -> None:
    with _whole_or_absent(out / "summary.json") as path:
        path.write_text(json.dumps(s, indent=2, default=float))
    lines = [f"{k:24s} {v}" for k, v in s.items()]
    converged = ("the committed solves converged before the failure" if s["status"] == "failed"
                 else "every solve converged")
    nice = [
        f"status                   {s['status']}" + (f": {s['error']}" if s.get("error") else "")
        + (f" (warning: {s['warning']})" if s.get("warning") else ""),
        f"simulated                {s['simulated_time']:.3f} s of {s['duration_requested']:g} s "
        f"({s['vehicle']}, {s['track']} track, {s['soil']}, course {s['course']})",
        f"max speed                {s['max_speed']:.3f} m/s ({s['max_speed'] / 0.44704:.2f} mph)",
        f"4th-wheel F_Z            peak {s['wheel4_peak_force'] / 1e3:.1f} kN, RMS {s['wheel4_rms_force'] / 1e3:.1f} kN"
        f" (fluctuation RMS {s['wheel4_rms_fluctuation'] / 1e3:.1f} kN)",
        f"max sinkage              {1e3 * s['max_sinkage']:.1f} mm",
        f"track tension            {s['tension_min'] / 1e3:.1f} .. {s['tension_max'] / 1e3:.1f} kN "
        f"(static {s['static_tension'] / 1e3:.1f} kN{_tension_note(s)})",
        f"wall time                {s['wall_time']:.1f} s: "
        f"model build {s['build_time']:.1f} s"
        + (f" (of which {s['compile_time']:.1f} s compiling the kernels: a first run on this numba cache)"
           if s.get("compile_time", 0.0) > 0.0 else "")
        + f", simulation {s['simulation_wall_time']:.1f} s, figures and GIF {s['outputs_time']:.1f} s",
        f"real-time factor         {s['real_time_factor']:.2f} = simulation wall time / simulated time "
        f"({s['simulation_wall_time']:.1f} s / {s['integrated_time']:.2f} s, the {s['settle_time']:g} s settling "
        "included; below 1: faster than real time)",
        f"super-element            {s['element_calls']} solves, {s['element_time']:.1f} s; "
        f"spans {s['span_calls']} solves, {s['span_time']:.1f} s",
        f"internal solves          {converged}: worst committed residual {s['worst_committed_residual']:.2e}, "
        f"within its bound (the tolerance {s['internal_tolerance']:.0e} or, above it, the solve's round-off "
        f"floor); {s['rejected_steps']} rejected steps",
    ]
    if s.get("model") == "3d":
        nice.append(f"hull motion (3D)         max |roll| {math.degrees(s['roll_max']):.3g} deg, max |yaw rate| "
                    f"{math.degrees(s['yaw_rate_max']):.3g} deg/s, lateral drift {1e3 * s['lateral_drift']:.3g} mm; "
                    f"snapshots and GIF: {s['drawn_side']}")
        st = s.get("steering") or {}
        if st:
            what = {"PurePursuit": lambda: f"pure pursuit on {st['path']} (lookahead {st['lookahead']:g} m, "
                                           f"ratio within 1/{st['max_ratio']:g} .. {st['max_ratio']:g})",
                    "SpeedRatio": lambda: f"sprocket speed ratio K at t = {_gs(st['time'])} s: {_gs(st['ratio'])}",
                    "TorqueSplit": lambda: f"torque split at t = {_gs(st['time'])} s: {_gs(st['split'])}"}
            text = what.get(st.get("template"), lambda: str(st.get("template")))()
            nice.append(f"steering                 {text} ({st.get('source')})")
            if "path_error_max" in s:
                nice.append(f"path error               {s['path_error_initial']:.3f} m at t = 0, "
                            f"{s['path_error_final']:.3f} m at the end, max |error| {s['path_error_max']:.3f} m "
                            f"({s['path_error_max_after_approach']:.3f} m after the first quarter)")
    if s.get("outputs_skipped"):
        nice.append(f"not written (Ctrl-C)     {', '.join(s['outputs_skipped'])}")
    if "snapshots" in s:
        taken = ", ".join(f"{r['name']} (t = {r['t']:.2f} s)" for r in s["snapshots"]) or "none"
        nice.append(f"snapshots                {taken}")
        if s.get("snapshots_not_taken"):
            nice.append("snapshots not taken      " + "; ".join(f"{r['name']}: {r['reason']}"
                                                           for r in s["snapshots_not_taken"]))
    with _whole_or_absent(out / "summary.txt") as path:
        path.write_text("\n".join(nice) + "\n\nall values:\n" + "\n".join(lines) + "\n")


# ---------------------------------------------------------------------------
# snapshots (paper Figs. 13-16), triggered by position
# ---------------------------------------------------------------------------

PAPER_SNAPSHOTS = (
    # file stem, figure, course feature, phase, zoom on the front two roadwheels
    ("fig13a_broad_bump_ascending", "13a", "broad bump", "ascending", False),
    ("fig13b_broad_bump_summit", "13b", "broad bump", "summit", False),
    ("fig13c_broad_bump_descending", "13c", "broad bump", "descending", False),
    ("fig14_small_bumps", "14", "small bumps", "middle", False),
    ("fig15a_last_bump_ascending", "15a", "last bump", "ascending", False),
    ("fig15b_last_bump_summit", "15b", "last bump", "summit", False),
    ("fig15c_last_bump_descending", "15c", "last bump", "descending", False),
    ("fig16_front_wheels_broad_bump_ascending", "16", "broad bump", "ascending", True),
)
"""The paper's snapshot figures: each is taken when the ground segment's centre (the
midpoint of the rear and front roadwheel centres, at the hull CoM in the design frame)
first passes the feature's trigger position (:func:`snapshot_position`)."""

FIGURE_WINDOWS = (("Fig. 13", "broad bump"), ("Fig. 14", "small bumps"), ("Fig. 15", "last bump"))
"""Windows marked on the 4th-wheel force figure: from the front roadwheel reaching the
feature to the rear roadwheel leaving it."""


@dataclass(frozen=True)
class Snapshot:
    """One snapshot to take during a run.

    ``x``: taken at the first sample at which the ground segment's centre X is >= x
    [m] (position trigger); ``t``: at the first sample at t >= this time [s].
    """

    name: str
    title: str
    figure: str = ""
    x: float | None = None
    t: float | None = None
    zoom: bool = False
    feature: str = ""
    phase: str = ""


def _flanks(feature) -> tuple[tuple[float, float], tuple[float, float]]:
    if feature.shape == "trapezoid":
        return (feature.start, feature.start + feature.ramp), (feature.end - feature.ramp, feature.end)
    return (feature.start, feature.centre), (feature.centre, feature.end)


def snapshot_position(feature, phase: str, segment_length: float) -> float:
    """Trigger X [m] of the ground segment's centre for a snapshot of ``feature``.

    ``"ascending"``: the segment's front half centred on the rising flank (centre X =
    middle of the flank - L/4); ``"descending"``: its rear half centred on the falling
    flank (+ L/4); ``"summit"`` / ``"middle"``: the segment centred on the feature's
    centre (crest of a bump, middle of a train). Flanks: raised cosine start..crest and
    crest..end; trapezoid: its ramps.
    """
    rise, fall = _flanks(feature)
    q = 0.25 * float(segment_length)
    if phase == "ascending":
        return 0.5 * (rise[0] + rise[1]) - q
    if phase == "descending":
        return 0.5 * (fall[0] + fall[1]) + q
    if phase in ("summit", "middle"):
        return float(feature.centre)
    raise ValueError(f"phase must be ascending, summit, middle or descending, got {phase!r}")


def course_features(course: Any) -> list:
    """The features of a course known by name (``profile4_like``, or its shipped CSV), else []."""
    from exudyn_twt.terramechanics.courses import COURSE_DEFAULTS, profile4_like_features
    if not isinstance(course, (str, Path)):
        return []
    key = str(course).strip().lower().replace("-", "_").replace(" ", "_")
    p = Path(str(course))
    shipped = False
    if p.name == "profile4_like.csv":
        from exudyn_twt.support._paths import models_dir
        try:
            shipped = (not p.exists() and p.name == str(course)) or \
                p.resolve() == (models_dir() / "courses" / "profile4_like.csv").resolve()
        except OSError:
            shipped = False
    if key != "profile4_like" and not shipped:
        return []
    opts = {k: v for k, v in COURSE_DEFAULTS["profile4_like"].items() if k not in ("dx", "run_in", "run_out")}
    return profile4_like_features(**opts)


def paper_snapshots(features, segment_length: float) -> list[Snapshot]:
    """The :data:`PAPER_SNAPSHOTS` whose feature is among ``features`` (by name)."""
    by_name = {f.name: f for f in features}
    out = []
    for stem, fig, fname, phase, zoom in PAPER_SNAPSHOTS:
        f = by_name.get(fname)
        if f is None:
            continue
        what = "front two roadwheels, " if zoom else ""
        out.append(Snapshot(stem, f"Fig. {fig}: {what}{fname}, {phase}", fig,
                            x=snapshot_position(f, phase, segment_length), zoom=zoom, feature=fname, phase=phase))
    return out


def time_snapshots(times) -> list[Snapshot]:
    """Snapshots at explicit times [s] (``--snapshots``), named ``snapshot_tXX.XX``."""
    return [Snapshot(f"snapshot_t{t:05.2f}", f"snapshot at t = {t:.2f} s", t=float(t)) for t in sorted(times)]


class SnapshotSchedule:
    """Which snapshots are due at a sample; what was taken and what was not.

    A position snapshot is due at the first sample whose segment-centre X is >= its
    ``x``; one whose ``x`` lies behind the first sample's position is never due (the
    run started past it). A time snapshot is due at the first sample at t >= its ``t``.
    """

    def __init__(self, snapshots) -> None:
        self.pending: list[Snapshot] = list(snapshots)
        self.passed_at_start: list[Snapshot] = []
        self.taken: list[dict] = []
        self._first = True

    def due(self, t: float, x: float) -> list[Snapshot]:
        """The snapshots due at a sample at time ``t`` [s] and segment-centre X ``x`` [m] (removed)."""
        now = []
        for s in list(self.pending):
            if s.x is not None:
                hit = x >= s.x - 1e-9
                if hit and self._first and x > s.x + 1e-6:
                    self.pending.remove(s)
                    self.passed_at_start.append(s)
                    continue
            else:
                hit = t >= s.t - 1e-9
            if hit:
                self.pending.remove(s)
                now.append(s)
        self._first = False
        return now

    def not_taken(self) -> list[dict]:
        """The snapshots not taken, with the reason (the summary's ``snapshots_not_taken``)."""
        out = []
        for s in self.passed_at_start:
            out.append({"name": s.name, "trigger_x": s.x, "reason": "the run started past its position"})
        for s in self.pending:
            if s.x is not None:
                out.append({"name": s.name, "trigger_x": s.x, "reason": "the run ended before the segment centre "
                            f"reached X = {s.x:.2f} m"})
            else:
                out.append({"name": s.name, "trigger_t": s.t, "reason": "the run ended before this time"})
        return out


def _row_time(t: float) -> float:
    """A sample's run time [s] as ``timeseries.csv`` holds it: rounded to 1e-9 s, and 0
    rather than -0 (the run time is Exudyn's time minus the settling, -1e-13 s at t = 0)."""
    return round(t, 9) + 0.0


def _segment_centre(wq) -> float:
    """X of the ground segment's centre: midpoint of the rear and front roadwheel centres."""
    return 0.5 * float(wq[0, 0] + wq[-1, 0])


# ---------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------

def _frame(model, tr, wq, sol) -> dict:
    """A sampled vehicle state for drawing (snapshots, GIF): plain arrays, no model."""
    others = [model.node_state(model.nodes[k])[0] for k in ("idler", "sprocket")]
    others += [model.node_state(n)[0] for n in model.nodes["rollers"]]
    radii = [model.vehicle.idler.radius, model.vehicle.sprocket.radius]
    radii += [r.radius for r in model.vehicle.support_rollers]
    hull, hull_v = model.hull_state()
    seg = model.ground_segment
    spans = [np.asarray(h.last_solution.nodes, float).copy() for _, h in model.spans if h.last_solution is not None]
    return {"t": tr, "q": wq.copy(), "nodes": np.asarray(sol.nodes, float).copy(),
            "gx": sol.ground.x.copy(), "gp": sol.ground.pressure.copy(), "gs": sol.ground.sinkage.copy(),
            "others": np.array(others), "radii": np.array(radii), "hull": np.asarray(hull, float).copy(),
            "speed": float(hull_v[0]), "spans": spans, "seg_radii": np.asarray(seg.radii, float).copy(),
            "pins": seg.track.pitch is not None, "xc": _segment_centre(wq)}


def _side_note(frame: dict) -> str:
    """`` (left track)`` for a drawn state of one side of a 3D run (its ``side``); empty in 2D."""
    return f" ({frame['side']} track)" if frame.get("side") else ""


def _drawn_sides(frame: dict) -> list[dict]:
    """The states a drawing shows: every side's of a 3D run (``sides``), else the frame itself."""
    return list(frame.get("sides") or [frame])


def snapshot_pressure_top(frames) -> float:
    """The top of the pressure scale [kPa] shared by every snapshot of a run.

    ``nice_ceiling`` of 1.1 x the largest ground pressure of the sampled states
    ``frames`` (:func:`_frame` dicts, both sides of a 3D run's), 100 kPa if none carries
    pressure.
    """
    from exudyn_twt.runs.plotting import nice_ceiling
    peak = max((float(np.max(np.asarray(sd["gp"], float), initial=0.0)) for fr in frames for sd in _drawn_sides(fr)),
               default=0.0) / 1e3
    return nice_ceiling(1.1 * peak) if peak > 0 else 100.0


def _snapshot_xlim(frame: dict, zoom: bool) -> tuple[float, float]:
    """The X range [m] a snapshot of one side's state shows (the front two roadwheels if ``zoom``)."""
    q = np.asarray(frame["q"], float)
    r = np.asarray(frame["seg_radii"], float)
    if zoom:
        return (q[-2, 0] - r[-2] - 0.35, q[-1, 0] + r[-1] + 0.35)
    xs = list(q[:, 0] - r) + list(q[:, 0] + r)
    xs += [x - rr for (x, _, _), rr in zip(frame["others"], frame["radii"])]
    xs += [x + rr for (x, _, _), rr in zip(frame["others"], frame["radii"])]
    return (min(xs) - 0.4, max(xs) + 0.4)


def _snapshot_ylim(frame: dict, terrain, xlim: tuple[float, float], zoom: bool) -> tuple[float, float]:
    """The Z range [m] of a snapshot's geometry panel for one side's state over ``xlim``."""
    q = np.asarray(frame["q"], float)
    r = np.asarray(frame["seg_radii"], float)
    x_grid = np.linspace(*xlim, 200)
    if zoom:        # the front two roadwheels, the track and the terrain under them
        nodes = np.asarray(frame["nodes"], float)
        near = (nodes[:, 0] >= xlim[0]) & (nodes[:, 0] <= xlim[1])
        zlow = min(float(np.min(terrain.height(x_grid))), float(np.min(nodes[near, 1], initial=np.inf)),
                   float(np.min(q[-2:, 1] - r[-2:]))) - 0.12
        return (zlow, float(np.max(q[-2:, 1] + r[-2:])) + 0.05)
    zs = [z + rr for (_, z, _), rr in zip(q, r)]
    zs += [z + rr for (_, z, _), rr in zip(frame["others"], frame["radii"])] + [float(frame["hull"][1])]
    zlow = min(float(np.min(terrain.height(x_grid))), float(np.min(q[:, 1] - r))) - 0.2
    return (zlow, max(zs) + 0.1)


def _draw_snapshot(out: Path, terrain, frame: dict, snap: Snapshot, pressure_top: float | None = None) -> dict:
    """Draw one snapshot into ``out/<snap.name>.png``; returns its record for the summary.

    Two panels per track side: the vehicle (terrain, roadwheels with station numbers, idler,
    sprocket, rollers, the track loop with the ground segment's pins, the hull CoM) with the
    ground pressure as colour under the track, and the ground pressure [kPa] against X; a 3D
    run's state (``sides``) draws each side in its own plane, left above right, on its own
    terrain (``terrain``: a dict by side, or one terrain for all). The colour bar and the
    pressure axes run 0 .. ``pressure_top`` [kPa] (the run's :func:`snapshot_pressure_top`,
    the same for all its snapshots; default: this snapshot's own). ``snap.zoom``: the front
    two roadwheels only.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from exudyn_twt.runs.plotting import fit_equal_aspect, plot_vehicle_frame
    sides = _drawn_sides(frame)
    terr = [terrain[sd["side"]] if isinstance(terrain, dict) else terrain for sd in sides]
    lims = [_snapshot_xlim(sd, snap.zoom) for sd in sides]
    xlim = (min(lo for lo, _ in lims), max(hi for _, hi in lims))
    ylims = [_snapshot_ylim(sd, t, xlim, snap.zoom) for sd, t in zip(sides, terr)]
    peaks = []
    for sd in sides:
        inside = (np.asarray(sd["gx"]) >= xlim[0]) & (np.asarray(sd["gx"]) <= xlim[1])
        peaks.append(float(np.max(np.asarray(sd["gp"])[inside], initial=0.0)) / 1e3)
    peak = max(peaks)
    ptop = snapshot_pressure_top([frame]) if pressure_top is None else float(pressure_top)
    # the geometry panels sized to their content, so the equal aspect leaves no large gaps
    width = 8.0 if snap.zoom else 10.0
    h_geo = [min(max(1.6, (width - 1.7) * (hi - lo) / (xlim[1] - xlim[0])), 6.0) for lo, hi in ylims]
    ratios = [h for hg in h_geo for h in (hg, 1.4)]
    fig, axes = plt.subplots(len(ratios), 1, sharex=True, figsize=(width, sum(h_geo) + 2.9 * len(sides)),
                             layout="constrained", gridspec_kw={"height_ratios": ratios})
    v = float(frame["speed"])
    trig = f" (trigger {snap.x:.2f} m)" if snap.x is not None else ""
    contact = f"peak ground pressure {peak:.0f} kPa" if peak > 0 else "no ground contact (airborne)"
    for k, (sd, t, ylim) in enumerate(zip(sides, terr, ylims)):
        ax, ax_p = axes[2 * k], axes[2 * k + 1]
        scale = plot_vehicle_frame(ax, ax_p, sd, t, xlim=xlim, pressure_top=ptop, ylim=ylim)
        if k:
            ax.set_title(f"{sd['side']} track: peak ground pressure {peaks[k]:.0f} kPa, "
                         f"ground segment centre X = {sd['xc']:.2f} m", fontsize=9.5)
    fig.colorbar(scale, ax=list(axes), label="ground pressure [kPa]", fraction=0.03, pad=0.01, aspect=30)
    side = f" ({sides[0]['side']} track above, {', '.join(sd['side'] for sd in sides[1:])} below)" \
        if len(sides) > 1 else _side_note(frame)
    axes[0].set_title(f"{snap.title}{side}\n"
                      f"t = {frame['t']:.2f} s, v = {v:.2f} m/s ({v / 0.44704:.1f} mph), {contact}\n"
                      f"ground segment centre X = {frame['xc']:.2f} m{trig}, "
                      f"hull CoM X = {frame['hull'][0]:.2f} m", fontsize=9.5)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=len(labels), fontsize=8, frameon=False)
    fit_equal_aspect(fig, [axes[2 * k] for k in range(len(sides))], ylims)
    path = out / f"{snap.name}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    record = {"name": snap.name, "file": path.name, "figure": snap.figure, "t": float(frame["t"]),
              "trigger_x": snap.x, "trigger_t": snap.t, "segment_centre_x": float(frame["xc"]),
              "hull_x": float(frame["hull"][0]), "speed": v, "peak_pressure_kpa": peak,
              "pressure_scale_kpa": ptop}
    if len(sides) > 1:
        record.update({f"peak_pressure_kpa_{sd['side']}": pk for sd, pk in zip(sides, peaks)})
    return record


def draw_snapshots(out: Path, terrain, frames, progress=None, stop=None) -> tuple[list[dict], list[str]]:
    """Draw the snapshots ``frames`` ((frame, :class:`Snapshot`) pairs) of a run, all on one
    pressure scale (:func:`snapshot_pressure_top` of their states); (records, errors).

    ``progress(k, total, snap)``, if given, is called before each drawing; ``stop()``, if
    given and true before a drawing, leaves that one and the rest undrawn (Ctrl-C). A snapshot
    that fails to draw is an error message (``"name: Type: message"``), not an exception.
    """
    ptop = snapshot_pressure_top([fr for fr, _ in frames])
    records, errors = [], []
    for k, (frame, snap) in enumerate(frames):
        if stop is not None and stop():
            break
        if progress is not None:
            progress(k, len(frames), snap)
        try:
            records.append(_draw_snapshot(out, terrain, frame, snap, pressure_top=ptop))
        except Exception as exc:  # noqa: BLE001 - a figure must not hide the results
            errors.append(f"{snap.name}: {type(exc).__name__}: {exc}")
    return records, errors


def _feature_windows(t: np.ndarray, xc: np.ndarray, features, segment_length: float) -> list[tuple[str, float, float]]:
    """(label, t0, t1) of :data:`FIGURE_WINDOWS` reached by the run: from the first sample at
    which the front roadwheel reaches the feature (segment centre at start - L/2) to the first
    at which the rear one leaves it (end + L/2), or the last sample."""
    by_name = {f.name: f for f in features}
    out = []
    half = 0.5 * float(segment_length)
    for label, fname in FIGURE_WINDOWS:
        f = by_name.get(fname)
        if f is None or t.size == 0:
            continue
        after = np.nonzero(xc >= f.start - half)[0]
        if not after.size:
            continue
        t0 = float(t[after[0]])
        left = np.nonzero(xc >= f.end + half)[0]
        t1 = float(t[left[0]]) if left.size else float(t[-1])
        if t1 > t0:
            out.append((label, t0, t1))
    return out


def spectrum_lines(mean_speed: float, pitch: float | None, wheel_spacing: float,
                   bump_spacing: float | None) -> list[tuple[str, float]]:
    """The frequencies [Hz] the spectrum figure marks: (label, v / length) for the pitch
    passage (track pitch), the small-bump passage (their centre spacing) and the
    roadwheel passage (roadwheel spacing); lengths that are None or <= 0 are left out."""
    out = []
    for label, length in (("pitch passage", pitch), ("bump passage", bump_spacing),
                          ("wheel passage", wheel_spacing)):
        if length is not None and length > 0 and mean_speed > 0:
            out.append((label, float(mean_speed) / float(length)))
    return out


def _figures(out: Path, veh, summary, spectrum_window, features=(), segment_length: float | None = None,
             snapshots: list[dict] | None = None, data: dict | None = None,
             centre_x: np.ndarray | None = None) -> None:
    """speed.png, displacement.png, wheel4_force.png (with the Fig. 13-15 windows) and
    wheel4_spectrum.png from the timeseries columns ``data`` (default: ``out/timeseries.csv``)
    and the ground segment centre X ``centre_x`` per row (default: from ``out/wheels.npz``,
    else the hull X); spectrum results into ``summary``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = read_timeseries(out / "timeseries.csv") if data is None else data
    t = d.get("t", np.zeros(0))
    if t.size < 2:
        return
    mph = 1.0 / 0.44704
    fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    ax.plot(t, d["speed"] * mph)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("vehicle speed [mph]")
    ax.set_title("vehicle speed (cf. paper Fig. 10)")
    ax.grid(True)
    fig.savefig(out / "speed.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    ax.plot(t, d["wheel4_z"] - d["wheel4_z"][0], label="4th roadwheel")
    ax.plot(t, d["hull_z"] - d["hull_z"][0], label="hull CoM")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("vertical displacement [m]")
    ax.set_title("vertical displacement (cf. paper Fig. 11)")
    ax.legend()
    ax.grid(True)
    fig.savefig(out / "displacement.png", dpi=110)
    plt.close(fig)

    # Fig. 17: the 4th-wheel force with the windows of the snapshot figures
    if segment_length is None:
        c = np.array([a.wheel_centre for a in veh.stations])
        segment_length = float(np.hypot(*(c[0] - c[-1])))
    xc = d["hull_x"]
    wz = out / "wheels.npz"
    if centre_x is not None:
        if np.size(centre_x) == t.size:
            xc = np.asarray(centre_x, float)
    elif wz.exists():
        try:
            with np.load(wz) as w:
                if w["t"].size == t.size:
                    xc = 0.5 * (w["q"][:, 0, 0] + w["q"][:, -1, 0])
        except Exception:  # noqa: BLE001 - the hull X is the fallback
            pass
    windows = _feature_windows(t, xc, features, segment_length)
    summary["figure_windows"] = {lab: [t0, t1] for lab, t0, t1 in windows}
    fz = d["Fz_station4"]
    _force_figure(out / "wheel4_force.png", t, fz, windows, snapshots or [])
    _spectrum_figure(out / "wheel4_spectrum.png", t, fz, d["speed"], spectrum_window, veh, features, summary)


WINDOW_COLOURS = {"Fig. 13": "tab:green", "Fig. 14": "tab:purple", "Fig. 15": "tab:red"}
"""Colour of each :data:`FIGURE_WINDOWS` window (shading, zoom panel, snapshot lines) in Fig. 17."""


def _mark_snapshots(ax, snapshots: list[dict], letters: bool = True) -> None:
    """Dashed lines at the times of the Figs. 13-15 snapshots, with their letter (a, b, c)."""
    for rec in snapshots:
        fig_id = rec.get("figure") or ""
        if fig_id[:2] in ("13", "14", "15"):
            c = WINDOW_COLOURS[f"Fig. {fig_id[:2]}"]
            ax.axvline(rec["t"], ymax=0.9, color=c, lw=0.8, ls="--", zorder=4)
            if fig_id[2:] and letters:
                ax.text(rec["t"], 0.9, fig_id[2:], transform=ax.get_xaxis_transform(), ha="center", va="bottom",
                        fontsize=7.5, color=c, clip_on=True)


def _force_figure(path: Path, t: np.ndarray, fz: np.ndarray, windows: list[tuple[str, float, float]],
                  snapshots: list[dict]) -> None:
    """Fig. 17: the 4th-wheel force ``fz`` [N] over the run ``t`` [s]; a long history as its
    min/max envelope (:func:`~exudyn_twt.runs.plotting.plot_dense_series`); the passages
    ``windows`` shaded, each also zoomed in a panel of the second row; dashed: the
    snapshots' times."""
    import matplotlib.pyplot as plt

    from exudyn_twt.runs.plotting import legend_below, plot_dense_series
    figure_of = dict(FIGURE_WINDOWS)
    fig = plt.figure(figsize=(10, 7.0 if windows else 4.6), layout="constrained")
    grid = fig.add_gridspec(2 if windows else 1, max(1, len(windows)), height_ratios=[1.3, 1] if windows else [1])
    ax = fig.add_subplot(grid[0, :])
    lo, hi = float(np.min(fz)) / 1e3, float(np.max(fz)) / 1e3
    ylim = (min(0.0, lo), hi + 0.15 * (hi - min(0.0, lo)) + 1e-9)
    for lab, t0, t1 in windows:
        ax.axvspan(t0, t1, color=WINDOW_COLOURS.get(lab, "0.8"), alpha=0.15, lw=0)
        ax.text(0.5 * (t0 + t1), 0.985, lab, transform=ax.get_xaxis_transform(), ha="center", va="top",
                fontsize=8.5, color=WINDOW_COLOURS.get(lab, "k"), clip_on=True)
    plot_dense_series(ax, t, fz / 1e3, color="tab:blue", bins=450, label="F_Z")
    _mark_snapshots(ax, snapshots)
    ax.set_xlim(t[0], t[-1])
    ax.set_ylim(*ylim)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("vertical force on 4th roadwheel [kN]")
    title = "4th-roadwheel vertical force (cf. paper Fig. 17)"
    if windows:
        figs = ", ".join(lab.removeprefix("Fig. ") for lab, _, _ in windows)
        title += (f"; shaded: the passages of Figs. {figs}" if len(windows) > 1 else
                  f"; shaded: the passage of Fig. {figs}") + ", zoomed below"
        if any((rec.get("figure") or "")[:2] in ("13", "14", "15") for rec in snapshots):
            title += "; dashed: their snapshots"
    ax.set_title(title, fontsize=9)
    ax.grid(True, lw=0.4)
    for j, (lab, t0, t1) in enumerate(windows):
        axz = fig.add_subplot(grid[1, j])
        sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
        axz.axvspan(t0, t1, color=WINDOW_COLOURS.get(lab, "0.8"), alpha=0.08, lw=0)
        drawn = plot_dense_series(axz, t[sel], fz[sel] / 1e3, color="tab:blue", bins=300)
        _mark_snapshots(axz, [r for r in snapshots if t0 <= r["t"] <= t1])
        axz.set_xlim(t0, t1)
        axz.set_ylim(*ylim)
        how = (f"\nband: min to max per {1e3 * drawn['bin_time']:.0f} ms, line: mean" if drawn["kind"] == "envelope"
               else "\nevery sample")
        axz.set_title(f"{lab}: {figure_of.get(lab, '')}, {t0:.1f}-{t1:.1f} s{how}", fontsize=8.5,
                      color=WINDOW_COLOURS.get(lab, "k"))
        axz.set_xlabel("time [s]")
        if j == 0:
            axz.set_ylabel("F_Z, 4th roadwheel [kN]")
        axz.grid(True, lw=0.4)
    legend_below(fig, [ax])
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _spectrum_panel(ax, t: np.ndarray, fz: np.ndarray, speed: np.ndarray, window: tuple[float, float], veh,
                    features, what: str) -> dict:
    """One panel of Fig. 18: the amplitude spectrum of ``fz`` [N] within ``window`` [s] with the
    pitch-, bump- and wheel-passage frequencies at the mean speed there; its record."""
    mph = 1.0 / 0.44704
    sel = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    f, A = spectrum(t[sel], fz[sel])
    vbar = float(np.mean(speed[sel])) if np.any(sel) else 0.0
    wheel_spacing = abs(veh.stations[0].wheel_centre[0] - veh.stations[1].wheel_centre[0])
    bumps = [ft for ft in features if ft.shape == "cosine train" and ft.spacing > 0]
    lines = spectrum_lines(vbar, veh.track.pitch, wheel_spacing, bumps[0].spacing if bumps else None)
    lengths = {"pitch passage": ("pitch", veh.track.pitch), "wheel passage": ("wheel spacing", wheel_spacing),
               "bump passage": ("bump spacing", bumps[0].spacing if bumps else None)}
    if f.size:
        ax.semilogy(f[1:], A[1:] / 1e3 + 1e-9, lw=0.8, color="tab:blue", label="|F_Z,4| amplitude")
    styles = {"pitch passage": ("tab:red", "--"), "bump passage": ("tab:purple", "-."),
              "wheel passage": ("tab:green", ":")}
    marks = {}
    for lab, fr in lines:
        c, ls = styles[lab]
        name, length = lengths[lab]
        ax.axvline(fr, color=c, ls=ls, lw=1.4, label=f"{lab}: v / {name} = {vbar:.2f} / {length:.2f} = {fr:.1f} Hz")
        near = (f > 0.92 * fr) & (f < 1.08 * fr) if f.size else np.zeros(0, bool)
        marks[lab] = {"frequency": fr, "length": float(length),
                      "amplitude_near": float(np.max(A[near])) if np.any(near) else float("nan")}
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("amplitude [kN]")
    ax.set_title(f"{what}, t = {window[0]:.1f}-{window[1]:.1f} s, mean v = {vbar:.2f} m/s ({vbar * mph:.1f} mph)",
                 fontsize=9)
    if f.size:
        top = max([100.0] + [1.3 * fr for _, fr in lines])
        ax.set_xlim(0, min(f[-1], top))
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    ax.grid(True, lw=0.4)
    rec = {"window": [float(window[0]), float(window[1])], "mean_speed": vbar, "lines": marks}
    if f.size > 2:
        above = f > 2.0
        if np.any(above):
            k = int(np.argmax(np.where(above, A, -1.0)))
            rec["peak"] = {"frequency": float(f[k]), "amplitude": float(A[k])}
    if f.size and vbar > 0:
        fp = vbar / veh.track.pitch
        band = (f > 0.85 * fp) & (f < 1.15 * fp)
        rec["energy_near_pitch_frequency"] = float(np.sum(A[band] ** 2))
    return rec


def _spectrum_figure(path: Path, t: np.ndarray, fz: np.ndarray, speed: np.ndarray, spectrum_window, veh, features,
                     summary: dict) -> None:
    """Fig. 18: the spectrum of the whole 4th-wheel force history (as the paper), and as a
    second panel that within ``spectrum_window`` [s] (default 15-20 s) where the run reaches
    it. ``summary``: ``spectrum_whole_history`` (the first panel's record) and
    ``spectrum_window``, ``spectrum_mean_speed``, ``spectrum_lines``, ``spectrum_peak``,
    ``spectrum_energy_near_pitch_frequency`` of the second panel (of the first without it)."""
    import matplotlib.pyplot as plt

    window = (15.0, 20.0) if spectrum_window is None else tuple(float(x) for x in spectrum_window)
    window = (max(window[0], float(t[0])), min(window[1], float(t[-1])))
    detail = (window[1] > window[0] and np.count_nonzero((t >= window[0]) & (t <= window[1])) >= 8
              and (window[0] > t[0] or window[1] < t[-1]))
    fig, axes = plt.subplots(2 if detail else 1, 1, figsize=(11, 7.6 if detail else 4.4), layout="constrained",
                             squeeze=False)
    whole = _spectrum_panel(axes[0, 0], t, fz, speed, (float(t[0]) + 0.0, float(t[-1])), veh, features,
                            "4th-roadwheel force spectrum of the whole history (cf. paper Fig. 18)")
    rec = whole
    if detail:
        rec = _spectrum_panel(axes[1, 0], t, fz, speed, window, veh, features, "the same over a window only")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    summary["spectrum_whole_history"] = whole
    summary["spectrum_window"] = rec["window"]
    summary["spectrum_mean_speed"] = rec["mean_speed"]
    summary["spectrum_lines"] = rec["lines"]
    if "peak" in rec:
        summary["spectrum_peak"] = rec["peak"]
    if "energy_near_pitch_frequency" in rec:
        summary["spectrum_energy_near_pitch_frequency"] = rec["energy_near_pitch_frequency"]


def _gif(out: Path, model, frames: list[dict], progress=None) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Circle

    from exudyn_twt.runs.plotting import plot_segment
    probe = _probe(model)
    first = _drawn_sides(frames[0]) if frames else [{}]
    segs = [probe.side_segment(sd["side"]) if sd.get("side") else probe.drawn_segment for sd in first]
    pmax = max((float(np.max(sd["gp"], initial=0.0)) for fr in frames for sd in _drawn_sides(fr)), default=0.0)
    scale = 0.3 / pmax if pmax > 0 else None
    fig, axes = plt.subplots(len(segs), 1, figsize=(9, 3.6 * len(segs)), squeeze=False)
    axes = axes[:, 0]

    def draw(i):
        for ax, seg, fr in zip(axes, segs, _drawn_sides(frames[i])):
            ax.clear()
            sol = SimpleNamespace(nodes=fr["nodes"], ground=SimpleNamespace(x=fr["gx"], pressure=fr["gp"]))
            plot_segment(ax, seg, sol, fr["q"], pressure_scale=scale, margin=1.4)
            for (x, z, _), r in zip(fr["others"], fr["radii"]):
                ax.add_patch(Circle((x, z), r, fill=False, color="0.35", lw=1.0))
            for nd in fr["spans"]:
                ax.plot(nd[:, 0], nd[:, 1], "k-", lw=1.2)
            xc = fr["hull"][0]
            ax.set_xlim(xc - 4.5, xc + 4.5)
            ax.set_ylim(fr["hull"][1] - 1.9, fr["hull"][1] + 0.4)
            ax.set_title(f"t = {fr['t']:.2f} s   ground pressure (yellow)" + _side_note(fr))
        return []

    anim = FuncAnimation(fig, draw, frames=len(frames), blit=False)
    try:
        with _whole_or_absent(out / "track.gif") as path:
            anim.save(path, writer=PillowWriter(fps=10), progress_callback=progress)
    finally:
        plt.close(fig)


# ---------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------

def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``twt run`` to ``parser``."""
    from exudyn_twt.terramechanics.courses import course_names
    from exudyn_twt.vehicles.vehicle import soil_choices_help, vehicle_names
    from exudyn_twt.vehicles.vehicle_model import TRACK_VARIANTS
    parser.epilog = ("Exit status: 0 done, 1 the run failed (results so far kept), 2 bad input (nothing written), "
                     "130 Ctrl-C (the solve stops after the current step; rows, figures and summary are written; "
                     "Ctrl-C while the figures or the GIF are written skips the rest, the summary names it).")
    parser.add_argument("--vehicle", default="m1a1",
                        help=f"vehicle: a shipped name ({', '.join(vehicle_names()) or 'none found'}) or a TOML "
                             "file path (default: m1a1, the 2D model; m1a1_3d: two track sides on a 3D hull, "
                             "with per-side, roll and yaw columns)")
    parser.add_argument("--course", default="profile4_like",
                        help=f"course: one of {', '.join(course_names())}, or a CSV file with columns x, z [m] "
                             "(default: profile4_like)")
    parser.add_argument("--soil", default=None,
                        help=f"soil, {soil_choices_help('m1a1')} (default: the vehicle file's soil, LETE sand for "
                             "m1a1)")
    parser.add_argument("--track", choices=TRACK_VARIANTS, default="adaptive",
                        help="track model: adaptive (the vehicle file's metal pitch track, pins re-meshed as the "
                             "wheels turn; default), band (150-element continuous band), fixed (pitch track, "
                             "fixed mesh), stiff (adaptive with 10 x EA)")
    parser.add_argument("--duration", type=float, default=DEFAULT_DURATION,
                        help=f"simulated time after the settling phase [s], > 0 (default: {DEFAULT_DURATION:g})")
    parser.add_argument("--out", default="twt-results",
                        help="results folder, created if needed; one that holds an earlier run's results is "
                             "refused unless --overwrite (default: twt-results)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the earlier run's results in --out (only the files a run writes are deleted)")
    parser.add_argument("--sample-interval", type=float, default=DEFAULT_SAMPLE,
                        help=f"time between two rows of timeseries.csv (and wheels.npz) [s], > 0 "
                             f"(default: {DEFAULT_SAMPLE:g})")
    parser.add_argument("--step", type=float, default=DEFAULT_STEP,
                        help=f"time step [s], > 0 (default: {DEFAULT_STEP:g}); the largest step: Exudyn halves a "
                             "step whose Newton iteration fails and grows it back to this (fixed with --fixed-step)")
    parser.add_argument("--settle-time", type=float, default=DEFAULT_SETTLE,
                        help=f"damped settling phase before t = 0, not recorded [s], >= 0 (default: {DEFAULT_SETTLE:g})")
    parser.add_argument("--drive", choices=["file", "speed"], default="file",
                        help="file: the vehicle file's sprocket torque profile (default); speed: PI speed controller "
                             "on the planned speed history (0.367 m/s^2 to 11 m/s)")
    parser.add_argument("--torque-scale", type=float, default=1.0,
                        help="factor on the vehicle file's sprocket torque profile, > 0 "
                             "(default: 1; --drive file only)")
    parser.add_argument("--x-start", type=float, default=0.0, help="hull CoM X on the course at t = 0 [m] (default: 0)")
    parser.add_argument("--segment-tolerance", type=float, default=None, metavar="TOL",
                        help="the ground segment's internal Newton tolerance on the relative residual, 0 < TOL < 1 "
                             "(default: 1e-10); the summary's internal_tolerance")
    parser.add_argument("--fixed-step", action="store_true",
                        help="keep every step at --step (default: adaptive, Exudyn halves a step whose Newton "
                             "fails, then grows it back)")
    parser.add_argument("--snapshots", type=float, nargs="*", default=None, metavar="T",
                        help="extra ground-pressure snapshots at these times [s] (snapshot_tXX.XX.png), each "
                             "within 0 .. --duration, in addition to the paper's Figs. 13-16 (fig13a_...png ... "
                             "fig16_...png), which are taken when the ground segment's centre passes their "
                             "positions on the profile4_like course; on other courses without times: at half "
                             "the duration and at its end")
    parser.add_argument("--no-paper-snapshots", action="store_true",
                        help="skip the position-triggered Figs. 13-16 (with --snapshots T ...: only those times)")
    parser.add_argument("--no-gif", action="store_true", help="skip the animated GIF (track.gif)")
    parser.add_argument("--soil-memory", action="store_true",
                        help="soil memory under the ground segment (Wong's repeated loading: the rear wheels meet "
                             "soil compacted by the front ones; reference path, slower)")
    parser.add_argument("--lumped-soil-width", action="store_true",
                        help="3D vehicle only: each side takes the 2D model's soil law at the lumped width (Bekker's "
                             "k_c / (2 b)) instead of its own track width, so a straight run equals the 2D run")
    from exudyn_twt.runs.run_3d import DEFAULT_LOOKAHEAD, RUN_IN_SPEED, RUN_IN_TIME, STEER_RAMP
    steer = parser.add_argument_group(
        "steering (3D vehicle only; default: the vehicle file's [steering], straight for m1a1_3d)",
        f"At most one of --path, --speed-ratio, --torque-split. --path and --speed-ratio drive the sprockets "
        f"at target belt speeds (stiff speed servos): the speed rises from 0 to {RUN_IN_SPEED:g} m/s over a "
        f"{RUN_IN_TIME:g} s run-in (or the vehicle file's speed schedule, if its steering has one); the drive "
        "torque is not used, so --drive speed and --torque-scale are refused with them.")
    one = steer.add_mutually_exclusive_group()
    one.add_argument("--path", default=None, metavar="FILE.csv",
                     help="follow this target path by pure pursuit: a CSV with the header x_m,y_m (world x "
                          "forward, y left [m], at least 2 points), or a shipped one by name (lane_change: "
                          "models/paths/lane_change.csv); before each step the sprocket speed ratio of the arc "
                          "to the point --lookahead ahead on the path")
    one.add_argument("--speed-ratio", type=float, default=None, metavar="K",
                     help=f"right / left belt speed after the {RUN_IN_TIME:g} s run-in, > 0 (1 straight, > 1 turns "
                          f"left), reached {STEER_RAMP:g} s after it")
    one.add_argument("--torque-split", type=float, default=None, metavar="S",
                     help=f"(T_left - T_right) / (T_left + T_right) of the drive torque after the {RUN_IN_TIME:g} s "
                          f"run-in, in [-1, 1] (> 0 turns right), reached {STEER_RAMP:g} s after it")
    steer.add_argument("--lookahead", type=float, default=None, metavar="M",
                       help=f"pure pursuit's lookahead along the path [m], > 0 (default: {DEFAULT_LOOKAHEAD:g}, "
                            "about the hull's length); with --path")
    parser.add_argument("--quiet", action="store_true", help="no progress display")


def main(args: argparse.Namespace) -> int:
    """``twt run``: run, print the summary; the exit status (0 ok, 1 failed, 130 interrupted).

    Raises
    ------
    InputError
        A bad input (nothing written; ``twt`` prints it as one line, exit status 2).
    RunFailure
        The model could not be built (exit status 1).
    """
    s = run(args.vehicle, args.course, args.soil, args.track, duration=args.duration, out=args.out,
            sample_interval=args.sample_interval, step=args.step, settle_time=args.settle_time,
            snapshot_times=args.snapshots, paper_snapshots=not args.no_paper_snapshots, gif=not args.no_gif,
            progress=not args.quiet, drive=args.drive,
            torque_scale=args.torque_scale, x_start=args.x_start, adaptive_step=not args.fixed_step,
            overwrite=args.overwrite, soil_memory=getattr(args, "soil_memory", False),
            segment_tolerance=getattr(args, "segment_tolerance", None),
            lumped_soil_width=getattr(args, "lumped_soil_width", False),
            steering={k: getattr(args, k, None) for k in ("path", "lookahead", "speed_ratio", "torque_split")})
    print((Path(args.out) / "summary.txt").read_text().split("\n\nall values:")[0])
    print(f"results in {args.out}/")
    if s.get("warning"):
        print(f"twt: warning: {s['warning']}", file=sys.stderr)
    if s.get("figure_error"):
        print(f"twt: warning: figures: {s['figure_error']}", file=sys.stderr)
    if s["status"] == "interrupted":
        print(f"twt: {s['error']}", file=sys.stderr)
        return 130
    if s["status"] != "ok":
        print(f"twt: error: run: {' '.join(str(s['error']).split())}", file=sys.stderr)
        return 1
    return 0
