# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Benchmark of the whole SAMLfD pipeline (issue 2, section 3), fast path vs per-point path.

Prints, for each case, the median wall time of several runs of
``SAMLfD(demo, config).compute_regions()`` (fit + every reproduction + metric +
labels + classifier), its target, and the ratio to the per-point path (every
representation's own solver and the metric's pairwise function, one grid point
at a time) measured in the same run (on a subset of the grid when it is slow,
then scaled to the whole grid).

    .venv/bin/python bench/bench_pipeline.py [--quick]
"""
import argparse
from dataclasses import replace
import statistics
import time

import numpy as np

from samlfd_ros.core import metrics
from samlfd_ros.core.framework import SAMLfD, SAMLfDConfig
from samlfd_ros.core.io import load_lasa


def median_time(fn, runs):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def reach_3d(T=1000):
    """A 3-D reaching-and-pressing motion of about 0.3 m (T samples)."""
    t = np.linspace(0, 1, T)
    s = 0.5 - 0.5 * np.cos(np.pi * t)
    return np.column_stack([0.4 + 0.25 * s, -0.1 + 0.15 * np.sin(np.pi * s),
                            0.3 - 0.1 * s - 0.05 * np.exp(-((t - 0.8) / 0.08) ** 2)])


def per_point_time(demo, config, n_points):
    """Seconds per grid point of the per-point path, measured on ``n_points`` points."""
    s = SAMLfD(demo, replace(config, fast_path=False))
    pts = s.make_grid().points[:n_points]
    t0 = time.perf_counter()
    for name in config.representations:
        s.evaluate(name, pts)
    return (time.perf_counter() - t0) / n_points


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='skip the 9261-point case')
    args = parser.parse_args()
    metrics.warmup()
    saeghe = load_lasa('Saeghe', 0)
    cases = [
        ('Saeghe 1000 samples, 9x9, JA+LTE+DMP, Frechet', saeghe, SAMLfDConfig(), 0.5, 7),
        ('Saeghe 100 samples (DP), 9x9, JA+LTE+DMP, Frechet',
         saeghe.resample(100, 'douglas-peucker'), SAMLfDConfig(), 0.030, 15),
    ]
    if not args.quick:
        cases.append(('3-D reach 1000 samples, 21x21x21, JA+LTE+DMP, Frechet', reach_3d(),
                      SAMLfDConfig(points_per_dim=21), 60.0, 3))
    print(f'{"case":<58}{"median [s]":>12}{"target [s]":>12}{"per-point [s]":>15}'
          f'{"ratio":>9}')
    ok = True
    for title, demo, config, target, runs in cases:
        s = SAMLfD(demo, config)
        G = s.make_grid().n_points
        fast = median_time(lambda: SAMLfD(demo, config).compute_regions(), runs)
        slow = per_point_time(demo, config, min(G, 12)) * G
        ok &= fast < target
        print(f'{title:<58}{fast:>12.4f}{target:>12.3f}{slow:>15.2f}{slow / fast:>8.0f}x'
              f'{"" if fast < target else "  MISSED"}')
    print('all targets met' if ok else 'some targets missed')


if __name__ == '__main__':
    main()
