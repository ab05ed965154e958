"""URDF files read for their kinematics only: links, joints, origins, axes, limits, damping.

The XML is parsed by defusedxml with document type declarations forbidden, so entity
expansion ("billion laughs"), external entities and external DTDs are refused before any is
resolved; the file is read in chunks up to :data:`graspcli.limits.MAX_URDF_BYTES` and its
elements counted against :data:`graspcli.limits.MAX_URDF_ELEMENTS`. The joints must form one
tree (one root link, one parent per link, no loop, every named link declared). Geometry,
materials, transmissions and simulator tags are not read; ``package://`` mesh URIs are
ignored with a note (kinematics does not need meshes). Every error is a :class:`SpecError`
(exit 2) naming the file and the element.

Conventions (URDF): ``<origin xyz rpy>`` is Trans(xyz) R_z(y) R_y(p) R_x(r) from the parent
link to the joint frame; ``<axis xyz>`` (default 1 0 0, normalised) is in the joint frame; the
child link's frame is the joint frame moved by the joint. Lengths m, angles rad.
"""

from __future__ import annotations

import functools

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from graspcli.chains import origin_transform
from graspcli.errors import SpecError
from graspcli.limits import MAX_URDF_BYTES, MAX_URDF_ELEMENTS, READ_CHUNK

#: Joint types a finger chain can hold (fixed joints are folded into their neighbours).
MOVING = ("revolute", "continuous", "prismatic")
KNOWN_TYPES = MOVING + ("fixed", "floating", "planar")


@dataclass(frozen=True)
class UrdfJoint:
    """One ``<joint>``: its kind, links, origin (4 × 4), unit axis, limits (rad or m), damping."""

    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray  # (4, 4) parent link → joint frame
    axis: np.ndarray  # (3,) unit, joint frame
    lower: float | None = None  # rad or m, from <limit> (revolute, prismatic)
    upper: float | None = None
    damping: float | None = None  # <dynamics damping>: N·m·s/rad or N·s/m
    mimic: str | None = None  # the joint this one mimics

    @property
    def moving(self) -> bool:
        return self.kind in MOVING

    @property
    def prismatic(self) -> bool:
        return self.kind == "prismatic"


@dataclass(frozen=True)
class Robot:
    """The kinematic tree of a URDF file."""

    name: str
    file: str  # as shown in messages
    links: tuple[str, ...]
    joints: dict  # name → UrdfJoint, in file order
    parent_joint: dict  # child link → the name of the joint that carries it
    root: str
    notes: tuple[str, ...] = ()
    #: link → (mass kg, centre of mass (3,) m, inertia (3, 3) kg·m² about it), both in the link frame
    inertials: dict = field(default_factory=dict)
    sha256: str = ""  # of the file's bytes (results record it; batch --resume re-runs when it changes)
    text: str = ""  # the file as read (results keep it beside the spec text)

    def children(self, link: str) -> list:
        """The joints whose parent is ``link``."""
        return [j for j in self.joints.values() if j.parent == link]


@dataclass(frozen=True)
class Chain:
    """The moving joints from one link to another, fixed joints folded (for :func:`graspcli.chains.chain_frames`)."""

    joints: tuple[UrdfJoint, ...]  # moving joints, base to tip
    origins: np.ndarray  # (N, 4, 4) each joint's origin in the previous moving link
    axes: np.ndarray  # (N, 3)
    prismatic: np.ndarray  # (N,) bool
    tip: np.ndarray  # (4, 4) the end link in the last moving link (trailing fixed joints)
    fixed: tuple[UrdfJoint, ...] = ()  # the fixed joints folded in, base to tip

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)


class ChainError(ValueError):
    """A chain the spec asks for that the tree does not have (the caller names the spec field)."""


# --- reading ----------------------------------------------------------------------------------


def read_urdf(path: Path, shown: str) -> Robot:
    """Read and parse the URDF at ``path`` (``shown``: its name in messages)."""
    try:
        if path.is_dir():
            raise SpecError("is a directory, expected a URDF file", file=shown)
        with open(path, "rb") as fh:
            chunks, size = [], 0
            while True:
                chunk = fh.read(READ_CHUNK)
                if not chunk:
                    break
                size += len(chunk)
                if size > MAX_URDF_BYTES:
                    raise SpecError(f"URDF is larger than {MAX_URDF_BYTES:,} bytes (the limit); stopped reading",
                                    file=shown)
                chunks.append(chunk)
    except FileNotFoundError:
        raise SpecError("no such URDF file (hand.urdf is relative to the spec file)", file=shown) from None
    except OSError as exc:
        raise SpecError(f"cannot read: {exc.strerror or exc}", file=shown) from None
    except ValueError as exc:  # a path with a NUL character
        raise SpecError(f"not a usable file name: {exc}", file=repr(shown)) from None
    return parse_urdf(b"".join(chunks), shown)


def parse_urdf(data: bytes, file: str) -> Robot:
    """The kinematic tree of URDF text (bytes); SpecError (exit 2) for anything hostile or broken.

    A batch of specs naming one hand parses its file once per process: the tree of the same
    bytes under the same name is kept (it is read-only; the few most recent files).
    """
    return _parse_urdf(bytes(data), file)


@functools.lru_cache(maxsize=8)
def _parse_urdf(data: bytes, file: str) -> Robot:
    import defusedxml
    import defusedxml.ElementTree as DET

    if len(data) > MAX_URDF_BYTES:
        raise SpecError(f"URDF is larger than {MAX_URDF_BYTES:,} bytes (the limit)", file=file)
    try:
        root = DET.fromstring(data, forbid_dtd=True, forbid_entities=True, forbid_external=True)
    except defusedxml.DTDForbidden:
        raise SpecError("refused: the file declares a document type (<!DOCTYPE>); a URDF needs none, and DTDs "
                        "carry entity expansion (XML bombs) and external entities", file=file) from None
    except defusedxml.EntitiesForbidden as exc:
        raise SpecError(f"refused: the file declares the entity {exc.name!r} (entity expansion and external "
                        "entities are not read)", file=file) from None
    except defusedxml.ExternalReferenceForbidden:
        raise SpecError("refused: the file refers to an external resource (external entities are not read)",
                        file=file) from None
    except defusedxml.DefusedXmlException as exc:
        raise SpecError(f"refused: {exc}", file=file) from None
    except ET.ParseError as exc:
        line, col = getattr(exc, "position", (None, None))
        raise SpecError(f"not well-formed XML: {exc}", file=file, line=line, column=col) from None
    count = 0
    for _ in root.iter():
        count += 1
        if count > MAX_URDF_ELEMENTS:
            raise SpecError(f"URDF has more than {MAX_URDF_ELEMENTS:,} elements (the limit)", file=file)
    if root.tag != "robot":
        raise SpecError(f"expected a <robot> element at the top, got <{root.tag}>", file=file)
    import dataclasses
    import hashlib

    return dataclasses.replace(_Reader(file).robot(root), sha256=hashlib.sha256(data).hexdigest(),
                               text=data.decode("utf-8", "replace"))


class _Reader:
    def __init__(self, file: str):
        self.file = file

    def error(self, where: str, message: str) -> SpecError:
        return SpecError(f"{where}: {message}", file=self.file)

    def numbers(self, el, attr: str, n: int, where: str, default: tuple) -> np.ndarray:
        text = el.get(attr) if el is not None else None
        if text is None:
            return np.array(default, float)
        parts = text.split()
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            vals = None
        if vals is None or len(vals) != n or not all(math.isfinite(v) for v in vals):
            raise self.error(f"{where} <{el.tag} {attr}={text[:60]!r}>", f"expected {n} finite numbers")
        return np.array(vals)

    def number(self, el, attr: str, where: str) -> float | None:
        text = el.get(attr) if el is not None else None
        if text is None:
            return None
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not math.isfinite(v):
            raise self.error(f"{where} <{el.tag} {attr}={text[:60]!r}>", "expected a finite number")
        return v

    def robot(self, root) -> Robot:
        links: list[str] = []
        for el in root.findall("link"):
            name = el.get("name")
            if not name:
                raise self.error(f"<link> #{len(links) + 1}", "a link needs a name")
            if name in links:
                raise self.error(f"link {name!r}", "declared twice")
            links.append(name)
        if not links:
            raise self.error(f"robot {root.get('name', '')!r}", "declares no <link>")
        declared = set(links)
        joints: dict[str, UrdfJoint] = {}
        parent_joint: dict[str, str] = {}
        for k, el in enumerate(root.findall("joint")):
            joint = self.joint(el, k, declared)
            if joint.name in joints:
                raise self.error(f"joint {joint.name!r}", "declared twice")
            if joint.child in parent_joint:
                raise self.error(f"joint {joint.name!r}", f"link {joint.child!r} is already the child of joint "
                                 f"{parent_joint[joint.child]!r}: a link has one parent (a URDF is a tree)")
            joints[joint.name] = joint
            parent_joint[joint.child] = joint.name
        for j in joints.values():
            if j.mimic is not None and j.mimic not in joints:
                raise self.error(f"joint {j.name!r} <mimic joint={j.mimic!r}>", "no such joint")
        self.check_loops(links, joints, parent_joint)
        roots = [name for name in links if name not in parent_joint]
        if len(roots) != 1:
            raise self.error(f"links {', '.join(repr(r) for r in roots[:5])}", "have no parent joint: a URDF is one "
                             "tree with one root link (connect them or remove the extra ones)")
        package = [el.get("filename") for el in root.iter("mesh")
                   if str(el.get("filename", "")).startswith("package://")]
        notes = (f"{self.file}: {len(package)} package:// mesh URI(s) ignored (meshes are not needed for "
                 "kinematics)",) if package else ()
        inertials = {}
        for el in root.findall("link"):
            inertial = el.find("inertial")
            if inertial is not None:
                inertials[el.get("name")] = self.inertial(inertial, f"link {el.get('name')!r} <inertial>")
        return Robot(name=root.get("name", ""), file=self.file, links=tuple(links), joints=joints,
                     parent_joint=parent_joint, root=roots[0], notes=notes, inertials=inertials)

    def inertial(self, el, where: str) -> tuple[float, np.ndarray, np.ndarray]:
        """(mass, com, inertia) of an ``<inertial>`` in its link's frame: the inertia tensor is
        given about the centre of mass in the axes of ``<origin rpy>``, so it is turned by R I Rᵀ."""
        mass_el = el.find("mass")
        mass = self.number(mass_el, "value", where) if mass_el is not None else None
        mass = 0.0 if mass is None else mass
        if mass < 0:
            raise self.error(f"{where} <mass>", f"must be >= 0, got {mass:g}")
        origin = el.find("origin")
        T = origin_transform(self.numbers(origin, "xyz", 3, where, (0.0, 0.0, 0.0)),
                             self.numbers(origin, "rpy", 3, where, (0.0, 0.0, 0.0)))
        I_el = el.find("inertia")
        vals = {k: (self.number(I_el, k, where) or 0.0) if I_el is not None else 0.0
                for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        I = np.array([[vals["ixx"], vals["ixy"], vals["ixz"]], [vals["ixy"], vals["iyy"], vals["iyz"]],
                      [vals["ixz"], vals["iyz"], vals["izz"]]])
        lam = np.linalg.eigvalsh(I)
        if lam[0] < -1e-12 * max(abs(lam).max(), 1e-300):
            raise self.error(f"{where} <inertia>", f"the inertia tensor must be positive semidefinite, it has the "
                             f"eigenvalue {lam[0]:.4g} kg·m²")
        R = T[:3, :3]
        return mass, T[:3, 3], R @ I @ R.T


    def joint(self, el, k: int, declared: set) -> UrdfJoint:
        name = el.get("name")
        if not name:
            raise self.error(f"<joint> #{k + 1}", "a joint needs a name")
        where = f"joint {name!r}"
        kind = el.get("type")
        if kind not in KNOWN_TYPES:
            raise self.error(where, f"unknown type {kind!r} (expected one of {', '.join(KNOWN_TYPES)})")
        links = {}
        for tag in ("parent", "child"):
            found = el.findall(tag)
            if len(found) != 1 or not found[0].get("link"):
                missing = " (missing parent)" if tag == "parent" else ""
                raise self.error(where, f"needs exactly one <{tag} link='…'>{missing}")
            link = found[0].get("link")
            if link not in declared:
                raise self.error(f"{where} <{tag} link={link!r}>", f"the file declares no link {link!r}")
            links[tag] = link
        if links["parent"] == links["child"]:
            raise self.error(where, f"link {links['parent']!r} is its own parent (a loop)")
        origin_el = el.find("origin")
        xyz = self.numbers(origin_el, "xyz", 3, where, (0.0, 0.0, 0.0))
        rpy = self.numbers(origin_el, "rpy", 3, where, (0.0, 0.0, 0.0))
        axis = self.numbers(el.find("axis"), "xyz", 3, where, (1.0, 0.0, 0.0))
        norm = float(np.linalg.norm(axis))
        if kind in MOVING and not norm > 1e-12:
            raise self.error(f"{where} <axis>", "the axis must not be zero")
        lower = upper = damping = None
        limit = el.find("limit")
        if kind in ("revolute", "prismatic") and limit is not None:
            lower = self.number(limit, "lower", where)
            upper = self.number(limit, "upper", where)
            lower = 0.0 if lower is None else lower  # URDF's defaults
            upper = 0.0 if upper is None else upper
            if lower > upper:
                raise self.error(f"{where} <limit>", f"lower {lower:g} > upper {upper:g}")
        dyn = el.find("dynamics")
        if dyn is not None:
            damping = self.number(dyn, "damping", where)
            if damping is not None and damping < 0:
                raise self.error(f"{where} <dynamics damping>", f"must be >= 0, got {damping:g}")
        mimic = el.find("mimic")
        return UrdfJoint(name=name, kind=kind, parent=links["parent"], child=links["child"],
                         origin=origin_transform(xyz, rpy), axis=axis / norm if norm > 0 else axis,
                         lower=lower, upper=upper, damping=damping,
                         mimic=None if mimic is None else str(mimic.get("joint", "")))

    def check_loops(self, links, joints, parent_joint) -> None:
        """Every link's ancestors end at a root: walking up never meets a link twice."""
        done: set = set()
        for start in links:
            seen: list = []
            link = start
            while link in parent_joint and link not in done:
                if link in seen:
                    cycle = seen[seen.index(link):] + [link]
                    raise self.error(f"joint {parent_joint[link]!r}", "loop in the kinematic tree: "
                                     + " ← ".join(repr(c) for c in cycle) + " (a URDF is a tree)")
                seen.append(link)
                link = joints[parent_joint[link]].parent
            done.update(seen)


# --- chains -------------------------------------------------------------------------------------


def ancestry(robot: Robot, link: str) -> list[UrdfJoint]:
    """The joints from the root down to ``link``, root first."""
    out = []
    while link in robot.parent_joint:
        joint = robot.joints[robot.parent_joint[link]]
        out.append(joint)
        link = joint.parent
    return out[::-1]


def chain(robot: Robot, start: str, end: str, *, need_moving: bool = True) -> Chain:
    """The chain from link ``start`` down to link ``end``, fixed joints folded; ChainError if
    ``end`` does not lie below ``start``, or (``need_moving``) the chain has no moving joint,
    or it holds a joint a finger cannot (floating, planar, mimic)."""
    for link in (start, end):
        if link not in robot.links:
            raise ChainError(f"no link {link!r} in {robot.file}" + _did_you_mean(link, robot.links))
    path = ancestry(robot, end)
    names = [robot.root] + [j.child for j in path]
    if start not in names:
        raise ChainError(f"the chain does not connect: link {end!r} does not lie below {start!r} in {robot.file} "
                         f"(its path from the root: {' → '.join(names)})")
    joints = path[names.index(start):]
    moving, origins, fixed = [], [], []
    acc = np.eye(4)
    for j in joints:
        if j.kind in ("floating", "planar"):
            raise ChainError(f"joint {j.name!r} is {j.kind}: a finger chain takes revolute, continuous, prismatic "
                             "and fixed joints")
        if j.moving and j.mimic is not None:
            raise ChainError(f"joint {j.name!r} mimics joint {j.mimic!r}: coupled joints are not supported in a "
                             "chain (remove <mimic> and give the joint its own value, or end the chain before it)")
        if j.moving:
            origins.append(acc @ j.origin)
            moving.append(j)
            acc = np.eye(4)
        else:
            acc = acc @ j.origin
            fixed.append(j)
    if need_moving and not moving:
        raise ChainError(f"the chain from {start!r} to {end!r} has no moving joint")
    return Chain(joints=tuple(moving), origins=np.array(origins).reshape(len(moving), 4, 4),
                 axes=np.array([j.axis for j in moving]).reshape(len(moving), 3),
                 prismatic=np.array([j.prismatic for j in moving], bool), tip=acc, fixed=tuple(fixed))


def _did_you_mean(name: str, options) -> str:
    import difflib

    close = difflib.get_close_matches(name, list(options), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""
