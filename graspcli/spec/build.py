"""From a spec file to the validated model: read, parse, validate, convert, check.

The semantic checks that JSON Schema cannot express live here, each raising a SpecError
with the field path: expression values and their bounds, κ_o + κ_f > 0, each finger chain
meeting its contact frame, exactly one way of giving a contact frame.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from graspcli import kinematics as kin
from graspcli.errors import SpecError
from graspcli.spec.expr import ExpressionError, parse_quantity
from graspcli.spec.load import Document, join_path, parse_yaml
from graspcli.spec.model import GraspSpec, Joint, ObjectBody, PlanarContact, PlanarFinger, PlanarGrasp
from graspcli.spec.schema import ANALYZER_NAMES, validate_document

DEFAULT_REACH = {"position": 1e-6, "angle": 1e-6}


def read_source(source: str) -> tuple[str, str]:
    """The text of a spec file (``-`` for standard input) and the name used in messages."""
    if source == "-":
        return sys.stdin.read(), "<stdin>"
    path = Path(source)
    if not path.exists():
        raise SpecError("no such file", file=source)
    if path.is_dir():
        raise SpecError("is a directory, expected a spec file (use `graspcli batch` for folders)", file=source)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise SpecError(f"cannot read: {exc.strerror}", file=source) from None
    try:
        return data.decode("utf-8"), source
    except UnicodeDecodeError as exc:
        raise SpecError(f"not UTF-8 text (byte {exc.start})", file=source) from None


def load_spec(source: str, text: str | None = None) -> GraspSpec:
    """Read and validate the spec at ``source`` (or the given ``text``) into a GraspSpec."""
    if text is None:
        text, name = read_source(source)
    else:
        name = source
    doc = parse_yaml(text, name)
    validate_document(doc, name)
    return _Builder(doc, name).spec(text)


class _Builder:
    def __init__(self, doc: Document, file: str):
        self.doc = doc
        self.file = file

    def error(self, message: str, path: str) -> SpecError:
        line, col = self.doc.position(path)
        return SpecError(message, file=self.file, path=path, line=line, column=col)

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

    def spec(self, text: str) -> GraspSpec:
        d = self.doc.data
        gravity = np.array(d.get("gravity", [0.0, 0.0]), dtype=float)
        obj = d.get("object", {})
        inertia = obj.get("inertia")
        body = ObjectBody(
            mass=self.number(obj.get("mass", 0.0), "object.mass", ge=0.0),
            inertia=None if inertia is None else np.asarray(inertia, dtype=float),
            com=None if obj.get("com") is None else np.asarray(obj["com"], dtype=float),
        )
        planar = self.planar(d["planar"], "planar", gravity) if "planar" in d else None
        analyses = self.analyses(d, planar)
        return GraspSpec(
            name=d["name"], description=d.get("description", ""), source=self.file, text=text,
            sha256=hashlib.sha256(text.encode("utf-8")).hexdigest(), gravity=gravity, object=body,
            analyses=analyses, planar=planar,
        )

    def analyses(self, d: dict, planar: PlanarGrasp | None) -> dict:
        given = d.get("analyses")
        if given is None:
            return {name: {} for name in ANALYZER_NAMES if planar is not None}
        out = {}
        for name, opts in given.items():
            path = join_path("analyses", name)
            if name in ("sliding", "rolling") and planar is None:
                raise self.error(f"the {name} analyzer needs a 'planar' section", path)
            opts = dict(opts or {})
            if "weights" in opts:
                opts["weights"] = [self.number(v, join_path(join_path(path, "weights"), i), gt=0.0)
                                   for i, v in enumerate(opts["weights"])]
            for key in ("eigen_rtol", "equilibrium_rtol"):
                if key in opts:
                    opts[key] = self.number(opts[key], join_path(path, key), gt=0.0)
            out[name] = opts
        if not out:
            raise self.error("names no analyzer (expected one or more of: " + ", ".join(ANALYZER_NAMES) + ")",
                             "analyses")
        return out

    def planar(self, p: dict, path: str, gravity: np.ndarray) -> PlanarGrasp:
        if gravity.shape != (2,):
            raise self.error(f"a planar grasp needs a 2-component gravity [g_x, g_y], got {gravity.size}", "gravity")
        object_pose = self.transform(p.get("object_pose", []), join_path(path, "object_pose"))
        tol = dict(DEFAULT_REACH)
        for key, value in p.get("reach_tolerance", {}).items():
            tol[key] = self.number(value, join_path(join_path(path, "reach_tolerance"), key), gt=0.0)
        fingers = []
        names = set()
        for i, f in enumerate(p["fingers"]):
            fpath = join_path(join_path(path, "fingers"), i)
            finger = self.finger(f, fpath, object_pose, tol, default_name=str(i + 1))
            if finger.name in names:
                raise self.error(f"duplicate finger name {finger.name!r}", join_path(fpath, "name"))
            names.add(finger.name)
            fingers.append(finger)
        return PlanarGrasp(object_pose=object_pose, fingers=tuple(fingers), path=path)

    def finger(self, f: dict, path: str, object_pose: np.ndarray, tol: dict, default_name: str) -> PlanarFinger:
        defaults = f.get("joint_defaults", {})
        joints = []
        for j, jd in enumerate(f["joints"]):
            jpath = join_path(join_path(path, "joints"), j)
            joints.append(self.joint(jd, jpath, defaults, join_path(path, "joint_defaults")))
        tip = self.transform(f["tip"], join_path(path, "tip"))
        contact = self.contact(f["contact"], join_path(path, "contact"))
        chain_tip_in_base_frame0 = kin.chain_frames(np.eye(3), [jt.fixed for jt in joints])[-1] @ tip
        target = object_pose @ contact.fingertip_frame  # A_Lf^b required by the contact
        if "base" in f:
            base = self.transform(f["base"], join_path(path, "base"))
            reached = base @ chain_tip_in_base_frame0
            gap = np.linalg.norm(reached[:2, 2] - target[:2, 2])
            turn = abs(kin.angle(kin.inverse(target) @ reached))
            if gap > tol["position"] or turn > tol["angle"]:
                raise self.error(
                    f"the finger chain does not reach its contact frame: the fingertip frame is "
                    f"{gap:.3g} m and {turn:.3g} rad away from the contact (tolerance "
                    f"{tol['position']:g} m, {tol['angle']:g} rad; see planar.reach_tolerance, or omit "
                    f"'base' to place the base so that the chain meets its contact)", join_path(path, "contact"))
        else:
            base = target @ kin.inverse(chain_tip_in_base_frame0)
        return PlanarFinger(name=str(f.get("name", default_name)), base=base, joints=tuple(joints), tip=tip,
                            contact=contact, path=path)

    def joint(self, jd: dict, path: str, defaults: dict, dpath: str) -> Joint:
        def pick(key: str):
            if key in jd:
                return jd[key], join_path(path, key)
            if key in defaults:
                return defaults[key], join_path(dpath, key)
            return None, join_path(path, key)

        stiff, spath = pick("stiffness")
        if stiff is None:
            raise self.error("missing required field 'stiffness' (N·m/rad or N/m; or set "
                             "joint_defaults.stiffness for the finger)", path)
        damp, dp = pick("damping")
        mass, mp = pick("mass")
        com = jd.get("com", [0.0, 0.0])
        return Joint(
            kind=jd["type"],
            fixed=self.transform(jd.get("transform", []), join_path(path, "transform")),
            stiffness=self.number(stiff, spath, gt=0.0),
            damping=0.0 if damp is None else self.number(damp, dp, ge=0.0),
            mass=0.0 if mass is None else self.number(mass, mp, ge=0.0),
            com=np.array([self.number(c, join_path(join_path(path, "com"), k), "length") for k, c in enumerate(com)]),
            path=path,
        )

    def contact(self, c: dict, path: str) -> PlanarContact:
        has_o, has_f = "object_frame" in c, "fingertip_frame" in c
        if has_o == has_f:
            raise self.error("give exactly one of 'object_frame' (Σ_Lo on the object) or 'fingertip_frame' "
                             "(Σ_Lf in the object frame)" + (", not both" if has_o else ""), path)
        if has_o:
            frame = self.transform(c["object_frame"], join_path(path, "object_frame"))
        else:
            frame = self.transform(c["fingertip_frame"], join_path(path, "fingertip_frame")) @ np.diag([-1.0, -1.0, 1.0])
        ko = self.number(c["kappa_object"], join_path(path, "kappa_object"))
        kf = self.number(c["kappa_finger"], join_path(path, "kappa_finger"))
        if not ko + kf > 0:
            raise self.error(f"kappa_object + kappa_finger must be > 0 for a single-point contact, got "
                             f"{ko:g} + {kf:g} = {ko + kf:g} 1/m", join_path(path, "kappa_finger"))
        return PlanarContact(
            object_frame=frame, kappa_object=ko, kappa_finger=kf,
            normal_force=self.number(c["normal_force"], join_path(path, "normal_force"), gt=0.0),
            tangential_force=self.number(c.get("tangential_force", 0.0), join_path(path, "tangential_force")),
            path=path,
        )
