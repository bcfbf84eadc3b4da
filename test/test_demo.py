# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""The end-to-end demo (samlfd-demo) in a reduced form, then again from its own bag."""
import json
import os
from pathlib import Path
import shutil
import subprocess
import sys

import numpy as np
import pytest
from rosbags.rosbag2 import Reader

from samlfd_ros.demo_report import REQUIRED_EXECUTION_FIELDS, REQUIRED_FIELDS

pytestmark = [pytest.mark.ros, pytest.mark.slow]

PNG_MAGIC = b'\x89PNG\r\n\x1a\n'
EXE = shutil.which('samlfd-demo', path=str(Path(sys.executable).parent))


def run_demo(out: Path, *extra):
    """Run samlfd-demo as a user does, in its own process; return its report.json."""
    cmd = [EXE, '--out', str(out), '--grid', '3', '--rate-factor', '2',
           '--domain-id', os.environ['ROS_DOMAIN_ID'], *extra]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=400)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert 'took' in proc.stdout and 'report.md' in proc.stdout
    return json.loads((out / 'report.json').read_text()), proc.stdout


@pytest.fixture(scope='module')
def taught(tmp_path_factory):
    out = tmp_path_factory.mktemp('demo') / 'taught'
    return run_demo(out, '--executions', '1')[0], out


def test_reduced_demo_report(taught):
    """A taught run writes a bag that opens, regions for each representation, and one
    successful execution with tool0 RMS error under 5 mm; report.json has every field."""
    report, out = taught
    for key in REQUIRED_FIELDS:
        assert key in report, key
    with Reader(report['bag']) as reader:
        topics = {c.topic: c.msgcount for c in reader.connections}
        stamps = {c.topic: np.array([t for _, t, _ in reader.messages(connections=[c])])
                  for c in reader.connections if c.topic in ('/joint_states', '/tcp_pose')}
    # Nothing lost: both streams recorded without a gap, sample for sample. (How many
    # there are depends on how fast the loaded machine simulated the teaching, not on
    # the recorder: 98 to 775 have been seen for the same 1.5 s of wall time.) The sim
    # publishes both with one stamp per step; each stream has its own intake thread, so
    # they start and stop recording a thread wake-up apart (3 samples have been seen at
    # 500 samples per wall second): where both record, they hold the same stamps.
    assert topics.get('/joint_states', 0) >= 20 and topics.get('/tcp_pose', 0) >= 20, topics
    for topic, t in stamps.items():
        assert np.max(np.diff(t)) <= 3 * 4e6, (topic, np.max(np.diff(t)))  # 250 Hz
    js, tcp = stamps['/joint_states'], stamps['/tcp_pose']
    lo, hi = max(js[0], tcp[0]), min(js[-1], tcp[-1])
    both = [t[(t >= lo) & (t <= hi)] for t in (js, tcp)]
    assert np.array_equal(both[0], both[1]), topics
    assert len(both[0]) >= 0.9 * max(len(js), len(tcp)), topics
    assert topics.get('/samlfd/demonstration') == 1
    assert set(report['regions']['shares']) >= {'ja', 'lte', 'dmp'}
    assert abs(sum(report['regions']['shares'].values()) - 1) < 1e-3
    outright = report['regions']['untied_shares']
    assert abs(sum(outright.values()) - 1) < 1e-3
    assert report['regions']['tied_share'] == outright['tied']
    assert report['regions']['degenerate'] is False
    md = (out / 'report.md').read_text()
    assert 'won outright by' in md and '## Why this metric' in md and 'PCM' in md
    runs = report['executions']
    assert len(runs) == 1
    for key in REQUIRED_EXECUTION_FIELDS:
        assert key in runs[0], key
    assert runs[0]['success'] is True
    assert runs[0]['rms_error_m'] < 0.005
    assert runs[0]['representation'] in ('ja', 'lte', 'dmp')
    # the server's live answer equals its saved result, reloaded in the demo
    assert runs[0]['representation'] == runs[0]['saved_model_representation']
    # robot-aware: the regions were checked on the arm, and an infeasible point (when
    # the small grid has one) was refused with the reasons while nothing moved
    assert report['regions']['feasibility_checked'] is True
    if report['regions']['infeasible_share'] > 0:
        refusal = report['refusal']
        assert refusal['success'] is True, refusal
        assert 'no representation can be executed' in refusal['message']
    assert (out / 'report.md').read_text().startswith('# SAMLfD demo report')


def test_every_image_is_a_valid_png(taught):
    """Every figure the demo lists is a PNG of non-trivial size."""
    report, out = taught
    names = {Path(f).name for f in report['figures']}
    assert {'regions_voxels.png', 'regions_slices.png', 'similarity_maps.png',
            'reproductions.png', 'execution_1.png'} <= names
    for f in report['figures']:
        data = Path(f).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 5000, f


def test_from_bag_gives_the_same_choice(taught, tmp_path):
    """--from-bag replays the recorded bag and picks the same representation there."""
    report, _ = taught
    point = report['executions'][0]['point']
    again, stdout = run_demo(tmp_path / 'replayed', '--from-bag', report['bag'],
                             '--points', *map(str, point))
    assert 'replaying' in stdout
    assert again['executions'][0]['representation'] == report['executions'][0][
        'representation']
    assert again['executions'][0]['success'] is True
    assert again['regions']['shares'] == report['regions']['shares']
