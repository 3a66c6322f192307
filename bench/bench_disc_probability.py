"""
Benchmark of P_H: disc_probability against the paper's composite Simpson (Eq. 33-36).

On an encounter-like set (sigma 5-300 m on each principal axis, any orientation, r
100-600 m, |mean| 0-3 km in any direction):

(a) accuracy of disc_probability against the 30-digit mpmath reference of the tests
    (``--ref-cases`` cases), and its throughput, split into pruned and integrated cases,
    and on the P_H cases of one ``assess`` of the default scenario;
(b) Simpson with w = 4 ... 16384 (2w steps): max error against disc_probability and
    throughput; the w Simpson needs for the accuracy of disc_probability and for 1e-10,
    extrapolated from its measured convergence where it is beyond the sweep.

    .venv/bin/python bench/bench_disc_probability.py [--record docs/benchmarks.md]

``--record`` replaces the section "## P_H (disc probability)" of that file (and only it).
"""

import argparse
from pathlib import Path
import sys
import time

from drone_risk_ros.core.disc_probability import disc_probability
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / 'test'))
from bench_report import machine, replace_section  # noqa: E402, I100
from simpson_baseline import simpson_disc_probability  # noqa: E402, I100
from test_disc_probability import reference  # noqa: E402, I100

SECTION = '## P_H (disc probability)'
SIMPSON_W = tuple(2 ** k for k in range(2, 15))


def encounter_set(n: int, seed: int = 1):
    """Means, covariances and radii drawn from the encounter-like distribution."""
    rng = np.random.default_rng(seed)
    sig = rng.uniform(5.0, 300.0, (n, 2))
    ang = rng.uniform(0.0, np.pi, n)
    c, s = np.cos(ang), np.sin(ang)
    rot = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    cov = rot @ (sig[:, :, None] ** 2 * np.eye(2)) @ np.swapaxes(rot, -1, -2)
    cov = 0.5 * (cov + np.swapaxes(cov, -1, -2))
    radius = rng.uniform(100.0, 600.0, n)
    dist = rng.uniform(0.0, 3000.0, n)
    beta = rng.uniform(0.0, 2 * np.pi, n)
    mean = np.stack([dist * np.cos(beta), dist * np.sin(beta)], -1)
    return mean, cov, radius


def best_time(fn, repeats: int = 7) -> float:
    """Least wall time of ``repeats`` calls (after one warm-up call)."""
    fn()
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def assess_cases():
    """Collect the (mean, cov, radius) of every P_H call of one default-scenario assess."""
    try:
        from drone_risk_ros.core import assess, load_scenario
        import drone_risk_ros.core.probability as probability
    except ImportError:
        return None
    calls = []
    original = probability.disc_probability

    def spy(mean, cov, radius):
        calls.append((np.asarray(mean), np.asarray(cov), radius))
        return original(mean, cov, radius)

    probability.disc_probability = spy
    try:
        assess(load_scenario({}))
    finally:
        probability.disc_probability = original
    if not calls:
        return None
    mean = np.concatenate([c[0].reshape(-1, 2) for c in calls])
    cov = np.concatenate([c[1].reshape(-1, 2, 2) for c in calls])
    radius = np.concatenate([np.broadcast_to(c[2], c[0].shape[:-1]).reshape(-1)
                             for c in calls])
    return mean, cov, radius, len(calls)


def main(argv=None) -> int:
    """Run the benchmark, print the tables, optionally record them."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--cases', type=int, default=10000, help='encounter-like cases')
    parser.add_argument('--ref-cases', type=int, default=100,
                        help='cases checked against the mpmath reference')
    parser.add_argument('--simpson-cases', type=int, default=2000,
                        help='cases of the Simpson sweep')
    parser.add_argument('--record', type=Path, help='markdown file to update')
    args = parser.parse_args(argv)
    info = machine()
    mean, cov, radius = encounter_set(args.cases)

    # (a) accuracy against mpmath, throughput.
    p = disc_probability(mean, cov, radius)
    k = np.linspace(0, args.cases - 1, args.ref_cases).astype(int)
    ref = np.array([float(reference(mean[i], cov[i], radius[i])) for i in k])
    err_ref = float(np.max(np.abs(p[k] - ref)))
    t_all = best_time(lambda: disc_probability(mean, cov, radius))
    s1 = np.sqrt(np.linalg.eigvalsh(cov)[:, 1])
    dist = np.linalg.norm(mean, axis=1)
    pruned = (dist - radius > 9 * s1) | (radius - dist > 9 * s1)
    t_pruned = best_time(lambda: disc_probability(mean[pruned], cov[pruned], radius[pruned]))
    t_quad = best_time(lambda: disc_probability(mean[~pruned], cov[~pruned],
                                                radius[~pruned]))
    rows = [('encounter set, all', args.cases, t_all),
            ('of which pruned (mean beyond r +- 9 sigma)', int(pruned.sum()), t_pruned),
            ('of which integrated', int((~pruned).sum()), t_quad)]
    series = assess_cases()
    if series is not None:
        sm, sc, sr, ncalls = series
        t_series = best_time(lambda: disc_probability(sm, sc, sr))
        rows.append((f'default scenario, all P_H of one assess ({ncalls} calls, here one)',
                     sr.size, t_series))

    # (b) Simpson sweep on a subset, against disc_probability (checked in (a)).
    ks = np.linspace(0, args.cases - 1, args.simpson_cases).astype(int)
    ms, cs, rs, ps = mean[ks], cov[ks], radius[ks], p[ks]
    t_dp = best_time(lambda: disc_probability(ms, cs, rs))
    sweep = []
    for w in SIMPSON_W:
        t0 = time.perf_counter()
        q = simpson_disc_probability(ms, cs, rs, w)
        t = time.perf_counter() - t0
        sweep.append((w, float(np.max(np.abs(q - ps))), t))
    # Convergence order from the last points still well above disc_probability's error.
    pts = [(w, e) for w, e, _ in sweep if e > 1e3 * max(err_ref, 1e-16)][-4:]
    order = -np.polyfit(np.log([w for w, _ in pts]), np.log([e for _, e in pts]), 1)[0]
    w_last, e_last, t_last = sweep[-1]

    def needed(target):
        for w, e, t in sweep:
            if e <= target:
                return w, t, 'measured'
        w = w_last * (e_last / target) ** (1.0 / order)
        return w, t_last * w / w_last, 'extrapolated'

    target = max(err_ref, 1e-16)
    w_eq, t_eq, how_eq = needed(target)
    w_10, t_10, how_10 = needed(1e-10)

    lines = [
        SECTION,
        '',
        f'`bench/bench_disc_probability.py` ({info["date"]}). Machine: {info["cpu"]}, '
        f'{info["cores"]} cores (shared; load average at start {info["load"]}), Python '
        f'{info["python"]}, numpy {info["numpy"]}, scipy {info["scipy"]}. Encounter-like '
        f'set of {args.cases} cases: sigma 5-300 m on each principal axis, any orientation, '
        'r 100-600 m, |mean| 0-3 km in any direction. Times: least of 7 runs, one call for '
        'the whole set.',
        '',
        f'(a) disc_probability: max abs error {err_ref:.1e} against the 30-digit mpmath '
        f'reference of the tests on {args.ref_cases} of the cases.',
        '',
        '| cases | n | ms | cases/s |',
        '|---|---:|---:|---:|',
    ]
    lines += [f'| {name} | {n} | {t * 1e3:.2f} | {n / t:,.0f} |' for name, n, t in rows]
    lines += [
        '',
        f'(b) Composite Simpson (paper Eq. 33-36, 2w steps over [a - r, a + r]) on '
        f'{args.simpson_cases} of the cases; error against disc_probability.',
        '',
        '| method | max abs error | ms | cases/s |',
        '|---|---:|---:|---:|',
        f'| disc_probability | {err_ref:.1e} (vs mpmath) | {t_dp * 1e3:.1f} | '
        f'{ms.shape[0] / t_dp:,.0f} |',
    ]
    lines += [f'| Simpson w = {w} | {e:.1e} | {t * 1e3:.1f} | {ms.shape[0] / t:,.0f} |'
              for w, e, t in sweep]
    fast = [(w, e) for w, e, t in sweep if t <= t_dp]
    lines += [
        '',
        (f'At the speed of disc_probability Simpson reaches w = {fast[-1][0]}, max error '
         f'{fast[-1][1]:.1e}. ' if fast else '') +
        f'Simpson converges here as w^-{order:.2f} (fit of the last points of the sweep). '
        f'For the accuracy of disc_probability ({target:.0e}) it needs w = {w_eq:,.0f} '
        f'({how_eq}; {t_eq:.3g} s for these {args.simpson_cases} cases, '
        f'{t_eq / t_dp:,.0f}x disc_probability); for 1e-10, w = {w_10:,.0f} ({how_10}; '
        f'{t_10:.3g} s, {t_10 / t_dp:,.0f}x).',
        '',
        'Notes: wall times on this shared machine vary with the other jobs (see the load '
        'average). Simpson errors come from the square-root ends of the chord at '
        "x' = a +- r and from narrow Gaussians between the nodes; disc_probability is "
        'checked to 1e-10 over the whole geometry range by test/test_disc_probability.py.',
        '',
        '`lscpu` (excerpt):',
        '',
        '```',
        *info['lscpu'],
        '```',
    ]
    text = '\n'.join(lines)
    print(text)
    if args.record:
        replace_section(args.record, SECTION, text)
    return 0


if __name__ == '__main__':
    sys.exit(main())
