"""
Benchmark: ``assess`` against its targets, and the Monte-Carlo check of the same model.

(a) median ``assess`` of the four target encounters (the default scenario, the paper's
    Fig. 14(c) with its three sightings, an all-collision-course family, the paper's
    geometry with a Brownian CA; targets 3, 5, 3 and 8 ms, issue 19); the paper's plain
    mean (Eq. 19-20) beside each;
(b) a 50,000-path Monte-Carlo of the default scenario, timed in the same run: its ratio to
    the analytic median (target >= 1000x; the paper: 53.54 s / 7.93 s = 6.75x);
(c) paper Table 3: MC with 5k ... 200k samples against the analytic series.

    python bench/bench_assess.py [--runs 200] [--record docs/benchmarks.md]

``--record`` replaces the section "## assess and Monte-Carlo" of that file (and only it);
the figures also go to bench/results/assess.json for bench/bench_targets.py.
"""

import argparse
import cProfile
import dataclasses
import functools
import json
import os
from pathlib import Path
import pstats
import resource
import subprocess
import sys
import tempfile
import time

from bench_report import machine, publish, round_robin  # noqa: I100 - bench/ on path
from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess, Assessor
from drone_risk_ros.core.series.monte_carlo import DEFAULT_CHUNK, monte_carlo
import numpy as np
from scipy.special import erfc

SECTION = '## assess and Monte-Carlo'
MC_SAMPLES = (5_000, 10_000, 50_000, 100_000, 200_000)
ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent
#: The encounters timed, each with its target median (ms).
CASES = {
    'default scenario': {},
    'Fig. 14(c), three sightings': ROOT / 'examples' / 'fig14c_two_updates.yaml',
    'all collision courses': HERE / 'scenarios' / 'collision_courses.yaml',
    "paper's geometry, Brownian CA": {'aircraft': {'uncertainty': {
        'model': 'brownian', 'diffusion': [40.0, 40.0, 10.0]}}},
}
TARGETS_MS = {'default scenario': 3.0, 'Fig. 14(c), three sightings': 5.0,
              'all collision courses': 3.0, "paper's geometry, Brownian CA": 8.0}
#: The machine-speed probes' sizes (see probe_calls).
PROBE_CALLS = 1000
PROBE_ELEMENTS = 50_000


def with_method(scenario, method: str):
    """Return the scenario with another ``planning.method``."""
    return dataclasses.replace(scenario, planning=dataclasses.replace(scenario.planning,
                                                                      method=method))


def _small_calls(small: np.ndarray) -> None:
    """Run PROBE_CALLS ufunc calls on a small array: the per-call cost the planning pays."""
    for _ in range(PROBE_CALLS):
        np.add(small, small, out=small)


def time_assess(scenarios: list, runs: int, also: tuple = ()) -> np.ndarray:
    """CPU times (s) of ``runs`` calls of assess per scenario, then of ``also``, round robin."""
    return round_robin([functools.partial(assess, s) for s in scenarios] + list(also), runs)


def probe_calls() -> tuple:
    """
    Return the machine-speed probes: small ufunc calls, erfc on an array.

    Two of the costs ``assess`` pays (P spends most of its element work in erfc); timed in
    the same round robin as the cases, so that runs can be compared by them.
    """
    return (functools.partial(_small_calls, np.zeros(10)),
            functools.partial(erfc, np.full(PROBE_ELEMENTS, 0.5), out=np.empty(PROBE_ELEMENTS)))


def probe_figures(cpu: np.ndarray) -> dict:
    """Return the probes' figures from their CPU times (2, runs), and their text."""
    call_us = cpu[0] / PROBE_CALLS * 1e6
    p10, median, p90 = np.percentile(call_us, [10, 50, 90])
    erfc_ns = float(np.median(cpu[1])) / PROBE_ELEMENTS * 1e9
    return {'call_us': float(median), 'call_us_p10': float(p10), 'call_us_p90': float(p90),
            'erfc_ns': erfc_ns,
            'text': f'a ufunc call on ten elements {median:.2f} us (p10-p90 {p10:.2f}-'
                    f'{p90:.2f} us), erfc {erfc_ns:.1f} ns per element'}


#: A fresh process: import, one assess of the default scenario, then the node's warm-up.
STARTUP_CHILD = """
import json, time
c0, w0 = time.process_time(), time.perf_counter()
from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess
from drone_risk_ros.core.startup import warm_up
scenario = load_scenario({})
c1, w1 = time.process_time(), time.perf_counter()
assess(scenario)
c2, w2 = time.process_time(), time.perf_counter()
warm_up(scenario)
c3 = time.process_time()
assess(scenario)
c4 = time.process_time()
print(json.dumps({'import_cpu': c1 - c0, 'import_wall': w1 - w0, 'first_cpu': c2 - c1,
                  'first_wall': w2 - w1, 'warm_up_cpu': c3 - c2, 'next_ms': (c4 - c3) * 1e3}))
"""


def startup_times() -> dict:
    """
    Return the start-up costs of a process with an empty kernel cache, then with it full.

    The cache is a fresh ``NUMBA_CACHE_DIR``: the first process compiles the kernels that
    one assess needs, then the node's warm-up the rest (the panels); the second loads them.
    """
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, 'NUMBA_CACHE_DIR': cache}
        for name in ('cold', 'warm'):
            done = subprocess.run([sys.executable, '-c', STARTUP_CHILD], env=env,
                                  capture_output=True, text=True, check=True)
            out[name] = json.loads(done.stdout)
    return out


def time_sightings(scenario, runs: int) -> list[float]:
    """
    Median CPU time (ms) of each sighting assessed alone (round robin).

    One warm ``Assessor``, as in the node: the CA's grid is built once, for all of them.
    """
    assessor = Assessor(scenario)
    cpu = round_robin([functools.partial(assessor.update, s)
                       for s in scenario.drone.sightings], runs)
    return [float(m) * 1e3 for m in np.median(cpu, axis=1)]


# (file, function) whose cumulative time is reported; the largest entry of each name.
PARTS = {
    'planning: regime pieces (tolerance_pieces)': ('tolerance_pieces.py', 'tolerance_pieces'),
    'planning: all courses (planner.plan_courses)': ('planner.py', 'plan_courses'),
    'CA + drone covariances (diffusion)': (
        'diffusion.py', ('noise_covariance_planes', 'straight_leg_planes')),
    # P_H runs inside P's kernel, where cProfile does not see: P is one part.
    'P = P_V * P_H (cylinder.collision_probability_of_planes)': (
        'cylinder.py', 'collision_probability_of_planes'),
}


def breakdown(scenario, runs: int = 20) -> tuple[dict, float]:
    """Share of profiled assess runs spent in each part (cProfile, so only shares)."""
    profile = cProfile.Profile()
    for _ in range(runs):
        profile.runcall(assess, scenario)
    stats = pstats.Stats(profile).stats
    total = max(v[3] for (f, _, name), v in stats.items()
                if f.endswith('assessment.py') and name == 'assess')
    shares = {}
    for label, (filename, names) in PARTS.items():
        names = (names,) if isinstance(names, str) else names
        shares[label] = sum(max([v[3] for (f, _, fn), v in stats.items()
                                 if f.endswith(filename) and fn == name] or [0.0])
                            for name in names) / total
    return shares, total / runs


def time_cases(runs: int) -> tuple[list[dict], dict]:
    """
    Return each case's CPU times, with the quadrature and with the paper's mean.

    And the probes' figures of the quadrature's round robin.
    """
    scenarios = [load_scenario(source) for source in CASES.values()]
    papers = [with_method(scenario, 'paper') for scenario in scenarios]
    cpu = time_assess(scenarios, runs, probe_calls())
    cpu, probes = cpu[:len(scenarios)], probe_figures(cpu[len(scenarios):])
    p10, quadrature, p90 = np.percentile(cpu, [10, 50, 90], axis=1)
    paper = np.median(time_assess(papers, max(runs // 10, 5)), axis=1)
    out = []
    for k, label in enumerate(CASES):
        result = assess(scenarios[k])
        out.append({
            'case': label,
            'target_ms': TARGETS_MS[label],
            'sightings': len(result.updates),
            'samples': len(result.t),
            'courses': [u.trajectories for u in result.updates],
            'modes': sorted({m for u in result.updates for m in u.courses.modes}),
            'median_ms': float(quadrature[k]) * 1e3,
            'p10_ms': float(p10[k]) * 1e3,
            'p90_ms': float(p90[k]) * 1e3,
            'paper_courses': [u.trajectories for u in assess(papers[k]).updates],
            'paper_median_ms': float(paper[k]) * 1e3,
        })
        if len(result.updates) > 1:
            out[-1]['each_ms'] = time_sightings(scenarios[k], max(runs // 2, 5))
    return out, probes


def table3(scenario, analytic, samples: tuple[int, ...]) -> list[tuple]:
    """MC runs against the analytic series: n, mean |e|, max |e|, CPU s, sigma, z."""
    rows = []
    n_times = len(analytic.t)
    for n in samples:
        c0 = time.process_time()
        mc = monte_carlo(scenario, n, seed=0, assessment=analytic)
        mc_cpu = time.process_time() - c0
        e = np.abs(mc.probability - analytic.probability)
        p = analytic.probability
        sigma = np.sqrt(p * (1.0 - p) / n)
        z = e / (sigma + 1.0 / n)
        rows.append((n, float(e.mean()), float(e.max()), mc_cpu, float(sigma.max()),
                     float(z.max()), mc_cpu / (n * n_times) * 1e9))
    return rows


def report(info: dict, runs: int, cases: list[dict], probes: dict, shares: dict,
           profiled: float, rows: list[tuple], ratio: float, mc50: tuple,
           startup: dict) -> str:
    """Return the markdown section."""
    lines = [
        SECTION, '',
        f'`bench/bench_assess.py` ({info["date"]}). Machine: {info["cpu"]}, '
        f'{info["cores"]} cores (shared; load average at start {info["load"]}), '
        f'Python {info["python"]}, numpy {info["numpy"]}, scipy {info["scipy"]}. '
        f'CPU time of one process, median of {runs} runs after 3 warm-up runs, the cases '
        'timed in turn (round robin); '
        '0.1 s output step, horizon the end of the take-off (69.9 s).', '',
        '(a) `assess`:', '',
        '| encounter | sightings | samples | courses (M) | modes | median | target | '
        'p10-p90 | paper Eq. 19-20: M | its median |',
        '|---|---:|---:|---|---|---:|---:|---:|---|---:|']
    for c in cases:
        lines.append(f'| {c["case"]} | {c["sightings"]} | {c["samples"]} | '
                     f'{", ".join(map(str, c["courses"]))} | {", ".join(c["modes"])} | '
                     f'{c["median_ms"]:.2f} ms | {c["target_ms"]:g} ms | '
                     f'{c["p10_ms"]:.2f}-{c["p90_ms"]:.2f} ms | '
                     f'{", ".join(map(str, c["paper_courses"]))}'
                     f' | {c["paper_median_ms"]:.1f} ms |')
    lines += ['', f'Probes timed in the same round robin, to compare runs by: {probes["text"]}.']
    for c in (c for c in cases if 'each_ms' in c):
        lines += ['', f'{c["case"]}, each sighting alone (`Assessor.update`, the CA\'s grid '
                  f'built once for all): {", ".join(f"{ms:.2f}" for ms in c["each_ms"])} ms.']
    cold, warm = startup['cold'], startup['warm']
    lines += ['', 'Start-up (a fresh process, the default scenario; `startup_times`): '
              f'with an empty kernel cache the first assess takes {cold["first_cpu"]:.1f} s of '
              f'CPU ({cold["first_wall"]:.1f} s wall) to compile what it needs, the node\'s '
              f'warm-up then {cold["warm_up_cpu"]:.1f} s more (the panels); from the cache '
              f'the first assess takes {warm["first_cpu"]:.2f} s ({warm["first_wall"]:.2f} s '
              f'wall), the warm-up {warm["warm_up_cpu"]:.2f} s, the next assess '
              f'{warm["next_ms"]:.1f} ms; importing the package {warm["import_cpu"]:.2f} s '
              '(numba included).']
    lines += ['', 'Where the default scenario spends its time (cProfile; shares of its '
              f'{profiled * 1e3:.1f} ms under the profiler; the parts nest: P_H is inside P, '
              'the pieces include planning their middle courses):', '',
              '| part | share |', '|---|---:|']
    lines += [f'| {k} | {v:.0%} |' for k, v in shares.items()]
    lines += ['', f'(b) MC-{mc50[0] // 1000}k / analytic time ratio on the default scenario: '
              f'{ratio:.0f}x ({mc50[3]:.2f} s / {cases[0]["median_ms"]:.2f} ms CPU; target '
              '>= 1000x; the paper: 6.75x). MC times exclude the planning, which both share.',
              '', '(c) Paper Table 3 style, MC (seed 0) against the analytic series of the '
              'default scenario:', '',
              '| samples | mean abs e | max abs e | CPU s | max binomial sigma '
              '| max e/(sigma + 1/n) |',
              '|---:|---:|---:|---:|---:|---:|']
    lines += [f'| {n} | {me:.3e} | {mx:.3e} | {c:.2f} | {s:.3e} | {z:.2f} |'
              for n, me, mx, c, s, z, _ in rows]
    lines += ['', 'Notes:', '',
              f'- MC cost: six standard normals per sample and grid time, about '
              f'{rows[-1][6]:.0f} ns CPU per sample and output time here; memory is a few '
              f'dozen vectors of one chunk ({DEFAULT_CHUNK} samples), for any number of times.',
              '- The errors fall as 1/sqrt(n) and stay within a few binomial sigma, as an '
              'independent MC must.',
              '- Every run assesses the same Scenario object, so what its flight plan caches '
              "(the segments' coefficients, directions and largest speed, about 50 us) is "
              "computed once, as in the node; the CA's grid is built again in every call.",
              f'- Peak resident memory of this benchmark process (MC-200k included): '
              f'{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB.',
              '- Wall times on this shared 2-core machine vary with the other jobs; CPU '
              'times are the steadier figure.']
    return '\n'.join(lines) + '\n'


def main(argv=None) -> int:
    """Run the benchmark, print the table, optionally record it."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--runs', type=int, default=200, help='assess runs per case')
    parser.add_argument('--samples', default=','.join(map(str, MC_SAMPLES)),
                        help='MC sample counts for (c), comma separated (50000 needed for b)')
    parser.add_argument('--record', type=Path, help='markdown file to update')
    args = parser.parse_args(argv)

    info = machine()
    cases, probes = time_cases(args.runs)
    scenario = load_scenario({})
    analytic = assess(scenario)
    shares, profiled = breakdown(scenario)
    rows = table3(scenario, analytic, tuple(int(x) for x in args.samples.split(',')))
    mc50 = next((r for r in rows if r[0] == 50_000), rows[-1])
    ratio = mc50[3] / (cases[0]['median_ms'] * 1e-3)
    startup = startup_times()
    text = report(info, args.runs, cases, probes, shares, profiled, rows, ratio, mc50, startup)
    publish(SECTION, text, args.record, 'assess', {
        'machine': info, 'cases': cases, 'probes': probes, 'startup': startup,
        'mc_samples': mc50[0], 'mc_seconds': mc50[3], 'ratio': ratio})
    return 0


if __name__ == '__main__':
    sys.exit(main())
