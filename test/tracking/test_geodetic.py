"""WGS84 fixes in the node's ENU frame: the conversion, its refusals, the flat frame's error."""

import math

from drone_risk_ros.tracking.geodetic import check_origin
from drone_risk_ros.tracking.geodetic import DEFAULT_MAX_DISTANCE
from drone_risk_ros.tracking.geodetic import geodetic_input
from drone_risk_ros.tracking.geodetic import GeodeticFix
from drone_risk_ros.tracking.geodetic import LocalFrame
from drone_risk_ros.tracking.geodetic import plane_error
from drone_risk_ros.tracking.geodetic import RADIUS_RANGE
from drone_risk_ros.tracking.input_guard import SIGHTING_REASONS
import numpy as np
import pytest

HEATHROW = (51.4700, -0.4543, 25.0)
ORIGINS = [HEATHROW, (0.0, 0.0, 0.0), (-33.9461, 151.1772, 21.0), (69.68, 18.92, 10.0)]
# WGS84, for the independent reference below (textbook closed form, not PROJ).
A = 6378137.0
F = 1 / 298.257223563
E2 = F * (2 - F)


def ecef(lat, lon, h):
    """Geodetic -> ECEF by the closed form (the test's own reference)."""
    phi, lam = math.radians(lat), math.radians(lon)
    n = A / math.sqrt(1 - E2 * math.sin(phi) ** 2)
    return np.array([(n + h) * math.cos(phi) * math.cos(lam),
                     (n + h) * math.cos(phi) * math.sin(lam),
                     (n * (1 - E2) + h) * math.sin(phi)])


def enu_reference(origin, point):
    """ECEF difference rotated into east, north, up at the origin."""
    phi, lam = math.radians(origin[0]), math.radians(origin[1])
    east = np.array([-math.sin(lam), math.cos(lam), 0.0])
    north = np.array([-math.sin(phi) * math.cos(lam), -math.sin(phi) * math.sin(lam),
                      math.cos(phi)])
    up = np.array([math.cos(phi) * math.cos(lam), math.cos(phi) * math.sin(lam),
                   math.sin(phi)])
    d = ecef(*point) - ecef(*origin)
    return np.array([east @ d, north @ d, up @ d])


@pytest.mark.parametrize('origin', ORIGINS)
def test_known_points_match_the_closed_form(origin):
    frame = LocalFrame(*origin)
    np.testing.assert_allclose(frame.to_local(*origin), 0.0, atol=1e-6)
    lat, lon, h = origin
    np.testing.assert_allclose(frame.to_local(lat, lon, h + 100.0), [0, 0, 100.0], atol=1e-6)
    for point in [(lat + 0.2, lon, h), (lat, lon + 0.3, h + 500.0),
                  (lat - 0.1, lon - 0.25, h + 1200.0)]:
        np.testing.assert_allclose(frame.to_local(*point), enu_reference(origin, point),
                                   rtol=0, atol=1e-6)


@pytest.mark.parametrize('origin', ORIGINS)
def test_round_trip(origin):
    frame = LocalFrame(*origin)
    rng = np.random.default_rng(21)
    for e, n, u in rng.uniform([-5e4, -5e4, -300], [5e4, 5e4, 3000], size=(50, 3)):
        where = frame.to_wgs84((e, n, u))
        np.testing.assert_allclose(frame.to_local(*where), (e, n, u), rtol=0, atol=1e-6)
        back = frame.to_wgs84(frame.to_local(*where))
        np.testing.assert_allclose(back[:2], where[:2], rtol=0, atol=1e-11)   # deg: < 1 um
        assert back[2] == pytest.approx(where[2], abs=1e-6)


def _local_vertical(frame, position):
    """Return the ellipsoid normal at a point of the frame, in the frame (by PROJ)."""
    lat, lon, h = frame.to_wgs84(position)
    up = frame.to_local(lat, lon, h + 1.0) - frame.to_local(lat, lon, h)
    return up / np.linalg.norm(up), (lat, lon, h)


@pytest.mark.parametrize('origin', ORIGINS)
@pytest.mark.parametrize('bearing', [0.0, 45.0, 90.0, 200.0])
def test_the_stated_error_of_the_flat_frame(origin, bearing):
    # At the default distance: the local vertical's tilt and the ellipsoid's drop below the
    # plane, measured with PROJ, lie within what plane_error states (from the radii of
    # curvature of WGS84), and the tilt is the stated one to 1 %.
    d = DEFAULT_MAX_DISTANCE
    frame = LocalFrame(*origin)
    a = math.radians(bearing)
    up, (lat, lon, _) = _local_vertical(frame, (d * math.sin(a), d * math.cos(a), 0.0))
    tilt = math.acos(up[2])
    stated = plane_error(d, 500.0, 300.0)
    assert d / RADIUS_RANGE[1] * (1 - 1e-4) <= tilt <= stated.tilt * (1 + 1e-4)
    assert tilt == pytest.approx(stated.tilt, rel=0.01)
    drop = -frame.to_local(lat, lon, origin[2])[2]
    assert d * d / (2 * RADIUS_RANGE[1]) * (1 - 1e-3) <= drop <= stated.drop * (1 + 1e-3)


def test_plane_error_at_the_default_distance():
    # The numbers docs/node.md gives for the defaults (r = 500 m, h = 300 m).
    e = plane_error(DEFAULT_MAX_DISTANCE, 500.0, 300.0)
    assert math.degrees(e.tilt) == pytest.approx(0.452, abs=5e-4)
    assert e.zone_shift == pytest.approx(4.12, abs=5e-3)
    assert e.drop == pytest.approx(197.3, abs=0.05)
    # The tilt turns a zone point by what the frame's rotation does to it.
    frame = LocalFrame(*HEATHROW)
    up, _ = _local_vertical(frame, (0.0, DEFAULT_MAX_DISTANCE, 0.0))
    rim = np.array([0.0, 500.0, 150.0])
    turned = rim[1] * np.array([0.0, up[2], -up[1]]) + rim[2] * up
    assert np.linalg.norm(turned - rim) <= e.zone_shift


def fix(lat, lon, alt, covariance=None, no_fix='', bad=''):
    return GeodeticFix('drone_1', 5, lat, lon, alt, covariance, no_fix, bad)


def test_a_fix_is_converted_with_its_fields():
    geo = geodetic_input('map', HEATHROW, DEFAULT_MAX_DISTANCE)
    cov = np.diag([4.0, 9.0, 1.0])
    refusal, (frame_id, stamp, track, position, covariance) = geo.fix(
        fix(51.48, -0.45, 125.0, cov))
    assert refusal is None and (frame_id, stamp, track) == ('map', 5, 'drone_1')
    np.testing.assert_allclose(position, enu_reference(HEATHROW, (51.48, -0.45, 125.0)),
                               atol=1e-6)
    assert covariance is cov


def test_refusal_distance():
    geo = geodetic_input('map', HEATHROW, DEFAULT_MAX_DISTANCE)
    frame = LocalFrame(*HEATHROW)
    inside = frame.to_wgs84((0.0, DEFAULT_MAX_DISTANCE - 1.0, 300.0))
    outside = frame.to_wgs84((0.0, DEFAULT_MAX_DISTANCE + 1.0, -300.0))
    assert geo.fix(fix(*inside))[0] is None
    refusal = geo.fix(fix(*outside))[0]
    assert refusal.reason == 'too_far' and '50001 m' in refusal.detail
    # Horizontal distance: height does not count.
    high = frame.to_wgs84((0.0, DEFAULT_MAX_DISTANCE - 1.0, 20_000.0))
    assert geo.fix(fix(*high))[0] is None


@pytest.mark.parametrize('bad, reason', [
    (fix(math.nan, -0.45, 100.0), 'non_finite'),
    (fix(51.48, math.inf, 100.0), 'non_finite'),
    (fix(51.48, -0.45, math.nan), 'non_finite'),
    (fix(91.0, -0.45, 100.0), 'absurd_coordinate'),
    (fix(51.48, -180.5, 100.0), 'absurd_coordinate'),
    (fix(51.48, -0.45, 100.0, no_fix='status STATUS_NO_FIX'), 'no_fix'),
    (fix(math.nan, math.nan, math.nan, no_fix='status STATUS_NO_FIX'), 'no_fix'),
    (fix(51.48, -0.45, 100.0, bad='position_covariance_type 7'), 'bad_covariance'),
])
def test_bad_fixes_are_refused_with_their_reason(bad, reason):
    refusal, fields = geodetic_input('map', HEATHROW, DEFAULT_MAX_DISTANCE).fix(bad)
    assert refusal.reason == reason and reason in SIGHTING_REASONS
    assert not np.isfinite(fields[3]).any()


def test_without_an_origin_every_fix_is_refused():
    geo = geodetic_input('map', None, DEFAULT_MAX_DISTANCE)
    refusal = geo.fix(fix(*HEATHROW))[0]
    assert refusal.reason == 'no_origin' and 'origin parameter' in refusal.detail
    assert geo.to_wgs84((1.0, 2.0, 3.0)) is None


@pytest.mark.parametrize('value, ok', [
    (None, True), ([51.47, -0.4543, 25.0], True), ([90.0, 180.0, -100.0], True),
    ([51.47, -0.4543], False), ([91.0, 0.0, 0.0], False), ([0.0, 181.0, 0.0], False),
    ([0.0, 0.0, 2e5], False), ([math.nan, 0.0, 0.0], False),
])
def test_check_origin(value, ok):
    reason = check_origin(value)
    assert (reason is None) == ok
    if not ok:
        assert reason.startswith('origin: ')
