"""
The scenario frame on the Earth: local east-north-up at the airport's reference point.

x east, y north, z up, the origin at ``airport.latitude``, ``longitude`` and ``elevation``
(m above the WGS84 ellipsoid); converted to WGS84 longitude, latitude and ellipsoidal
height with PROJ's ``cart`` and ``topocentric`` operations (pyproj), not geodesy of ours.
The frame's plane is tangent at the origin: 8 km out it lies 5 m above the ellipsoid.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...core import Airport


def _pipeline(airport: Airport) -> str:
    return ('+proj=pipeline +step +proj=topocentric +ellps=WGS84 '
            f'+lat_0={airport.latitude!r} +lon_0={airport.longitude!r} '
            f'+h_0={airport.elevation!r} +inv +step +proj=cart +ellps=WGS84 +inv '
            '+step +proj=unitconvert +xy_in=rad +xy_out=deg')


class LocalFrame:
    """Converts scenario-frame points (m) to WGS84 (deg, m), if the airport has a place."""

    def __init__(self, airport: Airport | None):
        self.airport = airport
        self._transformer: Any = None
        if airport is not None and airport.geodetic:
            import pyproj     # only a geodetic map needs it
            self._transformer = pyproj.Transformer.from_pipeline(_pipeline(airport))

    @property
    def geodetic(self) -> bool:
        """Return whether the outputs are also in WGS84."""
        return self._transformer is not None

    def describe(self) -> str:
        """Return one line on the frame, as the outputs state it."""
        if not self.geodetic:
            return ('local frame: x east, y north, z up (m) from the scenario origin; no '
                    'airport latitude/longitude given, so no WGS84 coordinates')
        a = self.airport
        return (f'local east-north-up frame (m) at latitude {a.latitude:g}, longitude '
                f'{a.longitude:g}, {a.elevation:g} m above the WGS84 ellipsoid; WGS84 '
                'coordinates by PROJ (cart + topocentric)')

    def to_wgs84(self, x: np.ndarray, y: np.ndarray, z: Any = 0.0
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return longitude, latitude (deg) and ellipsoidal height (m) of frame points."""
        if not self.geodetic:
            raise ValueError('the scenario gives no airport latitude and longitude')
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        z = np.broadcast_to(np.asarray(z, dtype=float), x.shape)
        lon, lat, h = self._transformer.transform(x.ravel(), y.ravel(), z.ravel())
        return (np.reshape(lon, x.shape), np.reshape(lat, x.shape), np.reshape(h, x.shape))

    def lonlat(self, points: np.ndarray) -> np.ndarray:
        """Return (n, 2) longitude, latitude of (n, 2) frame points; as is without a place."""
        points = np.asarray(points, dtype=float)
        if not self.geodetic:
            return points
        lon, lat, _ = self.to_wgs84(points[:, 0], points[:, 1])
        return np.column_stack((lon, lat))
