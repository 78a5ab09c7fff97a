"""exudyn-twt: a track-wheel-terrain super-element for the Exudyn multibody library.

The physics core (`Track`, `Wheel`, `TrackSegment`, soils, terrain) does not import
Exudyn; the coupling lives in `exudyn_twt.adapter.exudyn`.
"""
from exudyn_twt.terramechanics import soils
from exudyn_twt.element.track import Track, Wheel
from exudyn_twt.element.segment import GroundSamples, SegmentSolution, TrackSegment, TrackSolveError, TrackSpan
from exudyn_twt.terramechanics.terrain import Terrain

__all__ = ["Track", "Wheel", "TrackSegment", "SegmentSolution", "GroundSamples", "TrackSolveError", "TrackSpan",
           "Terrain", "soils"]
__version__ = "0.1.0"


_LAZY = {
    "exudyn": "exudyn_twt.adapter.exudyn",
    "sensors": "exudyn_twt.adapter.sensors",
}
"""Attributes imported on first access: the Exudyn side (``twt.exudyn.AddTrackSensors``)."""

_DEPRECATED_PATHS = {
    "ancf_rig": "exudyn_twt.studies.ancf_rig",
    "cli": "exudyn_twt.app.cli",
    "closed_forms": "exudyn_twt.terramechanics.closed_forms",
    "compare": "exudyn_twt.studies.compare",
    "courses": "exudyn_twt.terramechanics.courses",
    "dbp": "exudyn_twt.studies.dbp",
    "demo": "exudyn_twt.studies.demo",
    "drawbar": "exudyn_twt.studies.drawbar",
    "exudyn": "exudyn_twt.adapter.exudyn",
    "geometry": "exudyn_twt.element.geometry",
    "loop": "exudyn_twt.element.loop",
    "mesh": "exudyn_twt.element.mesh",
    "model_checks": "exudyn_twt.adapter.model_checks",
    "modes": "exudyn_twt.studies.modes",
    "plotting": "exudyn_twt.runs.plotting",
    "precompile": "exudyn_twt.element.precompile",
    "run": "exudyn_twt.runs.run",
    "segment": "exudyn_twt.element.segment",
    "sensors": "exudyn_twt.adapter.sensors",
    "soil_memory": "exudyn_twt.terramechanics.soil_memory",
    "soils": "exudyn_twt.terramechanics.soils",
    "statics": "exudyn_twt.element.statics",
    "study": "exudyn_twt.studies.study",
    "subsystems": "exudyn_twt.vehicles.subsystems",
    "sweeps": "exudyn_twt.studies.sweeps",
    "terrain": "exudyn_twt.terramechanics.terrain",
    "track": "exudyn_twt.element.track",
    "two_wheel": "exudyn_twt.studies.two_wheel",
    "vehicle": "exudyn_twt.vehicles.vehicle",
    "vehicle_model": "exudyn_twt.vehicles.vehicle_model",
}
"""Old module paths (before the package was laid out by domain, docs/architecture.md) and
the modules they are now; importing one gives a DeprecationWarning and the same module."""


def __getattr__(name: str):
    """``exudyn_twt.exudyn`` and ``exudyn_twt.sensors`` (the Exudyn side, `_LAZY`) on first
    access, so that ``import exudyn_twt as twt; twt.exudyn.AddTrackSensors(...)`` works while a
    plain ``import exudyn_twt`` still does not import Exudyn; an old module path as an
    attribute (``twt.run``) through its deprecated shim."""
    import importlib
    if name in _LAZY:
        return importlib.import_module(_LAZY[name])
    if name in _DEPRECATED_PATHS:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
