"""Small array helpers shared by the recorder (exudyn_twt.adapter.exudyn) and the run (exudyn_twt.runs.run)."""
from __future__ import annotations

import numpy as np


def nan_padded_stack(rows: list[np.ndarray], tail_shape: tuple[int, ...] = ()) -> np.ndarray:
    """Stack arrays of varying length k ((k,) or (k, *tail_shape)) into one NaN-padded array.

    Returns an array of shape (len(rows), max k, *tail_shape); (0, 0, *tail_shape) for no rows.
    """
    if not rows:
        return np.zeros((0, 0) + tail_shape)
    kmax = max(int(r.shape[0]) if r.ndim else 0 for r in rows)
    out = np.full((len(rows), kmax) + tail_shape, np.nan)
    for i, r in enumerate(rows):
        k = int(r.shape[0]) if r.ndim else 0
        if k:
            out[i, :k] = r.reshape((k,) + tail_shape)
    return out
