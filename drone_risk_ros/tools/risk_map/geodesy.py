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


class LocalFrame:
    """Converts scenario-frame points (m) to WGS84 (deg, m), if the airport has a place."""

    def __init__(self, airport: Airport | None):
        self.airport = airport
        self._frame: Any = None
        if airport is not None and airport.geodetic:
            # The node's ENU frame of WGS84 fixes, at the airport (pyproj: only then needed).
            from ...tracking.geodetic import local_frame
            self._frame = local_frame(airport.latitude, airport.longitude, airport.elevation)

    @property
    def geodetic(self) -> bool:
        """Return whether the outputs are also in WGS84."""
        return self._frame is not None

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
        lon, lat, h = self._frame.to_lon_lat_height(x.ravel(), y.ravel(), z.ravel())
        return (np.reshape(lon, x.shape), np.reshape(lat, x.shape), np.reshape(h, x.shape))

    def lonlat(self, points: np.ndarray) -> np.ndarray:
        """Return (n, 2) longitude, latitude of (n, 2) frame points; as is without a place."""
        points = np.asarray(points, dtype=float)
        if not self.geodetic:
            return points
        lon, lat, _ = self.to_wgs84(points[:, 0], points[:, 1])
        return np.column_stack((lon, lat))
