# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Fixtures shared by the node tests."""
import pytest
import rclpy


@pytest.fixture
def ctx():
    """A private rclpy context (on the module's own domain), shut down after the test."""
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    context.try_shutdown()
