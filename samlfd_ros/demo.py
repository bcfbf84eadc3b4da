# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""The main job end to end: teach, record, generalise and execute on the simulated UR5e.

``samlfd-demo`` (``make demo``) starts sim_bridge, demo_recorder, samlfd_server and
executor as separate processes on a private ROS_DOMAIN_ID, teaches a skill by
freedrive with a scripted virtual hand, lets the recorder write the bag, has the
server compute 3-D similarity regions (once: the demo loads the result the server
saves), asks ~/reproduce from new initial points in different regions and runs each
plan on the arm with the executor's ~/execute (a ~/reproduce is a query: the executor's
auto_execute stays off). ``--from-bag`` skips teaching and replays a recorded bag with
bag_replay instead.

Recorded skills (``--skill hello``, ``--skill writing`` or ``--skill SOURCE``, any
demonstration source such as ``data/WRITING_dataset.h5:file2/demo3``): nothing is taught;
the demo imports the skill into a bag (``samlfd bag import``: placed where the arm
reaches it by samlfd_ros.core.placement, "hello" skill_length wide on a vertical plane,
the GT writing on a table, tool down), the server learns it from that bag (its
``demo_bag``) and computes robot-aware regions on a grid recorded_half_width around its
start, and the executor writes it from points in different regions; letters.png shows
the letters as written: the demonstration, every executed reproduction and the tool
path the arm followed.

``--space joint`` teaches the same skill and records it in joint space (the recorder's
``space:=joint``): the server learns the joint path (T, 6) [rad], computes its regions
over a joint grid around the demonstrated start configuration (``joint_grid`` points per
joint, scored with ``joint_metric``), and the executor runs each plan as a joint path, no
IK. Three executions start from configurations in different regions: two asked by
~/reproduce at the tool pose (FK) of a grid configuration, the third from where the arm
is (~/reproduce_from_current) after the arm is moved ``joint_nudge_deg`` per joint away
from the demonstrated start. The infeasible request is asked in task space only.

Robot-aware (``feasibility``): the skill is taught from ``teach_start``, high and out
towards the edge of the UR5e's reach, so part of the grid lies where no reproduction
can be executed; the server checks every reproduction on the robot (from the arm's
current joints), the region figures show the infeasible class, and the demo asks for
one infeasible point too: it must be refused with the reasons while the arm stays put.

:meth:`Demo.run` returns a frozen :class:`DemoResult`; figures, report.md and
report.json (``output/demo-<timestamp>/``) are a pure function of it
(:mod:`samlfd_ros.demo_report`). Settings come from config/demo.yaml, each one
overridable on the command line (:mod:`samlfd_ros.demo_settings`); the skills the hand
teaches are :mod:`samlfd_ros.demo_skills`'s.
"""
from dataclasses import dataclass, field, replace
import datetime
from pathlib import Path
import sys
import time
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .demo_report import regions_text, summary_table, write_reports
from .demo_settings import build_parser, DemoSettings, settings_from_args
from .demo_skills import metric_rationale, min_jerk, recorded_source, skill_path
from .nodes import interfaces as names


# ------------------------------------------------------------------------------- results
@dataclass(frozen=True)
class Execution:
    """One new point: the server's answer, the executor's result, the paths."""

    point: Tuple[float, ...]
    representation: str
    similarity: float
    region: str
    classifier_agreed: bool
    saved_model_representation: Optional[str]
    success: bool
    message: str
    rms_error_m: float
    max_error_m: float
    final_error_m: float
    duration_s: float
    ik_max_position_error_m: float
    ik_max_orientation_error_rad: float
    planned: np.ndarray              # (T, 3) [m] the plan
    executed: np.ndarray             # (N, 4) stamp [s], tool0 x, y, z [m], request to end
    # [s] the trajectory's stamp and its approach from where the arm was (duration_s
    # includes it): the executor judged the samples stamped from start + approach to
    # start + duration_s
    trajectory_start_s: float = float('nan')
    approach_duration_s: float = float('nan')
    # a joint-space skill's execution: point is the start configuration [rad], asked by
    # ~/reproduce at its tool pose or from where the arm was (~/reproduce_from_current);
    # the executor judged it in joint space [rad]
    space: str = 'task'
    request: str = 'reproduce'
    max_joint_error_rad: float = float('nan')
    final_joint_error_rad: float = float('nan')


@dataclass(frozen=True)
class Refusal:
    """A request at a point where no reproduction is feasible: refused, arm unmoved."""

    point: Tuple[float, ...]
    refused: bool                    # the server answered an empty plan
    message: str                     # its reason
    moved_m: float                   # [m] largest tool0 move until the report came
    extra_results: int = 0           # execution results beyond the executions' own

    @property
    def success(self) -> bool:
        """True when refused, the arm stayed within 1 mm and nothing else was executed."""
        return self.refused and self.moved_m < 1e-3 and self.extra_results == 0


@dataclass(frozen=True)
class DemoResult:
    """Everything a run produced; the reports are a pure function of it."""

    settings: DemoSettings
    output: Path
    domain_id: int
    bag: str
    recorder_message: str
    taught_path_length_m: Optional[float]
    demonstration_samples: int
    demonstration_length_m: float
    regions: Dict[str, object]       # the server's compute_regions summary
    regions_wall_time_s: float
    metric_rationale: str
    model: object                    # the server's SAMLfD, loaded from its result file
    executions: Tuple[Execution, ...]
    refusal: Optional[Refusal]       # the infeasible request (None: feasibility off)
    final_joints: Tuple[List[str], np.ndarray]
    duration_s: float
    stopped: Dict[str, object]       # how the node processes ended
    phases_s: Dict[str, float] = field(default_factory=dict)  # [s] wall, by phase, in order
    # a recorded skill: the imported bag's custom_data (core.placement's metadata: what
    # was placed where, the orientation rule, the plane written on); None when taught
    placement: Optional[Dict[str, str]] = None

    @property
    def success(self) -> bool:
        """True when every execution succeeded and an infeasible request was refused."""
        return bool(self.executions) and all(e.success for e in self.executions) and \
            (self.refusal is None or self.refusal.success)


#: [rad] per joint: how close to the nudged start the arm must come before the demo asks
#: from where it is; the nudged start's region must hold that far around it.
NUDGE_SETTLE = 1e-3


def choose_points(model, k: int, inner: float = 0.7, exclude: Sequence[str] = ()
                  ) -> np.ndarray:
    """Return K grid points in different regions, away from the centre and the grid's edge.

    Candidates lie within ``inner`` of the half-width of the centre (per axis; the
    corners are where every representation is least similar), off the centre itself,
    and where a representation runs (not none, not infeasible, not one of ``exclude``,
    representation names, when another is left). For every
    representation that wins a candidate, the candidate where it wins by the largest
    similarity margin; while fewer than K, the same for each representation that wins
    only beyond ``inner`` (an outer shell of the grid); the rest by farthest-point
    sampling.
    """
    r = model.regions
    pts = r.grid.points
    # a dimension the grid holds at its centre (half-width 0) is no offset
    width = np.where(r.grid.half_width > 0, r.grid.half_width, 1.0)
    offset = np.abs(pts - r.grid.center) / width
    runs = r.best < len(r.representations)    # a representation, not none / infeasible
    kept = runs & ~np.isin(r.best_names, list(exclude))
    runs = kept if kept.any() else runs
    candidates = (offset.max(axis=1) <= inner + 1e-9) & (offset.max(axis=1) > 1e-9) & runs
    if not candidates.any():
        candidates = (offset.max(axis=1) > 1e-9) & runs
    S = r.similarity
    chosen: List[int] = []
    outer = (offset.max(axis=1) > 1e-9) & runs & ~candidates
    for pool in (candidates, outer):
        for j in range(len(r.representations)):
            mask = pool & (r.best == j)
            if not mask.any() or len(chosen) >= k or np.any(r.best[chosen] == j):
                continue
            others = np.delete(S, j, axis=1)
            margin = S[:, j] - (others.max(axis=1) if others.size else 0.0)
            chosen.append(int(np.argmax(np.where(mask, margin, -np.inf))))
    while len(chosen) < k:
        spread = np.min(np.linalg.norm(pts[:, None] - pts[chosen][None], axis=2), axis=1) \
            if chosen else offset.max(axis=1)
        chosen.append(int(np.argmax(np.where(candidates, spread, -1.0))))
    return pts[chosen[:k]]


# ------------------------------------------------------------------------ the demo itself
class Demo:
    """Runs the demo: the node processes and one system client beside them."""

    def __init__(self, settings: DemoSettings, say: Callable[[str], None] = print):
        self.s = settings
        self.say = say

    def run(self, after: Optional[Callable[..., None]] = None) -> DemoResult:
        """Run the whole demo and return its result (the processes are stopped).

        after(procs, client), when given, runs once the executions are done, before the
        processes are stopped (``--ui`` serves the GUI there until Ctrl-C).
        """
        import threading
        from .core.framework import preload_classifier
        from .core.result_file import load_result
        from .system import NodeProcesses, private_domain_id, SystemClient
        s = self.s
        source = recorded_source(s)  # a bad recorded skill stops here, before any node
        if source is not None and s.from_bag:
            raise SystemExit(f'--skill {s.skill} is a recorded skill and --from-bag '
                             f'{s.from_bag} a bag to replay: give one of them')
        if source is not None and s.space == 'joint':
            raise SystemExit(f'--skill {s.skill} is a recorded tool path: it has no joint '
                             f'path to learn; use --space task')
        t_start = time.monotonic()
        # scikit-learn's import (a second) while the nodes start, not when the result loads
        threading.Thread(target=preload_classifier, daemon=True, name='preload').start()
        stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
        out = Path(s.out or f'output/demo-{stamp}').resolve()
        out.mkdir(parents=True, exist_ok=True)
        domain = s.domain_id if s.domain_id >= 0 else private_domain_id()
        record: Dict[str, object] = {}
        phases: Dict[str, float] = {}
        t_phase = [time.monotonic()]

        def phase(name: str) -> None:  # the wall time since the last phase ended is name's
            now = time.monotonic()
            phases[name] = round(now - t_phase[0], 3)
            t_phase[0] = now

        placement = None
        if source is not None:
            placement = self._import(source, out, record)
            phase('import')
        mode = 'import' if source is not None else 'replay' if s.from_bag else 'teach'
        with NodeProcesses(out / 'logs', domain) as procs, \
                SystemClient(domain, 'samlfd_demo', alive=procs.check_alive) as client:
            self._start_nodes(procs, client, out, mode, record.get('bag', ''))
            phase('start_nodes')
            if mode == 'replay':
                self._replay_bag(procs, record)
                phase('replay')
            elif mode == 'teach':
                self._teach(client, out, record)
                phase('teach')
            self.say('computing similarity regions ...')
            if mode == 'import':  # the server reads the bag itself; so does the demo
                from .nodes import bag_io, conversions
                demo = conversions.path_to_arrays(bag_io.read_demonstration(record['bag']))
            else:
                demo = client.demonstration(s.timeout)
            t_call = time.monotonic()
            summary = client.compute_regions_when_ready(s.timeout, space=s.space)
            regions_wall = time.monotonic() - t_call
            phase('regions')
            if not summary.result_file:
                raise RuntimeError('the server saved no result file (save_dir)')
            model = load_result(summary.result_file)
            self.say('  ' + regions_text(summary.data))
            joint = s.space == 'joint'
            if joint:   # the nudged start's region first, the grid's from the others
                q_here, here = self._nudged_start(model)
                points = choose_points(model, 2, exclude=(here,))
            else:
                points = (np.asarray(s.points, float) if s.points
                          else choose_points(model, s.executions))
            phase('load_result')
            n_results = client.n_execution_results()
            refusal = self._refuse_infeasible(client, model) \
                if s.feasibility and not joint else None
            phase('refusal')
            if joint:
                executions = self._joint_executions(client, model, points, q_here)
            else:
                executions = tuple(self._execute(client, model, k, p)
                                   for k, p in enumerate(points, 1))
            phase('executions')
            if refusal is not None:
                # The executor reports each ~/execute and anything it ran unasked; the
                # demo calls ~/execute once per plan: any other report is an execution
                # nobody asked for.
                planned = sum(1 for e in executions if len(e.planned))
                refusal = replace(refusal, extra_results=client.n_execution_results()
                                  - n_results - planned)
            final_joints = client.joint_positions()
            if after is not None:
                after(procs, client)
            report = procs.stop()
            phase('stop_nodes')
        length = float(np.linalg.norm(np.diff(demo.positions, axis=0), axis=1).sum())
        return DemoResult(
            settings=s, output=out, domain_id=domain, bag=record['bag'],
            recorder_message=record.get('recorder', ''),
            taught_path_length_m=record.get('taught_path_length_m'),
            demonstration_samples=int(len(demo.positions)), demonstration_length_m=length,
            regions=dict(summary.data), regions_wall_time_s=regions_wall,
            metric_rationale=metric_rationale(s.skill, self.metric), model=model,
            executions=executions, refusal=refusal, final_joints=final_joints,
            duration_s=time.monotonic() - t_start,
            stopped={'exit_codes': report.exit_codes, 'killed': list(report.killed)},
            phases_s=phases, placement=placement)

    def _import(self, source: str, out: Path, record: Dict[str, object]) -> Dict[str, str]:
        """Import the recorded skill into out/skill (samlfd bag import); its custom_data."""
        from .skills import import_skill
        from .bags import read_metadata
        from .core.io import load_demonstration
        from .core.placement import default_rule, WallRule
        rule = default_rule(load_demonstration(source).n_dims)
        if isinstance(rule, WallRule):
            rule = replace(rule, width=float(self.s.skill_length))
        bag = out / 'skill'
        self.say(f'importing the recorded skill {source} into {bag}')
        p = import_skill(source, bag, rule)
        record['bag'] = str(bag)
        record['recorder'] = (f'imported {len(p.positions)} samples of {p.source} ({p.rule} '
                              f'rule): {p.description}; {p.orientation}')
        self.say(f'  {p.rule} rule: {p.description}; {p.orientation}; times {p.times_rule}')
        return dict(read_metadata(bag)['custom_data'])

    @property
    def metric(self) -> str:
        """The metric the regions are computed with (joint_metric for a joint-space skill)."""
        return self.s.joint_metric if self.s.space == 'joint' else self.s.metric

    def _start_nodes(self, procs, client, out: Path, mode: str, bag: str) -> None:
        """Start the nodes for mode 'teach' (with the recorder), 'replay' or 'import'.

        import: the server learns the bag ``bag``, on a grid recorded_half_width wide.
        """
        s = self.s
        self.say(f'starting nodes on ROS_DOMAIN_ID {procs.domain_id} (logs in {out / "logs"})')
        procs.start('sim_bridge', {'rate_factor': float(s.rate_factor)})
        if mode == 'teach':
            procs.start('demo_recorder', {'output_dir': str(out), 'n_samples': s.n_samples,
                                          'space': s.space})
        server = {
            'points_per_dim': s.grid, 'metric': self.metric,
            'representations': list(s.representations), 'auto_compute': False,
            'n_samples': s.n_samples, 'save_dir': str(out),
            'feasibility': bool(s.feasibility), 'feasibility_start': 'current'}
        if mode == 'import':
            server.update(demo_bag=bag, half_width=float(s.recorded_half_width))
        if s.space == 'joint':
            server['joint_points_per_dim'] = int(s.joint_grid)
        procs.start('samlfd_server', server)
        # The executor keeps its configured auto_execute (off): it stores each plan that
        # arrives on /samlfd/reproduction, and the demo runs it with ~/execute.
        procs.start('executor', {'speed_scale': float(s.speed_scale)})
        services = [names.SET_FREEDRIVE, names.COMPUTE_REGIONS, names.REPRODUCE, names.EXECUTE]
        if s.space == 'joint':
            services.append(names.REPRODUCE_FROM_CURRENT)
        if mode == 'teach':
            services += [names.RECORD_START, names.RECORD_STOP]
        client.wait_for_services(services, s.timeout)
        client.wait_for_joint_states(s.timeout)
        self.say('  all nodes are up')

    def _teach(self, client, out: Path, record: Dict[str, object]) -> None:
        s = self.s
        self.say(f'teaching the {s.skill!r} skill by freedrive (a scripted hand guides tool0), '
                 f'recorded in {s.space} space')
        client.trigger(names.RESET, s.timeout)
        start_pos, start_quat = client.tcp_pose()
        client.wait_for_hand_subscriber(s.timeout)
        client.set_freedrive(True, s.timeout)
        if s.teach_start:
            # guide the arm to where the teaching starts (not recorded)
            target = np.asarray(s.teach_start, float)
            self.say(f'  guiding the arm to the start of the skill, {target.tolist()}')
            client.drive_hand(min_jerk(start_pos, target, 200), start_quat, s.hand_speed)
            client.wait(lambda: np.linalg.norm(client.tcp_pose()[0] - target) < 0.005,
                        s.timeout, 'tool0 to reach the start of the skill')
            start_pos = client.tcp_pose()[0]
        path = skill_path(s.skill, start_pos, s.skill_length)
        record['taught_path_length_m'] = float(
            np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        ok, msg = client.trigger(names.RECORD_START, s.timeout)
        if not ok:
            raise RuntimeError(f'recorder refused to start: {msg}')
        client.drive_hand(path, start_quat, s.hand_speed)
        ok, msg = client.trigger(names.RECORD_STOP, s.timeout)
        client.set_freedrive(False, s.timeout)
        if not ok:
            raise RuntimeError(f'recording failed: {msg}')
        record['recorder'] = msg
        bags = [b for b in sorted(out.glob('demo-*'))
                if b.is_dir() and (b / 'metadata.yaml').exists()]
        if not bags:
            raise RuntimeError(f'the recorder wrote no bag into {out} ({msg})')
        record['bag'] = str(bags[-1])
        self.say(f'  recorded: {msg}')

    def _replay_bag(self, procs, record: Dict[str, object]) -> None:
        bag = Path(self.s.from_bag).resolve()
        self.say(f'replaying {bag} with bag_replay (no teaching)')
        record['bag'] = str(bag)
        # The demonstration is latched: it stays available only while its publisher
        # lives, so bag_replay stays up until the demo stops it.
        procs.start('bag_replay', {'bag': str(bag), 'topics': [names.DEMONSTRATION],
                                   'linger': 3600.0})

    def _refuse_infeasible(self, client, model) -> Optional[Refusal]:
        """Ask for the infeasible grid point nearest the centre: refused, the arm unmoved."""
        r = model.regions
        if not r.feasibility_checked or not r.infeasible.any():
            self.say('no infeasible grid point to try (the whole grid is feasible)')
            return None
        idx = np.flatnonzero(r.infeasible)
        p = r.grid.points[idx[np.argmin(np.linalg.norm(r.grid.points[idx] - r.grid.center,
                                                       axis=1))]]
        self.say(f'an infeasible point: reproducing from {np.round(p, 3).tolist()}')
        rest = client.tcp_pose()[0]
        client.start_tcp_log()
        answer = client.reproduce(p, timeout=self.s.timeout)
        log = client.stop_tcp_log()   # from before the request until its report arrived
        moved = float(np.max(np.linalg.norm(log[:, 1:] - rest, axis=1))) if len(log) else 0.0
        refused = len(answer.positions) == 0
        self.say(f'  {"refused" if refused else "NOT refused"}: {answer.info.message}; '
                 f'tool0 moved {1000 * moved:.2f} mm')
        return Refusal(tuple(float(x) for x in p), refused, answer.info.message, moved)

    def _execute(self, client, model, k: int, p: np.ndarray) -> Execution:
        s = self.s
        self.say(f'execution {k}: reproducing from {np.round(p, 3).tolist()}')
        client.start_tcp_log()
        answer = client.reproduce(p, timeout=s.timeout)
        info = answer.info
        if len(answer.positions) == 0:
            client.stop_tcp_log()
            self.say(f'  no reproduction: {info.message}')
            nan = float('nan')
            return Execution(tuple(p), info.representation, info.similarity, info.region,
                             info.classifier_agreed, None, False, info.message, nan, nan, nan,
                             nan, nan, nan, np.zeros((0, 3)), np.zeros((0, 4)))
        result = client.execute(s.timeout, plan=answer)
        executed = client.stop_tcp_log()
        run = Execution(
            point=tuple(float(x) for x in p), representation=info.representation,
            similarity=info.similarity, region=info.region,
            classifier_agreed=info.classifier_agreed,
            saved_model_representation=model.reproduce_at(p).representation,
            success=result.success, message=result.message, rms_error_m=result.rms_error_m,
            max_error_m=result.max_error_m, final_error_m=result.final_error_m,
            duration_s=result.duration_s,
            ik_max_position_error_m=result.ik_max_position_error_m,
            ik_max_orientation_error_rad=result.ik_max_orientation_error_rad,
            planned=answer.positions, executed=executed,
            trajectory_start_s=result.trajectory_start_s,
            approach_duration_s=result.approach_duration_s)
        self.say(f'  {run.representation} (similarity {run.similarity:.3f}): '
                 f'{"success" if run.success else "FAILED"}, tool0 RMS error '
                 f'{1000 * run.rms_error_m:.2f} mm, max {1000 * run.max_error_m:.2f} mm')
        return run

    # ------------------------------------------------------------------ joint space
    def _joint_executions(self, client, model, configurations, q_here
                          ) -> Tuple[Execution, ...]:
        """Execute from two grid configurations and from where the arm is.

        The two by ~/reproduce at their tool pose; the third by ~/reproduce_from_current
        after the arm is moved to q_here (:meth:`_nudged_start`).
        """
        from .robot.kinematics import fk_pose
        from .robot.model import load_robot
        robot = load_robot('ur5e')
        runs = []
        for k, q in enumerate(configurations, 1):
            pos, quat = fk_pose(robot, q)
            self.say(f'execution {k}: reproducing from the configuration '
                     f'{np.round(np.degrees(q), 1).tolist()} deg (tool0 at '
                     f'{np.round(pos, 3).tolist()} m)')
            client.start_tcp_log()
            answer = client.reproduce(pos, timeout=self.s.timeout, start_quat=quat,
                                      joints=True)
            runs.append(self._joint_run(client, model, k, q, answer, 'reproduce'))
        k = len(runs) + 1
        self.say(f'execution {k}: the arm moved {self.s.joint_nudge_deg:g} deg per joint off '
                 'the demonstrated start; reproducing from where it is')
        q_now = client.move_joints(q_here, robot.joint_names, 3.0, self.s.timeout,
                                   tolerance=NUDGE_SETTLE)
        client.start_tcp_log()
        try:
            answer = client.reproduce_from_current(self.s.timeout)
        except RuntimeError as exc:   # refused: said, and the run fails
            client.stop_tcp_log()
            return tuple(runs) + (self._no_run(q_now, str(exc), 'reproduce_from_current'),)
        runs.append(self._joint_run(client, model, k, q_now, answer,
                                    'reproduce_from_current'))
        return tuple(runs)

    def _nudged_start(self, model) -> Tuple[np.ndarray, str]:
        """Return (the demonstrated start moved joint_nudge_deg on every joint, its region).

        Of the 2^n sign patterns, one whose region (the classifier's) is the same within
        NUDGE_SETTLE of it on every joint (where the controller leaves the arm, so the
        server's region at the arm's joints is this one), and leaves the most other
        representations winning grid configurations, so that the two grid executions can
        lie in regions of their own; the first such pattern.
        """
        start = model.demo.positions[0]
        n = len(start)
        signs = np.array([[1.0 if (b >> j) & 1 else -1.0 for j in range(n)]
                          for b in range(2 ** n)])
        candidates = start + np.radians(self.s.joint_nudge_deg) * signs
        labels = model.regions.labels
        predicted = model.predict(candidates)
        # every corner of the settle box around each candidate
        near = (candidates[:, None, :] + NUDGE_SETTLE * signs[None]
                ).reshape(-1, n)
        stable = np.all(model.predict(near).reshape(len(candidates), -1)
                        == predicted[:, None], axis=1)
        r = model.regions
        winning = set(r.best_names[r.best < len(r.representations)])
        best = max(range(len(candidates)), key=lambda k: (
            bool(stable[k]), len(winning - {labels[predicted[k]]})))
        return candidates[best], labels[predicted[best]]

    def _no_run(self, q, message: str, request: str) -> Execution:
        nan = float('nan')
        self.say(f'  no reproduction: {message}')
        return Execution(tuple(float(x) for x in q), 'none', nan, '', False, None, False,
                         message, nan, nan, nan, nan, nan, nan, np.zeros((0, 3)),
                         np.zeros((0, 4)), space='joint', request=request)

    def _joint_run(self, client, model, k: int, q, answer, request: str) -> Execution:
        """Run a joint-space plan with ~/execute (the tcp log is on); its Execution."""
        info = answer.info
        if len(answer.positions) == 0:
            client.stop_tcp_log()
            return self._no_run(q, info.message, request)
        result = client.execute(self.s.timeout, plan=answer)
        executed = client.stop_tcp_log()
        values = result.values
        run = Execution(
            point=tuple(float(x) for x in q), representation=info.representation,
            similarity=info.similarity, region=info.region,
            classifier_agreed=info.classifier_agreed,
            saved_model_representation=model.reproduce_at(np.asarray(q)).representation,
            success=result.success, message=result.message, rms_error_m=result.rms_error_m,
            max_error_m=result.max_error_m, final_error_m=result.final_error_m,
            duration_s=result.duration_s, ik_max_position_error_m=0.0,
            ik_max_orientation_error_rad=0.0, planned=answer.positions, executed=executed,
            trajectory_start_s=result.trajectory_start_s,
            approach_duration_s=result.approach_duration_s, space='joint', request=request,
            max_joint_error_rad=float(values.get('max_joint_error', 'nan')),
            final_joint_error_rad=float(values.get('final_joint_error', 'nan')))
        self.say(f'  {run.representation} (similarity {run.similarity:.3f}, ~/{request}): '
                 f'{"success" if run.success else "FAILED"}, joints max '
                 f'{run.max_joint_error_rad:.4f} rad, tool0 RMS {1000 * run.rms_error_m:.2f} '
                 f'mm')
        return run


def serve_ui(procs, client, say: Callable[[str], None] = print) -> None:
    """Start samlfd_ui beside the demo's nodes and keep everything up until Ctrl-C."""
    import threading
    ui = procs.start('samlfd_ui')
    client.wait(lambda: 'the GUI is at ' in ui.log_tail(), 60.0, 'samlfd_ui to start')
    url = ui.log_tail().split('the GUI is at ', 1)[1].split()[0]
    idle = threading.Event()
    try:
        say(f'the GUI is at {url} : teach, compute regions, pick a point, execute '
            '(Ctrl-C ends everything)')
        while not idle.wait(0.5):  # the person works in the browser; look at the nodes
            procs.check_alive()
    except KeyboardInterrupt:
        say('Ctrl-C: stopping the nodes')


def main(argv=None) -> int:
    """Entry point of ``samlfd-demo``."""
    from .system.processes import interrupt_on_sigterm
    interrupt_on_sigterm()  # a SIGTERM stops the nodes as Ctrl-C does
    settings = settings_from_args(argv)
    with_ui = build_parser().parse_args(argv).ui
    result = Demo(settings).run(after=serve_ui if with_ui else None)
    write_reports(result, result.output)
    print(summary_table(result))
    return 0 if result.success else 1


__all__ = ['Demo', 'DemoResult', 'Execution', 'Refusal', 'choose_points', 'main',
           'serve_ui']

if __name__ == '__main__':
    sys.exit(main())
