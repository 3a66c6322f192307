"""
The map as NetCDF following the CF conventions (1.8), through xarray.

Dimensions (level, y, x) with their coordinates in the scenario frame (m); with an airport
place, 2-D auxiliary coordinates ``lat`` and ``lon`` (WGS84) of the grid points.  The
planning mode is a flag variable (``flag_values``, ``flag_meanings``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TYPE_CHECKING

import numpy as np

from .compute import MODES

if TYPE_CHECKING:
    from .result import RiskMap


def _coordinates(result: RiskMap) -> dict[str, Any]:
    grid = result.grid
    coords: dict[str, Any] = {
        'level': ('level', np.asarray(grid.levels), {
            'units': 'm', 'positive': 'up', 'axis': 'Z', 'standard_name': 'height',
            'long_name': 'drone altitude: z of the scenario frame'}),
        'y': ('y', grid.ys, {'units': 'm', 'axis': 'Y', 'standard_name':
                             'projection_y_coordinate', 'long_name': 'north of the origin'}),
        'x': ('x', grid.xs, {'units': 'm', 'axis': 'X', 'standard_name':
                             'projection_x_coordinate', 'long_name': 'east of the origin'}),
    }
    if result.frame.geodetic:
        x, y = np.meshgrid(grid.xs, grid.ys)
        lon, lat, _ = result.frame.to_wgs84(x, y)
        coords['lat'] = (('y', 'x'), lat, {'units': 'degrees_north',
                                           'standard_name': 'latitude'})
        coords['lon'] = (('y', 'x'), lon, {'units': 'degrees_east',
                                           'standard_name': 'longitude'})
    return coords


def dataset(result: RiskMap) -> Any:
    """Return the map as an xarray Dataset (CF-1.8)."""
    import xarray as xr
    cube = ('level', 'y', 'x')
    attrs = dict      # xarray writes each variable's CF 'coordinates' (lat lon) itself

    data = {
        'peak_probability': (cube, result.peak, attrs(
            units='1', long_name='peak collision probability of a drone sighted in the cell '
            '(worst over the sighting times)')),   # no valid_max: rounding may pass 1
        'peak_time': (cube, result.peak_time, attrs(
            units='s', long_name='time of the peak, since liftoff')),
        'planning_mode': (cube, result.mode, attrs(
            long_name='planning mode of the worst sighting',
            flag_values=np.arange(len(MODES), dtype=np.int8), flag_meanings=' '.join(MODES))),
        'worst_sighting_time': (cube, result.sighting_time, attrs(
            units='s', long_name='sighting time (since liftoff) of the worst peak')),
        'ceiling': (('y', 'x'), result.ceiling, attrs(
            units='m', long_name='highest level up to which the peak stays below the '
            'threshold at every level (0: not even the lowest)')),
    }
    grid = result.grid
    return xr.Dataset(data, coords=_coordinates(result), attrs={
        'Conventions': 'CF-1.8',
        'title': 'Restricted-area map: peak drone collision probability',
        'source': 'drone_risk_ros, drone-risk map',
        'frame': result.frame.describe(),
        'threshold': grid.threshold,
        'sighting_times_s': np.asarray(grid.sighting_times),
        'grid_step_m': grid.step,
    })


def write_netcdf(result: RiskMap, path: Path) -> None:
    """Write the map's Dataset to ``path`` (netCDF4)."""
    import netCDF4  # noqa: F401  xarray's engine here: missing, it fails before any work
    result.to_xarray().to_netcdf(path, engine='netcdf4')
