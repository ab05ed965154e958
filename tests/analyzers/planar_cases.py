"""Planar grasp cases for the sliding/rolling verification tests (a helper module, not tests).

* :func:`model_to_referee` turns a loaded :class:`GraspSpec` into the dict format of the
  independent brute-force referee ``tests/referee/planar_energy.py``.
* ``CASES`` maps a case name to a builder returning the spec as plain data (the YAML
  structure); :func:`case_text` dumps it, :func:`load_case` loads it through the package's
  spec loader.  Builders return fresh dicts so that tests may perturb a value (a curvature, a
  joint stiffness) and rebuild the spec text.

Equilibria are constructed with our own statics, not the package's matrices: the finger
pushes on the object with F = −f_n n + f_t t at the contact point c (object frame; n, t the
x- and y-axis of Σ_Lo), its wrench on the object is G_i = −(F, c × F), the object's is
G_o = (−m_o R_oᵀ g, 0); the unknown forces are solved from G_o + Σ G_i = 0.

Units: m, rad, N, N·m, kg.
"""

from __future__ import annotations

import copy
import math
import os
import sys

import functools

import numpy as np
import yaml

from graspcli.spec import load_spec

try:  # the referee lives in tests/referee (a package inside the `tests` namespace)
    from tests.referee import planar_energy as referee  # noqa: F401
except ImportError:  # pragma: no cover - run from another working directory
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from referee import planar_energy as referee  # noqa: F401

EXAMPLE1_PATH = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                             "specs", "example1.yaml")
GRAVITY = [0.0, -9.81]


# --------------------------------------------------------------------------------------------
# GraspSpec -> referee dict

def model_to_referee(spec) -> dict:
    """The referee's grasp dict for ``spec.planar`` (see tests/referee/planar_energy.py)."""
    grasp = spec.planar
    fingers = []
    for f in grasp.fingers:
        c = f.contact
        fingers.append({
            "name": f.name,
            "base": np.array(f.base, dtype=float),
            "joints": [{"fixed": np.array(j.fixed, dtype=float), "type": j.kind,
                        "stiffness": float(j.stiffness), "mass": float(j.mass),
                        "com": tuple(float(v) for v in j.com)} for j in f.joints],
            "tip": np.array(f.tip, dtype=float),
            "object_frame": np.array(c.object_frame, dtype=float),
            "kappa_o": float(c.kappa_object),
            "kappa_f": float(c.kappa_finger),
            "force": (-float(c.normal_force), float(c.tangential_force)),
        })
    return {
        "fingers": fingers,
        "object_pose": np.array(grasp.object_pose, dtype=float),
        "object_mass": float(spec.object.mass),
        "object_com": tuple(float(v) for v in grasp.object_com),
        "gravity": tuple(float(v) for v in np.asarray(spec.gravity, float)[:2]),
    }


# --------------------------------------------------------------------------------------------
# Spec builders

def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def finger(name, *, contact, kinds, links, angles, tip_angle, lf, stiffness, kappa_o, kappa_f,
           masses=None, coms=None, normal_force=1.0, tangential_force=0.0):
    """One finger as spec data.

    ``contact = (cx, cy, theta)``: Σ_Lo at (cx, cy) in the object frame with its x-axis (the
    object's outward normal) at angle theta.  Joint j's fixed transform is
    ``[tx links[j-1]], rz angles[j]`` (joint 0: ``rz angles[0]``); the tip is
    ``tx links[-1], rz tip_angle, tx lf`` so the last segment runs along x_Lf, into the object.
    The base is omitted: the loader places it so that the chain meets its contact.
    """
    n = len(kinds)
    assert len(links) == n and len(angles) == n and len(stiffness) == n
    joints = []
    for j in range(n):
        tr = [{"rz": float(angles[j])}] if j == 0 else [{"tx": float(links[j - 1])}, {"rz": float(angles[j])}]
        jd = {"type": kinds[j], "transform": tr, "stiffness": float(stiffness[j])}
        if masses is not None:
            jd["mass"] = float(masses[j])
            jd["com"] = [float(v) for v in (coms[j] if coms is not None else (links[j] / 2, 0.0))]
        joints.append(jd)
    cx, cy, th = contact
    return {
        "name": name,
        "joints": joints,
        "tip": [{"tx": float(links[-1])}, {"rz": float(tip_angle)}, {"tx": float(lf)}],
        "contact": {
            "object_frame": [{"t": [float(cx), float(cy)]}, {"rz": float(th)}],
            "kappa_object": float(kappa_o),
            "kappa_finger": float(kappa_f),
            "normal_force": float(normal_force),
            "tangential_force": float(tangential_force),
        },
        "_contact": (float(cx), float(cy), float(th)),  # removed before dumping
    }


def contact_through(P, theta: float, dist: float) -> tuple[float, float, float]:
    """Σ_Lo with outward normal at angle theta on the line {x·n = dist}, placed so that its
    normal passes through the point P (object frame)."""
    P = np.asarray(P, float)
    n = np.array([math.cos(theta), math.sin(theta)])
    c = P + (dist - P @ n) * n
    return (float(c[0]), float(c[1]), float(theta))


def gravity_point(object_pose_angle: float, offset: float) -> np.ndarray:
    """The point ``offset`` below the object centre along gravity, in the object frame: contact
    normals through it balance the weight's moment (the weight's line passes through it)."""
    g = np.asarray(GRAVITY, float)
    return offset * (_rot(object_pose_angle).T @ g) / np.linalg.norm(g)


def grasp(name, fingers, *, object_pose=(0.0, 0.0, 0.0), object_mass=0.0, gravity=(0.0, 0.0),
          analyses=("sliding", "rolling"), description=""):
    """A whole spec as data; ``object_pose = (x, y, ζ)``."""
    x, y, z = object_pose
    return {
        "format_version": 1,
        "name": name,
        "description": description,
        "gravity": [float(v) for v in gravity],
        "object": {"mass": float(object_mass)},
        "planar": {"object_pose": [{"t": [float(x), float(y)]}, {"rz": float(z)}], "fingers": fingers},
        "analyses": {a: {} for a in analyses},
        "_object_pose": (float(x), float(y), float(z)),
    }


def solve_forces(d: dict, unknowns) -> dict:
    """Set the forces listed in ``unknowns`` [(finger index, "normal_force" | "tangential_force")]
    so that G_o + Σ G_i = 0 (our own statics, see the module docstring); returns ``d``."""
    m = d["object"]["mass"]
    g = np.asarray(d["gravity"], float)
    R_o = _rot(d["_object_pose"][2])
    g_o = R_o.T @ g
    c_o = np.asarray(d["object"].get("com", (0.0, 0.0)), float)
    # G_o = (−m g_o, −m c_o × g_o): the weight at the centre of mass; Σ (F_i, c_i × F_i) must equal it
    rhs = np.concatenate([-m * g_o, [-m * (c_o[0] * g_o[1] - c_o[1] * g_o[0])]])

    def push_wrench(k, fn, ft):
        cx, cy, th = d["planar"]["fingers"][k]["_contact"]
        n = np.array([math.cos(th), math.sin(th)])
        t = np.array([-math.sin(th), math.cos(th)])
        F = -fn * n + ft * t
        return np.array([F[0], F[1], cx * F[1] - cy * F[0]])

    known = np.zeros(3)
    for k, f in enumerate(d["planar"]["fingers"]):
        c = dict(f["contact"])
        for _, key in [u for u in unknowns if u[0] == k]:
            c[key] = 0.0
        known += push_wrench(k, c["normal_force"], c["tangential_force"])
    A = np.zeros((3, len(unknowns)))
    for col, (k, key) in enumerate(unknowns):
        A[:, col] = push_wrench(k, 1.0, 0.0) if key == "normal_force" else push_wrench(k, 0.0, 1.0)
    sol, *_ = np.linalg.lstsq(A, rhs - known, rcond=None)
    resid = A @ sol - (rhs - known)
    assert np.abs(resid).max() <= 1e-12 * max(1.0, np.abs(rhs - known).max()), resid
    for (k, key), v in zip(unknowns, sol):
        d["planar"]["fingers"][k]["contact"][key] = float(v)
    for f in d["planar"]["fingers"]:
        assert f["contact"]["normal_force"] > 0, f["name"]
    return d


def strip_private(d: dict) -> dict:
    out = copy.deepcopy(d)
    out.pop("_object_pose", None)
    for f in out.get("planar", {}).get("fingers", []):
        f.pop("_contact", None)
    return out


def case_text(d: dict) -> str:
    """The YAML text of a spec given as data."""
    return yaml.safe_dump(strip_private(d), sort_keys=False, default_flow_style=None, width=100)


def load_data(d: dict, name: str = "case.yaml"):
    return load_spec(name, text=case_text(d))


# --------------------------------------------------------------------------------------------
# The cases

def example1() -> dict:
    """specs/example1.yaml as data (paper Example 1: two 4-revolute-joint fingers)."""
    with open(EXAMPLE1_PATH, encoding="utf-8") as fh:
        d = yaml.safe_load(fh)
    return d


def example1_unbalanced() -> dict:
    """Example 1 with the right finger pushing 12 N instead of 10 N: G = (2, 0, 0) ≠ 0,
    analyzed with allow_unbalanced (H is still the Hessian of the reduced energy)."""
    d = example1()
    d["name"] = "example-1-unbalanced"
    d["planar"]["fingers"][0]["contact"]["normal_force"] = 12
    d["analyses"] = {"sliding": {"allow_unbalanced": True}, "rolling": {"allow_unbalanced": True}}
    return d


def three_finger_flat_prismatic() -> dict:
    """Three fingers, no gravity: a [P, R, R, R] finger on a flat face (κ_o = 0), an exactly
    3-joint finger on a flat face, a 4-revolute finger on a convex face.  The three normals
    meet at a point P off the object centre (needed for equilibrium without tangential
    forces); the normal forces are solved from the balance."""
    P = np.array([0.003, -0.002])
    normals = [math.radians(-20.0), math.radians(95.0), math.radians(215.0)]
    dists = [0.02, 0.025, 0.022]

    def contact_on_face(th, dist):
        return contact_through(P, th, dist)

    f1 = finger("prism", contact=contact_on_face(normals[0], dists[0]),
                kinds=["prismatic", "revolute", "revolute", "revolute"],
                links=[0.03, 0.025, 0.02, 0.015], angles=[0.0, 0.5, 0.3, 0.25], tip_angle=0.15,
                lf=0.006, stiffness=[400.0, 8.0, 6.0, 5.0], kappa_o=0.0, kappa_f=150.0, normal_force=6.0)
    f2 = finger("three", contact=contact_on_face(normals[1], dists[1]),
                kinds=["revolute"] * 3, links=[0.03, 0.025, 0.02], angles=[0.0, -0.6, -0.4],
                tip_angle=-0.3, lf=0.005, stiffness=[12.0, 9.0, 7.0], kappa_o=0.0, kappa_f=200.0)
    f3 = finger("conv", contact=contact_on_face(normals[2], dists[2]),
                kinds=["revolute"] * 4, links=[0.025, 0.022, 0.02, 0.018], angles=[0.0, 0.4, 0.35, 0.3],
                tip_angle=0.2, lf=0.005, stiffness=[10.0, 10.0, 8.0, 6.0], kappa_o=80.0, kappa_f=120.0)
    d = grasp("three-finger-flat-prismatic", [f1, f2, f3], object_pose=(0.01, 0.07, 0.2),
              description="three fingers, prismatic joint, flat faces, zero gravity")
    return solve_forces(d, [(1, "normal_force"), (2, "normal_force")])


def gravity_concave_redundant() -> dict:
    """Gravity (0, −9.81), object mass 0.08 kg, link masses; three fingers: a 5-revolute
    finger (two redundant joints) on a concave face (κ_o = −40 < 0, κ_o + κ_f > 0), a
    [R, P, R, R] finger on a flat face, an exactly 3-joint finger on a convex face.  The
    object is turned by 0.3 rad.  The normals meet at a point on the weight's line of action
    (4 mm below the centre), the 5-joint finger pushes 5 N, the other two normal forces are
    solved from the balance."""
    m = 0.03
    zeta = 0.3
    P = gravity_point(zeta, 0.004)
    f1 = finger("five", contact=contact_through(P, math.radians(175.0), 0.021),
                kinds=["revolute"] * 5, links=[0.025, 0.022, 0.02, 0.018, 0.015],
                angles=[0.0, -0.35, -0.3, -0.3, -0.25], tip_angle=-0.2, lf=0.005,
                stiffness=[6.0, 5.0, 4.0, 3.0, 2.5], kappa_o=-40.0, kappa_f=250.0,
                masses=[m, m, 0.8 * m, 0.6 * m, 0.5 * m], normal_force=5.0)
    f2 = finger("prism", contact=contact_through(P, math.radians(10.0), 0.02),
                kinds=["revolute", "prismatic", "revolute", "revolute"], links=[0.03, 0.025, 0.02, 0.015],
                angles=[0.0, 0.45, 0.35, 0.3], tip_angle=0.2, lf=0.006,
                stiffness=[8.0, 300.0, 5.0, 4.0], kappa_o=0.0, kappa_f=180.0,
                masses=[m, 1.2 * m, 0.7 * m, 0.5 * m],
                coms=[(0.015, 0.002), (0.012, -0.001), (0.01, 0.0), (0.008, 0.001)])
    f3 = finger("three", contact=contact_through(P, math.radians(-100.0), 0.019),
                kinds=["revolute"] * 3, links=[0.03, 0.025, 0.02], angles=[0.0, 0.5, 0.4],
                tip_angle=0.3, lf=0.005, stiffness=[9.0, 7.0, 5.0], kappa_o=120.0, kappa_f=150.0,
                masses=[m, 0.8 * m, 0.5 * m])
    d = grasp("gravity-concave-redundant", [f1, f2, f3], object_pose=(0.005, 0.08, zeta),
              object_mass=0.08, gravity=GRAVITY,
              description="gravity, link and object masses, concave face, 5-joint finger")
    return solve_forces(d, [(1, "normal_force"), (2, "normal_force")])


def offset_com() -> dict:
    """:func:`gravity_concave_redundant` with the object's centre of mass 6 mm above the object
    frame's origin along the vertical: the weight's line of action (and so the balance) is
    unchanged, but its moment now changes with ζ (H_o[ζ, ζ] = m g_oᵀ c < 0, a top-heavy object)."""
    d = gravity_concave_redundant()
    d["name"] = "offset-com"
    d["object"]["com"] = [float(v) for v in gravity_point(d["_object_pose"][2], -0.006)]
    return d


def offset_com_sideways() -> dict:
    """:func:`gravity_concave_redundant` with the centre of mass 5 mm off the vertical through
    the origin: the weight now has a moment (G_o[ζ] ≠ 0) the frictionless contacts cannot
    balance, so the analyses run with ``allow_unbalanced``; G and H are still the energy's."""
    d = gravity_concave_redundant()
    d["name"] = "offset-com-sideways"
    d["object"]["com"] = [0.005, 0.002]
    d["analyses"] = {a: {"allow_unbalanced": True} for a in d["analyses"]}
    return d


def rolling_tangential() -> dict:
    """Rolling only: two fingers hold a 0.1 kg object against gravity by tangential forces.
    A 4-revolute finger on a concave face (κ_o = −30) and a 5-joint [R, R, P, R, R] finger on a
    convex face, both with link masses; f_n of the left finger is 6 N, f_n of the right and
    both f_t are solved from the balance."""
    m = 0.025
    f1 = finger("left", contact=(-0.02, 0.002, math.radians(178.0)),
                kinds=["revolute"] * 4, links=[0.025, 0.022, 0.02, 0.016], angles=[0.0, -0.4, -0.35, -0.3],
                tip_angle=-0.2, lf=0.005, stiffness=[7.0, 6.0, 5.0, 4.0], kappa_o=-30.0, kappa_f=200.0,
                masses=[m, m, 0.7 * m, 0.5 * m], normal_force=6.0)
    f2 = finger("right", contact=(0.021, -0.001, math.radians(-4.0)),
                kinds=["revolute", "revolute", "prismatic", "revolute", "revolute"],
                links=[0.025, 0.022, 0.02, 0.018, 0.015], angles=[0.0, 0.35, 0.3, 0.3, 0.25],
                tip_angle=0.2, lf=0.005, stiffness=[8.0, 7.0, 250.0, 5.0, 4.0], kappa_o=90.0, kappa_f=160.0,
                masses=[m, m, m, 0.6 * m, 0.5 * m])
    d = grasp("rolling-tangential", [f1, f2], object_pose=(0.0, 0.075, -0.1), object_mass=0.1,
              gravity=GRAVITY, analyses=("rolling",),
              description="tangential forces under rolling, concave face, prismatic joint, gravity")
    return solve_forces(d, [(1, "normal_force"), (0, "tangential_force"), (1, "tangential_force")])


def two_joint() -> dict:
    """A 2-revolute finger (under sliding one internal freedom: the null-space path) opposite a
    4-revolute finger, no gravity, normals through the object centre."""
    f1 = finger("short", contact=(0.018, 0.0, 0.0), kinds=["revolute"] * 2, links=[0.035, 0.03],
                angles=[0.0, 0.5], tip_angle=0.4, lf=0.006, stiffness=[15.0, 10.0],
                kappa_o=60.0, kappa_f=150.0, normal_force=5.0)
    f2 = finger("long", contact=(-0.018, 0.0, math.pi), kinds=["revolute"] * 4,
                links=[0.025, 0.022, 0.02, 0.018], angles=[0.0, -0.4, -0.35, -0.3], tip_angle=-0.2,
                lf=0.005, stiffness=[10.0, 8.0, 6.0, 5.0], kappa_o=60.0, kappa_f=200.0, normal_force=5.0)
    d = grasp("two-joint", [f1, f2], object_pose=(0.0, 0.06, 0.0),
              description="a 2-joint finger against a 4-joint finger")
    return solve_forces(d, [(1, "normal_force")])


def two_joint_gravity() -> dict:
    """A 2-joint [R, P] finger with link masses (null-space path with S_g), a 4-revolute and
    an exactly 3-joint finger, object mass 0.05 kg under gravity; the normals meet on the
    weight's line of action, the 4-joint finger pushes 4 N, the other two are solved."""
    m = 0.02
    zeta = 0.15
    P = gravity_point(zeta, 0.003)
    f1 = finger("rp", contact=contact_through(P, math.radians(8.0), 0.019), kinds=["revolute", "prismatic"],
                links=[0.035, 0.03], angles=[0.0, 0.6], tip_angle=0.3, lf=0.006, stiffness=[12.0, 350.0],
                kappa_o=50.0, kappa_f=150.0, masses=[m, 1.5 * m])
    f2 = finger("four", contact=contact_through(P, math.radians(172.0), 0.02), kinds=["revolute"] * 4,
                links=[0.025, 0.022, 0.02, 0.018], angles=[0.0, -0.4, -0.35, -0.3], tip_angle=-0.2,
                lf=0.005, stiffness=[9.0, 8.0, 6.0, 5.0], kappa_o=50.0, kappa_f=200.0,
                masses=[m, m, 0.7 * m, 0.5 * m], normal_force=4.0)
    f3 = finger("three", contact=contact_through(P, math.radians(-95.0), 0.02), kinds=["revolute"] * 3,
                links=[0.03, 0.025, 0.02], angles=[0.0, 0.5, 0.4], tip_angle=0.3, lf=0.005,
                stiffness=[9.0, 7.0, 5.0], kappa_o=0.0, kappa_f=220.0, masses=[m, 0.8 * m, 0.5 * m])
    d = grasp("two-joint-gravity", [f1, f2, f3], object_pose=(0.002, 0.07, zeta), object_mass=0.05,
              gravity=GRAVITY, description="a 2-joint [R, P] finger with masses under gravity")
    return solve_forces(d, [(0, "normal_force"), (2, "normal_force")])


def prismatic_mixed_gravity() -> dict:
    """Gravity, object turned by −0.25 rad, link masses with off-axis centres: a 5-joint
    [P, P, R, R, R] finger (prismatic first joints) with a concave fingertip (κ_f = −50,
    κ_o = 200), a [R, P, P, R] finger whose two slides are parallel (the null space of J is
    (0, 1, −1, 0): rows 1 and N of I − J⁺J vanish, so the default basis must skip them) on a
    concave face (κ_o = −20), and a 3-revolute finger on a flat face; normal forces solved."""
    m = 0.02
    zeta = -0.25
    P = gravity_point(zeta, 0.005)
    f1 = finger("pp", contact=contact_through(P, math.radians(6.0), 0.02),
                kinds=["prismatic", "prismatic", "revolute", "revolute", "revolute"],
                links=[0.02, 0.02, 0.022, 0.02, 0.015], angles=[0.0, 0.6, 0.3, 0.3, 0.25], tip_angle=0.2,
                lf=0.005, stiffness=[300.0, 200.0, 6.0, 5.0, 4.0], kappa_o=200.0, kappa_f=-50.0,
                masses=[m, m, m, 0.6 * m, 0.5 * m],
                coms=[(0.01, 0.003), (0.01, -0.002), (0.011, 0.001), (0.01, 0.0), (0.007, 0.001)],
                normal_force=4.0)
    f2 = finger("parallel", contact=contact_through(P, math.radians(178.0), 0.021),
                kinds=["revolute", "prismatic", "prismatic", "revolute"], links=[0.025, 0.02, 0.02, 0.018],
                angles=[0.0, -0.4, 0.0, -0.5], tip_angle=-0.3, lf=0.005, stiffness=[9.0, 300.0, 250.0, 6.0],
                kappa_o=-20.0, kappa_f=150.0, masses=[m, m, 0.7 * m, 0.5 * m])
    f3 = finger("three", contact=contact_through(P, math.radians(-90.0), 0.02), kinds=["revolute"] * 3,
                links=[0.03, 0.025, 0.02], angles=[0.0, 0.5, 0.4], tip_angle=0.3, lf=0.005,
                stiffness=[9.0, 7.0, 5.0], kappa_o=0.0, kappa_f=220.0, masses=[m, 0.8 * m, 0.5 * m])
    d = grasp("prismatic-mixed-gravity", [f1, f2, f3], object_pose=(0.0, 0.07, zeta), object_mass=0.06,
              gravity=GRAVITY, description="prismatic first joints, parallel slides, concave fingertip")
    return solve_forces(d, [(1, "normal_force"), (2, "normal_force")])


def one_joint_sliding() -> dict:
    """Sliding only: a single revolute joint (α_o, α_f and q fixed by ε: no internal freedom)
    opposite a 4-revolute finger, no gravity.  Under rolling the 1-joint finger is
    over-constrained (a clear error, tested separately)."""
    f1 = finger("one", contact=(0.02, 0.0, 0.0), kinds=["revolute"], links=[0.04], angles=[0.0],
                tip_angle=0.5, lf=0.005, stiffness=[20.0], kappa_o=30.0, kappa_f=100.0, normal_force=3.0)
    f2 = finger("four", contact=(-0.02, 0.0, math.pi), kinds=["revolute"] * 4,
                links=[0.025, 0.022, 0.02, 0.018], angles=[0.0, -0.4, -0.35, -0.3], tip_angle=-0.2,
                lf=0.005, stiffness=[10.0, 8.0, 6.0, 5.0], kappa_o=30.0, kappa_f=200.0, normal_force=3.0)
    d = grasp("one-joint-sliding", [f1, f2], object_pose=(0.0, 0.065, 0.0), analyses=("sliding",),
              description="a 1-joint finger under sliding")
    return solve_forces(d, [(1, "normal_force")])


CASES = {
    "example1": example1,
    "example1_unbalanced": example1_unbalanced,
    "three_finger_flat_prismatic": three_finger_flat_prismatic,
    "gravity_concave_redundant": gravity_concave_redundant,
    "rolling_tangential": rolling_tangential,
    "offset_com": offset_com,
    "offset_com_sideways": offset_com_sideways,
    "two_joint": two_joint,
    "two_joint_gravity": two_joint_gravity,
    "prismatic_mixed_gravity": prismatic_mixed_gravity,
    "one_joint_sliding": one_joint_sliding,
}


def case_data(name: str) -> dict:
    return CASES[name]()


def load_case(name: str):
    """The GraspSpec of case ``name`` (through the package's spec loader)."""
    if name == "example1":
        return load_spec(EXAMPLE1_PATH)
    return load_data(case_data(name), f"{name}.yaml")


def contacts_of(d: dict) -> list[str]:
    """The contact models a case is analyzed under: sliding only without tangential forces."""
    contacts = [c for c in ("sliding", "rolling") if c in d.get("analyses", {"sliding": 0, "rolling": 0})]
    has_ft = any(float(f["contact"].get("tangential_force", 0.0) or 0.0) != 0.0 for f in d["planar"]["fingers"])
    return [c for c in contacts if not (c == "sliding" and has_ft)]


def case_contacts() -> list[tuple[str, str]]:
    return [(name, c) for name in CASES for c in contacts_of(case_data(name))]


def options_of(spec, contact: str) -> dict:
    return dict(spec.analyses.get(contact, {}))


def rel_dev(actual, expected, scale=None) -> float:
    """max |actual − expected| relative to the largest |entry| of ``expected`` (or ``scale``)."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    s = np.abs(expected).max() if scale is None else scale
    return float(np.abs(actual - expected).max() / s)


@functools.lru_cache(maxsize=None)
def package(case: str, contact: str):
    """(spec, result group) of one case under one contact model, computed once per session."""
    from graspcli.analyzers import rolling, sliding

    spec = load_case(case)
    analyze = {"sliding": sliding.analyze, "rolling": rolling.analyze}[contact]
    return spec, analyze(spec, options_of(spec, contact))
