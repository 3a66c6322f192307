"""
Benchmark: a departure's hold advice batched, against one assessment per track and delay.

The default scenario, held at the gate: 5 drones' fixes (stamped 0-2 s before liftoff, at
positions around the climb-out) and the node's default delays, 0 to 300 s in steps of 10 s
(31 delays), so 155 sightings. Timed, CPU time of one process, in turn (round robin), after
a warm-up:

(a) ``advise_hold``: the 155 sightings in one batched call of the core
    (``core.combined_peaks``) on the plan's Assessor, its precomputation already made (as
    the node holds it);
(b) the same sightings through one Assessor, one ``Assessor.update`` each, then combined
    per delay: the precomputation shared, nothing batched;
(c) 155 separate ``assess`` calls, one scenario of one sighting each (what a sweep of
    ``drone-risk assess`` computes), combined per delay.

All three give the same combined peak at each delay (the largest difference is printed).

    python bench/bench_hold.py [--runs 10] [--record docs/benchmarks.md]

``--record`` replaces the section "## Hold advice" of that file (and only it); the figures
also go to bench/results/hold.json.
"""

import argparse
import dataclasses
from pathlib import Path
import sys

from bench_report import machine, publish, round_robin  # noqa: I100 - bench/ on path
from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess, Assessor, combine, out_of_reach, Sighting
from drone_risk_ros.core import warm_up
from drone_risk_ros.tracking.hold_advice import advise_hold
from drone_risk_ros.tracking.hold_advice import DEFAULT_MAX_DELAY
from drone_risk_ros.tracking.hold_advice import DEFAULT_PERIOD
from drone_risk_ros.tracking.hold_advice import DEFAULT_STEP
from drone_risk_ros.tracking.hold_advice import hold_delays
from drone_risk_ros.tracking.track_table import Fix
import numpy as np

SECTION = '## Hold advice'
NS = 1_000_000_000
LIFTOFF_NS = 1_767_225_600 * NS
#: The drones: (s before liftoff of the fix, position in m).
DRONES = ((2.0, (1800.0, 1500.0, 500.0)), (1.5, (3000.0, 3000.0, 100.0)),
          (1.0, (-2000.0, -2000.0, 50.0)), (0.5, (6000.0, 1000.0, 100.0)),
          (0.0, (1000.0, -3000.0, 50.0)))
OFF_THRESHOLD = 0.005       # the node's default alert.off_threshold


def fixes() -> list:
    """Return the drones' fixes as (track id, Fix)."""
    return [(f'drone{k}', Fix(LIFTOFF_NS - int(round(before * NS)), np.array(p), None))
            for k, (before, p) in enumerate(DRONES)]


def groups(scenario, delays: np.ndarray) -> list:
    """Return per delay the drones' shifted sightings."""
    cov = scenario.drone.sighting_covariance
    return [[Sighting((f.stamp_ns - LIFTOFF_NS) / NS - d, f.position, cov) for _, f in fixes()]
            for d in delays]


def one_by_one(assessor: Assessor, sightings: list) -> np.ndarray:
    """Return the combined peak per delay, one ``Assessor.update`` per sighting."""
    return np.array([combine([assessor.update(s) for s in group]).peak.value
                     for group in sightings])


def separate(scenario, sightings: list) -> np.ndarray:
    """Return the combined peak per delay, one ``assess`` (its own scenario) per sighting."""
    def alone(s):
        a = assess(dataclasses.replace(scenario, drone=dataclasses.replace(
            scenario.drone, sightings=(s,))))
        return a.updates[0]
    return np.array([combine([alone(s) for s in group]).peak.value for group in sightings])


def main(argv=None) -> int:
    """Run the benchmark, print the table, optionally record it."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--runs', type=int, default=10, help='runs of each way')
    parser.add_argument('--record', type=Path, help='markdown file to update')
    args = parser.parse_args(argv)
    scenario = load_scenario({})
    warm_up(scenario)
    m = machine()
    delays = hold_delays(DEFAULT_MAX_DELAY, DEFAULT_STEP)
    shifted = groups(scenario, delays)
    assessor, shared = Assessor(scenario), Assessor(scenario)
    outputs = {}

    def batched():
        outputs['a'] = advise_hold(assessor, LIFTOFF_NS, fixes(), delays, OFF_THRESHOLD)

    def shared_plan():
        outputs['b'] = one_by_one(shared, shifted)

    def alone():
        outputs['c'] = separate(scenario, shifted)

    cpu = round_robin([batched, shared_plan, alone], args.runs, warmups=1)
    med = np.median(cpu, axis=1)
    advice = outputs['a']
    diff = max(float(np.max(np.abs(advice.peaks - outputs[k]))) for k in 'bc')
    flat = [s for g in shifted for s in g]
    far = int(np.sum(out_of_reach(scenario, assessor.aircraft, flat)))
    n = len(flat)
    text = report(m, args.runs, len(delays), n, far, med, cpu, advice, diff)
    publish(SECTION, text, args.record, 'hold', {
        'machine': m, 'delays': len(delays), 'sightings': n, 'far': far,
        'median_s': med.tolist(), 'max_difference': diff, 'advised': advice.advised})
    return 0


def report(m, runs, delays, n, far, med, cpu, advice, diff) -> str:
    """Return the section's markdown."""
    p10, p90 = np.percentile(cpu, 10, axis=1), np.percentile(cpu, 90, axis=1)
    rows = [('(a) `advise_hold`: one batched call of the core, the plan precomputed', 0),
            ('(b) one `Assessor.update` per sighting, the plan shared, then combined', 1),
            ('(c) one `assess` per sighting (a scenario each), then combined', 2)]
    peaks = ', '.join(f'{p:.3g}' for p in advice.peaks)
    return '\n'.join([
        SECTION, '',
        f'`bench/bench_hold.py` ({m["date"]}): {m["cpu"]}, {m["cores"]} cores (shared; load '
        f'average at start {m["load"]}), Python {m["python"]}, numpy {m["numpy"]}. CPU time of '
        f'one process, median of {runs} runs after a warm-up, the three ways timed in turn.',
        '',
        f"The default scenario held at the gate: {len(DRONES)} drones' fixes, {delays} "
        f'delays (0 to {DEFAULT_MAX_DELAY:g} s in steps of {DEFAULT_STEP:g} s): {n} '
        f'sightings, {far} of them proved out of reach (their series 0 without planning, in '
        '(a) only).', '',
        '| way | median | p10-p90 | per sighting | vs (a) |',
        '|---|---:|---:|---:|---:|',
        *[f'| {label} | {1e3 * med[k]:.0f} ms | {1e3 * p10[k]:.0f}-{1e3 * p90[k]:.0f} ms | '
          f'{1e3 * med[k] / n:.2f} ms | {med[k] / med[0]:.2f}x |' for label, k in rows],
        '',
        f'The combined peaks of (a) against (b) and (c): largest difference {diff:.1e}. '
        f'Advised delay at the off threshold {OFF_THRESHOLD:g}: '
        f'{"none within max_delay" if advice.advised is None else f"{advice.advised:g} s"}; '
        f'the peaks by delay: {peaks}.', '',
        'What the ways differ in: (b) - (a) is what the batch saves (the probabilities of a '
        "batch's courses evaluated in shared blocks, the sightings proved out of reach not "
        "planned); (c) - (b) is the plan's precomputation (the CA's grid) made again for "
        'every sighting. The rest is the same in all three: each delay gives each fix another '
        'sighting time, so its courses are planned and evaluated anew. At the default '
        f'hold.period ({DEFAULT_PERIOD:g} s), (a) for these {len(DRONES)} drones takes '
        f'{100 * med[0] / DEFAULT_PERIOD:.0f} % of one core; its work grows as tracks x delays.',
    ])


if __name__ == '__main__':
    sys.exit(main())
