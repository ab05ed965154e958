"""The ``hand`` part of a spec (graspcli/spec/hand.py) and the sections that take its fingers:
the URDF forms of the examples give the examples' numbers, and every mistake is one clear
exit-2 error naming the field."""

from __future__ import annotations

import copy
import io
import shutil

import numpy as np
import pytest
import yaml
from rich.console import Console

from conftest import SPECS
from graspcli.analyzers import ANALYZERS
from graspcli.cli import Environment, run
from graspcli.spec import load_spec

MODAL_DH = SPECS / "modal_three_finger_cylinder.yaml"
MODAL_URDF = SPECS / "modal_urdf_three_finger_cylinder.yaml"
PLANAR_URDF = SPECS / "example1_urdf.yaml"
CLOSURE_URDF = SPECS / "closure_urdf_three_finger_cylinder.yaml"
HANDS = SPECS / "hands"


def arrays(group, prefix=""):
    for key, child in group.children.items():
        if hasattr(child, "children"):
            yield from arrays(child, prefix + key + "/")
        else:
            yield prefix + key, np.asarray(child.data)


def result(path_or_spec, analyzer):
    spec = load_spec(str(path_or_spec)) if not hasattr(path_or_spec, "sections") else path_or_spec
    return ANALYZERS[analyzer].analyze(spec, dict(spec.analyses.get(analyzer, {})))


def close(a, b, rtol=1e-12):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    assert np.max(np.abs(a - b)) <= rtol * np.max(np.abs(a)), np.max(np.abs(a - b)) / np.max(np.abs(a))


def variant(tmp_path, source, change) -> "pathlib.Path":  # noqa: F821
    """The spec at ``source`` changed by ``change(data)``, written beside a copy of specs/hands."""
    if not (tmp_path / "hands").exists():
        shutil.copytree(HANDS, tmp_path / "hands")
    data = yaml.safe_load(source.read_text())
    change(data)
    out = tmp_path / "variant.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


def validate(path) -> tuple[int, str]:
    env = Environment(stdout=Console(file=io.StringIO(), width=400), stderr=Console(file=io.StringIO(), width=400))
    code = run(["validate", str(path)], env)
    return code, env.stdout.file.getvalue() + env.stderr.file.getvalue()


# --- the URDF forms of the examples give the examples' numbers ----------------------------------


def test_the_urdf_cylinder_hand_gives_the_dh_specs_k_c_and_roots():
    dh, urdf = dict(arrays(result(MODAL_DH, "modal"))), dict(arrays(result(MODAL_URDF, "modal")))
    assert set(dh) == set(urdf)
    for key in ("matrices/K", "matrices/C", "matrices/I", "grasp/G", "grasp/J", "grasp/W", "roots/eigenvalues",
                "pairs/F", "response/q"):
        close(dh[key], urdf[key])


def test_the_urdf_cylinder_hand_takes_its_dampers_from_the_urdf_and_says_so():
    group = result(MODAL_URDF, "modal")
    assert "joint damping from its <dynamics damping> for a_j1, a_j2, a_j3, b_j1" in group.attrs["hand"]
    assert "hand" in group.attrs["summary_attrs"]


def test_hand_joint_gains_override_the_urdf_damping(tmp_path):
    def change(d):
        d["hand"]["joints"] = {"a_j1": {"damping": 0.5}}

    spec = load_spec(str(variant(tmp_path, MODAL_URDF, change)))
    C_theta = np.diag([0.5, 0.02, 0.02] + [0.02] * 6)
    G = dict(arrays(result(spec, "modal")))["grasp/G"]
    close(dict(arrays(result(spec, "modal")))["matrices/C"], G @ C_theta @ G.T)
    assert "a_j1" not in result(spec, "modal").attrs["hand"]


def test_the_urdf_example_1_gives_example_1s_h_and_verdicts():
    for name in ("sliding", "rolling"):
        ref, urdf = result(SPECS / "example1.yaml", name), result(PLANAR_URDF, name)
        a, b = dict(arrays(ref)), dict(arrays(urdf))
        close(a["grasp/stiffness"], b["grasp/stiffness"])  # H
        close(a["grasp/eigenvalues"], b["grasp/eigenvalues"])
        assert ref.attrs["verdict"] == urdf.attrs["verdict"]
        assert set(b) <= set(a)  # Example 1 asks rolling for weighted results too
        for key in b:  # every array: the same to 1e-12 of its scale (the wrench is zero up to rounding)
            if a[key].dtype.kind == "f" and a[key].size and key != "grasp/wrench":
                close(a[key], b[key])


def test_the_closure_contacts_from_the_hand_are_the_cylinders_points_and_inward_normals():
    spec = load_spec(str(CLOSURE_URDF))
    cs = spec.sections["contacts"]
    modal = load_spec(str(MODAL_DH)).sections["modal"]
    P = np.array([c.position for c in modal.contacts])
    np.testing.assert_allclose(cs.positions, P, rtol=0, atol=1e-15)
    np.testing.assert_allclose(cs.normals, -P / np.linalg.norm(P, axis=1, keepdims=True), rtol=0, atol=1e-15)
    assert cs.names == ("A", "B", "C")
    assert result(spec, "closure").attrs["stable"]


def test_the_object_pose_moves_the_object_frame_not_the_numbers(tmp_path):
    """The hand's root moved by X (a fixed joint above the palm) and hand.object_pose = X: the
    same grasp seen from another root, so the same K and C."""
    text = (HANDS / "three_finger_cylinder.urdf").read_text().replace(
        '<link name="palm"/>', '<link name="world"/><link name="palm"/><joint name="mount" type="fixed">'
        '<parent link="world"/><child link="palm"/><origin xyz="0.3 -0.2 0.5" rpy="0.4 -0.7 1.1"/></joint>')
    (tmp_path / "moved.urdf").write_text(text)

    def change(d):
        d["hand"]["urdf"] = "moved.urdf"
        d["hand"]["object_pose"] = {"position": [0.3, -0.2, 0.5],
                                    "orientation": [{"rz": 1.1}, {"ry": -0.7}, {"rx": 0.4}]}

    moved = dict(arrays(result(variant(tmp_path, MODAL_URDF, change), "modal")))
    ref = dict(arrays(result(MODAL_URDF, "modal")))
    for key in ("matrices/K", "matrices/C", "roots/eigenvalues"):
        close(ref[key], moved[key], rtol=1e-10)


def test_a_wrist_joint_above_the_fingers_base_places_it_at_its_value(tmp_path):
    """A moving joint between the root and a finger's `from` link: the finger's base follows it."""
    text = (HANDS / "three_finger_cylinder.urdf").read_text().replace(
        '<link name="palm"/>', '<link name="world"/><link name="palm"/><joint name="wrist" type="revolute">'
        '<parent link="world"/><child link="palm"/><axis xyz="0 1 0"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')
    (tmp_path / "wrist.urdf").write_text(text)

    def change(d):
        d["hand"]["urdf"] = "wrist.urdf"
        d["hand"]["joint_values"]["wrist"] = 0.3
        d["hand"]["object_pose"] = {"orientation": [{"ry": 0.3}]}  # the object turns with the palm

    spec = load_spec(str(variant(tmp_path, MODAL_URDF, change)))
    moved = dict(arrays(result(spec, "modal")))
    ref = dict(arrays(result(MODAL_URDF, "modal")))
    for key in ("matrices/K", "matrices/C", "roots/eigenvalues"):
        close(ref[key], moved[key], rtol=1e-10)
    assert spec.sections["modal"].contacts[0].finger.n_joints == 3  # the wrist places, it is not a finger joint


# --- the hand's own checks ------------------------------------------------------------------------


def drop(d, *keys):
    for k in keys:
        d["hand"]["joint_values"].pop(k)


@pytest.mark.parametrize("change, where, words", [
    (lambda d: d["hand"]["joint_values"].update(a_j9=0.1), "hand.joint_values.a_j9",
     "no joint 'a_j9' in"),
    (lambda d: d["hand"]["joint_values"].update(a_tip_joint=0.1), "hand.joint_values.a_tip_joint",
     "joint 'a_tip_joint' is fixed: it has no value"),
    (lambda d: d["hand"]["joint_values"].update(a_j2="200 deg"), "hand.joint_values.a_j2",
     "beyond the joint's <limit> [-3.14159, 3.14159] rad"),
    (lambda d: drop(d, "b_j2", "c_j3"), "hand.joint_values", "no value for joint 'b_j2' (and 1 more: c_j3)"),
    (lambda d: d["hand"]["fingers"][1].update({"to": "b_tpi"}), "hand.fingers[1].to",
     "no link 'b_tpi' in"),
    (lambda d: d["hand"]["fingers"][1].update({"from": "a_link1"}), "hand.fingers[1].to",
     "the chain does not connect: link 'b_tip' does not lie below 'a_link1'"),
    (lambda d: d["hand"]["fingers"][1].update({"to": "palm"}), "hand.fingers[1].to",
     "the chain from 'palm' to 'palm' has no moving joint"),
    (lambda d: d["hand"]["fingers"][1].update({"name": "A"}), "hand.fingers[1].name", "duplicate finger name 'A'"),
    (lambda d: d["hand"]["joints"].update({"a_j7": {"stiffness": 1}}) if "joints" in d["hand"]
     else d["hand"].update(joints={"a_j7": {"stiffness": 1}}), "hand.joints.a_j7", "no moving joint 'a_j7'"),
    (lambda d: d["hand"].pop("joint_defaults"), "hand.fingers[0]",
     "source 'joints' needs the joint stiffness K_θ of every joint (hand.joints.<joint>.stiffness or "
     "hand.joint_defaults.stiffness)"),
    (lambda d: d["hand"].update(joint_defaults={}, joints={"a_j1": {"stiffness": 3}}), "hand.fingers[0]",
     "no stiffness for joint 'a_j2' of the hand's finger 'A'"),
    (lambda d: d["modal"].update(contacts=[{"name": "A", "finger": {"hand": "Z"}}]), "modal.contacts[0].finger.hand",
     "no finger 'Z' in hand.fingers (fingers: A, B, C)"),
    (lambda d: d["modal"].update(contacts=[{"name": "A", "finger": {"hand": "A", "tip": [0, 0, 0]}}]),
     "modal.contacts[0].finger.tip", "belongs to a D–H or Jacobian finger"),
    (lambda d: d["modal"].update(contacts=[{"name": "A", "position": [0, 0, 0], "finger": {"hand": "A"}}]),
     "modal.contacts[0].position", "does not reach this contact: its fingertip (with contact_offset) is 0.03 m"),
])
def test_a_hand_mistake_is_one_exit_2_error_naming_the_field(tmp_path, change, where, words):
    def strict(d):
        d["hand"]["strict_limits"] = True
        change(d)

    code, out = validate(variant(tmp_path, MODAL_URDF, strict))
    assert code == 2, out
    assert f"{where}: " in out and words in out, out
    assert "Traceback" not in out


def test_a_joint_beyond_its_limit_is_a_note_without_strict_limits(tmp_path):
    def change(d):
        d["hand"]["strict_limits"] = False
        d["hand"]["joint_values"]["a_j2"] = "200 deg"

    code, out = validate(variant(tmp_path, MODAL_URDF, change))
    assert code == 0, out
    assert "note: hand.joint_values.a_j2: 3.49066 rad lies beyond the joint's <limit>" in out, out


def test_missing_joint_values_are_zero_with_a_note_unless_require_all(tmp_path):
    def change(d):
        d["hand"]["require_all"] = False
        drop(d, "a_j1")

    path = variant(tmp_path, MODAL_URDF, change)
    code, out = validate(path)
    assert code == 0 and "joints without a value in hand.joint_values are at 0: a_j1" in out, out
    spec = load_spec(str(path))
    assert spec.notes and "a_j1" in result(spec, "modal").attrs.get("hand", "") + " ".join(spec.notes)


# --- planar fingers from a URDF -------------------------------------------------------------------


def replace_urdf(tmp_path, old: str, new: str) -> None:
    shutil.copytree(HANDS, tmp_path / "hands", dirs_exist_ok=True)
    p = tmp_path / "hands" / "example1_two_fingers.urdf"
    text = p.read_text()
    assert old in text
    p.write_text(text.replace(old, new, 1))


@pytest.mark.parametrize("old, new, words", [
    ('<origin xyz="0.02 0 0"/> <axis xyz="0 0 1"/>', '<origin xyz="0.02 0 0"/> <axis xyz="0 1 0"/>',
     "joint 'right_j2' turns about (0 1 0) in its frame, not about the root link's z axis"),
    ('<origin xyz="0.02 0 0"/> <axis xyz="0 0 1"/>', '<origin xyz="0.02 0 0" rpy="0.2 0 0"/> <axis xyz="0 0 1"/>',
     "the origin of joint 'right_j2' turns out of the root link's x–y plane"),
    ('name="right_j3" type="revolute"', 'name="right_j3" type="prismatic"',
     "joint 'right_j3' slides along (0 0 1) in its frame, out of the root link's x–y plane"),
])
def test_a_urdf_chain_that_is_not_planar_is_an_error_naming_the_joint(tmp_path, old, new, words):
    replace_urdf(tmp_path, old, new)
    code, out = validate(variant(tmp_path, PLANAR_URDF, lambda d: None))
    assert code == 2, out
    assert "planar.fingers[0].hand: " in out and words in out, out


def test_a_joint_about_minus_z_turns_the_other_way_and_gives_the_same_h(tmp_path):
    replace_urdf(tmp_path, '<origin xyz="0.02 0 0"/> <axis xyz="0 0 1"/>',
                 '<origin xyz="0.02 0 0"/> <axis xyz="0 0 -1"/>')

    def change(d):
        d["hand"]["joint_values"]["right_j2"] = "-pi/6"

    got = dict(arrays(result(variant(tmp_path, PLANAR_URDF, change), "rolling")))
    ref = dict(arrays(result(PLANAR_URDF, "rolling")))
    close(ref["grasp/stiffness"], got["grasp/stiffness"])


def test_a_given_planar_contact_frame_is_checked_against_the_fingertip(tmp_path):
    def change(d):
        d["planar"]["fingers"][0]["contact"]["fingertip_frame"] = [{"tx": 0.021}, {"rz": "pi"}]

    code, out = validate(variant(tmp_path, PLANAR_URDF, change))
    assert code == 2 and "planar.fingers[0].contact: the hand's finger 'right' does not reach" in out, out

    def exact(d):
        d["planar"]["fingers"][0]["contact"]["fingertip_frame"] = [{"tx": 0.02}, {"rz": "pi"}]

    assert validate(variant(tmp_path, PLANAR_URDF, exact))[0] == 0


def test_planar_hand_fingers_refuse_their_own_chain_fields(tmp_path):
    def change(d):
        d["planar"]["fingers"][0]["joints"] = [{"type": "revolute"}]

    code, out = validate(variant(tmp_path, PLANAR_URDF, change))
    assert code == 2 and "planar.fingers[0].joints: 'joints' comes from the hand's URDF chain" in out, out


def test_a_planar_finger_without_joints_or_hand_names_what_is_missing(tmp_path):
    def change(d):
        d["planar"]["fingers"][0].pop("hand")

    code, out = validate(variant(tmp_path, PLANAR_URDF, change))
    assert code == 2 and "planar.fingers[0]: missing required field 'joints' (or name a hand finger: hand)" in out


# --- closure contacts from a URDF -----------------------------------------------------------------


def test_closure_hand_contacts_refuse_a_second_position_and_planar_sets_need_in_plane_normals(tmp_path):
    def both(d):
        d["contacts"]["points"][0]["position"] = [0, 0, 0]

    code, out = validate(variant(tmp_path, CLOSURE_URDF, both))
    assert code == 2 and "contacts.points[0].position: 'position' comes from the hand finger 'A'" in out, out

    def planar(d):
        d["contacts"]["dimension"] = "planar"
        d["hand"]["fingers"][0]["normal"] = [1, 0, 0]
        d["hand"]["object_pose"] = {"orientation": [{"rx": "90 deg"}]}  # the cylinder's x–z plane → x–y

    assert validate(variant(tmp_path, CLOSURE_URDF, planar))[0] == 0

    def tilted(d):
        planar(d)
        d["hand"]["fingers"][1]["normal"] = [1, 1, 0]  # the tip y axis lies along the cylinder axis

    code, out = validate(variant(tmp_path, CLOSURE_URDF, tilted))
    assert code == 2 and "contacts.points[1].hand: the contact normal of hand finger 'B' leaves the x–y plane" in out


def test_a_hand_finger_without_a_normal_cannot_make_a_closure_contact(tmp_path):
    def change(d):
        d["hand"]["fingers"][2].pop("normal")

    code, out = validate(variant(tmp_path, CLOSURE_URDF, change))
    assert code == 2 and "hand.fingers[2]: finger 'C' has no contact normal" in out, out


def test_a_section_naming_a_hand_finger_without_a_hand_is_an_error(tmp_path):
    def change(d):
        d.pop("hand")

    code, out = validate(variant(tmp_path, CLOSURE_URDF, change))
    assert code == 2 and "contacts.points[0].hand: names a hand finger, but the spec has no hand section" in out


# --- a random hand through the spec layer, against Pinocchio --------------------------------------


def random_hand(rng, fingers: int = 3, inertial: bool = False) -> str:
    """A wrist joint, then fingers of random revolute/prismatic/fixed joints branching from a palm;
    with ``inertial``, every link has a random <inertial> and some carry a fixed side link."""
    def vec(v):
        return " ".join(repr(float(x)) for x in v)

    def link(name):
        if not inertial:
            return f'<link name="{name}"/>'
        A = rng.normal(size=(3, 3))
        I = (1e-4 * (A @ A.T + 0.1 * np.eye(3))).tolist()
        return (f'<link name="{name}"><inertial><origin xyz="{vec(rng.uniform(-0.03, 0.03, 3))}" '
                f'rpy="{vec(rng.uniform(-3, 3, 3))}"/><mass value="{float(rng.uniform(0.01, 0.1))!r}"/>'
                f'<inertia ixx="{I[0][0]!r}" ixy="{I[0][1]!r}" ixz="{I[0][2]!r}" iyy="{I[1][1]!r}" '
                f'iyz="{I[1][2]!r}" izz="{I[2][2]!r}"/></inertial></link>')

    def joint(name, kind, parent, child):
        axis = rng.normal(size=3)
        return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                f'<origin xyz="{vec(rng.uniform(-0.05, 0.05, 3))}" rpy="{vec(rng.uniform(-3, 3, 3))}"/>'
                f'<axis xyz="{vec(axis / np.linalg.norm(axis))}"/>'
                + ('<limit lower="-9" upper="9" effort="1" velocity="1"/>' if kind != "fixed" else "") + "</joint>")

    links, joints = ["world", "palm"], [joint("wrist", "revolute", "world", "palm")]
    for f in range(fingers):
        parent = "palm"
        for k in range(int(rng.integers(2, 6))):
            kind = rng.choice(["revolute", "revolute", "prismatic", "fixed"])
            child = f"f{f}_l{k}"
            joints.append(joint(f"f{f}_j{k}", kind, parent, child))
            links.append(child)
            if inertial and k % 2:  # a side link fixed to this one: carried by the same joint
                joints.append(joint(f"f{f}_side{k}", "fixed", child, f"f{f}_side{k}"))
                links.append(f"f{f}_side{k}")
            parent = child
        links.append(f"f{f}_tip")
        joints.append(joint(f"f{f}_tipj", "fixed", parent, f"f{f}_tip"))
    return ('<?xml version="1.0"?><robot name="random_hand">' + "".join(link(n) for n in links)
            + "".join(joints) + "</robot>")


@pytest.mark.parametrize("seed", range(6))
def test_a_random_hands_contact_points_and_jacobians_match_pinocchio(tmp_path, seed):
    pin = pytest.importorskip("pinocchio")
    from graspcli.analyzers.modal_models import finger_jacobian
    from graspcli.chains import rpy_rotation

    rng = np.random.default_rng(100 + seed)
    text = random_hand(rng)
    (tmp_path / "hand.urdf").write_text(text)
    model = pin.buildModelFromXML(text)
    data = model.createData()
    q = rng.uniform(-1.5, 1.5, model.nq)
    names = [model.names[i] for i in range(1, model.njoints)]
    offsets = rng.uniform(-0.02, 0.02, (3, 3))
    X_pos, X_rpy = rng.uniform(-0.1, 0.1, 3), rng.uniform(-3, 3, 3)
    spec_text = yaml.safe_dump({
        "format_version": 1, "name": "random-hand",
        "object": {"mass": 0.1, "inertia": [1e-4, 1e-4, 1e-4]},
        "hand": {"urdf": "hand.urdf", "require_all": True,
                 "joint_values": {n: float(q[model.joints[model.getJointId(n)].idx_q]) for n in names},
                 "joint_defaults": {"stiffness": 1.0},
                 "object_pose": {"position": X_pos.tolist(),
                                 "orientation": [{"rz": float(X_rpy[2])}, {"ry": float(X_rpy[1])},
                                                 {"rx": float(X_rpy[0])}]},
                 "fingers": [{"name": f"f{f}", "from": "palm", "to": f"f{f}_tip",
                              "contact_offset": offsets[f].tolist()} for f in range(3)]},
        "modal": {"source": "joints"}})
    (tmp_path / "s.yaml").write_text(spec_text)
    spec = load_spec(str(tmp_path / "s.yaml"))
    pin.forwardKinematics(model, data, q)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    R_X = rpy_rotation(X_rpy)
    for f, contact in enumerate(spec.sections["modal"].contacts):
        fid = model.getFrameId(f"f{f}_tip")
        oMf = data.oMf[fid]
        p_world = oMf.translation + oMf.rotation @ offsets[f]
        np.testing.assert_allclose(contact.position, R_X.T @ (p_world - X_pos), rtol=0, atol=1e-12)
        J6 = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        r = oMf.rotation @ offsets[f]
        Jv = J6[:3] - np.cross(r, J6[3:].T).T  # velocity of the offset point: v + ω × r
        chain = spec.sections["modal"].contacts[f].finger
        cols = [model.joints[model.getJointId(n)].idx_v
                for n in names if n.startswith(f"f{f}_")]  # this finger's moving joints, base to tip
        assert chain.n_joints == len(cols)
        np.testing.assert_allclose(finger_jacobian(chain), R_X.T @ Jv[:, cols], rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_a_random_hands_finger_joint_space_inertia_from_urdf_inertials_matches_pinocchio(tmp_path, seed):
    """M_θ of each finger (eq. 37) from the URDF's <inertial>s, side links fixed to a finger link
    merged into it: the finger's block of Pinocchio's CRBA mass matrix."""
    pin = pytest.importorskip("pinocchio")
    from graspcli.analyzers.modal_models import finger_joint_inertia

    rng = np.random.default_rng(200 + seed)
    text = random_hand(rng, inertial=True)
    (tmp_path / "hand.urdf").write_text(text)
    model = pin.buildModelFromXML(text)
    data = model.createData()
    q = rng.uniform(-1.5, 1.5, model.nq)
    names = [model.names[i] for i in range(1, model.njoints)]
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({
        "format_version": 1, "name": "random-hand", "object": {"mass": 0.1, "inertia": [1e-4, 1e-4, 1e-4]},
        "hand": {"urdf": "hand.urdf", "joint_defaults": {"stiffness": 1.0},
                 "joint_values": {n: float(q[model.joints[model.getJointId(n)].idx_q]) for n in names},
                 "fingers": [{"name": f"f{f}", "from": "palm", "to": f"f{f}_tip"} for f in range(3)]},
        "modal": {"source": "joints"}}))
    spec = load_spec(str(tmp_path / "s.yaml"))
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    for f, contact in enumerate(spec.sections["modal"].contacts):
        cols = [model.joints[model.getJointId(n)].idx_v for n in names if n.startswith(f"f{f}_")]
        np.testing.assert_allclose(finger_joint_inertia(contact.finger), M[np.ix_(cols, cols)], rtol=0,
                                   atol=1e-12 * np.abs(M).max())


def random_planar_hand(rng, n: int) -> tuple[str, list[str]]:
    """One chain of n joints in the x–y plane: revolute about ±z, prismatic along in-plane axes,
    fixed; origins turned about z only, with z offsets (dropped by the planar projection).
    (URDF text, the moving joints' names)."""
    def vec(v):
        return " ".join(repr(float(x)) for x in v)

    links, joints, parent, moving = ["base"], [], "base", []
    for k in range(n):
        kind = rng.choice(["revolute", "prismatic", "fixed"]) if k else "revolute"
        if kind != "fixed":
            moving.append(f"j{k}")
        if kind == "prismatic":
            b = rng.uniform(-np.pi, np.pi)
            axis = [np.cos(b), np.sin(b), 0.0]
        else:
            axis = [0.0, 0.0, rng.choice([1.0, -1.0])]
        xyz = [*rng.uniform(-0.03, 0.03, 2), rng.uniform(-0.01, 0.01)]
        joints.append(f'<joint name="j{k}" type="{kind}"><parent link="{parent}"/><child link="l{k}"/>'
                      f'<origin xyz="{vec(xyz)}" rpy="0 0 {float(rng.uniform(-3, 3))!r}"/><axis xyz="{vec(axis)}"/>'
                      '</joint>')
        links.append(f"l{k}")
        parent = f"l{k}"
    return ('<robot name="planar">' + "".join(f'<link name="{x}"/>' for x in links) + "".join(joints)
            + "</robot>"), moving


@pytest.mark.parametrize("seed", range(8))
def test_a_random_planar_chain_gives_the_3d_fingertip_frame_and_jacobian_in_the_plane(tmp_path, seed):
    """planar_chain against the spatial chain it projects: Σ_Lf's position and x axis (the normal)
    and the planar body Jacobian of Σ_Lf (kinematics.finger_jacobian) against the spatial point
    Jacobian (graspcli.spatial.point_jacobian) seen in Σ_Lf; a joint about −z has the opposite sign."""
    from graspcli import kinematics as kin
    from graspcli.spatial import point_jacobian
    from graspcli.spec import hand as hand_section
    from graspcli.spec.build import Builder
    from graspcli.spec.load import parse_yaml
    from graspcli.spec.planar import planar_chain

    rng = np.random.default_rng(300 + seed)
    n = int(rng.integers(2, 8))
    urdf, moving = random_planar_hand(rng, n)
    (tmp_path / "p.urdf").write_text(urdf)
    offset = [*map(float, rng.uniform(-0.01, 0.01, 2)), 0.004]
    text = yaml.safe_dump({"hand": {"urdf": "p.urdf", "joint_values": {k: float(rng.uniform(-1, 1)) for k in moving},
                                    "fingers": [{"name": "f", "from": "base", "to": f"l{n - 1}",
                                                 "contact_offset": offset,
                                                 "normal": [*map(float, rng.normal(size=2)), 0]}]}})
    doc = parse_yaml(text, str(tmp_path / "s.yaml"))
    hf = hand_section.build(Builder(doc, str(tmp_path / "s.yaml")), doc.data["hand"]).fingers[0]
    assert hf.joint_names == tuple(moving)
    base, fixed, tip = planar_chain(hf)
    frames2 = kin.chain_frames(base, fixed)
    tip2 = frames2[-1] @ tip
    F = hf.frames[-1]
    np.testing.assert_allclose(tip2[:2, 2], F[:2, 3], rtol=0, atol=1e-14)
    np.testing.assert_allclose(tip2[:2, 0], hf.normal[:2], rtol=0, atol=1e-14)
    J2 = kin.finger_jacobian(frames2, tip2, np.array([k == "prismatic" for k in hf.kinds]))
    Jv, Jw = point_jacobian(hf.frames, np.zeros(3), hf.chain.prismatic)
    sign = np.where(hf.chain.prismatic, 1.0, np.sign(hf.chain.axes[:, 2]))
    R = tip2[:2, :2]
    np.testing.assert_allclose(J2[:2], R.T @ Jv[:2] * sign, rtol=0, atol=1e-14)
    np.testing.assert_allclose(J2[2], Jw[2] * sign, rtol=0, atol=1e-14)
