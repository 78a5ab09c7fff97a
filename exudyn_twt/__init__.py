"""exudyn-twt: a track-wheel-terrain super-element for the Exudyn multibody library.

The physics core (`Track`, `Wheel`, `TrackSegment`, soils, terrain) does not import
Exudyn; the coupling lives in `exudyn_twt.exudyn`.
"""
from . import soils
from .track import Track, Wheel
from .segment import GroundSamples, SegmentSolution, TrackSegment, TrackSolveError, TrackSpan
from .terrain import Terrain

__all__ = ["Track", "Wheel", "TrackSegment", "SegmentSolution", "GroundSamples", "TrackSolveError", "TrackSpan",
           "Terrain", "soils"]
__version__ = "0.1.0"


def __getattr__(name: str):
    """``exudyn_twt.exudyn`` and ``exudyn_twt.sensors`` (the Exudyn side) on first access,
    so that ``import exudyn_twt as twt; twt.exudyn.AddTrackSensors(...)`` works while a
    plain ``import exudyn_twt`` still does not import Exudyn."""
    if name in ("exudyn", "sensors"):
        import importlib
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
