# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Compiled (numba) kernels behind the batched metrics in :mod:`samlfd_ros.core.metrics`.

Every kernel takes one demonstration ``a`` (T, n) and a batch of reproductions
``bs`` (G, T_r, n), float64 and C-contiguous, already validated by the caller,
and returns a (G,) array.  The outer loop over G runs in parallel (``prange``);
each pair uses O(T + T_r) memory.  The plain numpy/scipy functions in
``metrics.py`` are the reference path these kernels are tested against.

Fréchet and DTW prune their dynamic programme with an exact upper bound: the
value of one admissible coupling (a greedy monotone path and the index-diagonal
staircase, the better of the two).  Cell values only grow along a path (``max``
for Fréchet, adding a non-negative cost for DTW, both monotone under rounding),
so a cell whose value exceeds the bound cannot lie on an optimal path and is
treated as unreachable; each row is then scanned only over its reachable band.
The result is bit-for-bit that of the unpruned programme.  For Fréchet there is
also a lower bound: every coupling pairs the first samples and the last ones,
so the value is at least the larger of those two distances.  When the upper
bound meets it (a moved start or end point usually sets the distance: it is
the farthest pair), that is the value and no programme runs.
"""
import numpy as np
from numba import njit, prange

_INF = np.inf


@njit(cache=True, fastmath=False, inline='always')
def _sqdist(a, i, b, j):
    """Squared Euclidean distance between a[i] and b[j]."""
    s = 0.0
    for k in range(a.shape[1]):
        d = a[i, k] - b[j, k]
        s += d * d
    return s


@njit(cache=True, fastmath=False)
def _staircase_j(i, t, m):
    """Column of the index-diagonal coupling at row i (0 .. m-1, monotone in i)."""
    if t == 1:
        return m - 1
    return (i * (m - 1)) // (t - 1)


@njit(cache=True, fastmath=False, inline='always')
def _greedy_step(a, b, i, j):
    """Return the next cell (i, j) of the greedy coupling: the cheapest admissible step."""
    t = a.shape[0]
    m = b.shape[0]
    if i == t - 1:
        return i, j + 1
    if j == m - 1:
        return i + 1, j
    c_d = _sqdist(a, i + 1, b, j + 1)
    c_i = _sqdist(a, i + 1, b, j)
    c_j = _sqdist(a, i, b, j + 1)
    if c_d <= c_i and c_d <= c_j:
        return i + 1, j + 1
    if c_i <= c_j:
        return i + 1, j
    return i, j + 1


@njit(cache=True, fastmath=False)
def _frechet_bound(a, b):
    """Squared Fréchet value of the better of two admissible couplings (an upper bound)."""
    t = a.shape[0]
    m = b.shape[0]
    # greedy: from (0, 0) always take the cheapest admissible step
    i = 0
    j = 0
    greedy = _sqdist(a, 0, b, 0)
    while i < t - 1 or j < m - 1:
        i, j = _greedy_step(a, b, i, j)
        c = _sqdist(a, i, b, j)
        if c > greedy:
            greedy = c
    # staircase: row i covers columns staircase_j(i-1) .. staircase_j(i)
    stair = 0.0
    jprev = 0
    for i in range(t):
        jcur = _staircase_j(i, t, m)
        for j in range(jprev, jcur + 1):
            c = _sqdist(a, i, b, j)
            if c > stair:
                stair = c
        jprev = jcur
    return greedy if greedy < stair else stair


@njit(cache=True, fastmath=False)
def _dtw_bound(a, b):
    """DTW cost (sum of Euclidean distances) of the better of two admissible paths."""
    t = a.shape[0]
    m = b.shape[0]
    i = 0
    j = 0
    greedy = np.sqrt(_sqdist(a, 0, b, 0))
    while i < t - 1 or j < m - 1:
        i, j = _greedy_step(a, b, i, j)
        # same summation order as the programme along this path: d = c + previous
        greedy = np.sqrt(_sqdist(a, i, b, j)) + greedy
    stair = 0.0
    jprev = 0
    first = True
    for i in range(t):
        jcur = _staircase_j(i, t, m)
        for j in range(jprev, jcur + 1):
            c = np.sqrt(_sqdist(a, i, b, j))
            if first:
                stair = c
                first = False
            else:
                stair = c + stair
        jprev = jcur
    return greedy if greedy < stair else stair


@njit(cache=True, fastmath=False)
def _banded_dp(a, b, row, use_max, bound):
    """Run the Fréchet (use_max) or DTW programme on the band of cells with value <= bound.

    Fréchet works on squared distances, DTW on distances.  ``row`` (T_r,) is
    scratch.  A cell is reachable when its value is <= bound.  Row i is scanned
    from the first reachable cell of row i - 1 for as long as a cell can still be
    reached: up to the last reachable cell of row i - 1, one column further
    (reached only diagonally), then while the cell to the left is reachable.
    Every reachable cell is computed exactly (an optimal path to it only visits
    cells of smaller or equal value); scanned cells above the bound keep their
    values, which only ever lose the minimum against a reachable neighbour, so
    that the dependency chain along a row is one min and one max.  Returns the
    value of the last cell, or inf if the bound was not admissible (cannot happen
    for the bounds above; the caller then reruns without pruning).
    """
    t = a.shape[0]
    m = b.shape[0]
    # row 0
    acc = 0.0
    hi = -1
    for j in range(m):
        c = _sqdist(a, 0, b, j)
        if use_max:
            acc = c if c > acc else acc
        else:
            acc = np.sqrt(c) + acc
        if acc > bound:
            break
        row[j] = acc
        hi = j
    if hi < 0:
        return _INF
    lo = 0
    for i in range(1, t):
        new_lo = -1
        new_hi = -1
        left = _INF
        diag = _INF
        j = lo
        while j < m:
            if j > hi:
                # past the previous row's band only the left neighbour (and, in the
                # first column past it, the diagonal one) can still reach a cell
                if left > bound and diag > bound:
                    break
                up = _INF
            else:
                up = row[j]
            # up and diag come from the previous row; only left is on the dependency chain
            mn = up if up < diag else diag
            mn = mn if mn < left else left
            c = _sqdist(a, i, b, j)
            if use_max:
                v = mn if mn > c else c
            else:
                v = np.sqrt(c) + mn
            diag = up
            row[j] = v
            left = v
            if v <= bound:
                if new_lo < 0:
                    new_lo = j
                new_hi = j
            j += 1
        if new_lo < 0:
            return _INF
        lo = new_lo
        hi = new_hi
    if hi != m - 1:
        return _INF
    return row[m - 1]


@njit(cache=True, fastmath=False)
def _pair_bounds(a, b, use_max):
    """(upper bound, done): the coupling bound, and whether it is already the value.

    For Fréchet (squared) the value is at least the larger end-pair distance,
    which every coupling holds; when the upper bound meets it, that is the value.
    """
    if not use_max:
        return _dtw_bound(a, b), False
    bound = _frechet_bound(a, b)
    lower = _sqdist(a, 0, b, 0)
    last = _sqdist(a, a.shape[0] - 1, b, b.shape[0] - 1)
    lower = last if last > lower else lower
    return bound, bound <= lower


@njit(cache=True, fastmath=False)
def _finish(v, use_max):
    return np.sqrt(v) if use_max else v


@njit(cache=True, fastmath=False)
def _banded_or_full(a, b, row, use_max, bound):
    v = _banded_dp(a, b, row, use_max, bound)
    if v == _INF:
        v = _banded_dp(a, b, row, use_max, _INF)
    return v


@njit(cache=True, fastmath=False)
def _dp_pair(a, b, row, use_max):
    """Squared Fréchet (use_max) or DTW value of one pair: bounds first, then the banded DP."""
    bound, done = _pair_bounds(a, b, use_max)
    return bound if done else _banded_or_full(a, b, row, use_max, bound)


@njit(cache=True, fastmath=False)
def dp_bounds(a, bs, use_max, out):
    """Bounds of every pair of a (T, n) with bs[g] (T_r, n); the pairs still to programme.

    Fills out[g] (G,) with the Fréchet (use_max) distance where the bounds already
    give it; returns (pairs, bounds): the indices of the others and their upper
    bounds (squared for Fréchet), for :func:`dp_banded` or :func:`dp_banded_parallel`.
    """
    n_g = bs.shape[0]
    pairs = np.empty(n_g, dtype=np.int64)
    bounds = np.empty(n_g)
    k = 0
    for g in range(n_g):
        bound, done = _pair_bounds(a, bs[g], use_max)
        if done:
            out[g] = _finish(bound, use_max)
        else:
            pairs[k] = g
            bounds[k] = bound
            k += 1
    return pairs[:k], bounds[:k]


@njit(parallel=True, cache=True, fastmath=False)
def dp_bounds_parallel(a, bs, use_max, out):
    """:func:`dp_bounds` with the pairs shared among numba's threads."""
    n_g = bs.shape[0]
    bounds = np.empty(n_g)
    left = np.zeros(n_g, dtype=np.bool_)
    for g in prange(n_g):
        bound, done = _pair_bounds(a, bs[g], use_max)
        bounds[g] = bound
        if done:
            out[g] = _finish(bound, use_max)
        else:
            left[g] = True
    pairs = np.nonzero(left)[0].astype(np.int64)
    return pairs, bounds[pairs]


@njit(cache=True, fastmath=False)
def dp_banded(a, bs, pairs, bounds, use_max, out):
    """Run the banded programme of the given pairs into out (Fréchet or DTW distance)."""
    row = np.empty(bs.shape[1])
    for q in range(pairs.shape[0]):
        g = pairs[q]
        out[g] = _finish(_banded_or_full(a, bs[g], row, use_max, bounds[q]), use_max)


@njit(parallel=True, cache=True, fastmath=False)
def dp_banded_parallel(a, bs, pairs, bounds, use_max, out):
    """:func:`dp_banded` with the pairs shared among numba's threads."""
    for q in prange(pairs.shape[0]):
        row = np.empty(bs.shape[1])
        g = pairs[q]
        out[g] = _finish(_banded_or_full(a, bs[g], row, use_max, bounds[q]), use_max)


@njit(parallel=True, cache=True, fastmath=False)
def frechet_batch(a, bs):
    """Discrete Fréchet distance (Eiter & Mannila 1994) of a (T, n) to each bs[g] (T_r, n)."""
    n_g = bs.shape[0]
    out = np.empty(n_g)
    for g in prange(n_g):
        row = np.empty(bs.shape[1])
        out[g] = np.sqrt(_dp_pair(a, bs[g], row, True))
    return out


@njit(parallel=True, cache=True, fastmath=False)
def dtw_batch(a, bs):
    """DTW distance (Euclidean local cost, summed along the optimal path) of a to each bs[g]."""
    n_g = bs.shape[0]
    out = np.empty(n_g)
    for g in prange(n_g):
        row = np.empty(bs.shape[1])
        out[g] = _dp_pair(a, bs[g], row, False)
    return out


@njit(cache=True, fastmath=False)
def _directed_sq(a, b, order):
    """Squared directed Hausdorff distance max_i min_j |a_i - b_j|^2.

    Rows of ``a`` are visited in ``order`` (a fixed random permutation, so the
    running maximum grows early); each row's scan starts at its index-time
    counterpart in ``b`` and widens outward, and stops as soon as a point
    closer than the running maximum is found (that row cannot raise it).
    """
    t = a.shape[0]
    m = b.shape[0]
    cmax = 0.0
    for k in range(t):
        i = order[k]
        j0 = _staircase_j(i, t, m)
        cmin = _INF
        lo = j0
        hi = j0 + 1
        while lo >= 0 or hi < m:
            if lo >= 0:
                d = _sqdist(a, i, b, lo)
                lo -= 1
                if d < cmin:
                    cmin = d
                    if d < cmax:
                        break
            if hi < m:
                d = _sqdist(a, i, b, hi)
                hi += 1
                if d < cmin:
                    cmin = d
                    if d < cmax:
                        break
        if cmin > cmax and cmin != _INF:
            cmax = cmin
    return cmax


@njit(parallel=True, cache=True, fastmath=False)
def hausdorff_batch(a, bs, order_a, order_b, mode):
    """Hausdorff distance for each g: mode 0 a to bs[g], 1 bs[g] to a, 2 symmetric."""
    n_g = bs.shape[0]
    out = np.empty(n_g)
    for g in prange(n_g):
        d = 0.0
        if mode != 1:
            d = _directed_sq(a, bs[g], order_a)
        if mode != 0:
            r = _directed_sq(bs[g], a, order_b)
            d = r if r > d else d
        out[g] = np.sqrt(d)
    return out


@njit(cache=True, fastmath=False, inline='always')
def _interp_row(xq, xp, fp, out):
    """np.interp of every column of fp (P, n) at sorted queries xq (Q,) into out (Q, n)."""
    n_p = xp.shape[0]
    j = 0
    for q in range(xq.shape[0]):
        x = xq[q]
        if x >= xp[n_p - 1]:
            for k in range(fp.shape[1]):
                out[q, k] = fp[n_p - 1, k]
        elif x < xp[0]:
            for k in range(fp.shape[1]):
                out[q, k] = fp[0, k]
        else:
            if x < xp[j]:
                j = 0
            while j < n_p - 2 and xp[j + 1] <= x:
                j += 1
            h = xp[j + 1] - xp[j]
            for k in range(fp.shape[1]):
                slope = (fp[j + 1, k] - fp[j, k]) / h
                out[q, k] = slope * (x - xp[j]) + fp[j, k]


@njit(parallel=True, cache=True, fastmath=False)
def interp_batch(xq, xp, fp):
    """Batched np.interp: xq (G, Q) sorted per row, xp (G, P) non-decreasing, fp (G, P, n)."""
    n_g = xq.shape[0]
    out = np.empty((n_g, xq.shape[1], fp.shape[2]))
    for g in prange(n_g):
        _interp_row(xq[g], xp[g], fp[g], out[g])
    return out


@njit(cache=True, fastmath=False)
def _upsample_one(curve, n_out, out):
    """Insert segment midpoints, always into the (first) longest segment, until n_out points."""
    m = curve.shape[0]
    n = curve.shape[1]
    seg = np.empty(n_out - 1)
    for i in range(m):
        for k in range(n):
            out[i, k] = curve[i, k]
    for i in range(m - 1):
        seg[i] = np.sqrt(_sqdist(out, i, out, i + 1))
    count = m
    while count < n_out:
        best = 0
        for i in range(1, count - 1):
            if seg[i] > seg[best]:
                best = i
        for i in range(count, best + 1, -1):
            for k in range(n):
                out[i, k] = out[i - 1, k]
        for i in range(count - 1, best + 1, -1):
            seg[i] = seg[i - 1]
        for k in range(n):
            out[best + 1, k] = 0.5 * (out[best, k] + out[best + 2, k])
        seg[best] = np.sqrt(_sqdist(out, best, out, best + 1))
        seg[best + 1] = np.sqrt(_sqdist(out, best + 1, out, best + 2))
        count += 1


@njit(parallel=True, cache=True, fastmath=False)
def upsample_batch(bs, n_out):
    """Upsample every bs[g] (T_r, n) to n_out points by longest-segment midpoint insertion."""
    n_g = bs.shape[0]
    out = np.empty((n_g, n_out, bs.shape[2]))
    for g in prange(n_g):
        _upsample_one(bs[g], n_out, out[g])
    return out


@njit(cache=True, fastmath=False)
def _pcm_pair(c1, s1, c2, s2, max_offset, n_off, work):
    """Minimum over offsets of the PCM sum for curve c1 (cum. length s1) against c2 (s2).

    The same arithmetic as the plain loop over offsets, two ways cheaper: each
    segment's slopes are divided out once (the very operands np.interp divides),
    and an offset's sum stops once it reaches the best so far (its terms are never
    negative, so it cannot become the minimum). Offset 0, which wins for most
    reproductions, and the largest go first. The minimum is the plain loop's bit
    for bit.
    """
    t = c1.shape[0]
    n_p = s2.shape[0]
    n = c1.shape[1]
    slopes = np.empty((n_p - 1, n))
    for j in range(n_p - 1):
        h = s2[j + 1] - s2[j]
        for k in range(n):
            slopes[j, k] = (c2[j + 1, k] - c2[j, k]) / h if h != 0.0 else 0.0
    best = _INF
    for idx in range(n_off):
        # order: 0, the last, then 1, 2, ...
        o = 0 if idx == 0 else (n_off - 1 if idx == 1 else idx - 1)
        if o == n_off - 1:
            off = max_offset
        else:
            off = o * (max_offset / (n_off - 1)) if n_off > 1 else 0.0
        for i in range(t):
            work[i] = s1[i] + off
        # work (t,) -> interpolated points of c2, then distances to c1
        total = 0.0
        d_prev = 0.0
        j = 0
        for i in range(t):
            x = work[i]
            dist2 = 0.0
            if x >= s2[n_p - 1]:
                for k in range(n):
                    e = c1[i, k] - c2[n_p - 1, k]
                    dist2 += e * e
            elif x < s2[0]:
                for k in range(n):
                    e = c1[i, k] - c2[0, k]
                    dist2 += e * e
            else:
                while j < n_p - 2 and s2[j + 1] <= x:
                    j += 1
                for k in range(n):
                    e = c1[i, k] - (slopes[j, k] * (x - s2[j]) + c2[j, k])
                    dist2 += e * e
            d = np.sqrt(dist2)
            if i > 0:
                # weighted by the cumulative length, as similaritymeasures.pcm does
                total += 0.5 * (d_prev + d) * s1[i]
                if total >= best:
                    break
            d_prev = d
        if total < best:
            best = total
    return best


@njit(parallel=True, cache=True, fastmath=False)
def pcm_batch(e, se, le, cs, scs, lcs, n_offsets):
    """PCM of a normalised demo e (T, n) with cumulative length se (T,) and total le.

    cs (G, T_r, n) are the reproductions normalised with the demo's ranges,
    scs (G, T_r) their normalised cumulative lengths and lcs (G,) their totals.
    """
    n_g = cs.shape[0]
    out = np.empty(n_g)
    for g in prange(n_g):
        lc = lcs[g]
        if lc > le:
            c1 = cs[g]
            s1 = scs[g]
            c2 = e
            s2 = se
            max_off = lc - le
        else:
            c1 = e
            s1 = se
            c2 = cs[g]
            s2 = scs[g]
            max_off = le - lc
        n_off = 1 if max_off == 0.0 else n_offsets
        work = np.empty(c1.shape[0])
        out[g] = _pcm_pair(c1, s1, c2, s2, max_off, n_off, work)
    return out


@njit(cache=True, fastmath=False)
def _chord_farthest(p, i0, i1, clip):
    """Farthest sample strictly inside chord i0 .. i1 of p (T, n): (distance, index).

    Distance to the chord's line (``clip`` False) or segment (True), computed in
    the order the numpy reference did: u = ((p_i - a) . ab) / (ab . ab), then
    |p_i - (a + u ab)|; a zero-length chord measures |p_i - a|.  Ties: the
    earliest sample.
    """
    n = p.shape[1]
    denom = 0.0
    for c in range(n):
        e = p[i1, c] - p[i0, c]
        denom += e * e
    best = -1.0
    k_best = i0 + 1
    for i in range(i0 + 1, i1):
        s = 0.0
        if denom == 0.0:
            for c in range(n):
                e = p[i, c] - p[i0, c]
                s += e * e
        else:
            dot = 0.0
            for c in range(n):
                dot += (p[i, c] - p[i0, c]) * (p[i1, c] - p[i0, c])
            u = dot / denom
            if clip:
                u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
            for c in range(n):
                e = p[i, c] - (p[i0, c] + u * (p[i1, c] - p[i0, c]))
                s += e * e
        d = np.sqrt(s)
        if d > best:
            best = d
            k_best = i
    return best, k_best


@njit(cache=True, fastmath=False, inline='always')
def _before(d, k, heap_d, heap_k, j):
    """True when (distance d, sample k) is popped before heap entry j: larger d, then smaller k."""
    return d > heap_d[j] or (d == heap_d[j] and k < heap_k[j])


@njit(cache=True, fastmath=False)
def _heap_push(heap_d, heap_k, heap_lo, heap_hi, size, d, k, lo, hi):
    j = size
    while j > 0:
        parent = (j - 1) // 2
        if not _before(d, k, heap_d, heap_k, parent):
            break
        heap_d[j] = heap_d[parent]
        heap_k[j] = heap_k[parent]
        heap_lo[j] = heap_lo[parent]
        heap_hi[j] = heap_hi[parent]
        j = parent
    heap_d[j] = d
    heap_k[j] = k
    heap_lo[j] = lo
    heap_hi[j] = hi
    return size + 1


@njit(cache=True, fastmath=False)
def _heap_pop(heap_d, heap_k, heap_lo, heap_hi, size):
    """Remove the first entry (index 0); returns the new size."""
    size -= 1
    d = heap_d[size]
    k = heap_k[size]
    lo = heap_lo[size]
    hi = heap_hi[size]
    j = 0
    while True:
        child = 2 * j + 1
        if child >= size:
            break
        if child + 1 < size and not _before(heap_d[child], heap_k[child], heap_d, heap_k,
                                            child + 1):
            child += 1
        if _before(d, k, heap_d, heap_k, child):
            break
        heap_d[j] = heap_d[child]
        heap_k[j] = heap_k[child]
        heap_lo[j] = heap_lo[child]
        heap_hi[j] = heap_hi[child]
        j = child
    heap_d[j] = d
    heap_k[j] = k
    heap_lo[j] = lo
    heap_hi[j] = hi
    return size


@njit(cache=True, fastmath=False)
def douglas_peucker_mask(p, n_keep, clip):
    """(T,) bool: the samples of p (T, n) a greedy Douglas-Peucker reduction to n_keep keeps.

    Starting from both endpoints, the chord whose farthest inner sample is
    farthest (ties: the earliest sample) is split at that sample until n_keep
    samples are kept or no chord has an inner sample.  Every chord is scanned
    once, when it is created; a heap orders the open chords.
    """
    t = p.shape[0]
    keep = np.zeros(t, dtype=np.bool_)
    keep[0] = True
    keep[t - 1] = True
    n_kept = 2 if t > 1 else 1
    heap_d = np.empty(t)
    heap_k = np.empty(t, dtype=np.int64)
    heap_lo = np.empty(t, dtype=np.int64)
    heap_hi = np.empty(t, dtype=np.int64)
    size = 0
    if t - 1 >= 2:
        d, k = _chord_farthest(p, 0, t - 1, clip)
        size = _heap_push(heap_d, heap_k, heap_lo, heap_hi, size, d, k, 0, t - 1)
    while n_kept < n_keep and size > 0:
        k = heap_k[0]
        lo = heap_lo[0]
        hi = heap_hi[0]
        size = _heap_pop(heap_d, heap_k, heap_lo, heap_hi, size)
        keep[k] = True
        n_kept += 1
        if k - lo >= 2:
            d, j = _chord_farthest(p, lo, k, clip)
            size = _heap_push(heap_d, heap_k, heap_lo, heap_hi, size, d, j, lo, k)
        if hi - k >= 2:
            d, j = _chord_farthest(p, k, hi, clip)
            size = _heap_push(heap_d, heap_k, heap_lo, heap_hi, size, d, j, k, hi)
    return keep


@njit(cache=True, fastmath=False)
def affine_batch(base, w_s, d_s, w_e, d_e):
    """Reproductions (G, T_r, n) of a linear representation: base + w_s d_s[g]^T + w_e d_e[g]^T.

    base (T_r, n), w_s and w_e (T_r,), d_s and d_e (G, n) the endpoint shifts; a
    shift with no rows is left out.  Added in that order, each product rounded
    first (no fused multiply-add), as the numpy expression ``base + w_s * d_s``.
    Serial: it is memory-bound, and needs no launch lock.
    """
    has_s = d_s.shape[0] > 0
    has_e = d_e.shape[0] > 0
    n_g = d_s.shape[0] if has_s else d_e.shape[0]
    t_r, n = base.shape
    out = np.empty((n_g, t_r, n))
    for g in range(n_g):
        for t in range(t_r):
            for k in range(n):
                v = base[t, k]
                if has_s:
                    v = v + w_s[t] * d_s[g, k]
                if has_e:
                    v = v + w_e[t] * d_e[g, k]
                out[g, t, k] = v
    return out


@njit(cache=True, fastmath=False)
def blend_rows(curves, j, w, out):
    """out[i, g] = curves[g, j[i]] (1 - w[i]) + curves[g, j[i] + 1] w[i], into out (Q, G, n).

    curves (G, T_r, n); j (Q,) int64 in 0 .. T_r - 2; w (Q,) in [0, 1]; out C-contiguous
    (sample-major: one signature whatever the shape).  Each product rounded, then the
    sum, as the numpy expression.
    """
    for g in range(curves.shape[0]):
        for i in range(j.shape[0]):
            lo = j[i]
            a = 1.0 - w[i]
            b = w[i]
            for k in range(curves.shape[2]):
                out[i, g, k] = curves[g, lo, k] * a + curves[g, lo + 1, k] * b
