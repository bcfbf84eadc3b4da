# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Similarity metrics between a demonstration and its reproductions (SAMLfD, Sec. III-B).

Notation (as in :mod:`samlfd_ros.core`): the demonstration ``X`` is (T, n), a
reproduction ``Y`` is (T_r, n) and a batch of reproductions is (G, T_r, n);
n >= 1 and T, T_r >= 2.  Distances are Euclidean in the units of the curves.
All eleven metrics of Hertel & Ahmadzadeh (ICAR 2021) are dissimilarities:
0 for ``Y == X`` and growing as ``Y`` departs from ``X``.

Whose definition: the paper names its metrics but does not define them, so the
authors' code decides (brenhertel/SAMLfD and the helper module their later
papers share, with ``curvature_comparison``, ``swept_error_area``,
``sum_of_squared_error`` and ``curve_length``).  Every docstring below says
whose definition it implements.  The registry keys of the paper's eleven:
``area``, ``curvature``, ``curve-length``, ``dtw``, ``endpoint``, ``frechet``,
one of ``hausdorff`` / ``hausdorff-demo-to-repro`` / ``hausdorff-repro-to-demo``,
``pcm``, ``sea``, ``sse``, ``total-distance``.  Alternatives kept under their
own names: ``curvature-profile`` (a curvature-function comparison) and
``curve-length-measure`` (Andrade-Campos et al., as ``similaritymeasures``).

Point-to-point metrics (``sse``, ``total-distance``, ``sea``, ``curvature``) need sample i of
``Y`` to correspond to sample i of ``X``.  When T_r != T (a DMP may integrate
past the demo's duration), ``Y`` is first aligned to T samples by linear
interpolation in normalised index-time: demo sample i sits at u = i / (T - 1),
reproduction sample j at v = j / (T_r - 1), see :func:`resample_index_time`.
The other metrics handle T_r != T by their own definition.

Every metric has a plain per-pair function (the reference path, numpy/scipy)
and a batched one over G reproductions (vectorised numpy, or the numba kernels
in :mod:`samlfd_ros.core._kernels` for Fréchet, DTW, Hausdorff and PCM); tests
check that the two agree.  Call :func:`warmup` once at start-up to load or
compile the kernels (numba caches them on disk, so later processes start fast).
"""
from dataclasses import dataclass
import heapq
import threading
from typing import Callable, Dict, List, Optional, Union

import numpy as np
from scipy.spatial import cKDTree

from . import _kernels
from .errors import InvalidInputError
from .validation import as_float_array

__all__ = ['METRICS', 'Metric', 'available_metrics', 'evaluate', 'get_metric',
           'register_metric', 'resample_index_time', 'warmup']

# Offsets tried by PCM when the two curves differ in length (as similaritymeasures.pcm).
PCM_N_OFFSETS = 200
# Stand-in for a zero scale, as similaritymeasures does for the curve-length measure.
_TINY = 1e-15
# The workqueue threading layer of numba is not re-entrant; serialise kernel launches.
_KERNEL_LOCK = threading.Lock()
# Fréchet and DTW pairs left after the bounds holding fewer cost-matrix cells than this
# (pairs x T x T_r, a few milliseconds of work), or a single pair, run in the calling
# thread: waking numba's threads (which then spin for a while) costs more than it saves
# (bench/RESULTS.md, "Figures behind the design").
SERIAL_DP_CELLS = 2_000_000
# ... and their bounds (pairs x (T + T_r) coupling steps), the same way.
SERIAL_DP_STEPS = 1_000_000


# --------------------------------------------------------------------------- validation

def _check_demo(demo) -> np.ndarray:
    arr = as_float_array('demo', demo, shape=(None, None))
    if arr.shape[0] < 2 or arr.shape[1] < 1:
        raise InvalidInputError(
            f'demo has incorrect shape, expected (T, n) with T >= 2 and n >= 1 got {arr.shape}')
    return arr


def _check_repro(repro, n: int) -> np.ndarray:
    arr = as_float_array('repro', repro, shape=(None, n))
    if arr.shape[0] < 2:
        raise InvalidInputError(
            f'repro has incorrect shape, expected (T_r, {n}) with T_r >= 2 got {arr.shape}')
    return arr


def _check_repros(repros, n: int) -> np.ndarray:
    arr = as_float_array('repros', repros, shape=(None, None, n))
    if arr.shape[1] < 2:
        raise InvalidInputError(
            f'repros has incorrect shape, expected (G, T_r, {n}) with T_r >= 2 got {arr.shape}')
    return np.ascontiguousarray(arr)


# --------------------------------------------------------------------------- geometry helpers

def _sum_last(x: np.ndarray) -> np.ndarray:
    """np.sum(x, axis=-1), bit for bit, without numpy's slow reduction over a short axis.

    numpy adds fewer than 8 terms from left to right (its pairwise summation
    starts at 8), and so does this, one column at a time; 8 or more terms go to
    np.sum.  The result has the memory order np.sum's would (that of x), so a
    later sum over it adds in the same order too.  For the coordinates of n-D
    points (..., n) this is about 10x faster.
    """
    n = x.shape[-1]
    if n == 0 or n >= 8:
        return np.sum(x, axis=-1)
    out = x[..., 0].copy(order='K')
    for k in range(1, n):
        out += x[..., k]
    return out


def resample_index_time(curve: np.ndarray, n_samples: int) -> np.ndarray:
    """Linearly resample ``curve`` (..., T_r, n) to (..., n_samples, n) in normalised index-time.

    Output sample i is the curve at v = i / (n_samples - 1), input sample j
    sitting at v = j / (T_r - 1).  Returns ``curve`` itself when T_r == n_samples.
    """
    t_r = curve.shape[-2]
    if t_r == n_samples:
        return curve
    pos = np.linspace(0.0, t_r - 1.0, n_samples)
    j = np.minimum(np.floor(pos).astype(np.intp), t_r - 2)
    w = (pos - j)[:, None]
    if curve.ndim != 3:
        return curve[..., j, :] * (1.0 - w) + curve[..., j + 1, :] * w
    # a batch: the same blend compiled, into the memory order numpy's gather gives
    # (sample-major), so that every later reduction adds in the same order
    n_g, _, n = curve.shape
    out = np.empty((n_samples, n_g, n))
    _kernels.blend_rows(np.ascontiguousarray(curve), j.astype(np.int64), w[:, 0], out)
    return out.transpose(1, 0, 2)


def _wedge(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Components u_a v_b - u_b v_a (a < b) of the bivector u ^ v; (..., n) -> (..., n(n-1)/2).

    In 2-D the single component is the scalar cross product u x v.
    """
    n = u.shape[-1]
    a, b = np.triu_indices(n, k=1)
    return u[..., a] * v[..., b] - u[..., b] * v[..., a]


def _wedge_norm(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """|u ^ v| = sqrt(|u|^2 |v|^2 - (u.v)^2), twice the area of the triangle spanned by u, v.

    Evaluated through the components (Lagrange's identity) for n <= 8, which
    avoids the cancellation of the Gram form for nearly parallel vectors.
    """
    n = u.shape[-1]
    if n <= 8:
        return np.sqrt(_sum_last(_wedge(u, v) ** 2))
    uu = np.einsum('...k,...k->...', u, u)
    vv = np.einsum('...k,...k->...', v, v)
    uv = np.einsum('...k,...k->...', u, v)
    return np.sqrt(np.maximum(uu * vv - uv * uv, 0.0))


def _segment_lengths(curve: np.ndarray) -> np.ndarray:
    """Euclidean lengths of the T - 1 segments of a polyline (..., T, n) -> (..., T - 1)."""
    return np.sqrt(_sum_last(np.diff(curve, axis=-2) ** 2))


def _cumulative_length(curve: np.ndarray) -> np.ndarray:
    """Arc length at every sample, starting at 0: (..., T, n) -> (..., T)."""
    seg = _segment_lengths(curve)
    out = np.zeros(curve.shape[:-1])
    np.cumsum(seg, axis=-1, out=out[..., 1:])
    return out


def _interp_curves(xq: np.ndarray, xp: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """np.interp per row and column: xq (G, Q) sorted, xp (G, P), fp (G, P, n) -> (G, Q, n)."""
    with _KERNEL_LOCK:
        return _kernels.interp_batch(np.ascontiguousarray(xq), np.ascontiguousarray(xp),
                                     np.ascontiguousarray(fp))


# --------------------------------------------------------------------------- point-to-point

def sse(demo: np.ndarray, repro: np.ndarray) -> float:
    """Sum of squared errors (the authors' ``sum_of_squared_error``): sum_i |X_i - Y_i|^2.

    Y is index-time aligned to T samples first.
    """
    y = resample_index_time(repro, demo.shape[0])
    return float(np.sum((y - demo) ** 2))


def _sse_batch(demo, repros):
    y = resample_index_time(repros, demo.shape[0])
    return np.sum((y - demo) ** 2, axis=(1, 2))


def total_distance(demo: np.ndarray, repro: np.ndarray) -> float:
    """Total distance: sum_i |X_i - Y_i| after index-time alignment of Y to T samples.

    The paper's "total distance" is not in the authors' published code; this is
    the plain sum of pointwise Euclidean distances (SSE without the square).
    """
    y = resample_index_time(repro, demo.shape[0])
    return float(np.sum(np.linalg.norm(y - demo, axis=1)))


def _total_distance_batch(demo, repros):
    y = resample_index_time(repros, demo.shape[0])
    return np.sum(np.sqrt(_sum_last((y - demo) ** 2)), axis=-1)


def _sea_values(demo, y):
    # quadrilateral X_i, X_i+1, Y_i+1, Y_i split along the diagonal X_i - Y_i+1
    x0 = demo[:-1]
    to_x1 = demo[1:] - x0
    to_y1 = y[..., 1:, :] - x0
    to_y0 = y[..., :-1, :] - x0
    return 0.5 * np.sum(_wedge_norm(to_x1, to_y1) + _wedge_norm(to_y1, to_y0), axis=-1)


def sea(demo: np.ndarray, repro: np.ndarray) -> float:
    """Swept error area (the authors' ``swept_error_area``): mean area swept per sample.

    The area swept by the error vector X_i -> Y_i from i = 0 to T - 1, divided by
    T, as the authors' code does.  Y is index-time aligned to T samples.  Each
    step contributes the quadrilateral X_i, X_i+1, Y_i+1, Y_i as the two
    triangles (X_i, X_i+1, Y_i+1) and (X_i, Y_i+1, Y_i) (the authors' split; they
    use Heron's formula); a triangle spanned by edge vectors a, b has area
    0.5 |a ^ b| = 0.5 sqrt(|a|^2 |b|^2 - (a.b)^2) in any dimension (so the area is
    0 for n = 1, where every triangle is flat).
    """
    return float(_sea_values(demo, resample_index_time(repro, demo.shape[0]))) / demo.shape[0]


def _sea_batch(demo, repros):
    return _sea_values(demo, resample_index_time(repros, demo.shape[0])) / demo.shape[0]


def endpoint(demo: np.ndarray, repro: np.ndarray) -> float:
    """Endpoint convergence: |X_{T-1} - Y_{T_r-1}|, how far the reproduction ends from the goal.

    Not in the authors' published code; the distance between the final points.
    For a start-point grid every representation that meets the goal exactly
    scores 0 everywhere: the metric is then degenerate (see framework.normalise).
    """
    return float(np.linalg.norm(repro[-1] - demo[-1]))


def _endpoint_batch(demo, repros):
    return np.linalg.norm(repros[:, -1, :] - demo[-1], axis=-1)


# --------------------------------------------------------------------------- area

def _upsample_midpoints(curve: np.ndarray, n_out: int) -> np.ndarray:
    """Grow a polyline (m, n) to n_out points by splitting its longest segment at the midpoint.

    Repeated n_out - m times, ties to the first segment; the shape is unchanged
    (the inserted points lie on the polyline).  This is the resampling of
    Jekel et al. (2018) used by ``similaritymeasures.area_between_two_curves``.
    """
    m = curve.shape[0]
    if n_out <= m:
        return curve
    # heap of (-length, position key); keys keep the left-to-right segment order,
    # a split segment's halves getting key + (0,) and key + (1,)
    seg = _segment_lengths(curve)
    heap = [(-float(seg[i]), (i,), curve[i], curve[i + 1]) for i in range(m - 1)]
    heapq.heapify(heap)
    for _ in range(n_out - m):
        _, key, p, q = heapq.heappop(heap)
        mid = 0.5 * (p + q)
        heapq.heappush(heap, (-float(np.linalg.norm(mid - p)), key + (0,), p, mid))
        heapq.heappush(heap, (-float(np.linalg.norm(q - mid)), key + (1,), mid, q))
    segments = sorted(heap, key=lambda item: item[1])
    return np.vstack([s[2] for s in segments] + [curve[-1]])


def _is_simple(p0, p1, p2, p3, ref):
    """Jekel's test that the quadrilateral p0 p1 p2 p3 does not self-intersect.

    The 2-D cross products at the four vertices are replaced by the signs of
    the vertex bivectors projected on the reference bivector ``ref`` (in 2-D:
    exactly the signs of the cross products, up to a common flip).  Simple when
    at least three of the four signs agree (zeros count for both).
    """
    e0, e1, e2, e3 = p1 - p0, p2 - p1, p3 - p2, p0 - p3
    signs = np.stack([np.sign(_sum_last(_wedge(e0, e1) * ref)),
                      np.sign(_sum_last(_wedge(e1, e2) * ref)),
                      np.sign(_sum_last(_wedge(e2, e3) * ref)),
                      np.sign(_sum_last(_wedge(e3, e0) * ref))])
    n_pos = np.sum(signs > 0, axis=0)
    n_neg = np.sum(signs < 0, axis=0)
    agree = np.where(n_pos < n_neg, np.sum(signs <= 0, axis=0), np.sum(signs >= 0, axis=0))
    return agree > 2


def _quad_area_sum(exp_curve: np.ndarray, num_curve: np.ndarray) -> np.ndarray:
    """Sum over i of the area of quadrilateral exp_{i-1}, exp_i, num_i, num_{i-1}; (..., T, n)."""
    a = exp_curve[..., :-1, :]
    b = exp_curve[..., 1:, :]
    c = num_curve[..., 1:, :]
    d = num_curve[..., :-1, :]
    a, b, c, d = np.broadcast_arrays(a, b, c, d)
    # vector area of a polygon p0 p1 p2 p3 is 0.5 (p2 - p0) ^ (p3 - p1)
    s_abcd = _wedge(c - a, d - b)
    s_bacd = _wedge(c - b, d - a)
    s_acbd = _wedge(b - a, d - c)
    cands = np.stack([s_abcd, s_bacd, s_acbd])
    norms = np.sqrt(_sum_last(cands ** 2))
    ref = np.take_along_axis(cands, np.argmax(norms, axis=0)[None, ..., None], axis=0)[0]
    simple_abcd = _is_simple(a, b, c, d, ref)
    simple_bacd = _is_simple(b, a, c, d, ref)
    area = np.where(simple_abcd, norms[0], np.where(simple_bacd, norms[1], norms[2]))
    return 0.5 * np.sum(area, axis=-1)


def area(demo: np.ndarray, repro: np.ndarray) -> float:
    """Area between the two curves (Jekel, Venter, Venter, Stander & Haftka 2018), in n-D.

    The authors call ``similaritymeasures.area_between_two_curves``; this is its
    definition, generalised to n dimensions.

    The shorter curve is upsampled to the longer one's number of points by
    midpoint insertion into its longest segment (``_upsample_midpoints``);
    then the area is the sum over i of the quadrilaterals
    exp_{i-1}, exp_i, num_i, num_{i-1} (exp: the longer curve, the demo on a
    tie).  A quadrilateral that self-intersects is reordered (swap the first
    two vertices, else the middle two) as in ``similaritymeasures``.
    n-D generalisation: a quadrilateral's area is the norm of its vector area
    0.5 |(p2 - p0) ^ (p3 - p1)| (the shoelace formula in 2-D; for a non-planar
    quadrilateral the area of its projection on the best plane), and the
    self-intersection test uses the vertex bivectors' signs relative to the
    largest of the candidate orderings' vector areas.  In 2-D this equals
    ``similaritymeasures.area_between_two_curves`` (tests pin it); for n = 1
    every quadrilateral is flat and the area is 0.
    """
    if demo.shape[0] >= repro.shape[0]:
        exp_curve, num_curve = demo, _upsample_midpoints(repro, demo.shape[0])
    else:
        exp_curve, num_curve = repro, _upsample_midpoints(demo, repro.shape[0])
    return float(_quad_area_sum(exp_curve, num_curve))


def _area_batch(demo, repros):
    t, t_r = demo.shape[0], repros.shape[1]
    if t == t_r:
        return _quad_area_sum(demo[None], repros)
    if t_r > t:
        return _quad_area_sum(repros, _upsample_midpoints(demo, t_r)[None])
    with _KERNEL_LOCK:
        num = _kernels.upsample_batch(repros, t)
    return _quad_area_sum(demo[None], num)


# --------------------------------------------------------------------------- curve length

def _length_scaled(curve: np.ndarray) -> np.ndarray:
    """Cumulative arc length with every axis divided by the curve's own max |coordinate|."""
    scale = np.max(np.abs(curve), axis=-2, keepdims=True)
    scale = np.where(scale == 0.0, _TINY, scale)
    return _cumulative_length(curve / scale)


def _curve_length_terms(demo, interp):
    mean = np.abs(np.mean(demo, axis=0))
    mean = np.where(mean == 0.0, _TINY, mean)
    return np.sqrt(np.sum(np.log1p(np.abs(interp - demo) / mean) ** 2, axis=(-2, -1)))


def _length_factor(le_total, lc_total):
    return lc_total / le_total if le_total > 0.0 else np.zeros_like(lc_total)


def path_length(curve: np.ndarray) -> np.ndarray:
    """Length of the polyline(s) (..., T, n) -> (...): the sum of the segment lengths."""
    return np.sum(_segment_lengths(curve), axis=-1)


def curve_length(demo: np.ndarray, repro: np.ndarray) -> float:
    """Curve length (the authors'): |length(X) - length(Y)|, the difference of path lengths.

    The authors' ``curve_length(traj)`` sums the segment lengths; the metric
    compares the two sums.  For the Andrade-Campos curve-length measure of
    ``similaritymeasures`` see :func:`curve_length_measure`.
    """
    return float(abs(path_length(demo) - path_length(repro)))


def _curve_length_batch(demo, repros):
    return np.abs(path_length(demo) - path_length(repros))


def curve_length_measure(demo: np.ndarray, repro: np.ndarray) -> float:
    """Curve-length measure (Andrade-Campos, de-Carvalho & Valente 2012, OF2 form), in n-D.

    ``similaritymeasures.curve_length_measure``'s definition (not the authors'
    curve length, which is :func:`curve_length`).

    Arc lengths s_X, s_Y are measured with each axis divided by that curve's
    max |coordinate| (0 replaced by 1e-15).  Demo sample i is matched with the
    point of Y at arc length s_X,i * L_Y / L_X (linear interpolation), and
    r = sqrt(sum_i sum_k log(1 + |Y_ik - X_ik| / |mean_k X|)^2).
    n-D: the sums run over all n axes.  It equals
    ``similaritymeasures.curve_length_measure`` in 2-D whenever the demo's
    per-axis means are positive; the mean is taken in absolute value (the
    reference divides by the signed mean, whose log is undefined once an error
    exceeds a negative mean) and 0 is replaced by 1e-15.  A stationary demo
    (L_X = 0) is matched with the reproduction's first point.
    """
    s_x = _length_scaled(demo)
    s_y = _length_scaled(repro)
    query = s_x * _length_factor(s_x[-1], s_y[-1])
    interp = np.column_stack([np.interp(query, s_y, repro[:, k])
                              for k in range(repro.shape[1])])
    return float(_curve_length_terms(demo, interp))


def _curve_length_measure_batch(demo, repros):
    s_x = _length_scaled(demo)
    s_y = _length_scaled(repros)
    query = s_x[None, :] * _length_factor(s_x[-1], s_y[:, -1])[:, None]
    return _curve_length_terms(demo, _interp_curves(query, s_y, repros))


# --------------------------------------------------------------------------- PCM

def _pcm_normalise(demo, curve):
    low = np.min(demo, axis=0)
    span = np.max(demo, axis=0) - low
    span = np.where(span == 0.0, 1.0, span)
    return (curve - low) / span


def _pcm_lengths(curve):
    cum = _cumulative_length(curve)
    total = cum[..., -1]
    safe = np.where(total > 0.0, total, 1.0)
    return cum / np.asarray(safe)[..., None], total


def pcm(demo: np.ndarray, repro: np.ndarray) -> float:
    """Partial curve mapping (Witowski & Stander 2012) as in ``similaritymeasures.pcm``, n-D.

    The authors call ``similaritymeasures.pcm``; this is its definition.

    Both curves are scaled per axis to the demo's bounding box ([0, 1] on each
    axis; an axis on which the demo is constant is left unscaled).  Let a be
    the longer curve (length L_a, the demo on a tie) and b the other, each with
    arc length normalised to [0, 1].  For each of 200 offsets o in
    [0, L_a - L_b] (just o = 0 when the lengths are equal), b is interpolated
    at a's normalised arc lengths s_i + o and
    PCM(o) = sum_i 0.5 (d_i-1 + d_i) s_i with d_i = |a_i - b(s_i + o)|.
    The result is min_o PCM(o).  n-D: Euclidean distances and lengths in n
    dimensions.  Like the reference (``norm_seg_length=False``), the terms are
    weighted by the cumulative arc length s_i, not by the segment length;
    kept so that scores match the package used by the paper.
    """
    e = _pcm_normalise(demo, demo)
    c = _pcm_normalise(demo, repro)
    s_e, l_e = _pcm_lengths(e)
    s_c, l_c = _pcm_lengths(c)
    if l_c > l_e:
        e, c, s_e, s_c, l_e, l_c = c, e, s_c, s_e, l_c, l_e
    max_offset = l_e - l_c
    offsets = np.zeros(1) if max_offset == 0.0 else np.linspace(0.0, max_offset, PCM_N_OFFSETS)
    query = s_e[None, :] + offsets[:, None]
    b_at = np.stack([np.interp(query, s_c, c[:, k]) for k in range(c.shape[1])], axis=-1)
    d = np.linalg.norm(b_at - e, axis=-1)
    values = np.sum(0.5 * (d[:, :-1] + d[:, 1:]) * s_e[1:], axis=1)
    return float(np.min(values))


def _pcm_batch(demo, repros):
    e = _pcm_normalise(demo, demo)
    c = np.ascontiguousarray(_pcm_normalise(demo, repros))
    s_e, l_e = _pcm_lengths(e)
    s_c, l_c = _pcm_lengths(c)
    with _KERNEL_LOCK:
        return _kernels.pcm_batch(np.ascontiguousarray(e), s_e, float(l_e), c,
                                  np.ascontiguousarray(s_c), l_c, PCM_N_OFFSETS)


# --------------------------------------------------------------------------- curvature

def _arc_resample(curves: np.ndarray, n_samples: int, batched: bool):
    """Resample curves (G, T, n) at n_samples points uniform in arc length; also their lengths.

    ``batched`` selects the compiled interpolation; otherwise np.interp per
    curve and axis (the reference path).
    """
    cum = _cumulative_length(curves)
    total = cum[:, -1]
    safe = np.where(total > 0.0, total, 1.0)
    s_norm = cum / safe[:, None]
    u = np.linspace(0.0, 1.0, n_samples)
    if batched:
        resampled = _interp_curves(np.broadcast_to(u, (curves.shape[0], n_samples)),
                                   s_norm, curves)
    else:
        resampled = np.stack([
            np.column_stack([np.interp(u, s_g, c_g[:, k]) for k in range(c_g.shape[1])])
            for s_g, c_g in zip(s_norm, curves)])
    return resampled, total


def _curvature_profile(resampled: np.ndarray, total: np.ndarray) -> np.ndarray:
    """Discrete curvature of curves (G, M, n) sampled uniformly in arc length: (G, M).

    kappa = |x' ^ x''| / |x'|^3 with derivatives by central differences
    (np.gradient) in arc length; zero for a curve of zero length.
    """
    n_samples = resampled.shape[1]
    safe = np.where(total > 0.0, total, 1.0)
    h = (safe / (n_samples - 1))[:, None, None]
    d1 = np.gradient(resampled, axis=1) / h
    d2 = np.gradient(d1, axis=1) / h
    speed = np.sqrt(_sum_last(d1 ** 2))
    kappa = _wedge_norm(d1, d2) / np.where(speed > 0.0, speed, 1.0) ** 3
    return np.where((total > 0.0)[:, None], kappa, 0.0)


def laplacian_coordinates(curve: np.ndarray) -> np.ndarray:
    """Return the authors' curvature coordinates 2 L X of curves (..., T, n) (L: LTE's).

    Row i: 2 x_i - x_i-1 - x_i+1, and 2 (x_0 - x_1), 2 (x_T-1 - x_T-2) at the ends
    (the matrix of their ``curvature_comparison``: LTE's L without its 1/2).
    """
    out = np.empty_like(curve)
    out[..., 1:-1, :] = 2.0 * curve[..., 1:-1, :] - curve[..., :-2, :] - curve[..., 2:, :]
    out[..., 0, :] = 2.0 * (curve[..., 0, :] - curve[..., 1, :])
    out[..., -1, :] = 2.0 * (curve[..., -1, :] - curve[..., -2, :])
    return out


def curvature(demo: np.ndarray, repro: np.ndarray) -> float:
    """Curvature comparison (the authors' ``curvature_comparison``): sum |2L X - 2L Y|.

    The sum over samples and coordinates of the absolute differences of the
    two curves' Laplacian coordinates, with LTE's uniform graph Laplacian L
    taken twice (:func:`laplacian_coordinates`), as the authors' code computes
    it: an L1 distance per sample (their code; a Euclidean distance per sample
    would differ only in how the coordinates combine) and a factor 2 that no
    normalised result sees.  Y is index-time aligned to T samples first.  It
    compares local shape (second differences), not position: a translated copy
    scores 0.
    """
    y = resample_index_time(repro, demo.shape[0])
    return float(np.sum(np.abs(laplacian_coordinates(demo - y))))


def _curvature_batch(demo, repros):
    y = resample_index_time(repros, demo.shape[0])
    return np.sum(np.abs(laplacian_coordinates(demo[None] - y)), axis=(1, 2))


def curvature_profile(demo: np.ndarray, repro: np.ndarray) -> float:
    """Curvature-profile comparison: mean |kappa_X(s) - kappa_Y(s)| over normalised arc length.

    Ours, an alternative to the authors' :func:`curvature`.  Both curves are resampled at T
    points uniform in their own arc length (s = 0 .. 1, which removes the
    timing and any rest at the ends) and the discrete curvature
    kappa = |x' ^ x''| / |x'|^3 (n-D through the Gram determinant,
    |x' ^ x''|^2 = |x'|^2 |x''|^2 - (x'.x'')^2) is compared point by point.
    Units 1 / length.  Zero-length curves have curvature 0; for n = 1 every
    curve is straight and the metric is 0.
    """
    n_samples = demo.shape[0]
    kx = _curvature_profile(*_arc_resample(demo[None], n_samples, batched=False))[0]
    ky = _curvature_profile(*_arc_resample(repro[None], n_samples, batched=False))[0]
    return float(np.mean(np.abs(kx - ky)))


def _curvature_profile_batch(demo, repros):
    n_samples = demo.shape[0]
    kx = _curvature_profile(*_arc_resample(demo[None], n_samples, batched=False))[0]
    ky = _curvature_profile(*_arc_resample(repros, n_samples, batched=True))
    return np.mean(np.abs(ky - kx), axis=1)


# --------------------------------------------------------------------------- DP metrics

def _antidiagonal_dp(cost: np.ndarray, combine_max: bool) -> float:
    """Fill the Fréchet (max) or DTW (sum) programme over a cost matrix by anti-diagonals.

    cost (T, T_r).  D[i, j] = max(min(D[i-1, j], D[i, j-1], D[i-1, j-1]), C[i, j])
    for Fréchet, C[i, j] + min(...) for DTW; D[0, 0] = C[0, 0].
    """
    t, m = cost.shape
    padded = np.full((t + 1, m + 1), np.inf)
    padded[0, 0] = 0.0
    for diag in range(t + m - 1):
        i = np.arange(max(0, diag - m + 1), min(t - 1, diag) + 1)
        j = diag - i
        best = np.minimum(np.minimum(padded[i, j + 1], padded[i + 1, j]), padded[i, j])
        c = cost[i, j]
        padded[i + 1, j + 1] = np.maximum(best, c) if combine_max else c + best
    return float(padded[t, m])


def _cost_matrix(demo, repro):
    diff = demo[:, None, :] - repro[None, :, :]
    return np.sqrt(np.sum(diff ** 2, axis=-1))


def frechet(demo: np.ndarray, repro: np.ndarray) -> float:
    """Discrete Fréchet distance (Eiter & Mannila 1994): the coupling distance of the polylines.

    min over monotone couplings of the max Euclidean distance between coupled
    samples; equals ``similaritymeasures.frechet_dist``.  O(T T_r).
    """
    return _antidiagonal_dp(_cost_matrix(demo, repro), combine_max=True)


def _dp_batch(demo, repros, use_max):
    """Fréchet (use_max) or DTW of demo to every repro: bounds first, then the programmes.

    The bounds settle most Fréchet pairs of a moved endpoint; the pairs left are
    shared among numba's threads only when they hold enough cells.
    """
    a = np.ascontiguousarray(demo)
    out = np.empty(repros.shape[0])
    if repros.shape[0] * (demo.shape[0] + repros.shape[1]) < SERIAL_DP_STEPS:
        pairs, bounds = _kernels.dp_bounds(a, repros, use_max, out)
    else:
        with _KERNEL_LOCK:
            pairs, bounds = _kernels.dp_bounds_parallel(a, repros, use_max, out)
    if len(pairs) < 2 or len(pairs) * demo.shape[0] * repros.shape[1] < SERIAL_DP_CELLS:
        _kernels.dp_banded(a, repros, pairs, bounds, use_max, out)
    else:
        with _KERNEL_LOCK:
            _kernels.dp_banded_parallel(a, repros, pairs, bounds, use_max, out)
    return out


def _frechet_batch(demo, repros):
    return _dp_batch(demo, repros, True)


def dtw(demo: np.ndarray, repro: np.ndarray) -> float:
    """Dynamic time warping distance (Senin 2008): min over warping paths of sum |X_i - Y_j|.

    Euclidean local cost, steps (1, 0), (0, 1), (1, 1); equals
    ``similaritymeasures.dtw(demo, repro)[0]``.  O(T T_r).
    """
    return _antidiagonal_dp(_cost_matrix(demo, repro), combine_max=False)


def _dtw_batch(demo, repros):
    return _dp_batch(demo, repros, False)


def hausdorff_demo_to_repro(demo: np.ndarray, repro: np.ndarray) -> float:
    """Directed Hausdorff distance from the demonstration to the reproduction.

    max_i min_j |X_i - Y_j|: how far the demonstration strays from the
    reproduction.  ``scipy.spatial.distance.directed_hausdorff(demo, repro)[0]``,
    the authors' ``my_hd(org_traj, repro)`` of their surface comparison
    (``scripts/mlfd_surfaces.py``).
    """
    dist, _ = cKDTree(repro).query(demo, k=1)
    return float(np.max(dist))


def hausdorff_repro_to_demo(demo: np.ndarray, repro: np.ndarray) -> float:
    """Directed Hausdorff distance from the reproduction to the demonstration.

    max_j min_i |Y_j - X_i|: how far the reproduction strays from the
    demonstration; ``directed_hausdorff(repro, demo)[0]``.
    """
    dist, _ = cKDTree(demo).query(repro, k=1)
    return float(np.max(dist))


def hausdorff(demo: np.ndarray, repro: np.ndarray) -> float:
    """Symmetric Hausdorff distance: the larger of the two directed distances.

    The textbook Hausdorff distance, and the authors' in their first similarity
    maps (``similarity_mapping.py`` in brenhertel/SAMLfD's history:
    max(directed_hausdorff(X, Y), directed_hausdorff(Y, X))).
    """
    return max(hausdorff_demo_to_repro(demo, repro), hausdorff_repro_to_demo(demo, repro))


def _visit_order(n_points: int) -> np.ndarray:
    # fixed pseudo-random visiting order: the running maximum grows early, so scans stop early
    return np.random.default_rng(n_points).permutation(n_points).astype(np.int64)


def _hausdorff_batch_impl(demo, repros, mode):
    with _KERNEL_LOCK:
        return _kernels.hausdorff_batch(np.ascontiguousarray(demo), repros,
                                        _visit_order(demo.shape[0]),
                                        _visit_order(repros.shape[1]), mode)


def _hausdorff_batch(demo, repros):
    return _hausdorff_batch_impl(demo, repros, 2)


def _hausdorff_demo_to_repro_batch(demo, repros):
    return _hausdorff_batch_impl(demo, repros, 0)


def _hausdorff_repro_to_demo_batch(demo, repros):
    return _hausdorff_batch_impl(demo, repros, 1)


# --------------------------------------------------------------------------- registry

PairwiseFn = Callable[[np.ndarray, np.ndarray], float]
BatchFn = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Metric:
    """A named similarity metric: a per-pair function and, optionally, a batched one.

    ``pairwise(demo (T, n), repro (T_r, n)) -> float`` and
    ``batch(demo (T, n), repros (G, T_r, n)) -> (G,)`` receive validated,
    finite float64 arrays.  ``dissimilarity`` is True when smaller means more
    similar (all of the paper's metrics).
    """

    name: str
    dissimilarity: bool
    pairwise: PairwiseFn
    batch: Optional[BatchFn] = None
    description: str = ''

    def __call__(self, demo, repro) -> float:
        """Score one reproduction (T_r, n) against the demo (T, n)."""
        x = _check_demo(demo)
        y = _check_repro(repro, x.shape[1])
        return float(self.pairwise(x, y))

    def evaluate(self, demo, repros) -> np.ndarray:
        """Score a batch of reproductions (G, T_r, n) against the demo (T, n); returns (G,)."""
        x = _check_demo(demo)
        ys = _check_repros(repros, x.shape[1])
        n_g = ys.shape[0]
        if n_g == 0:
            return np.zeros(0)
        if self.batch is not None:
            out = np.asarray(self.batch(x, ys), dtype=float)
        else:
            out = np.array([float(self.pairwise(x, y)) for y in ys])
        if out.shape != (n_g,):
            raise InvalidInputError(
                f'metric {self.name!r} returned shape {out.shape}, expected ({n_g},)')
        return out


METRICS: Dict[str, Metric] = {}


def register_metric(name: str, pairwise: PairwiseFn, dissimilarity: bool = True,
                    batch: Optional[BatchFn] = None, description: str = '',
                    overwrite: bool = False) -> Metric:
    """Add a metric to :data:`METRICS` under ``name`` and return it.

    Raises :class:`InvalidInputError` for an empty name, a non-callable
    function, or a name already taken (unless ``overwrite``).
    """
    if not isinstance(name, str) or not name:
        raise InvalidInputError(f'name must be a non-empty string, got {name!r}')
    if not callable(pairwise):
        raise InvalidInputError(f'pairwise must be callable, got {type(pairwise).__name__}')
    if batch is not None and not callable(batch):
        raise InvalidInputError(f'batch must be callable or None, got {type(batch).__name__}')
    if name in METRICS and not overwrite:
        raise InvalidInputError(
            f'metric {name!r} is already registered; pass overwrite=True to replace it')
    metric = Metric(name=name, dissimilarity=bool(dissimilarity), pairwise=pairwise,
                    batch=batch, description=description)
    METRICS[name] = metric
    return metric


# Names that were ambiguous and are gone, with what to write instead.
RENAMED = {'hausdorff-directed': 'hausdorff-demo-to-repro'}


def get_metric(name: str) -> Metric:
    """Return the registered metric ``name``; unknown names raise listing the valid ones."""
    try:
        return METRICS[name]
    except (KeyError, TypeError):
        hint = (f' ({name!r} was renamed {RENAMED[name]!r}: it measured the demonstration '
                'to the reproduction)') if isinstance(name, str) and name in RENAMED else ''
        raise InvalidInputError(
            f'unknown metric {name!r}{hint}; valid metrics: {available_metrics()}') from None


def available_metrics() -> List[str]:
    """Sorted names of the registered metrics."""
    return sorted(METRICS)


def evaluate(name_or_metric: Union[str, Metric], demo, repros) -> np.ndarray:
    """Score reproductions (G, T_r, n) against the demo (T, n) with a metric or its name: (G,)."""
    metric = name_or_metric if isinstance(name_or_metric, Metric) else get_metric(name_or_metric)
    return metric.evaluate(demo, repros)


def warmup() -> None:
    """Load (or, on the first run, compile) every kernel of ``_kernels`` on tiny inputs.

    Each with a writable demonstration and a read-only one (a Demonstration's arrays are
    read-only, and numba compiles a kernel once per such flag), so that no kernel
    compiles later, inside a request.
    """
    demo = np.column_stack([np.linspace(0.0, 1.0, 5), np.linspace(0.0, 2.0, 5) ** 2])
    frozen = demo.copy()
    frozen.setflags(write=False)
    for d in (demo, frozen):
        _warm_kernels(d)


def _warm_kernels(demo: np.ndarray) -> None:
    repros = np.stack([demo + 0.1, demo[::-1].copy()])
    shorter = np.ascontiguousarray(repros[:, :4])
    for name in ('frechet', 'dtw', 'hausdorff', 'hausdorff-demo-to-repro',
                 'hausdorff-repro-to-demo', 'pcm', 'curve-length-measure', 'curvature-profile'):
        METRICS[name].evaluate(demo, repros)
    METRICS['area'].evaluate(demo, shorter)
    out = np.empty(len(repros))
    for use_max in (True, False):
        pairs, bounds = _kernels.dp_bounds(demo, repros, use_max, out)
        _kernels.dp_banded(demo, repros, pairs, bounds, use_max, out)
        _kernels.dp_banded_parallel(demo, repros, pairs, bounds, use_max, out)
        _kernels.dp_bounds_parallel(demo, repros, use_max, out)
    for clip in (False, True):  # Douglas-Peucker resampling (demonstration.resample)
        _kernels.douglas_peucker_mask(demo, 3, clip)
    resample_index_time(repros, 4)
    shift = np.ones((2, demo.shape[1]))  # linear representations' reproduce_batch
    none = np.empty((0, demo.shape[1]))
    w = np.ones(demo.shape[0])
    for d_s, d_e in ((shift, none), (none, shift), (shift, shift)):
        _kernels.affine_batch(demo, w, d_s, w, d_e)


_BUILTIN = [
    ('area', area, _area_batch, 'area between the curves (Jekel et al. 2018)'),
    ('curvature', curvature, _curvature_batch,
     "the authors' curvature comparison: sum |2L X - 2L Y| (Laplacian coordinates)"),
    ('curvature-profile', curvature_profile, _curvature_profile_batch,
     'mean |curvature difference| along normalised arc length'),
    ('curve-length', curve_length, _curve_length_batch,
     "the authors' curve length: |length(X) - length(Y)|"),
    ('curve-length-measure', curve_length_measure, _curve_length_measure_batch,
     'curve-length measure (Andrade-Campos et al. 2012, as similaritymeasures)'),
    ('dtw', dtw, _dtw_batch, 'dynamic time warping, Euclidean cost'),
    ('endpoint', endpoint, _endpoint_batch, 'distance between the final points'),
    ('frechet', frechet, _frechet_batch, 'discrete Frechet distance (Eiter & Mannila 1994)'),
    ('hausdorff', hausdorff, _hausdorff_batch, 'symmetric Hausdorff distance'),
    ('hausdorff-demo-to-repro', hausdorff_demo_to_repro, _hausdorff_demo_to_repro_batch,
     'directed Hausdorff distance from the demonstration to the reproduction'),
    ('hausdorff-repro-to-demo', hausdorff_repro_to_demo, _hausdorff_repro_to_demo_batch,
     'directed Hausdorff distance from the reproduction to the demonstration'),
    ('pcm', pcm, _pcm_batch, 'partial curve mapping (Witowski & Stander 2012)'),
    ('sea', sea, _sea_batch, "swept error area per sample (the authors')"),
    ('sse', sse, _sse_batch, 'sum of squared errors'),
    ('total-distance', total_distance, _total_distance_batch, 'sum of pointwise distances'),
]
for _name, _pairwise, _batch, _description in _BUILTIN:
    register_metric(_name, _pairwise, dissimilarity=True, batch=_batch, description=_description)
del _name, _pairwise, _batch, _description
