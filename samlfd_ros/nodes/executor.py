# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""executor: drive the arm along a reproduced path and report how well it followed.

Interfaces (docs/ARCHITECTURE.md section 2):

    /samlfd/reproduction (nav_msgs/Path)          tool0 positions (and orientations) to follow
    /samlfd/joint_reproduction (trajectory_msgs/JointTrajectory)   a joint-space skill's
                                                  plan: joints to follow, no IK
    /joint_states (sensor_msgs/JointState)        IK seed and execution monitoring
    /scaled_joint_trajectory_controller/joint_trajectory (trajectory_msgs/JointTrajectory)
    /samlfd/execution_result (diagnostic_msgs/DiagnosticStatus)   one per execution or
                                                  ~/execute, done or refused
    /samlfd/executor_state (diagnostic_msgs/DiagnosticStatus, latched)   on every change:
                                                  'idle' or 'executing', and the latest
                                                  plan held (plan_space task or joint, its
                                                  header stamp [ns], poses or points)
    ~/execute (std_srvs/Trigger)                  execute the latest plan; answers when done

Nothing moves unasked: a plan (a tool path or a joint path) is stored, and ~/execute runs
the latest one, whichever kind came last. With
auto_execute true (off by default: a ~/reproduce is a query) a path also runs on arrival,
so the arm moves on every reproduce; a latched path published before this node started
is only stored even then (a restarted executor must not replay an old motion by itself).
Paths are taken from latched (transient-local) publishers, such as the server's, and from
plain reliable volatile ones (ros2 topic pub): two subscriptions, one of each durability,
a plan that arrives on both taken once (qos.REPRODUCTION_LIVE_QOS says why); joint paths
likewise on their own topic. A joint-space skill's reproduction comes as both: the
JointTrajectory and its FK tool path on the Path topic, with the same header stamp. They
are one plan, the joint one: a Path stamped (non-zero) as the joint plan held is not taken,
and a joint plan replaces a held Path of its stamp. Topics do not keep their order between
them, so with auto_execute the Path can come first and start an execution: its joint plan,
arriving while the Path is planned or waits for a joint state, is taken in its place; one
arriving after the Path's trajectory was sent is held, not refused as busy (the arm already
runs the same reproduction).

Planning is samlfd_ros.robot.execution.plan_execution (pure of rclpy), before anything
moves: the path is checked (not empty, finite, in frame_id), given orientations by
orientation_mode ('path' the Path's own, which the server fills by slerp from the
demonstration's start to end orientation; 'slerp' between the Path's first and last by
normalised arc length; 'fixed' the fixed_orientation parameter), solved by path IK seeded
from the latest joint state (matched by name; the first failing waypoint refuses the whole
path) and timed within the UR5e's limits scaled by speed_scale, after an approach from the
current joint state when it is not at the first waypoint.

A joint path is planned by samlfd_ros.robot.execution.plan_joint_execution: no IK and so no
branch question. Its joints are matched by name (a JointTrajectory naming other joints, or
not all of the arm's, is refused), checked (finite, within the joint limits) and timed as a
tool path's IK solution is, within the UR5e's limits scaled by speed_scale (the points'
time_from_start are not used: the arm's limits and speed_scale set the pace).

Execution: the trajectory's header stamp is the joint states' clock now + start_delay,
so the controller (sim_bridge, or ros2_control's joint_trajectory_controller) starts it
at a known time of the clock that stamps /joint_states; the executor never needs to share
that clock. "Now" is the latest stamp carried forward by the wall time since it arrived,
at the rate that clock runs (measured from the stream: a simulation at rate_factor 2, or
one the machine slows, runs at another rate than the wall), so a joint state that waited
in a loaded machine does not make the trajectory due before it arrives. Each joint
state received meanwhile is kept; when the stamps pass the end + settle_time, tool0 is
computed from the measured joints with Pinocchio FK and compared with the planned tool0
path at the same time (t = stamp - start): max and RMS over the path (the approach
excluded), and the final error against the last waypoint. A joint path is judged in joint
space (the largest joint's error at each sample, against joint_path_tolerance and
joint_goal_tolerance [rad]) and reported in both: rad and tool0 mm. A joint state stream that stops
for joint_state_timeout (wall clock) meanwhile ends the execution at once, reported with
the trajectory time of its last sample: the arm, or its driver, is gone.

Threading: joint states are taken by a thread of their own (intake.TopicIntake: at 250
Hz an executor callback costs a good part of a core), so they keep flowing while an
execution waits; the execution itself runs in a worker thread. ~/execute requests are
answered in order, one execution at a time, through a bounded queue (service_queue:
beyond execute_queue waiting, a request is refused with the reason); a path arriving
while one runs is stored, not run.

Positions (T, 3) [m] in base_link, quaternions (T, 4) x, y, z, w, joints (T, 6) [rad],
times [s]; all time-first.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import sys
import threading
import time
from typing import List, Optional, Tuple

from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Path
import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.duration import Duration
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from samlfd_ros.core import reports
from samlfd_ros.nodes import conversions as cv
from samlfd_ros.nodes import interfaces
from samlfd_ros.nodes.common import run_node
from samlfd_ros.nodes.intake import TopicIntake
from samlfd_ros.nodes.params import (declare_params, FROM_CONFIG, node_specs, ParamSpec,
                                     read_settings, settings_class, validate_params)
from samlfd_ros.nodes.qos import (COMMAND_QOS, EVENT_QOS, REPRODUCTION_LIVE_QOS, STATE_QOS,
                                  STREAM_QOS)
from samlfd_ros.nodes.service_queue import ServiceQueue
from samlfd_ros.robot.execution import (joint_tracking_errors, ORIENTATION_MODES,
                                        plan_execution, plan_joint_execution, ToolPath,
                                        tracking_errors)

NODE_NAME = 'executor'

#: Parameters: topic and frame names from the ROS contract (interfaces), everything
#: else from config/executor.yaml.
PARAMS = [
    ParamSpec('reproduction_topic', interfaces.REPRODUCTION,
              'Path input (nav_msgs/Path, reliable; latched and volatile publishers)',
              read_only=True),
    ParamSpec('joint_reproduction_topic', interfaces.JOINT_REPRODUCTION,
              'Joint path input (trajectory_msgs/JointTrajectory, reliable; latched and '
              'volatile publishers), executed without IK', read_only=True),
    ParamSpec('joint_states_topic', interfaces.JOINT_STATES, 'Joint state input',
              read_only=True),
    ParamSpec('trajectory_topic', interfaces.TRAJECTORY,
              'Trajectory output (trajectory_msgs/JointTrajectory)', read_only=True),
    ParamSpec('result_topic', interfaces.EXECUTION_RESULT,
              'Result output (diagnostic_msgs/DiagnosticStatus)', read_only=True),
    ParamSpec('state_topic', interfaces.EXECUTOR_STATE, 'State output: idle or executing, '
              'and the path ~/execute runs (diagnostic_msgs/DiagnosticStatus, latched)',
              read_only=True),
    ParamSpec('frame_id', interfaces.BASE_FRAME, 'The frame paths must be in (empty = this '
              'frame)', read_only=True),
    ParamSpec('robot', FROM_CONFIG, 'Robot model for IK and FK', choices=('ur5e', 'ur5'),
              read_only=True),
    ParamSpec('auto_execute', FROM_CONFIG, 'Execute a path as soon as it arrives: the arm '
              'moves on every reproduce (else a path runs on ~/execute)'),
    ParamSpec('orientation_mode', FROM_CONFIG, "Tool orientation: 'path' (the Path's own), "
              "'slerp' (first to last by arc length) or 'fixed' (fixed_orientation)",
              choices=ORIENTATION_MODES),
    ParamSpec('fixed_orientation', FROM_CONFIG, "Tool orientation of 'fixed' mode, "
              'quaternion x, y, z, w in frame_id'),
    ParamSpec('speed_scale', FROM_CONFIG, 'Fraction of the joint velocity limits used '
              '(accelerations scale with its square) [-]', range=(0.01, 1.0, 0.0)),
    ParamSpec('max_joint_step', FROM_CONFIG, 'Largest joint change between consecutive '
              'waypoints; more means an IK branch flip and refuses the path [rad]',
              range=(0.01, 3.2, 0.0)),
    ParamSpec('approach_tolerance', FROM_CONFIG, 'An approach segment is added when a joint '
              'is further than this from the first waypoint [rad]', range=(1e-6, 1.0, 0.0)),
    ParamSpec('start_delay', FROM_CONFIG, 'The trajectory starts this long after the latest '
              'joint state stamp, so that it arrives before it is due [s]',
              range=(0.0, 10.0, 0.0)),
    ParamSpec('settle_time', FROM_CONFIG, 'Monitoring continues this long after the last '
              'point; the final error is taken then [s]', range=(0.0, 10.0, 0.0)),
    ParamSpec('path_tolerance', FROM_CONFIG, 'Largest tool0 tracking error of a successful '
              'execution [m]', range=(1e-4, 1.0, 0.0)),
    ParamSpec('goal_tolerance', FROM_CONFIG, 'Largest final tool0 error of a successful '
              'execution [m]', range=(1e-5, 1.0, 0.0)),
    ParamSpec('joint_path_tolerance', FROM_CONFIG, 'Largest joint tracking error (of the '
              'joint furthest off) of a successful joint path execution [rad]',
              range=(1e-5, 1.0, 0.0)),
    ParamSpec('joint_goal_tolerance', FROM_CONFIG, 'Largest final joint error of a '
              'successful joint path execution [rad]', range=(1e-6, 1.0, 0.0)),
    ParamSpec('joint_state_timeout', FROM_CONFIG, 'No joint state for this long (wall '
              'clock) refuses a path, and ends an execution at once [s]',
              range=(0.01, 60.0, 0.0)),
    ParamSpec('timeout_margin', FROM_CONFIG, 'Wall time allowed beyond twice the trajectory '
              'duration before an execution counts as failed [s]', range=(0.0, 600.0, 0.0)),
    ParamSpec('execute_queue', FROM_CONFIG, '~/execute requests that may wait; one more is '
              'refused with a reason [-]', range=(1, 1000, 1), read_only=True),
]


# --------------------------------------------------------------------------- the node

_RATE_WINDOW_S = 1.0          # [s] wall: the joint states' clock rate is measured over this
_RATE_BOUNDS = (0.01, 100.0)  # [-] a measured rate is kept within these
_SEEN_PATHS = 32              # identities of the latest paths kept to drop a second copy


@dataclass(frozen=True)
class _JointSample:
    """The latest joint state: positions, its header stamp and when it arrived."""

    q_rad: np.ndarray
    stamp_s: float     # [s] header stamp (the clock the trajectory runs on)
    received_s: float  # [s] wall clock (time.monotonic) of arrival


@dataclass(frozen=True)
class _Plan:
    """A plan held for execution: a tool path or a joint path, as it arrived."""

    space: str                 # 'task' (nav_msgs/Path) or 'joint' (JointTrajectory)
    msg: object
    n_points: int              # poses of a Path, points of a JointTrajectory
    stamp_ns: int              # its header stamp [ns]

    @classmethod
    def of(cls, msg) -> '_Plan':
        if isinstance(msg, JointTrajectory):
            return cls('joint', msg, len(msg.points), cv.to_nanoseconds(msg.header.stamp))
        return cls('task', msg, len(msg.poses), cv.to_nanoseconds(msg.header.stamp))

    @property
    def what(self) -> str:
        return (f'joint path of {self.n_points} points' if self.space == 'joint' else
                f'path of {self.n_points} poses')


@dataclass
class _Job:
    """One execution request and, when done, its outcome."""

    plan: _Plan
    origin: str
    done: threading.Event
    success: bool = False
    message: str = ''


def _carried_forward(latest: _JointSample, rate: float, wall_now: float,
                     timeout: float) -> float:
    """Return latest's stamp carried forward to wall_now at rate (not beyond timeout)."""
    waited = wall_now - latest.received_s
    if waited > timeout:
        return latest.stamp_s
    return latest.stamp_s + rate * max(waited, 0.0)


class PathExecutor(Node):
    """Plans, sends and monitors tool paths; see the module docstring.

    PathExecutor(**kwargs) passes kwargs to Node (context, parameter_overrides, ...).
    """

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        from samlfd_ros.robot.model import load_robot
        self._specs = node_specs(NODE_NAME, PARAMS)
        declare_params(self, self._specs)
        self._settings_class = settings_class('ExecutorSettings', self._specs)
        self.settings = read_settings(self, self._settings_class, self._specs)
        st = self.settings
        self._check_fixed(st.fixed_orientation)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._on_parameters_set)
        self.robot = load_robot(st.robot)
        self.joint_names = list(self.robot.joint_names)
        self._started_ns = time.time_ns()  # source timestamps of DDS use the system clock

        self._lock = threading.Lock()  # guards the joint state fields and the recorder
        self._latest: Optional[_JointSample] = None
        self._rate_anchor: Optional[_JointSample] = None  # start of the rate's window
        self._clock_rate = 1.0  # [-] joint state clock seconds per wall second, measured
        self._recording: Optional[List[Tuple[float, np.ndarray]]] = None
        self._last_plan: Optional[_Plan] = None
        self._busy = threading.Lock()  # held while one execution runs
        self._running: Optional[_Plan] = None  # the plan of that execution
        self._worker: Optional[threading.Thread] = None
        self._closing = threading.Event()  # set first by destroy_node: a running monitor ends
        self._first_state = threading.Event()  # a joint state has arrived
        # (space, source stamp, sequence) of recent plans
        self._seen = deque(maxlen=_SEEN_PATHS)

        # Joint states on a thread of their own (intake.py), never queued behind a path or
        # ~/execute. Reliable: sim_bridge's and ros2_control's broadcaster publish reliable.
        self._joints = TopicIntake(self, JointState, st.joint_states_topic, STREAM_QOS,
                                   on_message=self._on_joint_state)
        # Two subscriptions, because no one durability matches both kinds of publisher
        # (qos.REPRODUCTION_LIVE_QOS): volatile for plain publishers, transient local for
        # the plan latched before start-up. One mutually exclusive group: a plan that comes
        # on both is seen by one callback after the other and taken once.
        # Joint paths the same way, in the same group: a Path and a joint path of one
        # reproduction are compared one after the other.
        paths = MutuallyExclusiveCallbackGroup()
        for qos in (REPRODUCTION_LIVE_QOS, STATE_QOS):
            self.create_subscription(Path, st.reproduction_topic, self._on_path, qos,
                                     callback_group=paths)
            self.create_subscription(JointTrajectory, st.joint_reproduction_topic,
                                     self._on_joint_path, qos, callback_group=paths)
        # A trajectory must arrive, and only once: reliable, volatile (an old one is stale).
        self._traj_pub = self.create_publisher(JointTrajectory, st.trajectory_topic,
                                               COMMAND_QOS)
        # Results are events every listener must get: reliable, deep.
        self._result_pub = self.create_publisher(DiagnosticStatus, st.result_topic,
                                                 EVENT_QOS)
        # The state is state: a client that asks later still gets the current one (latched).
        # A client waits on it for its plan to be held before it calls ~/execute.
        self._state_pub = self.create_publisher(DiagnosticStatus, st.state_topic, STATE_QOS)
        self._state_lock = threading.Lock()  # one state message at a time, in order
        self._publish_state()
        self._execute_queue = ServiceQueue(self, Trigger, '~/execute', self._on_execute,
                                           self._refuse_execute, st.execute_queue)
        self.get_logger().info(
            f'ready: {st.reproduction_topic}, {st.joint_reproduction_topic} -> '
            f'{st.trajectory_topic} '
            f'(auto_execute {st.auto_execute}, orientation {st.orientation_mode})')

    # ------------------------------------------------------------------ parameters

    def _on_parameters_set(self, params) -> None:
        """Read the accepted values into a new frozen settings snapshot."""
        self.settings = read_settings(self, self._settings_class, self._specs)

    @staticmethod
    def _check_fixed(value) -> None:
        quat = np.asarray(list(value), dtype=float)
        if quat.shape != (4,) or not np.all(np.isfinite(quat)) or \
                abs(np.linalg.norm(quat) - 1.0) > 1e-3:
            raise ValueError(f'fixed_orientation must be a unit quaternion [x, y, z, w], '
                             f'got {list(value)}')

    def _on_set_parameters(self, params):
        result = validate_params(self._specs, params)
        if result.successful:
            for param in params:
                if param.name == 'fixed_orientation':
                    try:
                        self._check_fixed(param.value)
                    except ValueError as exc:
                        result.successful, result.reason = False, str(exc)
        return result

    # ------------------------------------------------------------------ callbacks

    def _on_joint_state(self, msg: JointState) -> None:
        try:
            q, _, _ = cv.joint_state_to_arrays(msg, self.joint_names)
        except ValueError as exc:
            self.get_logger().warning(f'joint state ignored: {exc}', throttle_duration_sec=5.0)
            return
        if not np.all(np.isfinite(q)):
            self.get_logger().warning('joint state ignored: NaN positions',
                                      throttle_duration_sec=5.0)
            return
        stamp = cv.to_seconds(msg.header.stamp)
        sample = _JointSample(q, stamp, time.monotonic())
        with self._lock:
            self._latest = sample
            self._first_state.set()
            anchor = self._rate_anchor
            if anchor is None or sample.stamp_s < anchor.stamp_s:  # first, or a clock reset
                self._rate_anchor = sample
            elif sample.received_s - anchor.received_s >= _RATE_WINDOW_S:
                rate = (sample.stamp_s - anchor.stamp_s) / (sample.received_s - anchor.received_s)
                self._clock_rate = min(max(rate, _RATE_BOUNDS[0]), _RATE_BOUNDS[1])
                self._rate_anchor = sample
            if self._recording is not None:
                self._recording.append((stamp, q))

    def _on_path(self, msg: Path, info: dict) -> None:
        # Two arguments, so rclpy passes the message info (see _on_plan).
        self._on_plan(msg, info)

    def _on_joint_path(self, msg: JointTrajectory, info: dict) -> None:
        self._on_plan(msg, info)

    def _on_plan(self, msg, info) -> None:
        """Hold a plan that arrived (a Path or a JointTrajectory); run it if auto_execute.

        The message info's source timestamp (system clock of the publisher) tells a latched
        message from before start-up, and with the publication sequence number it names
        the sample, which a transient-local publisher delivers on both subscriptions.
        """
        plan = _Plan.of(msg)
        info = info if isinstance(info, dict) else {}
        source_ns = int(info.get('source_timestamp') or 0)
        identity = (plan.space, source_ns, int(info.get('publication_sequence_number') or 0))
        if source_ns and identity in self._seen:
            return
        self._seen.append(identity)
        held = self._last_plan
        if plan.space == 'task' and held is not None and held.space == 'joint' and \
                plan.stamp_ns and plan.stamp_ns == held.stamp_ns:
            # the tool path (FK) of the joint plan held: one reproduction, the joint plan
            return
        self._last_plan = plan
        if source_ns and source_ns < self._started_ns:
            self._publish_state()
            self.get_logger().info(f'stored a latched {plan.what} published before '
                                   'start-up; call ~/execute to run it')
            return
        if not self.settings.auto_execute:
            self._publish_state()
            self.get_logger().info(f'stored a {plan.what}; call ~/execute')
            return
        running = self._running
        if running is not None and self._joint_twin(running) is plan:
            self._publish_state()  # the running execution takes it if it has not sent yet
            self.get_logger().info(f'the {plan.what} of the path being executed arrived '
                                   "after it; it is that path's reproduction")
            return
        if self.start_job(plan, 'auto').done.is_set():  # refused (busy): the plan is held
            self._publish_state()

    def _joint_twin(self, plan: _Plan) -> Optional[_Plan]:
        """Return the joint plan held if task plan ``plan`` is its FK Path (same stamp)."""
        held = self._last_plan
        if plan.space == 'task' and plan.stamp_ns and held is not None and \
                held.space == 'joint' and held.stamp_ns == plan.stamp_ns:
            return held
        return None

    def _on_execute(self, request: Trigger.Request) -> Trigger.Response:
        """Answer one ~/execute (on the queue's worker): run the last path to its end."""
        response = Trigger.Response()
        plan = self._last_plan
        if plan is None:
            st = self.settings
            response.success, response.message = self._refuse(
                f'no plan received yet on {st.reproduction_topic} or '
                f'{st.joint_reproduction_topic}', 0)
            self.get_logger().warning(f'~/execute: {response.message}')
            return response
        job = self.start_job(plan, 'service')
        job.done.wait()
        response.success, response.message = job.success, job.message
        return response

    def _refuse_execute(self, request, reason: str) -> Trigger.Response:
        self.get_logger().error(f'~/execute: {reason}')
        return Trigger.Response(success=False, message=reason)

    # ------------------------------------------------------------------ executing

    def start_job(self, plan: _Plan, origin: str) -> _Job:
        """Run one plan in a worker thread; a busy executor refuses (job done at once)."""
        job = _Job(plan=plan, origin=origin, done=threading.Event())
        if not self._busy.acquire(blocking=False):
            _, job.message = self._refuse('busy: another plan is executing; the new one is '
                                          'stored', plan.n_points)
            self.get_logger().warning(job.message)
            job.done.set()
            return job
        self._running = plan
        self._worker = threading.Thread(target=self._work, args=(job,), daemon=True,
                                        name='executor_job')
        self._worker.start()
        return job

    def _work(self, job: _Job) -> None:
        self._publish_state()  # executing: the busy lock is held for this job
        try:
            job.success, job.message = self._execute(job.plan)
        except Exception as exc:  # noqa: BLE001 - never die from bad input; report it
            job.success, job.message = False, f'internal error: {exc!r}'
            self._publish_result(False, reports.execution_values(False, job.message))
        finally:
            with self._lock:
                self._recording = None
            self._running = None
            self._busy.release()
            self._publish_state()
            job.done.set()
        # two call sites: rclpy's logger refuses one call site with two severities
        if job.success:
            self.get_logger().info(f'execution ({job.origin}): {job.message}')
        else:
            self.get_logger().warning(f'execution ({job.origin}): {job.message}')

    def _execute(self, held: _Plan) -> Tuple[bool, str]:
        """Plan, send and monitor one plan; returns (success, message) and publishes it."""
        st = self.settings  # one snapshot for the whole execution
        timeout = st.joint_state_timeout
        # just started: the joint state stream may not have matched yet; give it the time
        # a stale stream gets before refusing (a shutdown ends the wait)
        deadline = time.monotonic() + timeout
        while not self._first_state.is_set() and not self._closing.is_set() and \
                time.monotonic() < deadline:
            self._first_state.wait(min(0.05, max(0.0, deadline - time.monotonic())))
        with self._lock:
            latest = self._latest
        if latest is None or time.monotonic() - latest.received_s > timeout:
            return self._refuse(f'no joint state in the last {timeout:g} s on '
                                f'{st.joint_states_topic}', held.n_points)
        held = self._joint_twin(held) or held
        try:
            plan = self._plan(held, latest.q_rad, st)
            twin = self._joint_twin(held)  # planning takes time: it may have come meanwhile
            if twin is not None:
                held, plan = twin, self._plan(twin, latest.q_rad, st)
        except ValueError as exc:
            return self._refuse(str(exc), held.n_points)

        # Stamp from the joint states' clock now, after planning: planning takes wall
        # time, which at a high rate_factor is many times more simulation time.
        stamp_now = self.clock_now()
        start = stamp_now + st.start_delay
        end = start + plan.duration_s + st.settle_time
        with self._lock:
            self._recording = []
        self._traj_pub.publish(_trajectory_msg(self.joint_names, plan, start))
        self.get_logger().info(
            f'executing {plan.n_waypoints} {"joint " if held.space == "joint" else ""}'
            f'waypoints: {plan.duration_s:.2f} s (approach {plan.path_start_s:.2f} s), '
            f'starting at {start:.3f} s')

        # Wait on the joint state stamps, not on this node's clock: they are the clock the
        # trajectory runs on. A stream silent for joint_state_timeout ends the wait at once;
        # the wall deadline catches a clock that runs on but too slowly to reach the end.
        wall_started = time.monotonic()
        wall_deadline = wall_started + 2.0 * (end - stamp_now) + st.timeout_margin
        completed = False
        stopped: Optional[_JointSample] = None  # the last joint state of a stream that stopped
        while time.monotonic() < wall_deadline and self.context.ok() and \
                not self._closing.is_set():
            with self._lock:
                last = self._latest
            if last.stamp_s >= end:
                completed = True
                break
            if time.monotonic() - last.received_s > timeout:
                stopped = last
                break
            self._closing.wait(0.01)
        with self._lock:
            samples, self._recording = self._recording or [], None
        stamps = np.array([s for s, _ in samples]) - start
        q_measured = np.array([q for _, q in samples]).reshape(-1, len(self.joint_names))
        keep = stamps >= 0.0
        if held.space == 'joint':
            joint_errors = joint_tracking_errors(self.robot, plan, stamps[keep],
                                                 q_measured[keep])
            errors = joint_errors.tool0
        else:
            joint_errors = None
            errors = tracking_errors(self.robot, plan, stamps[keep], q_measured[keep])

        reasons = []
        if not completed and self._closing.is_set():
            # cut short: the errors so far are reported, not judged
            reasons.append('interrupted: the executor shut down before the trajectory ended')
        elif stopped is not None:
            reasons.append(f'joint states stopped at t = {stopped.stamp_s - start:.2f} s of '
                           f'the {plan.duration_s:.2f} s trajectory (none on '
                           f'{st.joint_states_topic} for {timeout:g} s)')
        else:
            if not completed:
                reasons.append(f"timeout: the joint states' clock did not reach the "
                               f"trajectory's end within {wall_deadline - wall_started:.1f} s")
            if errors.n_samples == 0:
                reasons.append('no joint states during the path')
            if joint_errors is None:
                reasons += _beyond('tracking error', errors.max_error_m, 'path_tolerance',
                                   st.path_tolerance, 'm')
                reasons += _beyond('final error', errors.final_error_m, 'goal_tolerance',
                                   st.goal_tolerance, 'm')
            else:
                reasons += _beyond('joint tracking error', joint_errors.max_error_rad,
                                   'joint_path_tolerance', st.joint_path_tolerance, 'rad')
                reasons += _beyond('final joint error', joint_errors.final_error_rad,
                                   'joint_goal_tolerance', st.joint_goal_tolerance, 'rad')
        success = not reasons
        summary = (f'tool0 RMS {errors.rms_error_m * 1e3:.2f} mm, max '
                   f'{errors.max_error_m * 1e3:.2f} mm, final {errors.final_error_m * 1e3:.2f} mm')
        if joint_errors is not None:
            summary = (f'joints RMS {joint_errors.rms_error_rad:.4f} rad, max '
                       f'{joint_errors.max_error_rad:.4f} rad, final '
                       f'{joint_errors.final_error_rad:.4f} rad; ' + summary)
        summary = (f'{plan.n_waypoints} {"joint " if joint_errors is not None else ""}'
                   f'waypoints in {plan.duration_s:.2f} s: {summary}')
        if success:
            message = 'done: ' + summary
        else:
            message = f'failed: {"; ".join(reasons)} ({summary})'
        self._publish_result(success, reports.execution_values(
            success, message, plan, errors, trajectory_start=start, space=held.space,
            joint_errors=joint_errors))
        return success, message

    def _plan(self, held: _Plan, q_now: np.ndarray, st):
        """Return the ExecutionPlan of a held plan from q_now; ValueError says why not."""
        if held.space == 'joint':
            return plan_joint_execution(
                self.robot, self._joint_path(held.msg), q_now, speed_scale=st.speed_scale,
                approach_tolerance=st.approach_tolerance)
        arrays = cv.path_to_arrays(held.msg)
        return plan_execution(
            self.robot, ToolPath(arrays.positions, arrays.quaternions, arrays.frame_id),
            q_now, frame_id=st.frame_id, orientation_mode=st.orientation_mode,
            fixed_orientation=list(st.fixed_orientation), speed_scale=st.speed_scale,
            max_joint_step=st.max_joint_step, approach_tolerance=st.approach_tolerance)

    def _joint_path(self, msg: JointTrajectory) -> np.ndarray:
        """Return a JointTrajectory's positions (K, n) [rad] in the arm's joint order.

        Matched by name: the message must name each of the arm's joints once, and no other.
        """
        names = list(msg.joint_names)
        if sorted(names) != sorted(self.joint_names) or len(set(names)) != len(names):
            raise ValueError(f'the joint path names joints {names}; expected each of '
                             f'{self.joint_names} once, in any order')
        _, _, positions, _ = cv.joint_trajectory_to_arrays(msg)
        return positions[:, [names.index(name) for name in self.joint_names]]

    def clock_now(self) -> float:
        """Return the joint states' clock now [s]: the latest stamp carried forward.

        The wall time since the latest joint state arrived, times the rate that clock was
        measured to run at (see the module docstring); the latest stamp itself when no
        joint state has arrived for longer than joint_state_timeout.
        """
        with self._lock:
            latest, rate = self._latest, self._clock_rate
        if latest is None:
            raise RuntimeError('no joint state yet')
        return _carried_forward(latest, rate, time.monotonic(),
                                self.settings.joint_state_timeout)

    def _refuse(self, reason: str, n_poses: int) -> Tuple[bool, str]:
        message = f'refused: {reason}'
        self._publish_result(False, reports.execution_values(False, message,
                                                             n_waypoints=n_poses))
        return False, message

    def _publish_state(self) -> None:
        """Publish the state: idle or executing, and the latest plan held (~/execute's).

        'executing' while an execution holds the busy lock; plan_space says which kind of
        plan ~/execute runs (task: a tool path, joint: a joint path; '' none yet).
        """
        with self._state_lock:
            executing = self._busy.locked()
            plan = self._last_plan
            held = 'no plan yet' if plan is None else f'holding a {plan.what}'
            if executing:
                message = f'executing; {held}'
            elif plan is None or self.settings.auto_execute:
                message = f'idle; {held}'
            else:
                message = f'idle; {held}: call ~/execute to run it'
            self._state_pub.publish(cv.diagnostic_status(
                'samlfd/executor', 'OK', message, {
                    'state': 'executing' if executing else 'idle',
                    'plan_space': '' if plan is None else plan.space,
                    'plan_stamp_ns': '' if plan is None else plan.stamp_ns,
                    'plan_poses': 0 if plan is None else plan.n_points,
                    'auto_execute': self.settings.auto_execute},
                hardware_id=self.robot.name))

    def _publish_result(self, success: bool, values: dict) -> None:
        self._result_pub.publish(cv.diagnostic_status(
            'samlfd/execution', 'OK' if success else 'ERROR', values['message'], values,
            hardware_id=self.robot.name))

    def destroy_node(self):
        """Stop the intake and the queue; a running execution ends and reports it."""
        self._closing.set()
        self._joints.close()
        self._execute_queue.close(timeout=1.0)
        worker = self._worker
        if worker is not None and worker.is_alive() and worker is not threading.current_thread():
            worker.join(timeout=1.0)
        try:  # the last result (an interrupted execution) reaches its readers before exit
            self._result_pub.wait_for_all_acked(Duration(seconds=0.3))
        except Exception:  # noqa: BLE001 - the context may be going down already
            pass
        return super().destroy_node()


def _beyond(what: str, value: float, name: str, tolerance: float, unit: str) -> List[str]:
    """Return [the reason] when value is not within tolerance (NaN is not), else []."""
    if value <= tolerance:
        return []
    return [f'{what} {value:.4g} {unit} exceeds {name} {tolerance:g} {unit}']


def _trajectory_msg(joint_names, plan, stamp: float) -> JointTrajectory:
    """Build the plan's JointTrajectory: positions, velocities and accelerations per point.

    With all three, joint_trajectory_controller interpolates quintics, which is what the
    plan's timing keeps within the limits (conversions.arrays_to_joint_trajectory carries
    no accelerations, so they are filled in here).
    """
    msg = cv.arrays_to_joint_trajectory(joint_names, plan.times_s, plan.q_rad,
                                        plan.velocities_rad_s, stamp=stamp)
    for point, accelerations in zip(msg.points, plan.accelerations_rad_s2):
        point.accelerations = accelerations.tolist()
    return msg


def main(args=None) -> int:
    """Console script `executor`."""
    try:
        # ~/execute blocks one thread for a whole execution; four leave room for joint
        # states, paths and parameter services besides it even on a 2-core machine.
        return run_node(PathExecutor, args, num_threads=4)
    except (FileNotFoundError, ValueError, ParameterException,
            InvalidParameterValueException) as exc:
        # a bad configuration (e.g. -p rate_factor:=0.0) ends with its reason, not a trace
        print(f'{NODE_NAME}: {exc}', file=sys.stderr)
        return 1


if __name__ == '__main__':
    sys.exit(main())
