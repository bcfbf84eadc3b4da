# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Latency of samlfd_server's ~/reproduce, measured from another OS process over DDS.

Starts the `samlfd_server` console script as a child process on a DDS domain of its
own, publishes a demonstration (a 3-D reach, latched), computes regions, then calls
~/reproduce N times from this process with random new start points inside the grid
and prints p50 / p99 / max of the round trip in ms (target: p99 under 20 ms).

    .venv/bin/python bench/bench_reproduce_latency.py [--calls 500] [--metric frechet]
        [--samples 200] [--points-per-dim 9]
"""
import argparse
import gc
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np

# A domain of this run only, set before rclpy initialises; localhost-only discovery.
os.environ['ROS_DOMAIN_ID'] = str(200 + os.getpid() % 30)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from nav_msgs.srv import GetPlan  # noqa: E402
from rcl_interfaces.srv import GetParameters  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from samlfd_ros.nodes import conversions as cv  # noqa: E402
from samlfd_ros.nodes.common import LATCHED_QOS, RELIABLE_QOS  # noqa: E402

TARGET_P99_MS = 20.0


def demo_path(n_samples):
    """A 3-D reach of n_samples poses, 0.45 m long, in base_link."""
    s = np.linspace(0.0, 1.0, n_samples)
    positions = np.column_stack([0.4 + 0.25 * np.cos(0.5 * np.pi * s),
                                 0.25 * np.sin(0.5 * np.pi * s),
                                 0.3 + 0.1 * s])
    return positions, cv.arrays_to_path(positions, stamps=10.0 + 2.0 * s, stamp=12.0)


def call(executor, client, request, timeout):
    """One service call, spinning this process's executor until the answer is in.

    Not executor.spin_until_future_complete: in rclpy 7.1 every one of its spin_once
    rounds adds a wake() done-callback to the future; when the future completes, each
    becomes a task that wakes the executor again, so the next call starts with that many
    immediate wake-ups, spins that many more rounds, and the client busy-loops ever
    harder. Measured here it turned a 0.4 ms trivial round trip into 6-45 ms.
    """
    future = client.call_async(request)
    deadline = time.monotonic() + timeout
    while not future.done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=max(0.0, deadline - time.monotonic()))
    if not future.done():
        raise TimeoutError(f'{client.srv_name} did not answer within {timeout} s')
    return future.result()


def core_floor_ms(positions, args, half_width, n_calls):
    """Latencies [ms] of SAMLfD.reproduce_at alone, the floor under the service."""
    from samlfd_ros.core.framework import SAMLfD
    from samlfd_ros.nodes.common import load_node_defaults
    from samlfd_ros.nodes.samlfd_server import config_from_params

    values = dict(load_node_defaults('samlfd_server'), metric=args.metric,
                  points_per_dim=args.points_per_dim)
    config, _ = config_from_params(values)
    model = SAMLfD(positions, config)
    model.compute_regions()
    rng = np.random.default_rng(args.seed + 1)
    out = []
    for _ in range(n_calls):
        point = positions[0] + rng.uniform(-half_width, half_width, 3)
        t0 = time.perf_counter()
        model.reproduce_at(point)
        out.append((time.perf_counter() - t0) * 1e3)
    return np.array(out)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--calls', type=int, default=500)
    parser.add_argument('--metric', default='frechet')
    parser.add_argument('--samples', type=int, default=200, help='demonstration samples')
    parser.add_argument('--points-per-dim', type=int, default=9)
    parser.add_argument('--seed', type=int, default=0)
    args = parser.parse_args(argv)

    exe = os.path.join(os.path.dirname(sys.executable), 'samlfd_server')
    cmd = [exe, '--ros-args', '-p', f'metric:={args.metric}',
           '-p', f'points_per_dim:={args.points_per_dim}', '-p', 'auto_compute:=false',
           '-p', f'n_samples:={max(args.samples, 3)}', '--log-level', 'warn']
    print(f'ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]} ' + ' '.join(cmd))
    server = subprocess.Popen(cmd, env=dict(os.environ))
    rclpy.init()
    node = rclpy.create_node('bench_reproduce_client')
    # one executor for the whole run: rclpy.spin_until_future_complete(node, ...) would
    # add and remove the node on every call and time that too
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        demo_pub = node.create_publisher(Path, '/samlfd/demonstration', LATCHED_QOS)
        service_ms = []
        node.create_subscription(
            DiagnosticStatus, '/samlfd/reproduction_info',
            lambda msg: service_ms.extend(float(kv.value) for kv in msg.values
                                          if kv.key == 'service_ms'), RELIABLE_QOS)
        compute = node.create_client(Trigger, '/samlfd_server/compute_regions')
        reproduce = node.create_client(GetPlan, '/samlfd_server/reproduce')
        get_params = node.create_client(GetParameters, '/samlfd_server/get_parameters')
        for client in (compute, reproduce, get_params):
            if not client.wait_for_service(timeout_sec=30.0):
                raise RuntimeError(f'{client.srv_name} did not appear (server exit code '
                                   f'{server.poll()})')
        positions, path = demo_path(args.samples)
        demo_pub.publish(path)
        deadline = time.monotonic() + 30.0
        while True:  # until the latched demonstration has reached the server
            result = call(executor, compute, Trigger.Request(), timeout=120.0)
            if result.success or time.monotonic() > deadline:
                break
            time.sleep(0.1)
        if not result.success:
            raise RuntimeError(f'compute_regions failed: {result.message}')
        summary = json.loads(result.message)
        print(f'regions: {summary["grid_points"]} grid points, {args.metric}, '
              f'{args.samples}-sample demo, computed in {summary["wall_time_s"]:.2f} s; '
              f'shares {summary["shares"]}')

        # This client turns every 200-pose answer into ~1,400 Python objects, so CPython's
        # collector runs a full pass over the whole heap (rclpy, numpy, ...) about every
        # 50 calls, 20-50 ms each: that is this process's pause, not the server's. Freeze
        # what exists now (the long-lived heap); the answers are still collected.
        gc.collect()
        gc.freeze()
        rng = np.random.default_rng(args.seed)
        half_width = 0.25 * float(np.sum(np.linalg.norm(np.diff(positions, axis=0), axis=1)))
        request = GetPlan.Request()
        latencies_ms = []
        empty = 0
        for k in range(args.calls + 10):  # the first 10 are warm-up, not counted
            point = positions[0] + rng.uniform(-half_width, half_width, 3)
            p = request.start.pose.position
            p.x, p.y, p.z = (float(v) for v in point)
            t0 = time.perf_counter()
            plan = call(executor, reproduce, request, timeout=10.0).plan
            dt = (time.perf_counter() - t0) * 1e3
            if k >= 10:
                latencies_ms.append(dt)
                empty += len(plan.poses) == 0
        lat = np.array(latencies_ms)
        p50, p99, worst = np.percentile(lat, 50), np.percentile(lat, 99), lat.max()
        print(f'reproduce x {len(lat)}: p50 {p50:.2f} ms, p99 {p99:.2f} ms, '
              f'max {worst:.2f} ms, mean {lat.mean():.2f} ms ({empty} empty plans)')
        # the client's own part of each round trip: rclpy turning the answer into Python
        # objects (a C++ client or `ros2 service call` pays its own, different price)
        raw = serialize_message(plan)
        t0 = time.perf_counter()
        for _ in range(50):
            deserialize_message(raw, Path)
        unpack_ms = (time.perf_counter() - t0) / 50 * 1e3
        print(f'of which this Python client spends {unpack_ms:.2f} ms per answer making '
              f'the {len(plan.poses)}-pose Path into Python objects')
        executor.spin_once(timeout_sec=0.5)  # the last reports
        served = np.array(service_ms[10:])
        if served.size:
            print(f'inside the server (service_ms of reproduction_info): p50 '
                  f'{np.percentile(served, 50):.2f} ms, p99 {np.percentile(served, 99):.2f} ms')
        baseline = []
        params = GetParameters.Request(names=['metric'])
        for _ in range(200):
            t0 = time.perf_counter()
            call(executor, get_params, params, timeout=10.0)
            baseline.append((time.perf_counter() - t0) * 1e3)
        print('baseline, the trivial get_parameters service of the same server (executor + '
              f'DDS, tiny messages): p50 {np.percentile(baseline, 50):.2f} ms, '
              f'p99 {np.percentile(baseline, 99):.2f} ms')
        floor = core_floor_ms(positions, args, half_width, len(lat))
        print(f'the core alone (SAMLfD.reproduce_at in this process, same settings): '
              f'p50 {np.percentile(floor, 50):.2f} ms, p99 {np.percentile(floor, 99):.2f} ms '
              f'-> ROS round trip adds about {p50 - np.percentile(floor, 50):.2f} ms at p50')
        verdict = 'meets' if p99 < TARGET_P99_MS else 'MISSES'
        print(f'p99 {verdict} the {TARGET_P99_MS:g} ms target')
        return 0
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        if server.poll() is None:
            # SIGTERM, not SIGINT: a child of a background shell job inherits SIGINT as
            # ignored; rclpy turns SIGTERM into a clean shutdown as well
            server.send_signal(signal.SIGTERM)
            try:
                server.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                server.kill()
                server.wait()


if __name__ == '__main__':
    sys.exit(main())
