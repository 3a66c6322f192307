"""
Benchmark of P_H: disc_probability against the paper's composite Simpson (Eq. 33-36).

(a) The realistic workload: the P_H inputs of one assessment of the default scenario,
    formed from the core as the assessment does (9 courses over the tolerances 0 .. r_min,
    every output time where the CA is airborne and the vertical probability is not
    negligible).  CPU time per case, the share of each path, the Gauss-Hermite nodes, and
    the accuracy against the 30-digit mpmath reference of the tests on ``--ref-cases`` of
    them.  ``--baseline DIR`` also times the disc_probability of another checkout (e.g.
    the main branch) on the same inputs, in a process of its own.
(b) An encounter-like set (sigma 5-300 m on each principal axis, any orientation, r
    100-600 m, |mean| 0-3 km in any direction): accuracy against mpmath and CPU time,
    split into pruned and integrated cases.
(c) Simpson with w = 4 ... 16384 (2w steps) on that set: max error against
    disc_probability and CPU time; the w Simpson needs for the accuracy of
    disc_probability and for 1e-10, extrapolated from its measured convergence where it is
    beyond the sweep.

    .venv/bin/python bench/bench_disc_probability.py [--baseline ../main]
                                                      [--record docs/benchmarks.md]

Times are CPU times (time.process_time), the least of several runs, one call for a whole
set.  ``--record`` replaces the section "## P_H (disc probability)" of that file (and only
it).
"""

import argparse
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time

from drone_risk_ros.core.probability import disc_geometry
from drone_risk_ros.core.probability import hermite as disc_hermite
from drone_risk_ros.core.probability.disc import disc_probability, trivial_probability
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / 'references'))
from bench_report import machine, publish  # noqa: E402, I100
from disc_mpmath import reference  # noqa: E402, I100
from simpson_baseline import simpson_disc_probability  # noqa: E402, I100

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
    """Least CPU time of ``repeats`` calls (after one warm-up call)."""
    fn()
    best = np.inf
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def scenario_workload(courses: int = 9):
    """
    Return the P_H inputs (mean, cov, radius) of one assessment of the default scenario.

    The courses from the first sighting for ``courses`` tolerances over [0, r_min], and the
    relative position of every course at every output time as the assessment forms it
    (the CA's covariance plus the sighting's plus the drone's straight-leg noise), kept
    where the CA is airborne and the vertical probability is above NEGLIGIBLE (the cases
    collision_probability hands to disc_probability).
    """
    from drone_risk_ros import load_scenario
    from drone_risk_ros.core import output_times
    from drone_risk_ros.core.vehicles.diffusion import noise_covariance, straight_leg_covariance
    from drone_risk_ros.core.planning.planner import CoursePlanner, DronePerformance
    from drone_risk_ros.core.probability.cylinder import NEGLIGIBLE, vertical_probability

    s = load_scenario({})
    sighting, drone, aircraft = s.drone.sightings[0], s.drone, s.aircraft
    plan = aircraft.flight_plan
    times = output_times(sighting.t, s.time_step, s.horizon)
    planner = CoursePlanner(plan, sighting.t, sighting.position,
                            DronePerformance(drone.speed, drone.max_climb_rate,
                                             drone.max_descent_rate), s.horizon)
    v = planner.plan_courses(np.linspace(0.0, s.min_collision_radius, courses)).velocities
    tau = times - sighting.t
    shared = (aircraft.initial_covariance + sighting.covariance
              + noise_covariance(plan.trajectory, aircraft.uncertainty, 0.0, times))
    mean = plan.position(times) - (sighting.position + v[:, None, :] * tau[None, :, None])
    cov = shared + straight_leg_covariance(np.arctan2(v[:, 1], v[:, 0]),
                                           np.linalg.norm(v, axis=1), drone.uncertainty, tau)
    live = ((times >= 0.0)[None, :]
            & (vertical_probability(mean[..., 2], cov[..., 2, 2], s.collision_zone.height)
               > NEGLIGIBLE))
    return (mean[live][:, :2], cov[live][:, :2, :2],
            np.full(int(live.sum()), s.collision_zone.radius))


def assess_cases():
    """Collect the (mean, cov, radius) of every P_H call of one default-scenario assess."""
    try:
        from drone_risk_ros import load_scenario
        from drone_risk_ros.core import assess
        import drone_risk_ros.core.probability.cylinder as probability
        import drone_risk_ros.core.series.encounter as encounter
    except ImportError:
        return None
    calls = []
    original = encounter.collision_probability_of_planes

    def spy(mean, cov, radius, height):
        mean, cov = np.asarray(mean).reshape(3, -1), np.asarray(cov).reshape(5, -1)
        live = probability.vertical_probability(mean[2], cov[4], height) > probability.NEGLIGIBLE
        calls.append((mean[:2, live], cov[:4, live], radius))
        return original(mean, cov, radius, height)

    encounter.collision_probability_of_planes = spy
    try:
        assess(load_scenario({}))
    finally:
        encounter.collision_probability_of_planes = original
    if not calls:
        return None
    mean = np.concatenate([c[0].T for c in calls])                # planes to (m, 2)
    cov = np.concatenate([c[1].T.reshape(-1, 2, 2) for c in calls])
    radius = np.concatenate([np.broadcast_to(c[2], c[0].shape[1:]) for c in calls])
    return mean, cov, radius, len(calls)


def paths(mean, cov, radius):
    """Return the cases per path (trivial, rank 1, per Gauss-Hermite rule, panels)."""
    cov4 = cov.reshape(-1, 4)
    trivial = np.array([trivial_probability(m[0], m[1], *c, r) >= 0.0
                        for m, c, r in zip(mean, cov4, radius)], dtype=bool)
    idx = np.flatnonzero(~trivial)
    geo = disc_geometry.principal_axes(mean[idx], cov[idx], radius[idx])
    rule = disc_hermite.choose_rules(geo.take(~geo.line))
    counts = {'trivial': int(radius.size - idx.size), 'rank 1': int(geo.line.sum())}
    for k, r in enumerate(disc_hermite.RULES):
        if np.any(rule == k):
            counts[f'Gauss-Hermite {r.n}'] = int(np.sum(rule == k))
    counts['panels'] = int(np.sum(rule < 0))
    return counts


_BASELINE = """
import sys, time
import numpy as np
import drone_risk_ros.core.probability.disc as module
from drone_risk_ros.core.probability.disc import disc_probability
print(module.__file__)
z = np.load(sys.argv[1])
args = (z['mean'], z['cov'], z['radius'])
disc_probability(*args)
best = float('inf')
for _ in range(int(sys.argv[2])):
    t0 = time.process_time()
    disc_probability(*args)
    best = min(best, time.process_time() - t0)
print(best)
"""


def baseline_time(checkout: Path, mean, cov, radius, repeats: int = 15) -> float:
    """Least CPU time of the disc_probability of another checkout on these inputs."""
    checkout = checkout.resolve()
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / 'cases.npz'
        np.savez(data, mean=mean, cov=cov, radius=radius)
        out = subprocess.run([sys.executable, '-c', _BASELINE, str(data), str(repeats)],
                             cwd=checkout, env=dict(os.environ, PYTHONPATH=str(checkout)),
                             capture_output=True, text=True, check=True).stdout.split()
    if not Path(out[0]).resolve().is_relative_to(checkout):
        raise RuntimeError(f'baseline imported {out[0]}, not from {checkout}')
    return float(out[-1])


def realistic_section(args) -> list[str]:
    """Part (a): the default scenario's P_H inputs, before (``--baseline``) and now."""
    mean, cov, radius = scenario_workload()
    counts = paths(mean, cov, radius)
    integrated = radius.size - counts['trivial']
    t_now = best_time(lambda: disc_probability(mean, cov, radius), 15)
    p = disc_probability(mean, cov, radius)
    k = np.flatnonzero(p > 0)
    k = k[np.linspace(0, k.size - 1, min(args.ref_cases, k.size)).astype(int)]
    ref = np.array([float(reference(mean[i], cov[i], radius[i])) for i in k])
    err = float(np.max(np.abs(p[k] - ref)))
    nodes = sum(r.n * counts.get(f'Gauss-Hermite {r.n}', 0) for r in disc_hermite.RULES)
    gh = sum(v for name, v in counts.items() if name.startswith('Gauss'))
    lines = [
        f'(a) Realistic workload: the P_H inputs of one assessment of the default scenario '
        f'({radius.size} cases: 9 courses over the tolerances 0 .. r_min, the airborne '
        f'output times with P_V > 1e-16), {integrated} of them not trivial. Paths: '
        + ', '.join(f'{name} {n}' for name, n in counts.items())
        + (f' (Gauss-Hermite: {nodes / gh:.1f} nodes on average)' if gh else '')
        + f'. Max abs error {err:.1e} against the 30-digit mpmath reference on {k.size} '
        'cases with P > 0.',
        '',
        '| implementation | ms per call | us per case | us per non-trivial case |',
        '|---|---:|---:|---:|',
    ]
    rows = [('this branch', t_now)]
    if args.baseline:
        rows.insert(0, (f'baseline ({args.baseline})',
                        baseline_time(args.baseline, mean, cov, radius)))
    lines += [f'| {name} | {t * 1e3:.2f} | {t * 1e6 / radius.size:.2f} | '
              f'{t * 1e6 / integrated:.2f} |' for name, t in rows]
    if args.baseline:
        lines += ['', f'Speed-up on this workload: {rows[0][1] / rows[1][1]:.2f}x.']
    return lines + ['']


def main(argv=None) -> int:
    """Run the benchmark, print the tables, optionally record them."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--cases', type=int, default=10000, help='encounter-like cases')
    parser.add_argument('--ref-cases', type=int, default=100,
                        help='cases checked against the mpmath reference')
    parser.add_argument('--simpson-cases', type=int, default=2000,
                        help='cases of the Simpson sweep')
    parser.add_argument('--baseline', type=Path,
                        help='checkout whose disc_probability is timed on the same workload')
    parser.add_argument('--record', type=Path, help='markdown file to update')
    args = parser.parse_args(argv)
    info = machine()
    realistic = realistic_section(args)
    mean, cov, radius = encounter_set(args.cases)

    # (b) accuracy against mpmath, CPU time.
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

    # (c) Simpson sweep on a subset, against disc_probability (checked in (b)).
    ks = np.linspace(0, args.cases - 1, args.simpson_cases).astype(int)
    ms, cs, rs, ps = mean[ks], cov[ks], radius[ks], p[ks]
    t_dp = best_time(lambda: disc_probability(ms, cs, rs))
    sweep = []
    for w in SIMPSON_W:
        t0 = time.process_time()
        q = simpson_disc_probability(ms, cs, rs, w)
        t = time.process_time() - t0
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
        f'{info["python"]}, numpy {info["numpy"]}, scipy {info["scipy"]}. Times: least '
        'CPU time of 7 runs (15 for (a)), one call for a whole set.',
        '',
        *realistic,
        f'(b) Encounter-like set of {args.cases} cases: sigma 5-300 m on each principal '
        'axis, any orientation, r 100-600 m, |mean| 0-3 km in any direction. '
        f'disc_probability: max abs error {err_ref:.1e} against the 30-digit mpmath '
        f'reference of the tests on {args.ref_cases} of the cases.',
        '',
        '| cases | n | ms | cases/s |',
        '|---|---:|---:|---:|',
    ]
    lines += [f'| {name} | {n} | {t * 1e3:.2f} | {n / t:,.0f} |' for name, n, t in rows]
    lines += [
        '',
        f'(c) Composite Simpson (paper Eq. 33-36, 2w steps over [a - r, a + r]) on '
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
        'Notes: CPU times on this shared machine still vary somewhat with the other jobs '
        '(see the load average). Simpson errors come from the square-root ends of the chord at '
        "x' = a +- r and from narrow Gaussians between the nodes; disc_probability is "
        'checked to 1e-10 over the whole geometry range by test/core/test_disc.py.',
        '',
        '`lscpu` (excerpt):',
        '',
        '```',
        *info['lscpu'],
        '```',
    ]
    publish(SECTION, '\n'.join(lines), args.record, 'disc_probability', {
        'max_error': err_ref,
        'reference': f'30-digit mpmath on {args.ref_cases} encounter-like cases; the tests '
                     'check 1e-10 over adversarial geometries'})
    return 0


if __name__ == '__main__':
    sys.exit(main())
