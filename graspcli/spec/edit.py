"""Changing number fields of a spec's text in place: everything else — comments, layout,
quoting, expressions of the fields left alone — stays as written.

``graspcli optimize`` writes its optimum this way. Each changed field's scalar is replaced at
its position in the text (character span of the YAML node, found by composing the text); a
field that is absent because a default applies (``joint_defaults``) is inserted into its
mapping — before the closing brace of a flow mapping, or as a new line at the keys'
indentation of a block mapping. Numbers are written in SI with the shortest text that reads
back to the same double (``repr``), so the edited spec holds exactly the values given; the
result is read back and compared, and a mismatch is an error rather than a silently
different spec.
"""

from __future__ import annotations

import math

import numpy as np
import yaml

from graspcli.errors import SpecError
from graspcli.spec.load import join_path, parse_yaml
from graspcli.spec.paths import parse_path


def yaml_value(value) -> str:
    """A number (:func:`yaml_number`) or a list of numbers as a flow sequence.

    >>> yaml_value([0.5, -1.0, 2e-07])
    '[0.5, -1.0, 2.0e-07]'
    """
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(yaml_number(v) for v in value) + "]"
    return yaml_number(value)


def yaml_number(value: float) -> str:
    """The shortest YAML plain scalar that PyYAML (YAML 1.1) reads back as this double.

    >>> yaml_number(0.25), yaml_number(1e-05), yaml_number(3e20), yaml_number(-2.0)
    ('0.25', '1.0e-05', '3.0e+20', '-2.0')
    """
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"cannot write {value} into a spec (expected a finite number)")
    text = repr(value)
    if "e" in text:
        mantissa, exponent = text.split("e")
        if "." not in mantissa:
            mantissa += ".0"
        if exponent[0] not in "+-":
            exponent = "+" + exponent
        text = f"{mantissa}e{exponent}"
    elif "." not in text:
        text += ".0"
    return text


def _nodes(text: str):
    loader = yaml.SafeLoader(text)  # the pure Python composer: its marks count characters
    try:
        return loader.get_single_node()
    finally:
        loader.dispose()


def _walk(node, path: str, out: dict) -> None:
    out[path] = node
    if isinstance(node, yaml.MappingNode):
        for knode, vnode in node.value:
            if isinstance(knode, yaml.ScalarNode):
                _walk(vnode, join_path(path, knode.value), out)
    elif isinstance(node, yaml.SequenceNode):
        for i, child in enumerate(node.value):
            _walk(child, join_path(path, i), out)


def replace_numbers(text: str, values: dict, file: str = "<spec>") -> str:
    """``text`` with the number field at each concrete path of ``values`` set (replaced in
    place, or inserted into its mapping when absent; a list of numbers can only be inserted); raises SpecError when a path's parent
    is not in the text or the edited text does not read back with exactly these values."""
    nodes: dict = {}
    _walk(_nodes(text), "", nodes)
    edits: list[tuple[int, int, str]] = []  # (start, end, new text), character offsets
    inserts: dict[str, list[tuple[str, str]]] = {}
    for path, value in values.items():
        node = nodes.get(path)
        if node is not None:
            if not isinstance(node, yaml.ScalarNode) or isinstance(value, (list, tuple, np.ndarray)):
                raise SpecError(f"{path} is not a number in the text (cannot replace a {node.id})", file=file)
            edits.append((node.start_mark.index, node.end_mark.index, yaml_number(value)))
            continue
        parts = parse_path(path)
        parent = _parent_path(parts)
        if parent not in nodes or not isinstance(nodes[parent], yaml.MappingNode) or not isinstance(parts[-1], str):
            raise SpecError(f"cannot write {path}: its mapping {parent or '(top level)'} is not in the text", file=file)
        inserts.setdefault(parent, []).append((parts[-1], yaml_value(value)))
    for parent, pairs in inserts.items():
        edits.append(_insertion(text, nodes[parent], pairs))
    out = text
    for start, end, new in sorted(edits, key=lambda e: e[0], reverse=True):
        out = out[:start] + new + out[end:]
    _check_read_back(out, values, file)
    return out


def _parent_path(parts: list) -> str:
    path = ""
    for part in parts[:-1]:
        path = join_path(path, part)
    return path


def _insertion(text: str, mapping: yaml.MappingNode, pairs: list[tuple[str, str]]) -> tuple[int, int, str]:
    """Where and what to insert for new keys of ``mapping``."""
    if mapping.flow_style:
        end = mapping.end_mark.index - 1  # the closing brace
        assert text[end] == "}"
        body = ", ".join(f"{k}: {v}" for k, v in pairs)
        sep = "" if not mapping.value else ", "
        return end, end, sep + body
    if not mapping.value:
        raise SpecError("cannot insert into an empty block mapping")
    indent = mapping.value[0][0].start_mark.column
    idx = mapping.value[-1][1].end_mark.index
    # a block value ends where the next token starts (on a later line): insert at that line's
    # start; a value ending inside its line: after that line
    line_start = text.rfind("\n", 0, idx) + 1
    if text[line_start:idx].strip() == "":
        at = line_start
    else:
        end = text.find("\n", idx)
        at = len(text) if end < 0 else end + 1
    prefix = "" if at == 0 or text[at - 1] == "\n" else "\n"
    body = "".join(f"{' ' * indent}{k}: {v}\n" for k, v in pairs)
    return at, at, prefix + body


def _check_read_back(text: str, values: dict[str, float], file: str) -> None:
    data = parse_yaml(text, file).data
    for path, value in values.items():
        node = data
        for part in parse_path(path):
            node = node[part]
        want = [float(v) for v in value] if isinstance(value, (list, tuple, np.ndarray)) else float(value)
        if node != want or not all(isinstance(v, float) for v in (node if isinstance(node, list) else [node])):
            raise SpecError(f"writing {path} did not read back as {value!r} (got {node!r})", file=file)
