"""Terrain in 3D: height fields z(x, y) and the planar profile the element samples along a line.

Frames (spec three-d.md Sec. 1): world x forward, y to the left, z up, heights and lengths in m.
Three fields, one interface (`Field`):

- :class:`HeightField`: a regular grid with bilinear interpolation (e.g. a surveyed patch,
  :meth:`HeightField.from_csv`);
- :class:`TwistCourse`: two profiles, the left side's along y = +gauge/2 and the right side's
  along y = -gauge/2, linear between them (:func:`twist_course` builds one whose bumps
  alternate sides);
- :class:`UniformField`: a 2D course z(x) under both tracks (height independent of y), so the
  planar courses (`courses`) run unchanged in 3D.

Every field answers ``height(x, y)``, ``gradient(x, y)`` and
``profile_along(origin_xy, heading_rad, x_min, x_max, spacing)``, the planar
:class:`~exudyn_twt.terramechanics.terrain.Terrain` under a track's ground line (spec Sec. 1:
z_t(X) = z(origin + X e_x), e_x = (cos h, sin h)). Where the field is piecewise linear along
the line (a `UniformField` at any heading; a `HeightField` or `TwistCourse` along a grid or
side direction) the profile is exact on the whole line: its breakpoints are the field's kinks
along the line and the window and spacing are only checked; elsewhere it is sampled at the
spacing on [x_min, x_max] plus every kink there.

`get_height_field` looks fields up by name: ``"twist"`` and the planar course names of
`courses.get_course` (as a `UniformField`), or a CSV path. It is separate from
`courses.get_course`, whose registry returns planar terrains only (adding a 3D name there
would change what `courses.course_names` lists).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from exudyn_twt.terramechanics import courses
from exudyn_twt.terramechanics.courses import _real
from exudyn_twt.terramechanics.terrain import Terrain, csv_cells, read_csv_text

__all__ = [
    "Field",
    "HeightField",
    "TwistCourse",
    "UniformField",
    "twist_course",
    "get_height_field",
    "height_field_names",
    "CSV_COLUMNS",
    "MAX_PROFILE_POINTS",
]

CSV_COLUMNS = ("x_m", "y_m", "z_m")
"""The columns of a height-field CSV file (long format, one row per grid node)."""

MAX_PROFILE_POINTS = 2_000_000
"""Most points `Field.profile_along` makes; a finer spacing is refused (it names the count)."""


def _axis(name: str, values: ArrayLike) -> np.ndarray:
    """A grid axis: 1-D, >= 2 finite, strictly increasing values (read-only copy)."""
    a = np.array(values, dtype=float, copy=True)
    if a.ndim != 1 or a.size < 2:
        raise ValueError(f"{name} must be a 1-D sequence of at least 2 values, got shape {a.shape}")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise ValueError(f"{name}[{int(bad[0])}] = {float(a[bad[0]])!r} is not finite")
    bad = np.flatnonzero(np.diff(a) <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise ValueError(f"{name} must be strictly increasing: {name}[{i}] = {float(a[i])!r} is not greater "
                         f"than {name}[{i - 1}] = {float(a[i - 1])!r}")
    a.setflags(write=False)
    return a


def _out(value: np.ndarray, scalar: bool) -> float | np.ndarray:
    return float(value) if scalar else value


class Field:
    """What the 3D terrains share: ``height``, ``gradient`` and the planar profile along a line.

    A subclass implements :meth:`height`, :meth:`gradient`, ``_kinks(ox, oy, c, s)`` (the
    line parameters X where the field's piecewise structure changes along the line
    ``(ox, oy) + X (c, s)``) and ``_linear_along(ox, oy, c, s)`` (whether the field is
    piecewise linear along that line, with kinks only at those X).
    """

    def height(self, x: ArrayLike, y: ArrayLike) -> float | np.ndarray:
        """Height z(x, y) [m], broadcast over x, y [m] (float for scalar input)."""
        raise NotImplementedError

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[float | np.ndarray, float | np.ndarray]:
        """(dz/dx, dz/dy) [-] at (x, y) [m], broadcast."""
        raise NotImplementedError

    def _kinks(self, ox: float, oy: float, c: float, s: float) -> np.ndarray:
        raise NotImplementedError

    def _linear_along(self, ox: float, oy: float, c: float, s: float) -> bool:
        raise NotImplementedError

    def _exact_profile(self, ox: float, oy: float, c: float, s: float) -> Terrain | None:
        """The exact profile along the line where the subclass has one of its own (None: build
        it from the kinks)."""
        return None

    def profile_along(self, origin_xy: ArrayLike, heading_rad: float, x_min: float, x_max: float,
                      spacing: float) -> Terrain:
        """The planar terrain under the ground line ``origin + X (cos h, sin h)``.

        Parameters
        ----------
        origin_xy : array_like, shape (2,)
            World (x, y) [m] of the line's origin (the track frame's origin, spec Sec. 1).
        heading_rad : float
            Heading h [rad] of the line (of the track frame's e_x), from the world x axis
            towards y.
        x_min, x_max : float
            Window of the line parameter X [m], x_min < x_max.
        spacing : float
            Largest sample spacing [m], > 0, where the field is not piecewise linear along the
            line; at most `MAX_PROFILE_POINTS` samples.

        Returns
        -------
        Terrain
            Breakpoints X [m] (distance along the line from the origin) and heights. Where the
            field is piecewise linear along the line the profile is exact on the whole line
            (its breakpoints are the field's kinks along it, the window is not applied). Else
            the breakpoints are ``x_min + k spacing``, x_max and every kink inside the window,
            the heights the field's there (so between samples the profile is the chord of the
            field), and outside the window the profile is constant (Terrain's extension), not
            the field.

        Raises
        ------
        ValueError
            For a bad origin, heading, window or spacing (the message names it and the value),
            before any sampling.
        """
        try:
            o = np.asarray(origin_xy, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"origin_xy must be a pair (x, y) of numbers in m, got {origin_xy!r}") from None
        if o.shape != (2,) or not np.all(np.isfinite(o)):
            raise ValueError(f"origin_xy must be a pair (x, y) of finite numbers in m, got {origin_xy!r}")
        h = _real("heading_rad", heading_rad)
        a = _real("x_min", x_min)
        b = _real("x_max", x_max)
        if not b > a:
            raise ValueError(f"x_max = {x_max!r} must be greater than x_min = {x_min!r}")
        step = _real("spacing", spacing, "positive")
        count = math.ceil((b - a) / step) + 1
        if count > MAX_PROFILE_POINTS:
            raise ValueError(f"spacing = {spacing!r} m gives {count} samples on [{a!r}, {b!r}] m, more than "
                             f"MAX_PROFILE_POINTS = {MAX_PROFILE_POINTS}")
        ox, oy = float(o[0]), float(o[1])
        c, s = math.cos(h), math.sin(h)
        exact = self._exact_profile(ox, oy, c, s)
        if exact is not None:
            return exact
        kinks = np.asarray(self._kinks(ox, oy, c, s), dtype=float)
        kinks = kinks[np.isfinite(kinks)]
        if self._linear_along(ox, oy, c, s):
            X = np.unique(kinks) if kinks.size else np.array([a])
        else:
            uniform = a + step * np.arange(count - 1)
            inside = kinks[(kinks > a) & (kinks < b)]
            X = np.unique(np.concatenate([uniform, [b], inside]))
        Z = np.asarray(self.height(ox + X * c, oy + X * s), dtype=float)
        return Terrain(X, Z)


# --------------------------------------------------------------------------- grid
class HeightField(Field):
    """Height field on a regular grid, bilinear between the nodes.

    Parameters
    ----------
    x : array_like, shape (nx,)
        Grid x [m], finite, strictly increasing, nx >= 2 (spacing need not be uniform).
    y : array_like, shape (ny,)
        Grid y [m], finite, strictly increasing, ny >= 2.
    z : array_like, shape (ny, nx)
        Heights [m], finite: ``z[j, i]`` is the height at ``(x[i], y[j])`` (rows along y, as
        ``numpy.meshgrid(x, y)`` lays them out).

    Notes
    -----
    Inside a cell ``z = (1-t)(1-u) z00 + t (1-u) z10 + (1-t) u z01 + t u z11`` with
    t, u the cell coordinates in [0, 1]: exact for any plane a + b x + c y, the node heights at
    the nodes. Outside the grid the height is constant along the outward direction: the query
    point is clamped to the grid rectangle (the edge's value, as a planar `Terrain` extends its
    end heights), and the gradient component across the edge is 0 there. On a grid line the
    gradient is that of the cell on the side of larger x (y), as `Terrain.slope` takes the
    piece on the right.

    Raises
    ------
    ValueError
        For a bad axis or a z of the wrong shape or with a non-finite value; the message names
        the first bad index and value.
    """

    def __init__(self, x: ArrayLike, y: ArrayLike, z: ArrayLike) -> None:
        self.x: np.ndarray = _axis("x", x)
        self.y: np.ndarray = _axis("y", y)
        za = np.array(z, dtype=float, copy=True)
        if za.shape != (self.y.size, self.x.size):
            raise ValueError(f"z must have shape (ny, nx) = ({self.y.size}, {self.x.size}) (rows along y), "
                             f"got {za.shape}")
        bad = np.argwhere(~np.isfinite(za))
        if bad.size:
            j, i = (int(v) for v in bad[0])
            raise ValueError(f"z[{j}, {i}] = {float(za[j, i])!r} (at x = {float(self.x[i])!r}, "
                             f"y = {float(self.y[j])!r}) is not finite")
        za.setflags(write=False)
        self.z: np.ndarray = za

    @property
    def shape(self) -> tuple[int, int]:
        """(ny, nx), the shape of :attr:`z`."""
        return self.z.shape

    def _cells(self, x: np.ndarray, y: np.ndarray):
        """Cell indices (i, j), cell coordinates (t, u) and whether x, y lie inside the grid."""
        xs, ys = self.x, self.y
        xc = np.clip(x, xs[0], xs[-1])
        yc = np.clip(y, ys[0], ys[-1])
        i = np.clip(np.searchsorted(xs, xc, side="right") - 1, 0, xs.size - 2)
        j = np.clip(np.searchsorted(ys, yc, side="right") - 1, 0, ys.size - 2)
        dx = xs[i + 1] - xs[i]
        dy = ys[j + 1] - ys[j]
        t = (xc - xs[i]) / dx
        u = (yc - ys[j]) / dy
        in_x = (x >= xs[0]) & (x < xs[-1])
        in_y = (y >= ys[0]) & (y < ys[-1])
        return i, j, t, u, dx, dy, in_x, in_y

    def height(self, x: ArrayLike, y: ArrayLike) -> float | np.ndarray:
        """Bilinear height z(x, y) [m], broadcast over x, y [m]; clamped (constant) outside the
        grid; NaN propagates."""
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        i, j, t, u, *_ = self._cells(xa, ya)
        z = self.z
        h = ((1.0 - t) * (1.0 - u) * z[j, i] + t * (1.0 - u) * z[j, i + 1]
             + (1.0 - t) * u * z[j + 1, i] + t * u * z[j + 1, i + 1])
        h = np.where(np.isnan(xa) | np.isnan(ya), np.nan, h)
        return _out(h, xa.ndim == 0)

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[float | np.ndarray, float | np.ndarray]:
        """(dz/dx, dz/dy) [-] of the bilinear field at (x, y) [m]; the component across an edge
        is 0 outside the grid (and on the last grid line, where the outside begins)."""
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        i, j, t, u, dx, dy, in_x, in_y = self._cells(xa, ya)
        z = self.z
        gx = ((1.0 - u) * (z[j, i + 1] - z[j, i]) + u * (z[j + 1, i + 1] - z[j + 1, i])) / dx
        gy = ((1.0 - t) * (z[j + 1, i] - z[j, i]) + t * (z[j + 1, i + 1] - z[j, i + 1])) / dy
        nan = np.isnan(xa) | np.isnan(ya)
        gx = np.where(nan, np.nan, np.where(in_x, gx, 0.0))
        gy = np.where(nan, np.nan, np.where(in_y, gy, 0.0))
        return _out(gx, xa.ndim == 0), _out(gy, xa.ndim == 0)

    def _kinks(self, ox, oy, c, s):
        parts = []
        if c != 0.0:
            parts.append((self.x - ox) / c)
        if s != 0.0:
            parts.append((self.y - oy) / s)
        return np.concatenate(parts)

    def _linear_along(self, ox, oy, c, s):
        return c == 0.0 or s == 0.0      # bilinear is linear along a grid direction

    # ------------------------------------------------------------------ CSV
    @classmethod
    def from_csv(cls, path: str | Path) -> "HeightField":
        """Read a grid from a CSV file in long format.

        Parameters
        ----------
        path : str or pathlib.Path
            A header line naming the columns ``x_m``, ``y_m``, ``z_m`` (metres; case-insensitive,
            any column order, other columns ignored), then one row per grid node, rows in any
            order. Text after ``#`` is a comment; blank lines are skipped. The nodes must form a
            full rectangular grid: every pair of the distinct x and y values exactly once.

        Returns
        -------
        HeightField

        Raises
        ------
        ValueError
            If the file cannot be read; a column is missing (names it and the columns found); a
            row is short, a cell is not a number or not finite (names the line, the column and
            the text); a node appears twice (names both lines); the grid is not rectangular
            (names a missing node and the counts); fewer than 2 distinct x or y.
        """
        path = Path(path)
        text = read_csv_text(path, "height-field")
        header: list[str] | None = None
        cols: dict[str, int] = {}
        xs: list[float] = []
        ys: list[float] = []
        zs: list[float] = []
        seen: dict[tuple[float, float], int] = {}
        for lineno, cells in csv_cells(text.splitlines()):
            if header is None:
                header = cells
                lower = [h.lower() for h in header]
                for want in CSV_COLUMNS:
                    if want not in lower:
                        raise ValueError(f"{path}: missing column {want!r}; columns found: {header}")
                    cols[want] = lower.index(want)
                continue
            vals = []
            for want in CSV_COLUMNS:
                k = cols[want]
                if k >= len(cells):
                    raise ValueError(f"{path}, line {lineno}: row has {len(cells)} cells, no value for "
                                     f"column {want!r}")
                try:
                    v = float(cells[k])
                except ValueError:
                    raise ValueError(f"{path}, line {lineno}: column {want!r}: cannot read {cells[k]!r} "
                                     f"as a number") from None
                if not math.isfinite(v):
                    raise ValueError(f"{path}, line {lineno}: column {want!r}: value {cells[k]!r} is not finite")
                vals.append(v)
            key = (vals[0], vals[1])
            if key in seen:
                raise ValueError(f"{path}, line {lineno}: node (x_m, y_m) = ({vals[0]!r}, {vals[1]!r}) "
                                 f"repeats line {seen[key]}")
            seen[key] = lineno
            xs.append(vals[0])
            ys.append(vals[1])
            zs.append(vals[2])
        if header is None:
            raise ValueError(f"{path}: no header line found (expected columns {', '.join(CSV_COLUMNS)})")
        if not xs:
            raise ValueError(f"{path}: no data rows after the header")
        gx = np.unique(xs)
        gy = np.unique(ys)
        if gx.size < 2 or gy.size < 2:
            raise ValueError(f"{path}: a grid needs at least 2 distinct x_m and 2 distinct y_m, got "
                             f"{gx.size} and {gy.size}")
        if len(xs) != gx.size * gy.size:
            for yv in gy:
                for xv in gx:
                    if (float(xv), float(yv)) not in seen:
                        raise ValueError(
                            f"{path}: not a rectangular grid: {len(xs)} nodes for {gx.size} distinct x_m "
                            f"x {gy.size} distinct y_m; no row for the node (x_m, y_m) = "
                            f"({float(xv)!r}, {float(yv)!r})")
        z = np.empty((gy.size, gx.size))
        i = np.searchsorted(gx, xs)
        j = np.searchsorted(gy, ys)
        z[j, i] = zs
        return cls(gx, gy, z)

    def to_csv(self, path: str | Path) -> None:
        """Write the grid to ``path`` in the long format of :meth:`from_csv` (columns
        ``x_m,y_m,z_m``, rows along x within y, full precision, so it reads back exactly)."""
        lines = ["# exudyn_twt height field, bilinear on a regular grid; x, y, z in m", ",".join(CSV_COLUMNS)]
        for j, yv in enumerate(self.y.tolist()):
            for i, xv in enumerate(self.x.tolist()):
                lines.append(f"{xv!r},{yv!r},{float(self.z[j, i])!r}")
        Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")

    def __repr__(self) -> str:
        return (f"HeightField({self.x.size} x {self.y.size} nodes, x=[{self.x[0]:g}, {self.x[-1]:g}] m, "
                f"y=[{self.y[0]:g}, {self.y[-1]:g}] m, z=[{self.z.min():g}, {self.z.max():g}] m)")


# --------------------------------------------------------------------------- twist
class TwistCourse(Field):
    """Two side profiles: the left track's along y = +gauge/2, the right's along y = -gauge/2.

    Parameters
    ----------
    left, right : Terrain
        The profiles z(x) [m] of the left and the right side (x forward, spec Sec. 1).
    gauge : float
        Track gauge B [m], > 0, centre to centre of the two tracks.

    Notes
    -----
    ``z(x, y) = (1 - w) z_right(x) + w z_left(x)``, ``w = (y + B/2) / B`` clamped to [0, 1]:
    linear across between the two side lines, constant outside them (each side's profile
    extends sideways). On a side line (w = 0 or 1) the height is that side's bitwise.
    """

    def __init__(self, left: Terrain, right: Terrain, gauge: float) -> None:
        for name, t in (("left", left), ("right", right)):
            if not isinstance(t, Terrain):
                raise ValueError(f"{name} must be a Terrain, got {t!r}")
        self.left: Terrain = left
        self.right: Terrain = right
        self.gauge: float = _real("gauge", gauge, "positive")

    def _weight(self, y: np.ndarray) -> np.ndarray:
        return np.clip((y + 0.5 * self.gauge) / self.gauge, 0.0, 1.0)

    def height(self, x: ArrayLike, y: ArrayLike) -> float | np.ndarray:
        """Height [m]: the side profiles at x, linear in y between the side lines, constant outside."""
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        w = self._weight(ya)
        h = (1.0 - w) * np.asarray(self.right.height(xa)) + w * np.asarray(self.left.height(xa))
        return _out(h, xa.ndim == 0)

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[float | np.ndarray, float | np.ndarray]:
        """(dz/dx, dz/dy) [-]; dz/dy = (z_left - z_right)/B for -B/2 <= y < B/2, else 0."""
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        w = self._weight(ya)
        zl, zr = np.asarray(self.left.height(xa)), np.asarray(self.right.height(xa))
        gx = (1.0 - w) * np.asarray(self.right.slope(xa)) + w * np.asarray(self.left.slope(xa))
        half = 0.5 * self.gauge
        gy = np.where((ya >= -half) & (ya < half), (zl - zr) / self.gauge, 0.0)
        gy = np.where(np.isnan(ya), np.nan, gy)
        return _out(gx, xa.ndim == 0), _out(gy, xa.ndim == 0)

    def _sides_on_line(self, oy: float, s: float) -> tuple[bool, bool]:
        """Whether the left and the right profile enter the height on the line."""
        if s != 0.0:
            return True, True
        w = float(self._weight(np.asarray(oy)))
        return w > 0.0, w < 1.0

    def _kinks(self, ox, oy, c, s):
        use_left, use_right = self._sides_on_line(oy, s)
        parts = [np.empty(0)]
        if c != 0.0:
            if use_left:
                parts.append((self.left.x - ox) / c)
            if use_right:
                parts.append((self.right.x - ox) / c)
        if s != 0.0:
            half = 0.5 * self.gauge
            parts.append(np.array([(half - oy) / s, (-half - oy) / s]))
        return np.concatenate(parts)

    def _linear_along(self, ox, oy, c, s):
        return c == 0.0 or s == 0.0

    def __repr__(self) -> str:
        return f"TwistCourse(left={self.left!r}, right={self.right!r}, gauge={self.gauge:g} m)"


# --------------------------------------------------------------------------- uniform
class UniformField(Field):
    """A planar course under both tracks: ``z(x, y) = terrain.height(x)`` for every y.

    Parameters
    ----------
    terrain : Terrain
        The course z(x) [m].

    Notes
    -----
    Along any line the field is piecewise linear, so :meth:`profile_along` is exact: its
    breakpoints are ``X_k = (x_k - o_x) / cos h`` at the course's breakpoints x_k with the
    course's heights z_k themselves (not re-evaluated). At heading 0 (cos 0 = 1 exactly) from
    an origin with x = 0 that is ``X_k = x_k - 0 = x_k``: the course's own breakpoints and
    heights, so a straight 3D run sees bitwise the terrain of the 2D one (``==`` holds).
    """

    def __init__(self, terrain: Terrain) -> None:
        if not isinstance(terrain, Terrain):
            raise ValueError(f"terrain must be a Terrain, got {terrain!r}")
        self.terrain: Terrain = terrain

    def height(self, x: ArrayLike, y: ArrayLike) -> float | np.ndarray:
        """The course's height at x [m], broadcast against y (which it does not depend on; NaN in
        y propagates)."""
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        h = np.asarray(self.terrain.height(xa)) + 0.0 * ya
        return _out(h, xa.ndim == 0)

    def gradient(self, x: ArrayLike, y: ArrayLike) -> tuple[float | np.ndarray, float | np.ndarray]:
        """(course slope at x, 0) [-]."""
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        gx = np.asarray(self.terrain.slope(xa)) + 0.0 * ya
        return _out(gx, xa.ndim == 0), _out(0.0 * gx, xa.ndim == 0)

    def _exact_profile(self, ox, oy, c, s):
        t = self.terrain
        if c == 0.0:                     # across the course: its height at o_x
            return Terrain([0.0], [float(t.height(ox))])
        X = (t.x - ox) / c
        Z = t.z
        if c < 0.0:
            X, Z = X[::-1], Z[::-1]
        return Terrain(X, Z)

    def __repr__(self) -> str:
        return f"UniformField({self.terrain!r})"


# --------------------------------------------------------------------------- builders, registry
def twist_course(
    height: float = 0.1,
    base: float = 2.0,
    spacing: float = 4.0,
    count: int = 6,
    start: float = 10.0,
    gauge: float = 3.0,
    *,
    first: str = "left",
    run_in: float = 10.0,
    run_out: float = 20.0,
    dx: float = 0.05,
) -> TwistCourse:
    """A twist course: raised-cosine bumps that alternate sides, one side's bump under the other
    side's flat (spec three-d.md Sec. 4, check 6).

    Parameters
    ----------
    height : float
        Bump height [m], > 0.
    base : float
        Bump base length along x [m], > 0.
    spacing : float
        Distance along x between the starts of consecutive bumps [m], > base (so each bump
        lies under the other side's flat ground).
    count : int
        Number of bumps, >= 1, alternating sides.
    start : float
        x of the first bump's start [m].
    gauge : float
        Track gauge B [m], > 0 (default 3 m, a round value of the order of a main battle
        tank's; a vehicle gives its own).
    first : str
        ``"left"`` or ``"right"``: the side of the first bump.
    run_in, run_out : float
        Flat ground before the first bump and after the last [m], >= 0.
    dx : float
        Largest sample spacing of a bump [m], > 0 (at least 12 chords per bump).

    Returns
    -------
    TwistCourse
        Both sides flat at 0 from ``start - run_in`` to the last bump's end + run_out.
    """
    h = _real("height", height, "positive")
    b = _real("base", base, "positive")
    p = _real("spacing", spacing, "positive")
    if not p > b:
        raise ValueError(f"spacing = {spacing!r} m must exceed base = {base!r} m (one side's bump under the "
                         f"other side's flat)")
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise ValueError(f"count must be an integer >= 1, got {count!r}")
    x0 = _real("start", start)
    g = _real("gauge", gauge, "positive")
    if first not in ("left", "right"):
        raise ValueError(f"first must be 'left' or 'right', got {first!r}")
    r_in = _real("run_in", run_in)
    r_out = _real("run_out", run_out)
    for name, v in (("run_in", r_in), ("run_out", r_out)):
        if v < 0.0:
            raise ValueError(f"{name} must be >= 0 m, got {v!r}")
    step = _real("dx", dx, "positive")
    end = x0 + (count - 1) * p + b
    sides: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {"left": [], "right": []}
    other = "right" if first == "left" else "left"
    for k in range(int(count)):
        a = x0 + k * p
        sides[first if k % 2 == 0 else other].append(courses._cosine_bump(a, a + b, h, step))
    profiles = {}
    for side, bumps in sides.items():
        xs = [np.array([x0 - r_in])] + [bx for bx, _ in bumps] + [np.array([end + r_out])]
        zs = [np.array([0.0])] + [bz for _, bz in bumps] + [np.array([0.0])]
        x = np.concatenate(xs)
        z = np.concatenate(zs)
        keep = np.concatenate([[True], np.diff(x) > 0.0])       # run_in/run_out 0: drop the repeated end
        profiles[side] = Terrain(x[keep], z[keep])
    return TwistCourse(profiles["left"], profiles["right"], g)


_FIELDS = {"twist": twist_course}


def height_field_names() -> list[str]:
    """Names `get_height_field` knows besides the planar courses (`courses.course_names`)."""
    return list(_FIELDS)


def _is_height_field_csv(path: Path) -> bool:
    """Whether the file's header names the column ``y_m`` (a height field, not an x, z course)."""
    try:
        with open(path, encoding="utf-8") as fh:
            for _, cells in csv_cells(fh):
                return "y_m" in [c.lower() for c in cells]
    except (OSError, UnicodeDecodeError):
        return False
    return False


def get_height_field(name_or_path: str | Path, **options: Any) -> Field:
    """A 3D terrain by name or file.

    Parameters
    ----------
    name_or_path : str or pathlib.Path
        ``"twist"`` (:func:`twist_course`, ``options`` its keywords); a planar course name of
        `courses.get_course` (``"flat"``, ``"profile4_like"``, ...; a `UniformField` of it); or a
        CSV file: a height field (:meth:`HeightField.from_csv`) if its header names ``y_m``, else a
        planar x, z course as a `UniformField`.
    **options
        Keyword arguments of the generator.

    Returns
    -------
    Field
    """
    if isinstance(name_or_path, str):
        key = name_or_path.strip().lower().replace("-", "_").replace(" ", "_")
        if key in _FIELDS:
            try:
                return _FIELDS[key](**options)
            except TypeError as exc:
                raise ValueError(f"height field {name_or_path!r}: bad options {sorted(options)}: {exc}") from None
    path = Path(name_or_path) if isinstance(name_or_path, (str, Path)) else None
    if path is not None and path.is_file() and _is_height_field_csv(path):
        if options:
            raise ValueError(f"options {sorted(options)} are not used for a CSV height field {name_or_path!r}")
        return HeightField.from_csv(path)
    try:
        return UniformField(courses.get_course(name_or_path, **options))
    except ValueError as exc:
        raise ValueError(f"{exc} (or a 3D name: {', '.join(_FIELDS)}, or a CSV height field with columns "
                         f"{', '.join(CSV_COLUMNS)})") from None
