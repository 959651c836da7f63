"""Edge refinement of the stick/slip-aware smoother (``stick_smoother`` step 4), vectorised.

Each edge (stick entry, breakaway) is moved to the candidate within ±D samples where the
real measurements of the 4D+2 samples around it are most likely,
ll = −½·Σ_k (ν_kᵀ·S_k⁻¹·ν_k + log det S_k), the filter restarted at the window's start w0
from the current pass's state x(w0).

**One covariance schedule per shift** (``_template``), per edge type, from the edges' mean
filtered P at the window start of the log's first window (the cycle repeats, so it barely
differs between cycles); kept on the model (``StickModel.templates``) for every window.

**The likelihood as one matrix product.** With the schedule fixed, the window's filter is
linear in v = (x(w0), y_0, u_0, ..., y_W−1, u_W−1) (n + W·(ny + 1) numbers): the innovations
ν_k = y_k − C·x⁻_k, x⁻_k+1 = (I − K_k·H_k)·Φ·x⁻_k + Φ·K_y,k·y_k + g_k+1 are ν_k = L_k·v, and
with S_k⁻¹ = G_k·G_kᵀ (Cholesky), νᵀ·S⁻¹·ν = |G_kᵀ·L_k·v|². The maps G_kᵀ·L_k of every shift
are tabulated once with the schedule (the recursion run on the unit vectors of v), so the
windows of all E edges cost one product (E × n_v)·(n_v × columns) and a sum of squares.
Until its edge, a shift's filter is that of the latest shift (same modes, same covariances):
each shift keeps only its columns from its edge on, the latest one all of them, and the
common part is a cumulative sum of the latest shift's (about half the columns of all shifts).
Equal to the step-by-step recursion (``test/stick_reference.py`` ``window_loglik``) to
rounding (~1e-12 relative). The maps grow as D³ (D the shift range in samples): beyond
``MAPS_MAX`` (32 MB; long stick-slip periods, e.g. deep-well-wob at 100 Hz) the window's filter runs
step by step instead, all edges and shifts at once (``_window_loglik_steps``), and so do the
first ``MAPS_AFTER`` (100) edges of a log (the maps cost ~0.1 s to tabulate: a 60 s log does
not repay them, an hour does).
"""

from __future__ import annotations

import math

import numpy as np

from drillstring_observer.core.smoothing.stick.passes import filtered_gain


def _schedule(M, P0: np.ndarray, modes: np.ndarray, meas: np.ndarray | None = None):
    """The covariance schedule of candidate mode patterns (C, W) from P0 (n × n):
    (I − K·H)ᵀ·Φᵀ (C, W, n, n), K_yᵀ·Φᵀ of the real measurements' gains (C, W, ny, n),
    S⁻¹ of the real measurements (C, W, ny, ny) and its log det (C, W); ``meas`` (W,) bool:
    the rows with the real measurement (default all; the others: S⁻¹ = 0, log det 0, only
    the pseudo-measurements when stuck)."""
    Cn, W = modes.shape
    n, ny = M.n, M.ny
    Hs = np.vstack([M.C, np.zeros((2, n))])
    Hp = np.vstack([np.zeros((ny, n)), M.Hp])
    P = np.repeat(P0[None], Cn, axis=0)
    K = np.zeros((Cn, W, n, ny + 2))
    H = np.zeros((Cn, W, ny + 2, n))
    Si = np.zeros((Cn, W, ny, ny))
    ld = np.zeros((Cn, W))
    for k in range(1, W):
        m = modes[:, k]
        bump = (modes[:, k] != modes[:, k - 1])[:, None, None] * M.bump
        P = M.Phi @ P @ M.Phi.T + np.where(m[:, None, None], M.Q[1], M.Q[0]) + bump
        if meas is not None and not meas[k]:  # no real measurement: the pseudo-measurements when stuck
            Pa, Ka, _ = filtered_gain(P, M.Hp, M.Rp)
            K[:, k] = np.where(m[:, None, None], np.concatenate((np.zeros((Cn, n, ny)), Ka), axis=2), 0.0)
            H[:, k] = np.where(m[:, None, None], Hp, 0.0)
            P = np.where(m[:, None, None], Pa, P)
            continue
        Pa, Ka, Sa = filtered_gain(P, M.Hall, M.Rall)
        Pb, Kb, Sb = filtered_gain(P, M.C, M.R)
        Si[:, k] = np.linalg.inv(Sb)
        ld[:, k] = np.linalg.slogdet(Sb)[1]
        K[:, k] = np.where(m[:, None, None], Ka, np.concatenate((Kb, np.zeros((Cn, n, 2))), axis=2))
        H[:, k] = np.where(m[:, None, None], M.Hall, Hs)
        P = np.where(m[:, None, None], Pa, Pb)
    IKHt = np.swapaxes(np.eye(n) - K @ H, 2, 3)  # (C, W, n, n), transposed for row vectors
    return IKHt @ M.Phi.T, np.swapaxes(K[:, :, :, :ny], 2, 3) @ M.Phi.T, Si, ld


def _whitened_maps(M, MF, KyPt, Si) -> np.ndarray:
    """G_kᵀ·L_k of every shift and sample k = 1..W−1: (C, W−1, n_v, ny), the whitened
    innovations of the window as a linear function of v = (x0, y_0, u_0, y_1, u_1, ...)
    (time-major, n_v = n + W·(ny + 1)), from the recursion of ``_schedule``'s folded filter
    run on the unit vectors of v; at step k only the first n + (k + 2)·(ny + 1) of them have
    reached the state."""
    C, W = MF.shape[:2]
    n, ny = M.n, M.ny
    s = ny + 1  # entries of v per sample
    nv = n + W * s
    G = np.linalg.cholesky(0.5 * (Si + np.swapaxes(Si, 2, 3))[:, 1:])  # S⁻¹ = G·Gᵀ, (C, W−1, ny, ny)
    out = np.zeros((C, W - 1, nv, ny))
    xp = np.zeros((C, nv, n))  # x⁻_k as a function of v (row vectors)
    xp[:, :n] = M.Phi.T
    xp[:, n + ny] += M.Ga  # u_0
    xp[:, n + s + ny] += M.Gb  # u_1
    for k in range(1, W):
        act, yk = n + (k + 1) * s, n + k * s  # v reaching ν_k; y_k's first entry
        nu = -(xp[:, :act] @ M.C.T)
        nu[:, yk : yk + ny] += np.eye(ny)
        out[:, k - 1, :act] = nu @ G[:, k - 1]
        if k < W - 1:
            xp[:, :act] = xp[:, :act] @ MF[:, k]
            xp[:, yk : yk + ny] += KyPt[:, k]
            xp[:, yk + ny] += M.Ga  # u_k
            xp[:, yk + s + ny] += M.Gb  # u_k+1
    return out


MAPS_MAX = 32 << 20  # bytes: larger innovation maps (they grow as D³: long stick-slip periods) use the step recursion
MAPS_AFTER = 100  # edges refined with the step recursion before the maps are tabulated (they pay off on long logs)


def _template(M, P0: np.ndarray, modes: np.ndarray, first: np.ndarray, maps: bool = True, meas=None):
    """What ``_window_loglik`` needs for the candidate patterns ``modes`` (C, W) whose edges
    are at ``first`` (C,) (increasing): with ``maps`` and if they fit in ``MAPS_MAX`` bytes,
    ``_as_maps``; else ("steps", the schedule of ``_schedule``) for the step recursion.
    ``meas`` (W,): the window's rows with the real measurement (a fine grid: the steps only)."""
    sched = _schedule(M, P0, modes, meas)
    return _as_maps(M, sched, first) if maps and meas is None and _fits(M, modes.shape) else ("steps", *sched)


def _fits(M, shape: tuple[int, int]) -> bool:
    C, W = shape
    return C * (W - 1) * (M.n + W * (M.ny + 1)) * M.ny * 8 <= MAPS_MAX


def _as_maps(M, sched, first: np.ndarray):
    """("maps", the maps of the columns kept (n_v, columns), the first column of each shift
    but the last, the common samples k < first of each shift, Σ log det S per shift (C,))."""
    MF, KyPt, Si, ld = sched
    L = _whitened_maps(M, MF, KyPt, Si)  # (C, W−1, nv, ny)
    C, nv = L.shape[0], L.shape[2]
    cols = [np.moveaxis(L[-1], 1, 0).reshape(nv, -1)]  # the latest shift: every sample
    for c in range(C - 1):  # the others from their edge on (sample k is row k − 1)
        cols.append(np.moveaxis(L[c, first[c] - 1 :], 1, 0).reshape(nv, -1))
    sizes = np.array([a.shape[1] for a in cols])
    return "maps", np.ascontiguousarray(np.concatenate(cols, axis=1)), np.cumsum(sizes)[:-1], first - 1, ld.sum(axis=1)


def _window_loglik(M, tpl, x0: np.ndarray, u: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Log-likelihood (E, C) of the real measurements of E windows (x0 (E, n), u (E, W),
    y (E, W, ny)) under the C shifts of the template ``tpl`` (``_template``), all at once."""
    if tpl[0] == "steps":
        _, MF, KyPt, Si, ld = tpl
        return _window_loglik_steps(M, MF, KyPt, Si, ld, x0, u, y)
    Lsel, starts, common, ldsum = tpl[1:]
    E, n = x0.shape
    ny = M.ny
    v = np.concatenate((x0, np.concatenate((y, u[:, :, None]), axis=2).reshape(E, -1)), axis=1)  # time-major
    sq = np.square(v @ Lsel)  # (E, columns)
    base = sq[:, : starts[0]].reshape(E, -1, ny).sum(axis=2)  # (E, W−1): the latest shift per sample
    cum = np.concatenate((np.zeros((E, 1)), np.cumsum(base, axis=1)), axis=1)
    own = np.add.reduceat(sq, starts, axis=1)  # (E, C−1): each other shift from its edge on
    quad = np.concatenate((cum[:, common[:-1]] + own, cum[:, -1:]), axis=1)
    return -0.5 * (quad + ldsum[None, :])


def _window_loglik_steps(M, MF, KyPt, Si, ld, x0: np.ndarray, u: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``_window_loglik`` step by step: the filter folded into the predictions, as row vectors
    x⁻_k+1 = x⁻_k·MF_k + (y_k·KyPt_k + g_k), one product per step for all edges and shifts;
    the innovations ν_k = y_k − C·x⁻_k and −½·Σ (νᵀ·S⁻¹·ν + log det S) after the loop."""
    C, W = MF.shape[:2]
    E, n = x0.shape
    g = M.Ga * u[:, :-1, None] + M.Gb * u[:, 1:, None]  # (E, W−1, n): g[:, k−1] drives step k
    yk = np.swapaxes(y, 0, 1)  # (W, E, ny)
    off = yk[None, 1 : W - 1] @ KyPt[:, 1 : W - 1] + np.swapaxes(g[:, 1:], 0, 1)[None]  # (C, W−2, E, n)
    xp = np.empty((C, W, E, n))
    xp[:, 1] = x0 @ M.Phi.T + g[:, 0]
    for k in range(1, W - 1):
        xp[:, k + 1] = xp[:, k] @ MF[:, k] + off[:, k - 1]
    nu = yk[None, 1:] - xp[:, 1:] @ M.C.T  # (C, W−1, E, ny)
    return -0.5 * (np.sum((nu @ Si[:, 1:]) * nu, axis=(1, 3)).T + ld.sum(axis=1)[None, :])


MAX_SHIFTS = 241  # candidate shifts of an edge at most: every sample up to D = 120 (deep-well-wob at 100 Hz: D ≈ 81)


def candidate_shifts(D: int) -> np.ndarray:
    """The shifts −D..D tried for an edge: every sample while there are at most ``MAX_SHIFTS``,
    beyond every s-th sample (s = ⌈2D/(MAX_SHIFTS − 1)⌉, 0 included). The schedule holds
    (shifts × (4D+2)) covariances: every shift of a 20 s period at 200 Hz (D = 400, torque) took
    1.5 GB and 20 s for a 60 s log, growing as D²; the stride keeps it ∝ D."""
    stride = max(1, math.ceil(2 * D / (MAX_SHIFTS - 1)))
    k = D // stride
    return np.arange(-k, k + 1) * stride


def refine_edges(M, st: np.ndarray, xf: np.ndarray, Pf: np.ndarray, u, y, D: int, meas=None) -> np.ndarray:
    """Each edge of ``st`` moved by −D..D samples to the position where the real measurements
    of a window of 4D+2 samples around it are most likely. Per edge type (entry, breakaway),
    one covariance schedule per shift from the edges' mean filtered P at the window start
    (computed on the first window of a log and kept on the model for the others);
    the likelihoods of all edges and shifts at once (scaled states xf, Pf of the current pass).
    On the sample grid an edge with a sample without the real measurement in its window stays
    where it is; on a fine grid (``M.every`` > 1, ``stick_fine``) the edges are grouped by the
    pattern of real measurements in their windows, one schedule per pattern."""
    N = st.size
    edges = np.flatnonzero(st[1:] != st[:-1]) + 1
    W = 4 * D + 2
    edges = edges[(edges - 2 * D - 1 >= 0) & (edges + 2 * D + 1 <= N)]
    fine = getattr(M, "every", 1) > 1 and meas is not None
    if meas is not None and not fine:
        missing = np.concatenate(([0], np.cumsum(~meas)))
        edges = edges[missing[edges + 2 * D + 1] == missing[edges - 2 * D - 1]]
    if edges.size == 0 or D < 1:
        return st
    shifts = candidate_shifts(D)
    first = 2 * D + 1 + shifts  # each shift's edge in the window
    after = np.arange(W)[None, :] >= first[:, None]  # (C, W): from the edge on
    new = st.copy()
    for ent in (True, False):
        e = edges[st[edges] == ent]
        if e.size == 0:
            continue
        if not fine:
            _move(M, new, e, (ent, D), None, after if ent else ~after, first, shifts, xf, Pf, u, y, ent)
            continue
        pats = meas[(e - 2 * D - 1)[:, None] + np.arange(W)[None, :]]
        uniq, inv = np.unique(pats, axis=0, return_inverse=True)
        for g, pat in enumerate(uniq):
            _move(
                M,
                new,
                e[inv.reshape(-1) == g],
                (ent, D, pat.tobytes()),
                pat,
                after if ent else ~after,
                first,
                shifts,
                xf,
                Pf,
                u,
                y,
                ent,
            )
    return new


def _move(M, new, e, key, pat, modes, first, shifts, xf, Pf, u, y, ent: bool) -> None:
    """Move the edges ``e`` of one type in ``new`` to their most likely shift (``refine_edges``)."""
    W = modes.shape[1]
    D = (W - 2) // 4  # the window is 4D+2 samples (the largest shift tried can be below D: ``candidate_shifts``)
    w0 = e - 2 * D - 1
    rows = w0[:, None] + np.arange(W)[None, :]  # (E, W)
    hit = M.templates.get(key)  # [template, edges refined with it]
    if hit is None:  # one schedule per log: the covariance at an edge's window start barely varies
        hit = M.templates[key] = [_template(M, Pf[w0].mean(axis=0), modes, first, maps=False, meas=pat), 0]
    if pat is None and hit[0][0] == "steps" and hit[1] >= MAPS_AFTER and _fits(M, modes.shape):
        hit[0] = _as_maps(M, hit[0][1:], first)
    hit[1] += e.size
    ll = _window_loglik(M, hit[0], xf[w0], u[rows], y[rows])  # (E, C)
    best = shifts[np.argmax(ll, axis=1)]
    for edge, d in zip(e.tolist(), best.tolist()):
        lo, hi = (edge, edge + d) if d > 0 else (edge + d, edge)
        new[lo:hi] = (not ent) if d > 0 else ent
