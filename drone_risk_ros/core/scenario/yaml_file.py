"""
Reading a scenario file that may come from anyone: everything it can cost is bounded.

:func:`read_scenario_file` reads at most MAX_FILE_BYTES (+ 1 to notice more, also from a
device or a pipe) and parses safe YAML with the limits of limits.py: nesting depth, the
number of values counted as often as aliases repeat them (which bounds alias and merge-key
bombs before they expand) and the length of number literals.  Duplicate keys are refused
(YAML would silently keep the last one), and so is a file without any content: a truncated
file must not quietly become the default scenario; ``{}`` asks for all the defaults.
Every problem is one ScenarioError naming the file and, where there is one, the line.
"""

from __future__ import annotations

from pathlib import Path
import re
from typing import Any

import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.error import MarkedYAMLError
from yaml.events import AliasEvent
from yaml.nodes import MappingNode, ScalarNode
from yaml.parser import Parser
from yaml.reader import Reader
from yaml.resolver import Resolver
from yaml.scanner import Scanner

from .checks import key_name, ScenarioError, shown
from .limits import MAX_DEPTH, MAX_FILE_BYTES, MAX_NUMBER_CHARS, MAX_YAML_VALUES

try:  # libyaml parses in C, in linear time; the pure-Python parser is the fallback
    from yaml.cyaml import CParser
except ImportError:  # pragma: no cover - PyYAML built without libyaml
    CParser = None

_PROBLEM_CHARS = 120    # the most of a YAML parser's message that ours repeats


_INT, _FLOAT = 'tag:yaml.org,2002:int', 'tag:yaml.org,2002:float'
_MERGE = 'tag:yaml.org,2002:merge'
# The scalars whose construction can fail on a bad value (int('abc'), a 5000-digit int):
# tried while composing, where the key is known, as what the message calls them.
_TRIED = {_INT: 'number', _FLOAT: 'number', 'tag:yaml.org,2002:bool': 'bool',
          'tag:yaml.org,2002:timestamp': 'timestamp'}
_KEY_CHARS = 100        # the most of a dotted key that a message shows


class _Refused(MarkedYAMLError):
    """A limit or rule of ours, raised from inside the parser with the key and position."""

    def __init__(self, key: str, problem: str, mark: Any):
        if len(key) > _KEY_CHARS:
            key = '...' + key[3 - _KEY_CHARS:]
        super().__init__(problem=f'{key}: {problem}' if key else problem, problem_mark=mark)


def _dotted(parts: list[Any]) -> str:
    """Join key parts (str: a key, int: a list index, None: none) as a dotted key."""
    out = ''
    for part in parts:
        if isinstance(part, int):
            out += f'[{part}]'
        elif part is not None:
            out += ('.' if out else '') + key_name(part)
    return out


class _BoundedComposer(Composer):
    """
    PyYAML's composer that counts what the document would expand to, and refuses early.

    Each value counts once, an alias as many values as its anchor holds, and the depth of
    an alias is its own plus its anchor's height: so neither nesting nor alias chains nor
    repeated aliases can build more than MAX_YAML_VALUES values or MAX_DEPTH levels.  It
    also keeps the dotted key of what it composes, for the messages.
    """

    def __init__(self) -> None:
        super().__init__()
        self._values = 0
        self._depth = 0
        self._deepest = [0]
        self._size: dict[str, int] = {}       # anchor -> values it holds
        self._height: dict[str, int] = {}     # anchor -> levels below it
        self._open: set[str] = set()          # anchors being composed
        self._path: list[Any] = []
        self.mapping_keys: dict[MappingNode, str] = {}

    def compose_node(self, parent: Any, index: Any) -> Any:
        # index: None for the document or a mapping's key, the key node for its value,
        # an int for a list item.
        self._path.append(index.value if isinstance(index, ScalarNode) else
                          '?' if index is not None and not isinstance(index, int) else index)
        try:
            event = self.peek_event()
            if isinstance(event, AliasEvent):
                return self._compose_alias(parent, index, event)
            return self._compose_new(parent, index, event)
        finally:
            self._path.pop()

    def _compose_new(self, parent: Any, index: Any, event: Any) -> Any:
        depth = self._depth + 1
        self._spend(1, depth, event.start_mark)
        before, anchor = self._values, event.anchor
        self._depth = depth
        self._deepest.append(depth)
        if anchor is not None:
            self._open.add(anchor)
        node = super().compose_node(parent, index)
        self._depth = depth - 1
        deepest = self._deepest.pop()
        self._deepest[-1] = max(self._deepest[-1], deepest)
        if anchor is not None:
            self._open.discard(anchor)
            self._size[anchor] = self._values - before + 1
            self._height[anchor] = deepest - depth
        if isinstance(node, MappingNode):
            self.mapping_keys[node] = _dotted(self._path)
        elif isinstance(node, ScalarNode) and node.tag in _TRIED:
            self._try_scalar(node)
        return node

    def _compose_alias(self, parent: Any, index: Any, event: Any) -> Any:
        if event.anchor in self._open:
            raise _Refused(_dotted(self._path), f'alias *{key_name(event.anchor)} refers to a '
                           'value that contains it', event.start_mark)
        node = super().compose_node(parent, index)      # refuses an undefined alias
        depth = self._depth + 1
        self._spend(self._size[event.anchor], depth + self._height[event.anchor],
                    event.start_mark)
        return node

    def _spend(self, values: int, depth: int, mark: Any) -> None:
        self._values += values
        if self._values > MAX_YAML_VALUES:
            raise _Refused(_dotted(self._path), f'more than {MAX_YAML_VALUES} values in the '
                           'file (an alias counts as often as it is used)', mark)
        self._deepest[-1] = max(self._deepest[-1], depth)
        if depth > MAX_DEPTH:
            raise _Refused(_dotted(self._path), f'nested deeper than {MAX_DEPTH} levels',
                           mark)

    def _try_scalar(self, node: ScalarNode) -> None:
        what = _TRIED[node.tag]
        if what == 'number' and len(node.value) > MAX_NUMBER_CHARS:
            raise _Refused(_dotted(self._path), f'a number of {len(node.value)} characters, '
                           f'above the limit of {MAX_NUMBER_CHARS}', node.start_mark)
        try:
            SafeConstructor.yaml_constructors[node.tag](self, node)
        except (ValueError, KeyError, AttributeError, TypeError, OverflowError):
            raise _Refused(_dotted(self._path), f'{shown(node.value)} is not a valid {what}',
                           node.start_mark) from None


class _Constructor(SafeConstructor):
    """The safe constructor, refusing duplicate keys."""

    def __init__(self) -> None:
        super().__init__()
        self._checked: set[int] = set()

    def flatten_mapping(self, node: MappingNode) -> None:
        # Runs before the merge keys (<<) are expanded in place; a key merged in and then
        # given explicitly is not a duplicate, it is how merge keys are used.
        if id(node) not in self._checked:
            self._checked.add(id(node))
            self._refuse_duplicates(node)
        super().flatten_mapping(node)

    def _refuse_duplicates(self, node: MappingNode) -> None:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            if not isinstance(key_node, ScalarNode) or key_node.tag == _MERGE:
                continue        # a collection as a key: the constructor refuses it
            key = self.construct_object(key_node)
            if key in seen:
                where, name = self.mapping_keys.get(node, ''), key_name(key)
                raise _Refused(f'{where}.{name}' if where else name, 'duplicate key (a key '
                               'may appear only once in a mapping)', key_node.start_mark)
            seen.add(key)


class _Resolver(Resolver):
    """
    PyYAML's resolver, reading floats the YAML 1.2 way.

    PyYAML follows YAML 1.1, where ``1e-3`` (no dot, no exponent sign) is a string.
    """


_Resolver.add_implicit_resolver(
    _FLOAT,
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                |[-+]?\.(?:inf|Inf|INF)
                |\.(?:nan|NaN|NAN))$""", re.X),
    list('-+0123456789.'))


class PythonLoader(Reader, Scanner, Parser, _BoundedComposer, _Constructor, _Resolver):
    """The bounded loader on PyYAML's pure-Python parser."""

    def __init__(self, stream: str):
        Reader.__init__(self, stream)
        Scanner.__init__(self)
        Parser.__init__(self)
        _BoundedComposer.__init__(self)
        _Constructor.__init__(self)
        _Resolver.__init__(self)


LOADERS: list[type] = [PythonLoader]

if CParser is not None:
    class LibyamlLoader(_BoundedComposer, CParser, _Constructor, _Resolver):
        """The bounded loader on libyaml's parser (our composer before CParser's own)."""

        def __init__(self, stream: str):
            CParser.__init__(self, stream)
            _BoundedComposer.__init__(self)
            _Constructor.__init__(self)
            _Resolver.__init__(self)

    LOADERS.insert(0, LibyamlLoader)


def parse_yaml(text: str, loader: type | None = None) -> Any:
    """Return the value of one YAML document; raise yaml.YAMLError (ours included)."""
    parser = (loader or LOADERS[0])(text)
    try:
        return parser.get_single_data()
    finally:
        parser.dispose()


def read_scenario_file(path: str | Path, loader: type | None = None) -> dict[str, Any]:
    """Read a scenario file into a plain dict (not yet checked); raise ScenarioError."""
    text = _read_text(Path(path))
    try:
        data = parse_yaml(text, loader)
    except yaml.YAMLError as exc:
        raise ScenarioError(f'{path}: {_yaml_problem(exc)}') from None
    if data is None:
        raise ScenarioError(f'{path}: holds no scenario (the file is empty, only comments or '
                            'null); write {} to ask for all the defaults')
    if not isinstance(data, dict):
        raise ScenarioError(f'{path}: the top level must be a mapping of keys')
    return data


def _read_text(path: Path) -> str:
    try:
        with path.open('rb') as stream:
            data = stream.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise ScenarioError(f'{path}: no such file') from None
    except OSError as exc:
        raise ScenarioError(f'{path}: cannot read ({exc.strerror or exc})') from None
    except ValueError:      # e.g. a NUL character in the name
        raise ScenarioError(f'{path}: cannot read (not a valid file name)') from None
    if len(data) > MAX_FILE_BYTES:
        raise ScenarioError(f'{path}: larger than the limit of {MAX_FILE_BYTES // 2 ** 20} '
                            'MiB for a scenario file')
    try:
        return data.decode('utf-8')
    except UnicodeDecodeError:
        raise ScenarioError(f'{path}: not UTF-8 text') from None


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """Describe a parser error in one bounded line, with its position."""
    if isinstance(exc, MarkedYAMLError):
        mark = exc.problem_mark or exc.context_mark
        where = f'line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        if isinstance(exc, _Refused):
            return f'{exc.problem} ({where})'
        what = ' '.join(': '.join(str(p) for p in (exc.context, exc.problem) if p).split())
        if len(what) > _PROBLEM_CHARS:
            what = what[:_PROBLEM_CHARS - 3] + '...'
        return f'not valid YAML at {where} ({what})' if where else f'not valid YAML ({what})'
    position = getattr(exc, 'position', None)     # yaml.reader.ReaderError
    character = getattr(exc, 'character', None)   # its code point
    if isinstance(position, int) and isinstance(character, int):
        return (f'not valid YAML: character #x{character:04x} (at character {position + 1}) '
                'is not allowed')
    return 'not valid YAML'
