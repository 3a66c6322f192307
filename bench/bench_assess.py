"""
Benchmark: one full ``assess`` of the default scenario and the Monte-Carlo check.

(a) ``assess`` of the default scenario (70 s horizon, 0.1 s step): median and p99 over
    ``--runs`` runs, and where one run spends its time;
(b) analytic against MC-50k time ratio (the paper: 53.54 s / 7.93 s = 6.75x);
(c) paper Table 3: MC with 5k ... 200k samples against the analytic series: mean and max
    absolute error, time, largest binomial sigma.

    python bench/bench_assess.py [--runs 200] [--record docs/benchmarks.md]

``--record`` replaces the section "## assess and Monte-Carlo" of that file (and only it).
"""

import argparse
import cProfile
from pathlib import Path
import pstats
import resource
import sys
import time

from drone_risk_ros.core import assess, load_scenario
from drone_risk_ros.core.monte_carlo import DEFAULT_CHUNK, monte_carlo
import numpy as np

from bench_report import machine, replace_section  # noqa: I100 - bench/ is on sys.path

SECTION = '## assess and Monte-Carlo'
MC_SAMPLES = (5_000, 10_000, 50_000, 100_000, 200_000)


def time_assess(scenario, runs: int) -> tuple[np.ndarray, np.ndarray]:
    """Wall and CPU times (s) of ``runs`` calls of assess, after 3 warm-up calls."""
    for _ in range(3):
        assess(scenario)
    wall, cpu = np.empty(runs), np.empty(runs)
    for i in range(runs):
        t0, c0 = time.perf_counter(), time.process_time()
        assess(scenario)
        wall[i], cpu[i] = time.perf_counter() - t0, time.process_time() - c0
    return wall, cpu


# (file, function) whose cumulative time is reported; the largest entry of each name.
PARTS = {
    'planning (planner.plan_courses)': ('planner.py', 'plan_courses'),
    'CA + drone covariances (diffusion)': (
        'diffusion.py', ('noise_covariance', 'straight_leg_covariance')),
    'P_H (disc_probability)': ('disc_probability.py', 'disc_probability'),
    'P = P_V * P_H (probability.collision_probability)': ('probability.py',
                                                          'collision_probability'),
}


def breakdown(scenario) -> tuple[dict, float]:
    """Share of one profiled assess spent in each part (cProfile, so only shares)."""
    profile = cProfile.Profile()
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
    return shares, total


def main(argv=None) -> int:
    """Run the benchmark, print the table, optionally record it."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--runs', type=int, default=200, help='assess runs for (a)')
    parser.add_argument('--samples', default=','.join(map(str, MC_SAMPLES)),
                        help='MC sample counts for (c), comma separated (50000 needed for b)')
    parser.add_argument('--record', type=Path, help='markdown file to update')
    args = parser.parse_args(argv)

    info = machine()
    scenario = load_scenario({})
    analytic = assess(scenario)
    n_times = len(analytic.t)
    times, cpu = time_assess(scenario, args.runs)
    median, p99 = np.median(times), np.percentile(times, 99)
    shares, profiled = breakdown(scenario)
    courses = sum(u.trajectories for u in analytic.updates)

    rows = []
    for n in (int(x) for x in args.samples.split(',')):
        c0 = time.process_time()
        mc = monte_carlo(scenario, n, seed=0, assessment=analytic)
        mc_cpu = time.process_time() - c0
        e = np.abs(mc.probability - analytic.probability)
        p = analytic.probability
        sigma = np.sqrt(p * (1.0 - p) / n)
        z = e / (sigma + 1.0 / n)
        rows.append((n, float(e.mean()), float(e.max()), mc.seconds, mc_cpu,
                     float(sigma.max()), float(z.max())))
    mc50 = next((r for r in rows if r[0] == 50_000), rows[-1])
    ratio = mc50[3] / median

    lines = [
        SECTION,
        '',
        f'`bench/bench_assess.py` ({info["date"]}). Machine: {info["cpu"]}, '
        f'{info["cores"]} cores (shared; load average at start {info["load"]}), '
        f'Python {info["python"]}, numpy {info["numpy"]}, scipy {info["scipy"]}. '
        f'Default scenario: 70 s horizon, 0.1 s step ({n_times} output times), '
        f'M = {courses} courses.',
        '',
        f'(a) `assess(default)` over {args.runs} runs: median {median * 1e3:.1f} ms, '
        f'p99 {p99 * 1e3:.1f} ms (min {times.min() * 1e3:.1f} ms); CPU time median '
        f'{np.median(cpu) * 1e3:.1f} ms.',
        '',
        'Where one run spends its time (cProfile of one run; shares of its '
        f'{profiled * 1e3:.0f} ms; the parts nest: P_H is inside P):',
        '',
        '| part | share |',
        '|---|---:|',
    ]
    lines += [f'| {k} | {v:.0%} |' for k, v in shares.items()]
    lines += ['',
              f'(b) MC-{mc50[0] // 1000}k / analytic (median) time ratio: {ratio:.0f}x '
              f'({mc50[3]:.2f} s / {median * 1e3:.1f} ms wall; CPU: '
              f'{mc50[4] / np.median(cpu):.0f}x; the paper: 6.75x). '
              'MC times exclude the planning, which both share.', '',
              '(c) Paper Table 3 style, MC (seed 0) against the analytic series:', '',
              '| samples | mean abs e | max abs e | wall s | CPU s | max binomial sigma '
              '| max e/(sigma + 1/n) |',
              '|---:|---:|---:|---:|---:|---:|---:|']
    lines += [f'| {n} | {me:.3e} | {mx:.3e} | {t:.2f} | {c:.2f} | {s:.3e} | {z:.2f} |'
              for n, me, mx, t, c, s, z in rows]
    big = rows[-1]
    per_row = big[4] / (big[0] * n_times) * 1e9
    lines += ['', 'Notes:', '',
              f'- MC cost: six standard normals per sample and grid time (the grid is the '
              f'output times plus the segment boundaries), about {per_row:.0f} ns CPU per '
              f'sample and output time here; the normals are most of it. Memory is a few '
              f'dozen vectors of one chunk ({DEFAULT_CHUNK} samples), for any number of times.',
              '- The errors fall as 1/sqrt(n) and stay within a few binomial sigma, as an '
              'independent MC must. The paper Table 3 (max |e| 7.8e-6 at 200k) is far '
              'below the binomial error of 200k samples (about 1e-3 where P is near 0.5).',
              f'- Peak resident memory of this whole benchmark process (MC-200k x '
              f'{n_times} times included): '
              f'{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB.',
              '- Wall times on this shared 2-core machine vary with the other jobs (see the '
              'load average); the CPU times are the steadier figure.']
    text = '\n'.join(lines) + '\n'
    print(text)
    if args.record:
        replace_section(args.record, SECTION, text)
        print(f'recorded in {args.record}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
