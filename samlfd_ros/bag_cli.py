# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""``samlfd bag reindex PATH`` and ``samlfd bag import SOURCE OUT``.

``samlfd bag import SOURCE OUT`` writes a recorded skill into a new rosbag2 bag (mcap)
that samlfd_server learns from (its ``demo_bag``) and bag_replay plays: SOURCE is any
demonstration source (``samlfd_ros.core.io``, e.g. ``data/WRITING_dataset.h5:file1/demo1``
or ``data/hello2.h5:hello``); its samples are placed in base_link by the rules of
``samlfd_ros.core.placement`` (3-D data onto a table in reach, tool down; a 2-D drawing on
a vertical plane, tool into it) and stored as one nav_msgs/Path on
/samlfd/demonstration, latched, each pose stamped with its time (the recorded ones, or a
constant pace for a drawing without times). The bag's custom_data holds what was done:
``samlfd.placement.*`` (source, rule, offset_m, scale, orientation, quaternion_xyzw,
plane_axes, times, parameters). No rclpy: the Path is serialised by
cdr.arrays_to_path_cdr and written by bags.BagFileWriter (samlfd_ros.skills.import_skill,
which samlfd-demo --skill uses too).

``samlfd bag reindex PATH``: rebuild a bag that a crash left without index or metadata.

PATH is a bag directory (metadata.yaml missing, stale or broken) or the staging directory
'.<name>.partial' a killed recorder left; the latter is rebuilt and moved to <name>
beside it (bags.recover_partial). The bag is marked 'samlfd.recovered' in its
custom_data. --demonstration then recomputes the demonstration from the bag's tool poses
as demo_recorder's ~/stop does (its parameters from config/demo_recorder.yaml) and stores
it on /samlfd/demonstration, for samlfd_server's demo_bag; that needs rclpy, the rest
does not. Errors are BagErrors (the `samlfd` command prints one line and exits 2).
"""
from pathlib import Path
from typing import Optional

from samlfd_ros import bags
from samlfd_ros.core.errors import InvalidInputError
from samlfd_ros.core.placement import Rule, TableRule, WallRule
from samlfd_ros.skills import import_skill


def cmd_reindex(args) -> int:
    """Run ``samlfd bag reindex``; print one line per result."""
    path = Path(args.path)
    if path.name.startswith('.') and path.name.endswith('.partial') and path.is_dir():
        report = bags.recover_partial(path, force=args.force)
    else:
        report = bags.reindex(path, force=args.force)
    print(report.summary())
    if args.demonstration:
        print(store_demonstration(report.path))
    return 0


def store_demonstration(bag: Path) -> str:
    """Recompute the bag's demonstration (demo_recorder's processing) and store it there."""
    from samlfd_ros.nodes import bag_io
    from samlfd_ros.nodes.recorder import (demonstration_from_bag, DemoTooShort,
                                           load_node_defaults, NODE_NAME)
    topic = load_node_defaults(NODE_NAME).get('demo_topic', '/samlfd/demonstration')
    try:
        demo, msg = demonstration_from_bag(bag)
    except DemoTooShort as exc:
        raise bags.BagError(bag, f'holds no demonstration to recompute: {exc}') from None
    bag_io.append_messages(bag, [(topic, msg, int(round(float(demo.times[-1]) * 1e9)))])
    return (f'{bag}: demonstration recomputed ({demo.n_samples} samples, '
            f'{demo.curve_length:.3f} m) and stored on {topic}')


def rule_from_args(args) -> Optional[Rule]:
    """Return the placement rule the options of ``samlfd bag import`` ask for (None: default).

    --centre X Y (table) or X Y Z (wall), --height, --width and --speed change the rule
    of the data's dimension; --rule table|wall picks one outright.
    """
    given = {k: getattr(args, k) for k in ('centre', 'height', 'width', 'speed')
             if getattr(args, k, None) is not None}
    if args.rule is None and not given:
        return None
    kind = args.rule or ('wall' if 'width' in given or len(given.get('centre', ())) == 3
                         else 'table')
    cls = {'table': TableRule, 'wall': WallRule}[kind]
    if 'centre' in given:
        given['centre'] = tuple(given['centre'])
        n = len(cls.__dataclass_fields__['centre'].default)
        if len(given['centre']) != n:
            raise InvalidInputError(f'--centre of the {kind} rule takes {n} numbers [m], got '
                                    f'{len(given["centre"])}')
    unknown = set(given) - set(cls.__dataclass_fields__)
    if unknown:
        raise InvalidInputError(f'the {kind} rule has no {sorted(unknown)}; it takes '
                                f'{sorted(cls.__dataclass_fields__)}')
    return cls(**given)


def cmd_import(args) -> int:
    """Run ``samlfd bag import``; print where the skill went and why."""
    p = import_skill(args.source, args.out, rule_from_args(args))
    print(f'{args.out}: {len(p.positions)} poses of {p.source} on /samlfd/demonstration '
          f'({p.rule} rule) {p.description}; {p.orientation}; times {p.times_rule}')
    return 0
