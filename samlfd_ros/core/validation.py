# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Input checks at the edge of the core; every message names the variable and expectation."""
from typing import Optional, Sequence

import numpy as np

from .errors import InvalidInputError


def as_float_array(name: str, value, ndim: Optional[int] = None,
                   shape: Optional[Sequence[Optional[int]]] = None,
                   finite: bool = True) -> np.ndarray:
    """Convert ``value`` to a float64 array and check its rank, shape and finiteness.

    ``shape`` may hold ``None`` for a free axis, e.g. ``(None, 3)`` for (T, 3).
    Raises :class:`InvalidInputError` naming ``name`` and the expected shape.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f'{name} must be numeric, got {type(value).__name__}') from exc
    if shape is not None:
        ndim = len(shape)
    if ndim is not None and arr.ndim != ndim:
        expected = _shape_text(shape) if shape is not None else f'{ndim} dimensions'
        raise InvalidInputError(
            f'{name} has incorrect shape, expected {expected} got {arr.shape}')
    if shape is not None:
        for axis, size in enumerate(shape):
            if size is not None and arr.shape[axis] != size:
                raise InvalidInputError(
                    f'{name} has incorrect shape, expected {_shape_text(shape)} got {arr.shape}')
    if finite and not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))
        raise InvalidInputError(
            f'{name} must be finite; found {len(bad)} NaN/Inf value(s), first at index '
            f'{tuple(int(i) for i in bad[0])}')
    return arr


def _shape_text(shape: Sequence[Optional[int]]) -> str:
    return '(' + ', '.join('any' if s is None else str(s) for s in shape) + \
        (',)' if len(shape) == 1 else ')')


def check_choice(name: str, value, choices: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise listing the valid ones."""
    if value not in choices:
        raise InvalidInputError(
            f'{name} must be one of {sorted(choices)}, got {value!r}')
    return value


def check_known_keys(what: str, keys, valid) -> None:
    """Raise if ``keys`` holds names not in ``valid``, naming them and the valid ones."""
    unknown = set(keys) - set(valid)
    if unknown:
        raise InvalidInputError(
            f'unknown {what}(s) {sorted(unknown)}; valid: {sorted(valid)}')


def check_positive(name: str, value, strict: bool = True) -> float:
    """Return ``value`` as float if it is finite and > 0 (>= 0 when not strict)."""
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f'{name} must be a number, got {value!r}') from exc
    if not np.isfinite(v) or (v <= 0 if strict else v < 0):
        raise InvalidInputError(
            f'{name} must be {"> 0" if strict else ">= 0"} and finite, got {value!r}')
    return v
