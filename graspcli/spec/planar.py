"""The ``planar`` section of the spec: a planar grasp by fingers with (redundant) joints.

Schema fragment, analyzer options (``sliding``, ``rolling``) and the builder of
:class:`graspcli.spec.model.PlanarGrasp`, with the checks JSON Schema cannot express:
κ_o + κ_f > 0, each finger chain meeting its contact frame, one way of giving a contact frame.

The builder is stackable (:mod:`graspcli.spec.stack`): every value-dependent check is a
``b.check`` and the leaves a sweep may stack — joint stiffness, damping, mass and link centre,
curvatures, contact forces, the reach tolerances — are computed with numpy, so a swept leaf comes
out as a (P,) array; frames stay one spec's (a swept transform step is built point by point).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from graspcli import kinematics as kin
from graspcli.limits import MAX_FINGERS, MAX_JOINTS
from graspcli.spec.fields import NAME, POINT2, TRANSFORM, obj, quantity
from graspcli.spec.load import join_path
from graspcli.spec.model import Joint, PlanarContact, PlanarFinger, PlanarGrasp

KEY = "planar"
STACKABLE = True  # the builder runs on swept (P,) leaves (graspcli.spec.stack)
DEFAULT_REACH = {"position": 1e-6, "angle": 1e-6}

JOINT = obj({
    "name": {"type": "string"},
    "type": {"enum": ["revolute", "prismatic"], "description": "Joint kind."},
    "transform": {**TRANSFORM, "description": "Fixed transform from the previous joint frame (or the "
                  "finger base) to this joint's frame, holding the joint's initial value. The joint "
                  "rotates about this frame's origin (revolute) or slides along its x-axis (prismatic)."},
    "stiffness": quantity("Joint spring gain s_a: N·m/rad (revolute) or N/m (prismatic); > 0.", exclusiveMinimum=0),
    "damping": quantity("Joint damping gain: N·m·s/rad or N·s/m; >= 0.", minimum=0),
    "mass": quantity("Mass of the link carried by this joint, kg; >= 0.", minimum=0),
    "com": {**POINT2, "description": "Centre of mass of the link in this joint's frame, m."},
}, ("type",), "A joint of the finger chain; stiffness may come from joint_defaults.")

CONTACT = obj({
    "object_frame": {**TRANSFORM, "description": "Contact frame Σ_Lo on the object surface, in the object "
                     "frame: x is the outward normal of the object, y the tangent."},
    "fingertip_frame": {**TRANSFORM, "description": "Fingertip contact frame Σ_Lf in the object frame "
                        "(as in the paper's tables: A_Lf^o); Σ_Lf is Σ_Lo turned by π. Give this or object_frame."},
    "kappa_object": quantity("Curvature of the object surface at the contact, 1/m (> 0 convex, 0 flat, < 0 concave)."),
    "kappa_finger": quantity("Curvature of the fingertip surface at the contact, 1/m."),
    "normal_force": quantity("Magnitude of the normal force with which the finger pushes, N; > 0.", exclusiveMinimum=0),
    "tangential_force": quantity("Tangential force f_y in Σ_Lf, N (pure rolling contact only)."),
}, ("kappa_object", "kappa_finger", "normal_force"), "The contact of the fingertip with the object (a hand "
   "finger's contact frame defaults to its fingertip).")

FINGER = obj({
    "name": NAME,
    "hand": {"type": "string", "minLength": 1, "description": "Instead of base, joints and tip: the finger of the "
             "spec's hand (hand.fingers[].name) whose URDF chain, all joint axes along the root link's z, is this "
             "planar finger; the contact frame defaults to its fingertip (docs/urdf.md)."},
    "base": {**TRANSFORM, "description": "Finger base frame A_i0^b in the base frame. Omit it to place the "
             "base so that the chain meets its contact."},
    "joint_defaults": obj({
        "stiffness": JOINT["properties"]["stiffness"], "damping": JOINT["properties"]["damping"],
        "mass": JOINT["properties"]["mass"]}, (), "Values used by every joint that does not set its own."),
    "joints": {"type": "array", "items": JOINT, "minItems": 1, "maxItems": MAX_JOINTS},
    "tip": {**TRANSFORM, "description": "Fingertip contact frame Σ_Lf in the last joint's frame (A_Lf^{iN})."},
    "contact": CONTACT,
}, ("contact",), "A finger: a serial chain of joints ending at a fingertip contact (joints and tip, or hand).")

SCHEMA = obj({
    "object_pose": {**TRANSFORM, "description": "Object frame in the base frame, A_o^b; the object's weight acts "
                    "at object.com (in this frame; default its origin)."},
    "fingers": {"type": "array", "items": FINGER, "minItems": 1, "maxItems": MAX_FINGERS},
    "reach_tolerance": obj({
        "position": quantity("m; default 1e-6.", exclusiveMinimum=0),
        "angle": quantity("rad; default 1e-6.", exclusiveMinimum=0)},
        (), "How closely each finger chain must meet its contact frame."),
}, ("fingers",), "A planar grasp by fingers with (redundant) joints: the sliding and rolling analyzers.")

OPTIONS = obj({
    "weights": {"description": "The weight matrix M of eq. (69) as its diagonal [m_x, m_y, m_ζ] (ε = M ε'), "
                "e.g. [0.001, 0.001, pi/180] for mm, mm, deg. Adds H_M = Mᵀ H M and its eigenvalues.",
                "type": "array", "items": {"type": ["number", "string"]}, "minItems": 3, "maxItems": 3},
    "eigen_rtol": quantity("An eigenvalue within rtol·max|λ| of zero counts as zero; default 1e-9.", exclusiveMinimum=0),
    "allow_unbalanced": {"type": "boolean", "description": "Analyze even when the grasp wrench G is not zero "
                         "(the verdict then describes a state that is not an equilibrium). Default false."},
    "equilibrium_rtol": quantity("|G| must be below this times the largest finger force (N); default 1e-6.", exclusiveMinimum=0),
}, (), "Options of the sliding / rolling analyzer.")


ANALYZER_OPTIONS = {"sliding": OPTIONS, "rolling": OPTIONS}


def default_analyzers(grasp: PlanarGrasp) -> tuple[str, ...]:
    """Both contact models, but only rolling when a finger carries a tangential force (which
    frictionless sliding cannot)."""
    if any(np.any(np.asarray(f.contact.tangential_force) != 0.0) for f in grasp.fingers):
        return ("rolling",)
    return ("sliding", "rolling")


def build_options(b, name: str, opts: dict, path: str) -> dict:
    """Options of the sliding/rolling analyzer with expressions evaluated."""
    opts = dict(opts)
    if "weights" in opts:
        opts["weights"] = [b.number(v, join_path(join_path(path, "weights"), i), gt=0.0)
                           for i, v in enumerate(opts["weights"])]
    for key in ("eigen_rtol", "equilibrium_rtol"):
        if key in opts:
            opts[key] = b.number(opts[key], join_path(path, key), gt=0.0)
    return opts


def contact_checks(rej, path: str, kappa_object, kappa_finger) -> None:
    """κ_o + κ_f > 0 at a single-point contact (1/m), on stacks; ``path`` is the contact's.
    ``rej``: anything with ``check(ok, path, message)`` — a Builder, a StackBuilder, Rejections."""
    ko, kf = np.broadcast_arrays(np.atleast_1d(np.asarray(kappa_object, float)),
                                 np.atleast_1d(np.asarray(kappa_finger, float)))
    total = ko + kf
    rej.check(total > 0, join_path(path, "kappa_finger"),
              lambda i: f"kappa_object + kappa_finger must be > 0 for a single-point contact, got "
                        f"{ko[i]:g} + {kf[i]:g} = {total[i]:g} 1/m")


def build(b, p: dict, path: str, common: dict) -> PlanarGrasp:
    """The validated planar grasp; ``common`` holds the spec's ``gravity`` and ``object``."""
    grasp = _Planar(b, common.get("hand")).planar(p, path, common["gravity"])
    com = common["object"].com
    if com is None:
        return grasp
    if com.shape[-1:] != (2,):  # (2,), or (P, 2) when swept
        raise b.error(f"a planar grasp takes a 2-component centre of mass [x, y] (m, object frame), got "
                      f"{com.shape[-1]} components", "object.com")
    return dataclasses.replace(grasp, object_com=com)


class _Planar:
    def __init__(self, b, hand=None):
        self.b = b
        self.hand = hand
        self.error = b.error
        self.number = b.number

    def planar(self, p: dict, path: str, gravity: np.ndarray) -> PlanarGrasp:
        if gravity.shape[-1:] != (2,):  # (2,), or (P, 2) when swept
            raise self.error(f"a planar grasp needs a 2-component gravity [g_x, g_y], got {gravity.shape[-1]}",
                             "gravity")
        object_pose = self.b.transform(p.get("object_pose", []), join_path(path, "object_pose"))
        tol = dict(DEFAULT_REACH)
        given = p.get("reach_tolerance", {})
        for key in DEFAULT_REACH:
            tpath = join_path(join_path(path, "reach_tolerance"), key)
            if key in given:
                tol[key] = self.number(given.get(key), tpath, gt=0.0)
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
        if "hand" in f:
            return self.hand_finger(f, path, object_pose, tol)
        for key in ("joints", "tip"):
            if key not in f:
                raise self.error(f"missing required field {key!r} (or name a hand finger: hand)", path)
        defaults = f.get("joint_defaults", {})
        joints = []
        for j, jd in enumerate(f["joints"]):
            jpath = join_path(join_path(path, "joints"), j)
            joints.append(self.joint(jd, jpath, defaults, join_path(path, "joint_defaults")))
        tip = self.b.transform(f["tip"], join_path(path, "tip"))
        contact = self.contact(f["contact"], join_path(path, "contact"))
        chain_tip_in_base_frame0 = kin.chain_frames(np.eye(3), [jt.fixed for jt in joints])[-1] @ tip
        target = object_pose @ contact.fingertip_frame  # A_Lf^b required by the contact
        if "base" in f:
            base = self.b.transform(f["base"], join_path(path, "base"))
            gap, turn = _reach(base @ chain_tip_in_base_frame0, target)
            self.reach_check(gap, turn, tol, join_path(path, "contact"), lambda i: (
                f"the finger chain does not reach its contact frame: the fingertip frame is "
                f"{gap:.3g} m and {turn:.3g} rad away from the contact (tolerance "
                f"{_at(tol['position'], i):g} m, {_at(tol['angle'], i):g} rad; see planar.reach_tolerance, or "
                f"omit 'base' to place the base so that the chain meets its contact)"))
        else:
            base = target @ kin.inverse(chain_tip_in_base_frame0)
        return PlanarFinger(name=str(f.get("name", default_name)), base=base, joints=tuple(joints), tip=tip,
                            contact=contact, path=path)

    def hand_finger(self, f: dict, path: str, object_pose: np.ndarray, tol: dict) -> PlanarFinger:
        """A planar finger from a hand chain: base, joints and tip from the URDF (graspcli.spec.hand), the
        contact frame from the fingertip unless given (then checked as a placed base is)."""
        hpath = join_path(path, "hand")
        if self.hand is None:
            raise self.error("names a hand finger, but the spec has no hand section (hand.urdf, hand.fingers)", hpath)
        hf = self.hand.finger(f["hand"])
        if hf is None:
            raise self.error(f"no finger {f['hand']!r} in hand.fingers (fingers: {', '.join(self.hand.names)})", hpath)
        for key in ("base", "joints", "tip", "joint_defaults"):
            if key in f:
                raise self.error(f"{key!r} comes from the hand's URDF chain for a hand finger (stiffness and damping "
                                 "from hand.joints and hand.joint_defaults)", join_path(path, key))
        try:
            base, fixed, tip = planar_chain(hf)
        except ValueError as exc:
            raise self.error(str(exc), hpath) from None
        joints = []
        for j, name in enumerate(hf.joint_names):
            stiff, damp = hf.stiffness[j], hf.damping[j]
            if stiff is None:
                raise self.error(f"no stiffness for joint {name!r} (set hand.joints.{name}.stiffness or "
                                 "hand.joint_defaults.stiffness)", hf.path)
            self.b.check(np.asarray(stiff[0]) > 0, stiff[1],
                         lambda i: f"a planar joint's stiffness must be > 0, got {_at(stiff[0], i):g}")
            joints.append(Joint(kind=hf.kinds[j], fixed=fixed[j], stiffness=stiff[0],
                                damping=0.0 if damp is None else damp[0], path=stiff[1]))
        reached = base @ kin.chain_frames(np.eye(3), fixed)[-1] @ tip  # Σ_Lf in the base frame
        c = dict(f["contact"])
        cpath = join_path(path, "contact")
        if "object_frame" not in c and "fingertip_frame" not in c:
            contact = self.contact({**c, "fingertip_frame": []}, cpath)
            contact = dataclasses.replace(contact, object_frame=kin.inverse(object_pose) @ reached
                                          @ np.diag([-1.0, -1.0, 1.0]))
        else:
            contact = self.contact(c, cpath)
            gap, turn = _reach(reached, object_pose @ contact.fingertip_frame)
            self.reach_check(gap, turn, tol, cpath, lambda i: (
                f"the hand's finger {hf.name!r} does not reach its contact frame: its fingertip frame "
                f"is {gap:.3g} m and {turn:.3g} rad away (tolerance {_at(tol['position'], i):g} m, "
                f"{_at(tol['angle'], i):g} rad; see planar.reach_tolerance, or omit the contact frame to take "
                "the fingertip's)"))
        return PlanarFinger(name=str(f.get("name", hf.name)), base=base, joints=tuple(joints), tip=tip,
                            contact=contact, path=path)

    def reach_check(self, gap: float, turn: float, tol: dict, path: str, message) -> None:
        """The fingertip frame within the reach tolerances (m, rad; swept tolerances are (P,))
        of its contact frame."""
        far = (gap > np.asarray(tol["position"])) | (turn > np.asarray(tol["angle"]))
        self.b.check(np.logical_not(far), path, message)

    def joint(self, jd: dict, path: str, defaults: dict, dpath: str) -> Joint:
        def pick(key: str):
            """The value and field path of ``key``: the joint's own, else the finger's default (None: neither)."""
            for d, p in ((jd, join_path(path, key)), (defaults, join_path(dpath, key))):
                if key in d:
                    return d.get(key), p
            return None, None

        stiff, spath = pick("stiffness")
        if spath is None:
            raise self.error("missing required field 'stiffness' (N·m/rad or N/m; or set "
                             "joint_defaults.stiffness for the finger)", path)
        damp, dp = pick("damping")
        mass, mp = pick("mass")
        com = jd.get("com", [0.0, 0.0])
        return Joint(
            kind=jd["type"],
            fixed=self.b.transform(jd.get("transform", []), join_path(path, "transform")),
            stiffness=self.number(stiff, spath, gt=0.0),
            damping=0.0 if dp is None else self.number(damp, dp, ge=0.0),
            mass=0.0 if mp is None else self.number(mass, mp, ge=0.0),
            com=self.b.vector(com, join_path(path, "com"), "length"),  # (2,), or (P, 2) when swept
            path=path,
        )

    def contact(self, c: dict, path: str) -> PlanarContact:
        has_o, has_f = "object_frame" in c, "fingertip_frame" in c
        if has_o == has_f:
            raise self.error("give exactly one of 'object_frame' (Σ_Lo on the object) or 'fingertip_frame' "
                             "(Σ_Lf in the object frame)" + (", not both" if has_o else ""), path)
        if has_o:
            frame = self.b.transform(c["object_frame"], join_path(path, "object_frame"))
        else:
            frame = self.b.transform(c["fingertip_frame"], join_path(path, "fingertip_frame")) @ np.diag([-1.0, -1.0, 1.0])
        ko = self.number(c["kappa_object"], join_path(path, "kappa_object"))
        kf = self.number(c["kappa_finger"], join_path(path, "kappa_finger"))
        contact_checks(self.b, path, ko, kf)
        return PlanarContact(
            object_frame=frame, kappa_object=ko, kappa_finger=kf,
            normal_force=self.number(c["normal_force"], join_path(path, "normal_force"), gt=0.0),
            tangential_force=self.number(c.get("tangential_force", 0.0), join_path(path, "tangential_force")),
            path=path,
        )


def _reach(reached: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    """How far (m, rad) the fingertip frame the chain reaches is from the contact's (both in the base frame)."""
    return float(np.linalg.norm(reached[:2, 2] - target[:2, 2])), abs(kin.angle(kin.inverse(target) @ reached))


def _at(value, i: int) -> float:
    """Point ``i``'s value of a leaf that may be stacked (P,) or one number."""
    return float(value[i]) if np.ndim(value) else float(value)


#: How far (in the rotation matrix's entries, or the axis's unit components) a frame or joint axis
#: may lean out of the plane and still count as planar.
PLANAR_TOL = 1e-9


def planar_chain(hf) -> tuple[np.ndarray, list[np.ndarray], np.ndarray]:
    """(base, joint frames with their values, tip) of a hand finger as planar transforms (3 × 3).

    The plane is the URDF root link's x–y plane: every frame of the chain must turn about z only,
    every revolute joint turn about ±z (a joint about −z turns by −q in the plane) and every
    prismatic joint slide within the plane; z offsets are dropped. A planar prismatic joint
    slides along its frame's x axis, so a slider's joint frame is turned by the angle β of its
    axis, and the next frame turned back by −β. The tip is the contact frame Σ_Lf: the fingertip
    link moved by contact_offset, its x along the contact normal (from the finger into the
    object). ValueError names the joint or frame that leaves the plane.
    """
    def planar(T: np.ndarray, what: str) -> np.ndarray:
        R = T[:3, :3]
        if abs(R[2, 2] - 1.0) > PLANAR_TOL or np.abs(R[2, :2]).max() > PLANAR_TOL:
            raise ValueError(f"{what} turns out of the root link's x–y plane (its z axis is "
                             f"({R[0, 2]:.4g} {R[1, 2]:.4g} {R[2, 2]:.4g})): not a planar finger")
        return kin.transform(R[:2, :2], T[:2, 3])

    c = hf.chain
    base = planar(hf.base, f"the base link of finger {hf.name!r}")
    fixed = []
    back = np.eye(3)  # turns the previous slider's frame back onto its link
    for j, joint in enumerate(c.joints):
        a = c.axes[j]
        origin = back @ planar(c.origins[j], f"the origin of joint {joint.name!r}")
        if joint.prismatic:
            if abs(a[2]) > PLANAR_TOL:
                raise ValueError(f"joint {joint.name!r} slides along ({a[0]:.4g} {a[1]:.4g} {a[2]:.4g}) in its frame, "
                                 "out of the root link's x–y plane: a planar finger's sliders move within the plane")
            beta = float(np.arctan2(a[1], a[0]))
            fixed.append(origin @ kin.a_r(beta) @ kin.a_t(hf.q[j], 0.0))
            back = kin.a_r(-beta)
        else:
            if abs(abs(a[2]) - 1.0) > PLANAR_TOL:
                raise ValueError(f"joint {joint.name!r} turns about ({a[0]:.4g} {a[1]:.4g} {a[2]:.4g}) in its frame, "
                                 "not about the root link's z axis: a planar finger needs every joint axis along ±z")
            fixed.append(origin @ kin.a_r(np.sign(a[2]) * hf.q[j]))
            back = np.eye(3)
    tip = back @ planar(c.tip, f"the fingertip link of {hf.name!r}") @ kin.a_t(hf.offset[0], hf.offset[1])
    n = hf.normal_local
    if n is None:
        raise ValueError(f"finger {hf.name!r} has no contact normal: give hand.fingers[].normal or a non-zero "
                         "contact_offset (its direction is the normal)")
    if abs(n[2]) > PLANAR_TOL:
        raise ValueError(f"the contact normal of {hf.name!r} ({n[0]:.4g} {n[1]:.4g} {n[2]:.4g}, fingertip frame) "
                         "leaves the plane")
    return base, fixed, tip @ kin.a_r(np.arctan2(n[1], n[0]))
