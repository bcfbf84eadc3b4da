# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Waiting helper shared by the GUI tests (imported by module name)."""
import threading
import time


def wait_for(predicate, timeout=10.0):
    """Return True as soon as predicate() holds (looked at every 20 ms), False at timeout."""
    deadline = time.monotonic() + timeout
    ticks = threading.Event()  # never set: its wait() is the pause between looks
    while not predicate():
        if time.monotonic() > deadline:
            return False
        ticks.wait(0.02)
    return True
