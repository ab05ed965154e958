"""JSON result trees: the documented shape, exact round trip, strict non-finite handling."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from graspcli import FORMAT_VERSION
from graspcli.errors import ResultFileError
from graspcli.io.jsonio import result_from_json, result_to_json
from graspcli.results import Group, stiffness_units

# A helper module beside this file (on sys.path under pytest's default import mode).
from result_trees import assert_same_tree, make_sample_tree


def test_json_of_earlier_versions_with_nan_strings_still_reads_back():
    text = '{"attrs": {"b": "nan"}, "x": {"data": [1.0, "inf"], "units": "m", "dtype": "float64", "shape": [2]}}'
    back = result_from_json(text)
    assert math.isnan(back.attrs["b"]) and back["x"].data[1] == math.inf


def test_json_nonfinite_naming_a_missing_attr_is_a_format_error():
    with pytest.raises(ResultFileError, match="nonfinite"):
        result_from_json('{"attrs": {"a": 1.0}, "nonfinite": {"b": "nan"}}')


def _strict_loads(text: str):
    """json.loads that refuses the non-standard NaN / Infinity literals."""
    def refuse(name):
        raise AssertionError(f"non-standard JSON literal {name}")
    return json.loads(text, parse_constant=refuse)


def test_json_round_trip_returns_the_same_tree():
    sample_tree = make_sample_tree()
    assert_same_tree(sample_tree, result_from_json(result_to_json(sample_tree)))


def test_json_of_a_small_tree_has_the_documented_shape():
    tree = Group(attrs={"format_version": FORMAT_VERSION, "name": "g"}, description="root")
    a = tree.group("a", "analyzer a", verdict="stable", ok=True, n=2)
    a.add("K", [[1.0, 2.0], [3.0, 4.0]], np.array([["N/m", "N/rad"], ["N/rad", "N·m/rad"]]), "matrix")
    a.add("t", 0.5, "s")
    assert _strict_loads(result_to_json(tree)) == {
        "attrs": {"format_version": FORMAT_VERSION, "name": "g"},
        "description": "root",
        "a": {
            "attrs": {"verdict": "stable", "ok": True, "n": 2},
            "description": "analyzer a",
            "K": {"data": [[1.0, 2.0], [3.0, 4.0]], "units": [["N/m", "N/rad"], ["N/rad", "N·m/rad"]],
                  "description": "matrix", "dtype": "float64", "shape": [2, 2]},
            "t": {"data": 0.5, "units": "s", "dtype": "float64", "shape": []},
        },
    }


def test_json_keeps_children_and_attrs_in_insertion_order():
    tree = Group(attrs={"z": 1, "a": 2})
    tree.add("zz", [1.0])
    tree.group("aa")
    back = result_from_json(result_to_json(tree))
    assert list(back.attrs) == ["z", "a"] and list(back.children) == ["zz", "aa"]


def test_json_writes_nan_and_infinities_as_null_with_what_they_were_beside_them():
    tree = Group(attrs={"margin": float("nan"), "cond": float("inf"), "low": float("-inf"), "ok": 1.5})
    tree.add("x", [1.0, float("nan"), float("inf"), float("-inf")], "m")
    tree.add("z", [complex(float("nan"), float("-inf"))])
    tree.add("m", [[1.0, float("nan")], [float("nan"), 2.0]])
    text = result_to_json(tree)
    obj = _strict_loads(text)  # strict JSON: no NaN / Infinity literals
    assert '"nan"' not in obj["x"]["data"] and "NaN" not in text and "Infinity" not in text
    assert obj["attrs"] == {"margin": None, "cond": None, "low": None, "ok": 1.5}
    assert obj["nonfinite"] == {"margin": "nan", "cond": "inf", "low": "-inf"}
    assert obj["x"]["data"] == [1.0, None, None, None]
    assert obj["x"]["nonfinite"] == {"nan": [[1]], "inf": [[2]], "-inf": [[3]]}
    assert obj["z"]["data"] == [{"re": None, "im": None}]
    assert obj["z"]["nonfinite"] == {"nan": [[0, "re"]], "-inf": [[0, "im"]]}
    assert obj["m"]["nonfinite"] == {"nan": [[0, 1], [1, 0]]}
    back = result_from_json(text)
    assert math.isnan(back.attrs["margin"]) and back.attrs["cond"] == math.inf and back.attrs["low"] == -math.inf
    x = back["x"].data
    assert math.isnan(x[1]) and x[2] == math.inf and x[3] == -math.inf and x.dtype == np.float64
    assert np.isnan(back["m"].data[[0, 1], [1, 0]]).all() and back["m"].data[1, 1] == 2.0
    assert math.isnan(back["z"].data[0].real) and back["z"].data[0].imag == -math.inf


def test_json_floats_round_trip_bit_for_bit():
    values = [0.1 + 0.2, 1 / 3, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, -0.0, math.pi, 1e22]
    tree = Group(attrs={"third": 1 / 3})
    tree.add("x", values)
    tree.add("f32", np.array([0.1, 1 / 3, 3e38], dtype=np.float32))
    back = result_from_json(result_to_json(tree))
    assert [v.hex() for v in back["x"].data.tolist()] == [v.hex() for v in values]
    assert back["f32"].data.dtype == np.float32 and back["f32"].data.tobytes() == tree["f32"].data.tobytes()
    assert back.attrs["third"] == 1 / 3


def test_json_writes_complex_numbers_as_re_im_objects():
    tree = Group(attrs={"pole": -1 + 2j})
    tree.add("poles", np.array([[-1 + 2j, 3.5e-9 - 0.0j]]), "1/s")
    obj = _strict_loads(result_to_json(tree))
    assert obj["attrs"]["pole"] == {"re": -1.0, "im": 2.0}
    assert obj["poles"]["data"] == [[{"re": -1.0, "im": 2.0}, {"re": 3.5e-9, "im": -0.0}]]
    back = result_from_json(result_to_json(tree))
    assert back["poles"].data.dtype == np.complex128 and back["poles"].data.tolist() == [[-1 + 2j, 3.5e-9 - 0j]]
    assert back.attrs["pole"] == -1 + 2j


def test_json_mixed_unit_arrays_round_trip_as_numpy_str_arrays():
    tree = Group()
    tree.add("K", np.eye(3), stiffness_units())
    back = result_from_json(result_to_json(tree))
    assert_same_tree(tree, back)
    assert isinstance(back["K"].units, np.ndarray) and back["K"].units.dtype.kind == "U"


def test_json_string_array_holding_nan_stays_strings():
    tree = Group()
    tree.add("words", np.array(["nan", "inf", "x"]))
    back = result_from_json(result_to_json(tree))["words"].data
    assert back.dtype.kind == "U" and back.tolist() == ["nan", "inf", "x"]


def test_json_string_attr_spelled_like_nan_stays_a_string():
    tree = Group(attrs={"note": "nan", "bound": "-inf", "plain": "stable"})
    assert _strict_loads(result_to_json(tree))["attrs"]["note"] == {"str": "nan"}
    assert result_from_json(result_to_json(tree)).attrs == {"note": "nan", "bound": "-inf", "plain": "stable"}


def test_json_keeps_the_types_of_bool_int_and_float_attrs():
    tree = Group(attrs={"ok": True, "n": 1, "x": 1.0, "np_int": np.int64(3), "np_bool": np.bool_(False)})
    attrs = result_from_json(result_to_json(tree)).attrs
    assert {k: type(v) for k, v in attrs.items()} == {"ok": bool, "n": int, "x": float, "np_int": int,
                                                      "np_bool": bool}


def test_json_empty_and_zero_d_arrays_keep_shape_and_dtype():
    tree = Group()
    tree.add("empty", np.zeros((0, 3)), np.zeros((0, 3), dtype=str))
    tree.add("empty_int", np.zeros((2, 0), dtype=np.int16))
    tree.add("empty_str", np.zeros(0, dtype=str))
    tree.add("zero_d", np.int8(-3), "1")
    tree.add("zero_d_str", np.array("text"))
    tree.add("bools", np.array([[True], [False]]))
    assert_same_tree(tree, result_from_json(result_to_json(tree)))


def test_json_puts_each_matrix_row_on_its_own_line():
    tree = Group()
    tree.add("K", np.arange(6.0).reshape(2, 3))
    assert "[0.0, 1.0, 2.0],\n" in result_to_json(tree)


@pytest.mark.parametrize("name", ["attrs", "description"])
def test_result_to_json_rejects_reserved_child_names(name):
    tree = Group()
    tree.add(name, [1.0])
    with pytest.raises(ValueError, match="reserved"):
        result_to_json(tree)


def test_result_to_json_rejects_attrs_it_cannot_encode():
    with pytest.raises(TypeError, match="/sub/bad"):
        result_to_json(Group(children={"sub": Group(attrs={"bad": [1, 2]})}))


def test_result_from_json_accepts_hand_written_json_without_dtype_and_shape():
    text = json.dumps({"attrs": {}, "a": {"attrs": {"verdict": "stable"},
                                          "x": {"data": [1, 2.5, "nan"], "units": "m"},
                                          "z": {"data": [{"re": 1, "im": 2}]},
                                          "s": {"data": ["a", "b"]}}})
    tree = result_from_json(text)
    assert tree["a/x"].data.dtype == np.float64 and math.isnan(tree["a/x"].data[2])
    assert tree["a/x"].units == "m" and tree["a"].attrs == {"verdict": "stable"}
    assert tree["a/z"].data.tolist() == [1 + 2j] and tree["a/s"].data.tolist() == ["a", "b"]


def test_result_from_json_rejects_another_format_version():
    text = result_to_json(Group(attrs={"format_version": FORMAT_VERSION + 1}))
    with pytest.raises(ResultFileError, match=rf"out.json: written by format version {FORMAT_VERSION + 1}, "
                                              rf"this graspcli reads {FORMAT_VERSION}"):
        result_from_json(text, source="out.json")


@pytest.mark.parametrize("text, fragment", [
    ("{not json", "not JSON"),
    ("[1, 2]", "expected an object"),
    ('{"attrs": {}, "x": {"units": "m"}}', "/x: an object with neither"),
    ('{"attrs": {}, "x": {"data": [1, "oops"], "dtype": "float64"}}', "/x:"),
    ('{"attrs": {}, "x": {"data": [1, 2], "dtype": "float64", "shape": [3]}}', "/x: data has shape"),
    ('{"attrs": {}, "x": {"data": [1, 2], "units": ["m"]}}', "/x: units shape"),
    ('{"attrs": {"a": [1]}}', "/a: unsupported attribute"),
])
def test_result_from_json_rejects_malformed_input_in_one_line(text, fragment):
    with pytest.raises(ResultFileError) as info:
        result_from_json(text, source="r.json")
    message = str(info.value)
    assert message.startswith("r.json: ") and fragment in message and "\n" not in message
