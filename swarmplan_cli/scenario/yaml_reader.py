"""A scenario file to YAML data, with limits against hostile input.

:func:`_read_text` reads a file as UTF-8 text of at most :data:`MAX_FILE_BYTES`; :func:`_yaml_data`
parses one YAML document with a safe loader that counts nodes as it composes them (aliases
expanded), refuses duplicate keys and aliases to a value that contains them, and reads YAML 1.2
floats. Every problem becomes a :class:`ScenarioError` naming the line and column where there is
one. :func:`_yaml_document` also gives the composed nodes, from which :func:`_line_of` finds the
line of a key path, for the problems found after the schema.
"""

from __future__ import annotations

import re
import stat
from pathlib import Path
from typing import Any

import yaml

from .errors import ScenarioError
from .limits import _LIMIT_TEXT, MAX_ALIAS_NODES, MAX_FILE_BYTES, MAX_NODES

_BaseLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
# the Python composer first, so that it counts nodes; libyaml still parses (SafeLoader has it already):
# see docs/design/scenario.md, 'Counting composer'
_BASES = (_BaseLoader,) if issubclass(_BaseLoader, yaml.composer.Composer) else (yaml.composer.Composer, _BaseLoader)


class _Loader(*_BASES):
    """Safe loader (libyaml's parser when available) with a composer that keeps count.

    The composer counts every node it builds and, for each alias use, the
    size of the value the alias stands for, so the size of the fully expanded
    document is known while composing. It stops as soon as aliases add more
    than :data:`MAX_ALIAS_NODES` nodes or the document exceeds
    :data:`MAX_NODES` nodes: a "billion laughs" file fails after composing a
    few hundred nodes. It also refuses aliases to a value that contains them
    and duplicate keys in a mapping.

    It also reads YAML 1.2 floats such as ``1e3`` and ``1.5e-3`` as numbers:
    PyYAML follows YAML 1.1, where an exponent without a dot or sign makes
    text, while editors (YAML 1.2) show them as numbers.
    """

    def __init__(self, stream: str):
        _BaseLoader.__init__(self, stream)
        yaml.composer.Composer.__init__(self)
        self._nodes = 0
        self._alias_nodes = 0
        self._sizes: dict[int, int] = {}

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            target = self.anchors.get(event.anchor)
            if target is not None:
                size = self._sizes.get(id(target))
                if size is None:
                    raise yaml.composer.ComposerError(
                        None, None, "an alias refers to a value that contains it", event.start_mark
                    )
                self._alias_nodes += size
                self._count(size, event.start_mark)
            return super().compose_node(parent, index)
        before = self._nodes
        self._count(1, event.start_mark)
        node = super().compose_node(parent, index)
        if event.anchor is not None:
            self._sizes[id(node)] = self._nodes - before
        if isinstance(node, yaml.MappingNode):
            _no_duplicate_keys(node)
        return node

    def _count(self, added: int, mark) -> None:
        self._nodes += added
        if self._alias_nodes > MAX_ALIAS_NODES:
            raise yaml.composer.ComposerError(
                None, None, f"aliases expand past {MAX_ALIAS_NODES} nodes; refusing to expand them", mark
            )
        if self._nodes > MAX_NODES:
            raise yaml.composer.ComposerError(
                None, None, f"more than {MAX_NODES} values in one file; this is the supported limit", mark
            )


def _no_duplicate_keys(node: yaml.MappingNode) -> None:
    seen: dict[tuple[str, str], yaml.Node] = {}
    for key, _ in node.value:
        if isinstance(key, yaml.ScalarNode):
            first = seen.setdefault((key.tag, key.value), key)
            if first is not key:
                raise yaml.composer.ComposerError(
                    None, None, f"duplicate key {key.value!r} (first at line {first.start_mark.line + 1})",
                    key.start_mark,
                )


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)

# Characters YAML does not allow in a stream (as PyYAML's reader defines them).
_NON_PRINTABLE = re.compile("[^\x09\x0a\x0d\x20-\x7e\x85\xa0-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def _line_col(text: str, index: int) -> str:
    line = text.count("\n", 0, index) + 1
    column = index - (text.rfind("\n", 0, index) + 1) + 1
    return f"line {line}, column {column}"


def _mark(mark) -> str:
    return f"line {mark.line + 1}, column {mark.column + 1}"


def _read_text(path: Path) -> str:
    """The file's text, refusing what is not a readable UTF-8 file of at most 4 MiB."""
    source = str(path)
    try:
        info = path.stat()
    except FileNotFoundError:
        raise ScenarioError(source, None, "no such file") from None
    except OSError as exc:
        raise ScenarioError(source, None, f"cannot read the file ({exc.strerror or exc})") from None
    if stat.S_ISDIR(info.st_mode):
        raise ScenarioError(source, None, "is a directory, not a scenario file")
    if stat.S_ISREG(info.st_mode) and info.st_size > MAX_FILE_BYTES:
        raise ScenarioError(source, None, f"file is {info.st_size / 2**20:.1f} MiB, over the {_LIMIT_TEXT}")
    try:
        with open(path, "rb") as handle:
            data = handle.read(MAX_FILE_BYTES + 1)
    except PermissionError:
        raise ScenarioError(source, None, "cannot read the file (permission denied)") from None
    except OSError as exc:
        raise ScenarioError(source, None, f"cannot read the file ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:
        raise ScenarioError(source, None, f"file is larger than the {_LIMIT_TEXT}")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise ScenarioError(
            source,
            None,
            f"not UTF-8 text: byte 0x{data[exc.start]:02x} at offset {exc.start} (line {line});"
            " save the file as UTF-8",
        ) from None
    return text


def _yaml_data(text: str, source: str) -> Any:
    """Parse YAML safely: one document, bounded aliases, no duplicate keys."""
    return _yaml_document(text, source)[0]


def _yaml_document(text: str, source: str) -> tuple[Any, yaml.Node | None]:
    """The YAML data and its composed node tree, whose nodes keep their line (see :func:`_line_of`)."""
    bad = _NON_PRINTABLE.search(text)
    if bad:
        raise ScenarioError(
            source, _line_col(text, bad.start()), f"character U+{ord(bad.group()):04X} is not allowed in YAML"
        )
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None, None
        return loader.construct_document(node), node
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "invalid YAML"
        if exc.context and exc.problem:
            if exc.context.startswith("while") and exc.context_mark is not None:
                problem += f" ({exc.context} from line {exc.context_mark.line + 1})"
            else:
                problem = f"{exc.context}, {exc.problem}"
        raise ScenarioError(source, _mark(mark) if mark is not None else None, problem) from None
    except yaml.YAMLError as exc:
        raise ScenarioError(source, None, f"invalid YAML ({str(exc).splitlines()[0]})") from None
    except RecursionError:
        raise ScenarioError(source, None, "values are nested too deeply") from None
    except (ValueError, TypeError, OverflowError) as exc:
        raise ScenarioError(source, None, f"cannot read a value ({exc})") from None
    finally:
        loader.dispose()


_MERGE_TAG = "tag:yaml.org,2002:merge"
_SEGMENT = re.compile(r"\[(\d+)\]|([^.\[\]]+)")


def _child(node: yaml.Node, segment: str | int, depth: int = 0) -> tuple[yaml.Node, int] | None:
    """The node at one key of a mapping (merge keys followed as YAML applies them) or index of a list,
    with its line: the key's line for a mapping entry (a block value starts on the next line)."""
    if isinstance(segment, int):
        if isinstance(node, yaml.SequenceNode) and segment < len(node.value):
            item = node.value[segment]
            return item, item.start_mark.line + 1
        return None
    if not isinstance(node, yaml.MappingNode) or depth > 50:
        return None
    merged = []
    for key, value in node.value:
        if isinstance(key, yaml.ScalarNode):
            if key.tag == _MERGE_TAG:
                merged.extend(value.value if isinstance(value, yaml.SequenceNode) else [value])
            elif key.value == segment:
                return value, key.start_mark.line + 1
    for source in merged:
        found = _child(source, segment, depth + 1)
        if found is not None:
            return found
    return None


def _line_of(root: yaml.Node | None, place: str | None) -> int | None:
    """The line (from 1) of the node at a key path such as ``robots[0].legs[1].goal``.

    A key the file leaves out (a default) gives the line of the closest enclosing key or item
    the file has, below the top level; None when there is none, or no place.
    """
    if root is None or not place:
        return None
    node, line = root, None
    for index, key in _SEGMENT.findall(place):
        found = _child(node, int(index) if index else key)
        if found is None:
            break
        node, line = found
    return line
