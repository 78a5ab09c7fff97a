"""Finite-element meshes of the track segment and the material shear-displacement field.

A mesh gives the material (unstretched) coordinates s of the nodes as a function of the
segment's unstretched length L and of the material label sigma_A of the track point at
A. Every node coordinate has the form ``s_k = s0_k + a_k L + b_k sigma_A`` so that its
derivative with respect to the wheel coordinates is ``a_k dL/dq + b_k dsigma_A/dq``.

- `UniformMesh`: nodes at fixed fractions of L (band track, and the pitch track
  "without adaptive meshing").
- `PinMesh`: nodes at A, at the pins inside the segment, and at B (adaptive pitch
  track, paper Eq. 21-22). Pin k is the material point with label k * pitch; its
  coordinate is s = k * pitch - sigma_A. The set of pins is frozen between commits.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class NodeCoordinates:
    """Node material coordinates and their sensitivities (all [m] or dimensionless)."""

    s: np.ndarray   # (m,) material coordinate of each node, 0 at A, L at B
    a: np.ndarray   # (m,) ds/dL
    b: np.ndarray   # (m,) ds/dsigma_A


class UniformMesh:
    """``elements`` equal elements spanning the current unstretched length L."""

    adaptive = False

    def __init__(self, elements: int):
        if int(elements) != elements or elements < 1:
            raise ValueError(f"elements must be a positive integer, got {elements!r}")
        self.elements = int(elements)
        frac = np.arange(self.elements + 1) / self.elements
        self._a = frac
        self._b = np.zeros_like(frac)
        self._s0 = np.zeros_like(frac)

    @property
    def nodes(self) -> int:
        return self.elements + 1

    def coordinates(self, L: float, sigma_A: float) -> NodeCoordinates:
        return NodeCoordinates(s=self._a * L, a=self._a, b=self._b)

    def remeshed(self, L: float, sigma_A: float, margin: float = 0.0) -> "UniformMesh":
        return self

    def affine(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(s0, a, b) with s = s0 + a L + b sigma_A for every node (for the compiled path)."""
        return self._s0, self._a, self._b


class PinMesh:
    """Adaptive pitch mesh: A, the pins with labels ``pins * pitch``, and B.

    Parameters
    ----------
    pitch : float
        Link pitch d [m].
    pins : array of int
        Integer labels of the pins inside the segment, increasing from A to B.
    min_fraction : float
        Partial elements at A or B shorter than ``min_fraction * pitch`` are merged with
        their neighbour at re-mesh (the pin is dropped from the segment).
    """

    adaptive = True

    def __init__(self, pitch: float, pins: np.ndarray, min_fraction: float = 0.1):
        self.pitch = float(pitch)
        self.pins = np.asarray(pins, dtype=np.int64)
        self.min_fraction = float(min_fraction)
        m = self.pins.size + 2
        self._b = np.zeros(m)
        self._b[1:-1] = -1.0
        self._a = np.zeros(m)
        self._a[-1] = 1.0
        self._labels = self.pins * self.pitch

    @classmethod
    def for_segment(cls, pitch: float, L: float, sigma_A: float, min_fraction: float = 0.1) -> "PinMesh":
        """Mesh with every pin whose coordinate lies in [d0, L - d0], d0 = min_fraction * pitch."""
        d0 = min_fraction * pitch
        k_lo = math.ceil((sigma_A + d0) / pitch - 1e-12)
        k_hi = math.floor((sigma_A + L - d0) / pitch + 1e-12)
        return cls(pitch, np.arange(k_lo, k_hi + 1), min_fraction)

    @property
    def nodes(self) -> int:
        return self.pins.size + 2

    @property
    def elements(self) -> int:
        return self.pins.size + 1

    def coordinates(self, L: float, sigma_A: float) -> NodeCoordinates:
        s = np.empty(self.nodes)
        s[0] = 0.0
        s[1:-1] = self._labels - sigma_A
        s[-1] = L
        return NodeCoordinates(s=s, a=self._a, b=self._b)

    def remeshed(self, L: float, sigma_A: float, margin: float = 0.0) -> "PinMesh":
        """The mesh for the next step; ``self`` when the set of pins does not change.

        Pins closer than ``max(min_fraction * pitch, margin)`` [m] to A or B leave the
        segment. ``margin`` is how far the track may slide through A or B within the next
        step (the segment passes twice the last step's travel): a frozen pin must not
        reach A or B before the next re-mesh, or its element would vanish.
        """
        d0 = max(self.min_fraction * self.pitch, float(margin))
        k_lo = math.ceil((sigma_A + d0) / self.pitch - 1e-12)
        k_hi = math.floor((sigma_A + L - d0) / self.pitch + 1e-12)
        pins = self.pins
        if k_hi - k_lo + 1 == pins.size and (pins.size == 0 or (pins[0] == k_lo and pins[-1] == k_hi)):
            return self
        return PinMesh(self.pitch, np.arange(k_lo, k_hi + 1), self.min_fraction)

    def affine(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(s0, a, b) with s = s0 + a L + b sigma_A for every node (for the compiled path)."""
        aff = self.__dict__.get("_affine")
        if aff is None:
            s0 = np.zeros(self.nodes)
            s0[1:-1] = self._labels
            aff = self._affine = (s0, self._a, self._b)
        return aff


class ShearField:
    """Shear displacement j [m] on a uniform material grid (labels ``k * spacing``).

    j is history: it belongs to material points, grows with the slip while a point is
    in ground contact and is reset to zero when the point leaves the ground. Between
    grid points it is interpolated linearly in the material label.
    """

    def __init__(self, spacing: float, first: int = 0, values: np.ndarray | None = None):
        self.spacing = float(spacing)
        self.first = int(first)
        self.values = np.zeros(0) if values is None else np.asarray(values, float)

    @classmethod
    def _of(cls, spacing: float, first: int, values: np.ndarray) -> "ShearField":
        """A field from already checked parts (float spacing, int first, float64 values): the
        commit's constructor, one per step."""
        self = cls.__new__(cls)
        self.spacing, self.first, self.values = spacing, first, values
        return self

    def sample(self, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Committed j at material labels ``sigma`` [m] and its slope dj/dsigma [-]."""
        nv = self.values.size
        if nv < 2:
            z = np.zeros_like(sigma)
            return z, z.copy()
        t = sigma / self.spacing - self.first
        inside = (t >= 0.0) & (t <= nv - 1)
        i = np.minimum(np.maximum(t, 0.0), nv - 2).astype(np.int64)
        v0 = self.values[i]
        dv = self.values[i + 1] - v0
        return (v0 + (t - i) * dv) * inside, dv * (inside / self.spacing)

    def labels_covering(self, sigma_lo: float, sigma_hi: float) -> np.ndarray:
        """Integer grid indices whose labels cover [sigma_lo, sigma_hi] with one cell margin."""
        k0 = math.floor(sigma_lo / self.spacing) - 1
        k1 = math.ceil(sigma_hi / self.spacing) + 1
        return np.arange(k0, k1 + 1)

    def committed_at(self, k: np.ndarray) -> np.ndarray:
        """Committed values at integer grid indices ``k`` (zero where none stored)."""
        out = np.zeros(k.size)
        if self.values.size:
            idx = k - self.first
            ok = (idx >= 0) & (idx < self.values.size)
            out[ok] = self.values[idx[ok]]
        return out
