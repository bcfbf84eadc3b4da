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

from samlfd_ros import demo_docs
from samlfd_ros.core.labels import INCONCLUSIVE, NONE, TIED
from samlfd_ros.demo import Execution
from samlfd_ros.demo_report import (execution_figure, execution_segments,
                                    REQUIRED_EXECUTION_FIELDS, REQUIRED_FIELDS)

pytestmark = [pytest.mark.ros, pytest.mark.slow]

PNG_MAGIC = b'\x89PNG\r\n\x1a\n'
EXE = shutil.which('samlfd-demo', path=str(Path(sys.executable).parent))
ROOT = Path(__file__).resolve().parents[1]
#: [-] share of the grid points that both runs decide (a class of its own: a representation
#: winning by the 10 % rule, or infeasible) but decide differently, allowed. Where two
#: representations lie within the 10 % rule, which wins follows sub-millimetre and
#: few-millisecond differences of the taught motion (the simulation's pace under load);
#: a decided point changes its class only when behaviour changes. The runs measured are
#: in bench/RESULTS.md.
DECIDED_DISAGREEMENT = 0.02
#: [-] how far a fresh run's share of undecided points may lie from the committed one's.
SHARE_TOLERANCE = 0.08


def run_demo(out: Path, *extra):
    """Run samlfd-demo as a user does, in its own process; return its report.json.

    The settings are config/demo.yaml's (those of the committed docs/demo_summary.json)
    but for one execution.
    """
    cmd = [EXE, '--out', str(out), '--domain-id', os.environ['ROS_DOMAIN_ID'], *extra]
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


@pytest.mark.stress  # a second whole demo run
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


def _constructed_execution():
    """An execution as the demo logs it: at rest at the previous goal 60 mm away, the
    approach (a straight chord to the plan's start), the 1 s path along x, the settle.

    Trajectory stamped 10.0 s, approach 0.5 s, duration 1.5 s; tool0 sampled every 4 ms
    from 9.8 s to 12.2 s, 1 mm off the plan (in z) while tracking.
    """
    planned = np.column_stack([np.linspace(0.3, 0.5, 50), np.full(50, -0.5), np.full(50, 0.4)])
    previous_goal = planned[0] + [0.0, 0.06, 0.0]
    t = np.arange(9.8, 12.2, 0.004)
    s = np.clip((t - 10.0) / 0.5, 0.0, 1.0)[:, None]               # approach progress
    u = np.clip((t - 10.5) / 1.0, 0.0, 1.0)[:, None]               # path progress
    xyz = previous_goal + s * (planned[0] - previous_goal) + u * (planned[-1] - planned[0])
    xyz[(t >= 10.5) & (t <= 11.5), 2] += 0.001
    nan = float('nan')
    return Execution(
        point=tuple(planned[0]), representation='ja', similarity=0.9, region='ja',
        classifier_agreed=True, saved_model_representation='ja', success=True,
        message='done', rms_error_m=0.001, max_error_m=0.001, final_error_m=0.0,
        duration_s=1.5, ik_max_position_error_m=0.0, ik_max_orientation_error_rad=nan,
        planned=planned, executed=np.column_stack([t, xyz]), trajectory_start_s=10.0,
        approach_duration_s=0.5), t


def test_the_approach_is_apart_and_only_judged_samples_are_drawn_as_executed():
    """The execution figure draws the arm's move from the previous goal (up to 60 mm from
    the plan) apart, in its own style and label; the executed tool0 line holds exactly
    the samples stamped in the window the executor judged (start + approach to start +
    duration), each within the 1 mm the title reports; the samples split without loss."""
    run, t = _constructed_execution()
    seg = execution_segments(run)
    judged = (t >= 10.5) & (t <= 11.5)
    np.testing.assert_array_equal(seg['judged'][:, 0], t[judged])
    np.testing.assert_array_equal(seg['approach'][:, 0], t[t < 10.5])
    np.testing.assert_array_equal(seg['settle'][:, 0], t[t > 11.5])
    fig = execution_figure(run, 2)
    lines = {line.get_label(): line for line in fig.axes[0].get_lines()}
    executed = next(v for k, v in lines.items() if k.startswith('executed tool0'))
    approach = next(v for k, v in lines.items() if k.startswith('approach'))
    xs, ys, zs = executed.get_data_3d()
    drawn = np.column_stack([xs, ys, zs])
    np.testing.assert_array_equal(drawn, run.executed[judged, 1:])
    # every drawn executed sample is within the reported max of the plan (the oracle: the
    # exact distance to the planned polyline's segments)
    a, b = run.planned[:-1], run.planned[1:]
    along = np.einsum('nsk,sk->ns', drawn[:, None] - a[None], b - a) / np.sum((b - a) ** 2, 1)
    foot = a[None] + np.clip(along, 0.0, 1.0)[..., None] * (b - a)[None]
    off = np.min(np.linalg.norm(drawn[:, None] - foot, axis=2), axis=1)
    assert np.max(off) <= run.max_error_m + 1e-9
    ax_, ay_, az_ = approach.get_data_3d()
    far = np.linalg.norm(np.column_stack([ax_, ay_, az_]) - run.planned[0], axis=1)
    assert np.max(far) > 0.05  # the approach is the 60 mm chord, drawn apart
    assert approach.get_linestyle() != executed.get_linestyle()
    assert 'RMS 1.00 mm' in fig.axes[0].get_title()


def test_readme_sample_output_is_what_the_code_prints_for_the_committed_summary():
    """README's sample-output block is exactly the closing text the current code renders
    from docs/demo_summary.json: a change of the printed format, or a hand edit of the
    block, fails until `make docs` runs again."""
    summary = json.loads((ROOT / demo_docs.SUMMARY).read_text())
    readme = (ROOT / 'README.md').read_text()
    assert demo_docs.current_block(readme) == demo_docs.readme_block(summary)
    assert summary['output'].startswith('output/') and not Path(summary['bag']).is_absolute()
    for name in demo_docs.PICTURES:
        assert f'](docs/{name})' in readme, name


def test_a_fresh_run_decides_the_grid_points_as_committed(taught):
    """The taught run (config/demo.yaml's settings, one execution: the regions are
    computed before any execution) gives every grid point that it and the committed run
    (docs/demo_summary.json) both decide the committed class, within
    DECIDED_DISAGREEMENT, and leaves about as many undecided: a change of behaviour
    fails until `make docs`. Undecided: inconclusive by the 10 % rule, tied, or none."""
    report, _ = taught
    summary = json.loads((ROOT / demo_docs.SUMMARY).read_text())
    same = {k: v for k, v in report['settings'].items()
            if k not in ('out', 'domain_id', 'executions')}
    committed = {k: v for k, v in summary['settings'].items() if k != 'executions'}
    assert json.loads(json.dumps(same)) == committed, 'config/demo.yaml changed: make docs'
    then = summary['regions']['point_classes']
    fresh = demo_docs.point_classes(report)
    assert len(fresh) == len(then) == summary['regions']['grid_points']
    undecided = {INCONCLUSIVE, TIED, NONE}
    both = [(k, a, b) for k, (a, b) in enumerate(zip(fresh, then))
            if a not in undecided and b not in undecided]
    differ = [(k, a, b) for k, a, b in both if a != b]
    assert len(both) > len(then) / 2, 'most of the grid must be decided in both runs'
    # what was taught, for a failure: a teaching the load bent, or a change of behaviour
    taught_as = (f"taught: {report['recorder']}; demonstration {report['demonstration']}; "
                 f"regions {report['regions']['text']}")
    assert len(differ) <= DECIDED_DISAGREEMENT * len(then), (differ, taught_as)
    share = [np.mean([c in undecided for c in classes]) for classes in (fresh, then)]
    assert abs(share[0] - share[1]) <= SHARE_TOLERANCE, (share, taught_as)
    # the committed classes are those of the committed outright shares
    for name, value in summary['regions']['untied_shares'].items():
        if name in summary['settings']['representations'] or name == 'infeasible':
            decided = np.mean([c == name for c in then])
            assert decided <= value + 1e-3, (name, decided, value)
