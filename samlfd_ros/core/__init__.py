# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""The SAMLfD core: numpy, scipy and scikit-learn only (never rclpy, MuJoCo or Pinocchio).

Notation used throughout the core:

- A trajectory is time-first, ``(T, n)``: T samples of an n-dimensional point.
- ``X`` is the demonstration, ``X_r`` a reproduction, ``p0`` the demonstration's
  point of interest (its first or last sample), ``p`` a new one.
- A grid of G points is ``(G, n)``; a batch of reproductions is ``(G, T_r, n)``.
"""
from .errors import InvalidInputError, NotFittedError, SamlfdError

__all__ = ['InvalidInputError', 'NotFittedError', 'SamlfdError']
