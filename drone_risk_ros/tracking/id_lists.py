"""
Lists of track and aircraft ids in a diagnostic value: comma separated, exact both ways.

Ids may hold any character but U+FFFD (see track_table.check_id), commas too: in a list each
id has its ``%`` and ``,`` written as ``%25`` and ``%2C`` (as in a URL), so that
:func:`split_ids` gives back exactly the ids :func:`id_list` was given. An id without either
character reads as itself; an ``id@stamp`` item (:func:`stamped_list`) splits at its last
``@``, as a stamp has none.
"""

import re
from typing import Iterable, List, Tuple

from .stamps import stamp_text

_CODES = {'%': '%25', ',': '%2C'}
_CHARS = {code: char for char, code in _CODES.items()}
_ESCAPED = re.compile('[%,]')
_CODE = re.compile('%25|%2C')


def escape_id(text: str) -> str:
    """Return an id as it stands in a list."""
    return _ESCAPED.sub(lambda m: _CODES[m.group()], text)


def unescape_id(text: str) -> str:
    """Return the id a list item stands for (the inverse of :func:`escape_id`)."""
    return _CODE.sub(lambda m: _CHARS[m.group()], text)


def id_list(ids: Iterable[str]) -> str:
    """Return the comma list of ids."""
    return ','.join(escape_id(i) for i in ids)


def stamped_list(fixes: Iterable[Tuple[str, int]]) -> str:
    """Return the comma list of ``id@stamp`` items of (track id, stamp in ns) pairs."""
    return ','.join(f'{escape_id(i)}@{stamp_text(ns)}' for i, ns in fixes)


def split_ids(text: str) -> List[str]:
    """Return the ids of a comma list (:func:`id_list`, or items led by escaped ids)."""
    return [unescape_id(item) for item in text.split(',')] if text else []


def split_stamped(text: str) -> List[Tuple[str, str]]:
    """Return the (id, stamp text) of each item of a :func:`stamped_list`; no '@': id ''."""
    pairs = []
    for item in text.split(',') if text else []:
        escaped, _, stamp = item.rpartition('@')
        pairs.append((unescape_id(escaped), stamp))
    return pairs
