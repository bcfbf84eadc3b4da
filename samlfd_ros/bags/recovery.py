# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""After a crash: reindex (the `ros2 bag reindex` of these bags), staging directories, diagnosis.

reindex() rebuilds a bag from its storage file (BagFileWriter.reopen, then close): an
mcap file from its good chunks, an sqlite3 database from its last commit; the new
metadata.yaml says in custom_data 'samlfd.recovered' when and what was dropped.
recover_partial() does that to the staging directory of a staged bag (writer.py) that no
running process holds, and moves the bag into place.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from datetime import datetime, timezone
from pathlib import Path
import shutil
import sqlite3
from typing import Dict, List, Tuple

from samlfd_ros.bags.mcap_storage import scan_mcap
from samlfd_ros.bags.metadata import BagError, RECOVERED_KEY, STORAGES
from samlfd_ros.bags.writer import BagFileWriter, StagingLock


@dataclass(frozen=True)
class ReindexReport:
    """What reindex() found and wrote."""

    path: Path
    storage_file: Path
    counts: Dict[str, int]
    dropped_bytes: int = 0
    tail_reason: str = ''
    problems: Tuple[str, ...] = ()

    @property
    def message_count(self) -> int:
        """Messages the rebuilt bag holds."""
        return sum(self.counts.values())

    def summary(self) -> str:
        """Return one line for a person."""
        topics = ', '.join(f'{t} {n}' for t, n in self.counts.items()) or 'no topics'
        dropped = (f'; cut {self.dropped_bytes} bytes of an unfinished tail '
                   f'({self.tail_reason})' if self.dropped_bytes else '')
        damage = (f'; {len(self.problems)} problem(s): ' + ' '.join(self.problems)
                  if self.problems else '')
        return (f'{self.path}: rebuilt metadata.yaml from {self.storage_file.name}: '
                f'{self.message_count} messages ({topics}){dropped}{damage}; marked '
                f'{RECOVERED_KEY!r} in custom_data')


def reindex(directory, *, force: bool = False, note: str = 'samlfd bag reindex'
            ) -> ReindexReport:
    """Rebuild a bag's storage file and metadata.yaml from what its storage file holds.

    directory: the bag (metadata.yaml missing, stale or broken is fine)
    force:     cut an mcap tail even if it is longer than a crash leaves
    note:      who rebuilt it, for custom_data 'samlfd.recovered'
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise BagError(directory, 'is not a directory (a bag is one)')
    writer = BagFileWriter.reopen(directory, force=force)
    counts = writer.counts
    when = datetime.now(timezone.utc).strftime('%Y-%m-%dT%H:%M:%SZ')
    dropped = (f', {writer.dropped_bytes} bytes of an unfinished tail cut'
               if writer.dropped_bytes else '')
    damaged = f'; {len(writer.problems)} damaged part(s) left out' if writer.problems else ''
    writer.custom_data[RECOVERED_KEY] = (
        f'{when} {note}: metadata.yaml rebuilt from {writer.storage_path.name}, '
        f'{sum(counts.values())} messages{dropped}{damaged}')
    writer.close()
    return ReindexReport(directory, writer.storage_path, counts, writer.dropped_bytes,
                         writer.tail_reason, tuple(writer.problems))


def diagnose(path) -> str:
    """Say what is wrong with a storage file that a reader refused, in one sentence."""
    path = Path(path)
    if not path.is_file():
        return 'the file is missing'
    if path.suffix == STORAGES['mcap']:
        try:
            scan = scan_mcap(path)
        except BagError as exc:
            return exc.problem
        if not scan.closed:
            return (f'it has no MCAP summary and footer: {scan.tail_reason}, so the '
                    'recording was not closed (killed?) or the file was cut short; '
                    f'`samlfd bag reindex {path.parent}` recovers its {len(scan.chunks)} '
                    f'complete chunk(s) ({scan.message_count} messages)')
        return ' '.join(scan.problems) or \
            'a reader refused it, though its records and CRCs are intact'
    try:
        db = sqlite3.connect(f'file:{path}?mode=ro', uri=True)
        try:
            check = db.execute('PRAGMA quick_check').fetchone()[0]
        finally:
            db.close()
    except sqlite3.DatabaseError as exc:
        return f'SQLite cannot read it: {exc}'
    return ('a reader refused it, though SQLite finds it intact' if check == 'ok'
            else f'SQLite finds it damaged: {check}')


def find_partials(directory) -> List[Path]:
    """Return the staging directories '.<name>.partial' in directory (unfinished recordings)."""
    directory = Path(directory)
    if not directory.is_dir():
        return []
    return sorted(p for p in directory.iterdir()
                  if p.is_dir() and p.name.startswith('.') and p.name.endswith('.partial'))


def recover_partial(root, *, force: bool = False, note: str = 'samlfd bag reindex'
                    ) -> ReindexReport:
    """Rebuild the bag in a staging directory left by a crash and move it into place.

    The bag goes to <parent>/<name> (or <name>-recovered[-k] if that exists); the staging
    directory is removed. BagError if a running recorder still holds it, or it holds no
    storage file.
    """
    root = Path(root)
    if not (root.name.startswith('.') and root.name.endswith('.partial')):
        raise BagError(root, "is not a staging directory ('.<name>.partial')")
    name = root.name[1:-len('.partial')]
    lock = StagingLock(root)
    try:
        report = reindex(root / name, force=force, note=note)
        target, k = root.parent / name, 1
        while target.exists():
            target = root.parent / (f'{name}-recovered' if k == 1 else f'{name}-recovered-{k}')
            k += 1
        (root / name).rename(target)
    finally:
        lock.release()
    shutil.rmtree(root, ignore_errors=True)
    return replace(report, path=target, storage_file=target / report.storage_file.name)
