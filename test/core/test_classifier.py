# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""The built-in classifier (samlfd_ros.core.classifier) against scikit-learn's pipeline.

The oracle is ``make_pipeline(StandardScaler(), SVC(**params))``, the model the paper's
code uses and StandardisedSVC claims to be.
"""
import warnings

import numpy as np
import pytest
from sklearn.pipeline import make_pipeline, Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from samlfd_ros.core.classifier import make_classifier, StandardisedSVC
from samlfd_ros.core.errors import InvalidInputError, NotFittedError


def grid(k=9, n=2, centre=(0.3, -12.0, 4.0), half=(0.05, 3.0, 1e-3)):
    axes = [np.linspace(c - h, c + h, k) for c, h in zip(centre[:n], half[:n])]
    return np.column_stack([m.ravel() for m in np.meshgrid(*axes, indexing='ij')])


def labels_of(X, case, rng):
    u = (X - X.mean(axis=0)) / np.ptp(X, axis=0)
    if case == 'two halves':
        return (u[:, 0] > 0.1).astype(int)
    if case == 'ring':
        return (np.linalg.norm(u, axis=1) > 0.3).astype(int) * 2
    if case == 'four sectors':
        return (np.floor((np.arctan2(u[:, 1], u[:, 0]) + np.pi) / (np.pi / 2)) % 4).astype(int)
    if case == 'one odd point':
        y = np.zeros(len(X), int)
        y[len(X) // 2] = 5
        return y
    return rng.integers(0, 3, len(X))  # 'random'


PARAMS = [
    {'C': 100.0, 'kernel': 'rbf', 'gamma': 'scale'},  # the default configuration's
    {'C': 1.0, 'kernel': 'rbf', 'gamma': 'auto'},
    {'C': 7.5, 'kernel': 'rbf', 'gamma': 3.0, 'tol': 1e-5, 'shrinking': False},
    {'C': 10.0, 'kernel': 'linear'},
    {'C': 2.0, 'kernel': 'poly', 'degree': 2, 'coef0': 1.0},
    {'C': 0.5, 'kernel': 'sigmoid', 'gamma': 0.2, 'coef0': -0.5},
]
CASES = ['two halves', 'ring', 'four sectors', 'one odd point', 'random']


@pytest.mark.parametrize('params', PARAMS, ids=lambda p: '-'.join(map(str, p.values())))
@pytest.mark.parametrize('n', [2, 3])
def test_it_is_the_pipeline_of_standard_scaler_and_svc(params, n):
    """Same scaler, support vectors, coefficients, intercepts and predictions, bit for bit."""
    rng = np.random.default_rng(3)
    X = grid(k=9 if n == 2 else 5, n=n)
    queries = X.mean(axis=0) + (rng.random((500, n)) - 0.5) * 1.3 * np.ptp(X, axis=0)
    for case in CASES:
        y = labels_of(X, case, rng)
        ours = StandardisedSVC(**params).fit(X, y)
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')  # the pipeline's own ConvergenceWarnings
            theirs = make_pipeline(StandardScaler(), SVC(**params)).fit(X, y)
        scaler, svc = theirs[0], theirs[-1]
        assert np.array_equal(ours.mean_, scaler.mean_), case
        assert np.array_equal(ours.scale_, scaler.scale_), case
        assert np.array_equal(ours.classes_, svc.classes_), case
        assert np.array_equal(ours.support_, svc.support_), case
        assert np.array_equal(ours.support_vectors_, svc.support_vectors_), case
        assert np.array_equal(ours.n_support_, svc.n_support_), case
        assert np.array_equal(ours.dual_coef_, svc._dual_coef_), case
        assert np.array_equal(ours.intercept_, svc._intercept_), case
        assert ours.gamma_ == svc._gamma, case
        for points in (X, queries):
            assert np.array_equal(ours.predict(points), theirs.predict(points)), case


def test_a_constant_feature_is_scaled_by_one_as_the_scaler_does():
    X = grid(k=7, n=3, half=(0.05, 3.0, 0.0))  # the third axis has zero width
    y = (X[:, 0] > X[:, 0].mean()).astype(int)
    ours = StandardisedSVC(C=10.0).fit(X, y)
    theirs = make_pipeline(StandardScaler(), SVC(C=10.0)).fit(X, y)
    assert ours.scale_[2] == 1.0
    assert np.array_equal(ours.scale_, theirs[0].scale_)
    assert np.array_equal(ours.predict(X), theirs.predict(X))


def test_other_svc_parameters_get_the_scikit_learn_pipeline():
    fast = make_classifier({'C': 3.0, 'kernel': 'rbf'})
    slow = make_classifier({'C': 3.0, 'class_weight': 'balanced'})
    assert isinstance(fast, StandardisedSVC)
    assert isinstance(slow, Pipeline) and slow[-1].class_weight == 'balanced'


@pytest.mark.parametrize('params, named', [
    ({'C': -1.0}, "'C'"), ({'C': 0.0}, "'C'"), ({'C': float('nan')}, "'C'"),
    ({'C': 'big'}, "'C'"), ({'kernel': 'cubic'}, "'kernel'"), ({'gamma': 'large'}, "'gamma'"),
    ({'gamma': -2.0}, "'gamma'"), ({'degree': 2.5}, "'degree'"), ({'tol': 0.0}, "'tol'"),
    ({'shrinking': 'yes'}, "'shrinking'"), ({'max_iter': 0}, "'max_iter'"),
    ({'cache_size': -5}, "'cache_size'"),
])
def test_bad_parameters_are_refused_naming_the_parameter(params, named):
    with pytest.raises(InvalidInputError, match=named) as info:
        StandardisedSVC(**params)
    assert '\n' not in str(info.value)


def test_bad_use_is_refused_in_words():
    X = grid()
    with pytest.raises(NotFittedError, match='fit'):
        StandardisedSVC().predict(X)
    with pytest.raises(InvalidInputError, match='two classes'):
        StandardisedSVC().fit(X, np.zeros(len(X), int))
    with pytest.raises(InvalidInputError, match='one label each'):
        StandardisedSVC().fit(X, np.zeros(3, int))
    model = StandardisedSVC().fit(X, (X[:, 0] > 0.3).astype(int))
    with pytest.raises(InvalidInputError, match=r'\(k, 2\)'):
        model.predict(np.zeros((4, 3)))


def test_an_iteration_limit_warns_as_the_svc_does():
    X = grid()
    y = np.random.default_rng(0).integers(0, 2, len(X))
    with pytest.warns(RuntimeWarning, match='max_iter=2'):
        StandardisedSVC(C=1e6, max_iter=2).fit(X, y)
