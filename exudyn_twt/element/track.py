"""Track and roadwheel properties used by the super-element.

All quantities are SI: N, m, kg.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from exudyn_twt.support.checks import require_number

BAND_BENDING_PER_WIDTH = 42.0
"""Default band bending stiffness per metre of track width [N m^2 / m]: Chrono's M113
ANCF band track (data/vehicle/M113: rubber E = 1e7 Pa with a 1.27 mm steel-cord layer
E = 210 GPa in a 19.6 mm web, 0.3175 m wide) has EI = 13.4 N m^2, i.e. 42 N m^2 per metre
of width (estimate: no published value for a full-size rubber band track found)."""

STRING_COMPRESSION_RATIO = 1e-3
"""Compression stiffness / EA of a track without bending (the paper's string): small, only
to keep Newton's matrix regular (docs/theory.md Sec. 3)."""

PIN_STIFFNESS_PER_WIDTH = 3150.0
"""Default torsional stiffness of one rubber-bushed pin per metre of track width
[N m/rad / m]: Chrono's M113 single-pin track (M113_TrackAssemblySinglePin, RSDA
k = 1000 N m/rad per pin of a 0.3175 m wide T130 track) (estimate: no published value for
the T-156/T-158 found; the larger M1A1 bushings are likely stiffer)."""


def _require_positive(owner: str, name: str, value: Any) -> float:
    value = require_number(owner, name, value)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{owner}: {name} must be a positive finite number, got {value!r}")
    return value


def _require_nonnegative(owner: str, name: str, value: Any) -> float:
    value = require_number(owner, name, value)
    if not math.isfinite(value) or value < 0.0:
        raise ValueError(f"{owner}: {name} must be a non-negative finite number, got {value!r}")
    return value


@dataclass(frozen=True)
class Track:
    """Mechanical properties of the track (one lumped track for a 2D model).

    Parameters
    ----------
    EA : float
        Axial stiffness [N] (force per unit strain). For a pitch track this is the
        equivalent stiffness of one link with its rubber bushings.
    mass_per_length : float
        Mass per unit unstretched length [kg/m].
    width : float
        Contact width b [m] used by the soil law (Bekker's k_c / b).
    pitch : float or None
        Link pitch d [m] for a multi-pitch (metal) track; ``None`` for a continuous
        band track.
    compression_ratio : float or None
        Compression stiffness as a fraction eps of EA, dimensionless. A string carries
        no compression: eps > 0 small only keeps Newton's matrix regular. With bending
        the track buckles instead of shortening, so compression can be stiff. Default
        (None): 1 with bending, 1e-3 without.
    compression_transition : float
        Strain width of the smooth (C1) blend between EA and eps*EA below zero strain.
    bending_stiffness : float or None
        Band track: bending stiffness EI [N m^2], a rotational spring EI / l_bar on the
        kink angle at every node (l_bar the mean unstretched length of the two adjacent
        elements; at A and B between the end element and the rim tangent). 0: the
        paper's string. Default (None): `BAND_BENDING_PER_WIDTH` x width.
    pin_stiffness : float or None
        Pitch track: torsional stiffness of one pin's bushings [N m/rad], on the kink
        angle at every pin and between the end links and the rim tangents. 0: free pins
        (the paper's string). Default (None): `PIN_STIFFNESS_PER_WIDTH` x width.
    """

    EA: float
    mass_per_length: float
    width: float
    pitch: float | None = None
    compression_ratio: float | None = None
    compression_transition: float = 1e-4
    bending_stiffness: float | None = None
    pin_stiffness: float | None = None

    def __post_init__(self) -> None:
        for name in ("EA", "width"):
            object.__setattr__(self, name, _require_positive("Track", name, getattr(self, name)))
        object.__setattr__(self, "mass_per_length",
                           _require_nonnegative("Track", "mass_per_length", self.mass_per_length))
        if self.pitch is not None:
            object.__setattr__(self, "pitch", _require_positive("Track", "pitch", self.pitch))
        if self.bending_stiffness is None:
            object.__setattr__(self, "bending_stiffness", BAND_BENDING_PER_WIDTH * float(self.width))
        if self.pin_stiffness is None:
            object.__setattr__(self, "pin_stiffness", PIN_STIFFNESS_PER_WIDTH * float(self.width))
        object.__setattr__(self, "bending_stiffness",
                           _require_nonnegative("Track", "bending_stiffness", self.bending_stiffness))
        object.__setattr__(self, "pin_stiffness", _require_nonnegative("Track", "pin_stiffness", self.pin_stiffness))
        if self.compression_ratio is None:
            object.__setattr__(self, "compression_ratio", 1.0 if self.has_bending else STRING_COMPRESSION_RATIO)
        eps = require_number("Track", "compression_ratio", self.compression_ratio)
        if not (0.0 < eps <= 1.0):
            raise ValueError(f"Track: compression_ratio must be in (0, 1], got {eps!r}")
        _require_positive("Track", "compression_transition", self.compression_transition)

    @property
    def is_pitch(self) -> bool:
        """True for a multi-pitch track, False for a band track."""
        return self.pitch is not None

    @property
    def has_bending(self) -> bool:
        """True if the track resists kinks (EI for a band, pin stiffness for a pitch track)."""
        return (self.pin_stiffness if self.is_pitch else self.bending_stiffness) > 0.0


@dataclass(frozen=True)
class Wheel:
    """A roadwheel touched by the track segment.

    Parameters
    ----------
    radius : float
        Rolling radius r_w [m] (where the track runs on the wheel).
    contact_stiffness : float
        Radial penalty stiffness k_w of the wheel-track contact [N/m^2], i.e. force
        per unit track length per metre of penetration (paper Eq. 7).
    """

    radius: float
    contact_stiffness: float

    def __post_init__(self) -> None:
        for name in ("radius", "contact_stiffness"):
            object.__setattr__(self, name, _require_positive("Wheel", name, getattr(self, name)))
