# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Meshgrids of candidate initial (or final) points around a demonstration's endpoint.

A grid has ``k_d`` points along dimension d, spaced evenly over
``[c_d - h_d, c_d + h_d]``; its G = prod(k_d) points are ordered as
``numpy.meshgrid(..., indexing='ij')`` flattened in C order, so
``values.reshape(grid.shape)`` gives an n-D map with axis d along dimension d.
The default half-width is a quarter of the demonstration's curve length in every
dimension, which is what the authors' code uses (their README says an eighth).
"""
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple, Union

import numpy as np

from .errors import InvalidInputError
from .validation import as_float_array

DEFAULT_POINTS_PER_DIM = 9
DEFAULT_HALF_WIDTH_FRACTION = 0.25  # of the curve length


@dataclass(frozen=True)
class Grid:
    """Points (G, n) on a regular grid; axes[d] holds the k_d coordinates of dimension d."""

    points: np.ndarray
    axes: Tuple[np.ndarray, ...]
    center: np.ndarray
    half_width: np.ndarray

    @property
    def shape(self) -> Tuple[int, ...]:
        """(k_1, ..., k_n)."""
        return tuple(len(a) for a in self.axes)

    @property
    def n_points(self) -> int:
        """G."""
        return self.points.shape[0]

    @property
    def n_dims(self) -> int:
        """N."""
        return self.points.shape[1]

    def index_of(self, point) -> int:
        """Index of the grid point nearest to ``point`` (n,)."""
        p = as_float_array('point', point, shape=(self.n_dims,))
        return int(np.argmin(np.linalg.norm(self.points - p, axis=1)))


def make_grid(center, points_per_dim: Union[int, Sequence[int]] = DEFAULT_POINTS_PER_DIM,
              half_width: Union[None, float, Sequence[float]] = None,
              curve_length: Optional[float] = None) -> Grid:
    """Build a grid around ``center`` (n,).

    points_per_dim: an int for every dimension or one per dimension, each >= 2.
    half_width: scalar or (n,) > 0; None means curve_length * 0.25 (then
    ``curve_length`` is required).
    """
    c = as_float_array('center', center)
    if c.ndim != 1 or c.size < 1:
        raise InvalidInputError(f'center has incorrect shape, expected (n,) got {c.shape}')
    n = c.size
    k = np.broadcast_to(np.asarray(points_per_dim), (n,)) if np.ndim(points_per_dim) == 0 \
        else np.asarray(points_per_dim)
    if k.shape != (n,):
        raise InvalidInputError(
            f'points_per_dim must be an int or have {n} entries, got {points_per_dim!r}')
    if np.any(k != np.round(k)) or np.any(k < 2):
        raise InvalidInputError(
            f'points_per_dim must be integers >= 2 (a grid of one point per dimension has '
            f'nothing to compare), got {points_per_dim!r}')
    k = k.astype(int)
    if half_width is None:
        if curve_length is None:
            raise InvalidInputError('half_width is None: give curve_length to default it')
        half_width = DEFAULT_HALF_WIDTH_FRACTION * float(curve_length)
    h = as_float_array('half_width', np.broadcast_to(half_width, (n,)) if
                       np.ndim(half_width) == 0 else half_width, shape=(n,))
    if np.any(h <= 0):
        raise InvalidInputError(f'half_width must be > 0, got {h.tolist()}')
    axes = tuple(np.linspace(c[d] - h[d], c[d] + h[d], k[d]) for d in range(n))
    mesh = np.meshgrid(*axes, indexing='ij')
    points = np.column_stack([m.ravel() for m in mesh])
    return Grid(points=points, axes=axes, center=c.copy(), half_width=h.copy())
