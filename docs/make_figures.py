#!/usr/bin/env python3
"""
Regenerate docs/figures/*.png, our versions of the paper's Sec. 4 figures.

Every picture comes from a scenario of examples/ (or a variant of one built here: the
drone's climb/descent limits lifted, the updates left out, the paper's printed X_D1 of
Fig. 14(c), the minimum collision zone of Fig. 4), assessed with the package's own
``assess`` and drawn with ``drone_risk_ros.tools.plotting``.  docs/paper-reproduction.md
explains each one and quotes the numbers that ``--summary`` prints.

    python docs/make_figures.py              # write docs/figures/*.png
    python docs/make_figures.py --summary    # also print the numbers (markdown)
    python docs/make_figures.py --only fig14 # just the pictures whose name starts so

The pictures use the default planning (``method: quadrature``).  ``--summary`` prints two
tables: every update of every case drawn (modes over the tolerance L, the quadrature's
courses beside the M of the paper's plain mean, the angles, target times and misses at
L = r_min and L = 0, the peaks of both methods), and the change of P(t) from the paper's
plain mean (Eq. 19-20 as printed, the default until the quadrature) to the quadrature,
with the plain mean's own error measured against itself at M = 4097 and 2049 and the
quadrature's against itself at epsilon = 1e-12.  The plain means at M = 4097 make
``--summary`` take a few minutes.

``--save-series FILE.npz`` keeps every drawn series; ``--baseline FILE.npz`` adds to the
change table the change from such a file, e.g. one written by this script run from an
older checkout of the package (it imports the package of the checkout it sits in).

The PNGs are written at 100 dpi and reduced to a 128-colour palette (line art loses
nothing visible), which keeps each well under 200 KB.
"""

from __future__ import annotations

import argparse
import copy
from pathlib import Path
import sys
from typing import Any, Callable

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:           # run from a source checkout without installing
    sys.path.insert(0, str(ROOT))

from drone_risk_ros.core import (  # noqa: E402  (after the path set-up above)
    assess, Assessment, build_scenario, read_scenario_dict, Scenario,
)
from drone_risk_ros.tools.plotting import plot_assessment, plot_series  # noqa: E402
import numpy as np  # noqa: E402

EXAMPLES = ROOT / 'examples'
FIGURES = ROOT / 'docs' / 'figures'

Variant = Callable[[dict[str, Any]], None]


def lift_limits(data: dict[str, Any]) -> None:
    """Let the drone climb and descend as fast as it flies (the paper's assumption)."""
    drone = data['drone']
    drone['max_climb_rate'] = drone['speed']
    drone['max_descent_rate'] = drone['speed']


def minimum_zone(data: dict[str, Any]) -> None:
    """
    Shrink the collision zone to the minimum one of paper Fig. 4 (the two bodies touch).

    r_min = (max(CA length, wingspan) + max(drone length, width)) / 2 = 18.95 m and
    h_min = CA height + drone height = 11.84 m, with the Table 1 dimensions.
    """
    ca = data['aircraft']['dimensions']
    drone = data['drone']['dimensions']
    data['collision_zone'] = {
        'radius': 0.5 * (max(ca['length'], ca['wingspan'])
                         + max(drone['length'], drone['width'])),
        'height': ca['height'] + drone['height']}


def first_sighting_only(data: dict[str, Any]) -> None:
    """Drop the updates: plan from the first sighting only."""
    data['drone']['sightings'] = data['drone']['sightings'][:1]


def paper_x_d1(data: dict[str, Any]) -> None:
    """Fig. 14(c) with X_D1 = (800, 1500, 500) m as printed in the paper."""
    data['drone']['sightings'][0]['position'] = [800.0, 1500.0, 500.0]


def planning(method: str, **settings: float) -> Variant:
    """Return a variant that plans with ``method`` and the other planning ``settings``."""
    def variant(data: dict[str, Any]) -> None:
        data['planning'].update(method=method, **settings)
    variant.__name__ = '_'.join([method] + [f'{k}={v:g}' for k, v in settings.items()])
    return variant


#: Eq. 19-20 as printed (the old default: epsilon 1e-3, M up to 256); the same mean at
#: exactly M = 4097 and 2049 courses (epsilon 1e-300 never lets it stop earlier); and the
#: quadrature run far past its default tolerance, as the reference for its own error.
PAPER_MEAN = planning('paper')
PAPER_4097 = planning('paper', epsilon=1e-300, max_trajectories=4097)
PAPER_2049 = planning('paper', epsilon=1e-300, max_trajectories=2049)
QUADRATURE_FINE = planning('quadrature', epsilon=1e-12, max_trajectories=4097)
METHODS = (PAPER_MEAN, PAPER_4097, PAPER_2049, QUADRATURE_FINE)


def scenario(name: str, *variants: Variant) -> Scenario:
    """Load the example ``name`` with the variants applied to its merged dict."""
    data = copy.deepcopy(read_scenario_dict(EXAMPLES / f'{name}.yaml'))
    for variant in variants:
        variant(data)
    return build_scenario(data)


class Cases:
    """Assessments computed once, by (example, variants)."""

    def __init__(self) -> None:
        self._done: dict[tuple[str, tuple[Variant, ...]], tuple[Scenario, Assessment]] = {}

    def get(self, name: str, *variants: Variant) -> tuple[Scenario, Assessment]:
        key = (name, variants)
        if key not in self._done:
            s = scenario(name, *variants)
            self._done[key] = (s, assess(s))
        return self._done[key]

    def items(self) -> list[tuple[str, tuple[Variant, ...], Scenario, Assessment]]:
        return [(n, v, s, a) for (n, v), (s, a) in self._done.items()]


def compact_png(path: Path) -> None:
    """Re-save a PNG with a 128-colour palette (about a third of the size)."""
    from PIL import Image
    with Image.open(path) as image:
        rgb = image.convert('RGB')
    rgb.quantize(colors=128, method=Image.Quantize.FASTOCTREE,
                 dither=Image.Dither.NONE).save(path, optimize=True)


def figures(cases: Cases) -> dict[str, Callable[[Path], None]]:
    """Name of each PNG -> how to draw it."""
    jobs: dict[str, Callable[[Path], None]] = {}

    def encounter(png: str, name: str, title: str, *variants: Variant) -> None:
        def draw(path: Path) -> None:
            s, a = cases.get(name, *variants)
            plot_assessment(s, a, path, title=f'{title}: peak P = '
                            f'{a.peak.probability:.3g} at t = {a.peak.t:.1f} s')
        jobs[png] = draw

    def series(png: str, title: str, members: list[tuple[str, str, tuple[Variant, ...]]],
               updates: tuple[float, ...] = ()) -> None:
        def draw(path: Path) -> None:
            named = {label: cases.get(name, *variants)[1]
                     for label, name, variants in members}
            plan = cases.get(members[0][1], *members[0][2])[0].aircraft.flight_plan
            plot_series(named, path, title, plan=plan, updates=updates)
        jobs[png] = draw

    sigma = [('0', 'zero'), ('1', 'basic'), ('1.5', '1.5 x basic'), ('6', '6 x basic')]
    series('fig07_sigma.png', 'Fig. 7: drone at (1500, 1000, 500) m, drone error sigma '
           'scaled (climb/descent limits on: closest approach)',
           [(f'drone sigma {label}', f'fig07_drone_sigma_{k}', ()) for k, label in sigma])
    series('fig07_sigma_lifted.png', 'Fig. 7 with the climb/descent limits lifted '
           "(collision course, the paper's planning)",
           [(f'drone sigma {label}', f'fig07_drone_sigma_{k}', (lift_limits,))
            for k, label in sigma])
    encounter('fig07_encounter.png', 'fig07_drone_sigma_1', 'Fig. 7, basic drone error')
    encounter('fig07_encounter_lifted.png', 'fig07_drone_sigma_1',
              'Fig. 7, basic drone error, limits lifted', lift_limits)
    encounter('fig08_collision.png', 'fig08_collision', 'Fig. 8(a) collision case')
    encounter('fig08_noncollision.png', 'fig08_noncollision', 'Fig. 8(b) non-collision case')
    series('fig09_series.png', 'Fig. 9: collision vs non-collision, drone at (1353.9, '
           '1253.9, 497.2) m', [('collision (meets the CA at 35 s)', 'fig08_collision', ()),
                                ('non-collision (climbs instead)', 'fig08_noncollision', ())])
    series('fig09_series_min_zone.png', 'Fig. 9 cases with the minimum collision zone of '
           'Fig. 4 (r = 18.95 m, h = 11.84 m)',
           [('collision (meets the CA at 35 s)', 'fig08_collision', (minimum_zone,)),
            ('non-collision (climbs instead)', 'fig08_noncollision', (minimum_zone,))])
    encounter('fig10_three_stage.png', 'fig10_three_stage',
              'Figs. 10-11: three-stage drone path (0-34 s approach, 34-43 s turn, leave)')
    for k in (1, 2, 3):
        encounter(f'fig12_trajectory{k}.png', f'fig12_trajectory{k}',
                  f'Fig. 12 trajectory {k}')
    series('fig13_series.png', 'Fig. 13: three given drone paths from (1800, 1500, 500) m',
           [('trajectory 1 (at X_3 at 23.3 s, CA at 35.0 s)', 'fig12_trajectory1', ()),
            ('trajectory 2 (meets CA at 27.4 s)', 'fig12_trajectory2', ()),
            ('trajectory 3 (at X_2 at 56.0 s, CA at 20.0 s)', 'fig12_trajectory3', ())])
    series('fig13_series_min_zone.png', 'Fig. 13 cases with the minimum collision zone of '
           'Fig. 4 (r = 18.95 m, h = 11.84 m)',
           [(f'trajectory {k}', f'fig12_trajectory{k}', (minimum_zone,)) for k in (1, 2, 3)])
    for name, tag, times in (('fig14a_update_far', 'Fig. 14(a) update far', (0.0, 22.5)),
                             ('fig14b_update_approach', 'Fig. 14(b) update approach',
                              (0.0, 22.5)),
                             ('fig14c_two_updates', 'Fig. 14(c) two updates',
                              (0.0, 22.5, 32.0))):
        png = name.split('_')[0]
        encounter(f'{png}.png', name, tag)
        encounter(f'{png}_lifted.png', name, f'{tag}, limits lifted', lift_limits)
        members = [('with climb/descent limits', name, ()),
                   ('limits lifted (paper)', name, (lift_limits,)),
                   ('no update, limits on', name, (first_sighting_only,)),
                   ('no update, limits lifted', name, (first_sighting_only, lift_limits))]
        if png == 'fig14c':
            members += [('X_D1 = (800, 1500, 500) as printed, limits on', name,
                         (paper_x_d1,)),
                        ('X_D1 = (800, 1500, 500) as printed, lifted', name,
                         (paper_x_d1, lift_limits))]
        series(f'{png}_series.png', f'{tag}: P(t) with and without the update and the '
               'limits', members, updates=times)
    series('fig15a_radius.png', 'Fig. 15(a): zone radius r at h = 300 m, drone at '
           '(1000, 1500, 500) m (limits on)',
           [(f'r = {r} m', f'fig15_radius_{r}', ()) for r in (200, 300, 450, 600)])
    series('fig15b_height.png', 'Fig. 15(b): zone height h at r = 500 m (limits on)',
           [(f'h = {h} m', f'fig15_height_{h}', ()) for h in (150, 200, 280, 400)])
    series('fig15a_radius_lifted.png', 'Fig. 15(a) with the limits lifted',
           [(f'r = {r} m', f'fig15_radius_{r}', (lift_limits,)) for r in (200, 300, 450, 600)])
    series('fig15b_height_lifted.png', 'Fig. 15(b) with the limits lifted',
           [(f'h = {h} m', f'fig15_height_{h}', (lift_limits,)) for h in (150, 200, 280, 400)])
    encounter('fig15_encounter.png', 'fig15_radius_450', 'Fig. 15, r = 450 m, h = 300 m')
    encounter('fig15_encounter_lifted.png', 'fig15_radius_450',
              'Fig. 15, r = 450 m, h = 300 m, limits lifted', lift_limits)
    return jobs


def _variant_names(variants: tuple[Variant, ...]) -> str:
    return ' + '.join(v.__name__ for v in variants) or 'as given'


def _series_key(name: str, variants: tuple[Variant, ...]) -> str:
    return f'{name}|{_variant_names(variants)}'


def _pair(values: Any, digits: int) -> str:
    """Format the values at L = r_min and L = 0 (one value when they agree to the digits)."""
    lo, hi = (f'{float(v):.{digits}f}' for v in values)
    return lo if lo == hi else f'{lo}, {hi}'


def modes_over_tolerance(update: Any, r_min: float) -> str:
    """
    Return the modes of the quadrature's courses in order of L, with where they change.

    The courses are in order of tolerance and each piece's weights add up to its share of
    [0, r_min], so the weights before a change of mode give the tolerance of the change.
    """
    parts: list[list[Any]] = []
    for mode, weight in zip(update.courses.modes, update.weights):
        if parts and parts[-1][0] == mode:
            parts[-1][1] += weight
        else:
            parts.append([mode, float(weight)])
    if len(parts) == 1:
        return parts[0][0]
    text, edge = [], 0.0
    for k, (mode, share) in enumerate(parts):
        lo, edge = edge, edge + share * r_min
        bound = (f'L < {edge:.2f}' if k == 0 else f'L > {lo:.2f}' if k == len(parts) - 1
                 else f'{lo:.2f} < L < {edge:.2f}')
        text.append(f'{mode} ({bound})')
    return ', '.join(text)


def _drawn(cases: Cases) -> list[tuple[str, tuple[Variant, ...], Scenario, Assessment]]:
    """Return the cases drawn (default planning), in the order of the tables."""
    drawn = [i for i in cases.items() if not any(m in i[1] for m in METHODS)]
    return sorted(drawn, key=lambda i: (i[0], len(i[1]), _variant_names(i[1])))


def summary(cases: Cases) -> str:
    """Markdown table of every update of every case drawn: modes, courses, angles, peaks."""
    rows = ['| example | variant | update t (s) | mode over the tolerance L (m) | courses '
            '(quadrature) | M (paper) | angle at L = r_min, 0 (deg) | target t at r_min, 0 '
            '(s) | miss at r_min, 0 (m) | P at target t of L = 0 | peak P | t of peak (s) | '
            'peak P (paper) |',
            '|---|---|---|---|---|---|---|---|---|---|---|---|---|']
    for name, variants, s, a in _drawn(cases):
        paper = cases.get(name, *variants, PAPER_MEAN)[1]
        for j, (u, v) in enumerate(zip(a.updates, paper.updates)):
            first = j == 0
            if u.mode == 'given':
                mode, angle, target, miss, at = 'given', '-', '-', '-', '-'
            else:
                ends = u.ends.subset(np.array([1, 0]))      # L = r_min, then L = 0
                mode = modes_over_tolerance(u, s.min_collision_radius)
                angle = _pair(ends.angles_deg, 4)
                target, miss = _pair(ends.target_times, 2), _pair(ends.miss_distances, 1)
                k = int(np.argmin(np.abs(u.t - ends.target_times[1])))   # its own series
                at = f'{u.probability[k]:.4f} at {u.t[k]:.1f} s'
            cells = [name if first else '', _variant_names(variants) if first else '',
                     f'{u.sighting.t:g}', mode, str(u.trajectories), str(v.trajectories),
                     angle, target, miss, at,
                     f'{a.peak.probability:.4g}' if first else '',
                     f'{a.peak.t:.1f}' if first else '',
                     f'{paper.peak.probability:.4g}' if first else '']
            rows.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(rows)


def _relative(x: np.ndarray, y: np.ndarray, peak: float) -> str:
    change = float(np.max(np.abs(x - y), initial=0.0)) / peak
    return '0' if change == 0.0 else f'{change:.1e}'


def changes(cases: Cases, baseline: dict[str, np.ndarray] | None = None) -> str:
    """
    Markdown table: how far P(t) moved from the paper's plain mean to the quadrature.

    Every change is the largest one over the case's whole (piecewise) series, relative to
    the peak of the quadrature's series.  The plain mean converges to the quadrature's
    integral as 1/M, so |P(4097) - P(2049)| is the plain mean's own error at M = 4097,
    and P(M) against P(4097) its error at the M where Eq. 20 stopped it.  The quadrature
    at epsilon = 1e-12 is the reference for the quadrature's own error.
    """
    head = ['example', 'variant', 'peak P', 'M (paper)', 'courses (quadrature)',
            'paper -> quadrature', 'paper at its M vs M = 4097', 'M = 4097 vs 2049',
            'quadrature vs M = 4097', 'quadrature vs itself at 1e-12']
    if baseline is not None:
        head.append('baseline -> quadrature')
    rows = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for name, variants, _, a in _drawn(cases):
        paper, fine, half, exact = (cases.get(name, *variants, m)[1] for m in METHODS)
        for other in (paper, fine, half, exact):
            np.testing.assert_allclose(other.t, a.t, rtol=0, atol=1e-9)
        peak = float(a.peak.probability)
        p, q = paper.probability, a.probability
        cells = [name, _variant_names(variants), f'{peak:.4g}',
                 ', '.join(str(u.trajectories) for u in paper.updates),
                 ', '.join(str(u.trajectories) for u in a.updates),
                 _relative(q, p, peak), _relative(p, fine.probability, peak),
                 _relative(fine.probability, half.probability, peak),
                 _relative(q, fine.probability, peak), _relative(q, exact.probability, peak)]
        if baseline is not None:
            old = baseline.get(_series_key(name, variants))
            cells.append('-' if old is None or not np.allclose(old[0], a.t, atol=1e-9)
                         else _relative(q, old[1], peak))
        rows.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(rows)


def save_series(cases: Cases, path: Path) -> None:
    """Write t and P(t) of every case drawn to ``path`` (npz, one 2 x N array each)."""
    np.savez_compressed(path, **{_series_key(n, v): np.vstack((a.t, a.probability))
                                 for n, v, _, a in _drawn(cases)})


def main(argv: list[str] | None = None) -> int:
    """Write the figures; print the summary tables when asked."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--out', type=Path, default=FIGURES, help='output directory')
    parser.add_argument('--only', default='', help='only PNGs whose name starts with this')
    parser.add_argument('--summary', action='store_true',
                        help='print the numbers of every case drawn (markdown)')
    parser.add_argument('--no-compact', action='store_true',
                        help="keep matplotlib's full-colour PNGs")
    parser.add_argument('--save-series', type=Path, metavar='FILE.npz',
                        help='write t and P(t) of every case drawn')
    parser.add_argument('--baseline', type=Path, metavar='FILE.npz',
                        help='with --summary: also the change from these series')
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    cases = Cases()
    for png, draw in figures(cases).items():
        if not png.startswith(args.only):
            continue
        path = args.out / png
        draw(path)
        if not args.no_compact:
            compact_png(path)
        print(f'wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path} '
              f'({path.stat().st_size // 1024} KB)', file=sys.stderr)
    if args.save_series:
        save_series(cases, args.save_series)
    if args.summary:
        print(summary(cases))
        print()
        baseline = None
        if args.baseline:
            with np.load(args.baseline) as saved:
                baseline = {key: saved[key] for key in saved.files}
        print(changes(cases, baseline))
    return 0


if __name__ == '__main__':
    sys.exit(main())
