# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Fixtures shared by the node tests."""
import os
import sys
import tempfile

import pytest
import rclpy


@pytest.fixture
def ctx():
    """A private rclpy context (on the module's own domain), shut down after the test."""
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    context.try_shutdown()


class NodeLog:
    """Node log lines as rcutils writes them to file descriptor 2, read without loss.

    pytest's capfd reads its file and then truncates it, so a line another thread
    writes between the two is dropped. Here fd 2 points at a private file for the
    test and is only ever read with pread, so nothing written is lost.
    """

    def __init__(self):
        self._file = tempfile.TemporaryFile()
        sys.stderr.flush()
        self._saved = os.dup(2)
        os.dup2(self._file.fileno(), 2)

    @property
    def text(self) -> str:
        size = os.fstat(self._file.fileno()).st_size
        return os.pread(self._file.fileno(), size, 0).decode(errors='replace')

    def close(self) -> None:
        os.dup2(self._saved, 2)
        os.close(self._saved)
        sys.stderr.write(self.text)  # into pytest's capture: shown if the test fails
        self._file.close()


@pytest.fixture
def node_log():
    """Start reading the node log; call it in the test body (pytest re-points fd 2 when
    the test's call phase begins, so a redirect made at fixture set-up would not hold)."""
    logs = []

    def start() -> NodeLog:
        logs.append(NodeLog())
        return logs[-1]

    yield start
    for log in reversed(logs):
        log.close()
