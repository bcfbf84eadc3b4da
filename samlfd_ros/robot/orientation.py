# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Tool orientations along a reproduced path.

Quaternions are in ROS order (x, y, z, w), unit norm; paths are time-first: positions
(T, 3) [m], quaternions (T, 4). The path parameter is the normalised arc length
s in [0, 1] of the positions (the paper's choice: orientation follows the distance travelled,
not the sample index), falling back to the normalised sample index for a path that does not
move.
"""
import numpy as np
from scipy.spatial.transform import Rotation

from samlfd_ros.core.validation import as_float_array

from ._checks import unit_quaternions
from .errors import InvalidInputError


def normalized_arc_length(positions) -> np.ndarray:
    """Return s (T,), the normalised arc length of positions (T, d).

    s is the cumulative path length divided by the total, s[0] = 0, s[-1] = 1. A path of
    zero length gets the normalised sample index instead.
    """
    positions = as_float_array('positions', positions, ndim=2)
    n_points = positions.shape[0]
    if n_points < 2:
        raise InvalidInputError(f'positions needs at least 2 rows, got {positions.shape}')
    seg = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    total = seg.sum()
    if total <= 1e-12:
        return np.linspace(0.0, 1.0, n_points)
    s = np.concatenate([[0.0], np.cumsum(seg)]) / total
    s[-1] = 1.0
    return s


def slerp(q0, q1, s) -> np.ndarray:
    """Spherical linear interpolation from q0 to q1 (x, y, z, w) at parameters s (T,) in [0, 1].

    Takes the shorter arc (q1 is flipped when q0 . q1 < 0); returns (T, 4) unit quaternions.
    """
    q0 = unit_quaternions('q0', q0, ndim=1)
    q1 = unit_quaternions('q1', q1, ndim=1)
    s = as_float_array('s', s, ndim=1)[:, None]
    dot = float(np.dot(q0, q1))
    if dot < 0.0:
        q1, dot = -q1, -dot
    omega = np.arccos(min(dot, 1.0))
    if omega < 1e-8:
        out = (1.0 - s) * q0 + s * q1
    else:
        out = (np.sin((1.0 - s) * omega) * q0 + np.sin(s * omega) * q1) / np.sin(omega)
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def slerp_along_path(positions, q_start, q_end) -> np.ndarray:
    """Return orientations (T, 4) turning from q_start to q_end along a path.

    The turn is uniform in normalised arc length of positions (T, 3).
    """
    return slerp(q_start, q_end, normalized_arc_length(positions))


def keep_demo_profile(demo_quats, positions=None, q_start=None, q_end=None) -> np.ndarray:
    """Orientations (T, 4) that keep the demonstration's own orientation profile.

    With neither ``q_start`` nor ``q_end`` the demonstration's quaternions are returned
    (normalised, signs made continuous). Otherwise the profile is re-anchored: it is
    first rotated so that it starts at ``q_start`` (default: the demonstration's start), then
    the remaining mismatch at the end against ``q_end`` (default: what the rotated profile
    reaches) is removed gradually, as the fraction s of the path: with
    A(s) = R_start R_demo(0)^-1 R_demo(s), the result is R(s) = A(s) exp(s log(A(1)^-1 R_end)).
    s is the normalised arc length of ``positions`` (T, 3) when given (the reproduced path),
    else of the sample index.
    """
    demo = unit_quaternions('demo_quats', demo_quats, ndim=2)
    n_points = demo.shape[0]
    if n_points < 2:
        raise InvalidInputError(f'demo_quats needs at least 2 rows, got {demo.shape}')
    if positions is None:
        s = np.linspace(0.0, 1.0, n_points)
    else:
        positions = as_float_array('positions', positions, shape=(None, 3))
        if positions.shape[0] != n_points:
            raise InvalidInputError(f'positions has {positions.shape[0]} rows, demo_quats has '
                                    f'{n_points}; expected one position per quaternion')
        s = normalized_arc_length(positions)
    rot_demo = Rotation.from_quat(demo)
    rot_start = rot_demo[0] if q_start is None else Rotation.from_quat(
        unit_quaternions('q_start', q_start, ndim=1))
    profile = rot_start * rot_demo[0].inv() * rot_demo
    if q_end is not None:
        rot_end = Rotation.from_quat(unit_quaternions('q_end', q_end, ndim=1))
        mismatch = (profile[-1].inv() * rot_end).as_rotvec()
        profile = profile * Rotation.from_rotvec(s[:, None] * mismatch[None, :])
    return continuous_signs(profile.as_quat())


def continuous_signs(quats) -> np.ndarray:
    """Flip quaternions (T, 4) so that consecutive ones have a non-negative dot product.

    q and -q are the same rotation; a sign jump would break interpolation downstream.
    """
    quats = unit_quaternions('quats', quats, ndim=2)
    flips = np.where(np.einsum('ij,ij->i', quats[:-1], quats[1:]) < 0.0, -1.0, 1.0)
    return quats * np.concatenate([[1.0], np.cumprod(flips)])[:, None]
