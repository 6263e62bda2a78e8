"""Compiled coefficient tuning of bi-objective SNGP: domination-aware least squares.

A model's features are rows of a value matrix whose first ``n_train`` columns are the
training samples and whose other columns are the constraint points.  Coefficient
tuning (Kubalik et al. 2021, Sec. 3.5: "uses the concept of domination") is *ours*:

* plain least squares on the training data gives the first candidate;
* then, for each weight ``lambda`` of a ladder, the weighted problem
  ``C_t^2 + lambda C_c^2`` is solved exactly -- the violations are linear in the
  coefficients (intercept included), an inequality sample counting only while it is
  violated (active set, grown over a few passes);
* the candidate with the smallest ``C_t + C_c`` (both in the target's units) is
  returned.  The ladder stops early once ``C_c`` is zero (within the quantum) or the
  sum has turned up.  It minimises a strictly increasing function of both objectives over the
  candidates tried, so no candidate tried -- least squares included -- dominates it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from symid.sr.core._lstsq import CONSTANT_TOL, _cholesky_drop, _cholesky_solve

_FAST = {"reassoc", "contract"}

# objective vector of a model: training RMSE, constraint violation, complexity
C_T, C_C, CX = 0, 1, 2
# indices into the float ``params`` vector of a problem
QUANTUM, Y_MEAN = 0, 1

LADDER = np.array([0.1, 1.0, 10.0, 100.0, 1e4])
"""Constraint weights tried after plain least squares (*ours*)."""
ACTIVE_PASSES = 3


class TuneWork:
    """Scratch of :func:`tune` for up to ``n_features`` features and ``n_cons`` samples."""

    def __init__(self, n_features: int, n_cons: int, n_train: int):
        n = n_features + 1
        self.means = np.zeros(n_features)
        self.colok = np.zeros(n, dtype=np.bool_)
        self.A = np.zeros((n, max(n_cons, 1)))
        self.t = np.zeros(max(n_cons, 1))
        self.g = np.zeros(max(n_cons, 1))
        self.active = np.zeros(max(n_cons, 1))
        self.G = np.zeros((n, n))
        self.H = np.zeros((n, n))
        self.rhs = np.zeros((4, n))
        self.C = np.zeros((2, n, n))
        self.theta = np.zeros((2, n))
        self.lsq = np.zeros((n, n + 3))
        self.kept = np.zeros(n, dtype=np.bool_)
        self.order = np.zeros(n, dtype=np.int64)
        self.residual = np.zeros(n_train)

    def arrays(self):
        return (self.means, self.colok, self.A, self.t, self.g, self.active, self.G, self.H,
                self.rhs, self.theta, self.lsq, self.kept, self.order, self.residual, self.C)


@njit(cache=True, nogil=True, fastmath=_FAST)
def _gram(values, feat, n_train, yc, means, colok, G, rhs):
    """Training normal equations of the centred model ``[b0', beta]`` (scaled by 1/N).

    Columns that are non-finite anywhere (training or constraint points) or constant
    on the training data are marked unusable.
    """
    nf = feat.shape[0]
    n = n_train
    G[:, :] = 0.0
    G[0, 0] = 1.0
    rhs[:] = 0.0
    colok[0] = True
    for j in range(nf):
        row = values[feat[j]]
        m = 0.0
        for s in range(n):
            m += row[s]
        m /= n
        total = 0.0
        for s in range(row.shape[0]):
            total += row[s]
        means[j] = m
        colok[j + 1] = np.isfinite(m) and np.isfinite(total)
    for j in range(nf):
        if not colok[j + 1]:
            continue
        a = values[feat[j]]
        ma = means[j]
        for k in range(j, nf):
            if not colok[k + 1]:
                continue
            b = values[feat[k]]
            mb = means[k]
            acc = 0.0
            for s in range(n):
                acc += (a[s] - ma) * (b[s] - mb)
            G[j + 1, k + 1] = acc / n
            G[k + 1, j + 1] = acc / n
        acc = 0.0
        for s in range(n):
            acc += (a[s] - ma) * yc[s]
        rhs[j + 1] = acc / n
        gjj = G[j + 1, j + 1]
        colok[j + 1] = np.isfinite(gjj) and np.isfinite(acc) and (
            gjj > (CONSTANT_TOL * (abs(ma) + 1e-150)) ** 2)


@njit(cache=True, nogil=True, fastmath=_FAST)
def _constraint_rows(values, feat, n_train, means, colok, cons, y_mean, A, t):
    """Column ``i`` of ``A`` (a row per coefficient) and ``t``: ``g_i = A[:, i] theta - t_i``."""
    p, q, wp, wq, c = cons[0], cons[1], cons[2], cons[3], cons[4]
    nf = feat.shape[0]
    n_c = p.shape[0]
    for i in range(n_c):
        w = wp[i] + (wq[i] if q[i] >= 0 else 0.0)
        A[0, i] = w
        t[i] = c[i] - w * y_mean
    for j in range(nf):
        out = A[j + 1]
        if not colok[j + 1]:
            out[:n_c] = 0.0
            continue
        k = feat[j]
        m = means[j]
        for i in range(n_c):
            v = wp[i] * (values[k, n_train + p[i]] - m)
            if q[i] >= 0:
                v += wq[i] * (values[k, n_train + q[i]] - m)
            out[i] = v


@njit(cache=True, nogil=True, fastmath=_FAST)
def _objectives(values, feat, n_train, yc, means, colok, theta, A, t, positive, g, r):
    """``(C_t, C_c)`` of the coefficients ``theta``; ``g`` receives the raw gaps."""
    nf = feat.shape[0]
    for s in range(n_train):
        r[s] = yc[s] - theta[0]
    for j in range(nf):
        if colok[j + 1] and theta[j + 1] != 0.0:
            k = feat[j]
            b = theta[j + 1]
            m = means[j]
            for s in range(n_train):
                r[s] -= b * (values[k, s] - m)
    rss = 0.0
    for s in range(n_train):
        rss += r[s] * r[s]
    n_c = positive.shape[0]
    for i in range(n_c):
        g[i] = -t[i]
    for j in range(nf + 1):
        b = theta[j]
        if b != 0.0:
            row = A[j]
            for i in range(n_c):
                g[i] += row[i] * b
    viol = 0.0
    for i in range(n_c):
        v = g[i]
        if positive[i] and v < 0.0:
            v = 0.0
        viol += v * v
    c_c = np.sqrt(viol / n_c) if n_c > 0 else 0.0
    return np.sqrt(rss / n_train), c_c


@njit(cache=True, nogil=True)
def _solve(H, rhs, colok, lsq, kept, order, theta):
    n = H.shape[0]
    Lm = lsq[:, :n]
    scale = lsq[:, n]
    z = lsq[:, n + 1]
    m = _cholesky_drop(H, n, colok, scale, Lm, kept, order)
    _cholesky_solve(Lm, m, order, scale, rhs, theta, z, n)


@njit(cache=True, nogil=True, fastmath=_FAST)
def _accumulate(A, t, weight, lo, hi, C, crhs):
    """``C = sum_i w_i a_i a_i^T``, ``crhs = sum_i w_i a_i t_i`` over columns ``lo..hi-1``."""
    n = C.shape[0]
    for j in range(n):
        aj = A[j]
        acc = 0.0
        for i in range(lo, hi):
            acc += weight[i] * aj[i] * t[i]
        crhs[j] = acc
        for k in range(j, n):
            ak = A[k]
            acc = 0.0
            for i in range(lo, hi):
                acc += weight[i] * aj[i] * ak[i]
            C[j, k] = acc
            C[k, j] = acc


@njit(cache=True, nogil=True)
def _weighted_system(G, rhs0, C_eq, r_eq, C_in, r_in, w, H, rhs):
    """``H = G + w (C_eq + C_in)``, ``rhs = rhs0 + w (r_eq + r_in)``."""
    n = G.shape[0]
    for j in range(n):
        rhs[j] = rhs0[j] + w * (r_eq[j] + r_in[j])
        for k in range(n):
            H[j, k] = G[j, k] + w * (C_eq[j, k] + C_in[j, k])


@njit(cache=True, nogil=True)
def tune(values, feat, n_train, yc, cons, params, tw, out):
    """Domination-aware coefficients of the model ``feat``; returns ``(C_t, C_c)``.

    ``out`` (length ``n_features + 1``) receives ``[b0', beta]`` of the centred model
    ``f = y_mean + b0' + sum_j beta_j (F_j - mean_j)``; unusable columns get 0.  The
    equality rows' normal equations are formed once; inequality rows only while active.
    """
    means, colok, A, t, g, active, G, H, rhs, theta, lsq, kept, order, r, C = tw
    positive = cons[5]
    n_c = positive.shape[0]
    nf1 = feat.shape[0] + 1
    Gs, rhs0 = G[:nf1, :nf1], rhs[0, :nf1]
    _gram(values, feat, n_train, yc, means, colok, Gs, rhs0)
    _solve(Gs, rhs0, colok[:nf1], lsq[:nf1], kept[:nf1], order[:nf1], out[:nf1])
    if n_c == 0:
        c_t, _ = _objectives(values, feat, n_train, yc, means, colok, out, A, t, positive, g, r)
        return c_t, 0.0
    _constraint_rows(values, feat, n_train, means, colok, cons, params[Y_MEAN], A, t)
    best_t, best_c = _objectives(values, feat, n_train, yc, means, colok, out, A, t, positive,
                                 g, r)
    if best_c == 0.0:
        return best_t, best_c
    # rows are ordered equalities first (see _Problem): their system is formed once
    n_eq = 0
    while n_eq < n_c and not positive[n_eq]:
        active[n_eq] = 1.0
        n_eq += 1
    _accumulate(A, t, active, 0, n_eq, C[0, :nf1, :nf1], rhs[2, :nf1])
    for i in range(n_eq, n_c):
        active[i] = 1.0 if g[i] > 0.0 else 0.0
    C[1] = 0.0
    rhs[3] = 0.0
    return _ladder(values, feat, n_train, yc, params, tw, positive, n_eq, best_t, best_c,
                   out[:nf1])


@njit(cache=True, nogil=True)
def _active_set_solve(values, feat, n_train, yc, tw, positive, n_eq, lam, cur):
    """Weighted least squares at ``lam``, growing the active inequality rows; ``(C_t, C_c)``."""
    means, colok, A, t, g, active, G, H, rhs, theta, lsq, kept, order, r, C = tw
    n_c = positive.shape[0]
    nf1 = cur.shape[0]
    C_eq, C_in = C[0, :nf1, :nf1], C[1, :nf1, :nf1]
    c_t, c_c = np.inf, np.inf
    for _ in range(ACTIVE_PASSES):
        if n_eq < n_c:
            _accumulate(A, t, active, n_eq, n_c, C_in, rhs[3, :nf1])
        _weighted_system(G[:nf1, :nf1], rhs[0, :nf1], C_eq, rhs[2, :nf1], C_in, rhs[3, :nf1],
                         lam / n_c, H[:nf1, :nf1], rhs[1, :nf1])
        _solve(H[:nf1, :nf1], rhs[1, :nf1], colok[:nf1], lsq[:nf1], kept[:nf1], order[:nf1],
               cur)
        c_t, c_c = _objectives(values, feat, n_train, yc, means, colok, cur, A, t, positive, g,
                               r)
        grown = False
        for i in range(n_eq, n_c):
            if g[i] > 0.0 and active[i] == 0.0:
                active[i] = 1.0
                grown = True
        if not grown:
            break
    return c_t, c_c


@njit(cache=True, nogil=True)
def _ladder(values, feat, n_train, yc, params, tw, positive, n_eq, best_t, best_c, out):
    """Try the weights of :data:`LADDER`; keep the smallest ``C_t + C_c`` in ``out``."""
    cur = tw[9][1, :out.shape[0]]
    prev = best_t + best_c
    for lam in LADDER:
        c_t, c_c = _active_set_solve(values, feat, n_train, yc, tw, positive, n_eq, lam, cur)
        if c_t + c_c < best_t + best_c:
            best_t, best_c = c_t, c_c
            out[:] = cur
        elif c_t + c_c > prev:
            # the ladder's sum has turned up: heavier weights only trade more C_t
            break
        prev = c_t + c_c
        if c_c <= params[QUANTUM]:
            break
    return best_t, best_c
