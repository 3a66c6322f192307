"""
``drone-risk map`` and ``risk_map``: the restricted-area map.

Each cell against single-sighting ``assess``; far cells proved 0 and 0 in ``assess``; the
boundary polygons, CEILING, GeoJSON (RFC 7946, WGS84 checked with an independent geodesic),
NetCDF round trip; serial = local processes = a real Dask LocalCluster, bit for bit;
Ctrl-C and a kill keep completed chunks and ``--resume`` recomputes none; refused maps write
nothing.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from cli_harness import ahead, check_one_line_error, run_drone_risk, start_drone_risk
from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess, Assessor, out_of_reach, ScenarioError, Sighting
from drone_risk_ros.tools import cli
from drone_risk_ros.tools.risk_map import risk_map
from drone_risk_ros.tools.risk_map.boundary import cell_polygons
from drone_risk_ros.tools.risk_map.compute import MODES
import numpy as np
import pytest

# A small map near the departure: 9 x 9 points, 2 levels, 2 sighting times.
SMALL = {'x': [-1000.0, 3000.0], 'y': [-1000.0, 3000.0], 'step': 500.0,
         'levels': [15.0, 120.0], 'sighting_times': [-30.0, 0.0]}
# Gatwick's reference point, roughly: the frame's origin for the WGS84 outputs.
AIRPORT = {'latitude': 51.1481, 'longitude': -0.1903, 'elevation': 110.0}
FIELDS = ('peak', 'peak_time', 'mode', 'sighting_time')


def _scenario_file(tmp_path: Path, **sections) -> Path:
    path = tmp_path / 'scenario.yaml'
    path.write_text(json.dumps(sections), encoding='utf-8')     # JSON is YAML
    return path


@pytest.fixture(scope='module')
def small(tmp_path_factory):
    """Compute the small map with an airport place in this process, with its outputs."""
    folder = tmp_path_factory.mktemp('small')
    source = {'map': SMALL, 'airport': AIRPORT}
    result = risk_map(source, folder / 'out', workers=1, progress=False, uk_zone=True)
    return source, result, folder / 'out'


def _assess_peak(position, t):
    scenario = load_scenario({'drone': {'sightings': [{'t': t, 'position': list(position)}]}})
    assessment = assess(scenario)
    return assessment.peak, assessment.updates[0].mode, assessment


def test_random_cells_equal_single_sighting_assess(small):
    _, result, _ = small
    grid = result.grid
    rng = np.random.default_rng(18)
    for flat in rng.choice(grid.cells, 8, replace=False):
        k, j, i = np.unravel_index(flat, grid.shape)
        position = (grid.xs[i], grid.ys[j], grid.levels[k])
        peaks = [_assess_peak(position, t) for t in grid.sighting_times]
        worst = int(np.argmax([p.value for p, _, _ in peaks]))
        peak, mode, _ = peaks[worst]
        assert abs(result.peak[k, j, i] - peak.probability) <= 1e-12
        assert result.peak_time[k, j, i] == peak.t
        assert result.sighting_time[k, j, i] == grid.sighting_times[worst]
        assert MODES[result.mode[k, j, i]] == mode


def test_a_cell_equals_the_command_line_assess(small, tmp_path, capsys):
    _, result, _ = small
    k, j, i = 1, 4, 5
    position = [float(result.grid.xs[i]), float(result.grid.ys[j]), result.grid.levels[k]]
    path = _scenario_file(tmp_path, drone={'sightings': [{'t': 0.0, 'position': position}]})
    assert cli.main(['assess', str(path), '--json']) == 0
    peak = json.loads(capsys.readouterr().out)['peak']
    cell = risk_map({'map': dict(SMALL, sighting_times=[0.0])}, workers=1, progress=False)
    assert abs(cell.peak[k, j, i] - peak['probability']) <= 1e-12
    assert cell.peak_time[k, j, i] == peak['t']


def test_far_cells_are_proved_zero_and_are_zero_in_assess():
    scenario = load_scenario({})
    grid = scenario.map_grid
    x, y = np.meshgrid(grid.xs, grid.ys)
    cov = scenario.drone.sighting_covariance
    sightings = [Sighting(0.0, np.array([a, b, grid.levels[0]]), cov)
                 for a, b in zip(x.ravel(), y.ravel())]
    far = out_of_reach(scenario, Assessor(scenario).aircraft, sightings)
    assert 0.2 < far.mean() < 0.95          # the proof does prune, and not everything
    # The far cells nearest to the reached ones are the hardest for the proof.
    plan = scenario.aircraft.flight_plan.position(np.linspace(0, scenario.horizon, 200))
    distance = np.min(np.hypot(x.ravel()[:, None] - plan[None, :, 0],
                               y.ravel()[:, None] - plan[None, :, 1]), axis=1)
    nearest = np.flatnonzero(far)[np.argsort(distance[far])[:4]]
    rng = np.random.default_rng(7)
    for index in [*nearest, *rng.choice(np.flatnonzero(far), 3, replace=False)]:
        _, _, assessment = _assess_peak(sightings[index].position, 0.0)
        assert np.all(assessment.probability == 0.0), sightings[index].position
    # Seen a minute before liftoff the drone has more time: fewer are out of reach, and
    # those still are 0 in assess.
    early = [Sighting(-60.0, s.position, s.covariance) for s in sightings]
    far_early = out_of_reach(scenario, Assessor(scenario).aircraft, early)
    assert not np.any(far_early & ~far) and far_early.sum() < far.sum()
    for index in np.flatnonzero(far_early)[np.argsort(distance[far_early])[:3]]:
        _, _, assessment = _assess_peak(early[index].position, -60.0)
        assert np.all(assessment.probability == 0.0), early[index].position


def _inside(point, polygon):
    """Even-odd ray casting over all rings (an independent point-in-polygon)."""
    px, py = point
    inside = False
    for ring in polygon:
        for (x1, y1), (x2, y2) in zip(ring[:-1], ring[1:]):
            if (y1 > py) != (y2 > py) and px < x1 + (py - y1) * (x2 - x1) / (y2 - y1):
                inside = not inside
    return inside


def _signed_area(ring):
    ring = np.asarray(ring)
    return 0.5 * float(np.sum(ring[:-1, 0] * ring[1:, 1] - ring[1:, 0] * ring[:-1, 1]))


@pytest.mark.parametrize('seed', range(6))
def test_cell_polygons_hold_exactly_the_marked_cells(seed):
    rng = np.random.default_rng(seed)
    mask = rng.random((9, 11)) < (0.3 + 0.1 * seed)
    if seed == 0:
        mask = np.add.outer(np.arange(9), np.arange(11)) % 2 == 0     # diagonal pinches
    xs, ys = 100.0 * np.arange(11) - 300.0, 100.0 * np.arange(9) + 50.0
    polygons = cell_polygons(mask, xs, ys, 100.0)
    for j, yc in enumerate(ys):
        for i, xc in enumerate(xs):
            count = sum(_inside((xc, yc), p) for p in polygons)
            assert count == int(mask[j, i]), (i, j)
    for polygon in polygons:
        assert _signed_area(polygon[0]) > 0 and all(_signed_area(h) < 0 for h in polygon[1:])
    assert sum(sum(_signed_area(r) for r in p) for p in polygons) == pytest.approx(
        mask.sum() * 1e4)


def _geojson(folder, name):
    return json.loads((folder / f'{name}.geojson').read_text(encoding='utf-8'))


def _check_rfc7946_polygon(coordinates):
    assert coordinates, 'a polygon has at least its outer ring'
    for r, ring in enumerate(coordinates):
        assert len(ring) >= 4 and ring[0] == ring[-1]
        for lon, lat in ring:
            assert -180.0 <= lon <= 180.0 and -90.0 <= lat <= 90.0
        # Right-hand rule: outer counterclockwise, holes clockwise (in lon/lat).
        assert (_signed_area(ring) > 0) == (r == 0)


def test_boundary_geojson_contains_the_cells_above_the_threshold(small):
    _, result, folder = small
    data = _geojson(folder, 'boundary')
    assert data['type'] == 'FeatureCollection' and 'frame' not in data
    grid = result.grid
    x, y = np.meshgrid(grid.xs, grid.ys)
    lon, lat, _ = result.frame.to_wgs84(x, y)
    assert result.above.any() and not result.above.all()
    for k, feature in enumerate(data['features']):
        assert feature['properties']['level_m'] == grid.levels[k]
        polygons = feature['geometry']['coordinates'] if feature['geometry'] else []
        for polygon in polygons:
            _check_rfc7946_polygon(polygon)
        for j in range(len(grid.ys)):
            for i in range(len(grid.xs)):
                inside = any(_inside((lon[j, i], lat[j, i]), p) for p in polygons)
                assert inside == bool(result.above[k, j, i])


def test_wgs84_is_lon_lat_and_agrees_with_a_geodesic(small):
    pyproj = pytest.importorskip('pyproj')
    _, result, folder = small
    cells = _geojson(folder, 'cells')['features']
    geod = pyproj.Geod(ellps='WGS84')
    for feature in cells[::17]:
        p = feature['properties']
        azimuth, _, distance = geod.inv(AIRPORT['longitude'], AIRPORT['latitude'],
                                        p['LONGITUDE'], p['LATITUDE'])
        # East-north of the tangent plane at the origin's height, over the ellipsoid: the
        # geodesic below is shorter by R / (R + h) (curvature adds below a millimetre here).
        scale = 6371e3 / (6371e3 + AIRPORT['elevation'])
        assert distance == pytest.approx(scale * np.hypot(p['X'], p['Y']), abs=0.01)
        if distance > 0:
            expected = np.degrees(np.arctan2(p['X'], p['Y']))
            assert (azimuth - expected + 180.0) % 360.0 - 180.0 == pytest.approx(0, abs=1e-4)
        _check_rfc7946_polygon(feature['geometry']['coordinates'])


def test_ceiling_agrees_with_the_per_level_peaks(small):
    _, result, folder = small
    levels, threshold = result.grid.levels, result.threshold
    seen = set()
    for feature in _geojson(folder, 'cells')['features']:
        p = feature['properties']
        peaks = [p[f'PEAK_{z:g}M'] for z in levels]
        expected = 0.0
        for z, peak in zip(levels, peaks):
            if peak >= threshold:
                break
            expected = z
        assert p['CEILING'] == expected and p['UNIT'] == 'm'
        seen.add(expected)
    assert len(seen) >= 2           # the small map has both safe and unsafe points


def test_ed318_zone_layers_follow_the_ceiling(small):
    _, result, folder = small
    data = _geojson(folder, 'zone_ed318')
    (feature,) = data['features']
    props = feature['properties']
    assert len(props['identifier']) <= 7
    assert props['type'] in {'PROHIBITED', 'REQ_AUTHORIZATION'} and props['reason']
    layers = feature['geometry']['geometries']
    assert layers and feature['geometry']['type'] == 'GeometryCollection'
    for layer in layers:
        _check_rfc7946_polygon(layer['coordinates'])
        limits = layer['layer']
        assert limits['uom'] == 'm' and limits['lowerReference'] == 'AGL'
        assert limits['lower'] < limits['upper'] and limits['upper'] in result.grid.levels


def test_netcdf_round_trips_with_units_and_coordinates(small):
    xr = pytest.importorskip('xarray')
    _, result, folder = small
    with xr.open_dataset(folder / 'risk_map.nc') as ds:
        assert ds.attrs['Conventions'] == 'CF-1.8'
        np.testing.assert_array_equal(ds['peak_probability'].values, result.peak)
        np.testing.assert_array_equal(ds['ceiling'].values, result.ceiling)
        np.testing.assert_array_equal(ds['x'].values, result.grid.xs)
        np.testing.assert_array_equal(ds['level'].values, result.grid.levels)
        assert ds['x'].attrs['units'] == 'm' and ds['peak_time'].attrs['units'] == 's'
        assert ds['lat'].attrs['units'] == 'degrees_north' and ds['lon'].dims == ('y', 'x')
        assert {'lat', 'lon'} <= set(ds['peak_probability'].coords)
        assert ds['planning_mode'].attrs['flag_meanings'].split() == list(MODES)
    netcdf4 = pytest.importorskip('netCDF4')
    with netcdf4.Dataset(folder / 'risk_map.nc') as raw:      # the CF attribute as written
        assert set(raw['peak_probability'].coordinates.split()) == {'lat', 'lon'}


def test_picture_and_summary(small):
    _, result, folder = small
    assert (folder / 'risk_map.png').read_bytes().startswith(b'\x89PNG\r\n\x1a\n')
    summary = json.loads((folder / 'summary.json').read_text(encoding='utf-8'))
    assert summary['cells'] == result.grid.cells == 162
    area = result.grid.step ** 2 / 1e6
    for k, level in enumerate(summary['per_level']):
        assert level['area_km2'] == pytest.approx(result.above[k].sum() * area)
    assert 'latitude 51.1481' in (folder / 'summary.txt').read_text(encoding='utf-8')


BITS = {'map': dict(SMALL, x=[-500.0, 1500.0], step=1000.0, sighting_times=[0.0])}


@pytest.fixture(scope='module')
def serial_bits():
    return risk_map(BITS, workers=1, progress=False, chunk_cells=4)


def _same_bits(a, b):
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), name


def test_local_processes_give_the_serial_bits(serial_bits):
    parallel = risk_map(BITS, workers=2, progress=False, chunk_cells=4)
    assert parallel.executor == '2 local workers'
    _same_bits(serial_bits, parallel)


def test_a_dask_local_cluster_gives_the_serial_bits(serial_bits):
    distributed = pytest.importorskip('distributed')
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        client = distributed.Client(cluster)
        try:
            result = risk_map(BITS, scheduler=client, progress=False, chunk_cells=4)
        finally:
            client.close(timeout=30)
    assert result.executor == 'dask'
    _same_bits(serial_bits, result)


# --- interruption and resume -------------------------------------------------------------

SLOW = {'map': dict(SMALL, step=250.0, levels=[15.0], sighting_times=[0.0])}   # 289 cells


def _start(tmp_path, out):
    path = _scenario_file(tmp_path, **SLOW)
    return path, start_drone_risk(['map', str(path), '--out', str(out), '--workers', '1',
                                   '--chunk-cells', '8'], tmp_path)


def _wait_for_chunks(out, count, process, timeout=120.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if len(list((out / 'chunks').glob('chunk_*.npz'))) >= count:
            return
        assert process.poll() is None, process.communicate()
        time.sleep(0.02)
    raise AssertionError('no chunks appeared')


def _kept(out):
    return {p.name: p.stat().st_mtime_ns for p in (out / 'chunks').glob('chunk_*.npz')}


def test_ctrl_c_keeps_the_completed_chunks_and_says_how_far(tmp_path):
    out = tmp_path / 'out'
    _, process = _start(tmp_path, out)
    _wait_for_chunks(out, 3, process)
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    line, = stderr.strip().splitlines()
    assert line.startswith('drone-risk: error: stopped: ') and '--resume' in line
    done = int(line.split('stopped: ')[1].split()[0])
    assert done == len(_kept(out)) >= 3 and done < 37
    assert not (out / 'risk_map.nc').exists()


def test_resume_after_a_kill_recomputes_no_completed_chunk(tmp_path):
    out = tmp_path / 'out'
    path, process = _start(tmp_path, out)
    _wait_for_chunks(out, 2, process)
    process.kill()
    process.wait(timeout=60)
    kept = _kept(out)
    assert 2 <= len(kept) < 37
    result = risk_map(path, out, workers=1, resume=True, progress=False, chunk_cells=8)
    assert result.computed_cells == result.grid.cells - 8 * len(kept)
    after = _kept(out)
    assert len(after) == 37 and all(after[name] == kept[name] for name in kept)
    fresh = risk_map(SLOW, workers=1, progress=False, chunk_cells=8)
    _same_bits(fresh, result)


# --- refusals ------------------------------------------------------------------------------

REFUSED_MAPS = [
    ({'step': 0.5}, 'map.step'),
    ({'x': [100.0, -100.0]}, 'map.x[1]'),
    ({'levels': []}, 'map.levels'),
    ({'threshold': 1.5}, 'map.threshold'),
    ({'sighting_times': [80.0]}, 'map.sighting_times[0]'),
    ({'colour': 'red'}, 'map.colour'),
]


@pytest.mark.parametrize('section, key', REFUSED_MAPS)
def test_a_refused_map_writes_nothing(refused, section, key):
    out, proc = refused.result(key)
    check_one_line_error(proc.returncode, proc.stdout, proc.stderr, key)
    assert not out.exists()


def _map(where, section, key):
    """Run ``drone-risk map`` on the section in a directory of its own; return its --out."""
    cwd = where / key
    cwd.mkdir()
    path = _scenario_file(cwd, map=section)
    return cwd / 'out', run_drone_risk(['map', str(path), '--out', str(cwd / 'out')], cwd=cwd)


@pytest.fixture(scope='module')
def refused(request, tmp_path_factory):
    """Start the child of each selected refused map ahead of its test (cli_harness.Pool)."""
    where = tmp_path_factory.mktemp('refused')
    sections = {key: section for section, key in REFUSED_MAPS}
    pool = ahead(request, {test_a_refused_map_writes_nothing:
                           lambda key: _map(where, sections[key], key)}, 'key')
    yield pool
    pool.close()


@pytest.mark.parametrize('airport, key', [
    ({'latitude': 51.0, 'longitude': None}, 'airport.longitude'),
    ({'latitude': 95.0, 'longitude': 0.0}, 'airport.latitude'),
    ({'runway': [[0.0, 0.0], [0.0, 0.0]]}, 'airport.runway'),
])
def test_bad_airport_sections_are_refused(airport, key):
    with pytest.raises(ScenarioError, match=key.replace('.', r'\.')):
        load_scenario({'airport': airport})


def test_a_folder_with_a_map_is_not_overwritten_without_resume(small, tmp_path):
    source, _, folder = small
    before = _kept(folder)
    with pytest.raises(Exception, match='--resume'):
        risk_map(source, folder, workers=1, progress=False)
    assert _kept(folder) == before
    other = dict(source, map=dict(SMALL, step=1000.0))
    with pytest.raises(Exception, match='another map'):
        risk_map(other, folder, workers=1, resume=True, progress=False)


def test_the_command_line_writes_svg_and_json_and_shows_progress_when_asked(tmp_path, capsys):
    path = _scenario_file(tmp_path, **BITS)
    out = tmp_path / 'out'
    assert cli.main(['map', str(path), '--out', str(out), '--workers', '1', '--svg',
                     '--json']) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert summary['cells'] == 3 * 5 * 2 and summary['files']['picture'].endswith('.svg')
    assert (out / 'risk_map.svg').read_text(encoding='utf-8').lstrip().startswith('<?xml')
    assert captured.err == ''                  # not a terminal: no progress bar
    risk_map(BITS, workers=1, progress=True, chunk_cells=4)
    assert 'cell' in capsys.readouterr().err


def test_an_area_cut_by_the_grid_edge_is_flagged(small):
    _, result, folder = small
    text = (folder / 'summary.txt').read_text(encoding='utf-8')
    for k, stats in enumerate(result.level_stats()):
        above = result.above[k]
        edge = above[0].any() or above[-1].any() or above[:, 0].any() or above[:, -1].any()
        assert stats['reaches_grid_edge'] == edge
    assert ('lower bounds' in text) == any(s['reaches_grid_edge'] for s in result.level_stats())


UNGUARDED = """\
from drone_risk_ros.tools.risk_map import risk_map
result = risk_map({'map': %r}, workers=2, progress=False, chunk_cells=8)
print(result.executor, result.grid.cells)
"""


def test_a_script_without_a_main_guard_runs_on_local_workers(tmp_path):
    """The README's lines have no ``if __name__ == '__main__'``: workers must not rerun them."""
    script = tmp_path / 'unguarded.py'
    script.write_text(UNGUARDED % BITS['map'], encoding='utf-8')
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=300, env=dict(os.environ, MPLBACKEND='Agg'))
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.split() == ['2', 'local', 'workers', '30']
