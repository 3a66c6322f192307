"""
The ``drone-risk`` command line: evaluate a scenario file offline.

``drone-risk assess SCENARIO.yaml [--json] [--plot FILE.png|.svg|.pdf]`` prints the
collision probability (a short summary, or the whole result as JSON) and ``drone-risk
validate SCENARIO.yaml [--samples 5000,50000] [--seed N] [--json]`` compares the analytic
series with Monte-Carlo estimates in the form of the paper's Table 3; ``drone-risk map
SCENARIO.yaml [--out DIR]`` computes the restricted-area map (:mod:`.risk_map`).  A bad
scenario file gives one line ``drone-risk: error: <message>`` on stderr and exit status 2.
The command is a thin shell over :func:`drone_risk_ros.load_scenario` and
:func:`drone_risk_ros.core.assess`.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
from pathlib import Path
import sys
import time
from typing import Any, Sequence

import numpy as np

from .arg_types import non_negative_integer, positive
from ..core import assess, Assessment, MAX_MC_SAMPLES, monte_carlo, Scenario
from ..core import ScenarioError
from ..share import load_scenario
from ..tracking.diagnostics import mode_change_text

PROG = 'drone-risk'
DEFAULT_SAMPLES = (5000, 10000, 50000, 100000, 200000)
SCENARIO_HELP = 'scenario file: YAML, laid over config/default_scenario.yaml'

EXIT_OK = 0
EXIT_FAILED = 1      # an internal error, or validate --max-z exceeded
EXIT_USAGE = 2       # bad command line or bad scenario file
EXIT_INTERRUPTED = 130   # Ctrl-C


class CliError(Exception):
    """A user error that ends the command with one message and exit status 2."""


# --- command-line parsing ---------------------------------------------------------------

def _sample_counts(text: str) -> tuple[int, ...]:
    """Parse ``5000,10000,...`` into integers from 1 to MAX_MC_SAMPLES (argparse type)."""
    counts = []
    for item in text.split(','):
        item = item.strip()
        try:
            value = int(item)
        except ValueError:
            try:
                number = float(item)          # 1e5
            except ValueError:
                number = math.nan
            if not (math.isfinite(number) and number.is_integer()):
                raise argparse.ArgumentTypeError(
                    f'must be a comma-separated list of positive integers (got {text!r})'
                ) from None
            value = int(number)
        if not 1 <= value <= MAX_MC_SAMPLES:
            where = '' if item == text.strip() else f' in {text!r}'
            rule = '>= 1' if value < 1 else f'<= {MAX_MC_SAMPLES}'
            raise argparse.ArgumentTypeError(f'sample counts must be {rule} (got {item!r}{where})')
        counts.append(value)
    return tuple(counts)


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``drone-risk`` and its subcommands."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description='Collision probability between an intruding drone and a commercial '
                    'aircraft, evaluated offline from a scenario file.')
    parser.add_argument('--traceback', action='store_true',
                        help='show the Python traceback of an internal error')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)

    p = sub.add_parser('assess', help='collision probability of a scenario',
                       description='Plan the collision courses after every sighting and '
                                   'print the collision probability over time.')
    p.add_argument('scenario', metavar='SCENARIO.yaml', help=SCENARIO_HELP)
    p.add_argument('--json', action='store_true',
                   help='print the whole result as JSON on stdout')
    p.add_argument('--plot', metavar='FILE', type=Path,
                   help='draw the probability and the trajectories into FILE, in the format '
                        'its extension names: .png, .svg or .pdf')
    p.set_defaults(handler=_cmd_assess)

    v = sub.add_parser('validate', help='analytic probability against Monte-Carlo',
                       description='Compare the analytic series with Monte-Carlo estimates '
                                   '(Table 3 of the paper): mean and max |e| over the output '
                                   'times, computing time, and the errors in units of the '
                                   'binomial standard error of MC.')
    v.add_argument('scenario', metavar='SCENARIO.yaml', help=SCENARIO_HELP)
    v.add_argument('--samples', type=_sample_counts, default=DEFAULT_SAMPLES,
                   metavar='N,N,...',
                   help='Monte-Carlo sample counts, comma-separated, each at most '
                        f'{MAX_MC_SAMPLES} (default: {",".join(str(n) for n in DEFAULT_SAMPLES)})')
    v.add_argument('--seed', type=non_negative_integer, default=0, help='random seed (default: 0)')
    v.add_argument('--max-z', type=positive, metavar='Z',
                   help='exit with status 1 if some |e|/sigma exceeds Z')
    v.add_argument('--json', action='store_true', help='print the table as JSON on stdout')
    v.set_defaults(handler=_cmd_validate)
    _add_map_parser(sub)
    return parser


# --- assess -------------------------------------------------------------------------------

def _plotting_module() -> Any:
    """Import :mod:`drone_risk_ros.tools.plotting` lazily (it needs matplotlib)."""
    try:
        return importlib.import_module(f'{__package__}.plotting')
    except ModuleNotFoundError as exc:
        raise CliError(_missing_for_plot(exc)) from None


def _missing_for_plot(exc: ModuleNotFoundError) -> str:
    name = exc.name or str(exc)
    if name.split('.')[0] == 'matplotlib':
        return "--plot needs matplotlib (pip install 'drone_risk_ros[plot]')"
    if name == f'{__package__}.plotting':
        return f'--plot is not available: this install has no {name} module'
    raise exc


def _check_output(path: Path, scenario_path: str, plotting: Any) -> None:
    """Fail early, before any computing, when ``path`` cannot or must not be written."""
    try:
        plotting.plot_format(path)
    except ValueError as exc:
        raise CliError(f'--plot: {exc}') from None
    parent = path.parent if str(path.parent) else Path('.')
    if path.is_symlink() and not path.exists():
        raise CliError(f'--plot: {path} is a symbolic link to nothing; give a file')
    if path.is_dir():
        raise CliError(f'--plot: {path} is a directory')
    if not parent.is_dir():
        raise CliError(f'--plot: no such directory: {parent}')
    if _same_file(path, scenario_path):
        raise CliError(f'--plot: {path} is the scenario file; give another file')


def _same_file(a: Path, b: str) -> bool:
    """Return whether ``a`` and ``b`` are one existing file (through links too)."""
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        return False


def _cmd_assess(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    plotting = None
    if args.plot is not None:
        plotting = _plotting_module()
        _check_output(args.plot, args.scenario, plotting)
    assessment = assess(scenario)
    if plotting is not None:
        try:
            plotting.plot_assessment(scenario, assessment, args.plot)
        except ModuleNotFoundError as exc:
            raise CliError(_missing_for_plot(exc)) from None
        except OSError as exc:
            raise CliError(f'--plot: cannot write {args.plot}: {exc.strerror or exc}') from None
    if args.json:
        _write(to_json(assessment.to_dict()))
    else:
        _write(summary(args.scenario, scenario, assessment))
        if args.plot is not None:
            _write(f'plot written to {args.plot}')
    return EXIT_OK


def finite_or_none(value: Any) -> Any:
    """Return ``value`` with every non-finite float (NaN, inf) replaced by None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_none(v) for v in value]
    return value


def to_json(data: Any) -> str:
    """
    Return ``json.dumps(data)``, always valid JSON.

    The core already gives None for non-finite numbers; should one slip through, it becomes
    null here rather than the invalid token NaN.
    """
    return json.dumps(finite_or_none(data), allow_nan=False)


def _fmt_p(p: float | None) -> str:
    return 'n/a' if p is None else f'{p:.4g}'


def summary(name: str, scenario: Scenario, assessment: Assessment) -> str:
    """Return the short human summary of an assessment."""
    t = assessment.t
    lines = [f'scenario: {name}']
    if len(t) == 0:
        lines.append('no sightings: nothing to assess (P = 0)')
        return '\n'.join(lines)
    since = scenario.aircraft.flight_plan.start_name
    lines.append(f'{len(t)} samples, t = {t[0]:.2f} .. {t[-1]:.2f} s since {since} '
                 f'(step {scenario.time_step:g} s)')
    peak = assessment.peak
    lines.append(f'peak P = {_fmt_p(peak.probability)} at t = {peak.t:.2f} s')
    lines.append(f'updates ({len(assessment.updates)}; planning: '
                 f'{scenario.planning.method}):')
    lines.append(f'  {"t [s]":>9}  {"mode":<16}  {"courses":>7}  {"collision angle [deg]":<22}'
                 '  first collision')
    for u in assessment.updates:
        angle = u.collision_angle_deg
        angle_text = '-' if angle is None else f'{angle[0]:.2f} .. {angle[1]:.2f}'
        lines.append(f'  {u.sighting.t:9.2f}  {u.mode:<16}  {u.trajectories:7d}  '
                     f'{angle_text:<22}  {_first_collision(u.courses)}')
    lines += [f'  mixed at t = {u.sighting.t:.2f} s: {mode_change_text(u.mode_changes)}'
              for u in assessment.updates if u.mode_changes]
    return '\n'.join(lines)


def _first_collision(courses: Any) -> str:
    """Earliest collision time over the courses, or the closest approach if none."""
    times = np.asarray(courses.collision_times, dtype=float)
    hit = np.isfinite(times)
    if np.any(hit):
        return (f't = {float(np.min(times[hit])):.2f} s ({int(np.sum(hit))} of {len(times)} '
                'courses collide)')
    miss = np.asarray(courses.miss_distances, dtype=float)
    target = np.asarray(courses.target_times, dtype=float)
    ok = np.isfinite(miss) & np.isfinite(target)
    if not np.any(ok):
        return 'none'
    i = np.flatnonzero(ok)[np.argmin(miss[ok])]
    return f'none (closest approach {miss[i]:.1f} m at t = {target[i]:.2f} s)'


# --- validate -----------------------------------------------------------------------------

def comparison_row(t: np.ndarray, analytic: np.ndarray, result: Any) -> dict[str, Any]:
    """
    One Table-3 row: the errors of a Monte-Carlo result against the analytic series.

    ``max_sigma`` is MC's own binomial standard error at its worst output time.  ``max_z``
    is the largest ``|e| / sigma`` with ``sigma = sqrt(P (1 - P) / n)`` of the analytic
    ``P`` (the error MC should have if the analytic value is right), floored at ``1 / n``,
    one hit, so that times where P = 0 do not divide by zero.
    """
    n = int(result.samples)
    mc_t = np.asarray(result.t, dtype=float)
    mc_p = np.asarray(result.probability, dtype=float)
    if mc_t.shape != t.shape or not np.allclose(mc_t, t, rtol=0.0, atol=1e-9):
        raise RuntimeError('monte_carlo() returned other output times than assess()')
    e = np.abs(mc_p - analytic)
    sigma = np.maximum(np.sqrt(np.clip(analytic * (1.0 - analytic), 0.0, None) / n), 1.0 / n)
    se = np.asarray(result.standard_error, dtype=float)
    return {
        'method': f'MC-{n:,}',
        'samples': n,
        'mean_abs_error': float(np.mean(e)) if e.size else 0.0,
        'max_abs_error': float(np.max(e, initial=0.0)),
        'seconds': float(result.seconds),
        'max_sigma': float(np.max(se, initial=0.0)),
        'max_z': float(np.max(e / sigma, initial=0.0)),
    }


def _cmd_validate(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    if not scenario.drone.sightings:
        raise CliError('drone.sightings: the scenario has no sightings, nothing to validate')
    start = time.perf_counter()
    assessment = assess(scenario)
    seconds = time.perf_counter() - start
    rows: list[dict[str, Any]] = [{
        'method': 'analytic', 'samples': None, 'mean_abs_error': None, 'max_abs_error': None,
        'seconds': seconds, 'max_sigma': None, 'max_z': None}]
    for n in args.samples:
        # The planning is shared: each MC run samples the courses of this assessment.
        result = monte_carlo(scenario, n, args.seed, assessment=assessment)
        rows.append(comparison_row(assessment.t, assessment.probability, result))
    report = {'scenario': args.scenario, 'seed': args.seed, 'times': len(assessment.t),
              'peak': assessment.peak.to_dict(), 'rows': rows}
    if args.json:
        _write(to_json(report))
    else:
        _write(validation_table(report))
    if args.max_z is not None and any(r['max_z'] is not None and r['max_z'] > args.max_z
                                      for r in rows):
        _error(f'validate: |e|/sigma exceeds --max-z {args.max_z:g}')
        return EXIT_FAILED
    return EXIT_OK


def validation_table(report: dict[str, Any]) -> str:
    """Return the comparison as a text table in the form of the paper's Table 3."""
    def cell(x: float | None, spec: str) -> str:
        return '-' if x is None else format(x, spec)

    peak = report['peak']
    lines = [f'scenario: {report["scenario"]} ({report["times"]} output times, '
             f'seed {report["seed"]}, analytic peak P = {_fmt_p(peak["probability"])})',
             f'{"method":<14} {"mean |e|":>11} {"max |e|":>11} {"time [s]":>10} '
             f'{"max sigma":>11} {"max |e|/sigma":>14}']
    for r in report['rows']:
        lines.append(f'{r["method"]:<14} {cell(r["mean_abs_error"], ".4e"):>11} '
                     f'{cell(r["max_abs_error"], ".4e"):>11} {cell(r["seconds"], ".4f"):>10} '
                     f'{cell(r["max_sigma"], ".3e"):>11} {cell(r["max_z"], ".2f"):>14}')
    lines.append('e = P_MC - P over all output times; sigma = sqrt(P (1 - P) / n), '
                 'at least 1/n; max sigma: the largest MC standard error')
    return '\n'.join(lines)


# --- map ----------------------------------------------------------------------------------

def _numbers(text: str) -> list[float]:
    """Parse ``a,b,...`` into numbers (argparse type); the core checks their values."""
    try:
        return [float(item) for item in text.split(',')]
    except ValueError:
        raise argparse.ArgumentTypeError(f'must be comma-separated numbers (got {text!r})'
                                         ) from None


def _at_least_one(text: str) -> int:
    value = non_negative_integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f'must be at least 1 (got {text!r})')
    return value


#: Options that override a key of the scenario's ``map:`` section, and the key.
MAP_OVERRIDES = (('--x', 'x', _numbers, 'MIN,MAX', 'first and last grid x (m)'),
                 ('--y', 'y', _numbers, 'MIN,MAX', 'first and last grid y (m)'),
                 ('--step', 'step', float, 'M', 'grid step (m)'),
                 ('--levels', 'levels', _numbers, 'Z,Z,...', 'drone altitudes (m)'),
                 ('--sighting-times', 'sighting_times', _numbers, 'T,T,...',
                  'sighting times, s since liftoff (the worst is kept)'),
                 ('--threshold', 'threshold', float, 'P', 'the boundary probability'))


def _add_map_parser(sub: Any) -> None:
    m = sub.add_parser('map', help='the restricted-area map of a scenario',
                       description='Assess a drone sighted at every grid point and altitude '
                                   "of the scenario's map: section; write NetCDF, GeoJSON "
                                   '(boundaries, cells with a CEILING, an ED-318 zone), a '
                                   'picture and a summary into the output folder.')
    m.add_argument('scenario', metavar='SCENARIO.yaml', help=SCENARIO_HELP)
    m.add_argument('--out', metavar='DIR', type=Path,
                   help='output folder (default: <scenario name>_map)')
    for flag, key, kind, metavar, text in MAP_OVERRIDES:
        m.add_argument(flag, dest=f'map_{key}', type=kind, metavar=metavar,
                       help=f'{text}; overrides map.{key}')
    m.add_argument('--workers', type=_at_least_one, metavar='N',
                   help='local worker processes (default: every core; 1: no pool)')
    m.add_argument('--scheduler', metavar='ADDRESS',
                   help='run on this Dask scheduler (default: $DASK_SCHEDULER_ADDRESS; '
                        "needs pip install 'drone_risk_ros[cluster]')")
    m.add_argument('--resume', action='store_true',
                   help='continue an interrupted map in DIR, its completed chunks kept')
    m.add_argument('--svg', action='store_true', help='draw the picture as SVG, not PNG')
    m.add_argument('--uk-zone', action='store_true',
                   help="draw the UK Flight Restriction Zone of the scenario's runway")
    m.add_argument('--json', action='store_true', help='print the summary as JSON')
    m.add_argument('--chunk-cells', type=_at_least_one, metavar='N', default=None,
                   help='cells per chunk of work (default: 256); part of what --resume '
                        'checks')
    m.set_defaults(handler=_cmd_map)


def _cmd_map(args: argparse.Namespace) -> int:
    from .risk_map import MapInterrupted, risk_map
    from .risk_map.chunk_store import StoreError
    from .risk_map.execution import ExecutionError
    from .risk_map.run import MissingLibrary
    from .risk_map.summary import summary, summary_text
    overrides = {key: getattr(args, f'map_{key}') for _, key, *_ in MAP_OVERRIDES
                 if getattr(args, f'map_{key}') is not None}
    out = args.out or Path(f'{Path(args.scenario).stem}_map')
    chunking = {'chunk_cells': args.chunk_cells} if args.chunk_cells else {}
    try:
        result = risk_map(args.scenario, out, grid=overrides, workers=args.workers,
                          scheduler=args.scheduler, resume=args.resume,
                          picture='svg' if args.svg else 'png', uk_zone=args.uk_zone,
                          **chunking)
    except (StoreError, ExecutionError, MissingLibrary) as exc:
        raise CliError(str(exc)) from None
    except MapInterrupted as exc:
        _error(str(exc))
        return EXIT_INTERRUPTED
    data = summary(result)
    _write(to_json(data) if args.json else summary_text(data) + f'\noutputs in {out}')
    return EXIT_OK


# --- main ---------------------------------------------------------------------------------

def _write(text: str) -> None:
    sys.stdout.write(text + '\n')


def _error(message: str) -> None:
    """Print ``drone-risk: error: <message>`` as exactly one line on stderr."""
    one_line = ' '.join(str(message).splitlines())
    sys.stderr.write(f'{PROG}: error: {one_line}\n')


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``drone-risk`` with ``argv`` (default: ``sys.argv[1:]``); return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:          # --help (0) or a bad command line (2)
        if exc.code is None or isinstance(exc.code, int):
            return exc.code or EXIT_OK
        return EXIT_USAGE
    try:
        status = args.handler(args)
        sys.stdout.flush()
        return status
    except (ScenarioError, CliError) as exc:
        _error(str(exc))
        return EXIT_USAGE
    except BrokenPipeError:            # e.g. `drone-risk assess x.yaml --json | head -c 10`
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return EXIT_FAILED
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except MemoryError:                # not a bug in the input: the limits refuse those
        if args.traceback:
            raise
        _error('out of memory (rerun with --traceback for details)')
        return EXIT_FAILED
    except Exception as exc:           # a bug: one line unless --traceback
        if args.traceback:
            raise
        sys.stderr.write(f'{PROG}: internal error: {type(exc).__name__}: '
                         f'{" ".join(str(exc).splitlines())} (rerun with --traceback for '
                         'details)\n')
        return EXIT_FAILED


if __name__ == '__main__':
    sys.exit(main())
