"""From a spec file to the validated model: read, parse, validate, convert, check.

The common part of the spec (name, gravity, object, analyses) is built here; each model
section (``planar``, …) is built by its own module listed in :mod:`graspcli.spec.sections`,
through the :class:`Builder` helpers that evaluate expressions and raise SpecError with the
field path.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path
from typing import Any

import numpy as np

from graspcli import kinematics as kin
from graspcli.errors import SpecError
from graspcli.limits import MAX_SPEC_BYTES, READ_CHUNK
from graspcli.spec.checks import Message
from graspcli.spec.expr import ExpressionError, parse_quantity
from graspcli.spec.load import Document, join_path, parse_yaml
from graspcli.spec import sections
from graspcli.spec.model import GraspSpec, ObjectBody
from graspcli.spec.schema import validate_document

def read_source(source: str) -> tuple[str, str]:
    """The text of a spec file (``-`` for standard input) and the name used in messages.

    Read in chunks and cut off past :data:`graspcli.limits.MAX_SPEC_BYTES`, so an endless
    stream (``< /dev/zero``, ``yes |``) is refused at once instead of filling memory.
    """
    if source == "-":
        name = "<stdin>"
        stream = sys.stdin
        if stream is None or getattr(stream, "closed", False):  # started with stdin closed (<&-)
            raise SpecError("no standard input (it is closed); give a spec file or pipe one in", file=name)
        try:
            data = _read_limited(getattr(stream, "buffer", None) or stream, name)
        except OSError as exc:
            raise SpecError(f"cannot read standard input: {exc.strerror or exc}", file=name) from None
    else:
        name = source
        path = Path(source)
        try:
            if path.is_dir():
                raise SpecError("is a directory, expected a spec file (use `graspcli batch` for folders)", file=source)
            with open(path, "rb") as fh:
                data = _read_limited(fh, source)
        except FileNotFoundError:
            broken = " (a symbolic link to nothing)" if path.is_symlink() else ""
            raise SpecError(f"no such file{broken}", file=source) from None
        except OSError as exc:  # permission, a symbolic link loop, an I/O error
            raise SpecError(f"cannot read: {exc.strerror or exc}", file=source) from None
    try:
        return data.decode("utf-8"), name
    except UnicodeDecodeError as exc:
        raise SpecError(f"not UTF-8 text (byte {exc.start})", file=name) from None


def _read_limited(stream, name: str) -> bytes:
    """At most MAX_SPEC_BYTES from ``stream`` (binary, or text encoded as UTF-8), else SpecError."""
    chunks, size = [], 0
    while True:
        chunk = stream.read(READ_CHUNK)
        if not chunk:
            return b"".join(chunks)
        if isinstance(chunk, str):
            chunk = chunk.encode("utf-8", "surrogateescape")
        size += len(chunk)
        if size > MAX_SPEC_BYTES:
            raise SpecError(f"spec is larger than {MAX_SPEC_BYTES:,} bytes (the limit); stopped reading", file=name)
        chunks.append(chunk)


def load_spec(source: str, text: str | None = None) -> GraspSpec:
    """Read and validate the spec at ``source`` (or the given ``text``) into a GraspSpec."""
    if text is None:
        text, name = read_source(source)
    else:
        name = source
    return spec_from_document(parse_yaml(text, name), name, text)


def spec_from_document(doc: Document, name: str, text: str) -> GraspSpec:
    """Validate and build parsed spec data (e.g. a variant made by ``graspcli sweep``)."""
    validate_document(doc, name)
    return Builder(doc, name).spec(text)


def available(section, models: dict) -> bool:
    """Whether a section's analyzers can run on these models: its own, or any of its ``ANALYZER_SECTIONS``."""
    return any(key in models for key in getattr(section, "ANALYZER_SECTIONS", (section.KEY,)))


class Builder:
    """Turns validated plain data into model values, raising SpecError with field paths."""

    def __init__(self, doc: Document, file: str):
        self.doc = doc
        self.file = file
        self.section = None  # the section module being built (None: the common part)

    def error(self, message: str, path: str) -> SpecError:
        line, col = self.doc.position(path)
        return SpecError(message, file=self.file, path=path, line=line, column=col)

    @property
    def valid(self) -> np.ndarray:
        """The points that passed every check so far: one spec that got this far passed them."""
        return np.ones(1, dtype=bool)

    def begin_section(self, section) -> None:
        """Build ``section`` next (its module, :mod:`graspcli.spec.sections`)."""
        self.section = section

    def one_value(self, path: str) -> None:
        """The field at ``path`` (and below) enters a construction that takes one value for every
        point of a stack (geometry, a tolerance): a stacked build raises NotStackable if it is
        swept; one spec has one value anyway."""

    def check(self, ok, path: str, message: Message) -> None:
        """A semantic check stated on values that may be stacked (see :mod:`graspcli.spec.checks`):
        here, one spec, it raises SpecError at ``path`` with ``message`` (a string, or a function
        of the point index that formats the offending value) if ``ok`` is false anywhere."""
        bad = np.flatnonzero(~np.atleast_1d(np.asarray(ok, bool)))
        if bad.size:
            raise self.error(message if isinstance(message, str) else message(int(bad[0])), path)

    def number(self, value: Any, path: str, kind: str | None = None, *, gt: float | None = None,
               ge: float | None = None) -> float:
        try:
            v = parse_quantity(value, kind)
        except ExpressionError as exc:
            raise self.error(str(exc), path) from None
        if gt is not None and not v > gt:
            raise self.error(f"must be > {gt:g}, got {v:g}", path)
        if ge is not None and not v >= ge:
            raise self.error(f"must be >= {ge:g}, got {v:g}", path)
        return v

    def transform(self, steps: list, path: str) -> np.ndarray:
        A = np.eye(3)
        for i, step in enumerate(steps):
            (key, value), = step.items()
            p = join_path(join_path(path, i), key)
            if key == "tx":
                A = A @ kin.a_t(self.number(value, p, "length"), 0.0)
            elif key == "ty":
                A = A @ kin.a_t(0.0, self.number(value, p, "length"))
            elif key == "rz":
                A = A @ kin.a_r(self.number(value, p, "angle"))
            else:  # t: [x, y]
                A = A @ kin.a_t(self.number(value[0], join_path(p, 0), "length"),
                                self.number(value[1], join_path(p, 1), "length"))
        return A

    def vector(self, values: list, path: str, kind: str | None = None) -> np.ndarray:
        """A list of quantities as a float array (SI)."""
        return np.array([self.number(v, join_path(path, i), kind) for i, v in enumerate(values)])

    def matrix(self, rows: list, path: str, kind: str | None = None) -> np.ndarray:
        """A list of rows of quantities as a 2-D float array (SI)."""
        return np.array([self.vector(r, join_path(path, i), kind) for i, r in enumerate(rows)])

    def square_or_diagonal(self, value: list, path: str, kind: str | None = None) -> np.ndarray:
        """A square matrix written as rows, or as its diagonal (a list of quantities)."""
        rows = [isinstance(v, list) for v in value]
        if not any(rows):
            return np.diag(self.vector(value, path, kind))
        if not all(rows):
            at = rows.index(False) if rows[0] else rows.index(True)
            raise self.error(f"write the {len(value)}×{len(value)} matrix as {len(value)} rows "
                             f"[[...], [...], ...] or as its diagonal [d1, d2, ...], not a mix of both",
                             join_path(path, at))
        return self.matrix(value, path, kind)

    def spec(self, text: str) -> GraspSpec:
        d = self.doc.data
        gravity = self.vector(d["gravity"], "gravity") if "gravity" in d else np.zeros(2)
        obj = d.get("object", {})
        inertia = obj.get("inertia")
        if isinstance(inertia, list):
            inertia = self.square_or_diagonal(inertia, "object.inertia")
        elif inertia is not None:
            inertia = np.asarray(self.number(inertia, "object.inertia", ge=0.0))
        body = ObjectBody(
            mass=self.number(obj.get("mass", 0.0), "object.mass", ge=0.0),
            inertia=inertia,
            com=None if obj.get("com") is None else self.vector(obj["com"], "object.com", "length"),
        )
        common = {"gravity": gravity, "object": body, "hand": None}
        if "hand" in d:  # finger chains from a URDF file, for the sections that name them
            from graspcli.spec import hand

            self.section = hand
            common["hand"] = hand.build(self, d["hand"], hand.KEY)
            self.section = None
        models = {}
        for section in sections.SECTIONS:
            if section.KEY in d:
                self.begin_section(section)
                models[section.KEY] = section.build(self, d[section.KEY], section.KEY, common)
        self.section = None
        self.require_model(models)
        analyses = self.analyses(d, models)
        return GraspSpec(
            name=d["name"], description=d.get("description", ""), source=self.file, text=text,
            sha256=hashlib.sha256(text.encode("utf-8")).hexdigest(), gravity=gravity, object=body,
            analyses=analyses, sections=models, positions=self.doc.positions, data=d,
            notes=common["hand"].notes if common["hand"] is not None else (),
            files=((common["hand"].file, common["hand"].robot.sha256, common["hand"].robot.text),)
            if common["hand"] is not None else (),
        )

    def analyses(self, d: dict, models: dict) -> dict:
        given = d.get("analyses")
        owner = {name: section for section in sections.SECTIONS for name in section.ANALYZER_OPTIONS}
        if given is None:
            # every analyzer the model supports, unless its section says the model does not suit it
            return {name: {} for name, section in owner.items() if available(section, models)
                    and name in getattr(section, "default_analyzers", lambda m: (name,))(models.get(section.KEY))}
        out = {}
        for name, opts in given.items():
            path = join_path("analyses", name)
            section = owner[name]
            if not available(section, models):
                raise self.error(f"the {name} analyzer needs a " + " or ".join(
                    repr(k) for k in getattr(section, "ANALYZER_SECTIONS", (section.KEY,))) + " section", path)
            self.section = section
            out[name] = section.build_options(self, name, dict(opts or {}), path)
            self.section = None
        if not out:
            raise self.error("names no analyzer (expected one or more of: " + ", ".join(owner) + ")", "analyses")
        return out

    def require_model(self, models: dict) -> None:
        if not models:
            keys = ", ".join(section.KEY for section in sections.SECTIONS)
            raise SpecError(f"the spec has no model section (expected one of: {keys})", file=self.file)
