"""Tidy CSV of sweeps and batch summaries: one row per point, read back by pandas."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest

from graspcli.io.csvio import NotATable, result_to_csv
from graspcli.io.hdf5 import read_result, write_result
from graspcli.results import Group
from graspcli.spec import load_spec
from graspcli.sweep import make_axes, run_sweep
from conftest import ROOT, SPECS

pd = pytest.importorskip("pandas")


@pytest.fixture(scope="module")
def sweep_root():
    spec = load_spec(str(SPECS / "example1.yaml"))
    axes = make_axes(spec, ("fingers[*].contact.kappa_object=-100:200:4",), ("fingers[*].contact.normal_force=1,10",))
    return run_sweep(spec, axes, locate_boundary=False)


def test_sweep_csv_has_one_row_per_point_and_analyzer_that_pandas_reads_back(sweep_root, tmp_path):
    path = tmp_path / "map.h5"
    write_result(sweep_root, path)  # through the file, as `graspcli report map.h5 --format csv` does
    df = pd.read_csv(io.StringIO(result_to_csv(read_result(path))))
    assert len(df) == 2 * 4 * 2  # analyzers × kappa × force
    assert list(df.columns[:6]) == ["kappa_object", "kappa_object_units", "normal_force", "normal_force_units",
                                    "analyzer", "verdict"]
    assert set(df.kappa_object_units) == {"1/m"} and set(df.normal_force_units) == {"N"}
    assert df.stable.dtype == bool
    for analyzer in ("sliding", "rolling"):
        g = sweep_root[f"sweep/{analyzer}"]
        part = df[df.analyzer == analyzer]
        # rows in grid order (C order over kappa, force): the same numbers bit for bit
        np.testing.assert_array_equal(part.margin.to_numpy(), g["margin"].data.ravel())
        np.testing.assert_array_equal(part.stable.to_numpy(), g["stable"].data.ravel())
        assert part.verdict.tolist() == g["verdict"].data.ravel().tolist()
        np.testing.assert_array_equal(part[["eigenvalue_1", "eigenvalue_2", "eigenvalue_3"]].to_numpy(),
                                      g["eigenvalues"].data.reshape(-1, 3))
        kappa, force = np.meshgrid(g["kappa_object"].data, g["normal_force"].data, indexing="ij")
        np.testing.assert_array_equal(part.kappa_object.to_numpy(), kappa.ravel())
        np.testing.assert_array_equal(part.normal_force.to_numpy(), force.ravel())


def test_non_finite_numbers_in_csv_read_back_as_floats():
    root = Group(attrs={"kind": "batch-summary"})
    s = root.group("summary")
    s.add("analyzer", np.array(["a", "b", "c"]))
    s.add("key_figure", np.array([1.5, math.nan, -math.inf]), np.array(["N/m", "1/s", ""]))
    df = pd.read_csv(io.StringIO(result_to_csv(root)), keep_default_na=True)
    assert df.key_figure[0] == 1.5 and math.isnan(df.key_figure[1]) and df.key_figure[2] == -math.inf
    assert df.key_figure_units[0] == "N/m"


def test_batch_summary_csv_from_summary_h5_matches_summary_csv():
    df = pd.read_csv(io.StringIO(result_to_csv(read_result(ROOT / "sample_runs" / "summary.h5"))))
    ref = pd.read_csv(ROOT / "sample_runs" / "summary.csv")
    assert len(df) == len(ref)
    for column in ("spec", "output", "analyzer", "verdict", "key_figure_units"):
        assert df[column].tolist() == ref[column].tolist(), column
    np.testing.assert_array_equal(df.key_figure.to_numpy(), ref.key_figure.to_numpy())


def test_an_analysis_is_not_a_table():
    with pytest.raises(NotATable, match="sweep results and batch summaries"):
        result_to_csv(Group(attrs={"name": "x"}))
