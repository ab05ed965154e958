"""Sweeps: grid parsing, vectorized evaluation equal to point-by-point, boundaries by bisection."""

import numpy as np
import pytest
import yaml

from graspcli.errors import SpecError
from graspcli.pipeline import analyze
from graspcli.spec import load_spec
from graspcli.spec.load import parse_yaml
from graspcli.sweep import evaluate, make_axis, parse_range, resolve, run_sweep
from conftest import SPECS


@pytest.fixture(scope="module")
def spec():
    return load_spec(str(SPECS / "example1.yaml"))


@pytest.fixture(scope="module")
def data(spec):
    return yaml.safe_load(spec.text)


def test_ranges_linear_and_log():
    np.testing.assert_allclose(parse_range("0:1:5"), [0, 0.25, 0.5, 0.75, 1])
    np.testing.assert_allclose(parse_range("1:100:3log"), [1, 10, 100])
    np.testing.assert_allclose(parse_range("0:pi:3"), [0, np.pi / 2, np.pi])
    # round-off does not move the point a range crosses zero at off zero
    assert np.linspace(-0.2, 1.5, 18)[2] != 0.0 and parse_range("-0.2:1.5:18")[2] == 0.0
    assert parse_range("-0.2:1.5:18")[3] == np.linspace(-0.2, 1.5, 18)[3]
    for bad in ("0:1", "0:1:1", "-1:10:3log", "a:1:3"):
        with pytest.raises(SpecError):
            parse_range(bad)


def test_paths_expand_wildcards_create_defaulted_leaves_and_take_the_section_prefix_as_optional(data):
    assert resolve(data, "fingers[*].contact.kappa_object") == [
        "planar.fingers[0].contact.kappa_object", "planar.fingers[1].contact.kappa_object"]
    # stiffness comes from joint_defaults in example 1: the per-joint leaf is created
    assert len(resolve(data, "fingers[*].joints[*].stiffness")) == 8
    with pytest.raises(SpecError, match="matches nothing"):
        resolve(data, "fingers[0].contact.kapa_object")


def test_vectorized_sweep_equals_the_single_spec_path_at_every_point(spec, data):
    axis = make_axis(data, "fingers[*].contact.kappa_finger=20:300:8", "range")
    doc = parse_yaml(spec.text, spec.source)
    points = axis.values[:, None]
    for name in ("sliding", "rolling"):
        figs, vectorized = evaluate(spec, doc, name, [axis], points)
        assert vectorized
        for i, kf in enumerate(axis.values):
            text = spec.text.replace("kappa_finger: 200", f"kappa_finger: {float(kf)!r}")
            single = analyze(load_spec("v.yaml", text=text))[name]
            np.testing.assert_allclose(figs.eigenvalues[i], single["grasp/eigenvalues"].data, rtol=1e-12, atol=1e-9)
            assert figs.verdict[i] == single.attrs["verdict"]


def test_point_by_point_fallback_handles_geometry_fields(spec, data):
    axis = make_axis(data, "planar.fingers[0].joints[0].transform[0].rz=0.5:0.55:2", "values".replace("values", "range"))
    doc = parse_yaml(spec.text, spec.source)
    figs, vectorized = evaluate(spec, doc, "rolling", [axis], axis.values[:, None])
    assert not vectorized
    # a chain that no longer meets its contact is an invalid point, recorded, not a crash
    assert all(v.startswith("invalid") for v in figs.verdict)


def test_boundary_is_refined_beyond_the_grid_cell(spec, data):
    # rolling loses stability as the grip grows (paper: one negative eigenvalue at 100 N)
    axis = make_axis(data, "fingers[*].contact.normal_force=10:100:4", "range")
    root = run_sweep(spec, [axis], ("rolling",))
    g = root["sweep/rolling"]
    pts = g["boundary/axis_0"].data
    assert pts.shape == (1, 1)
    f_star = pts[0, 0]
    assert 10 < f_star < 100
    # the refined boundary separates stable from unstable to ~1e-9 relative
    lo = analyze(load_spec("v.yaml", text=spec.text.replace("normal_force: 10", f"normal_force: {float(f_star * (1 - 1e-9))!r}")))
    hi = analyze(load_spec("v.yaml", text=spec.text.replace("normal_force: 10", f"normal_force: {float(f_star * (1 + 1e-9))!r}")))
    assert {lo["rolling"].attrs["stable"], hi["rolling"].attrs["stable"]} == {True, False}
    assert 0 < g.attrs["stable_fraction"] < 1


def test_invalid_points_are_marked_not_raised(spec, data):
    axis = make_axis(data, "fingers[*].contact.kappa_object=-300:100:5", "range")
    root = run_sweep(spec, [axis], ("sliding",), locate_boundary=False)
    verdicts = root["sweep/sliding/verdict"].data
    assert verdicts[0] == "invalid"  # κ_o + κ_f = −100 ≤ 0
    assert np.isnan(root["sweep/sliding/margin"].data[0])


def test_sweep_command_writes_grid_with_units_and_reports_the_stable_fraction(tmp_path):
    import io

    import h5py
    from rich.console import Console

    from graspcli.cli import Environment, run

    env = Environment(stdout=Console(file=io.StringIO(), width=120, color_system=None),
                      stderr=Console(file=io.StringIO(), width=120, color_system=None))
    out = tmp_path / "map.h5"
    code = run(["sweep", str(SPECS / "example1.yaml"), "--vary", "fingers[*].contact.kappa_object=-100:100:5",
                "--values", "fingers[*].contact.normal_force=5,10", "-o", str(out)], env)
    assert code == 0, env.stderr.file.getvalue()
    assert "stable fraction" in env.stdout.file.getvalue()
    with h5py.File(out) as f:
        assert f["sweep/axes/0"].attrs["units"] == "1/m" and f["sweep/axes/1"].attrs["units"] == "N"
        assert f["sweep/sliding/verdict"].shape == (5, 2)
        assert f["sweep/rolling/eigenvalues"].shape == (5, 2, 3)


def _sweep_cli(*argv: str):
    import io

    from rich.console import Console

    from graspcli.cli import Environment, run

    env = Environment(stdout=Console(file=io.StringIO(), width=120, color_system=None),
                      stderr=Console(file=io.StringIO(), width=120, color_system=None))
    code = run(["sweep", str(SPECS / "example1.yaml"), *argv], env)
    return code, env.stdout.file.getvalue(), env.stderr.file.getvalue()


def test_a_sweep_file_opens_in_xarray_with_the_varied_fields_as_named_dimensions(tmp_path):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    out = tmp_path / "map.h5"
    code, _, err = _sweep_cli("--vary", "fingers[*].contact.kappa_object=-100:100:5",
                              "--values", "fingers[*].contact.normal_force=5,10", "-o", str(out))
    assert code == 0, err
    with xr.open_dataset(out, engine="h5netcdf", group="sweep/rolling") as ds:
        assert dict(ds.sizes) == {"kappa_object": 5, "normal_force": 2, "eigenvalue": 3}
        assert ds.margin.dims == ("kappa_object", "normal_force")
        assert ds.eigenvalues.dims == ("kappa_object", "normal_force", "eigenvalue")
        assert ds.kappa_object.attrs["units"] == "1/m" and ds.normal_force.attrs["units"] == "N"
        np.testing.assert_array_equal(ds.kappa_object.values, np.linspace(-100, 100, 5))
        np.testing.assert_array_equal(ds.normal_force.values, [5.0, 10.0])
        # selection by field value is the point: the margin at κ_o = 50 1/m, 10 N is the spec's own
        at = float(ds.margin.sel(kappa_object=50.0, normal_force=10.0))
        assert ds.stable.dtype == bool and ds.verdict.dtype.kind in "UO"
    text = (SPECS / "example1.yaml").read_text().replace("kappa_object: 100", "kappa_object: 50")
    single = analyze(load_spec("variant.yaml", text=text), ("rolling",))["rolling"].attrs["margin"]
    assert at == pytest.approx(single, rel=1e-12)


def test_two_axes_on_fields_of_the_same_name_get_their_paths_as_dimension_names():
    from graspcli.sweep import Axis, dimension_names

    axes = [Axis("fingers[0].contact.kappa_object", [], np.zeros(2), "1/m"),
            Axis("fingers[1].contact.kappa_object", [], np.zeros(2), "1/m")]
    assert dimension_names(axes) == ["fingers_0_contact_kappa_object", "fingers_1_contact_kappa_object"]
    assert dimension_names(axes[:1]) == ["kappa_object"]


def test_sweep_writes_csv_for_an_output_ending_in_csv_and_prints_it_with_format_csv(tmp_path):
    pd = pytest.importorskip("pandas")
    out = tmp_path / "map.csv"
    code, _, err = _sweep_cli("--vary", "fingers[*].contact.kappa_object=-100:100:3", "--no-boundary", "-o", str(out))
    assert code == 0 and f"wrote {out}" in err
    df = pd.read_csv(out)
    assert len(df) == 6 and set(df.analyzer) == {"sliding", "rolling"}
    code, stdout, _ = _sweep_cli("--vary", "fingers[*].contact.kappa_object=-100:100:3", "--no-boundary",
                                 "--format", "csv")
    assert code == 0 and stdout == out.read_text()


def test_sweep_command_rejects_an_unknown_field_with_exit_2(tmp_path):
    import io

    from rich.console import Console

    from graspcli.cli import Environment, run

    env = Environment(stdout=Console(file=io.StringIO()), stderr=Console(file=io.StringIO(), width=200))
    code = run(["sweep", str(SPECS / "example1.yaml"), "--vary", "fingers[0].contact.kapa_object=1:2:3"], env)
    assert code == 2
    assert "did you mean 'kappa_object'" in env.stderr.file.getvalue()


def test_joint_stiffness_alone_can_be_swept_as_stacked_arrays(spec, data):
    axis = make_axis(data, "fingers[*].joints[*].stiffness=1:20:5", "range")
    doc = parse_yaml(spec.text, spec.source)
    figs, vectorized = evaluate(spec, doc, "rolling", [axis], axis.values[:, None])
    assert vectorized
    # the paper: s = 1 N·m/rad makes one rolling eigenvalue negative, s = 10 is stable
    assert figs.verdict[0] == "unstable" and figs.verdict[-1] == "stable"


def test_every_number_a_sweep_may_vary_has_its_units_and_friction_is_dimensionless():
    from graspcli.sweep import field_units

    assert field_units("contacts.mu") == "1"
    assert field_units("planar.fingers[0].contact.kappa_object") == "1/m"
    assert field_units("contact_dynamics.rolling_resistance") == "m·s"
