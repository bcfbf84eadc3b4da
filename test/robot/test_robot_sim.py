# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Tests of samlfd_ros.robot.sim: the MuJoCo UR5e against Pinocchio, tracking, freedrive."""
import time

import numpy as np
import pytest
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation

from samlfd_ros.robot import kinematics as kin
from samlfd_ros.robot.errors import InvalidInputError
from samlfd_ros.robot.orientation import slerp_along_path
from samlfd_ros.robot.sim import Simulator
from samlfd_ros.robot.timing import time_parameterize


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


def test_scene_setup(sim):
    """500 Hz, implicitfast, gravity, a floor, six servos with Menagerie-range gains."""
    import mujoco
    model = sim.model
    assert model.opt.timestep == pytest.approx(0.002)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    np.testing.assert_allclose(model.opt.gravity, [0, 0, -9.81])
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, 'floor') >= 0
    assert model.nu == 6
    np.testing.assert_allclose(model.actuator_gainprm[:, 0], [2000] * 3 + [500] * 3)
    np.testing.assert_allclose(-model.actuator_biasprm[:, 2], [400] * 3 + [100] * 3)
    np.testing.assert_allclose(model.key('home').qpos, sim.robot.home)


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
    robot = sim.robot
    pos0, quat0 = kin.fk_pose(robot, robot.home)
    s = np.linspace(0, 1, 300)
    positions = pos0 + np.c_[0.15 * np.sin(2 * np.pi * s), -0.1 * (1 - np.cos(2 * np.pi * s)),
                             0.1 * np.sin(np.pi * s)]
    quat1 = (Rotation.from_quat(quat0) * Rotation.from_euler('xyz', [0.3, 0.2, 0.5])).as_quat()
    res = kin.path_ik(robot, positions, slerp_along_path(positions, quat0, quat1), robot.home)
    assert res.success, res.message
    times = time_parameterize(res.q, robot.limits.velocity, robot.limits.acceleration,
                              speed_scale)
    return res.q, times


def test_trajectory_tracking_rms_under_2mm(sim):
    """A time-parameterised path (full speed) is tracked with tool0 RMS error < 2 mm against
    the FK of the commanded spline, and ends within 0.1 mm of the last waypoint."""
    robot = sim.robot
    q_path, times = tracked_path(sim, 1.0)
    sim.reset(q_path[0])
    sim.set_trajectory(robot.joint_names, times[1:], q_path[1:])
    reference = CubicSpline(times, q_path, axis=0, bc_type='clamped')
    errors = []
    for _ in range(int(round(times[-1] / sim.timestep))):
        sim.step(5)
        state = sim.state()
        ref_pos = kin.fk(robot, reference(min(state.time, times[-1]))).translation
        errors.append(np.linalg.norm(state.tool0_pos - ref_pos))
        if state.time >= times[-1]:
            break
    rms = float(np.sqrt(np.mean(np.square(errors))))
    assert rms < 2e-3
    final = sim.run_for(0.5)
    assert np.linalg.norm(final.tool0_pos - kin.fk(robot, q_path[-1]).translation) < 1e-4
    assert not sim.trajectory_active and sim.warnings() == {}


def test_new_trajectory_replaces_running_one_smoothly(sim):
    """A second trajectory sent mid-motion starts from the current reference: the joint
    velocity does not jump (< 0.05 rad/s per 2 ms step) and the arm ends at its goal."""
    robot = sim.robot
    sim.reset()
    sim.set_trajectory(robot.joint_names, [2.0], [robot.home + 0.8])
    sim.run_for(1.0)
    goal = robot.home - 0.3
    before = sim.state().dq
    sim.set_trajectory(robot.joint_names[:3], [1.5], [goal[:3]])
    sim.step(1)
    assert np.max(np.abs(sim.state().dq - before)) < 0.05
    state = sim.run_for(3.0)
    np.testing.assert_allclose(state.q[:3], goal[:3], atol=1e-4)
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


@pytest.mark.parametrize('names, times, positions', [
    (['shoulder_pan_joint', 'no_such_joint'], [1.0], [[0.0, 0.0]]),
    (['shoulder_pan_joint'], [1.0, 1.0], [[0.0], [0.1]]),
    (['shoulder_pan_joint'], [1.0, 0.5], [[0.0], [0.1]]),
    (['shoulder_pan_joint'], [-1.0], [[0.0]]),
    (['shoulder_pan_joint'], [1.0], [[np.nan]]),
    (['shoulder_pan_joint'], [1.0], [[0.0, 1.0]]),
    (['elbow_joint'], [1.0], [[4.0]]),
    (['elbow_joint', 'elbow_joint'], [1.0], [[0.0, 0.0]]),
    ('elbow_joint', [1.0], [[0.0]]),
])
def test_bad_trajectory_is_rejected_and_state_unchanged(sim, names, times, positions):
    """Unknown or repeated joint names, non-increasing or negative times, NaN, wrong
    shapes and out-of-limit targets raise InvalidInputError; the running motion goes on."""
    robot = sim.robot
    sim.reset()
    sim.set_trajectory(robot.joint_names, [1.0], [robot.home + 0.2])
    sim.run_for(0.2)
    before = sim.state()
    with pytest.raises(InvalidInputError) as err:
        sim.set_trajectory(names, times, positions)
    assert str(err.value)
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
    """run_for(realtime=True) takes at least the simulated time; rate=4 about a quarter."""
    sim.reset()
    start = time.perf_counter()
    sim.run_for(0.2, realtime=True)
    assert time.perf_counter() - start >= 0.19
    start = time.perf_counter()
    sim.run_for(0.4, realtime=True, rate=4.0)
    assert 0.09 <= time.perf_counter() - start < 0.3


def test_snapshot_writes_png_or_returns_false(sim, tmp_path):
    """snapshot returns a bool and never raises; when True the file is a PNG."""
    path = tmp_path / 'scene.png'
    ok = sim.snapshot(path, width=160, height=120)
    assert isinstance(ok, bool)
    if ok:
        assert path.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
