"""Drawing the element in Exudyn's renderer: the drawing options (`GraphicsOptions`), the
graphics data of one element state (its links, pins, ground line and pressure), and a check
that Exudyn's parser accepts such data. Used by the element's handle (`exudyn_twt.adapter.exudyn`)
and by the SolutionViewer replay (`exudyn_twt.adapter.sensors`).

A track side of a 3D vehicle (`exudyn_twt.adapter.three_d`) draws the same planar drawing
through a :class:`PlaneFrame`: the map of the drawing's coordinates (x = X, y = Z, z = the
out-of-plane offset) to world points in the side's vertical plane."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

import exudyn as exu
import exudyn.graphics as exu_graphics

__all__ = ["GraphicsOptions", "PlaneFrame", "validate_graphics_data"]

PIN_POLYGON_POINTS = 12
"""Corners of the polygon a pin is drawn as in 3D (Exudyn's ``Circle`` lies in the x-y plane)."""


@dataclass
class GraphicsOptions:
    """Drawing options of the track segment in Exudyn's renderer.

    pin_radius: radius of the pin circles [m]; None: 15 % of the mean link length.
    pressure_scale: drawn depth per pressure [m/Pa]; None: fixed at the first drawn
        state with contact so that the peak pressure is drawn 20 % of the segment
        length deep (then kept, so an animation shows pressure changes).
    z: out-of-plane coordinate of the drawing (Exudyn's 3D z); a small positive
        value draws the track in front of the wheels. In 3D (:class:`PlaneFrame`): the
        offset from the side's plane, outward (away from the hull's centre line).
    """

    show_links: bool = True
    show_pins: bool = True
    show_pressure: bool = True
    show_ground: bool = True
    pin_radius: float | None = None
    pressure_scale: float | None = None
    z: float = 0.01
    link_color: Sequence[float] = (0.15, 0.15, 0.15, 1.0)
    pin_color: Sequence[float] = (0.8, 0.1, 0.1, 1.0)
    pressure_color: Sequence[float] = (0.2, 0.4, 0.9, 0.6)
    pressure_edge_color: Sequence[float] = (0.1, 0.2, 0.6, 1.0)
    ground_color: Sequence[float] = (0.45, 0.3, 0.1, 1.0)


@dataclass(frozen=True)
class PlaneFrame:
    """The map of the planar drawing into a track side's vertical plane in 3D.

    A drawing point (x, y, z) = (X, Z, out-of-plane offset) goes to the world point
    ``O + X e_x + Z e_z + outward z e_y``: O = (origin, 0) the plane's origin, e_x =
    (heading, 0) the hull's heading, e_z the world vertical, e_y = e_z x e_x, and
    ``outward`` +1 for a side left of the hull's centre line (y_s >= 0), -1 right of it,
    so that a positive ``GraphicsOptions.z`` draws the track outside its wheels.
    (`exudyn_twt.adapter.three_d._Frame` holds O and e_x of a side's plane at a state.)
    """

    origin: tuple[float, float]
    heading: tuple[float, float]
    outward: float = 1.0

    def __call__(self, pts: np.ndarray) -> np.ndarray:
        """World points (K, 3) of drawing points ``pts`` (K, 3)."""
        pts = np.asarray(pts, dtype=float).reshape(-1, 3)
        o0, o1 = (float(v) for v in self.origin)
        e0, e1 = (float(v) for v in self.heading)
        lat = float(self.outward) * pts[:, 2]
        return np.column_stack([o0 + pts[:, 0] * e0 - lat * e1, o1 + pts[:, 0] * e1 + lat * e0, pts[:, 1]])


def _pin_polygons(centres: np.ndarray, z: float, r: float) -> np.ndarray:
    """Closed polygons (m, PIN_POLYGON_POINTS + 1, 3) of pin circles of radius ``r`` round
    ``centres`` (m, 2) in the drawing's x-y plane at ``z``."""
    a = np.linspace(0.0, 2.0 * np.pi, PIN_POLYGON_POINTS + 1)
    a[-1] = 0.0
    m = centres.shape[0]
    out = np.empty((m, a.size, 3))
    out[:, :, 0] = centres[:, :1] + r * np.cos(a)
    out[:, :, 1] = centres[:, 1:2] + r * np.sin(a)
    out[:, :, 2] = z
    return out


def _graphics_from_snapshot(nodes: np.ndarray, gx: np.ndarray, gsink: np.ndarray,
                            gpress: np.ndarray, opt: GraphicsOptions,
                            gz: np.ndarray | None = None, frame: PlaneFrame | None = None) -> list[dict]:
    """Exudyn graphics data (list of dicts) of one element state.

    ``frame`` None: the planar drawing (x = X, y = Z, z = ``opt.z``). A :class:`PlaneFrame`:
    the same drawing with every point mapped by it, the pins as closed polygons
    (``Lines``) in the plane instead of ``Circle`` (which Exudyn draws in the x-y plane).
    """
    out: list[dict] = []
    W = (lambda a: a) if frame is None else frame
    z = float(opt.z)
    nodes = np.asarray(nodes, dtype=float).reshape(-1, 2)
    nodes = nodes[np.all(np.isfinite(nodes), axis=1)]
    m = nodes.shape[0]
    if m >= 2:
        seg_len = np.linalg.norm(np.diff(nodes, axis=0), axis=1)
        mean_len = float(np.mean(seg_len)) if seg_len.size else 0.0
        span = float(np.sum(seg_len))
    else:
        mean_len = span = 0.0
    if opt.show_links and m >= 2:
        pts = np.column_stack([nodes, np.full(m, z)])
        out.append(exu_graphics.Lines(W(pts).tolist(), color=list(opt.link_color)))
    if opt.show_pins and m >= 1:
        r = opt.pin_radius if opt.pin_radius is not None else 0.15 * (mean_len if mean_len > 0 else 0.05)
        if frame is None:
            for p in nodes:
                out.append(exu_graphics.Circle([float(p[0]), float(p[1]), z], float(r), list(opt.pin_color)))
        else:       # all pins' polygons mapped at once
            polys = frame(_pin_polygons(nodes, z, float(r)).reshape(-1, 3)).reshape(m, -1, 3)
            for poly in polys:
                out.append(exu_graphics.Lines(poly.tolist(), color=list(opt.pin_color)))

    gx = np.zeros(0) if gx is None else np.asarray(gx, dtype=float).ravel()
    gsink = np.zeros(0) if gsink is None else np.asarray(gsink, dtype=float).ravel()
    gpress = np.zeros(0) if gpress is None else np.asarray(gpress, dtype=float).ravel()
    k = min(gx.size, gpress.size)
    if k >= 2 and m >= 2 and (opt.show_pressure or opt.show_ground):
        gx, gpress = gx[:k], gpress[:k]
        gsink = gsink[:k] if gsink.size >= k else np.zeros(k)
        # track bottom at the sample points: reported z, else the node polyline at X
        if gz is not None and np.size(gz) >= k:
            ztrack = np.asarray(gz, dtype=float).ravel()[:k]
        else:
            nx, nz = nodes[:, 0], nodes[:, 1]
            o2 = np.argsort(nx)
            ztrack = np.interp(gx, nx[o2], nz[o2])
        ok = np.isfinite(gx) & np.isfinite(gpress) & np.isfinite(gsink) & np.isfinite(ztrack)
        order = np.argsort(gx[ok])
        gx, gpress, gsink, ztrack = (a[ok][order] for a in (gx, gpress, gsink, ztrack))
        zsurf = ztrack + gsink              # sinkage = z_terrain - Z_track
        if opt.show_ground and gx.size >= 2:
            pts = np.column_stack([gx, zsurf, np.full(gx.size, z)])
            out.append(exu_graphics.Lines(W(pts).tolist(), color=list(opt.ground_color)))
        if opt.show_pressure and gx.size >= 2:
            pmax = float(np.max(np.abs(gpress))) if gpress.size else 0.0
            if opt.pressure_scale is None and pmax > 0 and span > 0:
                opt.pressure_scale = 0.2 * span / pmax
            scale = opt.pressure_scale or 0.0
            if scale > 0 and pmax > 0:
                depth = scale * np.maximum(gpress, 0.0)
                top = np.column_stack([gx, ztrack, np.full(gx.size, z)])
                bot = np.column_stack([gx, ztrack - depth, np.full(gx.size, z)])
                pts = np.vstack([top, bot])
                n = gx.size
                trigs = []
                for i in range(n - 1):
                    if depth[i] <= 0 and depth[i + 1] <= 0:
                        continue
                    # counter-clockwise seen from +z
                    trigs.append([i, n + i, n + i + 1])
                    trigs.append([i, n + i + 1, i + 1])
                if trigs:
                    out.append(exu_graphics.FromPointsAndTrigs(W(pts).tolist(), trigs,
                                                               color=list(opt.pressure_color)))
                    out.append(exu_graphics.Lines(W(bot).tolist(), color=list(opt.pressure_edge_color)))
    return out


def validate_graphics_data(mbs_or_none, graphics_data: list) -> None:
    """Raise if ``graphics_data`` is not accepted by Exudyn's graphics-data parser.

    Uses a throw-away SystemContainer: the data is given to an ``ObjectGround`` whose
    ``VObjectGround(graphicsData=...)`` is parsed in C++ (type, color, point counts).
    """
    from exudyn.itemInterface import ObjectGround, VObjectGround
    sc = exu.SystemContainer()
    m = sc.AddSystem()
    m.AddObject(ObjectGround(visualization=VObjectGround(graphicsData=list(graphics_data))))
