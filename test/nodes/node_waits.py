# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Polling helper shared by the in-process node tests (imported by module name)."""
import time


def wait_for(predicate, timeout=10.0):
    """Poll predicate every 10 ms until it is true or timeout [s] passes; its last value."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()
