"""Batch result files: result trees stacked by structure, read back exactly, open in xarray."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from graspcli import pipeline
from graspcli.diff import diff_trees
from graspcli.errors import ResultFileError
from graspcli.io import batchfile
from graspcli.io.batchfile import BatchFile, Entry, stacks_of, write_batch
from graspcli.io.hdf5 import write_result
from graspcli.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "specs").glob("*.yaml"))
EXAMPLE1 = (ROOT / "specs" / "example1.yaml").read_text()


def tree_of(text: str, name: str = "spec.yaml"):
    spec = load_spec(name, text=text)
    root = pipeline.analyze(spec)
    root.children["provenance"] = pipeline.provenance(spec, ["test"])
    return root


@pytest.fixture(scope="module")
def example_trees():
    return [(p.stem, tree_of(p.read_text(), str(p))) for p in EXAMPLES]


def written(tmp_path, named) -> BatchFile:
    path = tmp_path / "results.h5"
    entries = [Entry(name, f"{name}.h5", tree.attrs["spec_sha256"]) for name, tree in named]
    write_batch(path, entries, stacks_of(named), {"specs": len(named)})
    return BatchFile(path)


def test_every_example_tree_comes_back_exactly_as_written(tmp_path, example_trees):
    bf = written(tmp_path, example_trees)
    for name, tree in example_trees:
        back = bf.tree(bf.find(name))
        assert diff_trees(tree, back, rtol=0, atol=0) == [], name
        for (path, a), (path_b, b) in zip(tree.walk(), back.walk()):
            assert path == path_b
            if hasattr(a, "data"):
                np.testing.assert_array_equal(a.data, b.data)
                assert a.data.dtype.kind == b.data.dtype.kind and a.labels == b.labels and a.dims == b.dims
            else:
                assert list(a.attrs) == list(b.attrs) and a.description == b.description
                np.testing.assert_equal(a.attrs, b.attrs)  # NaN equals NaN here
                # as from a per-spec file: numpy scalars come back as Python ones
                plain = [type(v.item() if isinstance(v, np.generic) else v) for v in a.attrs.values()]
                assert plain == [type(v) for v in b.attrs.values()]


def test_specs_of_one_structure_share_one_group_along_the_result_axis(tmp_path):
    texts = [EXAMPLE1.replace("normal_force: 10", f"normal_force: {f}") for f in (8, 10, 12)]
    named = [(f"v{k}", tree_of(t)) for k, t in enumerate(texts)]
    named.append(("gravity", tree_of((ROOT / "specs" / "gravity_spring_cone.yaml").read_text())))
    bf = written(tmp_path, named)
    assert [len(s) for s in bf.stacks] == [3, 1]
    assert [(e.structure, e.row) for e in bf.entries] == [(0, 0), (0, 1), (0, 2), (1, 0)]
    with h5py.File(tmp_path / "results.h5") as f:
        stiffness = f["structures/0/sliding/grasp/stiffness"]
        assert stiffness.shape == (3, 3, 3)
        assert stiffness.attrs["units"].shape == (3, 3)  # units stored once, not per spec
        np.testing.assert_array_equal(stiffness[1], named[1][1]["sliding/grasp/stiffness"].data)
        # an attr equal for all specs stays an attribute; one that varies is a dataset
        assert f["structures/0/sliding"].attrs["verdict"] == "unstable"
        margins = f["structures/0/sliding/@margin"][()]
        assert margins.tolist() == [t["sliding"].attrs["margin"] for _, t in named[:3]]
        assert "@verdict" not in f["structures/0/sliding"]


def test_the_index_and_a_structure_open_in_xarray_without_options(tmp_path, example_trees):
    xr = pytest.importorskip("xarray")
    written(tmp_path, example_trees)
    index = xr.open_dataset(tmp_path / "results.h5", group="specs", engine="h5netcdf")
    df = index.to_dataframe()
    assert list(df.index) == [name for name, _ in example_trees]
    assert set(df["status"]) == {"ok"}
    k = int(index["structure"].sel(result="example1"))
    grasp = xr.open_dataset(tmp_path / "results.h5", group=f"structures/{k}/rolling/grasp", engine="h5netcdf")
    assert grasp["stiffness"].dims[0] == "result" and len(set(grasp["stiffness"].dims)) == 3
    np.testing.assert_array_equal(grasp["stiffness"].values[0],
                                  dict(example_trees)["example1"]["rolling/grasp/stiffness"].data)
    # as a tree, every group inherits its structure's result coordinate
    tree = xr.open_datatree(tmp_path / "results.h5", engine="h5netcdf")
    np.testing.assert_array_equal(tree[f"structures/{k}/rolling/grasp"].stiffness.sel(result="example1").values,
                                  dict(example_trees)["example1"]["rolling/grasp/stiffness"].data)


def test_a_failed_spec_is_in_the_index_with_its_message_and_no_result(tmp_path):
    path = tmp_path / "results.h5"
    named = [("good", tree_of(EXAMPLE1))]
    entries = [Entry("good", "good.h5", "a" * 64), Entry("bad", "bad.h5", "b" * 64, "invalid", "x: expected a number")]
    write_batch(path, entries, stacks_of(named), {})
    bf = BatchFile(path)
    bad = bf.find("bad.yaml")
    assert (bad.status, bad.message, bad.structure, bad.row) == ("invalid", "x: expected a number", -1, -1)
    with pytest.raises(ResultFileError, match="bad has no result .status invalid: x: expected a number"):
        bf.tree(bad)
    with pytest.raises(ResultFileError, match="no spec named 'other'"):
        bf.find("other")


def test_files_that_are_not_batch_files_are_refused_with_the_reason(tmp_path):
    write_result(tree_of(EXAMPLE1), tmp_path / "single.h5")
    assert not batchfile.is_batch_file(tmp_path / "single.h5")
    with pytest.raises(ResultFileError, match="not a graspcli batch file"):
        BatchFile(tmp_path / "single.h5")
    (tmp_path / "text.h5").write_text("not hdf5")
    assert not batchfile.is_batch_file(tmp_path / "text.h5")
    with pytest.raises(ResultFileError, match="no such file"):
        BatchFile(tmp_path / "missing.h5")
    written(tmp_path, [("a", tree_of(EXAMPLE1))])
    with h5py.File(tmp_path / "results.h5", "r+") as f:
        f.attrs["format_version"] = 99
    with pytest.raises(ResultFileError, match="format version 99"):
        BatchFile(tmp_path / "results.h5")


def test_stacks_join_and_take_rows_as_array_operations(tmp_path):
    named = [(f"v{k}", tree_of(EXAMPLE1.replace("normal_force: 10", f"normal_force: {8 + k}"))) for k in range(4)]
    first, second = stacks_of(named[:2])[0], stacks_of(named[2:])[0]
    joined = batchfile.merge_stacks([first, second])
    assert len(joined) == 1 and joined[0].names.tolist() == ["v0", "v1", "v2", "v3"]
    picked = joined[0].take([3, 1])
    assert picked.names.tolist() == ["v3", "v1"]
    assert diff_trees(picked.tree(0), named[3][1], rtol=0, atol=0) == []
