"""Spectra of sampled signals (the wheel-load spectrum of a run and of a study)."""
from __future__ import annotations

import numpy as np

__all__ = ["spectrum"]


def spectrum(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum of ``y`` (mean removed, Hann window) -> (f [Hz], |Y|)."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    if y.size < 4:
        return np.zeros(0), np.zeros(0)
    dt = float(np.median(np.diff(t)))
    y = y - np.mean(y)
    w = np.hanning(y.size)
    Y = np.fft.rfft(y * w) * 2.0 / np.sum(w)
    f = np.fft.rfftfreq(y.size, dt)
    return f, np.abs(Y)
