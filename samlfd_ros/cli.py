# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""The offline command line, ``samlfd``: the SAMLfD pipeline without ROS.

Usage::

    samlfd run lasa:Saeghe --metric frechet --points 9 --out output/saeghe
    samlfd run demo.csv --representations ja lte --poi end --robust 0.75
    samlfd list metrics|representations|shapes
"""
import argparse
import json
import logging
from pathlib import Path
import sys
import time

import numpy as np

from .core import metrics
from .core.errors import SamlfdError
from .core.framework import SAMLfD, SAMLfDConfig
from .core.io import lasa_shapes, load_demonstration
from .core.representations import available as available_representations

LOG = logging.getLogger('samlfd')


def _progress_bar(total: int, enabled: bool):
    """Return a tqdm bar fed by SAMLfD's progress(done, total) callback (None when disabled)."""
    if not enabled:
        return None, None
    from tqdm import tqdm
    bar = tqdm(total=total, unit='eval', desc='grid', leave=False, file=sys.stderr)

    def update(done, _total):
        bar.update(done - bar.n)
    return bar, update


def add_pipeline_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments shared by every command that runs the pipeline."""
    p.add_argument('--representations', nargs='+', default=['ja', 'lte', 'dmp'],
                   help='representations to compare (default: ja lte dmp)')
    p.add_argument('--metric', default='frechet', help='similarity metric (default frechet)')
    p.add_argument('--points', type=int, nargs='+', default=[9],
                   help='grid points per dimension (one value, or one per dimension)')
    p.add_argument('--half-width', type=float, nargs='+', default=None,
                   help='grid half-width per dimension (default: curve length / 4)')
    p.add_argument('--poi', choices=['start', 'end'], default='start',
                   help='point of interest the grid moves (default start)')
    p.add_argument('--robust', type=float, default=None,
                   help='robust-region similarity threshold, e.g. 0.75 (default off)')
    p.add_argument('--selection', choices=['classifier', 'exact'], default='classifier')
    p.add_argument('--resample', type=int, default=None,
                   help='resample the demonstration to N points first')
    p.add_argument('--resample-method', default='douglas-peucker',
                   choices=['arc-length', 'time', 'douglas-peucker'])
    p.add_argument('--smooth', type=float, default=0.0,
                   help='Gaussian smoothing sigma in samples before resampling (default 0)')


def config_from_args(args) -> SAMLfDConfig:
    """Build a SAMLfDConfig from parsed pipeline arguments."""
    one = (lambda v: None if v is None else (v[0] if len(v) == 1 else tuple(v)))
    return SAMLfDConfig(representations=tuple(args.representations), metric=args.metric,
                        point_of_interest=args.poi, points_per_dim=one(args.points),
                        half_width=one(args.half_width), robust_threshold=args.robust,
                        selection=args.selection)


def load_and_prepare(args):
    """Load the demonstration named on the command line and pre-process it."""
    demo = load_demonstration(args.demo)
    if args.smooth:
        demo = demo.smooth(args.smooth)
    if args.resample:
        demo = demo.resample(args.resample, args.resample_method)
    return demo


def summary_table(samlfd) -> str:
    """Return a plain-text table of the regions: share of the grid, mean similarity, delta."""
    r = samlfd.regions
    shares = r.shares()
    rows = [f'{"representation":<16}{"grid share":>12}{"mean S":>10}{"delta":>10}']
    for j, name in enumerate(r.representations):
        rows.append(f'{name:<16}{100 * shares[name]:>11.1f}%{r.similarity[:, j].mean():>10.3f}'
                    f'{r.delta[j]:>10.3f}')
    if samlfd.config.robust_threshold is not None:
        rows.append(f'{"(none reaches)":<16}{100 * shares["none"]:>11.1f}%')
    rows.append(f'ties: {100 * r.has_ties.mean():.1f}% of points, inconclusive (10 % rule): '
                f'{100 * r.inconclusive.mean():.1f}%')
    return '\n'.join(rows)


def cmd_run(args) -> int:
    demo = load_and_prepare(args)
    config = config_from_args(args)
    s = SAMLfD(demo, config)
    grid_size = int(np.prod(np.broadcast_to(config.points_per_dim, (demo.n_dims,))))
    bar, update = _progress_bar(grid_size * len(config.representations),
                                not args.no_progress and grid_size >= 2000)
    t0 = time.perf_counter()
    regions = s.compute_regions(progress=update)
    elapsed = time.perf_counter() - t0
    if bar:
        bar.close()
    print(f'{demo.name or args.demo}: {demo.n_samples} samples, {demo.n_dims}-D, '
          f'{regions.grid.n_points} grid points, metric {config.metric}, '
          f'{elapsed:.3f} s')
    print(summary_table(s))
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        s.save(out / 'result.npz')
        summary = regions.summary()
        summary.update({'demo': demo.name or str(args.demo), 'config': config.to_dict()})
        points = _query_points(s, args.query)
        summary['reproductions'] = [_answer_dict(s.reproduce_at(p)) for p in points]
        (out / 'summary.json').write_text(json.dumps(summary, indent=2))
        if not args.no_plots:
            from .core import plotting
            plotting.plot_demonstration(demo, out / 'demonstration.png')
            plotting.plot_similarity_maps(s, out / 'similarity_maps.png')
            plotting.plot_regions(s, out / 'regions.png')
            if demo.n_dims >= 3:
                plotting.plot_region_slices(s, out / 'region_slices.png')
            plotting.plot_reproductions(s, points, out / 'reproductions.png')
        print(f'wrote {out}/ (result.npz, summary.json'
              f'{"" if args.no_plots else ", figures"})')
    return 0


def _query_points(s, query):
    if query:
        return [np.asarray(q, float) for q in query]
    # Default: the grid corners' midpoints on two sides and one diagonal corner.
    g = s.regions.grid
    c, h = g.center, g.half_width
    picks = [c + 0.6 * h * np.eye(len(c))[0], c - 0.6 * h * np.eye(len(c))[min(1, len(c) - 1)],
             c + 0.9 * h * np.sign(np.arange(len(c)) % 2 - 0.5)]
    return picks


def _answer_dict(a) -> dict:
    return {'point': a.initial.tolist() if a.initial is not None else None,
            'representation': a.representation, 'similarity': a.similarity,
            'similarities': a.similarities, 'exact_best': a.exact_best, 'region': a.region,
            'classifier_agreed': a.classifier_agreed, 'reachable': a.reachable,
            'message': a.message}


def cmd_list(args) -> int:
    if args.what == 'metrics':
        for name in metrics.available_metrics():
            m = metrics.get_metric(name)
            kind = 'dissimilarity' if m.dissimilarity else 'similarity'
            print(f'{name:<20}{kind:<15}{m.description.splitlines()[0] if m.description else ""}')
    elif args.what == 'representations':
        print('\n'.join(available_representations()))
    else:
        print('\n'.join(lasa_shapes()))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Build the samlfd argument parser (sub-commands run, list, study)."""
    parser = argparse.ArgumentParser(
        prog='samlfd', description='SAMLfD: similarity-aware multi-representational LfD.')
    parser.add_argument('-v', '--verbose', action='store_true')
    sub = parser.add_subparsers(dest='command', required=True)
    run = sub.add_parser('run', help='run the pipeline on one demonstration')
    run.add_argument('demo', help='a .npy/.csv/.h5 file or lasa:<Shape>[:<index>]')
    add_pipeline_arguments(run)
    run.add_argument('--query', type=float, nargs='+', action='append',
                     help='a point to reproduce from (repeatable)')
    run.add_argument('--out', default=None, help='folder for result.npz, summary, figures')
    run.add_argument('--no-plots', action='store_true')
    run.add_argument('--no-progress', action='store_true')
    run.set_defaults(func=cmd_run)
    lst = sub.add_parser('list', help='list metrics, representations or LASA shapes')
    lst.add_argument('what', choices=['metrics', 'representations', 'shapes'])
    lst.set_defaults(func=cmd_list)
    try:
        from .core import study
    except ImportError:  # the studies are optional extras
        study = None
    if study is not None and hasattr(study, 'add_study_parser'):
        study.add_study_parser(sub)
    return parser


def main(argv=None) -> int:
    """Entry point of the ``samlfd`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format='%(levelname)s %(name)s: %(message)s')
    try:
        return args.func(args)
    except SamlfdError as exc:
        print(f'samlfd: error: {exc}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
