"""Matplotlib drawings of a track segment: wheels, track, pins, terrain, ground pressure.

The ground pressure is drawn as the paper does (Figs. 7, 13-16): a filled band under
the terrain surface whose depth is proportional to the pressure.
"""
from __future__ import annotations

import numpy as np


def pressure_scale_for(pressure_max: float, depth: float = 0.25) -> float:
    """Scale [m/Pa] that draws ``pressure_max`` [Pa] as a band ``depth`` [m] deep."""
    return depth / pressure_max if pressure_max > 0 else 0.0


def plot_segment(ax, segment, sol, q, *, pressure_scale: float | None = None, label: str | None = None,
                 color: str = "k", margin: float = 0.6, show_terrain: bool = True):
    """Draw one solved segment on matplotlib axes ``ax`` (units: m).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    segment : TrackSegment
    sol : SegmentSolution
        The solution to draw.
    q : array_like, shape (N, 3)
        The wheel states of ``sol`` (X, Z, phi).
    pressure_scale : float, optional
        Drawing depth per pascal [m/Pa]; default: the peak pressure is 0.25 m deep.
    label : str, optional
        Legend label of the track line.
    color : str
        Colour of the track.
    margin : float
        Terrain drawn this far [m] beyond the first and last wheel.
    show_terrain : bool
        Draw the terrain line and the pressure band.

    Returns
    -------
    float
        The pressure scale used [m/Pa].
    """
    from matplotlib.patches import Circle, Polygon

    q = np.asarray(q, float)
    for (x, z, phi), r in zip(q, segment.radii):
        ax.add_patch(Circle((x, z), r, fill=False, color="0.35", lw=1.0))
        ax.plot([x, x + r * np.cos(phi)], [z, z + r * np.sin(phi)], color="0.35", lw=0.8)
    nodes = sol.nodes
    ax.plot(nodes[:, 0], nodes[:, 1], "-", color=color, lw=1.6, label=label)
    if segment.track.pitch is not None:
        ax.plot(nodes[1:-1, 0], nodes[1:-1, 1], "o", color=color, ms=3)
    if show_terrain and segment.terrain is not None:
        x = np.linspace(q[0, 0] - segment.radii[0] - margin, q[-1, 0] + segment.radii[-1] + margin, 600)
        ax.plot(x, segment.terrain.height(x), color="saddlebrown", lw=1.2)
        g = sol.ground
        if g.x.size and g.pressure.max() > 0:
            if pressure_scale is None:
                pressure_scale = pressure_scale_for(float(g.pressure.max()))
            o = np.argsort(g.x)
            gx = g.x[o]
            top = segment.terrain.height(gx)
            bottom = top - g.pressure[o] * pressure_scale
            poly = np.vstack([np.column_stack([gx, top]), np.column_stack([gx[::-1], bottom[::-1]])])
            ax.add_patch(Polygon(poly, closed=True, color="gold", alpha=0.8, lw=0))
    ax.set_aspect("equal")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Z [m]")
    return pressure_scale or 0.0
