# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""No node outlives the program that started it (samlfd_ros.system.processes).

A starter program (a child of the test) starts the executor with NodeProcesses, says
its pid, and waits. Killed outright (SIGKILL: no clean-up of its own can run), the
kernel interrupts the node (PR_SET_PDEATHSIG); ended by SIGTERM (``timeout``, a CI
cancelling a job), the starter stops its nodes by the one stop policy, as on Ctrl-C.
The test waits for the node process to be gone (the event), at most 20 s.
"""
import os
import signal
import subprocess
import sys
import textwrap

import pytest

from node_waits import wait_for

pytestmark = pytest.mark.ros

STARTER = textwrap.dedent('''
    import sys, threading
    from samlfd_ros.system import NodeProcesses
    from samlfd_ros.system.processes import interrupt_on_sigterm
    if sys.argv[3] == 'sigterm':
        interrupt_on_sigterm()
    try:
        with NodeProcesses(sys.argv[1], int(sys.argv[2])) as procs:
            node = procs.start('executor')
            print(node.popen.pid, flush=True)
            threading.Event().wait()
    except KeyboardInterrupt:
        report = procs.stop()
        print('stopped', report.killed, report.exit_codes, flush=True)
''')


def alive(pid):
    """True while pid is a running (not zombie) process."""
    try:
        with open(f'/proc/{pid}/stat') as f:
            return f.read().rsplit(')', 1)[1].split()[0] != 'Z'
    except OSError:
        return False


def start_starter(tmp_path, how):
    starter = subprocess.Popen(
        [sys.executable, '-c', STARTER, str(tmp_path), os.environ['ROS_DOMAIN_ID'], how],
        stdout=subprocess.PIPE, text=True)
    node_pid = int(starter.stdout.readline())
    assert alive(node_pid)
    log = tmp_path / 'executor.log'
    assert wait_for(lambda: 'ready' in log.read_text(errors='replace'), 60.0), \
        log.read_text(errors='replace')
    return starter, node_pid, log


@pytest.mark.skipif(not sys.platform.startswith('linux'), reason='PR_SET_PDEATHSIG is Linux')
def test_a_killed_starter_takes_its_nodes_with_it(tmp_path):
    starter, node_pid, log = start_starter(tmp_path, 'plain')
    starter.kill()
    starter.wait()
    try:
        assert wait_for(lambda: not alive(node_pid), 20.0), 'the node outlived its starter'
    finally:
        if alive(node_pid):  # an orphan would disturb the tests after this one
            os.kill(node_pid, signal.SIGKILL)
    text = log.read_text(errors='replace')
    assert 'Traceback' not in text, text


def test_sigterm_stops_the_nodes_as_ctrl_c_does(tmp_path):
    starter, node_pid, log = start_starter(tmp_path, 'sigterm')
    starter.send_signal(signal.SIGTERM)
    out, _ = starter.communicate(timeout=30.0)
    assert out.startswith('stopped ()'), out  # nothing had to be killed
    assert "'executor': 0" in out, out
    assert not alive(node_pid)
