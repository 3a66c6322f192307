"""
Work limits: the output grid's sample count, and assessments refused before computing.

The grid is the multiples of time_step since liftoff from the first one at or after the
start to the horizon (included within 1e-9 of a step).  One update may have at most
MAX_SAMPLES output samples and MAX_COURSE_SAMPLES airborne samples x courses; the updates of
all sightings together at most the MAX_TOTAL_* limits.
"""

from __future__ import annotations

import math
from pathlib import Path
import tracemalloc

from cli_harness import check_one_line_error
from drone_risk_ros import load_scenario
from drone_risk_ros.core import (assess, check_work, MAX_COURSE_SAMPLES, MAX_SAMPLES,
                                 MAX_TOTAL_COURSES, MAX_TRAJECTORIES, sample_count,
                                 ScenarioError)
from drone_risk_ros.core.series.tolerance_quadrature import TOGETHER
from drone_risk_ros.tools import cli
from hypothesis import given, strategies as st
import pytest

SIGHTING = {'t': 0.0, 'position': [1800.0, 1500.0, 500.0]}


@given(first=st.integers(-10 ** 6, 10 ** 6), span=st.integers(0, 10 ** 6),
       start_offset=st.sampled_from([0.0, 0.01, 0.5, 0.99]),
       end_offset=st.sampled_from([0.0, 0.01, 0.5, 0.99]),
       time_step=st.sampled_from([1e-3, 0.1, 0.25, 1.0, 7.0]))
def test_sample_count_counts_the_multiples_of_the_step(first, span, start_offset, end_offset,
                                                       time_step):
    # start in [first, first + 1) steps, horizon in [first + span, first + span + 1) steps:
    # the multiples in between are first (if start is on it) + 1 ... first + span.
    start = (first + start_offset) * time_step
    horizon = (first + span + end_offset) * time_step
    expected = span + (1 if start_offset == 0.0 else 0)
    assert sample_count(start, time_step, horizon) == expected


@pytest.mark.parametrize(('start', 'time_step', 'horizon', 'count'), [
    (0.0, 0.1, 69.9, 700),                  # the default scenario
    (22.5, 0.1, 69.9, 475),                 # a later sighting: 22.5, 22.6, ..., 69.9
    (-0.05, 0.1, 1.0, 11),                  # before liftoff: the grid starts at t = 0
    (69.95, 0.1, 70.0, 1),
    (0.0, 0.1, 70.0 - 1e-12, 701),          # within 1e-9 of a step: the horizon is on it
    (0.0, 0.1, 70.0 - 1e-9, 700),
    (5.0, 1.0, 4.5, 0),
])
def test_sample_count_at_the_edges(start, time_step, horizon, count):
    assert sample_count(start, time_step, horizon) == count


def test_sample_count_of_a_tiny_step_is_huge_not_an_error():
    assert sample_count(0.0, 5e-324, 1e5) == math.inf
    assert sample_count(-1e5, 1e-300, 1e5) > 1e300


def test_the_default_horizon_with_the_paper_method_at_4097_courses_passes():
    scenario = load_scenario({'planning': {'method': 'paper',
                                           'max_trajectories': MAX_TRAJECTORIES}})
    check_work(scenario, scenario.drone.sightings[0].t)
    assert 700 * MAX_TRAJECTORIES <= MAX_COURSE_SAMPLES


def _at_4097(horizon: float) -> dict:
    return {'horizon': horizon, 'planning': {'max_trajectories': MAX_TRAJECTORIES}}


def test_course_samples_at_the_limit_pass_and_one_sample_more_is_refused():
    assert math.floor(MAX_COURSE_SAMPLES / MAX_TRAJECTORIES) == 976
    load_scenario(_at_4097(97.5))           # 976 samples x 4097 courses
    with pytest.raises(ScenarioError) as info:
        load_scenario(_at_4097(97.6))       # 977 samples
    assert str(info.value) == (
        'time_step: 977 output samples from t = 0 s to the horizon (97.6 s) x up to 4097 '
        'courses (planning.max_trajectories) = 4002769 course-samples, above the limit of '
        '4e+06: raise time_step, shorten the horizon or lower planning.max_trajectories')


def test_a_long_horizon_is_refused_with_the_work_estimate():
    with pytest.raises(ScenarioError) as info:
        load_scenario({'horizon': 99999.9})
    assert str(info.value) == (
        'time_step: 1000000 output samples from t = 0 s to the horizon (99999.9 s) x up to 256 '
        'courses (planning.max_trajectories) = 256000000 course-samples, above the limit of '
        '4e+06: raise time_step, shorten the horizon or lower planning.max_trajectories')


def test_output_samples_at_the_limit_pass_and_one_more_is_refused():
    within = {'time_step': 1e-4, 'horizon': 99.9999, 'planning': {'max_trajectories': 4}}
    load_scenario(within)                   # 1e6 samples x 4 courses
    with pytest.raises(ScenarioError, match=r'^time_step: 1000001 output samples from t = 0 s '
                                            r'.* above the limit of 1e\+06'):
        load_scenario(dict(within, horizon=100.0))
    assert MAX_SAMPLES == 1_000_000


def test_samples_before_liftoff_cost_no_courses():
    # 500700 output samples, of which the 700 airborne ones are evaluated for each course.
    early = {'drone': {'sightings': [dict(SIGHTING, t=-50000.0)]}}
    assert load_scenario(early).drone.sightings[0].t == -50000.0


def test_a_known_trajectory_counts_one_course():
    long = {'horizon': 10000.0, 'planning': {'max_trajectories': MAX_TRAJECTORIES}}
    with pytest.raises(ScenarioError, match='planning.max_trajectories'):
        load_scenario(long)
    known = dict(long, drone={'trajectory': [{'t': 0.0, 'velocity': [-10.0, -5.0, -2.0]}]})
    assert load_scenario(known).drone.trajectory is not None


def test_the_node_checks_each_fix_of_a_scenario_without_sightings():
    scenario = load_scenario({'drone': {'sightings': []}})    # checked from liftoff
    check_work(scenario, -1000.0)
    with pytest.raises(ScenarioError, match=r'^time_step: 1000700 output samples from '
                                            r't = -100000 s'):
        check_work(scenario, -1e5)


def _late_sightings(count: int, courses: int) -> dict:
    """``count`` sightings in the last second, each evaluated over a few samples."""
    return {'planning': {'max_trajectories': courses},
            'drone': {'sightings': [dict(SIGHTING, t=69.0 + i * 0.8 / count)
                                    for i in range(count)]}}


def test_the_courses_of_all_sightings_together_are_bounded():
    courses = 100
    count = MAX_TOTAL_COURSES // courses
    assert len(load_scenario(_late_sightings(count, courses)).drone.sightings) == count
    with pytest.raises(ScenarioError, match=r'^drone\.sightings: 1001 sightings, .* 100100 '
                                            r'courses \(up to 100 each'):
        load_scenario(_late_sightings(count + 1, courses))


def test_many_full_updates_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    path = tmp_path / 'replay.yaml'
    path.write_text('planning: {max_trajectories: 100}\ndrone:\n  sightings:\n' + ''.join(
        f'    - {{t: {i}.0, position: [1800.0, 1500.0, 500.0]}}\n' for i in range(60)),
        encoding='utf-8')
    # Sixty updates, 24300 samples in all: x 100 courses accepted, x 2000 (4.9e7) not.
    assert len(load_scenario(path).drone.sightings) == 60
    path.write_text(path.read_text().replace('max_trajectories: 100', 'max_trajectories: 2000'))
    status = cli.main(['assess', str(path)])
    out, err = capsys.readouterr()
    line = check_one_line_error(status, out, err, 'drone.sightings: 60 sightings')
    assert 'course-samples in all, above the limit of 4e+07' in line


def _early_sightings(count: int) -> dict:
    """``count`` sightings from t = -100 to 0 s, 1 s steps, 10 courses (issue 20, item 7)."""
    return {'time_step': 1.0, 'planning': {'max_trajectories': 10},
            'drone': {'sightings': [
                {'t': -100.0 + 100.0 * i / (count - 1), 'position': [1800.0, 1500.0, 500.0]}
                for i in range(count)]}}


def _peak_bytes(count: int) -> int:
    """Return the peak of the memory Python allocates while assessing the sightings."""
    scenario = load_scenario(_early_sightings(count))
    tracemalloc.start()
    try:
        assess(scenario)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_many_sightings_cost_only_their_results_in_memory():
    """
    What each sighting holds while its courses are integrated is held for a few at a time.

    Its results (series of at most 171 samples, 10 courses) take some 6 KB; the state of an
    integration (the planner's passage grids: some 300 KB) must not be held for all at once.
    """
    few, many = 2 * TOGETHER, 6 * TOGETHER
    # Untraced first: loading (or compiling) the kernels allocates too, once per process,
    # and only in whichever measurement comes first when the module runs alone.
    assess(load_scenario(_early_sightings(many)))
    per_sighting = (_peak_bytes(many) - _peak_bytes(few)) / (many - few)
    assert per_sighting < 20_000
