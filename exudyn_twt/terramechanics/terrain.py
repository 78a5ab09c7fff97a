"""Piecewise-linear terrain profiles z_t(X).

The track element integrates the soil contact exactly over the linear pieces of the
terrain, so the piece structure is part of the interface (a contract):

- ``x`` (K,) strictly increasing breakpoints [m], ``z`` (K,) heights [m], K >= 1;
- outside ``[x[0], x[-1]]`` the height is constant (``z[0]`` on the left, ``z[-1]``
  on the right, slope 0);
- ``piece_index(X) = np.searchsorted(x, X, side="right")`` in ``0..K``: piece 0 is
  the left extension, piece K the right extension, piece i (1 <= i <= K-1) lies
  between ``x[i-1]`` and ``x[i]``; a point exactly on a breakpoint belongs to the
  piece on its right;
- on piece i the height is ``piece_intercept[i] + piece_slope[i] * X``.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Iterator

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["Terrain"]


def _scalar_or_array(value: np.ndarray, like: np.ndarray) -> float | np.ndarray:
    """Return a Python float for 0-d input, the array otherwise."""
    return float(value) if like.ndim == 0 else value


def read_csv_text(path: Path, what: str) -> str:
    """The text of a CSV data file; ValueError naming the file if it cannot be read, is not
    UTF-8 or holds NUL bytes (``what``: the kind of file, for the message)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ValueError(f"{path}: cannot read {what} file ({exc})") from None
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not a UTF-8 text (CSV) {what} file (byte {exc.start}: {exc.reason})") from None
    if "\x00" in text:
        raise ValueError(f"{path}: not a text (CSV) {what} file (it contains NUL bytes)")
    return text



def csv_cells(lines) -> Iterator[tuple[int, list[str]]]:
    """(line number from 1, its comma-separated cells stripped) of each line of a CSV data
    text's ``lines`` that holds more than a comment (``#`` to the end of a line)."""
    for lineno, raw in enumerate(lines, start=1):
        line = raw.split("#", 1)[0].strip()
        if line:
            yield lineno, [c.strip() for c in line.split(",")]

class Terrain:
    """Piecewise-linear terrain height profile.

    Parameters
    ----------
    x : array_like, shape (K,)
        Breakpoints [m], finite, strictly increasing, K >= 1.
    z : array_like, shape (K,)
        Heights at the breakpoints [m], finite.

    Attributes
    ----------
    x : numpy.ndarray, shape (K,)
        Breakpoints [m] (read-only).
    z : numpy.ndarray, shape (K,)
        Heights [m] (read-only).
    piece_slope : numpy.ndarray, shape (K+1,)
        Slope dz/dX [-] of each piece (0 for the two extensions).
    piece_intercept : numpy.ndarray, shape (K+1,)
        Intercept [m]: height = ``piece_intercept[i] + piece_slope[i] * X`` on piece i.

    Raises
    ------
    ValueError
        For inputs of different length, empty or non-finite values, or breakpoints
        that are not strictly increasing; the message names the first bad index and
        value.

    See Also
    --------
    Terrain.flat, Terrain.from_points, Terrain.trapezoid, Terrain.from_csv
    """

    def __init__(self, x: ArrayLike, z: ArrayLike) -> None:
        xa = np.array(x, dtype=float, copy=True)
        za = np.array(z, dtype=float, copy=True)
        if xa.ndim != 1 or za.ndim != 1:
            raise ValueError(
                f"x and z must be 1-D sequences, got shapes {xa.shape} and {za.shape}"
            )
        if xa.size != za.size:
            raise ValueError(f"x and z must have the same length, got {xa.size} and {za.size}")
        if xa.size == 0:
            raise ValueError("a terrain needs at least one point (K >= 1), got none")
        for label, arr in (("x", xa), ("z", za)):
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                i = int(bad[0])
                raise ValueError(f"{label}[{i}] = {float(arr[i])!r} is not finite")
        bad = np.flatnonzero(np.diff(xa) <= 0.0)
        if bad.size:
            i = int(bad[0]) + 1
            raise ValueError(
                f"x must be strictly increasing: x[{i}] = {float(xa[i])!r} is not greater "
                f"than x[{i - 1}] = {float(xa[i - 1])!r}"
            )
        xa.setflags(write=False)
        za.setflags(write=False)
        self.x: np.ndarray = xa
        self.z: np.ndarray = za

        k = xa.size
        slope = np.zeros(k + 1)
        slope[1:k] = np.diff(za) / np.diff(xa)
        # Anchor of each piece (its left end; the extensions use the end points).
        x0 = np.empty(k + 1)
        z0 = np.empty(k + 1)
        x0[0], z0[0] = xa[0], za[0]
        x0[1:] = xa
        z0[1:] = za
        intercept = z0 - slope * x0
        for arr in (slope, intercept, x0, z0):
            arr.setflags(write=False)
        self.piece_slope: np.ndarray = slope
        self.piece_intercept: np.ndarray = intercept
        self._x0 = x0
        self._z0 = z0

    # ------------------------------------------------------------ constructors
    @classmethod
    def flat(cls, height: float = 0.0) -> "Terrain":
        """Flat ground at ``height`` [m] (K = 1, a single breakpoint at X = 0)."""
        return cls([0.0], [height])

    @classmethod
    def from_points(cls, x: ArrayLike, z: ArrayLike) -> "Terrain":
        """Terrain through the points ``(x[k], z[k])`` [m]; validated as in :class:`Terrain`."""
        return cls(x, z)

    @classmethod
    def trapezoid(
        cls,
        start: float,
        height: float,
        ramp_length: float,
        top_length: float,
        base: float = 0.0,
    ) -> "Terrain":
        """Trapezoidal bump (or ditch, for ``height < 0``) on flat ground.

        Parameters
        ----------
        start : float
            X where the up-ramp begins [m].
        height : float
            Height of the top above the base [m]; negative gives a ditch.
        ramp_length : float
            Horizontal length of each ramp [m], > 0.
        top_length : float
            Horizontal length of the flat top [m], >= 0 (0 gives a triangle).
        base : float, optional
            Height of the flat ground [m], default 0.

        Returns
        -------
        Terrain
            Breakpoints ``start, start + r, start + r + t, start + 2 r + t``
            (three points for ``t = 0``).
        """
        vals = {"start": start, "height": height, "ramp_length": ramp_length,
                "top_length": top_length, "base": base}
        for key, v in vals.items():
            try:
                fv = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"{key} must be a number, got {v!r}") from None
            if not math.isfinite(fv):
                raise ValueError(f"{key} must be finite, got {v!r}")
            vals[key] = fv
        if not vals["ramp_length"] > 0.0:
            raise ValueError(f"ramp_length must be > 0 m, got {ramp_length!r}")
        if not vals["top_length"] >= 0.0:
            raise ValueError(f"top_length must be >= 0 m, got {top_length!r}")
        s, h, r, t, b = (vals[k] for k in ("start", "height", "ramp_length", "top_length", "base"))
        if t > 0.0:
            return cls([s, s + r, s + r + t, s + 2.0 * r + t], [b, b + h, b + h, b])
        return cls([s, s + r, s + 2.0 * r], [b, b + h, b])

    @classmethod
    def from_csv(cls, path: str | Path) -> "Terrain":
        """Read a profile from a comma-separated file.

        Parameters
        ----------
        path : str or pathlib.Path
            File with a header line naming the columns; the columns ``x`` and ``z``
            (metres; names case-insensitive, other columns ignored) are used. Text
            after ``#`` is a comment; blank lines are skipped.

        Returns
        -------
        Terrain

        Raises
        ------
        ValueError
            If the file cannot be read, a column is missing (the message names the
            file, the missing column and the columns found), a cell is not a number
            or a row is short (the message names the line), or the points are not
            valid (the message names the line).
        """
        path = Path(path)
        text = read_csv_text(path, "terrain")
        header: list[str] | None = None
        rows: list[tuple[int, list[str]]] = []
        for lineno, cells in csv_cells(text.splitlines()):
            if header is None:
                header = cells
            else:
                rows.append((lineno, cells))
        if header is None:
            raise ValueError(f"{path}: no header line found (expected columns 'x' and 'z')")
        lower = [h.lower() for h in header]
        cols = {}
        for want in ("x", "z"):
            if want not in lower:
                raise ValueError(
                    f"{path}: missing column {want!r}; columns found: {header}"
                )
            cols[want] = lower.index(want)
        xs: list[float] = []
        zs: list[float] = []
        lines: list[int] = []
        for lineno, cells in rows:
            vals = []
            for want in ("x", "z"):
                j = cols[want]
                if j >= len(cells):
                    raise ValueError(
                        f"{path}, line {lineno}: row has {len(cells)} cells, "
                        f"no value for column {want!r}"
                    )
                try:
                    v = float(cells[j])
                except ValueError:
                    raise ValueError(
                        f"{path}, line {lineno}: column {want!r}: cannot read "
                        f"{cells[j]!r} as a number"
                    ) from None
                if not math.isfinite(v):
                    raise ValueError(
                        f"{path}, line {lineno}: column {want!r}: value {cells[j]!r} "
                        f"is not finite"
                    )
                vals.append(v)
            if xs and not vals[0] > xs[-1]:
                raise ValueError(
                    f"{path}, line {lineno}: x = {vals[0]!r} is not greater than the "
                    f"previous x = {xs[-1]!r} (line {lines[-1]}); x must be strictly "
                    f"increasing"
                )
            xs.append(vals[0])
            zs.append(vals[1])
            lines.append(lineno)
        if not xs:
            raise ValueError(f"{path}: no data rows after the header")
        return cls(xs, zs)

    def to_csv(self, path: str | Path) -> None:
        """Write the breakpoints to ``path`` as CSV with header ``x,z`` (metres).

        Values are written with full precision, so :meth:`from_csv` reproduces the
        terrain exactly.
        """
        lines = ["# exudyn_twt terrain profile, piecewise linear; x, z in m", "x,z"]
        lines += [f"{xv!r},{zv!r}" for xv, zv in zip(self.x.tolist(), self.z.tolist())]
        Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")

    # -------------------------------------------------------------- queries
    @property
    def n_points(self) -> int:
        """Number K of breakpoints."""
        return int(self.x.size)

    def piece_index(self, X: ArrayLike) -> int | np.ndarray:
        """Index of the piece containing X [m]: ``np.searchsorted(x, X, side="right")``.

        Returns an int for scalar input, an int array otherwise; values in 0..K.
        """
        Xa = np.asarray(X, dtype=float)
        idx = np.searchsorted(self.x, Xa, side="right")
        return int(idx) if Xa.ndim == 0 else idx

    def height(self, X: ArrayLike) -> float | np.ndarray:
        """Terrain height z_t(X) [m] (float for scalar input); NaN propagates."""
        Xa = np.asarray(X, dtype=float)
        i = np.searchsorted(self.x, Xa, side="right")
        h = self._z0[i] + self.piece_slope[i] * (Xa - self._x0[i])
        return _scalar_or_array(h, Xa)

    def slope(self, X: ArrayLike) -> float | np.ndarray:
        """Terrain slope dz_t/dX [-]; at a breakpoint, the slope of the piece to the right."""
        Xa = np.asarray(X, dtype=float)
        s = self.piece_slope[np.searchsorted(self.x, Xa, side="right")]
        return _scalar_or_array(s, Xa)

    def breakpoints_between(self, a: float, b: float) -> np.ndarray:
        """Breakpoints strictly inside the open interval (a, b) [m], sorted."""
        lo, hi = min(a, b), max(a, b)
        return self.x[(self.x > lo) & (self.x < hi)].copy()

    def __len__(self) -> int:
        return self.n_points

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Terrain):
            return NotImplemented
        return bool(np.array_equal(self.x, other.x) and np.array_equal(self.z, other.z))

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        k = self.n_points
        if k == 1:
            return f"Terrain(flat, z={self.z[0]:g} m)"
        return (
            f"Terrain(K={k}, x=[{self.x[0]:g}, {self.x[-1]:g}] m, "
            f"z=[{self.z.min():g}, {self.z.max():g}] m)"
        )
