"""
Pictures of an assessment: P(t), plan view and side view of the encounter.

``plot_assessment`` draws one scenario's result, ``plot_series`` overlays the P(t) of
several cases (parameter sweeps).  matplotlib is imported only inside these functions and
only its Agg canvas is used: no display, no pyplot state, and importing this module costs
nothing.  No ROS import here.

The file's extension names its format (:data:`FORMATS`).  What a picture draws is bounded
whatever the scenario: the courses of at most :data:`MAX_DRAWN_UPDATES` updates (the
others' sightings are drawn without their courses, and the legend says so), and at most
about :data:`MAX_TIME_MARKS` time marks on the aircraft's path.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..core import CLOSEST_APPROACH, constant_velocity, Courses, GIVEN

# Output size: about 1200 x 900 px at the default dpi, well under 200 KB as PNG.
DPI = 100
_UPDATE_COLOURS = ('tab:red', 'tab:green', 'tab:purple', 'tab:orange', 'tab:brown',
                   'tab:pink', 'tab:olive', 'tab:cyan')
_CA_COLOUR = 'tab:blue'
_TICK_STEPS = (10.0, 20.0, 50.0)   # s between the time marks on the paths, x 10^k
_SERIES_STYLES = ('-', '--', '-.', ':')
_OTHERS_COLOUR = '0.55'

#: The formats a picture can be written in, named by the file's extension.
FORMATS = ('png', 'svg', 'pdf')
#: Updates whose courses one picture draws, each in its own colour.
MAX_DRAWN_UPDATES = len(_UPDATE_COLOURS)
#: Time marks (and their labels) on the aircraft's path, at most about this many.
MAX_TIME_MARKS = 40
_ALONG_CHUNK = 512     # points placed on the ground track at a time (bounds the memory)


def _new_figure(width: float, height: float) -> Any:
    """Return a matplotlib Figure drawn by the Agg canvas (no pyplot, no global backend)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(width, height), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def plot_format(path: str | Path) -> str:
    """Return the format named by the extension of ``path``; ValueError if none of FORMATS."""
    suffix = Path(path).suffix.lower().lstrip('.')
    if suffix not in FORMATS:
        names = ', '.join(f'.{f}' for f in FORMATS)
        shown = f'.{suffix}' if suffix else 'no extension'
        raise ValueError(f'the extension names the format: {names} (got {shown})')
    return suffix


def _save(fig: Any, path: str | Path) -> None:
    path = Path(path)
    kind = plot_format(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI, format=kind)


def _series(value: Any) -> tuple[np.ndarray, np.ndarray]:
    """(t, p) from an Assessment-like object or a pair of sequences."""
    if hasattr(value, 't') and hasattr(value, 'probability'):
        return np.asarray(value.t, dtype=float), np.asarray(value.probability, dtype=float)
    t, p = value
    return np.asarray(t, dtype=float), np.asarray(p, dtype=float)


def _log_floor(peaks: Sequence[float]) -> float:
    top = max([p for p in peaks if p > 0], default=0.0)
    return max(top * 1e-12, 1e-300) if top > 0 else 1e-12


def _draw_probability(ax: Any, ax_log: Any, t: np.ndarray, p: np.ndarray, label: str,
                      colour: str | None = None, mark_peak: bool = True,
                      style: str = '-') -> Any:
    """One P(t) curve on the linear and the log axes; returns the line."""
    (line,) = ax.plot(t, p, style, color=colour, lw=1.6, label=label)
    colour = line.get_color()
    positive = p > 0
    if np.any(positive):
        ax_log.semilogy(t, np.where(positive, p, np.nan), style, color=colour, lw=1.3)
    if mark_peak and len(t):
        i = int(np.argmax(p))
        ax.plot(t[i], p[i], 'o', color=colour, ms=6, mec='k', mew=0.6, zorder=5)
        if p[i] > 0:
            ax_log.plot(t[i], p[i], 'o', color=colour, ms=5, mec='k', mew=0.6)
    return line


def time_axis_label(plan: Any) -> str:
    """Return the time axis of a plan's series: s since liftoff or its start (FlightPlan.kind)."""
    return f't (s since {plan.start_name})'


def _finish_probability_axes(ax: Any, ax_log: Any, t_all: np.ndarray,
                             peaks: Sequence[float], time_label: str) -> None:
    if len(t_all):
        lo, hi = float(np.min(t_all)), float(np.max(t_all))
        pad = 0.01 * max(hi - lo, 1.0)
        for a in (ax, ax_log):
            a.set_xlim(lo - pad, hi + pad)
    top = max(peaks, default=0.0)
    ax.set_ylim(-0.02 * max(top, 1e-3), 1.08 * max(top, 1e-3))
    ax.set_xlabel(time_label)
    ax.set_ylabel('collision probability P(t)')
    ax.grid(True, alpha=0.3)
    ax_log.set_xlabel(time_label)
    ax_log.set_ylabel('P(t), log scale')
    ax_log.set_yscale('log')
    if top > 0:
        ax_log.set_ylim(_log_floor(peaks), 2.0 * top)
    else:
        ax_log.text(0.5, 0.5, 'P = 0 throughout', ha='center', va='center',
                    transform=ax_log.transAxes)
    ax_log.grid(True, which='major', alpha=0.3)


def plot_series(named_series: Mapping[str, Any], path: str | Path, title: str, *,
                plan: Any, updates: Sequence[float] = ()) -> None:
    """
    Overlay the P(t) of several cases (a parameter sweep) in one PNG.

    ``named_series`` maps a legend label to an Assessment (anything with ``t`` and
    ``probability``) or to a pair ``(t, p)``.  Each curve's peak is marked and quoted in
    the legend; colours and line styles cycle, so that coinciding curves stay visible;
    ``updates`` are sighting times, drawn as vertical lines; ``plan`` (the cases' FlightPlan)
    names the time axis.  Left: linear scale, right: log scale.
    """
    fig = _new_figure(12.0, 5.0)
    grid = fig.add_gridspec(1, 3)
    ax = fig.add_subplot(grid[0, :2])
    ax_log = fig.add_subplot(grid[0, 2])
    peaks, times = [], []
    for k, (name, value) in enumerate(named_series.items()):
        t, p = _series(value)
        peak = float(np.max(p)) if len(p) else 0.0
        when = float(t[int(np.argmax(p))]) if len(p) else float('nan')
        # Line styles cycle too, so that curves that coincide stay visible.
        _draw_probability(ax, ax_log, t, p, f'{name}: peak {peak:.3g} at {when:.1f} s',
                          style=_SERIES_STYLES[k % len(_SERIES_STYLES)])
        peaks.append(peak)
        times.append(t)
    for k, tu in enumerate(updates):
        for a in (ax, ax_log):
            a.axvline(tu, color='0.4', ls='--', lw=0.9,
                      label='sighting / update' if (k == 0 and a is ax) else None)
    _finish_probability_axes(ax, ax_log, np.concatenate(times) if times else np.empty(0),
                             peaks, time_axis_label(plan))
    ax.legend(loc='best', fontsize=8)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    _save(fig, path)


# --- the encounter --------------------------------------------------------------------

class _GroundTrack:
    """
    Distance along the CA's ground track of any horizontal point (for the side view).

    The track is the CA's nominal horizontal path, sampled finely; a point is placed at
    the arc length of its nearest point on the track, the first and last segments being
    extended without end so that points behind liftoff or past the horizon get negative
    or larger distances instead of piling up at the ends.
    """

    def __init__(self, xy: np.ndarray):
        keep = np.concatenate(([True], np.linalg.norm(np.diff(xy, axis=0), axis=1) > 1e-9))
        xy = xy[keep]
        if len(xy) < 2:                       # the CA never moves horizontally
            xy = np.vstack((xy[:1], xy[:1] + [1.0, 0.0]))
        self.a = xy[:-1]
        self.d = np.diff(xy, axis=0)
        self.length = np.linalg.norm(self.d, axis=1)
        self.start = np.concatenate(([0.0], np.cumsum(self.length)[:-1]))

    def along(self, pts: np.ndarray) -> np.ndarray:
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        if len(pts) > _ALONG_CHUNK:
            return np.concatenate([self.along(pts[i:i + _ALONG_CHUNK])
                                   for i in range(0, len(pts), _ALONG_CHUNK)])
        rel = pts[:, None, :] - self.a[None, :, :]                      # (N, S, 2)
        u = np.einsum('nsi,si->ns', rel, self.d) / self.length ** 2
        lo = np.zeros(len(self.a))
        hi = np.ones(len(self.a))
        lo[0], hi[-1] = -np.inf, np.inf
        u = np.clip(u, lo, hi)
        foot = self.a[None] + u[..., None] * self.d[None]
        k = np.argmin(np.linalg.norm(pts[:, None, :] - foot, axis=2), axis=1)
        n = np.arange(len(pts))
        return self.start[k] + u[n, k] * self.length[k]


def _drone_courses(scenario: Any, update: Any, end: float) -> list[dict[str, Any]]:
    """
    Return the drone's nominal paths of one update: a dict per course (or the given path).

    ``main`` holds the corners of the path up to the target time (collision or closest
    approach; the whole stretch for a known path), ``rest`` the course kept afterwards up
    to ``end`` (or None), ``at(t)`` the drone's nominal position.
    """
    s = update.sighting
    c = update.courses
    plan = scenario.aircraft.flight_plan
    r_min = float(scenario.min_collision_radius)
    if update.mode == GIVEN:
        traj = scenario.drone.trajectory
        path = traj.path_from(s)
        # The core gives the path's closest approach to the CA (over the update's series).
        tt, miss = float(c.target_times[0]), float(c.miss_distances[0])
        corners = np.concatenate(([s.t], traj.times[(traj.times > s.t) & (traj.times < end)],
                                  [max(end, s.t)]))
        drone_at = path.position(tt)
        return [{'main': path.position(corners), 'rest': None, 'target_t': tt,
                 'end_t': max(end, s.t), 'drone_at': drone_at, 'ca_at': plan.position(tt),
                 'miss': miss, 'mode': GIVEN, 'hit': miss <= r_min, 'at': path.position}]
    # The courses at L = 0 and L = r_min first and last, the family's between them.
    c = Courses.concatenate([update.ends.subset(np.array([0])), c,
                             update.ends.subset(np.array([1]))])
    out = []
    for m in range(len(c.tolerances)):
        tt = float(c.target_times[m]) if np.isfinite(c.target_times[m]) else end
        at = constant_velocity(s.t, s.position, c.velocities[m]).position
        out.append({'main': at(np.array([s.t, tt])),
                    'rest': at(np.array([tt, end])) if end > tt else None,
                    'target_t': tt, 'end_t': tt, 'drone_at': at(tt),
                    'ca_at': plan.position(tt), 'miss': float(c.miss_distances[m]),
                    'mode': c.modes[m], 'hit': c.modes[m] != CLOSEST_APPROACH,
                    'tolerance': float(c.tolerances[m]), 'at': at})
    return out


def _update_label(k: int, update: Any) -> str:
    s = update.sighting
    x, y, z = s.position
    text = f'S{k + 1}: t = {s.t:g} s at ({x:.0f}, {y:.0f}, {z:.0f}) m, {update.mode}'
    if update.mode != GIVEN:
        n = update.trajectories
        text += f', {n} course{"" if n == 1 else "s"}'
        angle = update.collision_angle_deg
        # None: no course collides (e.g. the closest approach is at the sighting itself).
        text += ', no collision angle' if angle is None else \
            f', angle [{angle[0]:.2f}, {angle[1]:.2f}] deg'
    return text


def _target_label(k: int, course: dict[str, Any]) -> str:
    if course['hit']:
        text = f'S{k + 1} collision, t = {course["target_t"]:.1f} s'
        if course['mode'] == GIVEN and course['miss'] > 0.5:
            text += f' (miss {course["miss"]:.0f} m)'
        return text
    what = 'closest nominal approach' if course['mode'] == GIVEN else 'closest approach'
    return f'S{k + 1} {what}, t = {course["target_t"]:.1f} s, miss {course["miss"]:.0f} m'


def _focus_limits(ax: Any, xs: list[float], ys: list[float], pad: float = 0.12) -> None:
    if not xs:
        return
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    span = max(x1 - x0, y1 - y0, 50.0)
    px, py = pad * max(x1 - x0, 0.3 * span), pad * max(y1 - y0, 0.3 * span)
    ax.set_xlim(x0 - px, x1 + px)
    ax.set_ylim(y0 - py, y1 + py)


def _equal_aspect(ax: Any) -> None:
    """Widen the shorter data range so that 1 m is as long on x as on y in this box."""
    box = ax.get_window_extent()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    per_px = max((x1 - x0) / box.width, (y1 - y0) / box.height)
    xc, yc = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    ax.set_xlim(xc - 0.5 * per_px * box.width, xc + 0.5 * per_px * box.width)
    ax.set_ylim(yc - 0.5 * per_px * box.height, yc + 0.5 * per_px * box.height)
    ax.set_aspect('equal', adjustable='box')


def _time_mark_step(horizon: float) -> float:
    """Return 10, 20, 50, 100, 200, ... s: the finest giving at most MAX_TIME_MARKS marks."""
    scale = 1.0
    while True:
        for step in _TICK_STEPS:
            if horizon / (step * scale) < MAX_TIME_MARKS:
                return step * scale
        scale *= 10.0


def drawn_updates(updates: Sequence[Any]) -> list[int]:
    """
    Return the indices of the updates whose courses a picture draws (at most MAX_DRAWN_UPDATES).

    All of them when they are few; else the latest and those with the highest P(t) while in
    force (from their sighting to the next one), ties going to the later: the courses that
    made the worst of the risk and the one that is in force at the end.
    """
    n = len(updates)
    if n <= MAX_DRAWN_UPDATES:
        return list(range(n))
    in_force = []
    for k, u in enumerate(updates):
        t, p = np.asarray(u.t, dtype=float), np.asarray(u.probability, dtype=float)
        if k + 1 < n:
            p = p[t < updates[k + 1].sighting.t]
        in_force.append(float(np.max(p)) if p.size else -1.0)
    ranked = sorted(range(n - 1), key=lambda k: (in_force[k], k), reverse=True)
    return sorted(ranked[:MAX_DRAWN_UPDATES - 1] + [n - 1])


class _Views:
    """The plan and side views being drawn, with what their limits must show."""

    def __init__(self, ax_xy: Any, ax_z: Any, track: _GroundTrack, ticks: np.ndarray):
        self.ax_xy, self.ax_z, self.track, self.ticks = ax_xy, ax_z, track, ticks
        self.fx: list[float] = []
        self.fy: list[float] = []
        self.fs: list[float] = []
        self.fz: list[float] = []

    def focus(self, points: np.ndarray) -> None:
        """Keep ``points`` (N x 3) within the views' limits."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        self.fx.extend(points[:, 0])
        self.fy.extend(points[:, 1])
        self.fs.extend(self.track.along(points[:, :2]))
        self.fz.extend(points[:, 2])

    def both(self, points: np.ndarray, *args: Any, **kwargs: Any) -> None:
        """Plot ``points`` (N x 3) in both views; the label goes to the plan view only."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        self.ax_xy.plot(points[:, 0], points[:, 1], *args, **kwargs)
        kwargs.pop('label', None)
        self.ax_z.plot(self.track.along(points[:, :2]), points[:, 2], *args, **kwargs)

    def thin(self, paths: list[np.ndarray], colour: str) -> None:
        """Draw many thin paths (a course family) as one collection per view."""
        from matplotlib.collections import LineCollection
        if not paths:
            return
        self.ax_xy.add_collection(LineCollection([p[:, :2] for p in paths], colors=colour,
                                                 linewidths=0.6, alpha=0.35))
        side = [np.column_stack((self.track.along(p[:, :2]), p[:, 2])) for p in paths]
        self.ax_z.add_collection(LineCollection(side, colors=colour, linewidths=0.6,
                                                alpha=0.35))

    def limits(self) -> None:
        """Set both views' limits to what they must show."""
        _focus_limits(self.ax_z, self.fs, self.fz)
        _focus_limits(self.ax_xy, self.fx, self.fy)


def _draw_probability_panel(ax_p: Any, ax_log: Any, assessment: Any,
                            shown: Sequence[int], time_label: str) -> None:
    """Draw P(t) on both scales, a dashed line at each sighting (coloured where drawn)."""
    t_all = np.asarray(assessment.t, dtype=float)
    p_all = np.asarray(assessment.probability, dtype=float)
    updates = list(assessment.updates)
    peak = assessment.peak
    peaks = [float(np.max(p_all))] if len(p_all) else []
    if len(t_all):
        _draw_probability(ax_p, ax_log, t_all, p_all, 'P(t), weighted mean over the courses',
                          colour='k')
        right = peak.t > t_all[0] + 0.75 * (t_all[-1] - t_all[0])
        ax_p.annotate(f'peak P = {peak.probability:.3g}\nat t = {peak.t:.1f} s',
                      (peak.t, peak.probability), xytext=(-14 if right else 14, -12),
                      textcoords='offset points', fontsize=9, va='top',
                      ha='right' if right else 'left',
                      arrowprops={'arrowstyle': '-', 'lw': 0.6})
    for j, k in enumerate(shown):
        u = updates[k]
        colour = _UPDATE_COLOURS[j % len(_UPDATE_COLOURS)]
        for a in (ax_p, ax_log):
            a.axvline(u.sighting.t, color=colour, ls='--', lw=1.0,
                      label=_update_label(k, u) if a is ax_p else None)
    others = sorted(set(range(len(updates))) - set(shown))
    if others:
        # A rug along the time axis: full-height lines would hide P(t) behind them.
        times = [updates[k].sighting.t for k in others]
        for a in (ax_p, ax_log):
            a.vlines(times, 0.0, 0.04, transform=a.get_xaxis_transform(), colors=_OTHERS_COLOUR,
                     lw=0.8, label=(f'{len(others)} other sightings (courses not drawn)'
                                    if a is ax_p else None))
    _finish_probability_axes(ax_p, ax_log, t_all, peaks, time_label)
    if ax_p.get_legend_handles_labels()[0]:
        ax_p.legend(loc='best', fontsize=7.5, framealpha=0.9)
    if not updates:
        ax_p.text(0.5, 0.5, 'no sightings: nothing to assess', ha='center',
                  transform=ax_p.transAxes)


def _draw_aircraft_path(views: _Views, ca: np.ndarray, ca_ticks: np.ndarray) -> None:
    """Draw the CA's nominal path from liftoff to the horizon, with time marks."""
    track = views.track
    views.ax_xy.plot(ca[:, 0], ca[:, 1], '-', color=_CA_COLOUR, lw=2.2)
    views.ax_xy.plot(ca_ticks[:, 0], ca_ticks[:, 1], 'o', color=_CA_COLOUR, ms=3.5)
    views.ax_z.plot(track.along(ca[:, :2]), ca[:, 2], '-', color=_CA_COLOUR, lw=2.2)
    along = track.along(ca_ticks[:, :2])
    views.ax_z.plot(along, ca_ticks[:, 2], 'o', color=_CA_COLOUR, ms=3.5)
    for tk, p, s in zip(views.ticks, ca_ticks, along):
        views.ax_xy.annotate(f'{tk:g} s', p[:2], xytext=(7, -9), textcoords='offset points',
                             fontsize=7, color=_CA_COLOUR, annotation_clip=True)
        views.ax_z.annotate(f'{tk:g}', (float(s), p[2]), xytext=(5, -9),
                            textcoords='offset points', fontsize=6.5, color=_CA_COLOUR,
                            annotation_clip=True)


def _draw_update(views: _Views, scenario: Any, k: int, u: Any, colour: str) -> bool:
    """Draw one update's courses, target and sighting; return whether it was planned."""
    end = float(u.t[-1]) if len(u.t) else float(u.sighting.t)
    courses = _drone_courses(scenario, u, end)
    last = len(courses) - 1
    views.thin([c['main'] for m, c in enumerate(courses) if m not in (0, last)], colour)
    step = _time_mark_step(float(scenario.horizon))
    planned = False
    for m, c in enumerate(courses):
        if m not in (0, last):
            continue
        planned |= c['mode'] != GIVEN
        label = None
        if m == 0:
            label = (f'S{k + 1} known drone path, dots every {step:g} s'
                     if c['mode'] == GIVEN else f'S{k + 1} planned courses')
        views.both(c['main'], '-.' if (m == last and m > 0) else '-', color=colour, lw=1.8,
                   label=label)
        views.focus(c['main'])
        if c['rest'] is not None:
            views.both(c['rest'], ':', color=colour, lw=1.0)
        marks = views.ticks[(views.ticks > u.sighting.t) & (views.ticks <= c['end_t'])]
        if len(marks):
            views.both(c['at'](marks), 'o', color=colour, ms=2.5)
        if m == 0:
            views.both(c['ca_at'], 'X' if c['hit'] else 'D', color=colour, ms=9, mec='k',
                       mew=0.8, zorder=6, label=_target_label(k, c))
            views.focus(c['ca_at'])
            if not c['hit'] or c['miss'] > 0.5:
                views.both(np.vstack((c['drone_at'], c['ca_at'])), '-', color='0.25', lw=0.9)
                views.both(c['drone_at'], 'o', color=colour, ms=5, mec='k', zorder=6)
    s = u.sighting
    views.both(s.position, '*', color=colour, ms=14, mec='k', mew=0.7, zorder=7)
    views.focus(s.position)
    views.ax_xy.annotate(f'S{k + 1}', s.position[:2], xytext=(7, 5),
                         textcoords='offset points', fontsize=8, weight='bold', color=colour)
    return planned


def _draw_other_sightings(views: _Views, updates: Sequence[Any], others: Sequence[int]
                          ) -> list[Any]:
    """Mark the sightings whose courses are not drawn; return their legend entry."""
    from matplotlib.lines import Line2D
    if not others:
        return []
    points = np.array([updates[k].sighting.position for k in others], dtype=float)
    views.both(points, '*', ls='none', color=_OTHERS_COLOUR, ms=7, mec='0.3', mew=0.4,
               zorder=4)
    views.focus(points)
    return [Line2D([], [], ls='none', marker='*', ms=8, color=_OTHERS_COLOUR, mec='0.3',
                   label=f'{len(others)} other sightings: courses of '
                         f'{MAX_DRAWN_UPDATES} of {len(updates)} updates drawn (the latest '
                         'and the highest P while in force)')]


def _draw_zone(views: _Views, scenario: Any, peak: dict[str, Any]) -> list[Any]:
    """Draw the collision zone around the CA at the peak; return its legend entry."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Rectangle
    if peak.t is None or not peak.probability > 0:
        return []
    zone = scenario.collision_zone
    tp = peak.t
    cp = scenario.aircraft.flight_plan.position(tp)
    views.ax_xy.add_patch(Circle(cp[:2], zone.radius, fill=False, ec='k', ls='--', lw=0.9))
    views.ax_xy.plot(*cp[:2], '^', color='k', ms=6)
    sa = float(views.track.along(cp[:2])[0])
    views.ax_z.add_patch(Rectangle((sa - zone.radius, cp[2] - zone.height / 2),
                                   2 * zone.radius, zone.height, fill=False, ec='k', ls='--',
                                   lw=0.9))
    views.ax_z.plot(sa, cp[2], '^', color='k', ms=6)
    views.fx.extend([cp[0] - zone.radius, cp[0] + zone.radius])
    views.fy.extend([cp[1] - zone.radius, cp[1] + zone.radius])
    views.fs.extend([sa - zone.radius, sa + zone.radius])
    views.fz.extend([cp[2] - zone.height / 2, cp[2] + zone.height / 2])
    return [Line2D([], [], color='k', ls='--', lw=0.9, marker='^', ms=6,
                   label=f'CA and zone (r = {zone.radius:g} m, h = {zone.height:g} m) at the '
                         f'peak, t = {tp:.1f} s')]


def _course_handles(scenario: Any) -> list[Any]:
    from matplotlib.lines import Line2D
    return [Line2D([], [], color='0.3', lw=1.8, label='course L = 0'),
            Line2D([], [], color='0.3', lw=1.8, ls='-.', label='course L = r_min = '
                   f'{scenario.min_collision_radius:.1f} m'),
            Line2D([], [], color='0.3', lw=0.6, alpha=0.5,
                   label='courses of the family (weighted)'),
            Line2D([], [], color='0.3', lw=1.0, ls=':', label='course kept after')]


def assessment_figure(scenario: Any, assessment: Any, title: str | None = None) -> Any:
    """
    Return the figure of one assessment: P(t), plan view and side view of the encounter.

    Top: P(t) on linear and log scales, a dashed line at each sighting (update), the peak
    marked.  Bottom left: plan view (x, y) around the encounter: the CA's nominal path
    over the horizon with time marks (every 10 s, coarser on long horizons), the sightings
    (stars), the planned drone courses of every drawn update (:func:`drawn_updates`) up to
    their collision or closest-approach time (tolerance ``L = 0`` solid, ``L = r_min``
    dash-dot, the family's courses thin; dotted: the course kept afterwards, up to the next
    update), a known drone path over its stretch, the collision (X) or closest-approach
    (diamond, with the miss segment) points, and the collision zone (radius r) around the
    CA at the time of the peak.  Bottom right: side view, altitude against the distance
    along the CA's ground track, with the zone (2r x h) at the peak.
    """
    from matplotlib.lines import Line2D

    fig = _new_figure(12.0, 9.5)
    grid = fig.add_gridspec(2, 3, height_ratios=(1.0, 1.3))
    ax_p = fig.add_subplot(grid[0, :2])
    ax_log = fig.add_subplot(grid[0, 2])
    ax_xy = fig.add_subplot(grid[1, :2])
    ax_z = fig.add_subplot(grid[1, 2])
    plan = scenario.aircraft.flight_plan
    horizon = float(scenario.horizon)
    updates = list(assessment.updates)
    shown = drawn_updates(updates)
    peak = assessment.peak
    _draw_probability_panel(ax_p, ax_log, assessment, shown, time_axis_label(plan))

    ca = plan.position(np.linspace(0.0, horizon, 1200))
    step = _time_mark_step(horizon)
    ticks = np.arange(0.0, horizon + 1e-9, step)
    views = _Views(ax_xy, ax_z, _GroundTrack(ca[:, :2]), ticks)
    _draw_aircraft_path(views, ca, plan.position(ticks))
    handles = [Line2D([], [], color=_CA_COLOUR, lw=2.2, marker='o', ms=3.5,
                      label=f'CA nominal path, dots every {step:g} s')]
    planned = False
    for j, k in enumerate(shown):
        planned |= _draw_update(views, scenario, k, updates[k],
                                _UPDATE_COLOURS[j % len(_UPDATE_COLOURS)])
    others = _draw_other_sightings(views, updates,
                                   sorted(set(range(len(updates))) - set(shown)))
    if updates:
        handles.append(Line2D([], [], ls='none', marker='*', ms=11, mfc='w', mec='k',
                              label='sighting Sk (re-plans from there)'))
    if planned:
        handles += _course_handles(scenario)
    handles += _draw_zone(views, scenario, peak) + others

    ax_xy.set_xlabel('x (m)')
    ax_xy.set_ylabel('y (m)')
    ax_xy.set_title('plan view', fontsize=10)
    ax_xy.grid(True, alpha=0.3)
    handles += ax_xy.get_legend_handles_labels()[0]
    ax_z.set_xlabel('distance along the CA ground track (m)')
    ax_z.set_ylabel('altitude z (m)')
    ax_z.set_title(f'side view (CA marks: s since {plan.start_name})', fontsize=10)
    ax_z.grid(True, alpha=0.3)
    if title is None:
        title = 'drone-CA encounter'
        if peak.t is not None:
            title += f': peak P = {peak.probability:.3g} at t = {peak.t:.1f} s'
    fig.suptitle(title, fontsize=11)
    views.limits()
    # The legend of both views goes below them, where it hides nothing.
    columns = 3
    rows = -(-len(handles) // columns)
    fig.set_size_inches(12.0, 9.0 + 0.17 * rows)
    fig.legend(handles=handles, loc='lower center', ncol=columns, fontsize=7.5,
               frameon=False)
    fig.tight_layout(rect=(0.0, (0.17 * rows + 0.1) / (9.0 + 0.17 * rows), 1.0, 1.0))
    _equal_aspect(ax_xy)
    return fig


def plot_assessment(scenario: Any, assessment: Any, path: str | Path,
                    title: str | None = None) -> None:
    """
    Write the picture of one assessment (:func:`assessment_figure`) to ``path``.

    Its extension names the format (:data:`FORMATS`); ValueError for any other.
    """
    plot_format(path)
    _save(assessment_figure(scenario, assessment, title), path)
