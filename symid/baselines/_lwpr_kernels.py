"""Compiled core of :class:`~symid.baselines._lwpr.LWPRModel`: one output's receptive fields.

Everything that touches a receptive field runs here, under numba (``njit``, cached next
to the source; every compiled function lives in this one file, so numba's own check of
the file's time stamp keeps the cache valid):

* :func:`update` -- the sequential per-sample update over a batch: activations of all
  fields, the incremental PLS update of every field that is active enough, the
  distance-metric gradient step, field creation;
* :func:`finalise` -- each field's PLS projections collapsed into one linear map in input
  coordinates, ``psi_s(x) = b_s + beta_s^T (x - c_s)``;
* :func:`predict` -- the normalised weighted mean of the local models and its Jacobian.

The fields of one output live in fixed-capacity arrays (the first ``n_fields[0]`` rows are
in use); :func:`update` stops *before* a sample when no free row is left and returns that
sample's position, the caller doubles the capacity and resumes there.  All coordinates
are the model's internal (normalised) ones.
"""

import numpy as np
from numba import njit

# scalar columns per field: forgetting-weighted sum of activations, output mean,
# forgetting factor, intercept of the collapsed local model at the centre, and the
# forgetting-weighted sum of activations since the leave-one-out traces started,
# the field's own metric learning rate
W_, B0_, LAM_, INT_, WCV_, ALPHA_ = 0, 1, 2, 3, 4, 5
N_SCALARS = 6
# besides the centres C (K, d), the Cholesky factors M (K, d, d; upper triangular) and
# the metrics D = M^T M (K, d, d), each in its own array (the scan over all fields for a
# sample reads only C and M): vectors per field, the weighted input mean and the slope
# of the collapsed local model
X0_, SLOPE_ = 0, 1
N_VECTORS = 2
# per projection r, a vector: direction u_r, sum of w s_r z_r (loadings times SS_r)
U_, SZ_ = 0, 1
N_PROJ_VECTORS = 2
# per projection r, a scalar: sum w s^2, sum w s res, sum w res_{r+1}^2, sum w,
# and the leave-one-out memory traces E, H, R of the metric gradient
SS_, SR_, SSE_, WR_, E_, H_, R_ = 0, 1, 2, 3, 4, 5, 6
N_PROJ_SCALARS = 7
# parameter vector
P_WGEN, P_ALPHA, P_PENALTY, P_LAM0, P_LAMF, P_TAU, P_ADD, P_UPDATE_D = range(8)
N_PARAMS = 8

UPDATE_CUTOFF = 1e-3  # fields less active than this are not updated by a sample
TINY = 1e-10          # a projection with sum w s^2 below this is not used yet
MIN_ADD = 10.0        # weighted count the trial projection needs before one is added
MAX_STEP = 0.1        # largest change of M per step, relative to max |M|
MIN_DIAG = 1e-6       # floor of M's diagonal: D stays positive definite
MIN_LEVERAGE_GAP = 0.05  # 1 - h is clipped below at this in the leave-one-out terms


@njit(cache=True, nogil=True)
def _transform(M, dd, t):
    """``t = M dd`` for upper-triangular ``M``; returns ``|t|^2 = dd^T D dd``."""
    d = dd.shape[0]
    q = 0.0
    for a in range(d):
        acc = 0.0
        for b in range(a, d):
            acc += M[a, b] * dd[b]
        t[a] = acc
        q += acc * acc
    return q


@njit(cache=True, nogil=True)
def _bounded_distance(M, dd, q_stop):
    """``dd^T D dd``, or any value above ``q_stop`` once the partial sum exceeds it.

    The rows of ``M dd`` are summed from the last (cheapest) one, so a far field is
    usually dismissed after a fraction of the work.
    """
    d = dd.shape[0]
    q = 0.0
    for a in range(d - 1, -1, -1):
        acc = 0.0
        for b in range(a, d):
            acc += M[a, b] * dd[b]
        q += acc * acc
        if q > q_stop:
            return q
    return q


@njit(cache=True, nogil=True)
def _new_field(k, x, init_m, lam0, alpha0, S, C, V, M, D, Pr, Q, nreg):
    d = x.shape[0]
    S[k, :] = 0.0
    V[k] = 0.0
    M[k] = 0.0
    D[k] = 0.0
    Pr[k] = 0.0
    Q[k] = 0.0
    for a in range(d):
        C[k, a] = x[a]
        V[k, X0_, a] = x[a]
        M[k, a, a] = init_m[a]
        D[k, a, a] = init_m[a] * init_m[a]
    S[k, LAM_] = lam0
    S[k, ALPHA_] = alpha0
    nreg[k] = min(2, d)


@njit(cache=True, nogil=True)
def _pls_update(k, x, y, w, lam, S, V, Pr, Q, nreg, z, s, e):
    """Means and projections of field ``k``; fills ``s`` (scores), ``e`` (residuals)."""
    d = x.shape[0]
    w_old = S[k, W_]
    wsum = lam * w_old + w
    S[k, W_] = wsum
    for a in range(d):
        V[k, X0_, a] = (lam * w_old * V[k, X0_, a] + w * x[a]) / wsum
        z[a] = x[a] - V[k, X0_, a]
    S[k, B0_] = (lam * w_old * S[k, B0_] + w * y) / wsum
    res = y - S[k, B0_]
    for r in range(nreg[k]):
        u = Pr[k, U_, r]
        nu2 = 0.0
        for a in range(d):
            u[a] = lam * u[a] + w * z[a] * res
            nu2 += u[a] * u[a]
        sr = 0.0
        if nu2 > 0.0:
            for a in range(d):
                sr += u[a] * z[a]
            sr /= np.sqrt(nu2)
        Q[k, SS_, r] = lam * Q[k, SS_, r] + w * sr * sr
        Q[k, SR_, r] = lam * Q[k, SR_, r] + w * sr * res
        sz = Pr[k, SZ_, r]
        for a in range(d):
            sz[a] = lam * sz[a] + w * sr * z[a]
        ss = Q[k, SS_, r]
        if ss > TINY:
            for a in range(d):
                z[a] -= sr * sz[a] / ss
            res -= sr * Q[k, SR_, r] / ss
        Q[k, SSE_, r] = lam * Q[k, SSE_, r] + w * res * res
        Q[k, WR_, r] = lam * Q[k, WR_, r] + w
        s[r] = sr
        e[r] = res
    return wsum


@njit(cache=True, nogil=True)
def _maybe_add_projection(k, d, add_threshold, Q, nreg):
    """Add a projection when the trial (last) one cut the residual error enough."""
    r = nreg[k]
    if r < 2 or r >= d or Q[k, WR_, r - 1] < MIN_ADD:
        return
    if Q[k, SSE_, r - 1] < add_threshold * Q[k, SSE_, r - 2]:
        nreg[k] = r + 1


@njit(cache=True, nogil=True)
def _cost_slope(k, w, lam, S, Q, nreg, s, e):
    """``dJ_cv/dw`` of the current sample from the leave-one-out memory traces."""
    wsum = lam * S[k, WCV_] + w
    S[k, WCV_] = wsum
    g = 0.0
    for r in range(nreg[k]):
        ss = Q[k, SS_, r]
        if ss <= TINY:
            continue
        p = 1.0 / ss
        gap = max(1.0 - w * s[r] * s[r] * p, MIN_LEVERAGE_GAP)
        ecv = e[r] / gap
        Q[k, E_, r] = lam * Q[k, E_, r] + w * ecv * ecv
        Q[k, H_, r] = lam * Q[k, H_, r] + w * s[r] * ecv / gap
        Q[k, R_, r] = lam * Q[k, R_, r] + w * w * s[r] * s[r] * ecv * ecv / gap
        g += (-Q[k, E_, r] / (wsum * wsum)
              + (ecv * ecv - 2.0 * p * s[r] * e[r] * Q[k, H_, r]
                 - 2.0 * p * p * s[r] * s[r] * Q[k, R_, r]) / wsum)
    return g


@njit(cache=True, nogil=True)
def _metric_step(k, w, wsum, dJdw, dd, t, G, par, S, Mk, Dk):
    """One gradient step on the Cholesky factor of field ``k``'s distance metric."""
    d = dd.shape[0]
    M, D = Mk, Dk
    _transform(M, dd, t)
    pen = 4.0 * par[P_PENALTY] / d * w / wsum
    alpha = S[k, ALPHA_]
    big_step = 0.0
    big_m = 0.0
    for a in range(d):
        for b in range(a, d):
            md = 0.0
            for c in range(a, d):
                md += M[a, c] * D[c, b]
            # dw/dM_ab = -w (M dd)_a dd_b;  d(penalty)/dM = (4 gamma / d) M D
            G[a, b] = alpha * (-dJdw * w * t[a] * dd[b] + pen * md)
            big_step = max(big_step, abs(G[a, b]))
            big_m = max(big_m, abs(M[a, b]))
    scale = 1.0
    if big_step > MAX_STEP * big_m:
        # too large a step: the field's learning rate is halved for good
        scale = MAX_STEP * big_m / big_step
        S[k, ALPHA_] = 0.5 * alpha
    for a in range(d):
        for b in range(a, d):
            M[a, b] -= scale * G[a, b]
        M[a, a] = max(M[a, a], MIN_DIAG)
    for a in range(d):
        for b in range(a, d):
            acc = 0.0
            for c in range(min(a, b) + 1):
                acc += M[c, a] * M[c, b]
            D[a, b] = acc
            D[b, a] = acc


@njit(cache=True, nogil=True)
def _update_field(k, x, y, w, dd, par, S, V, M, D, Pr, Q, nreg, ws):
    d = x.shape[0]
    z, s, e, t = ws[0], ws[1], ws[2], ws[3]
    lam = S[k, LAM_]
    wsum = _pls_update(k, x, y, w, lam, S, V, Pr, Q, nreg, z, s, e)
    if par[P_UPDATE_D] > 0.0 and wsum >= 2.0 * (d + 1):
        # the traces start once the field has data enough for its leverages to mean
        # something; early samples (leverage near 1) would inflate E for a long time
        dJdw = _cost_slope(k, w, lam, S, Q, nreg, s, e)
        _metric_step(k, w, wsum, dJdw, dd, t, ws[4:4 + d], par, S, M[k], D[k])
    _maybe_add_projection(k, d, par[P_ADD], Q, nreg)
    S[k, LAM_] = par[P_TAU] * lam + (1.0 - par[P_TAU]) * par[P_LAMF]


@njit(cache=True, nogil=True)
def update(X, y, order, start, n_fields, init_m, par, S, C, V, M, D, Pr, Q, nreg):
    """Present the samples ``X[order[start:]]`` one at a time to one output's fields.

    Returns the position in ``order`` it stopped at: ``len(order)`` when done, earlier
    when the capacity ``S.shape[0]`` is used up (``n_fields[0]`` is kept current).
    """
    d = X.shape[1]
    capacity = S.shape[0]
    # a field with w below both the update cut-off and w_gen plays no part in a sample
    q_stop = -2.0 * np.log(min(UPDATE_CUTOFF, par[P_WGEN]))
    ws = np.zeros((4 + d, d))
    dd = np.empty(d)
    nf = n_fields[0]
    for i in range(start, order.shape[0]):
        if nf == capacity:
            n_fields[0] = nf
            return i
        x = X[order[i]]
        yi = y[order[i]]
        w_max = 0.0
        for k in range(nf):
            for a in range(d):
                dd[a] = x[a] - C[k, a]
            q = _bounded_distance(M[k], dd, q_stop)
            if q > q_stop:
                continue
            w = np.exp(-0.5 * q)
            w_max = max(w_max, w)
            if w > UPDATE_CUTOFF:
                _update_field(k, x, yi, w, dd, par, S, V, M, D, Pr, Q, nreg, ws)
        if w_max <= par[P_WGEN]:
            _new_field(nf, x, init_m, par[P_LAM0], par[P_ALPHA], S, C, V, M, D, Pr, Q, nreg)
            dd[:] = 0.0
            _update_field(nf, x, yi, 1.0, dd, par, S, V, M, D, Pr, Q, nreg, ws)
            nf += 1
    n_fields[0] = nf
    return order.shape[0]


@njit(cache=True, nogil=True)
def finalise(n_fields, S, C, V, Pr, Q, nreg):
    """Collapse each field's projections into ``psi(x) = INT + SLOPE^T (x - c)``.

    With ``z_1 = x - x0``, ``s_r = u_r^T z_r / |u_r|`` and ``z_{r+1} = z_r - s_r p_r``,
    every ``z_r = A_r z_1`` (``A_1 = I``, ``A_{r+1} = A_r - p_r v_r^T``,
    ``v_r = A_r^T u_r / |u_r|``), so ``sum_r beta_r s_r = (sum_r beta_r v_r)^T z_1``.
    """
    d = V.shape[2]
    A = np.empty((d, d))
    v = np.empty(d)
    for k in range(n_fields):
        A[:, :] = 0.0
        for a in range(d):
            A[a, a] = 1.0
            V[k, SLOPE_, a] = 0.0
        for r in range(nreg[k]):
            u = Pr[k, U_, r]
            nu = np.sqrt(np.sum(u * u))
            ss = Q[k, SS_, r]
            if nu == 0.0 or ss <= TINY:
                continue
            for b in range(d):
                acc = 0.0
                for a in range(d):
                    acc += A[a, b] * u[a]
                v[b] = acc / nu
            beta = Q[k, SR_, r] / ss
            for a in range(d):
                V[k, SLOPE_, a] += beta * v[a]
                p = Pr[k, SZ_, r, a] / ss
                for b in range(d):
                    A[a, b] -= p * v[b]
        acc = S[k, B0_]
        for a in range(d):
            acc += V[k, SLOPE_, a] * (C[k, a] - V[k, X0_, a])
        S[k, INT_] = acc


@njit(cache=True, nogil=True)
def predict(X, n_fields, S, C, V, M, want_jacobian, out, J):
    """The prediction at every row of ``X`` into ``out``, its gradient into ``J``.

    ``f(x) = sum_s w_s psi_s / sum_s w_s``; with ``want_jacobian`` also
    ``df/dx = sum_s [w_s beta_s + (psi_s - f) dw_s/dx] / sum_s w_s``.
    That is eq. (33) of Kim & Billard (2012) with its two sums over ``dw_s/dx =
    -w_s D_s (x - c_s)`` combined.  The activations are scaled by ``exp(0.5 q_min)``
    (``q`` the squared Mahalanobis distances), which cancels in both ratios and keeps
    them finite far from every centre.
    """
    n, d = X.shape
    q = np.empty(n_fields)
    psi = np.empty(n_fields)
    w = np.empty(n_fields)
    T = np.empty((n_fields, d))
    dd = np.empty(d)
    for i in range(n):
        q_min = np.inf
        for k in range(n_fields):
            acc = S[k, INT_]
            for a in range(d):
                dd[a] = X[i, a] - C[k, a]
                acc += V[k, SLOPE_, a] * dd[a]
            psi[k] = acc
            q[k] = _transform(M[k], dd, T[k])
            q_min = min(q_min, q[k])
        wsum = 0.0
        num = 0.0
        for k in range(n_fields):
            w[k] = np.exp(-0.5 * (q[k] - q_min))
            wsum += w[k]
            num += w[k] * psi[k]
        f = num / wsum
        out[i] = f
        if not want_jacobian:
            continue
        for a in range(d):
            J[i, a] = 0.0
        for k in range(n_fields):
            Mk = M[k]
            c = (psi[k] - f) * w[k]
            for a in range(d):
                # (D dd)_a = (M^T t)_a with t = M dd
                dda = 0.0
                for b in range(a + 1):
                    dda += Mk[b, a] * T[k, b]
                J[i, a] += w[k] * V[k, SLOPE_, a] - c * dda
        for a in range(d):
            J[i, a] /= wsum
