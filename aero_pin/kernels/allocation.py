"""Compiled fault-aware allocation: bounded least squares by priority level (docs/allocation.md).

Given the (m, n) rows ``A4`` of the allocation (U_z, tau_x, tau_y, tau_z, and on a vehicle
that holds its lateral force fx, fy: m = 4 or 6), the effectiveness ``rho`` (n,), the command
limits ``[t_min, t_max]`` (n,) [N] and the rows' targets ``v`` (m,), the commands ``c`` are
found in stages, with ``B = A4 diag(rho)``:

1. for each priority level in increasing order (default: U_z, tau_x, tau_y at level 0, tau_z
   at level 1), ``min || W_l (B_l c - v_l) ||^2`` over the box, with the rows of earlier
   levels held at what those levels achieved;
2. then ``min || c - p ||^2`` (``p`` the preferred commands) with every row held.

This is lexicographic, not weighted: a lower level never gives up any of a higher one. When
``v`` is reachable, stage 1 achieves it exactly and stage 2 returns the reachable commands
nearest ``p``; so when ``B`` has full row rank and the solution of ``B c = v`` nearest ``p``,
``p + B^T (B B^T)^-1 (v - B p)`` (an m x m Cholesky solve), lies in the box, that is the
answer, and the stages are skipped (:func:`_exact_nearest`: the common case of a demand the
rotors can meet, at a fraction of the stages' cost). Each stage is a primal active-set
method on the box (feasible from its start: the previous stage's answer), whose subproblems
(the free rotors, the held rows) are solved with pseudo-inverses from a one-sided Jacobi SVD,
so rank-deficient rows (a dead rotor's zero column) need no special case. Nothing here
allocates: :func:`allocate_into` works in the arrays it is given (:func:`work_rows` rows of
``n``, and (2, n) integers).
"""

from __future__ import annotations

import numpy as np
from numba import njit

N_ROWS = 4
"""U_z, tau_x, tau_y, tau_z: the rows every allocation has."""

MAX_ROWS = 6
"""With the lateral force fx, fy of a vehicle that can hold it (rank 6: tilted rotors)."""

JACOBI_SWEEPS = 40
"""Sweeps of the one-sided Jacobi SVD (it converges in about 6 for these sizes)."""

SINGULAR_RTOL = 1e-10
"""Singular values below this fraction of the largest count as zero."""

STEP_RTOL = 1e-13
"""A step shorter than this times the largest limit is no step."""

MULTIPLIER_RTOL = 1e-11
"""A bound is released when its multiplier has the wrong sign by more than this, relative."""

STATUS_OK, STATUS_ITERATIONS = 0, 1

EXACT_PIVOT_RTOL = 1e-8
"""The shortcut's Cholesky pivots of ``B B^T`` must exceed this fraction of its largest
diagonal entry (``B``'s condition number below 1e4), else the stages solve it."""


@njit(cache=True)
def layout(m):
    """The float work array's row offsets for ``m`` allocation rows (each row ``n`` wide):
    ``(B0, E0, M0, U1, V1, D_, R_, DELTA, G_, LAM, S1, S2, P0)``. B0, E0, M0, U1 and V1 are
    blocks of ``m`` rows (the scaled rows, the held rows, a level's rows, the first Jacobi's
    vectors and rotations); D_ to S2 one row each; P0 the start of ``3 n`` rows."""
    vec = 5 * m
    return (0, m, 2 * m, 3 * m, 4 * m, vec, vec + 1, vec + 2, vec + 3, vec + 4, vec + 5,
            vec + 6, vec + 7)  # fmt: skip


@njit(cache=True)
def work_rows(n, m):
    """Rows of the float work array for ``n`` rotors and ``m`` allocation rows (each row ``n``
    wide, ``n >= m``)."""
    return layout(m)[12] + 3 * n


@njit(cache=True)
def _jacobi(cols, ncols, length, v, s, reference):
    """One-sided Jacobi on the ``ncols`` vectors ``cols[i, :length]`` (the columns of a
    matrix G): rotates them orthogonal, accumulating the rotations in ``v`` (columns as rows,
    ``ncols`` x ``ncols``), so that ``G = sum_i cols_i v_i^T``; ``s[i] = ||cols_i||^2``, set
    to 0 below ``SINGULAR_RTOL^2`` times the larger of the largest and ``reference`` (the
    squared scale of the matrix G was projected from: a projection's rounding is no rank)."""
    for i in range(ncols):
        for j in range(ncols):
            v[i, j] = 1.0 if i == j else 0.0
    for _ in range(JACOBI_SWEEPS):
        rotated = False
        for i in range(ncols - 1):
            for j in range(i + 1, ncols):
                a = 0.0
                b = 0.0
                g = 0.0
                for k in range(length):
                    a += cols[i, k] * cols[i, k]
                    b += cols[j, k] * cols[j, k]
                    g += cols[i, k] * cols[j, k]
                if g == 0.0 or abs(g) <= 1e-15 * np.sqrt(a * b):
                    continue
                rotated = True
                if abs(b - a) > 1e150 * abs(g):  # zeta^2 would overflow; t -> 1 / (2 zeta)
                    t = g / (b - a)
                else:
                    zeta = (b - a) / (2.0 * g)
                    t = (1.0 if zeta >= 0 else -1.0) / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
                cs = 1.0 / np.sqrt(1.0 + t * t)
                sn = cs * t
                for k in range(length):
                    x, y = cols[i, k], cols[j, k]
                    cols[i, k] = cs * x - sn * y
                    cols[j, k] = sn * x + cs * y
                for k in range(ncols):
                    x, y = v[i, k], v[j, k]
                    v[i, k] = cs * x - sn * y
                    v[j, k] = sn * x + cs * y
        if not rotated:
            break
    largest = reference
    for i in range(ncols):
        total = 0.0
        for k in range(length):
            total += cols[i, k] * cols[i, k]
        s[i] = total
        largest = max(largest, total)
    cut = SINGULAR_RTOL * SINGULAR_RTOL * largest
    for i in range(ncols):
        if s[i] <= cut:
            s[i] = 0.0


@njit(cache=True)
def _stage(w, iw, n, m, m_rows, m_e, least_distance, lo, hi, c, scale):
    """One stage: ``min ||M c - d||^2`` (``M`` = work rows M0.., ``d`` = row D_; with
    ``least_distance`` M = I and d = the preferred point) over the box, the ``m_e`` rows E0..
    held at their values at the start ``c`` (:func:`layout` of ``m`` rows). Returns True when
    it converged."""
    _, E0, M0, U1, V1, D_, R_, DELTA, G_, LAM, S1, S2, P0 = layout(m)
    bound = iw[0]
    free = iw[1]
    for j in range(n):
        if c[j] <= lo[j]:
            c[j] = lo[j]
            bound[j] = -1
        elif c[j] >= hi[j]:
            c[j] = hi[j]
            bound[j] = 1
        else:
            bound[j] = 0
    r, delta, g, lam, s1, s2 = w[R_], w[DELTA], w[G_], w[LAM], w[S1], w[S2]
    d = w[D_]
    for _ in range(6 * n + 20):
        k = 0
        for j in range(n):
            if bound[j] == 0:
                free[k] = j
                k += 1
        # E_F^T's columns (the held rows on the free rotors), orthogonalised
        for i in range(m_e):
            for a in range(k):
                w[U1 + i, a] = w[E0 + i, free[a]]
        _jacobi(w[U1:], m_e, k, w[V1:], s1, 0.0)
        # P = I - projection on the row space of E_F (k x k, rows P0..)
        for a in range(k):
            for b in range(k):
                total = 1.0 if a == b else 0.0
                for i in range(m_e):
                    if s1[i] > 0.0:
                        total -= w[U1 + i, a] * w[U1 + i, b] / s1[i]
                w[P0 + a, b] = total
        # residual r = d - M c
        rows = n if least_distance else m_rows
        for i in range(rows):
            if least_distance:
                r[i] = d[i] - c[i]
            else:
                total = d[i]
                for j in range(n):
                    total -= w[M0 + i, j] * c[j]
                r[i] = total
        # the step on the free rotors: delta_F = pinv(M_F P) r, or P r_F
        if least_distance:
            for a in range(k):
                total = 0.0
                for b in range(k):
                    total += w[P0 + a, b] * r[free[b]]
                delta[a] = total
        else:
            reference = 0.0
            for a in range(k):
                total = 0.0
                for i in range(m_rows):
                    total += w[M0 + i, free[a]] * w[M0 + i, free[a]]
                reference = max(reference, total)
            for b in range(k):  # column b of M_F P, as row P0 + n + b
                for i in range(m_rows):
                    total = 0.0
                    for a in range(k):
                        total += w[M0 + i, free[a]] * w[P0 + a, b]
                    w[P0 + n + b, i] = total
            _jacobi(w[P0 + n :], k, m_rows, w[P0 + 2 * n :], s2, reference)
            for a in range(k):
                delta[a] = 0.0
            for b in range(k):
                if s2[b] > 0.0:
                    dot = 0.0
                    for i in range(m_rows):
                        dot += w[P0 + n + b, i] * r[i]
                    for a in range(k):
                        delta[a] += w[P0 + 2 * n + b, a] * dot / s2[b]
        size = 0.0
        for a in range(k):
            size = max(size, abs(delta[a]))
        if size > STEP_RTOL * scale:
            alpha = 1.0
            block = -1
            for a in range(k):
                j = free[a]
                if delta[a] > 0.0:
                    room = (hi[j] - c[j]) / delta[a]
                elif delta[a] < 0.0:
                    room = (lo[j] - c[j]) / delta[a]
                else:
                    continue
                if room < alpha:
                    alpha = room
                    block = a
            for a in range(k):
                c[free[a]] += alpha * delta[a]
            if block >= 0:
                j = free[block]
                if delta[block] > 0.0:
                    c[j] = hi[j]
                    bound[j] = 1
                else:
                    c[j] = lo[j]
                    bound[j] = -1
            continue
        # at the free-set optimum: the gradient g = M^T (M c - d), the held rows' multipliers
        for j in range(n):
            if least_distance:
                g[j] = c[j] - d[j]
            else:
                total = 0.0
                for i in range(m_rows):
                    total -= w[M0 + i, j] * r[i]
                g[j] = total
        for i in range(m_e):  # lam = -pinv(E_F^T) g_F = -sum_i v_i (u_i . g_F) / s_i
            lam[i] = 0.0
        for i in range(m_e):
            if s1[i] > 0.0:
                dot = 0.0
                for a in range(k):
                    dot += w[U1 + i, a] * g[free[a]]
                for q in range(m_e):
                    lam[q] -= w[V1 + i, q] * dot / s1[i]
        worst = 0.0
        largest = 0.0
        for j in range(n):
            largest = max(largest, abs(g[j]))
        release = -1
        for j in range(n):
            if bound[j] == 0:
                continue
            h = g[j]
            for i in range(m_e):
                h += w[E0 + i, j] * lam[i]
            wrong = -h if bound[j] < 0 else h
            if wrong > MULTIPLIER_RTOL * max(largest, 1e-300) and wrong > worst:
                worst = wrong
                release = j
        if release < 0:
            return True
        bound[release] = 0
    return False


@njit(cache=True)
def _exact_nearest(w, n, m, demand, preferred, t_min, t_max, c):
    """The solution of ``B c = demand`` (``B`` in work rows B0.., ``m`` rows) nearest
    ``preferred``, when ``B`` has full row rank (:data:`EXACT_PIVOT_RTOL`) and it lies in
    ``[t_min, t_max]``: into ``c``, True. Else False, ``c`` untouched. Works in rows U1
    (``B B^T`` and its Cholesky factor, m x m), R_ and S1."""
    B0, _, _, U1, _, _, R_, _, _, _, S1, _, _ = layout(m)
    g, y, candidate = w[U1 : U1 + m], w[R_], w[S1]
    largest = 0.0
    for i in range(m):
        total = demand[i]
        for j in range(n):
            total -= w[B0 + i, j] * preferred[j]
        y[i] = total
        for k in range(i + 1):
            total = 0.0
            for j in range(n):
                total += w[B0 + i, j] * w[B0 + k, j]
            g[i, k] = total
        largest = max(largest, g[i, i])
    for i in range(m):  # B B^T = L L^T, L in the lower triangle
        for k in range(i + 1):
            total = g[i, k]
            for q in range(k):
                total -= g[i, q] * g[k, q]
            if i == k:
                if not total > EXACT_PIVOT_RTOL * largest:
                    return False
                g[i, i] = np.sqrt(total)
            else:
                g[i, k] = total / g[k, k]
    for i in range(m):  # L z = y, then L^T z = z, in y
        total = y[i]
        for q in range(i):
            total -= g[i, q] * y[q]
        y[i] = total / g[i, i]
    for i in range(m - 1, -1, -1):
        total = y[i]
        for q in range(i + 1, m):
            total -= g[q, i] * y[q]
        y[i] = total / g[i, i]
    for j in range(n):
        total = preferred[j]
        for i in range(m):
            total += w[B0 + i, j] * y[i]
        if not t_min[j] <= total <= t_max[j]:
            return False
        candidate[j] = total
    for j in range(n):
        c[j] = candidate[j]
    return True


@njit(cache=True)
def allocate_into(rows, rho, t_min, t_max, demand, weights, priority, preferred, c, w, iw):
    """Fault-aware commands into ``c`` (n,) [N] (module docstring).

    Args:
        rows: the allocation's rows (m, n): U_z, tau_x, tau_y, tau_z, and optionally the
            lateral force fx, fy (m = 4 or 6, ``n >= m``).
        rho: effectiveness (n,) [0..1].
        t_min, t_max: command limits (n,) [N].
        demand: the rows' targets (m,) [N, N m].
        weights: per-row weights inside a level (m,) [1/N, 1/(N m)].
        priority: per-row level (m,), integers; lower levels first.
        preferred: the commands the last stage moves nearest to (n,) [N].
        c: output (n,); w: float work (:func:`work_rows` (n, m), n); iw: int work (2, n).

    Returns:
        0 when every stage converged, 1 when one stopped at its iteration cap (``c`` is
        still inside the box and meets what the earlier stages achieved).
    """
    m = rows.shape[0]
    n = rows.shape[1]
    B0, E0, M0, _, _, D_, _, _, _, _, _, _, _ = layout(m)
    status = STATUS_OK
    scale = 1.0
    for j in range(n):
        scale = max(scale, abs(t_min[j]), abs(t_max[j]))
        c[j] = min(max(preferred[j], t_min[j]), t_max[j])
    for i in range(m):
        for j in range(n):
            w[B0 + i, j] = rows[i, j] * rho[j]
    if _exact_nearest(w, n, m, demand, preferred, t_min, t_max, c):
        return status
    m_e = 0
    level = -1
    while True:
        nxt = -1
        for i in range(m):  # the next level above ``level``
            if priority[i] > level and (nxt < 0 or priority[i] < nxt):
                nxt = priority[i]
        if nxt < 0:
            break
        level = nxt
        m_rows = 0
        for i in range(m):
            if priority[i] == level:
                for j in range(n):
                    w[M0 + m_rows, j] = weights[i] * w[B0 + i, j]
                w[D_, m_rows] = weights[i] * demand[i]
                m_rows += 1
        if not _stage(w, iw, n, m, m_rows, m_e, False, t_min, t_max, c, scale):
            status = STATUS_ITERATIONS
        for i in range(m):  # hold this level's rows where it left them: later steps
            if priority[i] == level:  # move only in the null space of the held rows
                for j in range(n):
                    w[E0 + m_e, j] = w[B0 + i, j]
                m_e += 1
    for j in range(n):
        w[D_, j] = preferred[j]
    if not _stage(w, iw, n, m, 0, m_e, True, t_min, t_max, c, scale):
        status = STATUS_ITERATIONS
    return status


@njit(cache=True)
def allocate_batch(rows, rho, t_min, t_max, demand, weights, priority, preferred):
    """:func:`allocate_into` for N demands (N, m) and effectiveness (N, n): commands (N, n)
    and the statuses (N,)."""
    n_samples = demand.shape[0]
    n = rows.shape[1]
    out = np.empty((n_samples, n))
    status = np.empty(n_samples, dtype=np.int64)
    w = np.empty((work_rows(n, rows.shape[0]), n))
    iw = np.empty((2, n), dtype=np.int64)
    for b in range(n_samples):
        status[b] = allocate_into(
            rows, rho[b], t_min, t_max, demand[b], weights, priority, preferred, out[b], w, iw
        )
    return out, status
