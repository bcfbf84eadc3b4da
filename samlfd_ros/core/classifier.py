# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""The built-in region classifier: a C-support vector classifier on standardised points.

The model is scikit-learn's ``make_pipeline(StandardScaler(), SVC(**params))``, the
classifier of the paper's code: each feature centred and divided by its standard
deviation (a constant one by 1), then libsvm's C-SVC, fitted and evaluated through
scikit-learn's own libsvm binding (``sklearn.svm._libsvm``, private, hence the pinned
scikit-learn). :class:`StandardisedSVC` calls that binding directly: the pipeline's
checks of the same arrays on every call (validation, target type, output wrapping)
cost about 2 ms for a 9 x 9 grid, 25 times libsvm's own fit, a third of a 100-sample
regions computation. It accepts the SVC parameters the regions need (:data:`FAST_PARAMS`,
with SVC's defaults); anything else (``class_weight``, ``probability``, ...) makes
:func:`make_classifier` return the scikit-learn pipeline itself, which validates it.

Its answers are the pipeline's: test_classifier.py compares support vectors, dual
coefficients, intercepts and predictions with ``make_pipeline(StandardScaler(), SVC())``
over kernels, gammas and label sets.
"""
from numbers import Integral, Real
import warnings

import numpy as np

from .errors import InvalidInputError, NotFittedError
from .validation import check_choice

KERNELS = ('rbf', 'linear', 'poly', 'sigmoid')
#: The SVC parameters StandardisedSVC takes, with SVC's defaults.
FAST_PARAMS = {'C': 1.0, 'kernel': 'rbf', 'gamma': 'scale', 'degree': 3, 'coef0': 0.0,
               'tol': 1e-3, 'cache_size': 200.0, 'shrinking': True, 'max_iter': -1}

_LIBSVM = None


def libsvm():
    """scikit-learn's libsvm binding, imported on first use (scikit-learn takes ~1 s)."""
    global _LIBSVM
    if _LIBSVM is None:
        from sklearn.svm import _libsvm
        _libsvm.set_verbosity_wrap(0)
        _LIBSVM = _libsvm
    return _LIBSVM


def check_params(params) -> dict:
    """Return ``params`` completed with SVC's defaults, or raise naming the bad one.

    Only for parameters in :data:`FAST_PARAMS`; see :func:`make_classifier` for others.
    """
    p = dict(FAST_PARAMS)
    p.update(params)

    def number(name, value, low, strict, integer=False):
        kind = Integral if integer else Real
        if isinstance(value, bool) or not isinstance(value, kind) or not np.isfinite(value) \
                or (value <= low if strict else value < low):
            what = 'an integer' if integer else 'a finite number'
            raise InvalidInputError(f"classifier parameter '{name}' must be {what} "
                                    f"{'>' if strict else '>='} {low}, got {value!r}")
        return int(value) if integer else float(value)

    p['C'] = number('C', p['C'], 0.0, True)
    check_choice("classifier parameter 'kernel'", p['kernel'], KERNELS)
    if isinstance(p['gamma'], str):
        check_choice("classifier parameter 'gamma'", p['gamma'], ('scale', 'auto'))
    else:
        try:
            p['gamma'] = number('gamma', p['gamma'], 0.0, True)
        except InvalidInputError:
            raise InvalidInputError(f"classifier parameter 'gamma' must be 'scale', 'auto' "
                                    f"or a finite number > 0, got {p['gamma']!r}") from None
    p['degree'] = number('degree', p['degree'], 0, False, integer=True)
    p['coef0'] = number('coef0', p['coef0'], -np.inf, True)
    p['tol'] = number('tol', p['tol'], 0.0, True)
    p['cache_size'] = number('cache_size', p['cache_size'], 0.0, True)
    if not isinstance(p['shrinking'], (bool, np.bool_)):
        raise InvalidInputError(f"classifier parameter 'shrinking' must be true or false, "
                                f"got {p['shrinking']!r}")
    p['shrinking'] = bool(p['shrinking'])
    p['max_iter'] = number('max_iter', p['max_iter'], -1, False, integer=True)
    if p['max_iter'] == 0:
        raise InvalidInputError("classifier parameter 'max_iter' must be -1 (no limit) "
                                'or > 0, got 0')
    return p


class StandardisedSVC:
    """make_pipeline(StandardScaler(), SVC(**params)) without the pipeline's per-call checks.

    ``fit(X (G, n), y (G,))`` and ``predict(X (k, n)) -> labels (k,)``; X must be finite
    float64 (the framework checks its points before). After fit: ``mean_``, ``scale_``
    (the scaler's), ``classes_``, ``support_``, ``support_vectors_`` (standardised),
    ``n_support_``, ``dual_coef_``, ``intercept_`` and ``gamma_`` as SVC has them
    (libsvm's signs, which SVC flips for two classes in its public attributes only).
    """

    def __init__(self, **params):
        self.params = check_params(params)

    def _standardise(self, X):
        return (np.asarray(X, dtype=np.float64) - self.mean_) / self.scale_

    def fit(self, X, y):
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[0] != len(y):
            raise InvalidInputError(f'classifier: points must be (G, n) with one label each, '
                                    f'got {X.shape} and {len(y)} labels')
        p = self.params
        # the scaler, as StandardScaler computes it: the mean, the variance of the
        # centred points with its rounding correction, and a scale of 1 for a feature
        # whose variance is within rounding of 0
        G = X.shape[0]
        self.mean_ = X.sum(axis=0) / G
        centred = X - self.mean_
        var = ((centred ** 2).sum(axis=0) - centred.sum(axis=0) ** 2 / G) / G
        eps = np.finfo(np.float64).eps
        scale = np.sqrt(var)
        scale[var <= G * eps * var + (G * self.mean_ * eps) ** 2] = 1.0
        self.scale_ = scale
        Xs = np.ascontiguousarray(self._standardise(X))
        self.classes_, codes = np.unique(np.asarray(y), return_inverse=True)
        if len(self.classes_) < 2:
            raise InvalidInputError(f'classifier: needs at least two classes, got '
                                    f'{len(self.classes_)}')
        if p['gamma'] == 'scale':
            x_var = Xs.var()
            self.gamma_ = 1.0 / (Xs.shape[1] * x_var) if x_var != 0 else 1.0
        elif p['gamma'] == 'auto':
            self.gamma_ = 1.0 / Xs.shape[1]
        else:
            self.gamma_ = p['gamma']
        (self.support_, self.support_vectors_, self.n_support_, self.dual_coef_,
         self.intercept_, self._prob_a, self._prob_b, status, _) = libsvm().fit(
            Xs, np.ascontiguousarray(codes, dtype=np.float64), svm_type=0,
            sample_weight=np.empty(0), class_weight=np.ones(len(self.classes_)),
            kernel=p['kernel'], C=p['C'], nu=0.5, probability=0, degree=p['degree'],
            shrinking=int(p['shrinking']), tol=p['tol'], cache_size=p['cache_size'],
            coef0=p['coef0'], gamma=self.gamma_, epsilon=0.0, max_iter=p['max_iter'],
            random_seed=0)
        if status == 1:
            warnings.warn(f'classifier: libsvm stopped at max_iter={p["max_iter"]} before '
                          f'it converged', RuntimeWarning, stacklevel=2)
        if not (np.all(np.isfinite(self.dual_coef_)) and np.all(np.isfinite(self.intercept_))):
            raise InvalidInputError('classifier: the SVC fit is not finite (dual coefficients '
                                    'or intercepts); the points may be too large')
        return self

    def predict(self, X) -> np.ndarray:
        if not hasattr(self, 'classes_'):
            raise NotFittedError('classifier: fit() must run before predict()')
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.mean_.shape[0]:
            raise InvalidInputError(f'classifier: points must be (k, {self.mean_.shape[0]}), '
                                    f'got {X.shape}')
        Xs = np.ascontiguousarray(self._standardise(X))
        p = self.params
        codes = libsvm().predict(
            Xs, self.support_, self.support_vectors_, self.n_support_, self.dual_coef_,
            self.intercept_, self._prob_a, self._prob_b, svm_type=0, kernel=p['kernel'],
            degree=p['degree'], coef0=p['coef0'], gamma=self.gamma_,
            cache_size=p['cache_size'])
        return self.classes_.take(np.asarray(codes, dtype=np.intp))


def takes_params(params) -> bool:
    """Whether every parameter in ``params`` is one :class:`StandardisedSVC` takes."""
    return set(params) <= set(FAST_PARAMS)


def make_classifier(params):
    """Return the built-in classifier for ``params`` (SVC keyword arguments).

    A :class:`StandardisedSVC` if every parameter is one it takes, else scikit-learn's
    ``make_pipeline(StandardScaler(), SVC(**params))`` (which validates the rest).
    """
    params = dict(params)
    if takes_params(params):
        return StandardisedSVC(**params)
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC
    return make_pipeline(StandardScaler(), SVC(**params))
