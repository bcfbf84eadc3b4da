# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Jerk-accuracy (JA) model, Meirovitch, Bennequin & Flash 2016.

A reproduction x(t) on normalised time t in [0, 1] minimises, per dimension,

    J = int |x'''(t)|^2 dt + lambda^6 int |x(t) - X(t)|^2 dt

subject to boundary position, velocity and acceleration: position at the new
initial (final) point, velocity and acceleration those of the demonstration. It is
a linear boundary-value problem. Deviation from the demonstration decays like
exp(-lambda t / 2) (the slowest root of x^(6) = lambda^6 x), so JA converges
quickly to the demonstration and smooths noise.

Discretisation on T samples with h = 1 / (T - 1): third differences D3 x / h^3 and
the quadrature h * sum, so J h^5 = |D3 x|^2 + (lambda h)^6 |x - X|^2. Because lambda
is defined on normalised time, the behaviour does not change with the sample
count (the reference implementation scales it with N instead). Boundary velocity
and acceleration are imposed as first and second differences, i.e. the first and
last three samples move rigidly with their endpoint.
"""
import numpy as np
from scipy.linalg import solveh_banded
import scipy.sparse as sp

from .base import LinearRepresentation
from .lte import _upper_banded
from ..errors import InvalidInputError
from ..validation import check_positive

N_BOUNDARY = 3  # samples fixed at each end: position, velocity, acceleration


def third_difference(T: int) -> sp.csr_matrix:
    """Third-difference operator (T - 3, T): (D3 x)_i = x_{i+3} - 3x_{i+2} + 3x_{i+1} - x_i."""
    return sp.diags([-1.0, 3.0, -3.0, 1.0], [0, 1, 2, 3], shape=(T - 3, T), format='csr')


def ja_solve(target: np.ndarray, head: np.ndarray, tail: np.ndarray, lam: float) -> np.ndarray:
    """Solve the discrete JA problem for m columns at once.

    target: (T, m) the curve the accuracy term pulls toward; head, tail: (3, m) the
    fixed first and last three samples; lam: lambda on normalised time. Returns (T, m).
    """
    T = target.shape[0]
    mu = (lam / (T - 1)) ** 6
    D3 = third_difference(T)
    free = slice(N_BOUNDARY, T - N_BOUNDARY)
    D_free = D3[:, free]
    fixed = np.zeros_like(target)
    fixed[:N_BOUNDARY] = head
    fixed[T - N_BOUNDARY:] = tail
    rhs = -(D_free.T @ (D3 @ fixed)) + mu * target[free]
    normal = (D_free.T @ D_free + mu * sp.identity(T - 2 * N_BOUNDARY)).tocsr()
    out = fixed
    out[free] = solveh_banded(_upper_banded(normal, 3), rhs)
    return out


class JA(LinearRepresentation):
    """Jerk-accuracy model.

    ``lam`` (lambda, on normalised time, default 30): the accuracy weight. Larger
    values converge to the demonstration faster (a start offset decays like
    exp(-lam t / 2): below 5 % after a fifth of the motion at 30) and round corners
    less; smaller values give a smoother, more minimum-jerk-like reproduction (at 20
    LASA shapes are followed within about 3-5 % of their extent, at 30 within 1-3.5 %).
    """

    name = 'ja'

    def __init__(self, lam: float = 30.0):
        super().__init__()
        self.lam = check_positive('lam', lam)

    def params(self):
        return {'lam': self.lam}

    def _fit(self, X):
        T, n = X.shape
        if T < 2 * N_BOUNDARY + 1:
            raise InvalidInputError(
                f'JA needs at least {2 * N_BOUNDARY + 1} samples, got {T}')
        ones, zeros = np.ones((N_BOUNDARY, 1)), np.zeros((N_BOUNDARY, 1))
        target = np.hstack([X, np.zeros((T, 2))])
        head = np.hstack([X[:N_BOUNDARY], ones, zeros])
        tail = np.hstack([X[-N_BOUNDARY:], zeros, ones])
        sol = ja_solve(target, head, tail, self.lam)
        self._set_influence(sol[:, :n], sol[:, n], sol[:, n + 1])

    def _reproduce(self, initial, final):
        X = self.demo
        head = X[:N_BOUNDARY] + (initial - X[0])
        tail = X[-N_BOUNDARY:] + (final - X[-1])
        return ja_solve(X, head, tail, self.lam)
