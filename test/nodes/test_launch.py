# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Tests for launch/samlfd.launch.py: it builds (full ROS installs) and names real executables."""
import ast
import importlib.util
from pathlib import Path
import re

import pytest

ROOT = Path(__file__).resolve().parents[2]
LAUNCH_FILE = ROOT / 'launch' / 'samlfd.launch.py'
EXPECTED = {'sim_bridge', 'demo_recorder', 'samlfd_server', 'executor'}


def _console_scripts():
    """{name: 'module:function'} of setup.py's NODES table, read with ast (not executed)."""
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == 'NODES' for t in node.targets):
            return ast.literal_eval(node.value)
    raise AssertionError('setup.py has no NODES table')


def _launch_nodes():
    """(executable, name) pairs of the launch file's NODES table, read with ast."""
    tree = ast.parse(LAUNCH_FILE.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == 'NODES' for t in node.targets):
            return ast.literal_eval(node.value)
    raise AssertionError('the launch file has no NODES table')


def test_launch_file_names_the_four_installed_executables():
    """The launch file starts exactly the four pipeline nodes, each an entry point of
    setup.py whose module exists, under its node name, whose config YAML exists."""
    nodes = _launch_nodes()
    scripts = _console_scripts()
    assert {exe for exe, _ in nodes} == EXPECTED
    for executable, name in nodes:
        assert executable in scripts, f'{executable} is not a console script of setup.py'
        module = scripts[executable].split(':')[0]
        assert importlib.util.find_spec(module) is not None, module
        assert (ROOT / 'config' / f'{name}.yaml').is_file(), name
        source = importlib.util.find_spec(module).origin
        assert re.search(rf"NODE_NAME = '{name}'", Path(source).read_text()), \
            f'{module} is not the node {name!r}'


def test_launch_description_builds_with_four_nodes():
    """On a full ROS 2 install, generate_launch_description() gives four Node actions and
    the use_sim_time argument (skipped where `launch` is not installed, as here)."""
    pytest.importorskip('launch')
    pytest.importorskip('launch_ros')
    from launch.actions import DeclareLaunchArgument
    from launch_ros.actions import Node
    spec = importlib.util.spec_from_file_location('samlfd_launch', LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    try:
        description = module.generate_launch_description()
    except LookupError as exc:  # PackageNotFoundError: the package is not in the index
        pytest.skip(f'samlfd_ros is not in the ament index: {exc}')
    nodes = [e for e in description.entities if isinstance(e, Node)]
    assert len(nodes) == 4
    args = [e for e in description.entities if isinstance(e, DeclareLaunchArgument)]
    assert [a.name for a in args] == ['use_sim_time']
