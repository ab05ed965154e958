"""Reading URDF files (graspcli/spec/urdf.py): the kinematic tree, and every hostile or broken
file an exit-2 error through ``graspcli validate`` naming the file and the element."""

from __future__ import annotations

import io

import numpy as np
import pytest
from rich.console import Console

from graspcli.cli import Environment, run
from graspcli.errors import SpecError
from graspcli.limits import MAX_URDF_BYTES, MAX_URDF_ELEMENTS
from graspcli.spec.urdf import ChainError, chain, parse_urdf

JOINT = ('<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
         '<origin xyz="0.1 0 0" rpy="0 0 0.5"/><axis xyz="0 0 1"/>'
         '<limit lower="-1" upper="1" effort="1" velocity="1"/><dynamics damping="0.3"/></joint>')


def two_links(extra: str = "", kind: str = "revolute") -> str:
    return ('<?xml version="1.0"?><robot name="r"><link name="palm"/><link name="tip"/>'
            + JOINT.format(name="j1", kind=kind, parent="palm", child="tip") + extra + "</robot>")


SPEC = """format_version: 1
name: hostile
object: {{mass: 0.1}}
hand:
  urdf: hand.urdf
  fingers: [{{name: f, from: palm, to: tip, normal: [1, 0, 0]}}]
contacts:
  dimension: spatial
  points: [{{hand: f}}, {{position: [0, 0, 0.02], normal: [0, 0, -1]}}]
"""


def validate(tmp_path, urdf: str | bytes) -> tuple[int, str]:
    (tmp_path / "hand.urdf").write_bytes(urdf.encode() if isinstance(urdf, str) else urdf)
    spec = tmp_path / "s.yaml"
    spec.write_text(SPEC.format())
    env = Environment(stdout=Console(file=io.StringIO(), width=400), stderr=Console(file=io.StringIO(), width=400))
    code = run(["validate", str(spec)], env)
    return code, env.stdout.file.getvalue() + env.stderr.file.getvalue()


def test_a_two_link_file_gives_its_tree_origin_axis_limit_and_damping():
    robot = parse_urdf(two_links().encode(), "r.urdf")
    assert robot.root == "palm" and robot.links == ("palm", "tip")
    j = robot.joints["j1"]
    assert (j.kind, j.parent, j.child, j.lower, j.upper, j.damping) == ("revolute", "palm", "tip", -1.0, 1.0, 0.3)
    np.testing.assert_allclose(j.origin[:3, 3], [0.1, 0, 0])
    np.testing.assert_allclose(j.origin[:2, :2], [[np.cos(0.5), -np.sin(0.5)], [np.sin(0.5), np.cos(0.5)]])


def test_the_axis_defaults_to_x_and_is_normalised():
    text = ('<robot name="r"><link name="a"/><link name="b"/><link name="c"/>'
            '<joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint>'
            '<joint name="k" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="0 3 4"/></joint></robot>')
    robot = parse_urdf(text.encode(), "r.urdf")
    np.testing.assert_array_equal(robot.joints["j"].axis, [1, 0, 0])
    np.testing.assert_allclose(robot.joints["k"].axis, [0, 0.6, 0.8])
    assert robot.joints["j"].lower is None  # continuous: no limits


def test_fixed_joints_fold_into_the_next_origin_and_the_tip():
    text = ('<robot name="r"><link name="a"/><link name="b"/><link name="c"/><link name="d"/>'
            '<joint name="f1" type="fixed"><parent link="a"/><child link="b"/><origin xyz="1 0 0"/></joint>'
            '<joint name="j" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0 2 0"/>'
            '<axis xyz="0 0 1"/></joint>'
            '<joint name="f2" type="fixed"><parent link="c"/><child link="d"/><origin xyz="0 0 3"/></joint></robot>')
    c = chain(parse_urdf(text.encode(), "r.urdf"), "a", "d")
    assert c.names == ("j",) and [j.name for j in c.fixed] == ["f1", "f2"]
    np.testing.assert_allclose(c.origins[0][:3, 3], [1, 2, 0])
    np.testing.assert_allclose(c.tip[:3, 3], [0, 0, 3])


def test_a_chain_that_does_not_connect_names_both_links():
    text = two_links('<link name="other"/>' + JOINT.format(name="j2", kind="revolute", parent="palm", child="other"))
    robot = parse_urdf(text.encode(), "r.urdf")
    with pytest.raises(ChainError, match="does not connect: link 'other' does not lie below 'tip'"):
        chain(robot, "tip", "other")
    with pytest.raises(ChainError, match="no link 'tpi'.*did you mean 'tip'"):
        chain(robot, "palm", "tpi")


def test_a_mimic_joint_in_a_chain_is_refused_clearly():
    text = two_links('<link name="t2"/><joint name="j2" type="revolute"><parent link="tip"/><child link="t2"/>'
                     '<axis xyz="0 0 1"/><mimic joint="j1" multiplier="1"/></joint>')
    with pytest.raises(ChainError, match="joint 'j2' mimics joint 'j1': coupled joints are not supported"):
        chain(parse_urdf(text.encode(), "r.urdf"), "palm", "t2")


BILLION_LAUGHS = ('<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol">'
                  + "".join(f'<!ENTITY lol{i} "{("&lol%s;" % (i - 1 if i > 1 else "")) * 10}">' for i in range(1, 10))
                  + ']><robot name="&lol9;"><link name="palm"/></robot>')
EXTERNAL = ('<?xml version="1.0"?><!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
            '<robot name="&x;"><link name="palm"/></robot>')
EXTERNAL_DTD = '<?xml version="1.0"?><!DOCTYPE robot SYSTEM "http://example.invalid/robot.dtd"><robot/>'


@pytest.mark.parametrize("text, words", [
    (BILLION_LAUGHS, "declares a document type"),
    (EXTERNAL, "declares a document type"),
    (EXTERNAL_DTD, "declares a document type"),
    ("<robot name='r'><link name='palm'/>", "not well-formed XML"),
    ("<robo name='r'/>", "expected a <robot> element at the top, got <robo>"),
    (two_links().replace('<link name="palm"/>', ""), "joint 'j1' <parent link='palm'>: the file declares no link"),
    (two_links().replace('<parent link="palm"/>', ""),
     "joint 'j1': needs exactly one <parent link='…'> (missing parent)"),
    (two_links(JOINT.format(name="j2", kind="revolute", parent="tip", child="palm")),
     "loop in the kinematic tree"),
    (two_links('<link name="x"/>' + JOINT.format(name="j2", kind="revolute", parent="x", child="tip")),
     "link 'tip' is already the child of joint 'j1'"),
    (two_links('<link name="island"/>'), "have no parent joint: a URDF is one tree"),
    (two_links().replace('xyz="0 0 1"', 'xyz="0 0 0"'), "joint 'j1' <axis>: the axis must not be zero"),
    (two_links().replace('xyz="0.1 0 0"', 'xyz="0.1 nan 0"'), "joint 'j1' <origin xyz='0.1 nan 0'>: expected 3 finite"),
    (two_links().replace('rpy="0 0 0.5"', 'rpy="0 0.5"'), "<origin rpy='0 0.5'>: expected 3 finite numbers"),
    (two_links(kind="screw"), "joint 'j1': unknown type 'screw'"),
    (two_links().replace('lower="-1"', 'lower="2"'), "joint 'j1' <limit>: lower 2 > upper 1"),
    (two_links().replace('damping="0.3"', 'damping="-1"'), "<dynamics damping>: must be >= 0"),
    (two_links(JOINT.format(name="j1", kind="fixed", parent="tip", child="palm")), "joint 'j1': declared twice"),
])
def test_a_hostile_or_broken_urdf_is_an_exit_2_error_naming_the_file_and_element(tmp_path, text, words):
    code, out = validate(tmp_path, text)
    assert code == 2, out
    assert "hand.urdf" in out and words in out, out
    assert "Traceback" not in out


def test_a_urdf_beyond_the_size_limit_is_refused_without_reading_it_all(tmp_path):
    code, out = validate(tmp_path, two_links().encode() + b" " * (MAX_URDF_BYTES + 1))
    assert code == 2 and f"larger than {MAX_URDF_BYTES:,} bytes" in out, out


def test_a_urdf_beyond_the_element_limit_is_refused(tmp_path):
    many = "".join("<x/>" for _ in range(MAX_URDF_ELEMENTS + 1))
    code, out = validate(tmp_path, two_links(f"<gazebo>{many}</gazebo>"))
    assert code == 2 and f"more than {MAX_URDF_ELEMENTS:,} elements" in out, out


def test_a_missing_urdf_file_or_a_folder_is_an_exit_2_error(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text(SPEC.format())
    env = Environment(stdout=Console(file=io.StringIO(), width=400), stderr=Console(file=io.StringIO(), width=400))
    assert run(["validate", str(spec)], env) == 2
    assert "hand.urdf: no such URDF file" in env.stdout.file.getvalue()
    (tmp_path / "hand.urdf").mkdir()
    assert run(["validate", str(spec)], env) == 2
    assert "is a directory" in env.stdout.file.getvalue()


def test_package_uris_are_ignored_with_a_note(tmp_path):
    mesh = ('<link name="m"><visual><geometry><mesh filename="package://hand/meshes/m.stl"/></geometry></visual>'
            '</link>' + JOINT.format(name="jm", kind="fixed", parent="palm", child="m"))
    code, out = validate(tmp_path, two_links(mesh))
    assert code == 0, out
    assert "note:" in out and "1 package:// mesh URI(s) ignored" in out, out


def test_the_parser_refuses_entities_itself_not_only_through_the_cli():
    with pytest.raises(SpecError, match="document type"):
        parse_urdf(BILLION_LAUGHS.encode(), "b.urdf")


@pytest.mark.parametrize("name", ["bad\x00name.urdf", "x" * 5000 + ".urdf", "/dev/null"])
def test_an_unusable_urdf_path_is_an_exit_2_error(tmp_path, name):
    spec = tmp_path / "s.yaml"
    spec.write_text(SPEC.format().replace("urdf: hand.urdf", f"urdf: {name!r}".replace("'", '"')
                                          if "\x00" not in name else 'urdf: "bad\\0name.urdf"'))
    env = Environment(stdout=Console(file=io.StringIO(), width=400), stderr=Console(file=io.StringIO(), width=400))
    assert run(["validate", str(spec)], env) == 2, env.stdout.file.getvalue() + env.stderr.file.getvalue()
    assert "Traceback" not in env.stderr.file.getvalue()


def test_a_chain_of_more_joints_than_the_limit_is_refused(tmp_path):
    from graspcli.limits import MAX_JOINTS

    n = MAX_JOINTS + 1
    links = "".join(f'<link name="l{k}"/>' for k in range(n + 1))
    joints = "".join(JOINT.format(name=f"j{k}", kind="revolute", parent=f"l{k}", child=f"l{k + 1}") for k in range(n))
    (tmp_path / "hand.urdf").write_text(f'<robot name="long">{links}{joints}</robot>')
    spec = tmp_path / "s.yaml"
    spec.write_text(SPEC.format().replace("from: palm, to: tip", f"from: l0, to: l{n}"))
    env = Environment(stdout=Console(file=io.StringIO(), width=400), stderr=Console(file=io.StringIO(), width=400))
    assert run(["validate", str(spec)], env) == 2
    assert f"has {n} moving joints, more than {MAX_JOINTS}" in env.stdout.file.getvalue()
