# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Figures of a SAMLfD result, written to image files (matplotlib, headless Agg backend).

Colours follow the paper: JA red, LTE green, and DMP blue; points no representation
reaches (robust regions) are black, and inconclusive points are shaded grey.
"""
from pathlib import Path
from typing import Dict, Optional, Sequence

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
import numpy as np  # noqa: E402

COLOURS: Dict[str, str] = {'ja': '#d62728', 'lte': '#2ca02c', 'dmp': '#1f77b4', 'none': '#000000'}
_EXTRA = ['#9467bd', '#ff7f0e', '#8c564b', '#e377c2', '#17becf', '#bcbd22']
INCONCLUSIVE = '#7f7f7f'


def colour_of(name: str, index: int = 0) -> str:
    """Return the colour of a representation (paper colours; user ones cycle a palette)."""
    return COLOURS.get(name, _EXTRA[index % len(_EXTRA)])


def _save(fig, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(fig)
    return path


def _axes_for(n: int, title: str = ''):
    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(projection='3d') if n >= 3 else fig.add_subplot()
    ax.set_title(title)
    return fig, ax


def _plot_curve(ax, Y, n, **kw):
    if n == 1:
        ax.plot(np.linspace(0, 1, len(Y)), Y[:, 0], **kw)
    elif n == 2:
        ax.plot(Y[:, 0], Y[:, 1], **kw)
    else:
        ax.plot(Y[:, 0], Y[:, 1], Y[:, 2], **kw)


def plot_demonstration(demo, path, title: Optional[str] = None) -> Path:
    """Plot the demonstration's path (first three dimensions; time on x for 1-D)."""
    X = demo.positions
    fig, ax = _axes_for(demo.n_dims, title or f'demonstration {demo.name}'.strip())
    _plot_curve(ax, X, demo.n_dims, color='k', lw=2, label='demonstration')
    ends = X[[0, -1]]
    if demo.n_dims == 2:
        ax.scatter(ends[:, 0], ends[:, 1], c=['g', 'r'], zorder=3)
        ax.set_aspect('equal', 'datalim')
    ax.legend(loc='best')
    return _save(fig, path)


def plot_reproductions(samlfd, points: Sequence, path, title: Optional[str] = None) -> Path:
    """Plot the demonstration and, from each point, every representation's reproduction.

    The representation SAMLfD picks there is drawn solid, the others dashed.
    """
    X = samlfd.demo.positions
    n = samlfd.demo.n_dims
    fig, ax = _axes_for(n, title or 'reproductions from new points')
    _plot_curve(ax, X, n, color='k', lw=3, label='demonstration')
    for p in points:
        answer = samlfd.reproduce_at(p)
        for j, name in enumerate(samlfd.config.representations):
            Y = samlfd.reproduce_batch(name, np.asarray(p, float)[None, :])[0]
            chosen = name == answer.representation
            _plot_curve(ax, Y, n, color=colour_of(name, j), lw=2 if chosen else 1,
                        ls='-' if chosen else '--', alpha=1 if chosen else 0.5)
    for j, name in enumerate(samlfd.config.representations):
        ax.plot([], [], color=colour_of(name, j), label=name)
    if n == 2:
        pts = np.asarray(points, float)
        ax.scatter(pts[:, 0], pts[:, 1], c='k', marker='x', zorder=4, label='new points')
        ax.set_aspect('equal', 'datalim')
    ax.legend(loc='best', fontsize=8)
    return _save(fig, path)


def _centre_slice(grid, values, dims=(0, 1)):
    """Values on the 2-D slice of an n-D grid through its centre, over ``dims``."""
    arr = values.reshape(grid.shape + values.shape[1:])
    index = [len(a) // 2 for a in grid.axes]
    sl = tuple(slice(None) if d in dims else index[d] for d in range(grid.n_dims))
    return arr[sl]


def plot_similarity_maps(samlfd, path) -> Path:
    """One heat map per representation (2-D grids), or a heat cube (3-D grids).

    Higher dimensions show the slice through the grid centre over the first two axes.
    """
    r = samlfd.regions
    grid, names = r.grid, r.representations
    R = len(names)
    cube = grid.n_dims == 3
    fig = plt.figure(figsize=(4.2 * R, 3.8))
    for j, name in enumerate(names):
        if cube:
            ax = fig.add_subplot(1, R, j + 1, projection='3d')
            sc = ax.scatter(*grid.points.T, c=r.similarity[:, j], cmap='viridis', vmin=0,
                            vmax=1, s=25, depthshade=False)
        elif grid.n_dims == 1:
            ax = fig.add_subplot(1, R, j + 1)
            sc = ax.scatter(grid.points[:, 0], r.similarity[:, j], c=r.similarity[:, j],
                            cmap='viridis', vmin=0, vmax=1)
            ax.set_ylim(-0.05, 1.05)
        else:
            ax = fig.add_subplot(1, R, j + 1)
            S = _centre_slice(grid, r.similarity[:, j])
            sc = ax.imshow(S.T, origin='lower', cmap='viridis', vmin=0, vmax=1, aspect='auto',
                           extent=[grid.axes[0][0], grid.axes[0][-1], grid.axes[1][0],
                                   grid.axes[1][-1]])
            ax.plot(*grid.center[:2], 'w+', ms=10)
        ax.set_title(f'{name}: {samlfd.config.metric} similarity')
    fig.colorbar(sc, ax=fig.axes, shrink=0.8, label='similarity')
    return _save(fig, path)


def plot_regions(samlfd, path, resolution: int = 120) -> Path:
    """Plot the similarity regions: classifier map with grid points (2-D) or voxels (3-D).

    For n > 3 (and as an extra view for 3-D, see :func:`plot_region_slices`) the
    classifier is drawn on the plane through the grid centre over the first two axes.
    """
    r = samlfd.regions
    grid = r.grid
    labels = r.labels
    cmap = ListedColormap([colour_of(name, i) for i, name in enumerate(labels)])
    if grid.n_dims == 3:
        fig = plt.figure(figsize=(6, 5.5))
        ax = fig.add_subplot(projection='3d')
        best = r.best.reshape(grid.shape)
        # The largest region is drawn as faint dots so the others stay visible as cubes.
        majority = int(np.bincount(r.best, minlength=len(labels)).argmax())
        colours = np.zeros(grid.shape + (4,))
        for i, name in enumerate(labels):
            colours[best == i] = matplotlib.colors.to_rgba(colour_of(name, i), alpha=0.8)
        edges = [np.concatenate([a - np.diff(a).mean() / 2, [a[-1] + np.diff(a).mean() / 2]])
                 for a in grid.axes]
        ex, ey, ez = np.meshgrid(*edges, indexing='ij')
        ax.voxels(ex, ey, ez, best != majority, facecolors=colours, edgecolor='k',
                  linewidth=0.2)
        pts = grid.points[r.best == majority]
        ax.scatter(*pts.T, color=colour_of(labels[majority], majority), s=6, alpha=0.35)
        X = samlfd.demo.positions
        ax.plot(X[:, 0], X[:, 1], X[:, 2], 'k', lw=2)
        ax.set_title(f'SAMLfD regions ({samlfd.config.metric})')
        _legend(ax, labels)
        return _save(fig, path)
    fig, ax = plt.subplots(figsize=(6, 5))
    if grid.n_dims == 1:
        xs = np.linspace(grid.axes[0][0], grid.axes[0][-1], resolution)
        pred = samlfd.predict(xs[:, None])
        ax.scatter(xs, np.zeros_like(xs), c=pred, cmap=cmap, vmin=0, vmax=len(labels) - 1,
                   marker='s')
    else:
        xs = np.linspace(grid.axes[0][0], grid.axes[0][-1], resolution)
        ys = np.linspace(grid.axes[1][0], grid.axes[1][-1], resolution)
        mx, my = np.meshgrid(xs, ys, indexing='ij')
        query = np.tile(grid.center, (mx.size, 1))
        query[:, 0], query[:, 1] = mx.ravel(), my.ravel()
        pred = samlfd.predict(query).reshape(mx.shape)
        ax.contourf(mx, my, pred, levels=np.arange(len(labels) + 1) - 0.5, cmap=cmap,
                    vmin=-0.5, vmax=len(labels) - 0.5, alpha=0.45)
        pts = grid.points if grid.n_dims == 2 else grid.points[
            np.all(np.isclose(grid.points[:, 2:], grid.center[2:]), axis=1)]
        best = r.best if grid.n_dims == 2 else r.best[
            np.all(np.isclose(grid.points[:, 2:], grid.center[2:]), axis=1)]
        inc = r.inconclusive if grid.n_dims == 2 else r.inconclusive[
            np.all(np.isclose(grid.points[:, 2:], grid.center[2:]), axis=1)]
        ax.scatter(pts[:, 0], pts[:, 1], c=best, cmap=cmap, vmin=0, vmax=len(labels) - 1,
                   edgecolors=np.where(inc, INCONCLUSIVE, 'w'), s=40)
        X = samlfd.demo.positions
        ax.plot(X[:, 0], X[:, 1], 'k', lw=2)
        ax.set_aspect('equal', 'datalim')
    ax.set_title(f'SAMLfD regions ({samlfd.config.metric})')
    _legend(ax, labels)
    return _save(fig, path)


def plot_region_slices(samlfd, path) -> Path:
    """For a 3-D grid: the three axis-aligned slices of the region map through its centre."""
    r = samlfd.regions
    grid = r.grid
    labels = r.labels
    cmap = ListedColormap([colour_of(name, i) for i, name in enumerate(labels)])
    pairs = [(0, 1), (0, 2), (1, 2)] if grid.n_dims >= 3 else [(0, 1)]
    fig, axes = plt.subplots(1, len(pairs), figsize=(4.5 * len(pairs), 4))
    axes = np.atleast_1d(axes)
    names = 'xyz'
    for ax, dims in zip(axes, pairs):
        best = _centre_slice(grid, r.best, dims)
        a0, a1 = grid.axes[dims[0]], grid.axes[dims[1]]
        ax.pcolormesh(a0, a1, best.T, cmap=cmap, vmin=-0.5, vmax=len(labels) - 0.5,
                      shading='nearest')
        ax.plot(grid.center[dims[0]], grid.center[dims[1]], 'w+', ms=12)
        ax.set_xlabel(names[dims[0]] if dims[0] < 3 else f'x{dims[0]}')
        ax.set_ylabel(names[dims[1]] if dims[1] < 3 else f'x{dims[1]}')
        ax.set_aspect('equal')
    _legend(axes[-1], labels)
    fig.suptitle('regions: slices through the point of interest')
    return _save(fig, path)


def _legend(ax, labels):
    for i, name in enumerate(labels):
        ax.plot([], [], 's', color=colour_of(name, i), label=name)
    ax.legend(loc='upper right', fontsize=8)
