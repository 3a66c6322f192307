"""Stamps: integer nanoseconds, their seconds and their exact text."""

from drone_risk_ros.tracking import stamps
import pytest

NS = stamps.NS_PER_S


def test_time_since_liftoff_is_exact():
    liftoff = 1_767_225_600 * NS
    assert stamps.seconds_since(liftoff + 22_500_000_000, liftoff) == 22.5
    assert stamps.seconds_since(liftoff - 1_500_000_000, liftoff) == -1.5
    assert stamps.seconds_to_ns(1_767_225_600.0) == liftoff


@pytest.mark.parametrize('ns', [0, 1, 1_767_225_622_500_000_000, -1_500_000_000, -7])
def test_stamp_text_is_exact(ns):
    assert stamps.stamp_from_text(stamps.stamp_text(ns)) == ns
    assert stamps.stamp_text(-1_500_000_000) == '-1.500000000'
