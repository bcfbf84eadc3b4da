# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Exceptions of samlfd_ros.robot; each carries the offending values in its message."""
from samlfd_ros.core.errors import InvalidInputError, SamlfdError

__all__ = ['InvalidInputError', 'SamlfdError', 'UnreachableError']


class UnreachableError(SamlfdError, RuntimeError):
    """A pose (or a waypoint of a path) has no inverse-kinematics solution within tolerance.

    ``index`` is the first failing waypoint of a path, or None for a single pose.
    """

    def __init__(self, message: str, index=None):
        super().__init__(message)
        self.index = index
