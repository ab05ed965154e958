"""HDF5 result files: layout, round trip, atomic writing, and the reader's errors."""

from __future__ import annotations

import os
import stat
import sys

import h5py
import numpy as np
import pytest

from graspcli import FORMAT_VERSION
from graspcli.errors import ResultFileError
from graspcli.io import atomic, hdf5
from graspcli.io.hdf5 import read_result, write_result
from graspcli.results import Group, stiffness_units

# A helper module beside this file (on sys.path under pytest's default import mode).
from result_trees import assert_same_tree, make_sample_tree


def _leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def test_write_then_read_returns_the_same_tree(tmp_path):
    sample_tree = make_sample_tree()
    path = tmp_path / "run.h5"
    write_result(sample_tree, path)
    assert_same_tree(sample_tree, read_result(path))


def test_write_result_accepts_a_str_path(tmp_path):
    sample_tree = make_sample_tree()
    write_result(sample_tree, str(tmp_path / "run.h5"))
    assert_same_tree(sample_tree, read_result(str(tmp_path / "run.h5")))


def test_write_result_adds_format_version_when_the_tree_lacks_it(tmp_path):
    tree = Group(attrs={"name": "graspcli"})
    write_result(tree, tmp_path / "r.h5")
    assert read_result(tmp_path / "r.h5").attrs == {"format_version": FORMAT_VERSION, "name": "graspcli"}
    assert tree.attrs == {"name": "graspcli"}  # the caller's tree is not changed


def test_write_result_refuses_a_tree_claiming_another_format_version(tmp_path):
    with pytest.raises(ValueError, match="format_version"):
        write_result(Group(attrs={"format_version": FORMAT_VERSION + 1}), tmp_path / "r.h5")
    assert not (tmp_path / "r.h5").exists() and _leftovers(tmp_path) == []


def test_mixed_unit_string_arrays_round_trip_as_numpy_str_arrays(tmp_path):
    tree = Group()
    tree.add("K", np.eye(3), stiffness_units())
    write_result(tree, tmp_path / "r.h5")
    units = read_result(tmp_path / "r.h5")["K"].units
    assert isinstance(units, np.ndarray) and units.dtype.kind == "U"
    assert units.tolist() == stiffness_units().tolist()
    with h5py.File(tmp_path / "r.h5") as f:
        assert f["K"].attrs["units"].shape == (3, 3)


def test_scalar_units_and_descriptions_are_dataset_attributes(tmp_path):
    tree = Group()
    tree.add("x", [1.0, 2.0], "m", "positions")
    tree.add("y", [1.0])
    write_result(tree, tmp_path / "r.h5")
    with h5py.File(tmp_path / "r.h5") as f:
        assert f["x"].attrs["units"] == "m" and f["x"].attrs["description"] == "positions"
        assert f["y"].attrs["units"] == "" and "description" not in f["y"].attrs


def test_complex_data_round_trips_including_nonfinite_parts(tmp_path):
    tree = Group(attrs={"format_version": FORMAT_VERSION})
    tree.add("poles", np.array([-1 + 2j, 3.5e-9 - 1e12j, complex(np.nan, -np.inf)]), "1/s")
    tree.add("z64", np.array([[1 + 1j, 2]], dtype=np.complex64))
    write_result(tree, tmp_path / "r.h5")
    back = read_result(tmp_path / "r.h5")
    assert_same_tree(tree, back)
    assert back["z64"].data.dtype == np.complex64


def test_string_data_is_stored_as_variable_length_utf8_and_read_back_as_str(tmp_path):
    tree = Group()
    tree.add("label", np.array("ζ-rolling"))
    tree.add("names", np.array([["a", "bb"], ["ζ", "N·m"]]))
    write_result(tree, tmp_path / "r.h5")
    with h5py.File(tmp_path / "r.h5") as f:
        for name in ("label", "names"):
            info = h5py.check_string_dtype(f[name].dtype)
            assert info is not None and info.length is None and info.encoding == "utf-8"
    back = read_result(tmp_path / "r.h5")
    assert back["label"].data.shape == () and back["label"].data.dtype.kind == "U"
    assert str(back["label"].data) == "ζ-rolling"
    assert back["names"].data.tolist() == [["a", "bb"], ["ζ", "N·m"]]


def test_attrs_are_stored_natively_and_read_back_as_python_scalars(tmp_path):
    tree = Group(attrs={"verdict": "stable", "ok": True, "off": False, "n": 3, "tol": 1e-9,
                        "np_int": np.int64(7), "np_bool": np.bool_(True)})
    write_result(tree, tmp_path / "r.h5")
    with h5py.File(tmp_path / "r.h5") as f:
        assert isinstance(f.attrs["ok"], np.bool_)
        assert h5py.check_string_dtype(f.attrs.get_id("verdict").dtype).length is None
    attrs = read_result(tmp_path / "r.h5").attrs
    assert {k: type(v) for k, v in attrs.items()} == {
        "format_version": int, "verdict": str, "ok": bool, "off": bool, "n": int, "tol": float,
        "np_int": int, "np_bool": bool}
    assert attrs["ok"] is True and attrs["off"] is False and attrs["np_int"] == 7


def test_children_and_attrs_keep_insertion_order(tmp_path):
    tree = Group(attrs={"zeta": 1, "alpha": 2, "mid": 3})
    for name in ("zz", "aa", "mm"):
        tree.group(name, b=1, a=2)
        tree.add(name + "_x", [1.0])
    write_result(tree, tmp_path / "r.h5")
    back = read_result(tmp_path / "r.h5")
    assert list(back.attrs) == ["zeta", "alpha", "mid", "format_version"]
    assert list(back.children) == ["zz", "zz_x", "aa", "aa_x", "mm", "mm_x"]
    assert list(back["aa"].attrs) == ["b", "a"]


def test_only_arrays_above_1000_elements_are_gzip_compressed(tmp_path):
    tree = Group()
    tree.add("small", np.ones(1000))
    tree.add("big", np.ones((40, 40)))
    tree.add("big_str", np.full(1001, "x"))
    write_result(tree, tmp_path / "r.h5")
    with h5py.File(tmp_path / "r.h5") as f:
        assert f["small"].compression is None
        assert f["big"].compression == "gzip"
        assert f["big_str"].compression == "gzip"


def test_zero_d_and_empty_arrays_round_trip(tmp_path):
    tree = Group(attrs={"format_version": FORMAT_VERSION})
    tree.add("zero_d", 2.5, "m")
    tree.add("zero_d_int", np.int8(-3))
    tree.add("empty", np.zeros((0, 3)), np.zeros((0, 3), dtype=str))
    tree.add("empty_str", np.zeros((2, 0), dtype=str))
    tree.add("bools", np.array([[True], [False]]))
    write_result(tree, tmp_path / "r.h5")
    assert_same_tree(tree, read_result(tmp_path / "r.h5"))


def test_group_descriptions_round_trip(tmp_path):
    tree = Group(description="root text")
    tree.group("a", "first analyzer", verdict="stable").group("inner", "deeper")
    write_result(tree, tmp_path / "r.h5")
    back = read_result(tmp_path / "r.h5")
    assert back.description == "root text" and back["a/inner"].description == "deeper"
    assert "description" not in back["a"].attrs


def _interrupt_on_second_array(monkeypatch, folder, seen):
    real = hdf5._write_array
    calls = []

    def interrupted(parent, name, array, where):
        calls.append(name)
        if len(calls) == 2:
            seen.extend(_leftovers(folder))  # the half-written temporary file, for the record
            raise KeyboardInterrupt
        real(parent, name, array, where)

    monkeypatch.setattr(hdf5, "_write_array", interrupted)


def test_write_result_leaves_no_file_when_interrupted(tmp_path, monkeypatch):
    sample_tree = make_sample_tree()
    seen: list[str] = []
    _interrupt_on_second_array(monkeypatch, tmp_path, seen)
    with pytest.raises(KeyboardInterrupt):
        write_result(sample_tree, tmp_path / "run.h5")
    assert seen == []  # the file is built in memory: nothing on disk while it is under way
    assert not (tmp_path / "run.h5").exists()
    assert _leftovers(tmp_path) == [] and list(tmp_path.iterdir()) == []


def test_write_result_keeps_an_older_target_unchanged_when_interrupted(tmp_path, monkeypatch):
    sample_tree = make_sample_tree()
    target = tmp_path / "run.h5"
    write_result(Group(attrs={"name": "old"}), target)
    before = target.read_bytes()
    seen: list[str] = []
    _interrupt_on_second_array(monkeypatch, tmp_path, seen)
    with pytest.raises(KeyboardInterrupt):
        write_result(sample_tree, target)
    assert seen == [] and target.read_bytes() == before and _leftovers(tmp_path) == []
    assert read_result(target).attrs["name"] == "old"


def test_write_result_removes_the_temporary_file_when_the_rename_fails(tmp_path, monkeypatch):
    sample_tree = make_sample_tree()
    def failing_replace(src, dst):
        raise PermissionError("target is busy")

    monkeypatch.setattr(atomic.os, "replace", failing_replace)
    with pytest.raises(PermissionError):
        write_result(sample_tree, tmp_path / "run.h5")
    assert list(tmp_path.iterdir()) == []


def test_write_result_fsyncs_the_file_before_renaming_it(tmp_path, monkeypatch):
    sample_tree = make_sample_tree()
    events = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(atomic.os, "fsync", lambda fd: (events.append("fsync"), real_fsync(fd))[1])
    monkeypatch.setattr(atomic.os, "replace", lambda a, b: (events.append("replace"), real_replace(a, b))[1])
    write_result(sample_tree, tmp_path / "run.h5")
    assert events.index("fsync") < events.index("replace")


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX permission bits")
def test_written_file_gets_the_usual_permissions_not_mkstemps_0600(tmp_path):
    sample_tree = make_sample_tree()
    umask = os.umask(0o022)
    try:
        write_result(sample_tree, tmp_path / "run.h5")
    finally:
        os.umask(umask)
    assert stat.S_IMODE((tmp_path / "run.h5").stat().st_mode) == 0o644


@pytest.mark.parametrize("name", ["a/b", "", "."])
def test_write_result_rejects_child_names_hdf5_cannot_hold(tmp_path, name):
    tree = Group()
    tree.add(name, [1.0])
    with pytest.raises(ValueError, match="valid child name"):
        write_result(tree, tmp_path / "r.h5")
    assert list(tmp_path.iterdir()) == []


def test_write_result_rejects_a_group_attr_named_description(tmp_path):
    tree = Group()
    tree.group("a", description="ok")
    tree["a"].attrs["description"] = "clashes with Group.description"
    with pytest.raises(ValueError, match="reserved"):
        write_result(tree, tmp_path / "r.h5")


@pytest.mark.parametrize("value", [None, [1, 2], {"a": 1}])
def test_write_result_rejects_attrs_of_unsupported_types(tmp_path, value):
    with pytest.raises(TypeError, match="/bad"):
        write_result(Group(attrs={"bad": value}), tmp_path / "r.h5")


def test_write_result_rejects_object_arrays(tmp_path):
    tree = Group()
    tree.add("mixed", np.array([1, "a", None], dtype=object))
    with pytest.raises(TypeError, match="/mixed"):
        write_result(tree, tmp_path / "r.h5")


def _error_of(path) -> str:
    with pytest.raises(ResultFileError) as info:
        read_result(path)
    message = str(info.value)
    assert "\n" not in message and str(path) in message
    assert info.value.exit_status == 2
    return message


def test_read_result_reports_a_missing_file(tmp_path):
    assert "no such file" in _error_of(tmp_path / "absent.h5")


def test_read_result_reports_a_folder_given_as_file(tmp_path):
    assert "not a file" in _error_of(tmp_path)


def test_read_result_reports_a_file_that_is_not_hdf5(tmp_path):
    path = tmp_path / "run.h5"
    path.write_text("format_version: 1\n")
    assert "not an HDF5 file" in _error_of(path)


def test_read_result_reports_hdf5_without_format_version(tmp_path):
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as f:
        f["x"] = [1.0]
    assert "no format_version" in _error_of(path)


def test_read_result_reports_another_format_version(tmp_path):
    sample_tree = make_sample_tree()
    path = tmp_path / "run.h5"
    write_result(sample_tree, path)
    with h5py.File(path, "a") as f:
        f.attrs["format_version"] = FORMAT_VERSION + 1
    message = _error_of(path)
    assert f"written by format version {FORMAT_VERSION + 1}, this graspcli reads {FORMAT_VERSION}" in message


def test_read_result_reports_a_truncated_file(tmp_path):
    sample_tree = make_sample_tree()
    path = tmp_path / "run.h5"
    write_result(sample_tree, path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 3])
    _error_of(path)


def test_axis_labels_round_trip_through_hdf5_and_json(tmp_path):
    from graspcli.io.jsonio import result_from_json, result_to_json
    from graspcli.results import Group

    root = Group(attrs={"format_version": 1})
    root.add("H", np.eye(3), "N/m", labels=(("x", "y", "ζ"), None))
    path = tmp_path / "l.h5"
    write_result(root, path)
    assert read_result(path)["H"].labels == (("x", "y", "ζ"), None)
    assert result_from_json(result_to_json(root))["H"].labels == (("x", "y", "ζ"), None)


def test_dims_become_dimension_scales_and_read_back(tmp_path):
    root = Group()
    g = root.group("grid")
    g.add("kappa", np.array([1.0, 2.0, 3.0]), "1/m", "curvature")
    g.add("force", np.array([10.0, 20.0]), "N")
    g.add("margin", np.arange(6.0).reshape(3, 2), "N/m", dims=("kappa", "force"))
    g.add("eig", np.zeros((3, 2, 4)), "N/m", dims=("kappa", "force", None))
    path = tmp_path / "grid.h5"
    write_result(root, path)
    with h5py.File(path) as f:
        assert f["grid/kappa"].is_scale and f["grid/force"].is_scale
        assert [d.label for d in f["grid/margin"].dims] == ["", ""]
        assert f["grid/margin"].dims[0][0].name == "/grid/kappa" and f["grid/margin"].dims[1][0].name == "/grid/force"
        assert len(f["grid/eig"].dims[2]) == 0
    back = read_result(path)
    assert back["grid/margin"].dims == ("kappa", "force") and back["grid/eig"].dims == ("kappa", "force", None)
    assert back["grid/kappa"].dims is None and back["grid/kappa"].units == "1/m"


def test_dims_naming_no_fitting_sibling_is_refused(tmp_path):
    root = Group()
    root.add("x", np.arange(3.0))
    root.add("y", np.zeros(4), dims=("x",))
    with pytest.raises(ValueError, match="dims\\[0\\] names 'x'"):
        write_result(root, tmp_path / "bad.h5")
    assert not (tmp_path / "bad.h5").exists()


def test_every_string_in_a_result_file_is_stored_as_utf8(tmp_path):
    """h5py's UTF-8 string type: HDF5 tools are told the text is UTF-8 (ζ, λ, N·m)."""
    path = tmp_path / "run.h5"
    write_result(make_sample_tree(), path)
    found = []

    def check(obj) -> None:
        for key in obj.attrs:
            t = obj.attrs.get_id(key).get_type()
            if t.get_class() == h5py.h5t.STRING:
                found.append(t.get_cset())
        if isinstance(obj, h5py.Dataset) and obj.id.get_type().get_class() == h5py.h5t.STRING:
            found.append(obj.id.get_type().get_cset())

    with h5py.File(path) as f:
        check(f)
        f.visititems(lambda name, obj: check(obj))
    assert found and set(found) == {h5py.h5t.CSET_UTF8}
