"""
The speed targets beside what the other benchmarks of this run measured.

``make bench`` runs this last: it reads the figures that bench_assess.py,
bench_disc_probability.py, bench_node_latency.py, bench_fleet.py, bench_map.py and
bench_hold.py left in bench/results/ and prints one table, every target with its measurement
and verdict, the machine and the date.

    python bench/bench_targets.py [--record docs/benchmarks.md]

``--record`` replaces the section "## Targets" of that file (and only it).
"""

import argparse
import json
from pathlib import Path
import sys
from typing import Any, Callable, Optional

from bench_report import machine, publish, RESULTS  # noqa: I100 - bench/ on path

SECTION = '## Targets'
Row = tuple[str, str, Optional[bool]]
#: A benchmark that left no figures in this run: its section below keeps its last run.
_NOT_RUN = 'not measured with this table: bench/{}.py not run (its section below: its last run)'


def _load(name: str) -> Optional[dict]:
    path = RESULTS / f'{name}.json'
    return json.loads(path.read_text()) if path.is_file() else None


def _verdict(ok: Optional[bool]) -> str:
    return '-' if ok is None else ('met' if ok else 'not met')


def assess_rows(data: Optional[dict]) -> list[Row]:
    """Return the rows of the assess and Monte-Carlo targets."""
    if data is None:
        return [('assess and Monte-Carlo', _NOT_RUN.format('bench_assess'), None)]
    rows: list[Row] = [
        (f'median assess <= {c["target_ms"]:g} ms: {c["case"]}',
         f'{c["median_ms"]:.2f} ms (M = {", ".join(map(str, c["courses"]))}; p10-p90 '
         f'{c["p10_ms"]:.2f}-{c["p90_ms"]:.2f} ms)',
         c['median_ms'] <= c['target_ms']) for c in data['cases']]
    rows.append((f'MC-{data["mc_samples"] // 1000}k at least 1000x slower than assess',
                 f'{data["ratio"]:.0f}x ({data["mc_seconds"]:.2f} s)', data['ratio'] >= 1000))
    rows.append(('machine speed while assess was timed (no target)', data['probes']['text'],
                 None))
    startup = data.get('startup')
    if startup:
        cold, warm = startup['cold'], startup['warm']
        rows.append(('start-up: compile lazily what a run needs, then load it from the cache '
                     '(no target)',
                     f'first assess with an empty cache {cold["first_cpu"]:.1f} s CPU (the '
                     f'warm-up of the rest {cold["warm_up_cpu"]:.1f} s); from the cache '
                     f'{warm["first_cpu"]:.2f} s, then {warm["next_ms"]:.1f} ms', None))
    return rows


def disc_rows(data: Optional[dict]) -> list[Row]:
    """Return the row of the P_H accuracy target."""
    if data is None:
        return [('P_H within 1e-10 of a high-precision reference',
                 _NOT_RUN.format('bench_disc_probability'), None)]
    error = data['max_error']
    return [('P_H within 1e-10 of a high-precision reference',
             f'max error {error:.1e} ({data["reference"]})', error <= 1e-10)]


def node_rows(data: Optional[dict]) -> list[Row]:
    """Return the rows of the node's latency, answering and memory targets."""
    if data is None:
        return [('node latency, answering, memory',
                 _NOT_RUN.format('bench_node_latency'), None)]
    rows: list[Row] = []
    for r in data.get('rows', []):
        label = f'{r["plan"]}, {r["rate_hz"]:g} Hz, {r["tracks"]} track(s)'
        measured = (f'p50 {r["p50_ms"]:.1f} ms, p99 {r["p99_ms"]:.1f} ms, answered '
                    f'{r["answered"]:.1%}')
        if 'received' in r:
            measured += (f' ({r["sent"]} sent, {r["received"]} reached the node, '
                         f'{r["coalesced"]} coalesced'
                         + (f'; the sender paused up to {r["pause_ms"]:.0f} ms'
                            if 'pause_ms' in r else '') + ')')
        rows.append(_node_row(r, label, measured))
    memory = data.get('memory')
    if memory:
        rows.append(('node memory flat over a long multi-track replay',
                     memory['text'], memory['flat']))
    return rows


#: Issue 19's node targets: p99 (ms) at 10 Hz by number of tracks (every fix answered too).
NODE_P99_MS = {1: 10.0, 20: 50.0}


def _node_row(r: dict, label: str, measured: str) -> Row:
    """Return the target row of one node run (issue 19; other track counts: no target)."""
    if r['rate_hz'] > 10 and r['tracks'] == 1:
        return (f'node answers every sighting: {label}', measured, r['answered'] >= 1.0)
    limit = NODE_P99_MS.get(r['tracks']) if r['rate_hz'] <= 10 else None
    if limit is None:
        return (f'node (no target): {label}', measured, None)
    return (f'node p99 < {limit:g} ms, every fix answered: {label}', measured,
            r['p99_ms'] < limit and r['answered'] >= 1.0)


def fleet_rows(data: Optional[dict]) -> list[Row]:
    """Return the rows of several aircraft at once (bench_fleet.py; no target)."""
    if data is None:
        return [('several aircraft', _NOT_RUN.format('bench_fleet'), None)]
    threads = data['compute_threads'] or 'the default'
    return [(f'{r["aircraft"]} aircraft x {r["tracks"]} tracks at {data["rate_hz"]:g} Hz, '
             f'compute_threads {threads} (no target)',
             f'{r["answered"]:.1%} of pair fixes answered, latency median '
             f'{r["latency_ms_median"]:.0f} ms, p95 {r["latency_ms_p95"]:.0f} ms; hold advice '
             f'every {r["hold_interval_s_median"]:.2f} s', None) for r in data['runs']]


def map_rows(data: Optional[dict]) -> list[Row]:
    """Return the rows of the restricted-area map's targets (bench_map.py)."""
    if data is None:
        return [('restricted-area map', _NOT_RUN.format('bench_map'), None)]
    cells, seconds, per_cell = data['cells'], data['local2_s'], data['assess_cells_per_s']
    rate = cells / seconds
    return [(f'default map ({cells} cells) <= {data["target_s"]:g} s on 2 workers',
             f'{seconds:.1f} s ({rate:.0f} cells/s)', seconds <= data['target_s']),
            (f'map >= {data["target_speedup"]:g}x the cells/s of one assess call per cell',
             f'{rate / per_cell:.1f}x ({per_cell:.0f} cells/s by assess)',
             rate >= data['target_speedup'] * per_cell)] + _cell_cpu_rows(data)


def _cell_cpu_rows(data: dict) -> list[Row]:
    """Return the row of a map cell's average CPU (runs of bench_map.py that time it)."""
    if 'serial_cpu_s' not in data:
        return []
    ms = 1e3 * data['serial_cpu_s'] / data['cells']
    return [(f'map cell <= {data["target_cell_cpu_ms"]:g} ms of CPU on average',
             f'{ms:.2f} ms (the default map serial: {data["serial_cpu_s"]:.1f} s CPU)',
             ms <= data['target_cell_cpu_ms'])]


def hold_rows(data: Optional[dict]) -> list[Row]:
    """Return the row of the hold advice against separate assessments (bench_hold.py)."""
    if data is None:
        return [('hold advice', 'not measured: bench/bench_hold.py not run', None)]
    batched, shared, separate = data['median_s']
    return [(f'hold advice, {data["sightings"]} sightings ({data["delays"]} delays) batched, '
             'against one assess each (no target)',
             f'{1e3 * batched:.0f} ms batched, {1e3 * shared:.0f} ms one update each on the '
             f'shared plan, {1e3 * separate:.0f} ms one assess each ({separate / batched:.2f}x)',
             None)]


SOURCES: dict[str, Callable[[Optional[dict]], list[Row]]] = {
    'assess': assess_rows, 'disc_probability': disc_rows, 'node_latency': node_rows,
    'fleet': fleet_rows, 'bench_map': map_rows, 'hold': hold_rows}


def table(info: dict[str, Any]) -> str:
    """Return the markdown section with every target."""
    lines = [SECTION, '',
             f'`make bench` ({info["date"]}): {info["cpu"]}, {info["cores"]} cores (shared; '
             f'load average {info["load"]}), Python {info["python"]}, numpy {info["numpy"]}. '
             'Each figure comes from the benchmark named in its section below.', '',
             '| target | measured | verdict |', '|---|---|---|']
    for name, rows in SOURCES.items():
        for target, measured, ok in rows(_load(name)):
            lines.append(f'| {target} | {measured} | {_verdict(ok)} |')
    return '\n'.join(lines) + '\n'


def main(argv=None) -> int:
    """Print the target table, optionally record it."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--record', type=Path, help='markdown file to update')
    args = parser.parse_args(argv)
    publish(SECTION, table(machine()), args.record)
    return 0


if __name__ == '__main__':
    sys.exit(main())
