# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Tests of samlfd_ros.robot.sim: the MuJoCo UR5e against Pinocchio, tracking, freedrive."""
import time

import numpy as np
import pytest
from scipy.interpolate import BPoly
from scipy.spatial.transform import Rotation

from samlfd_ros.robot import kinematics as kin
from samlfd_ros.robot.errors import InvalidInputError
from samlfd_ros.core.orientation import slerp_along_path
from samlfd_ros.robot.sim import ControllerSettings, Simulator
from samlfd_ros.robot.timing import time_for_controller


@pytest.fixture(scope='module')
def sim():
    return Simulator('ur5e')


def assert_same_state(a, b):
    assert a.time == b.time
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.dq, b.dq)


@pytest.mark.parametrize('name', ['ur5e', 'ur5'])
def test_mujoco_tool0_equals_pinocchio(name):
    """For 50 random configurations MuJoCo's tool0 pose equals Pinocchio's (1e-9 m, rad)."""
    simulator = Simulator(name)
    robot = simulator.robot
    rng = np.random.default_rng(10)
    for q in rng.uniform(robot.limits.lower, robot.limits.upper, size=(50, 6)):
        state = simulator.reset(q)
        pos, quat = kin.fk_pose(robot, q)
        np.testing.assert_allclose(state.tool0_pos, pos, atol=1e-9)
        assert (Rotation.from_quat(state.tool0_quat).inv()
                * Rotation.from_quat(quat)).magnitude() < 1e-9


def test_rotation_helpers_equal_scipys():
    """The per-step rotation helpers (MuJoCo's C functions) give scipy's rotation: the
    quaternion up to its sign, unit, and the rotation vector to 1e-12, over random
    rotations, the identity and half turns (angle pi, where the axis sign is free)."""
    from samlfd_ros.robot.sim import _quaternion_xyzw, _rotation_vector
    rotations = list(Rotation.random(300, random_state=2)) + [
        Rotation.identity(), Rotation.from_rotvec([np.pi, 0, 0]),
        Rotation.from_rotvec([0, np.pi - 1e-9, 0]), Rotation.from_rotvec([1e-9, 0, 0])]
    for r in rotations:
        quat = _quaternion_xyzw(r.as_matrix())
        assert np.linalg.norm(quat) == pytest.approx(1.0, abs=1e-12)
        assert (Rotation.from_quat(quat).inv() * r).magnitude() < 1e-12
        vec = _rotation_vector(r.as_matrix())
        if r.magnitude() < np.pi - 1e-6:
            np.testing.assert_allclose(vec, r.as_rotvec(), atol=1e-12)
        else:  # a half turn: either direction of the axis
            assert (Rotation.from_rotvec(vec).inv() * r).magnitude() < 1e-8


def test_scene_setup(sim):
    """500 Hz, implicitfast, gravity, a floor, six servos with the Menagerie UR5e's
    stiffness (3500 / 3000 N m/rad) and the published torque limits (150 / 28 N m), and
    servo damping critical at home: kv = 2 sqrt(kp M_jj) with MuJoCo's mass matrix."""
    import mujoco
    model = sim.model
    assert model.opt.timestep == pytest.approx(0.002)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    np.testing.assert_allclose(model.opt.gravity, [0, 0, -9.81])
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, 'floor') >= 0
    assert model.nu == 6
    np.testing.assert_allclose(model.actuator_gainprm[:, 0], [3500] * 3 + [3000] * 3)
    np.testing.assert_allclose(model.actuator_forcerange[:, 1], [150] * 3 + [28] * 3)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    inertia = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, inertia)
    np.testing.assert_allclose(-model.actuator_biasprm[:, 2],
                               2 * np.sqrt(model.actuator_gainprm[:, 0] * np.diag(inertia)),
                               rtol=1e-9)
    np.testing.assert_allclose(model.key('home').qpos, sim.robot.home)


@pytest.mark.parametrize('joint', range(6))
def test_servo_step_response_is_about_critically_damped(sim, joint):
    """A 5 mrad step of one joint's servo command at home: the joint gets there with under
    5 % overshoot and settles within 2 % in under 0.15 s (measured 0.03 to 0.14 s; the
    former gains, kv 400 / 100 at kp 2000 / 500, over-damped, took about 0.77 s)."""
    robot = sim.robot
    sim.reset()
    target = robot.home.copy()
    target[joint] += 0.005
    sim.hold(target)
    t, q = [], []
    for _ in range(250):
        sim.step(1)
        t.append(sim.time)
        q.append(sim.state().q[joint] - robot.home[joint])
    t, q = np.array(t), np.array(q)
    assert q.max() < 0.005 * 1.05
    outside = np.flatnonzero(np.abs(q - 0.005) > 0.02 * 0.005)
    assert t[outside[-1]] < 0.15


def test_smoke_random_commands_raise_no_warnings(sim):
    """2 s of random trajectory commands every 0.2 s: no MuJoCo warning, state finite."""
    robot = sim.robot
    sim.reset()
    rng = np.random.default_rng(11)
    for _ in range(10):
        target = robot.home + rng.uniform(-0.5, 0.5, 6)
        sim.set_trajectory(robot.joint_names, [0.3], [target])
        sim.run_for(0.2)
    assert sim.warnings() == {}
    state = sim.state()
    assert np.all(np.isfinite(state.q)) and np.all(np.isfinite(state.effort))


def test_hold_keeps_home_and_effort_carries_gravity(sim):
    """At rest the arm stays at home (1e-6 rad over 2 s); the shoulder lift and elbow carry
    the same gravity torque as Pinocchio's generalised gravity (1e-6 N m)."""
    import pinocchio as pin
    state0 = sim.reset()
    state = sim.run_for(2.0)
    np.testing.assert_allclose(state.q, state0.q, atol=1e-6)
    robot = sim.robot
    gravity = pin.computeGeneralizedGravity(robot.pin_model, robot.pin_model.createData(),
                                            state.q)
    np.testing.assert_allclose(state.effort, gravity, atol=1e-6)


def tracked_path(sim, speed_scale):
    """Controller points (time_for_controller) of a 3-D loop with a turning tool."""
    robot = sim.robot
    pos0, quat0 = kin.fk_pose(robot, robot.home)
    s = np.linspace(0, 1, 300)
    positions = pos0 + np.c_[0.15 * np.sin(2 * np.pi * s), -0.1 * (1 - np.cos(2 * np.pi * s)),
                             0.1 * np.sin(np.pi * s)]
    quat1 = (Rotation.from_quat(quat0) * Rotation.from_euler('xyz', [0.3, 0.2, 0.5])).as_quat()
    res = kin.path_ik(robot, positions, slerp_along_path(positions, quat0, quat1), robot.home)
    assert res.success, res.message
    return time_for_controller(res.q, robot.limits.velocity, robot.limits.acceleration,
                               speed_scale)


def quintics(timed):
    """The independent oracle of the controller's interpolation: scipy's BPoly."""
    return BPoly.from_derivatives(timed.times_s, np.stack(
        [timed.positions_rad, timed.velocities_rad_s, timed.accelerations_rad_s2], axis=1))


def test_trajectory_tracking_rms_under_2mm(sim):
    """A path timed for the controller (full speed) is tracked with tool0 RMS error < 2 mm
    against the FK of the quintics through its points, and ends within 0.1 mm of the last
    waypoint."""
    robot = sim.robot
    timed = tracked_path(sim, 1.0)
    sim.reset(timed.positions_rad[0])
    start = sim.set_trajectory(robot.joint_names, timed.times_s, timed.positions_rad,
                               timed.velocities_rad_s, timed.accelerations_rad_s2)
    reference = quintics(timed)
    errors = []
    while sim.time < start.end_s:
        sim.step(5)
        state = sim.state()
        ref_pos = kin.fk(robot, reference(min(state.time - start.start_s,
                                              timed.times_s[-1]))).translation
        errors.append(np.linalg.norm(state.tool0_pos - ref_pos))
    rms = float(np.sqrt(np.mean(np.square(errors))))
    assert rms < 2e-3
    final = sim.run_for(0.5)
    assert np.linalg.norm(final.tool0_pos - kin.fk(robot, timed.positions_rad[-1]).translation) \
        < 1e-4
    assert not sim.trajectory_active and sim.warnings() == {}


def test_followed_samples_stay_within_the_limits(sim):
    """Following the controller points of a full-speed path, the command the servos get at
    every physics step keeps the UR5e's velocity and acceleration limits (the acceleration
    limit is reached), and the measured joint velocities stay within 3 % of the velocity
    limit."""
    robot = sim.robot
    timed = tracked_path(sim, 1.0)
    sim.reset(timed.positions_rad[0])
    start = sim.set_trajectory(robot.joint_names, timed.times_s, timed.positions_rad,
                               timed.velocities_rad_s, timed.accelerations_rad_s2)
    v_ref, a_ref, v_measured = [], [], []
    while sim.time < start.end_s + 0.2:
        _, dq, ddq = sim.reference(sim.time)
        v_ref.append(dq)
        a_ref.append(ddq)
        sim.step(1)
        v_measured.append(sim.state().dq)
    limits = robot.limits
    assert np.max(np.abs(v_ref) / limits.velocity) <= 1.0 + 1e-6
    assert np.max(np.abs(a_ref) / limits.acceleration) <= 1.0 + 1e-6
    assert np.max(np.abs(a_ref) / limits.acceleration) > 0.95  # a limit is active
    assert np.max(np.abs(v_measured) / limits.velocity) <= 1.03


def test_new_trajectory_replaces_running_one_smoothly(sim):
    """A second trajectory sent mid-motion replaces the first at once, starting from the
    measured state: the joint velocity does not jump (< 0.05 rad/s per 2 ms step) and the
    arm ends at the new goal."""
    robot = sim.robot
    sim.reset()
    sim.set_trajectory(robot.joint_names, [2.0], [robot.home + 0.8], [np.zeros(6)])
    sim.run_for(1.0)
    goal = robot.home - 0.3
    before = sim.state().dq
    sim.set_trajectory(robot.joint_names, [1.5], [goal], [np.zeros(6)])
    sim.step(1)
    assert np.max(np.abs(sim.state().dq - before)) < 0.05
    state = sim.run_for(3.0)
    np.testing.assert_allclose(state.q, goal, atol=1e-4)
    assert not sim.trajectory_active


def test_freedrive_follows_the_hand_and_holds_still(sim):
    """Freedrive: with the hand still the arm stays put (1e-4 m over 2 s, gravity
    compensated); dragged 20 cm in 2 s, tool0 follows the hand within 1 cm."""
    sim.reset()
    sim.set_freedrive(True)
    start = sim.state()
    sim.set_hand_target(start.tool0_pos, start.tool0_quat)
    still = sim.run_for(2.0)
    assert np.linalg.norm(still.tool0_pos - start.tool0_pos) < 1e-4
    n_steps = int(2.0 / sim.timestep)
    errors = []
    for k in range(1, n_steps + 1):
        u = k / n_steps
        target = start.tool0_pos + np.array([0.1, 0.17, 0.0]) * (10 * u**3 - 15 * u**4 + 6 * u**5)
        sim.set_hand_target(target, start.tool0_quat)
        sim.step(1)
        errors.append(np.linalg.norm(sim.state().tool0_pos - target))
    assert np.linalg.norm([0.1, 0.17]) == pytest.approx(0.2, abs=0.003)
    assert max(errors) < 0.01
    assert sim.warnings() == {}
    sim.set_freedrive(False)
    held = sim.run_for(0.5)
    assert np.linalg.norm(held.tool0_pos - target) < 2e-3


def test_freedrive_without_hand_floats(sim):
    """In freedrive with no hand the arm does not fall: gravity is compensated."""
    state0 = sim.reset()
    sim.set_freedrive(True)
    state = sim.run_for(1.0)
    np.testing.assert_allclose(state.q, state0.q, atol=1e-6)
    sim.set_freedrive(False)


ALL = ('shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint',
       'wrist_2_joint', 'wrist_3_joint')
HOME = [-np.pi / 2, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0]


@pytest.mark.parametrize('names, times, positions, match', [
    (ALL[:5] + ('no_such_joint',), [1.0], [HOME], 'unknown joint'),
    (ALL, [1.0, 1.0], [HOME, HOME], 'strictly increasing'),
    (ALL, [1.0, 0.5], [HOME, HOME], 'strictly increasing'),
    (ALL, [-1.0], [HOME], 'strictly increasing'),
    (ALL, [1.0], [HOME[:5] + [np.nan]], 'NaN|finite'),
    (ALL, [1.0], [HOME[:5]], 'shape'),
    (ALL, [1.0], [HOME[:2] + [4.0] + HOME[3:]], 'outside its limits'),
    (ALL[:5] + ('elbow_joint',), [1.0], [HOME], 'unique'),
    ('elbow_joint', [1.0], [[0.0]], 'string'),
])
def test_bad_trajectory_is_rejected_and_state_unchanged(sim, names, times, positions, match):
    """Unknown or repeated joint names, non-increasing or negative times, NaN, wrong
    shapes and out-of-limit targets raise InvalidInputError naming the problem; the
    running motion goes on."""
    robot = sim.robot
    sim.reset()
    sim.set_trajectory(robot.joint_names, [1.0], [robot.home + 0.2])
    sim.run_for(0.2)
    before = sim.state()
    with pytest.raises(InvalidInputError, match=match):
        sim.set_trajectory(names, times, positions)
    assert_same_state(sim.state(), before)
    assert sim.trajectory_active
    np.testing.assert_allclose(sim.run_for(1.5).q, robot.home + 0.2, atol=1e-4)


def test_other_bad_input(sim):
    """NaN hand targets, bad reset angles and a trajectory during freedrive are rejected."""
    sim.reset()
    with pytest.raises(InvalidInputError, match='joints'):
        sim.set_trajectory(['bogus'], [1.0], [[0.0]])
    with pytest.raises(InvalidInputError):
        sim.reset([0, 0, 0, 0, 0, np.nan])
    sim.set_freedrive(True)
    before = sim.state()
    with pytest.raises(InvalidInputError):
        sim.set_hand_target([np.nan, 0, 0], [0, 0, 0, 1])
    with pytest.raises(InvalidInputError, match='freedrive'):
        sim.set_trajectory(sim.robot.joint_names, [1.0], [sim.robot.home])
    assert_same_state(sim.state(), before)
    sim.set_freedrive(False)


def test_realtime_pacing(sim):
    """run_for(realtime=True) takes at least the simulated time, at rate=4 at least a
    quarter of it (no upper bound: a loaded machine may run slower than asked)."""
    sim.reset()
    start = time.perf_counter()
    sim.run_for(0.2, realtime=True)
    assert time.perf_counter() - start >= 0.19
    start = time.perf_counter()
    sim.run_for(0.4, realtime=True, rate=4.0)
    assert time.perf_counter() - start >= 0.09


def test_snapshot_writes_png_or_returns_false(sim, tmp_path):
    """snapshot returns a bool and never raises; when True the file is a PNG."""
    path = tmp_path / 'scene.png'
    ok = sim.snapshot(path, width=160, height=120)
    assert isinstance(ok, bool)
    if ok:
        assert path.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


# --------------------------------------------------------------- joint_trajectory_controller

def test_positions_only_are_followed_linearly_without_overshoot(sim):
    """Positions only (two equal points at +0.3 rad from home on every joint): the command
    is linear from the measured position, never beyond +0.3 rad, and the arm ends there."""
    robot = sim.robot
    sim.reset()
    goal = robot.home + 0.3
    start = sim.set_trajectory(robot.joint_names, [0.5, 1.0], [goal, goal])
    commands = []
    while sim.time < start.end_s + 0.5:
        commands.append(sim.reference(sim.time)[0] - robot.home)
        sim.step(1)
    commands = np.array(commands)
    assert commands.max() <= 0.3 + 1e-12
    t = np.arange(len(commands)) * sim.timestep
    early = t < 0.5
    np.testing.assert_allclose(commands[early], np.outer(t[early] / 0.5, np.full(6, 0.3)),
                               atol=1e-9)
    np.testing.assert_allclose(sim.state().q, goal, atol=2e-3)


@pytest.mark.parametrize('content', ['velocities', 'accelerations'])
def test_velocities_give_cubics_and_accelerations_quintics(sim, content):
    """Points with velocities are joined by cubics, with accelerations by quintics: the
    command at every physics step equals scipy's BPoly of the same data (1e-9)."""
    robot = sim.robot
    sim.reset()
    times = np.array([0.0, 0.6, 1.2, 2.0])
    q = robot.home + np.outer([0.0, 0.15, 0.25, 0.3], [1.0, -1.0, 0.5, 1.0, -0.5, 1.0])
    dq = np.outer([0.0, 0.3, 0.2, 0.0], [1.0, -1.0, 0.5, 1.0, -0.5, 1.0])
    ddq = np.outer([0.0, 0.2, -0.3, 0.0], [1.0, -1.0, 0.5, 1.0, -0.5, 1.0])
    derivs = [q, dq] if content == 'velocities' else [q, dq, ddq]
    start = sim.set_trajectory(robot.joint_names, times, *derivs)
    oracle = BPoly.from_derivatives(times, np.stack(derivs, axis=1))
    while sim.time < start.end_s:
        t = sim.time - start.start_s
        command = sim.reference(sim.time)
        for order in range(3):
            np.testing.assert_allclose(command[order], oracle(t, order), atol=1e-9)
        sim.step(1)


def test_partial_goals_are_refused_unless_allowed():
    """A trajectory for three of six joints is refused by default; with
    allow_partial_joints_goal the others hold their commanded position."""
    strict = Simulator('ur5e')
    robot = strict.robot
    with pytest.raises(InvalidInputError, match='allow_partial_joints_goal'):
        strict.set_trajectory(robot.joint_names[:3], [1.0], [robot.home[:3] + 0.2])
    assert not strict.trajectory_active
    lenient = Simulator('ur5e', controller=ControllerSettings(allow_partial_joints_goal=True))
    lenient.set_trajectory(robot.joint_names[3:], [1.0], [robot.home[3:] + 0.2])
    state = lenient.run_for(1.5)
    np.testing.assert_allclose(state.q[3:], robot.home[3:] + 0.2, atol=2e-3)
    np.testing.assert_allclose(state.q[:3], robot.home[:3], atol=2e-3)


def test_future_start_arrives_at_the_first_point_at_its_time(sim):
    """A start 0.8 s ahead: the command moves from the measured state so that it is at the
    first point at start + its time_from_start, then follows the points."""
    robot = sim.robot
    sim.reset()
    sim.run_for(0.1)
    start = sim.time + 0.8
    q1 = robot.home + 0.1
    result = sim.set_trajectory(robot.joint_names, [0.2, 0.7], [q1, q1 + 0.05],
                                [np.zeros(6), np.zeros(6)], start_time=start)
    assert result.start_s == pytest.approx(start) and result.skipped_points == 0
    np.testing.assert_allclose(sim.reference(start + 0.2)[0], q1, atol=1e-12)
    np.testing.assert_allclose(sim.reference(sim.time)[0], sim.state().q, atol=1e-12)
    state = sim.run_for(start + 0.7 - sim.time + 0.5)
    np.testing.assert_allclose(state.q, q1 + 0.05, atol=2e-3)


def test_past_start_keeps_its_time_base(sim):
    """A start 0.5 s in the past whose first 0.6 s hold the current position: accepted,
    the command is the trajectory at t - start (no shift to now), so the arm arrives at
    the goal at start + 1.5 s; the point already past is counted as skipped."""
    robot = sim.robot
    sim.reset()
    sim.run_for(1.0)
    start = sim.time - 0.5
    goal = robot.home + 0.2
    result = sim.set_trajectory(robot.joint_names, [0.0, 0.6, 1.5],
                                [robot.home, robot.home, goal], start_time=start)
    assert result.skipped_points == 1 and result.end_s == pytest.approx(start + 1.5)
    t_goal = start + 1.5
    np.testing.assert_allclose(sim.reference(t_goal - 0.45)[0],
                               robot.home + 0.2 * 0.45 / 0.9, atol=1e-9)
    sim.run_for(t_goal - sim.time + 0.4)
    np.testing.assert_allclose(sim.state().q, goal, atol=2e-3)


@pytest.mark.parametrize('case, reason', [
    ('ends in the past', 'before now'),
    ('jump from the past', 'jump'),
    ('point velocity', 'protective-stop'),
    ('between points', 'between points 0 and 1'),
    ('from the measured position', 'from the measured position to point 0'),
    ('last velocity', 'not zero'),
])
def test_trajectories_the_arm_would_refuse_are_rejected(sim, case, reason):
    """Trajectories ending in the past, jumping the command, asking 50 rad/s at a point,
    between points or from the measured position (limit pi), or ending with a non-zero
    velocity are refused with the reason, and the arm keeps holding."""
    robot = sim.robot
    sim.reset()
    sim.run_for(1.0)
    names, home, zero = robot.joint_names, robot.home, np.zeros(6)
    far = home + np.array([1.0, 0, 0, 0, 0, 0])
    args = {
        'ends in the past': dict(times=[0.1], positions=[home], start_time=sim.time - 0.5),
        'jump from the past': dict(times=[0.0, 1.0], positions=[far, far],
                                   start_time=sim.time - 0.5),
        'point velocity': dict(times=[0.5, 1.0], positions=[home, home],
                               velocities=[zero + 50.0, zero]),
        'between points': dict(times=[0.5, 0.52], positions=[home, far]),
        'from the measured position': dict(times=[0.02], positions=[far]),
        'last velocity': dict(times=[1.0], positions=[home], velocities=[zero + 0.1]),
    }[case]
    before = sim.state()
    with pytest.raises(InvalidInputError, match=reason):
        sim.set_trajectory(names, **args)
    assert_same_state(sim.state(), before)
    assert not sim.trajectory_active
    np.testing.assert_allclose(sim.run_for(0.5).q, home, atol=1e-4)


def test_write_png_decodes_to_the_same_pixels(tmp_path):
    """The snapshot's PNG encoder against Pillow's decoder (matplotlib's dependency)."""
    from PIL import Image

    from samlfd_ros.robot.render import write_png
    image = np.random.default_rng(0).integers(0, 256, (37, 53, 3), dtype=np.uint8)
    write_png(image, tmp_path / 'x.png')
    with Image.open(tmp_path / 'x.png') as decoded:
        assert decoded.mode == 'RGB' and decoded.size == (53, 37)
        np.testing.assert_array_equal(np.asarray(decoded), image)
    with pytest.raises(ValueError, match=r'\(H, W, 3\)'):
        write_png(image[:, :, 0], tmp_path / 'y.png')
