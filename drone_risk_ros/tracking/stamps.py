"""
Stamps and time: integer nanoseconds, as ROS stamps are, and their conversions.

The one home of the node's time arithmetic: a fix's time since liftoff is computed exactly as
``(stamp_ns - liftoff_ns) / NS_PER_S``, the same float as a scenario file's ``t``. The ROS
message types (builtin_interfaces/Time, Duration) are converted in :mod:`..ros.convert`.
"""

NS_PER_S = 1_000_000_000


def seconds(ns: int) -> float:
    """Nanoseconds to seconds."""
    return ns / NS_PER_S


def seconds_to_ns(value: float) -> int:
    """Seconds (float, e.g. a parameter) -> integer nanoseconds, rounded to the nearest ns."""
    return int(round(value * NS_PER_S))


def seconds_since(stamp_ns: int, origin_ns: int) -> float:
    """Seconds from ``origin_ns`` to ``stamp_ns`` (e.g. time since liftoff)."""
    return (stamp_ns - origin_ns) / NS_PER_S


def stamp_text(ns: int) -> str:
    """Nanoseconds as exact decimal seconds, e.g. ``1767225622.500000000`` (for key-values)."""
    sign = '-' if ns < 0 else ''
    sec, nanosec = divmod(abs(int(ns)), NS_PER_S)
    return f'{sign}{sec}.{nanosec:09d}'


def stamp_from_text(text: str) -> int:
    """Inverse of :func:`stamp_text`."""
    sign = -1 if text.startswith('-') else 1
    sec, _, frac = text.lstrip('-').partition('.')
    return sign * (int(sec) * NS_PER_S + int((frac + '000000000')[:9]))
