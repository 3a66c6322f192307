"""
The restricted-area map: the peak collision probability of a drone sighted anywhere on a grid.

``risk_map(scenario, out)`` (what ``drone-risk map`` calls) assesses every cell, grid point
x altitude level, at each of the map's sighting times, in chunks on all local cores or a
Dask cluster, and writes NetCDF, GeoJSON (boundaries, cells, an ED-318 zone), a picture and
a summary.  Modules: ``cells`` (the chunks), ``compute`` (one chunk), ``execution`` (where
chunks run), ``chunk_store`` (kept chunks, resume), ``run`` (the API), ``result``, and the
outputs ``netcdf_out``, ``geojson_out``, ``boundary``, ``picture``, ``summary``, with
``geodesy`` (WGS84) and ``uk_zone`` (the UK zone for comparison).
"""

from .result import RiskMap
from .run import MapInterrupted, risk_map

__all__ = ['MapInterrupted', 'risk_map', 'RiskMap']
