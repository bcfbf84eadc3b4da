# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Tests of samlfd_ros.core.representations against independent solvers."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from samlfd_ros.core.errors import InvalidInputError, NotFittedError
from samlfd_ros.core.representations import (
    available, create, DMP, JA, LTE, register, Representation, REPRESENTATIONS)
from samlfd_ros.core.representations.dmp import dmp_basis, dmp_forcing

NAMES = ('lte', 'ja', 'dmp')


def smooth_demo(T=200, n=2, seed=0):
    """A smooth curve (T, n) that starts and ends at rest, with a random shape."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, T)
    s = 0.5 - 0.5 * np.cos(np.pi * t)           # rest-to-rest timing
    X = np.outer(s, rng.uniform(5, 10, n))
    for k in range(1, 4):
        X += np.outer(np.sin(k * np.pi * s), rng.normal(0, 1.5, n))
    return X


def extent(X):
    return float(np.max(np.ptp(X, axis=0)))


@pytest.mark.parametrize('name', NAMES)
@pytest.mark.parametrize('n', [1, 2, 3, 6])
def test_boundary_points_met_exactly(name, n):
    """A new initial point, final point, or both is met exactly; the other end stays put."""
    X = smooth_demo(n=n, seed=n)
    rep = create(name).fit(X)
    rng = np.random.default_rng(1)
    p, q = X[0] + rng.normal(0, 2, n), X[-1] + rng.normal(0, 2, n)
    tol = 1e-9 * extent(X) if name != 'dmp' else rep.goal_tolerance * (extent(X) + 4)
    for kwargs, start, end in [({'initial': p}, p, X[-1]), ({'final': q}, X[0], q),
                               ({'initial': p, 'final': q}, p, q)]:
        for Y in (rep.reproduce(**kwargs), rep.reproduce_direct(**kwargs)):
            assert Y.shape[1] == n
            assert np.allclose(Y[0], start, atol=1e-9)
            assert np.allclose(Y[-1], end, atol=tol)


@pytest.mark.parametrize('name', NAMES)
@pytest.mark.parametrize('which', ['initial', 'final', 'both'])
def test_fast_path_equals_direct_solve(name, which):
    """Influence-curve reproductions equal the representation's own solver to 1e-9."""
    X = smooth_demo(T=300, n=3)
    rep = create(name).fit(X)
    rng = np.random.default_rng(2)
    pts = X[0] + rng.normal(0, 3, (7, 3))
    ends = X[-1] + rng.normal(0, 3, (7, 3))
    kwargs = {'initial': {'initial': pts}, 'final': {'final': ends},
              'both': {'initial': pts, 'final': ends}}[which]
    batch = rep.reproduce_batch(**kwargs)
    for g in range(7):
        direct = rep.reproduce_direct(**{k: v[g] for k, v in kwargs.items()})
        assert batch[g].shape == direct.shape
        assert np.max(np.abs(batch[g] - direct)) <= 1e-9 * extent(X)


def kkt_solve(H, f, C, d):
    """min x'Hx/2 - f'x subject to C x = d, by the dense KKT system (an independent oracle)."""
    m = C.shape[0]
    K = np.block([[H, C.T], [C, np.zeros((m, m))]])
    return np.linalg.solve(K, np.concatenate([f, d]))[:H.shape[0]]


def test_lte_matches_dense_constrained_least_squares():
    """LTE equals the dense equality-constrained least-squares Laplacian solve."""
    T = 60
    X = smooth_demo(T=T, n=1)[:, 0]
    L = np.eye(T)
    for i in range(1, T - 1):
        L[i, i - 1] = L[i, i + 1] = -0.5
    L[0, 1] = L[T - 1, T - 2] = -1.0
    delta = L @ X
    C = np.zeros((2, T))
    C[0, 0] = C[1, -1] = 1
    p, q = X[0] + 3.0, X[-1] - 1.0
    expected = kkt_solve(2 * L.T @ L, 2 * L.T @ delta, C, np.array([p, q]))
    got = LTE().fit(X[:, None]).reproduce_direct(initial=[p], final=[q])[:, 0]
    assert np.allclose(got, expected, atol=1e-9)


def test_lte_soft_constraints_close_to_hard():
    """The original weighted LTE (weight 1e9) agrees with the exact one to 1e-4.

    The 1e9 penalty costs about five digits in double precision, which is why hard
    constraints are the default.
    """
    X = smooth_demo(T=80)
    p = X[0] + [2.0, -1.0]
    hard = LTE('hard').fit(X).reproduce(initial=p)
    soft = LTE('soft').fit(X).reproduce(initial=p)
    assert np.max(np.abs(hard - soft)) < 1e-4 * extent(X)


def test_lte_keeps_laplacian_coordinates_away_from_constraints():
    """Away from the endpoints the Laplacian coordinates barely change (shape is kept)."""
    T = 400
    X = smooth_demo(T=T)
    rep = LTE().fit(X)
    shift = np.array([4.0, -3.0])
    Y = rep.reproduce(initial=X[0] + shift)
    L = rep._L
    change = np.abs(L @ Y - L @ X)[T // 4: 3 * T // 4]
    assert change.max() < 1e-3 * np.linalg.norm(shift)
    # ...and, unlike JA, LTE does not converge back: mid-way it is still shifted.
    assert np.linalg.norm(Y[T // 2] - X[T // 2]) > 0.3 * np.linalg.norm(shift)


def test_ja_matches_dense_kkt():
    """JA equals the dense KKT solve of the discretised jerk-accuracy objective."""
    T, lam = 50, 15.0
    X = smooth_demo(T=T, n=1)[:, 0]
    D3 = np.zeros((T - 3, T))
    for i in range(T - 3):
        D3[i, i:i + 4] = [-1, 3, -3, 1]
    mu = (lam / (T - 1)) ** 6
    H = 2 * (D3.T @ D3 + mu * np.eye(T))
    f = 2 * mu * X
    idx = [0, 1, 2, T - 3, T - 2, T - 1]
    C = np.eye(T)[idx]
    shift = 2.5
    d = X[idx] + np.array([shift] * 3 + [0] * 3)
    expected = kkt_solve(H, f, C, d)
    got = JA(lam=lam).fit(X[:, None]).reproduce_direct(initial=[X[0] + shift])[:, 0]
    assert np.allclose(got, expected, atol=1e-8)


def test_ja_boundary_velocity_and_acceleration():
    """JA keeps the demonstration's boundary velocity and acceleration (finite differences)."""
    X = smooth_demo(T=200, n=2)
    Y = JA().fit(X).reproduce(initial=X[0] + [1.0, 2.0], final=X[-1] - [0.5, 0.5])
    for a, b in ((slice(0, 3), slice(0, 3)), (slice(-3, None), slice(-3, None))):
        assert np.allclose(np.diff(Y[a], axis=0), np.diff(X[b], axis=0), atol=1e-9)
        assert np.allclose(np.diff(Y[a], 2, axis=0), np.diff(X[b], 2, axis=0), atol=1e-9)


def test_ja_converges_to_demo_independent_of_sample_count():
    """JA's start offset decays fast, and the same way at 100 and 1000 samples."""
    shift = np.array([3.0, -3.0])
    profiles = []
    for T in (100, 1000):
        X = smooth_demo(T=T)
        rep = JA().fit(X)
        Y = rep.reproduce(initial=X[0] + shift)
        dev = np.linalg.norm(Y - rep.reproduce(), axis=1) / np.linalg.norm(shift)
        profiles.append(np.interp(np.linspace(0, 1, 50), np.linspace(0, 1, T), dev))
        assert dev[T // 2] < 0.01  # the offset has died out by half-way
        assert np.max(np.abs(rep.reproduce() - X)) < 0.02 * extent(X)  # and it follows X
        assert np.max(np.abs(rep.reproduce() - X)) < 0.02 * extent(X)  # and it follows X
    # What remains is the discretisation of the boundary conditions: the first three
    # samples move rigidly, 3 % of the motion at T = 100 and 0.3 % at T = 1000.
    assert np.max(np.abs(profiles[0] - profiles[1])) < 0.15


def dmp_oracle(rep, X, x0, g, t_eval):
    """Integrate Pastor's DMP with scipy's RK45 (tight tolerances), the learned forcing."""
    K, alpha = rep.K, rep.alpha_s
    D = 2 * np.sqrt(K)
    centres, widths = dmp_basis(rep.n_basis, alpha)
    n = X.shape[1]

    def f(t, z):
        x, v = z[:n], z[n:]
        s = np.exp(-alpha * t)
        force = dmp_forcing(np.array([s]), rep._weights, centres, widths)[0]
        return np.concatenate([v, K * (g - x) - D * v - K * (g - x0) * s + K * force])

    sol = solve_ivp(f, (0, t_eval[-1]), np.concatenate([x0, np.zeros(n)]), t_eval=t_eval,
                    rtol=1e-10, atol=1e-10, method='DOP853')
    return sol.y[:n].T


def test_dmp_matches_independent_ode_integration():
    """The DMP's exact-hold integration agrees with scipy's adaptive ODE solver."""
    T = 200
    X = smooth_demo(T=T)
    rep = DMP().fit(X)
    x0, g = X[0] + [1.0, -2.0], X[-1] + [0.5, 0.5]
    Y = rep.reproduce_direct(initial=x0, final=g)
    t = np.arange(len(Y)) / (T - 1)
    assert np.max(np.abs(Y - dmp_oracle(rep, X, x0, g, t))) < 1e-4 * extent(X)


def test_dmp_reproduces_demo_and_reaches_any_goal():
    """From its own start and goal the DMP follows the demo; it reaches any new goal."""
    X = smooth_demo(T=500)
    rep = DMP().fit(X)
    Y = rep.reproduce()
    assert np.max(np.linalg.norm(Y[:len(X)] - X, axis=1)) < 0.02 * extent(X)
    rng = np.random.default_rng(3)
    for _ in range(5):
        g = X[-1] + rng.normal(0, 5, 2)
        Z = rep.reproduce(final=g)
        assert np.linalg.norm(Z[-1] - g) < 2e-3 * (extent(X) + np.linalg.norm(g - X[-1]))
        assert rep.converged


def test_dmp_integrates_past_demo_until_goal():
    """The DMP runs past the demo's duration when needed, and not beyond max_extension."""
    X = smooth_demo(T=200)
    slow = DMP(alpha_s=3.0).fit(X)
    assert len(slow.reproduce()) > len(X)
    capped = DMP(alpha_s=0.5, max_extension=0.1).fit(X)
    assert len(capped.reproduce()) == len(X) + int(np.ceil(0.1 * (len(X) - 1)))
    assert not capped.converged


def test_registry_and_user_representation():
    """A user's representation registers by name and reproduces through the protocol."""
    class Straight(Representation):
        name = 'straight-test'

        def _fit(self, X):
            self.T = len(X)

        def _reproduce(self, initial, final):
            return np.linspace(initial, final, self.T)

    register(Straight)
    try:
        assert 'straight-test' in available()
        rep = create('straight-test').fit(smooth_demo())
        Y = rep.reproduce_batch(initial=np.zeros((3, 2)))
        assert Y.shape == (3, 200, 2) and np.allclose(Y[:, 0], 0)
        with pytest.raises(InvalidInputError, match='already registered'):
            register(type('Other', (Straight,), {}), name='straight-test')
    finally:
        REPRESENTATIONS.pop('straight-test')


@pytest.mark.parametrize('call, match', [
    (lambda: create('nope'), "valid: \\['dmp', 'ja', 'lte'"),
    (lambda: create('ja', lam=-1), 'lam must be > 0'),
    (lambda: create('lte', constraints='x'), 'constraints must be one of'),
    (lambda: create('dmp', bogus=1), 'bad parameters'),
    (lambda: LTE().fit(np.zeros((2, 2))), 'T >= 3'),
    (lambda: JA().fit(np.ones((5, 2)) * np.arange(5)[:, None]), 'at least 7'),
    (lambda: LTE().fit([[0, 0], [1, np.nan], [2, 2]]), 'finite'),
    (lambda: LTE().fit(smooth_demo()).reproduce(initial=[1, 2, 3]), r'expected \(2,\)'),
    (lambda: LTE().fit(smooth_demo()).reproduce_batch(initial=np.zeros((3, 3))), 'shape'),
])
def test_bad_input_raises_clear_errors(call, match):
    """Bad names, parameters, demos and points raise InvalidInputError saying what is wrong."""
    with pytest.raises(InvalidInputError, match=match):
        call()


def test_reproduce_before_fit():
    """Reproducing before fit raises NotFittedError."""
    with pytest.raises(NotFittedError):
        JA().reproduce()
