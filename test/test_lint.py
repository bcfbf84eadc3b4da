# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""The linters a ROS user runs on an ament_python package: flake8, pep257, xmllint, copyright."""
from pathlib import Path
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

ROOT = Path(__file__).resolve().parent.parent
SOURCES = ['samlfd_ros', 'test', 'bench', 'setup.py', 'launch']


def python_files():
    for entry in SOURCES:
        path = ROOT / entry
        yield from ([path] if path.is_file() else sorted(path.rglob('*.py')))


@pytest.mark.linter
def test_flake8():
    """flake8 with ament_flake8's settings (99 columns, single quotes) finds nothing."""
    out = subprocess.run([sys.executable, '-m', 'flake8', *SOURCES], cwd=ROOT,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


@pytest.mark.linter
def test_pep257():
    """Docstrings follow pep257 as ament_pep257 configures it (its ignore list)."""
    out = subprocess.run(
        [sys.executable, '-m', 'pydocstyle', '--match=(?!_).*\\.py',
         '--add-ignore=D100,D101,D102,D103,D104,D105,D106,D107,D203,D212,D404',
         'samlfd_ros'], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


@pytest.mark.linter
def test_package_xml_is_valid_format_3():
    """package.xml is well-formed, format 3, and declares ament_python with real keys."""
    root = ET.parse(ROOT / 'package.xml').getroot()
    assert root.tag == 'package' and root.get('format') == '3'
    assert root.findtext('name') == 'samlfd_ros'
    assert root.find('export/build_type').text == 'ament_python'
    deps = {e.text for e in root if e.tag.endswith('depend')}
    for key in ('rclpy', 'nav_msgs', 'std_srvs', 'sensor_msgs', 'trajectory_msgs',
                'visualization_msgs', 'diagnostic_msgs', 'python3-numpy', 'python3-scipy',
                'python3-sklearn'):
        assert key in deps, key


@pytest.mark.linter
def test_copyright_and_license_headers():
    """Every Python source starts with a copyright line and the BSD-3-Clause licence id."""
    missing = [str(p.relative_to(ROOT)) for p in python_files()
               if 'Copyright' not in p.read_text()[:400]
               or 'BSD-3-Clause' not in p.read_text()[:400]]
    assert not missing, f'no copyright/licence header: {missing}'
