"""The ``hand`` part of a spec: finger chains from a URDF file, at given joint values.

Not a model section of its own (it runs no analyzer): the ``modal``, ``planar`` and ``contacts``
sections take their fingers from it (``finger: {hand: f1}``, ``hand: f1``, docs/urdf.md). Built
before the sections; holds, for every named finger, the chain from its ``from`` link to its
``to`` link (:func:`graspcli.spec.urdf.chain`), the frames of that chain in the URDF's root link
frame at the joint values (:func:`graspcli.chains.chain_frames`), the contact point (the ``to``
link's frame moved by ``contact_offset``) and the contact normal (``normal``, else the offset's
direction: from the fingertip into the object), and each joint's stiffness and damping by
joint name (damping defaults to the URDF's ``<dynamics damping>``).

Checks here: the file (graspcli.spec.urdf), links and joints the spec names, chains that
connect, joint values within ``<limit>`` (a note, or an error with ``strict_limits``), every
joint valued with ``require_all``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from graspcli.chains import chain_frames, homogeneous, link_frames
from graspcli.limits import MAX_FINGERS, MAX_JOINTS
from graspcli.spec.fields import LENGTH, NAME, obj, quantity
from graspcli.spec.load import join_path
from graspcli.spec.urdf import Chain, ChainError, Robot, chain, read_urdf

KEY = "hand"
#: A joint value this far beyond its limit (relative, with an absolute floor) is still within it:
#: limits written as decimals ("1.5708") hold the value they stand for ("90 deg").
LIMIT_RTOL = 1e-6

POINT3 = {"type": "array", "items": LENGTH, "minItems": 3, "maxItems": 3}
ROT_STEP = {
    "description": "One elementary rotation about the current x, y or z axis (rad), applied left to right.",
    "type": "object", "minProperties": 1, "maxProperties": 1, "additionalProperties": False,
    "properties": {"rx": quantity("rad.", "rad, deg"), "ry": quantity("rad.", "rad, deg"),
                   "rz": quantity("rad.", "rad, deg")},
}
GAINS = obj({
    "stiffness": quantity("Joint stiffness, N·m/rad (revolute) or N/m (prismatic); >= 0.", minimum=0),
    "damping": quantity("Joint damping, N·m·s/rad or N·s/m; >= 0. Default: the URDF's <dynamics damping>.",
                        minimum=0),
}, (), "A joint's spring and damper.")

FINGER = obj({
    "name": NAME,
    "from": {"type": "string", "minLength": 1, "description": "The finger's base link (the chain starts here)."},
    "to": {"type": "string", "minLength": 1, "description": "The fingertip link (the chain ends here)."},
    "contact_offset": {**POINT3, "description": "The contact point in the fingertip link's frame, m; default its "
                       "origin."},
    "normal": {"type": "array", "items": {"type": ["number", "string"]}, "minItems": 3, "maxItems": 3,
               "description": "The contact normal in the fingertip link's frame, pointing from the finger into "
                              "the object (the direction the finger pushes); default the direction of "
                              "contact_offset."},
}, ("name", "from", "to"), "One finger: the URDF chain from a base link to a fingertip link.")

SCHEMA = obj({
    "urdf": {"type": "string", "minLength": 1, "description": "The URDF file, relative to the spec file. Only "
             "its links and joints are read (no meshes); package:// URIs are ignored."},
    "joint_values": {"type": "object", "additionalProperties": quantity(
        "Joint value: rad (revolute, continuous) or m (prismatic).", "rad, deg, m, mm"),
        "description": "The hand's configuration, per joint name; a joint left out is at 0 (or an error with "
                       "require_all)."},
    "require_all": {"type": "boolean", "description": "Every moving joint the fingers use must have a value in "
                    "joint_values; default false (missing joints are at 0)."},
    "strict_limits": {"type": "boolean", "description": "A joint value beyond the URDF's <limit> is an error; "
                      "default false (a note)."},
    "joint_defaults": {**GAINS, "description": "Stiffness and damping of every joint that joints does not set."},
    "joints": {"type": "object", "additionalProperties": GAINS,
               "description": "Stiffness and damping per joint name."},
    "object_pose": obj({
        "position": {**POINT3, "description": "The object frame's origin in the URDF's root link frame, m; "
                     "default 0."},
        "orientation": {"type": "array", "items": ROT_STEP, "description": "The object frame's orientation in the "
                        "root link frame, e.g. [{rz: 90 deg}]; default none."},
    }, (), "Where the object frame is in the hand's root link frame (modal and contacts sections; the planar "
           "section has its own object_pose in the root link frame)."),
    "fingers": {"type": "array", "items": FINGER, "minItems": 1, "maxItems": MAX_FINGERS},
}, ("urdf", "fingers"), "Finger chains from a URDF file (docs/urdf.md): the modal, planar and contacts sections "
   "use them by finger name.")


@dataclass(frozen=True)
class HandFinger:
    """One finger of the hand at the spec's joint values (root link frame, SI units)."""

    name: str
    chain: Chain
    base: np.ndarray  # (4, 4) the `from` link in the root link frame
    q: np.ndarray  # (N,) joint values, rad or m
    frames: np.ndarray  # (N+1, 4, 4) chain frames in the root link frame; the last is the contact frame
    normal: np.ndarray | None  # (3,) unit, root link frame, from the finger into the object
    normal_local: np.ndarray | None  # (3,) the same in the fingertip link frame
    offset: np.ndarray  # (3,) m, in the fingertip link frame
    stiffness: tuple  # per joint: (value, field path) or None
    damping: tuple  # per joint: (value, field path or "" for the URDF's <dynamics damping>) or None
    path: str = ""
    # the links each joint carries (its child and what is fixed to it), from the URDF's <inertial>s,
    # in chain frame j (frames[j], j = 1…N) as graspcli.spatial.joint_space_inertia takes them; None without
    link_masses: np.ndarray | None = None  # (N,) kg
    link_coms: np.ndarray | None = None  # (N, 3) m
    link_inertias: np.ndarray | None = None  # (N, 3, 3) kg·m² about the centre of mass

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.chain.names

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple("prismatic" if j.prismatic else "revolute" for j in self.chain.joints)


@dataclass(frozen=True)
class HandModel:
    """The validated ``hand``: its URDF tree, the object frame, the fingers."""

    file: str
    robot: Robot
    object_pose: np.ndarray  # (4, 4) object frame in the root link frame
    fingers: tuple[HandFinger, ...]
    values: dict  # joint name → value (rad or m), as given
    notes: tuple[str, ...] = ()
    path: str = KEY
    extra: dict = field(default_factory=dict)
    urdf: str = ""  # hand.urdf as written (relative to the spec file): what results and notes name

    def finger(self, name: str) -> HandFinger | None:
        return next((f for f in self.fingers if f.name == name), None)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fingers)


def urdf_path(spec_file: str, given: str) -> tuple[Path, str]:
    """The URDF file, relative to the spec file's folder (the working folder for stdin); (path, shown)."""
    p = Path(given)
    if not p.is_absolute() and spec_file not in ("-", "<stdin>", "") and not spec_file.startswith("<"):
        p = Path(spec_file).parent / p
    return p, str(p)


def build(b, data: dict, path: str = KEY) -> HandModel:
    """The validated hand; ``b`` is the spec's Builder."""
    file, shown = urdf_path(b.file, data["urdf"])
    robot = read_urdf(file, shown)
    written = str(data["urdf"])
    # results and notes name the file as the spec does, so they do not depend on where the
    # spec was reached from (errors name the path as reached, to be found from here)
    notes = [n.replace(shown, written) for n in robot.notes]
    values = _joint_values(b, robot, data.get("joint_values", {}), join_path(path, "joint_values"),
                           bool(data.get("strict_limits", False)), notes)
    X = np.eye(4)
    pose = data.get("object_pose", {})
    if "position" in pose:
        X[:3, 3] = b.vector(pose["position"], join_path(join_path(path, "object_pose"), "position"), "length")
    if "orientation" in pose:
        from graspcli.spec.modal import rotation

        X[:3, :3] = rotation(b, pose["orientation"], join_path(join_path(path, "object_pose"), "orientation"))
    gains = _gains(b, robot, data, path)
    fingers, names, used = [], set(), []
    for i, fd in enumerate(data["fingers"]):
        fpath = join_path(join_path(path, "fingers"), i)
        if fd["name"] in names:
            raise b.error(f"duplicate finger name {fd['name']!r}", join_path(fpath, "name"))
        names.add(fd["name"])
        finger = _finger(b, robot, fd, fpath, values, gains)
        fingers.append(finger)
        used += [n for n in (_path_joints(robot, fd["from"]) + list(finger.joint_names)) if n not in used]
    missing = [n for n in used if n not in values]
    if missing and data.get("require_all", False):
        raise b.error(f"no value for joint {missing[0]!r}" + (f" (and {len(missing) - 1} more: "
                      f"{', '.join(missing[1:4])}{', …' if len(missing) > 4 else ''})" if len(missing) > 1 else "")
                      + " (require_all is set)", join_path(path, "joint_values") if "joint_values" in data else path)
    if missing:
        notes.append(f"{written}: joints without a value in hand.joint_values are at 0: {', '.join(missing)}")
    return HandModel(file=shown, robot=robot, object_pose=X, fingers=tuple(fingers), values=values,
                     notes=tuple(notes), path=path, urdf=written)


def _path_joints(robot: Robot, link: str) -> list[str]:
    """The moving joints from the root to ``link`` (they place a finger's base)."""
    from graspcli.spec.urdf import ancestry

    return [j.name for j in ancestry(robot, link) if j.moving] if link in robot.links else []


def _joint_values(b, robot: Robot, given: dict, path: str, strict: bool, notes: list) -> dict:
    values = {}
    for name, raw in given.items():
        jp = join_path(path, name)
        joint = robot.joints.get(name)
        if joint is None:
            import difflib

            close = difflib.get_close_matches(name, list(robot.joints), n=1)
            raise b.error(f"no joint {name!r} in {robot.file}" + (f" (did you mean {close[0]!r}?)" if close else ""),
                          jp)
        if not joint.moving:
            raise b.error(f"joint {name!r} is {joint.kind}: it has no value", jp)
        v = b.number(raw, jp, "length" if joint.prismatic else "angle")
        if joint.lower is not None:
            slack = LIMIT_RTOL * max(1.0, abs(joint.lower), abs(joint.upper))
            if not joint.lower - slack <= v <= joint.upper + slack:
                unit = "m" if joint.prismatic else "rad"
                text = (f"{v:.6g} {unit} lies beyond the joint's <limit> [{joint.lower:g}, {joint.upper:g}] {unit} "
                        f"in {robot.file}")
                if strict:
                    raise b.error(text + " (strict_limits is set)", jp)
                notes.append(f"{jp}: {text}")
        values[name] = v
    return values


def _gains(b, robot: Robot, data: dict, path: str) -> dict:
    """(name → {stiffness: (value, path), damping: …}) from hand.joints, hand.joint_defaults, the URDF."""
    jpath = join_path(path, "joints")
    dpath = join_path(path, "joint_defaults")
    defaults = {k: (b.number(v, join_path(dpath, k), ge=0.0), join_path(dpath, k))
                for k, v in data.get("joint_defaults", {}).items()}
    out = {}
    for name, entry in data.get("joints", {}).items():
        joint = robot.joints.get(name)
        if joint is None or not joint.moving:
            raise b.error(f"no moving joint {name!r} in {robot.file}" if joint is None else
                          f"joint {name!r} is {joint.kind}: it has no stiffness or damping", join_path(jpath, name))
        out[name] = {k: (b.number(v, join_path(join_path(jpath, name), k), ge=0.0),
                         join_path(join_path(jpath, name), k)) for k, v in entry.items()}
    for name, joint in robot.joints.items():
        if not joint.moving:
            continue
        g = out.setdefault(name, {})
        for k in ("stiffness", "damping"):
            if k not in g and k in defaults:
                g[k] = defaults[k]
        if "damping" not in g and joint.damping is not None:
            g["damping"] = (joint.damping, "")
    return out


def _finger(b, robot: Robot, fd: dict, path: str, values: dict, gains: dict) -> HandFinger:
    try:
        base_chain = chain(robot, robot.root, fd["from"], need_moving=False)
    except ChainError as exc:
        raise b.error(str(exc), join_path(path, "from")) from None
    try:
        c = chain(robot, fd["from"], fd["to"])
    except ChainError as exc:
        where = "from" if f"no link {fd['from']!r}" in str(exc) else "to"
        raise b.error(str(exc), join_path(path, where)) from None
    if len(c.joints) > MAX_JOINTS:
        raise b.error(f"the chain from {fd['from']!r} to {fd['to']!r} has {len(c.joints)} moving joints, more than "
                      f"{MAX_JOINTS} (the limit of joints per chain)", join_path(path, "to"))
    qb = np.array([values.get(j.name, 0.0) for j in base_chain.joints])
    base = chain_frames(np.eye(4), base_chain.origins, base_chain.axes, base_chain.prismatic, qb,
                        base_chain.tip)[-1]
    offset = b.vector(fd["contact_offset"], join_path(path, "contact_offset"), "length") \
        if "contact_offset" in fd else np.zeros(3)
    if "normal" in fd:
        n = b.vector(fd["normal"], join_path(path, "normal"))
        if not np.linalg.norm(n) > 0:
            raise b.error("the normal must not be zero", join_path(path, "normal"))
        normal_local = n / np.linalg.norm(n)
    elif np.linalg.norm(offset) > 0:
        normal_local = offset / np.linalg.norm(offset)
    else:
        normal_local = None
    q = np.array([values.get(n, 0.0) for n in c.names])
    frames = chain_frames(base, c.origins, c.axes, c.prismatic, q, c.tip @ homogeneous(np.eye(3), offset))
    normal = None if normal_local is None else frames[-1, :3, :3] @ normal_local
    stiffness = tuple(gains.get(n, {}).get("stiffness") for n in c.names)
    damping = tuple(gains.get(n, {}).get("damping") for n in c.names)
    masses, coms, inertias = link_inertia(robot, c, base, q, frames)
    return HandFinger(name=fd["name"], chain=c, base=base, q=q, frames=frames, normal=normal,
                      normal_local=normal_local, offset=offset, stiffness=stiffness, damping=damping, path=path,
                      link_masses=masses, link_coms=coms, link_inertias=inertias)


def link_inertia(robot: Robot, c: Chain, base: np.ndarray, q: np.ndarray, frames: np.ndarray):
    """Mass, centre of mass and inertia tensor (about it) of what each joint of the chain carries:
    its child link and every link fixed to that one, merged (parallel axis theorem), in chain
    frame j (j = 1…N: rigid with the child link of joint j); (None, None, None) when the URDF
    gives no <inertial>. Kinematics only reads these; the modal analyzer's finger inertia (eq. 37)
    uses them."""
    if not robot.inertials:
        return None, None, None
    N = len(c.joints)
    L = link_frames(base, c.origins, c.axes, c.prismatic, q)  # (N, 4, 4) child links, root frame
    masses, coms, inertias = np.zeros(N), np.zeros((N, 3)), np.zeros((N, 3, 3))
    for j, joint in enumerate(c.joints):
        parts = []
        stack = [(joint.child, L[j])]
        while stack:
            link, W = stack.pop()
            if link in robot.inertials:
                m, com, I = robot.inertials[link]
                parts.append((m, W[:3, :3] @ com + W[:3, 3], W[:3, :3] @ I @ W[:3, :3].T))
            stack += [(cj.child, W @ cj.origin) for cj in robot.children(link) if cj.kind == "fixed"]
        if not parts:
            continue
        m = sum(p[0] for p in parts)
        centre = sum(p[0] * p[1] for p in parts) / m if m > 0 else parts[0][1]
        I = np.zeros((3, 3))
        for mi, ci, Ii in parts:
            d = ci - centre
            I += Ii + mi * (d @ d * np.eye(3) - np.outer(d, d))
        F = frames[j + 1]
        R = F[:3, :3]
        masses[j], coms[j], inertias[j] = m, R.T @ (centre - F[:3, 3]), R.T @ I @ R
    if not (np.any(masses) or np.any(inertias)):
        return None, None, None
    return masses, coms, inertias
