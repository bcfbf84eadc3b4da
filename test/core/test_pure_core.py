# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""The core stays pure: it imports with rclpy, MuJoCo and Pinocchio made unimportable."""
import subprocess
import sys
import textwrap


def test_core_imports_without_ros_mujoco_pinocchio():
    """samlfd_ros.core and the whole pipeline run where rclpy/mujoco/pinocchio cannot import."""
    code = textwrap.dedent('''
        import importlib.abc, sys
        BLOCKED = ('rclpy', 'mujoco', 'pinocchio', 'rosbags', 'std_msgs', 'nav_msgs')
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name.split('.')[0] in BLOCKED:
                    raise ImportError('blocked: ' + name)
        sys.meta_path.insert(0, Block())
        import numpy as np
        import samlfd_ros.core
        from samlfd_ros.core.framework import SAMLfD, SAMLfDConfig
        t = np.linspace(0, 1, 50)
        s = SAMLfD(np.column_stack([t, np.sin(3 * t)]),
                   SAMLfDConfig(points_per_dim=3, metric='sse'))
        s.compute_regions()
        print(s.reproduce_at(s.demo.start + 0.01).representation)
        assert not [m for m in sys.modules if m.split('.')[0] in BLOCKED]
    ''')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() in ('ja', 'lte', 'dmp')
