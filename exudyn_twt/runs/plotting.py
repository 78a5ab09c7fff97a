"""Matplotlib drawings of a track segment: wheels, track, pins, terrain, ground pressure.

:func:`plot_segment` draws the ground pressure as the paper's Fig. 7 does: a filled band
under the terrain surface whose depth is proportional to the pressure. The vehicle
snapshots (:func:`plot_vehicle_frame`, the paper's Figs. 13-16) colour the contact
patches by pressure on one kPa scale instead, so that the pressure cannot be read as
sinkage. Also here: the one colour of each track model in every comparison plot
(:func:`model_colours`) and the min/max envelope of a long history
(:func:`plot_dense_series`).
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


def nice_ceiling(x: float) -> float:
    """The smallest of (1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 8) x 10^k that is >= ``x`` (> 0); 1 for x <= 0."""
    if not x > 0 or not np.isfinite(x):
        return 1.0
    e = 10.0 ** np.floor(np.log10(x))
    for m in (1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0):
        if m * e >= x * (1 - 1e-12):
            return float(m * e)
    return float(10.0 * e)


def pressure_cmap():
    """Colour map of the ground pressure in the vehicle snapshots: matplotlib's ``plasma``
    up to its orange (dark blue: low, orange: high; no pale end that the soil's colour hides)."""
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap
    return ListedColormap(colormaps["plasma"](np.linspace(0.0, 0.85, 256)), name="pressure")


def pressure_norm(pressure_top: float):
    """The colour scale of the ground pressure: 0 .. ``pressure_top`` [kPa]."""
    from matplotlib.colors import Normalize
    return Normalize(vmin=0.0, vmax=float(pressure_top) if pressure_top > 0 else 1.0)


def plot_vehicle_frame(ax, ax_p, frame: dict, terrain, *, xlim: tuple[float, float], pressure_top: float,
                       label_stations: bool = True, ylim: tuple[float, float] | None = None,
                       strip_width: float = 6.0):
    """Draw one sampled vehicle state: terrain, wheels, track with its pins, ground pressure.

    The ground pressure is drawn as colour (:func:`pressure_cmap`, 0 .. ``pressure_top``
    kPa) on a strip of constant width just below the soil surface under the track, so
    that it shows where the track presses and how hard, not how deep it sinks; the
    pressure panel ``ax_p`` gives it in kPa against X on the same scale.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The geometry panel (X, Z in m, equal aspect).
    ax_p : matplotlib.axes.Axes or None
        The pressure panel: ground pressure [kPa] against X [m] (shares X with ``ax``),
        its axis 0 .. ``pressure_top``.
    frame : dict
        A sampled state (``exudyn_twt.runs.run._frame``): ``q`` (N, 3) roadwheel states rear
        to front, ``seg_radii`` (N,), ``nodes`` (m, 2) the ground segment's track nodes
        (A, pins, B), ``pins`` (bool: a pitch track, the inner nodes are pins), ``gx``,
        ``gp`` [Pa], ``gs`` [m] ground points, pressure and sinkage, ``others`` (k, 3)
        idler, sprocket, rollers with ``radii`` (k,), ``spans`` (list of (m, 2) node
        arrays), ``hull`` (X, Z, phi).
    terrain : Terrain
        The course (``height(x)``).
    xlim : (float, float)
        X range [m].
    pressure_top : float
        Top of the pressure scale [kPa]: the colour scale's darkest colour and the top of
        the pressure panel. Give every snapshot of a run the same value.
    label_stations : bool
        Write the station numbers (1 = front) into the roadwheels.
    ylim : (float, float), optional
        Z range [m] of the geometry panel (default: the terrain and every wheel and the
        hull CoM).
    strip_width : float
        Width of the pressure strip [points].

    Returns
    -------
    matplotlib.cm.ScalarMappable
        The pressure colour scale [kPa], for a colour bar.

    Without ``ax_p`` the geometry panel gets an equal aspect; with it (X shared) call
    :func:`fit_equal_aspect` once the figure is complete.
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Circle
    from matplotlib.transforms import offset_copy

    x = np.linspace(xlim[0], xlim[1], 800)
    zt = terrain.height(x)
    gx, gp = np.asarray(frame["gx"], float), np.asarray(frame["gp"], float)
    gs = np.asarray(frame.get("gs", np.zeros_like(gx)), float)
    o = np.argsort(gx)
    gx, gp, gs = gx[o], gp[o] / 1e3, gs[o]               # kPa from here on
    norm = pressure_norm(pressure_top)
    cmap = pressure_cmap()
    surface = terrain.height(gx) - gs if gx.size else gx
    floor = float(np.min(zt)) - 0.15
    ax.fill_between(x, zt, floor - 10.0, color="#efe3c6", lw=0, zorder=0)     # soil to below any Z range
    ax.plot(x, zt, color="saddlebrown", lw=1.2, zorder=1, label="terrain")
    if gx.size > 1:
        # one piece per pair of ground points, coloured by their mean pressure; pieces without
        # contact are left out; the strip hangs below the surface (offset by half its width)
        mean = 0.5 * (gp[1:] + gp[:-1])
        pressed = np.maximum(gp[1:], gp[:-1]) > 0
        pieces = np.stack([np.column_stack([gx[:-1], surface[:-1]]), np.column_stack([gx[1:], surface[1:]])],
                          axis=1)[pressed]
        below = offset_copy(ax.transData, fig=ax.figure, y=-0.5 * strip_width, units="points")
        ax.add_collection(LineCollection(pieces, colors=cmap(norm(mean[pressed])), linewidths=strip_width,
                                         capstyle="projecting", transform=below, zorder=2,
                                         label="ground pressure (colour, kPa scale at the right)"))
    q = np.asarray(frame["q"], float)
    n = len(q)
    for i, ((xw, zw, phi), r) in enumerate(zip(q, frame["seg_radii"])):
        ax.add_patch(Circle((xw, zw), r, fill=False, color="0.25", lw=1.1, zorder=3))
        ax.plot([xw, xw + r * np.cos(phi)], [zw, zw + r * np.sin(phi)], color="0.25", lw=0.8, zorder=3)
        if label_stations:
            ax.text(xw - 0.45 * r * np.cos(phi), zw - 0.45 * r * np.sin(phi), str(n - i), ha="center",
                    va="center", fontsize=8, color="0.3", zorder=3, clip_on=True)
    for (xo, zo, _), r in zip(np.asarray(frame.get("others", np.zeros((0, 3))), float), frame.get("radii", [])):
        ax.add_patch(Circle((xo, zo), r, fill=False, color="0.55", lw=1.0, zorder=3))
    for nd in frame.get("spans", []):
        ax.plot(nd[:, 0], nd[:, 1], "-", color="k", lw=1.2, zorder=4)
    nodes = np.asarray(frame["nodes"], float)
    ax.plot(nodes[:, 0], nodes[:, 1], "-", color="k", lw=1.6, zorder=4, label="track")
    if frame.get("pins", False) and len(nodes) > 2:
        ax.plot(nodes[1:-1, 0], nodes[1:-1, 1], "o", color="k", mfc="white", ms=3.5, mew=1.0, zorder=5,
                label="pins")
    hull = np.asarray(frame["hull"], float)
    ax.plot([hull[0]], [hull[1]], marker="+", color="crimson", ms=9, mew=1.5, zorder=5, label="hull CoM")
    ax.set_xlim(*xlim)
    if ylim is None:
        tops = [zw + r for (_, zw, _), r in zip(q, frame["seg_radii"])]
        tops += [zo + r for (_, zo, _), r in zip(np.asarray(frame.get("others", np.zeros((0, 3))), float),
                                                  frame.get("radii", []))]
        bottoms = [zw - r for (_, zw, _), r in zip(q, frame["seg_radii"])]
        ylim = (min(floor, min(bottoms) - 0.15), max(max(tops), float(hull[1]), float(np.max(zt))) + 0.1)
    ax.set_ylim(*ylim)
    if ax_p is None:
        ax.set_aspect("equal")
    ax.set_ylabel("Z [m]")
    ax.grid(True, lw=0.3, alpha=0.5)
    if ax_p is not None:
        if gx.size:
            ax_p.fill_between(gx, gp, 0.0, color="0.85", lw=0)
            if gx.size > 1:
                curve = np.stack([np.column_stack([gx[:-1], gp[:-1]]), np.column_stack([gx[1:], gp[1:]])], axis=1)
                ax_p.add_collection(LineCollection(curve, colors=cmap(norm(0.5 * (gp[1:] + gp[:-1]))),
                                                   linewidths=1.8))
        for xw in q[:, 0]:
            ax_p.axvline(xw, color="0.6", lw=0.6, ls=":")
        ax_p.set_ylim(0.0, pressure_top)
        ax_p.set_xlim(*xlim)
        ax_p.set_ylabel("pressure [kPa]")
        ax_p.set_xlabel("X [m]")
        ax_p.grid(True, lw=0.3, alpha=0.5)
    else:
        ax.set_xlabel("X [m]")
    return ScalarMappable(norm=norm, cmap=cmap)


def fit_equal_aspect(fig, ax, ylim, passes: int = 3) -> None:
    """Give ``ax`` an equal aspect (1 m in Z as long as 1 m in X) by its Z range.

    For axes that share X with another panel (so the box cannot shrink): the figure is
    laid out, the Z range is set about the centre of ``ylim`` to the box's proportions
    (the figure grows taller if the box cannot hold ``ylim``), and again; then the layout
    is frozen so that the last Z range fits the final box exactly. ``ax`` may be a list of
    axes with ``ylim`` the list of their Z ranges (the panels of a figure, fitted together).
    """
    if isinstance(ax, (list, tuple)):
        axes, ylims = list(ax), [(float(lo), float(hi)) for lo, hi in ylim]
    else:
        axes, ylims = [ax], [(float(ylim[0]), float(ylim[1]))]

    def box(a):
        bb = a.get_window_extent()
        x0, x1 = a.get_xlim()
        per_m = bb.width / abs(x1 - x0)              # pixels per metre along X
        return per_m, bb.height / per_m

    for _ in range(passes):
        fig.draw_without_rendering()
        grow = 0.0
        for a, (lo, hi) in zip(axes, ylims):
            per_m, yr = box(a)
            if yr < (hi - lo) * (1 - 1e-3):          # too short for the content: a taller figure
                grow = max(grow, (hi - lo - yr) * per_m / fig.dpi * 1.02)
        if grow > 0.0:
            w, h = fig.get_size_inches()
            fig.set_size_inches(w, h + grow * len(axes))
            continue
        for a, (lo, hi) in zip(axes, ylims):
            yr = box(a)[1]
            c = 0.5 * (lo + hi)
            a.set_ylim(c - 0.5 * yr, c + 0.5 * yr)
    fig.draw_without_rendering()
    for a, (lo, hi) in zip(axes, ylims):
        yr = box(a)[1]
        c = 0.5 * (lo + hi)
        a.set_ylim(c - 0.5 * max(yr, hi - lo), c + 0.5 * max(yr, hi - lo))
    fig.set_layout_engine("none")


def legend_below(fig, axes=None, ncols: int | None = None, fontsize: float = 8):
    """One legend for the figure, outside (below) every axes (the figure must use the
    constrained layout); its entries are the labelled artists of ``axes`` (default: all),
    each label once."""
    seen: dict[str, object] = {}
    for ax in (fig.axes if axes is None else axes):
        for h, lab in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(lab, h)
    if not seen:
        return None
    return fig.legend(list(seen.values()), list(seen), loc="outside lower center", fontsize=fontsize,
                      ncols=ncols or min(len(seen), 5), frameon=False)

# ---------------------------------------------------------------------------
# long histories
# ---------------------------------------------------------------------------

def plot_dense_series(ax, t, y, *, color: str, bins: int = 400, label: str | None = None, lw: float = 0.7,
                      zorder: float = 2, alpha: float = 1.0, fill: bool = True) -> dict:
    """Draw the history ``y(t)`` (``t`` in s) so that it stays readable however many samples it has.

    Up to ``2 * bins`` samples: a line. More: the samples in ``bins`` equal groups (in
    sample order), each drawn as its range from the group's minimum to its maximum (so
    every peak and trough stays at its height: a filled band, or with ``fill`` False its
    two edges as thin lines, to lie over another series' band) and its mean (a line).

    Returns
    -------
    dict
        ``kind`` (``"line"`` or ``"envelope"``), ``bin_time`` (the group's duration [s];
        0 for a line) and ``artists``.
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    if t.size <= 2 * bins:
        (line,) = ax.plot(t, y, color=color, lw=lw, zorder=zorder, alpha=alpha, label=label)
        return {"kind": "line", "bin_time": 0.0, "artists": [line]}
    starts = np.linspace(0, t.size, bins + 1).astype(int)[:-1]
    ends = np.append(starts[1:], t.size)
    lo = np.minimum.reduceat(y, starts)
    hi = np.maximum.reduceat(y, starts)
    mean = np.add.reduceat(y, starts) / (ends - starts)
    tc = 0.5 * (t[starts] + t[ends - 1])
    bin_time = float((t[-1] - t[0]) / bins)
    what = f"{1e3 * bin_time:.0f} ms" if bin_time < 1 else f"{bin_time:.2g} s"
    band_label = None if label is None else f"{label}: min to max per {what}"
    if fill:
        band = [ax.fill_between(tc, lo, hi, color=color, alpha=0.3 * alpha, lw=0, zorder=zorder, label=band_label)]
    else:
        band = ax.plot(tc, hi, color=color, lw=0.5, alpha=alpha, zorder=zorder, label=band_label)
        band += ax.plot(tc, lo, color=color, lw=0.5, alpha=alpha, zorder=zorder)
    (line,) = ax.plot(tc, mean, color=color, lw=lw, alpha=alpha, zorder=zorder + 0.1,
                      label=None if label is None else f"{label}: mean per {what}")
    return {"kind": "envelope", "bin_time": bin_time, "artists": [*band, line]}


# ---------------------------------------------------------------------------
# comparison plots: one colour per model, the reference on top
# ---------------------------------------------------------------------------

MODEL_COLOURS = {"adaptive": "black", "band": "tab:blue", "fixed": "tab:orange", "stiff": "tab:green"}
"""The colour of each track model (``exudyn_twt.vehicles.vehicle_model.TRACK_VARIANTS``) in every
comparison figure and spectrum (``twt compare``, :class:`exudyn_twt.studies.study.StudyResults`)."""
OTHER_COLOURS = ("tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:gray")
"""The colours of other names (study variants), in their order."""
REFERENCE_ZORDER = 5
"""Drawing order of the reference series: above every other series of the plot."""


def model_colours(names) -> dict[str, str]:
    """One colour per name: a track model's own (:data:`MODEL_COLOURS`), other names the
    :data:`OTHER_COLOURS` in their order (cycled). The same ``names`` in the same order give
    the same colours in every plot."""
    out: dict[str, str] = {}
    k = 0
    for n in names:
        if n in out:
            continue
        if n in MODEL_COLOURS:
            out[n] = MODEL_COLOURS[n]
        else:
            out[n] = OTHER_COLOURS[k % len(OTHER_COLOURS)]
            k += 1
    return out


def series_style(colour: str, reference: bool) -> dict:
    """Line style of one series of a comparison plot: the reference thin and on top
    (:data:`REFERENCE_ZORDER`), the others wider and beneath it, so both stay visible."""
    if reference:
        return {"color": colour, "lw": 0.75, "zorder": REFERENCE_ZORDER}
    return {"color": colour, "lw": 1.3, "alpha": 0.8, "zorder": REFERENCE_ZORDER - 2}
