"""The recorded bags of test/data and their generator, for the tests that read them."""

import importlib.util
from pathlib import Path
from types import ModuleType
from typing import Any, List, Tuple

from optional_deps import OPTIONAL_MODULES
import pytest

DATA = Path(__file__).resolve().parent / 'data'


def load_make_bags() -> ModuleType:
    """Return test/data/make_bags.py as a module (skip where rosbags, which it needs, is not)."""
    pytest.importorskip('rosbags', reason=OPTIONAL_MODULES['rosbags'])
    spec = importlib.util.spec_from_file_location('make_bags', DATA / 'make_bags.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def bag_messages(bag: Path) -> List[Tuple[str, int, Any]]:
    """Return every message of a bag as (topic, log time, deserialized message)."""
    from drone_risk_ros.tools.replay import message_class
    from drone_risk_ros.tools.replay import open_bag
    from rclpy.serialization import deserialize_message
    reader = open_bag(bag)
    try:
        return [(c.topic, t, deserialize_message(bytes(d), message_class(c.msgtype)))
                for c, t, d in reader.messages()]
    finally:
        reader.close()
