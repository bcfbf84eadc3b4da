# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Tests of samlfd_ros.robot.feasibility (and its compiled kernels) against oracles.

Oracles: Pinocchio (log6, Jlog6, FK), kinematics.path_ik and timing.time_parameterize
(the references the kernels copy), point clouds sampled in the collision cylinders (for
coal's distances), the cylinders' closed-form lowest points (for the floor's), closed
forms of the constructed cases, and check_reference (every
waypoint from scratch) for the fast path.
"""
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from samlfd_ros.core.framework import SAMLfD, SAMLfDConfig
from samlfd_ros.robot import _kernels
from samlfd_ros.robot import kinematics as kin
from samlfd_ros.robot.errors import InvalidInputError
from samlfd_ros.robot.feasibility import (DISCONTINUOUS, FeasibilityChecker,
                                          FeasibilitySettings, FLOOR_COLLISION, FLOOR_NAME,
                                          JOINT_LIMIT, SELF_COLLISION, SelfCollision,
                                          TOO_LONG, UNREACHABLE)
from samlfd_ros.robot.model import FLOOR_HEIGHT_M, load_robot
from samlfd_ros.robot.timing import time_parameterize

ROBOT = load_robot('ur5e')
HOME_POS, HOME_QUAT = kin.fk_pose(ROBOT, ROBOT.home)


@pytest.fixture(scope='module')
def checker():
    return FeasibilityChecker(ROBOT)


def tool_path(q_path):
    """(positions (T, 3), quaternions (T, 4)) of tool0 along a joint path (FK)."""
    poses = [kin.fk_pose(ROBOT, q) for q in q_path]
    return np.array([p for p, _ in poses]), np.array([q for _, q in poses])


def same(fast, reference, rtol=0.03):
    """Fast and reference results agree: feasible, first index, kind; durations (rtol:
    IK solutions equal within their 1e-6 tolerance change the timing repairs slightly)."""
    assert len(fast) == len(reference)
    for a, b in zip(fast, reference):
        assert (a.feasible, a.first_failing_index, a.kind) == \
            (b.feasible, b.first_failing_index, b.kind), (a, b)
        np.testing.assert_allclose(a.duration_s, b.duration_s, rtol=rtol)


# --------------------------------------------------------------------------- kernels

def test_kernel_log6_jlog6_and_fk_match_pinocchio():
    """log6, Jlog6 (also near a half turn and near identity) and the tool FK of the
    compiled kernels equal Pinocchio's (1e-9, 1e-7, 1e-12)."""
    rng = np.random.default_rng(0)
    placements = [pin.SE3.Random() for _ in range(100)]
    placements[0].rotation = pin.exp3(np.array([np.pi - 1e-9, 0.0, 0.0]))
    placements[1].rotation = pin.exp3(np.array([0.0, 1e-9, 0.0]))
    for M in placements:
        v, w = _kernels.log6(M.rotation.copy(), M.translation.copy())
        np.testing.assert_allclose(np.r_[v, w], pin.log6(M).vector, atol=1e-9)
        np.testing.assert_allclose(_kernels.jlog6(M.rotation.copy(), M.translation.copy()),
                                   pin.Jlog6(M), atol=1e-7)
    checker = FeasibilityChecker(ROBOT)
    for q in rng.uniform(ROBOT.limits.lower, ROBOT.limits.upper, (50, 6)):
        R, p, _, _ = _kernels.forward(q, *checker._chain)
        tool0 = kin.fk(ROBOT, q)
        np.testing.assert_allclose(R, tool0.rotation, atol=1e-12)
        np.testing.assert_allclose(p, tool0.translation, atol=1e-12)


def test_kernel_timing_equals_time_parameterize():
    """The compiled time parameterisation gives time_parameterize's times (1e-12)."""
    s = np.linspace(0.0, 1.0, 150)
    for q in (np.c_[np.sin(2 * np.pi * s), np.cos(3 * s), s ** 2, 0.2 * np.sin(7 * s),
                    0 * s, s],
              np.array([np.zeros(6), np.full(6, 0.01)])):
        expected = time_parameterize(q, ROBOT.limits.velocity, ROBOT.limits.acceleration)
        got = _kernels.time_parameterize_one(q, ROBOT.limits.velocity,
                                             ROBOT.limits.acceleration, 200)
        np.testing.assert_allclose(got, expected, atol=1e-12)


def test_kernel_path_ik_equals_path_ik(checker):
    """The compiled path IK gives kinematics.path_ik's joints (1e-6), first failed waypoint
    and failure kind: a cold start that needs restarts, a solvable arc, and the line that
    is reachable but not continuously (elbow singularity)."""
    cold = kin.fk_pose(ROBOT, np.array([1.75, 2.75, 0.10, 4.69, -0.39, -0.44]))
    start, end = np.array([-0.073, 0.442, 0.116]), np.array([0.444, -0.454, 0.566])
    cases = [
        (np.tile(cold[0], (3, 1)), np.tile(cold[1], (3, 1))),
        (HOME_POS + np.outer(np.linspace(0, 1, 50), [0.1, 0.05, -0.05]),
         np.tile(HOME_QUAT, (50, 1))),
        (start + np.outer(np.linspace(0.0, 1.0, 100), end - start),
         np.tile(HOME_QUAT, (100, 1))),
    ]
    codes = {None: 0, UNREACHABLE: _kernels.UNREACHABLE, DISCONTINUOUS: _kernels.DISCONTINUOUS}
    for positions, quats in cases:
        expected = kin.path_ik(ROBOT, positions, quats, ROBOT.home)
        R_des, p_des = checker._targets(positions[None], quats[None])
        q, first, code, _, _, _ = _kernels.path_ik_batch(
            # a writable start, as the checker passes it (the signature setup compiled)
            R_des, p_des, np.array([len(positions)]), ROBOT.home.copy(), checker._seeds,
            checker._chain, ROBOT.limits.lower, ROBOT.limits.upper, 0.25, 1e-6, 1e-6, 100,
            1e-6, 0.2)
        assert first[0] == (-1 if expected.success else expected.first_failed_index)
        assert code[0] == codes[expected.failure]
        np.testing.assert_allclose(q[0], expected.q, atol=1e-6)


# --------------------------------------------------------------------------- self-collision

def cylinder_points(geometry_object, n=14):
    """Points (m, 3) filling a collision cylinder, in its parent joint's frame."""
    shape = geometry_object.geometry
    r, h = shape.radius, shape.halfLength
    rho, phi, z = np.meshgrid(np.linspace(0, r, n // 2), np.linspace(0, 2 * np.pi, 2 * n),
                              np.linspace(-h, h, n))
    local = np.c_[(rho * np.cos(phi)).ravel(), (rho * np.sin(phi)).ravel(), z.ravel()]
    placement = geometry_object.placement
    return local @ placement.rotation.T + placement.translation


def link_objects(collision):
    """The links' collision geometries (cylinders), the floor left out."""
    return [go for go in collision.geometry.geometryObjects if go.name != FLOOR_NAME]


def test_coal_distances_match_sampled_cylinders():
    """For 30 random configurations the pair distances (coal) agree with the distance of
    point clouds filling the cylinders (Pinocchio FK): separated pairs within the cloud's
    spacing above, overlapping pairs overlap in the clouds too."""
    collision = SelfCollision(ROBOT)
    model, objects = ROBOT.pin_model, link_objects(collision)
    clouds = [cylinder_points(go) for go in objects]
    spacing = 0.012
    data = model.createData()
    rng = np.random.default_rng(4)
    for q in rng.uniform(ROBOT.limits.lower, ROBOT.limits.upper, (30, 6)):
        d = collision.distances(q)
        pin.forwardKinematics(model, data, q)
        world = [cloud @ data.oMi[go.parentJoint].rotation.T
                 + data.oMi[go.parentJoint].translation for cloud, go in zip(clouds, objects)]
        for k, (a, b) in enumerate(collision.pairs):
            if FLOOR_NAME in collision.pair_names[k]:
                continue
            sampled = cKDTree(world[a]).query(world[b])[0].min()
            if d[k] > spacing:
                assert d[k] - 1e-9 <= sampled <= d[k] + spacing
            elif d[k] < -spacing:
                assert sampled < spacing


def test_adjacent_links_are_not_pairs():
    """Pairs are every two links not joined by a joint: 15 of 21 for the six links and
    the base; home is free of collisions."""
    collision = SelfCollision(ROBOT)
    joints = [go.parentJoint for go in collision.geometry.geometryObjects]
    pairs = {tuple(sorted((joints[a], joints[b]))) for a, b in collision.pairs}
    assert len(pairs) == 15 and all(b - a >= 2 for a, b in pairs)
    assert collision.colliding_pair(ROBOT.home, 0.0) is None


def test_reach_bounds_how_far_a_move_carries_every_link():
    """A joint move dq displaces every point of geometry g by at most |dq| @ reach[:, g]
    (sampled points, random configuration pairs)."""
    collision = SelfCollision(ROBOT)
    model, objects = ROBOT.pin_model, link_objects(collision)
    clouds = [cylinder_points(go, n=6) for go in objects]
    data_a, data_b = model.createData(), model.createData()
    rng = np.random.default_rng(5)
    for _ in range(40):
        qa = rng.uniform(ROBOT.limits.lower, ROBOT.limits.upper)
        qb = qa + rng.normal(0.0, 0.2, 6)
        pin.forwardKinematics(model, data_a, qa)
        pin.forwardKinematics(model, data_b, qb)
        bound = np.abs(qb - qa) @ collision.reach
        for g, (cloud, go) in enumerate(zip(clouds, objects)):
            pa = cloud @ data_a.oMi[go.parentJoint].rotation.T + \
                data_a.oMi[go.parentJoint].translation
            pb = cloud @ data_b.oMi[go.parentJoint].rotation.T + \
                data_b.oMi[go.parentJoint].translation
            assert np.max(np.linalg.norm(pb - pa, axis=1)) <= bound[g] + 1e-12


def lowest_point(go, data):
    """z [m] of the lowest point of a collision cylinder (closed form: its axis's ends
    and the rim's drop r sqrt(1 - a_z^2))."""
    placement = data.oMi[go.parentJoint] * go.placement
    axis_z = placement.rotation[2, 2]
    return placement.translation[2] - abs(axis_z) * go.geometry.halfLength \
        - go.geometry.radius * np.sqrt(max(0.0, 1.0 - axis_z ** 2))


def test_the_floor_pairs_with_every_moving_link_and_measures_their_height():
    """The floor pairs with the links from the upper arm on (not the base and the
    shoulder, which stand on it), and for 40 random configurations its distance to each
    is the link's lowest point above the plane z = FLOOR_HEIGHT_M (closed form, when
    above; a penetration when below)."""
    collision = SelfCollision(ROBOT)
    model, objects = ROBOT.pin_model, collision.geometry.geometryObjects
    floor = [k for k, names in enumerate(collision.pair_names) if FLOOR_NAME in names]
    joints = sorted(objects[int(b if objects[int(a)].name == FLOOR_NAME else a)].parentJoint
                    for a, b in collision.pairs[floor])
    assert joints == [2, 3, 4, 5, 6]
    data = model.createData()
    rng = np.random.default_rng(7)
    n_below = 0
    for q in rng.uniform(ROBOT.limits.lower, ROBOT.limits.upper, (40, 6)):
        d = collision.distances(q)
        pin.forwardKinematics(model, data, q)
        for k in floor:
            a, b = collision.pairs[k]
            link = objects[int(b if objects[int(a)].name == FLOOR_NAME else a)]
            height = lowest_point(link, data) - FLOOR_HEIGHT_M
            if height > 1e-6:
                assert d[k] == pytest.approx(height, abs=1e-6)
            else:
                assert d[k] <= 1e-6
                n_below += 1
    assert n_below > 0  # random configurations do reach through the floor


def test_certified_scan_finds_the_same_first_collision_with_fewer_checks():
    """On 40 random joint paths (some folding the arm), each followed by a neighbour 0.02
    rad away that the first one's distance computations may certify, the certified scan
    reports the first colliding waypoint and pair of the every-waypoint scan, computing
    distances at far fewer waypoints."""
    collision = SelfCollision(ROBOT)
    rng = np.random.default_rng(6)
    n_checks, n_paths = 0, 0
    for _ in range(40):
        a = rng.uniform(ROBOT.limits.lower, ROBOT.limits.upper) * 0.5
        b = a + rng.normal(0.0, 1.0, 6)
        q_path = a + np.outer(np.linspace(0.0, 1.0, 200), b - a)
        known = None
        for path in (q_path, q_path + rng.uniform(-0.02, 0.02, 6)):
            expected = collision.first_collision(path, 0.0, 200)
            k, pair, checks, made = collision.first_collision_certified(path, 0.0, 200, known)
            assert (k, pair) == expected
            n_checks += checks
            n_paths += 1
            known = made
    assert n_checks < 0.2 * n_paths * 200


# --------------------------------------------------------------------------- feasibility

def test_a_wrist_through_the_floor_is_a_floor_collision(checker):
    """Lowering tool0 from home straight down (tool down) to 3 cm under the floor fails
    at the first waypoint where some link's closed-form lowest point is below
    FLOOR_HEIGHT_M, with kind floor_collision and its name; the same path stopped where
    every link is 2 cm above the floor passes, and check_reference agrees."""
    model = ROBOT.pin_model
    data = model.createData()
    collision = SelfCollision(ROBOT)
    links = link_objects(collision)

    def lowest(q):
        pin.forwardKinematics(model, data, q)
        heights = [lowest_point(go, data) for go in links if go.parentJoint >= 2]
        return min(heights) - FLOOR_HEIGHT_M

    drops = np.linspace(0.0, HOME_POS[2] - FLOOR_HEIGHT_M + 0.03, 200)
    positions = HOME_POS + np.outer(drops, [0.0, 0.0, -1.0])
    quats = np.tile(HOME_QUAT, (200, 1))
    ik = kin.path_ik(ROBOT, positions, quats, ROBOT.home)
    assert ik.success
    heights = np.array([lowest(q) for q in ik.q])
    below = np.flatnonzero(heights < 0.0)
    assert below.size and heights[0] > 0.1
    stop = int(np.flatnonzero(heights > 0.02)[-1]) + 1
    result, reference = (checker.check(positions[None], quats)[0],
                         checker.check_reference(positions[None], quats)[0])
    for r in (result, reference):
        assert not r.feasible and r.kind == FLOOR_COLLISION, r
        assert r.first_failing_index == below[0]
        assert 'touches the floor' in r.reason
    above = checker.check(positions[None, :stop], quats[:stop])[0]
    assert above.feasible, above.reason


def test_folding_the_arm_into_itself_is_a_self_collision(checker):
    """Bending the elbow from home to 3.1 rad (the forearm onto the upper arm) fails with
    a self-collision at the first waypoint where coal's collision test, run on that known
    joint path, finds one."""
    q_path = ROBOT.home + np.outer(np.linspace(0.0, 1.0, 120), [0, 0, 3.1 - np.pi / 2, 0, 0, 0])
    positions, quats = tool_path(q_path)
    collision = SelfCollision(ROBOT)
    first = next(k for k, q in enumerate(q_path) if collision.colliding_pair(q, 0.0) is not None)
    assert 0 < first < 120
    result = checker.check(positions[None], quats[None])[0]
    assert not result.feasible and result.kind == SELF_COLLISION
    assert result.first_failing_index == first and 'self-collision' in result.reason
    same([result], checker.check_reference(positions[None], quats[None]))


def test_out_of_reach_reports_the_first_failing_waypoint(checker):
    """A reproduction that goes on 1.3 m to 2 m from the base after 20 waypoints near
    home: unreachable at waypoint 20, the first farther from the shoulder than the sum of
    the arm's link lengths (no configuration reaches it), the earlier ones solved."""
    model = ROBOT.pin_model
    reach = sum(np.linalg.norm(model.jointPlacements[j].translation)
                for j in range(2, model.njoints))
    near = HOME_POS + np.outer(np.linspace(0.0, 1.0, 20), [0.05, 0.0, 0.0])
    far = np.outer(np.linspace(1.3, 2.0, 20), [0.0, -1.0, 0.0]) + [0.0, 0.0, 0.3]
    positions = np.vstack([near, far])
    shoulder = model.jointPlacements[1].translation
    beyond = np.linalg.norm(positions - shoulder, axis=1) > reach
    assert not beyond[:20].any() and beyond[20:].all()
    result = checker.check(positions[None])[0]
    assert not result.feasible and result.kind == UNREACHABLE
    assert result.first_failing_index == 20 and 'waypoint 20 of 40' in result.reason
    same([result], checker.check_reference(positions[None]))


def test_stretching_out_of_the_workspace_is_not_called_unreachable_too_early(checker):
    """A line from home 1.5 m outward stretches the arm through the elbow singularity: the
    fast check and the reference agree on where and why it fails, and every waypoint
    before is reachable by ik() with restarts of its own."""
    positions = HOME_POS + np.outer(np.linspace(0.0, 1.0, 60), [0.0, -1.5, 0.0])
    result = checker.check(positions[None])[0]
    k = result.first_failing_index
    assert not result.feasible and result.kind in (UNREACHABLE, DISCONTINUOUS) and 0 < k < 60
    for position in positions[:k]:
        assert kin.ik(ROBOT, position, HOME_QUAT, ROBOT.home, rng_seed=3).success
    same([result], checker.check_reference(positions[None]))


def test_joint_limit_margin(checker):
    """Turning the tool about its own axis by 2 pi + 0.3 rad at home turns wrist 3 with it:
    infeasible at the first waypoint whose turn exceeds 2 pi - margin (closed form)."""
    angle = np.linspace(0.0, 2 * np.pi + 0.3, 200)
    quats = (Rotation.from_quat(HOME_QUAT) * Rotation.from_rotvec(
        np.outer(angle, [0.0, 0.0, 1.0]))).as_quat()
    positions = np.tile(HOME_POS, (200, 1))
    margin = checker.settings.joint_margin_rad
    result = checker.check(positions[None], quats[None])[0]
    assert not result.feasible and result.kind == JOINT_LIMIT
    assert result.first_failing_index == int(np.argmax(np.abs(angle) > 2 * np.pi - margin))
    assert 'wrist_3_joint' in result.reason
    same([result], checker.check_reference(positions[None], quats[None]))


def test_a_reachable_arc_is_feasible_with_its_duration(checker):
    """A 20 cm arc near home is feasible; its duration is time_parameterize's on the path
    IK of kinematics.path_ik (3 %), and max_duration_s below it makes it infeasible."""
    s = np.linspace(0.0, 1.0, 120)
    positions = HOME_POS + np.c_[0.2 * s, 0.05 * np.sin(np.pi * s), -0.03 * s]
    result = checker.check(positions[None])[0]
    assert result.feasible and result.first_failing_index is None and result.reason == ''
    q = kin.path_ik(ROBOT, positions, np.tile(HOME_QUAT, (120, 1)), ROBOT.home).q
    expected = time_parameterize(q, ROBOT.limits.velocity, ROBOT.limits.acceleration)[-1]
    assert result.duration_s == pytest.approx(expected, rel=0.03)
    strict = checker.with_settings(max_duration_s=0.5 * expected)
    too_long = strict.check(positions[None])[0]
    assert not too_long.feasible and too_long.kind == TOO_LONG
    assert 'max_duration_s' in too_long.reason


def test_fast_path_gives_the_reference_answers_on_a_grid(checker):
    """Over a 3 x 3 x 3 grid of ja / lte / dmp reproductions of a reach that runs partly
    out of the workspace (81 reproductions), the fast check gives the answers of checking
    every waypoint from scratch: feasible, first failing waypoint, kind (durations 3 %);
    both feasible and infeasible reproductions occur."""
    s = np.linspace(0.0, 1.0, 120)[:, None]
    demo = HOME_POS + s * np.array([0.2, 0.15, -0.1])
    framework = SAMLfD(demo, SAMLfDConfig(points_per_dim=3, half_width=0.25))
    grid = framework.make_grid()
    kinds = set()
    for name in framework.config.representations:
        trajectories = np.asarray(framework.reproduce_batch(name, grid.points))
        fast = checker.check(trajectories)
        same(fast, checker.check_reference(trajectories))
        kinds |= {r.kind for r in fast}
    assert '' in kinds and len(kinds) > 1


def test_callback_signature_and_start_configuration(checker):
    """__call__ returns (feasible (G,) bool, G reasons, '' where feasible) for shared or
    per-reproduction orientations; with_q_start changes where path IK starts."""
    s = np.linspace(0.0, 1.0, 40)[:, None]
    ok = HOME_POS + s * [0.1, 0.0, 0.0]
    far = HOME_POS + s * [0.0, -1.5, 0.0]
    trajectories = np.stack([ok, far])
    feasible, reasons = checker(trajectories, np.tile(HOME_QUAT, (40, 1)))
    assert feasible.dtype == bool and feasible.tolist() == [True, False]
    assert reasons[0] == '' and 'unreachable' in reasons[1]
    feasible, _ = checker(trajectories, np.tile(HOME_QUAT, (2, 40, 1)))
    assert feasible.tolist() == [True, False]
    checker.warm_up()  # runs the kernels once; returns nothing
    moved = checker.with_q_start(ROBOT.home + 0.01)
    assert moved.check(ok[None])[0].feasible
    np.testing.assert_allclose(moved.q_start, ROBOT.home + 0.01)


@pytest.mark.parametrize('trajectories, orientations', [
    (np.zeros((2, 5)), None),
    (np.zeros((2, 0, 3)), None),
    (np.zeros((2, 5, 3)), np.zeros((5, 4))),
    (np.zeros((2, 5, 3)), np.ones((3, 4))),
    (np.full((2, 5, 3), np.nan), None),
])
def test_bad_input_raises(checker, trajectories, orientations):
    """Wrong shapes, no samples, zero quaternions and NaN raise InvalidInputError."""
    with pytest.raises(InvalidInputError):
        checker(trajectories, orientations)


def test_settings_are_validated():
    """Negative margins, a speed_scale outside (0, 1] and a non-positive max duration are
    refused with the name of the setting."""
    for bad in (dict(joint_margin_rad=-0.1), dict(speed_scale=1.5),
                dict(max_duration_s=0.0)):
        with pytest.raises(InvalidInputError, match=next(iter(bad))):
            FeasibilitySettings(**bad)


def test_an_unreachable_first_waypoint_names_the_start_configuration(checker):
    """Waypoint 0 has no previous waypoint: its reason names the start configuration the
    IK was seeded from; a later waypoint names the previous one."""
    s = np.linspace(0.0, 1.0, 40)[:, None]
    away = HOME_POS + [2.0, 0.0, 0.0] + s * [0.1, 0.0, 0.0]
    out = HOME_POS + s * [0.0, -1.5, 0.0]
    _, reasons = checker(np.stack([away, out]), np.tile(HOME_QUAT, (40, 1)))
    assert 'waypoint 0' in reasons[0] and 'from the start configuration' in reasons[0]
    assert 'waypoint 0' not in reasons[1] and 'from the previous waypoint' in reasons[1]


def test_an_unreachable_start_is_solved_once_for_all_representations():
    """The regions' representations start at the same grid points: an unreachable
    waypoint 0 is found once and remembered, per start configuration and settings.

    Answers equal those of a checker that remembers nothing, for every representation
    (and check_reference's for six whose start is unreachable, the starts being the grid
    points every representation shares; the fast path against check_reference on a
    whole grid is the test above); the second and
    third representation's calls hand the IK kernel only the reproductions with a
    reachable start, one path each; another start configuration solves its starts
    afresh, and a checker with other settings remembers nothing.
    """
    s = np.linspace(0.0, 1.0, 30)[:, None]
    start = HOME_POS + np.array([0.35, -0.25, 0.25])  # near the edge of the reach
    demo = start + s * np.array([-0.25, 0.1, -0.15])
    framework = SAMLfD(demo, SAMLfDConfig(points_per_dim=3, half_width=0.3))
    points = framework.make_grid().points
    calls = []

    def spied(checker):  # records what each call hands the kernel: (paths, waypoints)
        kernel = type(checker)._ik_kernel.__get__(checker)

        def spy(R_des, p_des, n_points):
            calls.append((p_des.shape[0], n_points))
            return kernel(R_des, p_des, n_points)

        checker._ik_kernel = spy
        return checker

    checker = spied(FeasibilityChecker(ROBOT))
    unreachable_starts = None
    for name in framework.config.representations:
        trajectories = np.asarray(framework.reproduce_batch(name, points))
        calls.clear()
        fast = checker.check(trajectories)
        same(fast, FeasibilityChecker(ROBOT).check(trajectories))
        at_start = [r.kind == UNREACHABLE and r.first_failing_index == 0 for r in fast]
        if unreachable_starts is None:
            unreachable_starts = at_start
            six = np.flatnonzero(at_start)[:6]
            same([fast[i] for i in six], checker.check_reference(trajectories[six]))
            assert 0 < sum(at_start) < len(at_start)
            assert calls == [(len(points), 1), (len(points) - sum(at_start), len(s))]
        else:
            assert at_start == unreachable_starts
            assert calls == [(len(points) - sum(at_start), trajectories.shape[1])]
    moved = spied(checker.with_q_start(ROBOT.home + 0.02))
    calls.clear()
    same(moved.check(trajectories),
         FeasibilityChecker(ROBOT).with_q_start(ROBOT.home + 0.02).check(trajectories))
    assert calls[0] == (len(points), 1)
    assert checker.with_settings(restarts=3)._starts == {}
