"""
The map as GeoJSON (RFC 7946): threshold boundaries, cells with a CEILING, an ED-318 zone.

Coordinates are WGS84 longitude, latitude where the airport has a place; without one they
are the scenario frame's x, y in metres and the collection says so (a ``frame`` member):
such a file is GeoJSON in form only.  Polygons are the grid cells' union
(:mod:`.boundary`): outer rings counterclockwise, holes clockwise.
"""

from __future__ import annotations

from datetime import datetime, timezone
from typing import Any, TYPE_CHECKING

import numpy as np

from .boundary import cell_polygons

if TYPE_CHECKING:
    from .result import RiskMap

ZONE_IDENTIFIER = 'DRMAP'         # ED-318: at most 7 characters


def _ring(result: RiskMap, ring: np.ndarray) -> list[list[float]]:
    return result.frame.lonlat(ring).tolist()


def _polygons(result: RiskMap, mask: np.ndarray) -> list[list[list[list[float]]]]:
    grid = result.grid
    return [[_ring(result, r) for r in polygon]
            for polygon in cell_polygons(mask, grid.xs, grid.ys, grid.step)]


def _collection(result: RiskMap, features: list[dict[str, Any]], **extra: Any
                ) -> dict[str, Any]:
    out: dict[str, Any] = {'type': 'FeatureCollection', **extra, 'features': features}
    if not result.frame.geodetic:
        out['frame'] = result.frame.describe()
    return out


def boundaries(result: RiskMap) -> dict[str, Any]:
    """Return the threshold's boundary at each level, as (Multi)Polygon features."""
    features = []
    for k, stats in enumerate(result.level_stats()):
        polygons = _polygons(result, result.above[k])
        geometry = ({'type': 'MultiPolygon', 'coordinates': polygons} if polygons else None)
        features.append({'type': 'Feature', 'geometry': geometry, 'properties': {
            **stats, 'threshold': result.threshold}})
    return _collection(result, features)


def cells(result: RiskMap) -> dict[str, Any]:
    """Return every grid point's square with its per-level peaks and CEILING (m)."""
    grid = result.grid
    half = 0.5 * grid.step
    ceiling = result.ceiling
    cx, cy = np.meshgrid(np.append(grid.xs - half, grid.xs[-1] + half),
                         np.append(grid.ys - half, grid.ys[-1] + half))
    corners = result.frame.lonlat(np.column_stack((cx.ravel(), cy.ravel())))
    corners = corners.reshape(cx.shape + (2,)).tolist()       # (ny + 1, nx + 1, 2)
    x, y = np.meshgrid(grid.xs, grid.ys)
    centres = result.frame.lonlat(np.column_stack((x.ravel(), y.ravel())))
    centres = centres.reshape(x.shape + (2,)).tolist()
    peaks = result.peak.tolist()
    names = [f'PEAK_{level:g}M' for level in grid.levels]
    features = []
    for j, yj in enumerate(grid.ys.tolist()):
        for i, xi in enumerate(grid.xs.tolist()):
            props = {'CEILING': float(ceiling[j, i]), 'UNIT': 'm', 'X': xi, 'Y': yj,
                     'LONGITUDE': centres[j][i][0], 'LATITUDE': centres[j][i][1]}
            props.update({name: peaks[k][j][i] for k, name in enumerate(names)})
            ring = [corners[j][i], corners[j][i + 1], corners[j + 1][i + 1],
                    corners[j + 1][i], corners[j][i]]
            features.append({'type': 'Feature', 'properties': props,
                             'geometry': {'type': 'Polygon', 'coordinates': [ring]}})
    return _collection(result, features)


def ed318_zone(result: RiskMap) -> dict[str, Any]:
    """
    Return the restricted volume as one ED-318 UAS geographical zone.

    Layer k spans from the level below (the ground for the lowest) to level k, over the
    cells whose ceiling is below level k; above the highest level the map says nothing.
    """
    grid = result.grid
    layers = []
    ceiling = result.ceiling
    for k, level in enumerate(grid.levels):
        lower = 0.0 if k == 0 else grid.levels[k - 1]
        for polygon in _polygons(result, ceiling < level):
            layers.append({'type': 'Polygon', 'coordinates': polygon, 'layer': {
                'upper': level, 'upperReference': 'AGL', 'lower': lower,
                'lowerReference': 'AGL', 'uom': 'm'}})
    text = (f'A drone here could reach a collision probability of {result.threshold:g} or '
            'more with the departing aircraft')
    feature = {'type': 'Feature',
               'geometry': {'type': 'GeometryCollection', 'geometries': layers},
               'properties': {
                   'identifier': ZONE_IDENTIFIER,
                   'name': [{'text': 'Drone collision-risk area', 'lang': 'en-GB'}],
                   'type': 'REQ_AUTHORIZATION', 'variant': 'COMMON',
                   'reason': ['AIR_TRAFFIC'],
                   'otherReasonInfo': [{'text': text, 'lang': 'en-GB'}],
                   'message': [{'text': text, 'lang': 'en-GB'}],
                   'dataSource': {'creationDateTime': datetime.now(timezone.utc).strftime(
                       '%Y-%m-%dT%H:%M:%SZ'), 'author': 'drone-risk map'}}}
    return _collection(result, [feature], title='drone-risk map: UAS geographical zone '
                       '(EUROCAE ED-318)')
