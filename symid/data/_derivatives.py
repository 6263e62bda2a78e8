"""Derivative estimates and zero-phase filtering of sampled signals (one sequence at a time)."""

from __future__ import annotations

import numpy as np

DERIVATIVES = ("forward", "central", "spline", "midpoint")
"""Derivative estimates; ``midpoint`` pairs the forward difference with the midpoint state
(:meth:`symid.data.Dataset.transitions`), so :func:`derivative` does not compute it."""


def butterworth(signal: np.ndarray, Ts: float, cutoff: float, order: int = 2) -> np.ndarray:
    """Zero-phase low-pass Butterworth filter (``scipy.signal.filtfilt``) along axis 0.

    Parameters
    ----------
    signal : ndarray of shape (n_steps,) or (n_steps, n_signals)
    Ts : float
        Sampling period (s).
    cutoff : float
        Cut-off frequency (Hz); must be below the Nyquist frequency ``1 / (2 Ts)``.
    order : int, default=2
    """
    from scipy.signal import butter, filtfilt

    nyquist = 0.5 / Ts
    if not 0.0 < cutoff < nyquist:
        raise ValueError(f"filter cutoff must be in (0, {nyquist:g}) Hz for Ts = {Ts:g} s, "
                         f"got {cutoff!r}")
    b, a = butter(order, cutoff / nyquist)
    padlen = min(3 * max(len(a), len(b)), signal.shape[0] - 1)
    return filtfilt(b, a, signal, axis=0, padlen=padlen)


def derivative(signal: np.ndarray, Ts: float, method: str = "forward",
               smoothing: float | str | None = None) -> np.ndarray:
    """Time derivative of a sampled signal along axis 0.

    Parameters
    ----------
    signal : ndarray of shape (n_steps, n_signals)
    Ts : float
    method : {"forward", "central", "spline"}
        ``forward``: ``(s[k+1] - s[k]) / Ts`` for ``k < n_steps - 1`` (the papers'
        choice; the result has one row less).  ``central``: second-order central
        differences, one-sided second-order at the ends.  ``spline``: derivative of
        a cubic spline: interpolating (``scipy.interpolate.CubicSpline``, not-a-knot)
        when ``smoothing`` is ``None``, else a smoothing spline
        (``scipy.interpolate.make_smoothing_spline``) with penalty ``smoothing``, or
        with the penalty chosen by generalised cross-validation when ``"gcv"`` (GCV
        can over-smooth signals with kinks, such as a velocity under switching
        inputs).

    Returns
    -------
    ndarray of shape (n_steps - 1, n_signals) for ``forward``, else (n_steps, n_signals)
    """
    signal = np.asarray(signal, dtype=float)
    if method == "forward":
        return np.diff(signal, axis=0) / Ts
    if method == "central":
        return np.gradient(signal, Ts, axis=0, edge_order=2 if len(signal) > 2 else 1)
    if method == "spline":
        return _spline_derivative(signal, Ts, smoothing)
    if method == "midpoint":
        raise ValueError("the 'midpoint' derivative pairs each forward difference with the "
                         "midpoint state; it is computed by Dataset.transitions")
    raise ValueError(f"unknown derivative method {method!r}; known: {list(DERIVATIVES)}")


def _spline_derivative(signal: np.ndarray, Ts: float, smoothing) -> np.ndarray:
    from scipy.interpolate import CubicSpline, make_smoothing_spline

    t = np.arange(signal.shape[0]) * Ts
    if smoothing is None:
        return CubicSpline(t, signal, axis=0).derivative()(t)
    if not (smoothing == "gcv" or (isinstance(smoothing, int | float) and smoothing >= 0)):
        raise ValueError(f"smoothing must be None, 'gcv' or a penalty >= 0, got {smoothing!r}")
    lam = None if smoothing == "gcv" else float(smoothing)
    out = np.empty_like(signal)
    for j in range(signal.shape[1]):
        out[:, j] = make_smoothing_spline(t, signal[:, j], lam=lam).derivative()(t)
    return out
