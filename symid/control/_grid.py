"""Regular state grids with periodic dimensions and multilinear interpolation on them.

A dimension is either bounded -- ``n`` points from ``lo`` to ``hi`` inclusive, values
outside clipped -- or periodic (an angle) -- ``n`` points ``lo + i (hi - lo) / n``, the
last cell wrapping to the first.  Interpolation of a grid function at ``M`` points is
a set of ``2^d`` (index, weight) pairs per point, computed once; the value iteration
then needs no geometry at all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Interpolation:
    """Corner indices and weights of ``M`` points: ``f(x_m) = sum_k w[m, k] f[idx[m, k]]``.

    ``n_clipped`` points lay outside a bounded dimension and were moved to its bound;
    ``n_nonfinite`` had a non-finite coordinate and were replaced (see :meth:`Grid.locate`).
    """

    index: np.ndarray
    weight: np.ndarray
    n_clipped: int
    n_nonfinite: int

    def __call__(self, values: np.ndarray) -> np.ndarray:
        """Interpolated ``values`` (one per grid point) at the located points."""
        return np.sum(self.weight * values[self.index], axis=1)


class Grid:
    """A regular grid over the state space.

    Parameters
    ----------
    bounds : sequence of (float, float)
        Range of every dimension.
    n_points : int or sequence of int
        Points per dimension (at least 2 for a bounded one, 3 for a periodic one).
    periodic : sequence of bool, optional
        Which dimensions wrap (angles); default none.
    names : sequence of str, optional

    Examples
    --------
    >>> g = Grid([(-np.pi, np.pi), (-30.0, 30.0)], (101, 101), periodic=(True, False))
    >>> g.n_total, g.points.shape
    (10201, (10201, 2))
    """

    def __init__(self, bounds, n_points, periodic=None, names=None):
        bounds = [tuple(float(v) for v in b) for b in bounds]
        d = len(bounds)
        if d == 0:
            raise ValueError("a grid needs at least one dimension")
        n = np.broadcast_to(np.asarray(n_points), (d,)).astype(int)
        periodic = tuple(bool(p) for p in (periodic if periodic is not None else [False] * d))
        if len(periodic) != d:
            raise ValueError(f"periodic has {len(periodic)} entries for {d} dimensions")
        self.names = tuple(names) if names is not None else tuple(f"x{i}" for i in range(d))
        if len(self.names) != d:
            raise ValueError(f"names has {len(self.names)} entries for {d} dimensions")
        for name, (lo, hi), k, wrap in zip(self.names, bounds, n, periodic, strict=True):
            if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
                raise ValueError(f"grid dimension {name!r}: bounds must be finite with hi > lo, "
                                 f"got ({lo}, {hi})")
            if k < (3 if wrap else 2):
                raise ValueError(f"grid dimension {name!r}: needs at least {3 if wrap else 2} "
                                 f"points, got {k}")
        self.bounds = tuple(bounds)
        self.shape = tuple(int(k) for k in n)
        self.periodic = periodic
        self.axes = tuple(
            lo + (hi - lo) * np.arange(k) / k if wrap else np.linspace(lo, hi, k)
            for (lo, hi), k, wrap in zip(bounds, self.shape, periodic, strict=True))
        mesh = np.meshgrid(*self.axes, indexing="ij")
        self.points = np.stack([m.ravel() for m in mesh], axis=1)

    def __repr__(self) -> str:
        dims = ", ".join(f"{n}{'~' if p else ''}[{lo:g}, {hi:g}]x{k}" for n, (lo, hi), k, p in
                         zip(self.names, self.bounds, self.shape, self.periodic, strict=True))
        return f"Grid({dims})"

    @property
    def n_total(self) -> int:
        return int(np.prod(self.shape))

    @property
    def ndim(self) -> int:
        return len(self.shape)

    def _finite(self, X):
        X = np.array(X, dtype=float, ndmin=2)
        if X.shape[1] != self.ndim:
            raise ValueError(f"points have {X.shape[1]} coordinates; the grid has {self.ndim} "
                             f"dimensions {list(self.names)}")
        bad = ~np.isfinite(X)
        lows = np.array([b[0] for b in self.bounds])
        highs = np.array([b[1] for b in self.bounds])
        return np.where(np.isposinf(X), highs, np.where(bad, lows, X)), bad

    def clip(self, X) -> np.ndarray:
        """``X`` moved into the grid as :meth:`locate` moves it (periodic dimensions kept)."""
        X, _ = self._finite(X)
        for j, ((lo, hi), wrap) in enumerate(zip(self.bounds, self.periodic, strict=True)):
            if not wrap:
                X[:, j] = np.clip(X[:, j], lo, hi)
        return X

    def locate(self, X) -> Interpolation:
        """Multilinear interpolation of the grid at the rows of ``X`` (shape ``(M, d)``).

        Coordinates beyond a bounded dimension are clipped to it; a non-finite
        coordinate is replaced by the dimension's lower bound (``-inf``, ``nan``) or
        upper bound (``+inf``).  Both are counted, so a caller can say how often a
        model left the grid; the weights are always finite.
        """
        X, bad = self._finite(X)
        M, d = X.shape
        n_nonfinite = int(np.any(bad, axis=1).sum())
        lower = np.empty((M, d), dtype=np.int64)
        frac = np.empty((M, d))
        clipped = np.zeros(M, dtype=bool)
        for j in range(d):
            lo, hi = self.bounds[j]
            k = self.shape[j]
            if self.periodic[j]:
                pos = (X[:, j] - lo) / (hi - lo) * k
                pos = np.mod(pos, k)
            else:
                out = (X[:, j] < lo) | (X[:, j] > hi)
                clipped |= out & ~bad[:, j]
                pos = (np.clip(X[:, j], lo, hi) - lo) / (hi - lo) * (k - 1)
                pos = np.minimum(pos, k - 1 - 1e-12)
            base = np.floor(pos).astype(np.int64)
            lower[:, j] = np.minimum(base, k - 1)
            frac[:, j] = pos - base
        n_corners = 2 ** d
        index = np.zeros((M, n_corners), dtype=np.int64)
        weight = np.ones((M, n_corners))
        strides = np.cumprod((1,) + self.shape[::-1])[:-1][::-1]
        for c in range(n_corners):
            for j in range(d):
                up = (c >> (d - 1 - j)) & 1
                idx = lower[:, j] + up
                if self.periodic[j]:
                    idx = np.mod(idx, self.shape[j])
                else:
                    idx = np.minimum(idx, self.shape[j] - 1)
                index[:, c] += idx * strides[j]
                weight[:, c] *= frac[:, j] if up else 1.0 - frac[:, j]
        return Interpolation(index, weight, int(clipped.sum()), n_nonfinite)
