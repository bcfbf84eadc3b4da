# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Dynamic movement primitive (DMP), the formulation of Pastor, Hoffmann, Asfour & Schaal 2009.

Per dimension, on normalised time (tau = 1 is the demonstration's duration):

    tau v' = K (g - x) - D v - K (g - x0) s + K f(s),   tau x' = v,   tau s' = -alpha_s s

with D = 2 sqrt(K) (critically damped) and the forcing term
f(s) = sum_i psi_i(s) w_i s / sum_i psi_i(s), Gaussian basis psi_i in the phase s,
centres equally spaced in time. The weights are learned by locally weighted
regression from f_target = (tau^2 x'' + D tau x') / K - (g - x) + (g - x0) s.

The system is linear in (x0, g) for a fixed f, so the reproduction is affine in the
new endpoints (the fast path). It is integrated exactly for a piecewise-linear
input (first-order hold), and past the demonstration's duration until it has
reached its goal: the reproduction then holds ``T + k`` samples at the
demonstration's time step, where k is the smallest tail after which the
reproduction stays within ``goal_tolerance`` (a fraction of the motion's extent)
of the goal for every new start and goal, capped at ``max_extension`` durations.
(The reference implementation stops after T steps and misses the goal by up to a
few percent.)
"""
import numba
import numpy as np
from scipy.linalg import expm

from .base import LinearRepresentation
from ..validation import check_positive


def dmp_basis(n_basis: int, alpha_s: float):
    """Centres (n_basis,) and widths (n_basis,) of the phase basis, centres equal in time."""
    centres = np.exp(-alpha_s * np.linspace(0.0, 1.0, n_basis))
    gaps = np.abs(np.diff(centres))
    gaps = np.concatenate([gaps, gaps[-1:]])
    widths = 1.0 / (gaps ** 2)
    return centres, widths


def dmp_forcing(s: np.ndarray, weights: np.ndarray, centres, widths) -> np.ndarray:
    """f(s) (len(s), m) for weights (n_basis, m)."""
    psi = np.exp(-widths[None, :] * (s[:, None] - centres[None, :]) ** 2)
    return (psi @ weights) * s[:, None] / np.maximum(psi.sum(axis=1, keepdims=True), 1e-300)


def dmp_imitate(X: np.ndarray, K: float, alpha_s: float, n_basis: int):
    """Learn forcing weights (n_basis, n) from a demonstration X (T, n) on t in [0, 1]."""
    T = X.shape[0]
    t = np.linspace(0.0, 1.0, T)
    D = 2.0 * np.sqrt(K)
    v = np.gradient(X, t, axis=0, edge_order=2)
    a = np.gradient(v, t, axis=0, edge_order=2)
    s = np.exp(-alpha_s * t)
    x0, g = X[0], X[-1]
    f_target = (a + D * v) / K - (g - X) + (g - x0) * s[:, None]
    centres, widths = dmp_basis(n_basis, alpha_s)
    psi = np.exp(-widths[None, :] * (s[:, None] - centres[None, :]) ** 2)  # (T, B)
    num = (psi * s[:, None]).T @ f_target                                  # (B, n)
    den = (psi * (s ** 2)[:, None]).sum(axis=0)[:, None]                  # (B, 1)
    return num / np.maximum(den, 1e-300)


def foh_discretisation(K: float, dt: float):
    """Exact discretisation of z' = A z + B u for u linear over each step (first-order hold).

    z = (x, v), A = [[0, 1], [-K, -D]], B = (0, 1). Returns Phi (2, 2), G0 (2,), G1 (2,)
    with z_{k+1} = Phi z_k + G0 u_k + G1 u_{k+1}.
    """
    D = 2.0 * np.sqrt(K)
    M = np.zeros((4, 4))
    M[:2, :2] = [[0.0, 1.0], [-K, -D]]
    M[1, 2] = 1.0
    M[2, 3] = 1.0 / dt
    E = expm(M * dt)
    phi, g1, g2 = E[:2, :2], E[:2, 2], E[:2, 3]
    return phi, g1 - g2, g2


@numba.njit(cache=True)
def _rollout(phi, g0, g1, x0, v0, u):  # pragma: no cover - compiled
    N, m = u.shape
    out = np.empty((N, m))
    for j in range(m):
        x, v = x0[j], v0[j]
        out[0, j] = x
        for k in range(N - 1):
            a, b = u[k, j], u[k + 1, j]
            xn = phi[0, 0] * x + phi[0, 1] * v + g0[0] * a + g1[0] * b
            v = phi[1, 0] * x + phi[1, 1] * v + g0[1] * a + g1[1] * b
            x = xn
            out[k + 1, j] = x
    return out


def dmp_rollout(x0, g, forcing, s, K, dt):
    """Integrate m independent DMP dimensions from rest.

    x0, g: (m,); forcing: (N, m) f(s(t_k)) at the N step times; s: (N,). Returns x (N, m).
    """
    phi, g0, g1 = foh_discretisation(K, dt)
    u = K * (g[None, :] - (g - x0)[None, :] * s[:, None] + forcing)
    return _rollout(phi, g0, g1, np.asarray(x0, float), np.zeros(len(x0)), u)


class DMP(LinearRepresentation):
    """Dynamic movement primitive (Pastor et al. 2009), integrated until it reaches the goal.

    Parameters: ``K`` spring stiffness on normalised time (default 400; D = 2 sqrt(K)),
    ``n_basis`` Gaussian basis functions (default 50), ``alpha_s`` phase decay (default
    8: the phase is 3e-4 at the end of the demonstration), ``substeps`` integration
    steps per sample (default 4), ``goal_tolerance`` (default 1e-3 of the motion's
    extent), ``max_extension`` (default 2: at most two more durations of tail).
    """

    name = 'dmp'

    def __init__(self, K: float = 400.0, n_basis: int = 50, alpha_s: float = 8.0,
                 substeps: int = 4, goal_tolerance: float = 1e-3, max_extension: float = 2.0):
        super().__init__()
        self.K = check_positive('K', K)
        self.n_basis = int(check_positive('n_basis', n_basis))
        self.alpha_s = check_positive('alpha_s', alpha_s)
        self.substeps = int(check_positive('substeps', substeps))
        self.goal_tolerance = check_positive('goal_tolerance', goal_tolerance)
        self.max_extension = check_positive('max_extension', max_extension, strict=False)

    def params(self):
        return {'K': self.K, 'n_basis': self.n_basis, 'alpha_s': self.alpha_s,
                'substeps': self.substeps, 'goal_tolerance': self.goal_tolerance,
                'max_extension': self.max_extension}

    def _fit(self, X):
        T, n = X.shape
        self._weights = dmp_imitate(X, self.K, self.alpha_s, self.n_basis)
        centres, widths = dmp_basis(self.n_basis, self.alpha_s)
        n_samples_max = T + int(np.ceil(self.max_extension * (T - 1)))
        self._fine_dt = 1.0 / ((T - 1) * self.substeps)
        n_fine = (n_samples_max - 1) * self.substeps + 1
        self._s = np.exp(-self.alpha_s * self._fine_dt * np.arange(n_fine))
        self._forcing = dmp_forcing(self._s, self._weights, centres, widths)
        # One integration, n + 2 columns: the demo's own endpoints with the learned
        # forcing, then a unit start shift and a unit goal shift without forcing.
        x0 = np.concatenate([X[0], [1.0, 0.0]])
        g = np.concatenate([X[-1], [0.0, 1.0]])
        forcing = np.hstack([self._forcing, np.zeros((n_fine, 2))])
        sol = self._integrate(x0, g, forcing)
        base, w_s, w_g = sol[:, :n], sol[:, n], sol[:, n + 1]
        # Length: the first sample after which base, w_s and w_g have all settled.
        extent = max(float(np.max(np.ptp(X, axis=0))), 1e-12)
        err = np.maximum.reduce([
            np.max(np.abs(base - X[-1]), axis=1) / extent, np.abs(w_s), np.abs(1.0 - w_g)])
        unsettled = np.nonzero(err > self.goal_tolerance)[0]
        last = unsettled[-1] + 2 if len(unsettled) else 1
        self._n_out = int(min(max(T, last), n_samples_max))
        self.converged = bool(len(unsettled) == 0 or unsettled[-1] + 1 < n_samples_max)
        self._set_influence(base[:self._n_out], w_s[:self._n_out], w_g[:self._n_out])

    def _integrate(self, x0, g, forcing):
        x = dmp_rollout(x0, g, forcing, self._s, self.K, self._fine_dt)
        return x[::self.substeps]

    def _reproduce(self, initial, final):
        x = self._integrate(initial, final, self._forcing)
        return x[:self._n_out]
