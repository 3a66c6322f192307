"""
WGS84 fixes in the node's frame: the local east-north-up (ENU) frame at the ``origin``.

The parameter ``origin`` (latitude and longitude in degrees, altitude in m above the WGS84
ellipsoid) ties the node's frame to the earth: x east, y north, z up along the ellipsoid
normal at the origin, in metres. The conversion is pyproj's (PROJ): geodetic -> ECEF
(``+proj=cart``) -> topocentric at the origin (``+proj=topocentric``), and back. ENU is a
rotation and a shift of ECEF, so positions and distances are exact in it (to PROJ's
round-off, below a micrometre here); what a flat frame gets wrong far from the origin is
which way is *up*, quantified by :func:`plane_error` and bounded by ``input.max_origin_distance``.

Pure Python, no rclpy: the message fields come from :mod:`..ros.convert` as a
:class:`GeodeticFix`.
"""

from dataclasses import dataclass
import functools
import math
from typing import Any, NamedTuple, Optional, Sequence, Tuple

import numpy as np
import pyproj

from .input_guard import Refusal

#: Valid latitudes and longitudes (degrees) of the origin and of fixes.
LATITUDE_LIMIT = 90.0
LONGITUDE_LIMIT = 180.0
#: Largest |altitude| (m above the ellipsoid) of the origin.
ALTITUDE_LIMIT = 100_000.0
#: The default of ``input.max_origin_distance`` (m); see :func:`plane_error` for why.
DEFAULT_MAX_DISTANCE = 50_000.0
#: Bounds (m) of the WGS84 radii of curvature (meridian at the equator, prime vertical at
#: the poles): a ground distance d from the origin turns the local vertical by d / R for an
#: R between them.
RADIUS_RANGE = (6_335_439.0, 6_399_594.0)

#: (latitude, longitude, altitude) in degrees and m.
Wgs84 = Tuple[float, float, float]


class GeodeticFix(NamedTuple):
    """A fix in WGS84, as a NavSatFix gives it (see :func:`..ros.convert.navsatfix_fields`)."""

    track_id: str
    stamp_ns: int
    latitude: float                 # degrees
    longitude: float                # degrees
    altitude: float                 # m above the WGS84 ellipsoid
    covariance: Optional[np.ndarray]  # 3x3 ENU (m^2); None: unknown (the default applies)
    no_fix: str = ''                # why the sender says it has no fix ('': a fix)
    bad_covariance: str = ''        # why its covariance cannot be used ('': it can)


class PlaneError(NamedTuple):
    """What treating the ENU plane as flat costs at a ground distance from the origin."""

    tilt: float         # rad: angle between the local vertical there and the frame's z
    zone_shift: float   # m: the most a point of the collision zone moves by that tilt
    drop: float         # m: how far the ellipsoid there lies below the plane z = 0


def plane_error(distance: float, radius: float, height: float) -> PlaneError:
    """
    Return the error of the flat frame at ``distance`` (m) from the origin.

    The core's model is flat: the collision zone's axis (``radius``, ``height``), the
    drone's climb limits and the vertical diffusion are along z. At a ground distance d
    the true vertical is turned from z by d / R (R a radius of curvature, within
    RADIUS_RANGE; the larger tilt is given), so the zone's surface is off by up to its
    half-diagonal times that angle. The ellipsoid falls below the plane by about
    d^2 / (2R): ENU z is not height, which is why plans and fixes must both be converted
    from WGS84 with the same origin.
    """
    tilt = distance / RADIUS_RANGE[0]
    half_diagonal = math.hypot(radius, 0.5 * height)
    return PlaneError(tilt, 2.0 * half_diagonal * math.sin(0.5 * tilt),
                      distance * distance / (2.0 * RADIUS_RANGE[0]))


def check_origin(value: Optional[Sequence[float]]) -> Optional[str]:
    """Return why an ``origin`` parameter value is unusable, or None (None: unset, fine)."""
    if value is None:
        return None
    values = [float(v) for v in value]
    if len(values) != 3:
        return f'origin: 3 numbers (latitude, longitude, altitude), got {len(values)}'
    lat, lon, alt = values
    if not all(math.isfinite(v) for v in values):
        return f'origin: must be finite (got {values})'
    if abs(lat) > LATITUDE_LIMIT or abs(lon) > LONGITUDE_LIMIT or abs(alt) > ALTITUDE_LIMIT:
        return (f'origin: latitude within +-{LATITUDE_LIMIT:g} deg, longitude within '
                f'+-{LONGITUDE_LIMIT:g} deg, altitude within +-{ALTITUDE_LIMIT:g} m '
                f'(got {values})')
    return None


class LocalFrame:
    """The ENU frame at an origin, and the conversions to it and back (pyproj)."""

    def __init__(self, latitude: float, longitude: float, altitude: float) -> None:
        """Build the PROJ pipeline of the frame at the origin (degrees, m)."""
        self.origin: Wgs84 = (float(latitude), float(longitude), float(altitude))
        self._transformer = pyproj.Transformer.from_pipeline(
            '+proj=pipeline +step +proj=unitconvert +xy_in=deg +xy_out=rad '
            '+step +proj=cart +ellps=WGS84 '
            f'+step +proj=topocentric +ellps=WGS84 +lat_0={latitude!r} '
            f'+lon_0={longitude!r} +h_0={altitude!r}')

    def to_local(self, latitude: float, longitude: float, altitude: float) -> np.ndarray:
        """Return the ENU position (m) of a WGS84 point (degrees, m above the ellipsoid)."""
        e, n, u = self._transformer.transform(longitude, latitude, altitude)
        return np.array([e, n, u], dtype=float)

    def to_wgs84(self, position: Sequence[float]) -> Wgs84:
        """Return (latitude, longitude, altitude) of an ENU position."""
        lon, lat, alt = self.to_lon_lat_height(*(float(v) for v in position))
        return float(lat), float(lon), float(alt)

    def to_lon_lat_height(self, east: Any, north: Any, up: Any) -> Tuple[Any, Any, Any]:
        """Return longitude, latitude (deg) and height (m) of ENU points (arrays or floats)."""
        return self._transformer.transform(east, north, up, direction='INVERSE')


@functools.lru_cache(maxsize=8)
def local_frame(latitude: float, longitude: float, altitude: float) -> LocalFrame:
    """Return the frame at an origin (cached: a parameter check builds it again)."""
    return LocalFrame(latitude, longitude, altitude)


#: A fix as the node's other inputs give it: (frame_id, stamp_ns, track id, ENU position,
#: covariance or None).
FixFields = Tuple[str, int, str, np.ndarray, Optional[np.ndarray]]


@dataclass(frozen=True)
class GeodeticInput:
    """The node's geodetic settings: its frame, the origin's frame (or None), the distance."""

    frame_id: str
    frame: Optional[LocalFrame]
    max_distance: float         # m, horizontal, from the origin

    def to_wgs84(self, position: Sequence[float]) -> Optional[Wgs84]:
        """Return a position of the node's frame in WGS84, or None without an origin."""
        return None if self.frame is None else self.frame.to_wgs84(position)

    def fix(self, fix: GeodeticFix) -> Tuple[Optional[Refusal], FixFields]:
        """
        Convert a WGS84 fix to the node's frame; return (refusal or None, the fix's fields).

        Checked in this order: an origin is set (``no_origin``), the sender has a fix
        (``no_fix``), the numbers are finite (``non_finite``), latitude and longitude are
        in range (``absurd_coordinate``), the covariance type is usable
        (``bad_covariance``), and the fix lies within ``max_distance`` of the origin,
        horizontally (``too_far``). The common checks of every fix follow in the node.
        """
        refusal = self._check(fix)
        position = np.full(3, np.nan)
        if refusal is None:
            assert self.frame is not None
            position = self.frame.to_local(fix.latitude, fix.longitude, fix.altitude)
            distance = math.hypot(position[0], position[1])
            if not distance <= self.max_distance:
                refusal = Refusal('too_far', f'fix {distance:.0f} m from the origin, beyond '
                                             f'input.max_origin_distance {self.max_distance:g} m')
        return refusal, (self.frame_id, fix.stamp_ns, fix.track_id, position, fix.covariance)

    def _check(self, fix: GeodeticFix) -> Optional[Refusal]:
        if self.frame is None:
            return Refusal('no_origin', 'a WGS84 fix needs the origin of the frame: set the '
                                        'origin parameter (latitude, longitude, altitude)')
        if fix.no_fix:
            return Refusal('no_fix', fix.no_fix)
        where = [fix.latitude, fix.longitude, fix.altitude]
        if not all(math.isfinite(v) for v in where):
            return Refusal('non_finite', f'latitude, longitude or altitude has NaN or Inf: '
                                         f'{where}')
        if abs(fix.latitude) > LATITUDE_LIMIT or abs(fix.longitude) > LONGITUDE_LIMIT:
            return Refusal('absurd_coordinate', f'latitude {fix.latitude:g} or longitude '
                                                f'{fix.longitude:g} out of range')
        if fix.bad_covariance:
            return Refusal('bad_covariance', fix.bad_covariance)
        return None


def geodetic_input(frame_id: str, origin: Optional[Sequence[float]],
                   max_distance: float) -> GeodeticInput:
    """Build the settings of a checked origin (see :func:`check_origin`; None: unset)."""
    frame = None if origin is None else local_frame(*(float(v) for v in origin))
    return GeodeticInput(frame_id, frame, float(max_distance))
