# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Node status: which pipeline node is up in the GUI's namespace, and what each is doing.

Looked at every ``status_period`` from the ROS graph; a node that comes up is handed to
``came_up(name)`` (the GUI then reads its settings), which returns False to be called
again at the next look.

A node is up when the graph lists it and its ``~/get_parameters`` server is matched to a
client of the GUI's (every pipeline node has rclpy's parameter services): matching is
DDS's own state, which a node leaves with its participant. The graph alone is not
enough: rmw_dds_common's graph cache can keep a node whose process has exited, for as
long as the GUI runs (it adds a participant back for any description of its nodes,
``ros_discovery_info``, it takes, also one taken after that participant has left), now
and then its services too, when the node exits on a loaded machine.
"""
from __future__ import annotations

import threading
import time
from typing import Callable, Dict, Optional

from rcl_interfaces.srv import GetParameters
from rclpy.node import Node

from samlfd_ros.nodes import interfaces
from samlfd_ros.ui.page import UiPage

__all__ = ['Activity', 'BRIDGE', 'EXECUTOR', 'NOT_REACHABLE', 'RECORDER', 'SERVER',
           'Status']

SERVER, BRIDGE, RECORDER, EXECUTOR = 'samlfd_server', 'sim_bridge', 'demo_recorder', 'executor'
#: what a down node's row says while the graph lists it
NOT_REACHABLE = 'listed in the graph, but its services are not reachable (starting, or exited)'


class Activity:
    """What each node is doing, in words, as the GUI last learnt it (thread-safe)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._text = {BRIDGE: '', RECORDER: 'idle', SERVER: 'no regions yet',
                      EXECUTOR: 'idle'}
        self.compute_started: Optional[float] = None   # [s] monotonic, while computing

    def set(self, name: str, text: str) -> None:
        """Say what node ``name`` is doing."""
        with self._lock:
            self._text[name] = text

    def get(self, name: str) -> str:
        """Return what node ``name`` is doing ('' when unknown)."""
        with self._lock:
            return self._text.get(name, '')


class Status:
    """The page's node table, from the graph of the GUI node's namespace."""

    def __init__(self, node: Node, page: UiPage, activity: Activity,
                 joint_state_age: Callable[[], Optional[float]],
                 came_up: Callable[[str], None]):
        self._node, self._page, self._activity = node, page, activity
        self._joint_state_age = joint_state_age
        self._came_up = came_up
        self._seen_up: Dict[str, bool] = {}
        # asked nothing: service_is_ready() says whether the node's server is matched
        self._probes = {n.node_name: node.create_client(
            GetParameters, interfaces.service(n.node_name, 'get_parameters'))
            for n in interfaces.NODES if n.in_pipeline}
        self.looks = 0  # how many looks have shown the table (the timer is running)

    def forget(self, name: str) -> None:
        """Treat node ``name`` as not seen, so its coming up is handled again."""
        self._seen_up[name] = False

    def look(self) -> None:
        """Look at the graph once and show every pipeline node's row."""
        try:
            namespace = self._node.get_namespace()
            names = {n for n, ns in self._node.get_node_names_and_namespaces()
                     if ns == namespace}
            matched = {name: c.service_is_ready() for name, c in self._probes.items()}
        except Exception:  # noqa: BLE001 - the context may be shutting down
            return
        rows = []
        for node in interfaces.NODES:
            if not node.in_pipeline:
                continue
            listed = node.node_name in names
            up = listed and matched[node.node_name]
            was = self._seen_up.get(node.node_name, False)
            self._seen_up[node.node_name] = up
            if up and not was:
                self._came_up(node.node_name)
            rows.append((node.node_name, up, self._doing(node.node_name) if up else
                         NOT_REACHABLE if listed else 'not running'))
        self._page.set_status(rows)
        self.looks += 1

    def _doing(self, name: str) -> str:
        text = self._activity.get(name)
        if name == BRIDGE:
            age = self._joint_state_age()
            stream = ('no joint states yet' if age is None else
                      'joint states streaming' if age < 1.0 else
                      f'no joint state for {age:.0f} s')
            return f'{text or "servos holding"}; {stream}'
        started = self._activity.compute_started
        if name == SERVER and started is not None:
            return f'{text} for {time.monotonic() - started:.0f} s'
        return text
