"""Drawing the element in Exudyn's renderer: the drawing options (`GraphicsOptions`), the
graphics data of one element state (its links, pins, ground line and pressure), and a check
that Exudyn's parser accepts such data. Used by the element's handle (`exudyn_twt.adapter.exudyn`)
and by the SolutionViewer replay (`exudyn_twt.adapter.sensors`)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

import exudyn as exu
import exudyn.graphics as exu_graphics

__all__ = ["GraphicsOptions", "validate_graphics_data"]


@dataclass
class GraphicsOptions:
    """Drawing options of the track segment in Exudyn's renderer.

    pin_radius: radius of the pin circles [m]; None: 15 % of the mean link length.
    pressure_scale: drawn depth per pressure [m/Pa]; None: fixed at the first drawn
        state with contact so that the peak pressure is drawn 20 % of the segment
        length deep (then kept, so an animation shows pressure changes).
    z: out-of-plane coordinate of the drawing (Exudyn's 3D z); a small positive
        value draws the track in front of the wheels.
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


def _graphics_from_snapshot(nodes: np.ndarray, gx: np.ndarray, gsink: np.ndarray,
                            gpress: np.ndarray, opt: GraphicsOptions,
                            gz: np.ndarray | None = None) -> list[dict]:
    """Exudyn graphics data (list of dicts) of one element state."""
    out: list[dict] = []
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
        out.append(exu_graphics.Lines(pts.tolist(), color=list(opt.link_color)))
    if opt.show_pins and m >= 1:
        r = opt.pin_radius if opt.pin_radius is not None else 0.15 * (mean_len if mean_len > 0 else 0.05)
        for p in nodes:
            out.append(exu_graphics.Circle([float(p[0]), float(p[1]), z], float(r), list(opt.pin_color)))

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
            out.append(exu_graphics.Lines(pts.tolist(), color=list(opt.ground_color)))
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
                    out.append(exu_graphics.FromPointsAndTrigs(pts.tolist(), trigs,
                                                               color=list(opt.pressure_color)))
                    out.append(exu_graphics.Lines(bot.tolist(), color=list(opt.pressure_edge_color)))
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
