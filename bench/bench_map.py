"""
Benchmark of ``drone-risk map``: the default map on 1 and 2 local workers and on Dask.

(a) The default map of config/default_scenario.yaml (x -3 .. 8 km, y -4 .. 4 km, 100 m,
    5 levels 15 .. 120 m, one sighting time: 44,955 cells), wall time and cells/s of
    ``risk_map`` serial (1 worker), on 2 local worker processes and on a Dask LocalCluster
    of 2 single-threaded worker processes; the results checked identical bit for bit.
(b) The baseline: one ``assess`` call per cell (a scenario with that one sighting), timed
    on a random sample of the cells, as cells/s.
(c) Growth with the cells: the same map at 200 m (a quarter of the cells) on 2 workers.

    .venv/bin/python bench/bench_map.py [--record docs/benchmarks.md] [--sample 300]

Wall times (time.perf_counter) of one run each: the map is long enough that one run is the
measurement.  ``--record`` replaces the section "## Restricted-area map" of that file.
"""

import argparse
import dataclasses
from pathlib import Path
import sys
import time

from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess, out_of_reach, Sighting
from drone_risk_ros.core import Assessor
from drone_risk_ros.core import warm_up
from drone_risk_ros.tools.risk_map import risk_map
from drone_risk_ros.tools.risk_map.cells import positions
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bench_report import machine, publish  # noqa: E402, I100

SECTION = '## Restricted-area map'
TARGET_SECONDS = 60.0
TARGET_SPEEDUP = 5.0
#: Issue 19: a map cell (one sighting in a batch of many) at most this CPU on average.
TARGET_CELL_CPU_MS = 1.0
FIELDS = ('peak', 'peak_time', 'mode', 'sighting_time')


def timed_map(**kw):
    """Return the default map computed with ``kw`` and its wall time."""
    result, seconds, _ = timed_map_cpu(**kw)
    return result, seconds


def timed_map_cpu(**kw):
    """Return the default map, its wall time and this process's CPU time (serial: all)."""
    start, cpu = time.perf_counter(), time.process_time()
    result = risk_map({}, progress=False, **kw)
    return result, time.perf_counter() - start, time.process_time() - cpu


def dask_map():
    """Return the default map on a 2-worker Dask LocalCluster (processes) and its time."""
    import distributed
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            client.run(lambda: None)      # workers up before the clock starts
            result, seconds = timed_map(scheduler=client)
            client.close(timeout=60)
    return result, seconds


def assess_baseline(sample: int, seed: int = 18):
    """Return cells/s of one assess call per cell on ``sample`` random cells, and the far share."""
    scenario = load_scenario({})
    grid = scenario.map_grid
    cells = np.random.default_rng(seed).choice(grid.cells, sample, replace=False)
    cov = scenario.drone.sighting_covariance
    points = [positions(grid, int(c), int(c) + 1)[0] for c in cells]
    warm_up(scenario)           # the kernels compiled or loaded before the clock starts
    start = time.perf_counter()
    for p in points:
        one = dataclasses.replace(scenario, drone=dataclasses.replace(
            scenario.drone, sightings=(Sighting(grid.sighting_times[0], p, cov),)))
        assess(one)
    seconds = time.perf_counter() - start
    all_points = positions(grid, 0, grid.cells)
    far = out_of_reach(scenario, Assessor(scenario).aircraft,
                       [Sighting(grid.sighting_times[0], p, cov) for p in all_points])
    return sample / seconds, float(far.mean())


def identical(a, b) -> bool:
    """Return whether two maps hold the same bits."""
    return all(getattr(a, k).tobytes() == getattr(b, k).tobytes() for k in FIELDS)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--record', type=Path, help='markdown file to record the section in')
    parser.add_argument('--sample', type=int, default=300,
                        help='cells timed one assess call each (default: 300)')
    args = parser.parse_args()
    m = machine()
    per_cell, far = assess_baseline(args.sample)
    serial, t1, cpu1 = timed_map_cpu(workers=1)
    local, t2 = timed_map(workers=2)
    quarter, tq = timed_map(workers=2, grid={'step': 200.0})
    try:
        dask, td = dask_map()
        dask_row = (f'| Dask LocalCluster, 2 worker processes | {td:.1f} | '
                    f'{dask.grid.cells / td:.0f} | {identical(serial, dask)} |')
    except ImportError:
        td, dask_row = None, '| Dask LocalCluster | not installed | - | - |'
    cells = serial.grid.cells
    rate2 = cells / t2
    text = '\n'.join([
        SECTION, '',
        f'`bench/bench_map.py` ({m["date"]}): {m["cpu"]}, {m["cores"]} cores (shared; load '
        f'average {m["load"]}), Python {m["python"]}, numpy {m["numpy"]}.', '',
        f'The default map: {cells} cells ({len(serial.grid.xs)} x {len(serial.grid.ys)} '
        f'points at {serial.grid.step:g} m, {len(serial.grid.levels)} levels), one sighting '
        f'time. {100 * far:.0f} % of its cells are proved out of reach (0 without planning).',
        '',
        '| run | wall time [s] | cells/s | bits equal to serial |',
        '|---|---|---|---|',
        f'| 1 worker (serial; CPU {cpu1:.1f} s, {1e3 * cpu1 / cells:.2f} ms a cell) | '
        f'{t1:.1f} | {cells / t1:.0f} | - |',
        f'| 2 local worker processes | {t2:.1f} | {rate2:.0f} | {identical(serial, local)} |',
        dask_row,
        f'| 2 local workers, 200 m ({quarter.grid.cells} cells) | {tq:.1f} | '
        f'{quarter.grid.cells / tq:.0f} | - |',
        f'| one `assess` call per cell ({args.sample} random cells) | '
        f'{cells / per_cell:.0f} (extrapolated) | {per_cell:.0f} | - |',
        '',
        f'Targets: the default map in at most {TARGET_SECONDS:g} s on this machine '
        f'({cells / TARGET_SECONDS:.0f} cells/s): {t2:.1f} s on 2 workers, '
        f'{"met" if t2 <= TARGET_SECONDS else "not met"}; at least {TARGET_SPEEDUP:g}x the '
        f'cells/s of one assess call per cell: {rate2 / per_cell:.1f}x, '
        f'{"met" if rate2 >= TARGET_SPEEDUP * per_cell else "not met"}; at most '
        f'{TARGET_CELL_CPU_MS:g} ms of CPU a cell on average: {1e3 * cpu1 / cells:.2f} ms '
        f'(serial), {"met" if 1e3 * cpu1 / cells <= TARGET_CELL_CPU_MS else "not met"}.',
    ])
    publish(SECTION, text, args.record, 'bench_map', {
        'cells': cells, 'serial_s': t1, 'serial_cpu_s': cpu1, 'local2_s': t2, 'dask2_s': td,
        'quarter_s': tq,
        'quarter_cells': quarter.grid.cells, 'assess_cells_per_s': per_cell, 'far': far,
        'target_s': TARGET_SECONDS, 'target_speedup': TARGET_SPEEDUP,
        'target_cell_cpu_ms': TARGET_CELL_CPU_MS})


if __name__ == '__main__':
    main()
