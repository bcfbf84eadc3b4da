# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""samlfd_ros: similarity-aware multi-representational LfD (SAMLfD) for the UR5e on ROS 2.

Layers, dependencies pointing downward only:

- :mod:`samlfd_ros.core`: numpy / scipy / scikit-learn only (representations, metrics,
  SAMLfD framework); never imports rclpy, MuJoCo or Pinocchio.
- :mod:`samlfd_ros.robot`: Pinocchio kinematics and the MuJoCo UR5e; never imports rclpy.
- :mod:`samlfd_ros.nodes`: the rclpy adapters.
"""

__version__ = '0.1.0'
