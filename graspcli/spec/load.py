"""Safe YAML reading with the line and column of every value.

Only YAML's plain data types are constructed (mapping, sequence, str, int, float, bool,
null); any other tag — the ones that would build Python objects included — is an error.
Duplicate keys are errors (YAML would silently keep the last). Before any node is built,
the text's events are counted and their nesting measured by libyaml's C parser (PyYAML's pure
Python one where libyaml is missing), so a spec of a million keys or lists nested a thousand
deep is refused at once (:data:`graspcli.limits.MAX_SPEC_VALUES`, :data:`~graspcli.limits.MAX_NESTING`);
the number of values after alias expansion is capped as well ("billion laughs").
"""

from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass, field

from graspcli.errors import SpecError
from graspcli.limits import MAX_NESTING, MAX_SPEC_BYTES, MAX_SPEC_VALUES


class _DeferredPattern:
    """A regular expression compiled on its first use; then it answers as that compiled pattern."""

    __slots__ = ("_source", "_flags", "_compile", "_compiled")

    def __init__(self, source: str, flags: int, compile_):
        self._source, self._flags, self._compile, self._compiled = source, flags, compile_, None

    def __getattr__(self, name: str):  # only for what the slots do not hold: the pattern's own
        if name in _DeferredPattern.__slots__:
            raise AttributeError(name)
        if self._compiled is None:  # two threads may both compile: the same pattern either way
            self._compiled = self._compile(self._source, self._flags)
        return getattr(self._compiled, name)


#: PyYAML's pure Python reader compiles this class of printable characters when it is imported
#: (yaml.reader, ~7 ms of every command that reads a spec: the ranges past U+FFFF make the
#: compiler build a charset of the whole plane), though libyaml's C loader, the one
#: :data:`_LOADER` takes where it exists, never uses it. Deferred, it is compiled the first time the
#: pure Python reader checks a text (the fallback loader, or another user of yaml in the process).
_YAML_READER_PATTERN = "[^\x09\x0A\x0D\x20-\x7E\x85\xA0-\uD7FF\uE000-\uFFFD\U00010000-\U0010ffff]"


def _import_yaml():
    """The yaml package, imported with :data:`_YAML_READER_PATTERN` deferred (when this is its first import)."""
    if "yaml" in sys.modules:
        return sys.modules["yaml"]
    compile_ = re.compile

    def compiling(pattern, flags=0):
        if pattern == _YAML_READER_PATTERN and flags == 0:
            return _DeferredPattern(pattern, flags, compile_)
        return compile_(pattern, flags)

    re.compile = compiling  # for the import only: any other pattern compiles as ever
    try:
        import yaml
    finally:
        re.compile = compile_
    return yaml


yaml = _import_yaml()

MAX_BYTES = MAX_SPEC_BYTES
MAX_NODES = MAX_SPEC_VALUES
# libyaml's parser and composer (C) where PyYAML was built with it: the pure Python composer
# takes about a minute and half a gigabyte for a 4.5 MB spec. Both keep every node's position.
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_OPEN = {yaml.MappingStartEvent, yaml.SequenceStartEvent}
_CLOSE = {yaml.MappingEndEvent, yaml.SequenceEndEvent}
_COUNTED = {yaml.ScalarEvent, yaml.AliasEvent, *_OPEN}

_SAFE_TAGS = {
    "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq", "tag:yaml.org,2002:str",
    "tag:yaml.org,2002:int", "tag:yaml.org,2002:float", "tag:yaml.org,2002:bool",
    "tag:yaml.org,2002:null",
}


@dataclass
class Document:
    """Plain data read from YAML, with positions: field path → (line, column), 1-based."""

    data: object
    positions: dict[str, tuple[int, int]] = field(default_factory=dict)

    def position(self, path: str) -> tuple[int | None, int | None]:
        """The position of ``path``, or of its nearest ancestor that has one."""
        return nearest_position(self.positions, path)


def nearest_position(positions: dict, path: str) -> tuple[int | None, int | None]:
    """(line, column) of ``path`` in ``positions``, or of its nearest ancestor that has one."""
    while True:
        if path in positions:
            return positions[path]
        if not path:
            return None, None
        cut = max(path.rfind("."), path.rfind("["))
        path = path[:cut] if cut > 0 else ""


def join_path(parent: str, key) -> str:
    """Field path in the spec's notation: ``planar.fingers[1].joints[2].stiffness``."""
    if isinstance(key, int):
        return f"{parent}[{key}]"
    return f"{parent}.{key}" if parent else str(key)


def parse_yaml(text: str, file: str) -> Document:
    """Parse ``text`` into a :class:`Document`; raise SpecError naming file, line and column."""
    if len(text.encode("utf-8", "surrogatepass")) > MAX_BYTES:
        raise SpecError(f"spec is larger than {MAX_BYTES:,} bytes (the limit)", file=file)
    _check_size(text, file)
    loader = _loader(text, file)
    try:
        node = loader.get_single_node()
    except yaml.YAMLError as exc:
        raise _yaml_error(exc, file) from None
    finally:
        loader.dispose()
    if node is None:
        raise SpecError("the spec is empty (expected a YAML mapping)", file=file)
    doc = Document(data=None)
    counter = [0]
    doc.data = _build(node, "", doc, loader, file, counter, ())
    return doc


def _loader(text: str, file: str):
    try:
        return _LOADER(text)
    except yaml.YAMLError as exc:  # e.g. a control character the pure Python reader refuses
        raise _yaml_error(exc, file) from None
    except UnicodeError:  # text that is not valid Unicode (a lone surrogate)
        raise SpecError("not valid Unicode text", file=file) from None


def _yaml_error(exc: yaml.YAMLError, file: str) -> SpecError:
    if isinstance(exc, yaml.MarkedYAMLError):
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or str(exc)
        # libyaml stops at a nesting of 1000 while scanning ahead, before the events say so
        message = (f"mappings and lists nested more than {MAX_NESTING} deep (the limit)"
                   if "maximum nesting depth" in problem else f"malformed YAML: {problem}")
        return SpecError(message, file=file, line=mark.line + 1 if mark else None,
                         column=mark.column + 1 if mark else None)
    return SpecError(f"malformed YAML: {' '.join(str(exc).split())}", file=file)


def _check_size(text: str, file: str) -> None:
    """Count the text's values and measure its nesting from the parser's events, before any
    node is composed: a hostile spec stops after at most MAX_NODES events."""
    loader = _loader(text, file)
    count = depth = 0
    try:
        while True:
            event = loader.get_event()
            kind = type(event)
            if event is None or kind is yaml.StreamEndEvent:
                return
            if kind in _COUNTED:
                count += 1
                if count > MAX_NODES:
                    raise SpecError(f"spec has more than {MAX_NODES:,} keys and values (the limit)", file=file,
                                    line=event.start_mark.line + 1, column=event.start_mark.column + 1)
            if kind in _OPEN:
                depth += 1
                if depth > MAX_NESTING:
                    raise SpecError(f"mappings and lists nested more than {MAX_NESTING} deep (the limit)",
                                    file=file, line=event.start_mark.line + 1, column=event.start_mark.column + 1)
            elif kind in _CLOSE:
                depth -= 1
    except yaml.YAMLError as exc:
        raise _yaml_error(exc, file) from None
    finally:
        loader.dispose()


def _build(node, path: str, doc: Document, loader, file: str, counter: list[int], within: tuple):
    """Plain data of ``node``; ``within`` holds the collections it is inside (aliases may nest
    what the text does not, or refer to a collection from inside it)."""
    counter[0] += 1
    if counter[0] > MAX_NODES:
        raise SpecError(f"aliases expand the spec to more than {MAX_NODES:,} values (the limit)", file=file)
    line, col = node.start_mark.line + 1, node.start_mark.column + 1
    if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)):
        if any(node is outer for outer in within):
            raise SpecError("an alias refers to a mapping or list from inside it (a recursive structure)",
                            file=file, path=path or None, line=line, column=col)
        within = within + (node,)
        if len(within) > MAX_NESTING:
            raise SpecError(f"aliases nest mappings and lists more than {MAX_NESTING} deep (the limit)",
                            file=file, path=path or None, line=line, column=col)
    doc.positions.setdefault(path, (line, col))
    if node.tag not in _SAFE_TAGS:
        raise SpecError(f"YAML tag {node.tag!r} is not allowed (specs hold plain data only)",
                        file=file, path=path or None, line=line, column=col)
    if isinstance(node, yaml.MappingNode):
        # merge keys (<<: *anchor): the mapping's own keys override merged ones, as YAML says;
        # a key written twice in the mapping itself is an error (YAML would keep the last)
        seen: set = set()
        for knode, _ in node.value:
            if knode.tag == "tag:yaml.org,2002:merge":
                continue
            if not isinstance(knode, yaml.ScalarNode):
                raise SpecError("mapping keys must be plain strings", file=file, path=path or None,
                                line=knode.start_mark.line + 1, column=knode.start_mark.column + 1)
            if knode.value in seen:
                raise SpecError(f"duplicate key {knode.value!r}", file=file, path=join_path(path, knode.value),
                                line=knode.start_mark.line + 1, column=knode.start_mark.column + 1)
            seen.add(knode.value)
        loader.flatten_mapping(node)  # merged pairs first, then the mapping's own
        out: dict = {}
        for knode, vnode in node.value:
            if not isinstance(knode, yaml.ScalarNode) or knode.tag not in _SAFE_TAGS:
                raise SpecError("mapping keys must be plain strings", file=file, path=path or None,
                                line=knode.start_mark.line + 1, column=knode.start_mark.column + 1)
            key = loader.construct_object(knode)
            if not isinstance(key, str):
                key = str(key)
            child = join_path(path, key)
            doc.positions[child] = (knode.start_mark.line + 1, knode.start_mark.column + 1)
            out[key] = _build(vnode, child, doc, loader, file, counter, within)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_build(v, join_path(path, i), doc, loader, file, counter, within) for i, v in enumerate(node.value)]
    value = loader.construct_object(node)
    if isinstance(value, float) and not math.isfinite(value):
        raise SpecError(f"expected a finite number, got {node.value}", file=file,
                        path=path or None, line=line, column=col)
    return value
