# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Single-demonstration LfD representations and their registry.

Built in: ``'lte'`` (Laplacian trajectory editing), ``'ja'`` (jerk-accuracy), ``'dmp'``
(dynamic movement primitive). Add your own without editing the core::

    from samlfd_ros.core.representations import Representation, register

    class Straight(Representation):
        name = 'straight'
        def _fit(self, X):
            self.T = len(X)
        def _reproduce(self, initial, final):
            return np.linspace(initial, final, self.T)

    register(Straight)
"""
from typing import Dict, Type

from .base import LinearRepresentation, Representation
from .dmp import DMP
from .ja import JA
from .lte import LTE
from ..errors import InvalidInputError

REPRESENTATIONS: Dict[str, Type[Representation]] = {'lte': LTE, 'ja': JA, 'dmp': DMP}


def register(cls: Type[Representation], name: str = None, overwrite: bool = False):
    """Add a Representation subclass to the registry under ``name`` (default cls.name)."""
    if not (isinstance(cls, type) and issubclass(cls, Representation)):
        raise InvalidInputError(f'{cls!r} is not a Representation subclass')
    key = name or cls.name
    if key in REPRESENTATIONS and not overwrite and REPRESENTATIONS[key] is not cls:
        raise InvalidInputError(
            f'a representation named {key!r} is already registered (pass overwrite=True)')
    REPRESENTATIONS[key] = cls
    return cls


def create(name: str, **params) -> Representation:
    """Instantiate the registered representation ``name`` with its parameters."""
    try:
        cls = REPRESENTATIONS[name]
    except KeyError:
        raise InvalidInputError(
            f'unknown representation {name!r}; valid: {sorted(REPRESENTATIONS)}') from None
    try:
        return cls(**params)
    except TypeError as exc:
        raise InvalidInputError(f'bad parameters for representation {name!r}: {exc}') from exc


def available() -> list:
    """Names of the registered representations."""
    return sorted(REPRESENTATIONS)


__all__ = ['DMP', 'JA', 'LTE', 'LinearRepresentation', 'REPRESENTATIONS', 'Representation',
           'available', 'create', 'register']
