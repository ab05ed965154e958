"""Spec → model: the values, the defaults, and one clear error per kind of mistake."""

import copy

import numpy as np
import pytest
import yaml

from graspcli.errors import SpecError
from graspcli.spec import load_spec

from conftest import SPECS, mutate


def load_data(data: dict):
    return load_spec("variant.yaml", text=yaml.safe_dump(data, sort_keys=False))


def test_example1_loads_with_paper_values(example1_path):
    spec = load_spec(str(example1_path))
    right = spec.planar.fingers[0]
    assert [f.name for f in spec.planar.fingers] == ["right", "left"]
    assert len(right.joints) == 4 and all(j.stiffness == 10 for j in right.joints)
    assert spec.planar.object_pose[1, 2] == pytest.approx((1 + np.sqrt(3)) * 0.02, rel=1e-15)
    assert right.contact.wrench.tolist() == [-10.0, 0.0, 0.0]
    # Σ_Lf = A_tx(L_o) A_r(π) in the object frame, as in Table 1
    np.testing.assert_allclose(right.contact.fingertip_frame, [[-1, 0, 0.02], [0, -1, 0], [0, 0, 1]], atol=1e-15)
    assert len(spec.sha256) == 64


def test_omitted_base_is_placed_so_the_chain_meets_its_contact(example1_data):
    data = copy.deepcopy(example1_data)
    del data["planar"]["fingers"][0]["base"]
    spec = load_data(data)
    np.testing.assert_allclose(spec.planar.fingers[0].base[:2, 2], [0.025, 0.0], atol=1e-14)


F0 = ["planar", "fingers", 0]
CASES = [
    # (description, path, new value, expected field path, message fragment)
    ("unknown key with hint", F0 + ["joints", 1, "stifness"], 3, "planar.fingers[0].joints[1].stifness",
     "did you mean 'stiffness'"),
    ("missing field", F0 + ["contact", "normal_force"], KeyError, "planar.fingers[0].contact",
     "missing required field 'normal_force'"),
    ("wrong type", F0 + ["contact", "kappa_object"], [1, 2], "planar.fingers[0].contact.kappa_object",
     "expected a number or an expression string"),
    ("bad expression", F0 + ["contact", "kappa_object"], "100 + foo", "planar.fingers[0].contact.kappa_object",
     "unknown unit 'foo'"),
    ("negative stiffness", F0 + ["joints", 2, "stiffness"], -3, "planar.fingers[0].joints[2].stiffness",
     "must be > 0"),
    ("negative stiffness by expression", F0 + ["joints", 2, "stiffness"], "-3", "planar.fingers[0].joints[2].stiffness",
     "must be > 0"),
    ("curvature sum", F0 + ["contact", "kappa_finger"], -100, "planar.fingers[0].contact.kappa_finger",
     "kappa_object + kappa_finger must be > 0"),
    ("chain misses contact", F0 + ["base"], [{"tx": 0.026}], "planar.fingers[0].contact",
     "does not reach its contact"),
    ("bad joint type", F0 + ["joints", 0, "type"], "ball", "planar.fingers[0].joints[0].type", "expected one of"),
    ("bad step", F0 + ["tip", 0], {"tx": 0.02, "rz": 1}, "planar.fingers[0].tip[0]", "exactly one of"),
    ("format version", ["format_version"], 2, "format_version", "expected 1"),
    ("no stiffness anywhere", F0 + ["joint_defaults"], KeyError, "planar.fingers[0].joints[0]",
     "missing required field 'stiffness'"),
]


@pytest.mark.parametrize("desc, path, value, field, fragment", CASES, ids=[c[0] for c in CASES])
def test_invalid_spec_names_field_path_and_expectation(example1_data, desc, path, value, field, fragment):
    data = mutate(copy.deepcopy(example1_data), path, value)
    with pytest.raises(SpecError) as info:
        load_data(data)
    err = info.value
    assert err.path == field
    assert fragment in err.message
    assert err.file == "variant.yaml"
    assert err.line is not None


def test_contact_frame_given_both_ways_is_an_error(example1_data):
    data = copy.deepcopy(example1_data)
    data["planar"]["fingers"][0]["contact"]["object_frame"] = [{"tx": 0.02}]
    with pytest.raises(SpecError, match="exactly one of"):
        load_data(data)


def test_analyzer_named_without_its_model_section_is_an_error(example1_data):
    data = copy.deepcopy(example1_data)
    data["gravity"] = [0, 0, -9.8]
    data["object"]["mass"] = 1
    data["gravity_spring"] = {"cog": {"r": 0.1, "beta": 2.0}, "fingers": [
        {"stiffness": [100, 100, 100], "contact": {"r": 0.05, "alpha": a}, "displacement": [0.001, 0, 0]}
        for a in (0, 2.0944, 4.1888)]}
    del data["planar"]
    with pytest.raises(SpecError) as info:
        load_data(data)
    assert info.value.path == "analyses.sliding"


def test_a_spec_without_any_model_section_is_an_error():
    with pytest.raises(SpecError, match="no model section"):
        load_spec("x.yaml", text="format_version: 1\nname: x\n")


def test_a_tangential_force_leaves_sliding_out_of_the_default_analyzers(example1_data):
    data = copy.deepcopy(example1_data)
    del data["analyses"]
    data["planar"]["fingers"][0]["contact"]["tangential_force"] = 1.0
    # closure reads the fingers' contacts too, and runs by default beside the stiffness analyzers
    assert list(load_data(data).analyses) == ["rolling", "closure"]
    data["planar"]["fingers"][0]["contact"]["tangential_force"] = 0.0
    assert list(load_data(data).analyses) == ["sliding", "rolling", "closure"]


@pytest.mark.parametrize("source, fragment", [("does/not/exist.yaml", "no such file"), (str(SPECS), "is a directory")])
def test_missing_file_or_directory_is_a_spec_error(source, fragment):
    with pytest.raises(SpecError, match=fragment):
        load_spec(source)


def _with_object_inertia(value):
    data = yaml.safe_load((SPECS / "modal_three_finger_cylinder.yaml").read_text())
    data["object"]["inertia"] = value
    return load_spec("variant.yaml", text=yaml.safe_dump(data, sort_keys=False, allow_unicode=True))


def test_object_inertia_may_be_written_as_its_diagonal():
    from graspcli.pipeline import analyze

    full = load_spec(str(SPECS / "modal_three_finger_cylinder.yaml"))
    diagonal = _with_object_inertia([2.11667e-4, "9.0e-5", "2.11667e-4"])
    np.testing.assert_array_equal(diagonal.object.inertia, full.object.inertia)
    a, b = analyze(full)["modal"], analyze(diagonal)["modal"]
    assert a.attrs["margin"] == b.attrs["margin"]
    np.testing.assert_array_equal(a["roots/eigenvalues"].data, b["roots/eigenvalues"].data)


def test_object_inertia_mixing_rows_and_diagonal_entries_names_the_entry():
    with pytest.raises(SpecError, match=r"object\.inertia\[1\].*3 rows .* or as its diagonal") as exc:
        _with_object_inertia([[1e-4, 0, 0], 2e-4, [0, 0, 3e-4]])
    assert "variant.yaml" in str(exc.value)
