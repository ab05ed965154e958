"""The text report: engineering notation, verdict colours, units placement, robustness."""

from __future__ import annotations

import io
import re

import numpy as np
import pytest
from rich.console import Console

from graspcli import FORMAT_VERSION
from graspcli.report import eng, render_report
from graspcli.results import POSE_UNITS, Array, Group, stiffness_units

SHA = "ab15e2d93f0fab80c287df536321de32409c844893d5bf6a6129c2f464fa8de6"


def _plain(root: Group, width: int = 100) -> str:
    console = Console(file=io.StringIO(), width=width, color_system=None)
    render_report(root, console)
    return console.file.getvalue()


def _terminal(root: Group) -> str:
    console = Console(file=io.StringIO(), width=100, force_terminal=True, color_system="standard")
    render_report(root, console)
    return console.file.getvalue()


def _run_tree() -> Group:
    root = Group(attrs={"graspcli_version": "0.1.0", "format_version": FORMAT_VERSION, "name": "example-1",
                        "spec_sha256": SHA}, description="two fingers hold a box")
    root.add("spec", np.array("name: example-1\nsecret_spec_line: 42\n"), "", "the spec text as read")
    sliding = root.group("sliding", "frictionless sliding contact", verdict="asymptotically stable",
                         stable=True, eigen_tolerance=3.099e-6)
    sliding.add("stiffness", [[1550.0, 2.0, 3e-3], [2.0, 1.0e5, 4.0], [3e-3, 4.0, 0.0123]], stiffness_units(),
                "H on (x, y, ζ)")
    sliding.add("eigenvalues", [1.0e5, 1550.0, 0.0123], "mixed", "descending")
    sliding.add("displacement", [1e-3, -2e-3, 0.05], POSE_UNITS)
    fingers = sliding.group("fingers", "per finger")
    for name in ("right", "left"):
        conditions = fingers.group(name, f"finger {name!r}").group("conditions", "stability conditions",
                                                                    verdict="unstable", U_aa_verdict="unstable")
        conditions.add("U_aa", [[917.5e3, -1.282e6], [-1.282e6, 1.841e6]], "N/m")
    root.group("provenance", "run metadata", host="secret-host-name", python="3.11.7")
    return root


@pytest.mark.parametrize("value, text", [
    (1550.0, "1.550e3"),
    (1.55e3, "1.550e3"),
    (0.000123, "123.0e-6"),
    (12.3456, "12.35"),
    (-2.5e-9, "-2.500e-9"),
    (999.96, "1.000e3"),
    (1e5, "100.0e3"),
    (3.0, "3.000"),
    (0.0, "0"),
    (float("nan"), "nan"),
    (float("inf"), "inf"),
    (float("-inf"), "-inf"),
    (1 + 2j, "1.000+2.000j"),
    (1e3 - 2.5e-3j, "1.000e3-2.500e-3j"),
    (np.float32(0.5), "500.0e-3"),
])
def test_eng_writes_4_significant_digits_with_exponents_in_steps_of_3(value, text):
    assert eng(value) == text


def test_eng_takes_the_number_of_significant_digits():
    assert (eng(1550.0, 3), eng(123456.0, 3), eng(123456.0, 1), eng(0.01234, 2)) == ("1.55e3", "123e3", "100e3", "12e-3")
    with pytest.raises(ValueError):
        eng(1.0, 0)


def test_report_header_shows_name_versions_and_a_short_spec_sha256():
    lines = _plain(_run_tree()).splitlines()
    assert lines[0] == "example-1 (graspcli 0.1.0, format 1)"
    assert "two fingers hold a box" in lines[1]
    assert f"spec sha256 {SHA[:12]}…" in lines[2] and SHA not in "\n".join(lines)


def test_report_leaves_out_provenance_and_the_spec_text():
    text = _plain(_run_tree())
    assert "secret-host-name" not in text and "provenance" not in text and "secret_spec_line" not in text


def test_report_plain_mode_shows_verdict_units_and_engineering_numbers():
    text = _plain(_run_tree())
    assert "verdict: asymptotically stable" in text and "verdict: unstable" in text
    assert re.search(r"─+ sliding — frictionless sliding contact ─+", text)
    assert "1.550e3 N/m" in text and "4.000 N/rad" in text and "12.30e-3 N·m/rad" in text
    assert "100.0e3" in text and "eigen_tolerance  3.099e-6" in text
    assert "U_aa [N/m]" in text and "917.5e3" in text and "-1.282e6" in text
    assert "\x1b[" not in text  # plain: no escape codes at all


def test_report_on_a_terminal_colours_the_verdict_green_red_or_yellow():
    root = Group(attrs={"name": "v"})
    for name, verdict in (("a", "stable"), ("b", "asymptotically stable"), ("c", "unstable"),
                          ("d", "not guaranteed"), ("e", "marginally stable")):
        root.group(name, verdict=verdict)
    text = _terminal(root)
    for verdict, colour in (("stable", 32), ("asymptotically stable", 32), ("unstable", 31),
                            ("not guaranteed", 33), ("marginally stable", 33)):
        assert re.search(rf"\x1b\[1;{colour}m{verdict}\x1b\[0m", text), verdict


def test_report_puts_units_in_the_header_row_column_or_each_entry():
    root = Group()
    g = root.group("units")
    g.add("single", [[1.0, 2.0], [3.0, 4.0]], "N")
    g.add("by_column", np.ones((2, 2)), np.array([["N", "m"], ["N", "m"]]))
    g.add("by_row", np.ones((2, 2)), np.array([["kg", "kg"], ["s", "s"]]))
    g.add("by_entry", np.ones((2, 2)), np.array([["N/m", "N/rad"], ["N/rad", "N·m/rad"]]))
    g.add("vector", [1.0, 2.0, 3.0], POSE_UNITS)
    text = _plain(root)
    assert "single [N]" in text
    assert re.search(r"0 \[N\]\s+1 \[m\]", text)
    assert re.search(r"1\.000\s+1\.000\s+kg *\n", text) and re.search(r"1\.000\s+1\.000\s+s *\n", text)
    assert "1.000 N/rad" in text and "1.000 N·m/rad" in text
    assert "vector: 0=1.000 m, 1=2.000 m, 2=3.000 rad" in text  # a short vector on one line


def test_report_summarises_arrays_larger_than_12_on_a_side():
    root = Group()
    g = root.group("big")
    g.add("matrix", np.linspace(-2.0, 5.0, 400).reshape(20, 20), "N/m", "a large matrix")
    g.add("cube", np.ones((2, 2, 2)))
    g.add("edge", np.ones((12, 12)))
    text = _plain(root)
    assert "matrix [N/m]: shape (20, 20), float64, min -2.000, max 5.000 — a large matrix" in text
    assert "cube: shape (2, 2, 2)" in text
    assert "edge: shape" not in text  # 12 × 12 is still shown in full


def test_report_indents_nested_groups_under_their_parent():
    lines = _plain(_run_tree()).splitlines()
    fingers = next(i for i, l in enumerate(lines) if l.startswith("fingers — per finger"))
    right = next(l for l in lines[fingers:] if "right — finger 'right'" in l)
    conditions = next(l for l in lines[fingers:] if "conditions — stability conditions" in l)
    verdict = next(l for l in lines[fingers:] if "verdict: unstable" in l)
    indent = lambda line: len(line) - len(line.lstrip(" "))
    assert indent(right) == 2 and indent(conditions) == 4 and indent(verdict) == 6


def _awkward_tree() -> Group:
    root = Group(attrs={"flag": True, "off": False, "pole": 1 - 1j, "n": 3, "x": float("nan")})
    g = root.group("odd", "edge cases", verdict="stable", ok=np.bool_(True), count=np.int64(2))
    g.add("zero_d", 2.5e-3, "m", "a scalar")
    g.add("zero_d_str", np.array("analytic"))
    g.add("zero_d_units", np.array(4.0), np.array("N"))
    g.add("empty", np.zeros((0, 3)), np.zeros((0, 3), dtype=str))
    g.add("empty_1d", [])
    g.add("strings", np.array([["a", "bb"], ["ζ", "[bold]not markup[/bold]"]]))
    g.add("poles", np.array([-1 + 2j, complex(float("nan"), float("inf"))]), "1/s")
    g.add("big_complex", np.full((20, 20), 3 - 4j))
    g.add("all_nan", np.full(30, np.nan))
    g.add("some_nan", np.r_[np.arange(20.0), np.nan])
    g.add("bools", np.array([True, False]))
    g.add("big_bools", np.ones(50, dtype=bool))
    g.add("ints", np.array([[1, -2], [3, 4]], dtype=np.int32))
    g.add("big_ints", np.arange(100))
    g.add("big_strings", np.full((20, 20), "x"))
    g.add("row", np.ones((1, 13)))
    root.group("empty_group", "nothing here")
    root.add("top_level_array", [1.0, 2.0], "m")
    return root


@pytest.mark.parametrize("render", [_plain, _terminal], ids=["plain", "terminal"])
def test_report_renders_0d_empty_string_bool_and_complex_data_without_failing(render):
    text = render(_awkward_tree())
    assert "odd" in text and "empty_group" in text


def test_report_shows_edge_cases_readably_in_plain_mode():
    text = _plain(_awkward_tree())
    assert "flag  true" in text and "off   false" in text and "pole  1.000-1.000j" in text
    assert re.search(r"zero_d\s+2\.500e-3\s+m\s+a scalar", text)
    assert re.search(r"zero_d_units\s+4\.000\s+N", text)
    assert "empty: empty, shape (0, 3)" in text
    assert "[bold]not markup[/bold]" in text  # strings are printed, not interpreted
    assert "-1.000+2.000j" in text and "nan+infj" in text
    assert "big_complex: shape (20, 20), complex128, min|z| 5.000, max|z| 5.000" in text
    assert "all_nan: shape (30,), float64, all nan" in text
    assert "some_nan: shape (21,), float64, min 0, max 19.00, 1 nan" in text
    assert "big_bools: shape (50,), bool, 50 true" in text
    assert "big_ints: shape (100,), int64, min 0, max 99" in text
    assert "(empty)" in text


def test_report_shows_root_level_arrays_before_the_first_section():
    root = Group()
    root.group("analyzer", verdict="stable")
    root.add("top_level_array", [1.0, 2.0], "m")
    text = _plain(root)
    assert text.index("top_level_array [m]") < text.index("analyzer")


def test_summary_shows_a_group_whole_when_it_names_nothing_to_summarise():
    import io

    from rich.console import Console

    from graspcli.report import render_summary
    from graspcli.results import Group

    root = Group(attrs={"name": "x"})
    root.group("summary", "a table").add("analyzer", np.array(["sliding", "rolling"]), "", "analyzer")
    console = Console(file=io.StringIO(), width=100, color_system=None)
    render_summary(root, console)
    assert "rolling" in console.file.getvalue()


# --- the answer first: headline, undecided verdicts, 80 columns --------------------------

def _cli(*argv: str, width: int = 80) -> str:
    from graspcli.cli import Environment, run

    env = Environment(stdout=Console(file=io.StringIO(), width=width, color_system=None),
                      stderr=Console(file=io.StringIO(), width=width, color_system=None))
    assert run(list(argv), env) == 0
    return env.stdout.file.getvalue()


def _planar_group(verdict: str, eigenvalues, vectors, **attrs) -> Group:
    from graspcli.results import POSE_LABELS

    g = Group(attrs={"verdict": verdict, **attrs})
    grasp = g.group("grasp")
    grasp.add("stiffness", np.diag(eigenvalues), stiffness_units(), labels=(POSE_LABELS, POSE_LABELS))
    grasp.add("eigenvalues", eigenvalues, "mixed (N/m, N/rad, N·m/rad)", labels=(("λ1", "λ2", "λ3"),))
    grasp.add("eigenvectors", vectors, "1", labels=(POSE_LABELS, ("λ1", "λ2", "λ3")))
    return g


def test_example1_default_report_fits_80_by_50_and_opens_each_section_with_verdict_margin_and_reason():
    from conftest import SPECS
    from rich.cells import cell_len

    lines = _cli("analyze", str(SPECS / "example1.yaml")).splitlines()
    assert len(lines) <= 50
    assert max(cell_len(line.rstrip()) for line in lines) <= 80
    for name, first in (("sliding", "verdict: unstable — stiffness -1.41e3 N/m along y (translation)"),
                        ("rolling", "verdict: stable — smallest eigenvalue 3.35 N·m/rad, rotation ζ; fingers hold")):
        title = next(i for i, line in enumerate(lines) if re.match(rf"─+ {name} — ", line))
        assert lines[title + 1] == first


def test_example1_detail_keeps_every_array_of_the_tree():
    from conftest import SPECS
    from graspcli import pipeline
    from graspcli.spec import load_spec

    text = _cli("analyze", str(SPECS / "example1.yaml"), "--detail", width=80)
    root = pipeline.analyze(load_spec(str(SPECS / "example1.yaml")))
    names = {path.rsplit("/", 1)[-1] for path, node in root.walk() if isinstance(node, Array)
             and not path.startswith("/spec")}
    assert {"jacobian", "E_q", "C", "D", "Q", "U_aa", "schur", "eigenvectors"} <= names
    for name in names - {"eigenvectors"}:  # eigenvectors share the eigenvalues' table
        assert re.search(rf"(^|\s){re.escape(name)}( \[|:| —|\s)", text, re.M), name
    assert "eigenvector components by row" in text


def test_every_example_spec_reports_within_80_columns_with_whole_section_titles():
    from conftest import SPECS
    from graspcli import pipeline
    from graspcli.spec import load_spec
    from rich.cells import cell_len

    for spec in sorted(SPECS.glob("*.yaml")):
        for flags in ((), ("--detail",)):
            text = _cli("analyze", str(spec), *flags)
            assert max(cell_len(line.rstrip()) for line in text.splitlines()) <= 80, (spec, flags)
            flat = " ".join(text.split())
            root = pipeline.analyze(load_spec(str(spec)))
            for name, group in root.children.items():
                if isinstance(group, Group) and name not in ("spec", "provenance"):
                    assert " ".join(group.description.split()) in flat, (spec.name, name)
                    assert "verdict: " + group.attrs["verdict"] in flat, (spec.name, name)


def test_headline_takes_the_reason_attr_without_repeating_the_verdict_and_adds_the_margin():
    from graspcli.report import headline

    g = Group(attrs={"verdict": "unstable", "reason": "unstable: stiffness −1.41e3 N/m along y (translation)",
                     "margin": -1414.2285, "margin_units": "N/m", "margin_name": "smallest eigenvalue of H"})
    assert headline(g) == "verdict: unstable — stiffness −1.41e3 N/m along y (translation)"
    g.attrs["reason"] = "every root has Re λ < 0"
    assert headline(g) == ("verdict: unstable — every root has Re λ < 0; margin -1.414e3 N/m "
                           "(smallest eigenvalue of H)")
    del g.attrs["reason"]
    g.attrs["verdict_reason"] = "Theorem 1 fails"
    assert headline(g).startswith("verdict: unstable — Theorem 1 fails; margin -1.414e3 N/m")
    assert headline(Group(attrs={"verdict": "stable"})) == "verdict: stable"
    assert headline(Group(attrs={"verdict": "stable", "margin": 2.0, "margin_units": "1/s"})) == \
        "verdict: stable — margin 2.000 1/s"


def test_headline_without_a_reason_names_the_smallest_eigenvalue_and_its_direction():
    from graspcli.report import headline

    V = np.array([[0.0, 0.0, 1.0], [0.1, 1.0, 0.0], [0.995, -0.1, 0.0]])  # columns: ζ, y, x mostly
    g = _planar_group("stable", [5.0, 20.0, 3000.0], V, margin=5.0,
                      margin_units="mixed (N/m, N/rad, N·m/rad)")
    assert headline(g) == "verdict: stable — stiffness 5.000 N·m/rad along ζ (rotation)"
    g.attrs.update(margin=20.0, verdict="unstable")
    assert headline(g) == "verdict: unstable — stiffness 20.00 N/m along y (translation)"


def test_an_undecided_verdict_says_which_eigenvalue_lies_within_which_tolerance():
    from graspcli.report import undecided_note

    g = _planar_group("not guaranteed", [3.4e201, 1e-5, -2e-7], np.eye(3), eigen_tolerance=3.4e192,
                      margin=-2e-7)
    note = undecided_note(g)
    assert "λ2 = 10.00e-6, λ3 = -200.0e-9" in note and "±3.400e192" in note and "eigen_tolerance" in note
    assert "not guaranteed" in _plain(Group(children={"sliding": g}))
    assert note in " ".join(_plain(Group(children={"sliding": g})).split())
    assert undecided_note(_planar_group("stable", [3.0, 2.0, 1.0], np.eye(3), eigen_tolerance=1e-9)) == ""


def test_huge_joint_stiffness_report_explains_not_guaranteed(tmp_path, example1_data):
    import yaml

    for finger in example1_data["planar"]["fingers"]:
        finger["joint_defaults"]["stiffness"] = 1e200
    spec = tmp_path / "stiff.yaml"
    spec.write_text(yaml.safe_dump(example1_data, allow_unicode=True))
    flat = " ".join(_cli("analyze", str(spec), "--analyzer", "sliding").split())
    assert re.search(r"not guaranteed: λ2 = \S+, λ3 = \S+ \(grasp/eigenvalues\) lie within ±\S+ "
                     r"\(eigen_tolerance = eigen_rtol · max \|λ\|\) of zero", flat)


def test_mixed_unit_matrices_too_wide_for_their_cells_get_a_legend_of_unit_blocks():
    from graspcli.results import POSE_UNITS

    units = stiffness_units(np.r_[POSE_UNITS, POSE_UNITS], np.r_[POSE_UNITS, POSE_UNITS])
    root = Group()
    labels = ("x", "y", "ζ", "x2", "y2", "ζ2")
    root.group("m").add("K", np.arange(36.0).reshape(6, 6) * 1e3 + 0.123, units, "six by six",
                        labels=(labels, labels))
    text = _plain(root, width=80)
    assert "K [by block, below] — six by six" in text
    assert re.search(r"units\s+x,y,x2,y2\s+ζ,ζ2", text) and re.search(r"x,y,x2,y2\s+N/m\s+N/rad", text)
    assert "N/m" not in text.split("units")[0]  # cells hold numbers only
    assert "…" not in text.replace("x,y,x2,y2", "")  # no digits lost to an ellipsis
    wide = _plain(root, width=200)
    assert "0.123e0" not in wide and "123.0e-3 N/m" in wide  # with room, units stay in the cells


def test_flag_columns_with_units_bool_print_true_and_false():
    root = Group()
    root.group("g").add("t", np.array([[0.5, 1.0], [0.25, 0.0]]), np.array([["m", "bool"]] * 2),
                        "flags", labels=(("a", "b"), ("len", "ok")))
    text = _plain(root)
    assert re.search(r"a\s+500\.0e-3\s+true", text) and re.search(r"b\s+250\.0e-3\s+false", text)
    assert "ok [bool]" not in text and "len [m]" in text


def test_a_section_title_too_long_for_the_rule_is_written_out_whole():
    root = Group()
    long = "a description that is far too long to fit beside the name on one rule of eighty columns"
    root.group("gravity-spring", long, verdict="stable")
    text = _plain(root, width=80)
    assert long in " ".join(text.split()) and "…" not in text


def test_brief_is_one_tab_separated_line_per_analyzer():
    from conftest import SPECS

    lines = _cli("analyze", str(SPECS / "example1.yaml"), "--brief").splitlines()
    fields = [line.split("\t") for line in lines]
    assert [f[1] for f in fields] == ["sliding", "rolling"] and all(len(f) == 6 for f in fields)
    assert fields[0][2] == "unstable" and float(fields[0][3]) == pytest.approx(-1414.2285268544, rel=1e-12)
    assert fields[0][4] == "N/m" and "along y" in fields[0][5]
    assert fields[1][:3] == [str(SPECS / "example1.yaml"), "rolling", "stable"] and fields[1][4] == "N·m/rad"


def test_a_borderline_spectrum_says_which_real_part_lies_within_which_tolerance():
    from graspcli.report import undecided_note

    g = Group(attrs={"verdict": "borderline", "max_real_part": -2e-10, "stability_tolerance": 6.3e-8})
    assert undecided_note(g) == ("borderline: the largest real part of the remaining eigenvalues, max Re λ = "
                                 "-200.0e-12 1/s, lies within ±63.00e-9 1/s (stability_tolerance = stability_rtol "
                                 "· max |λ|) of zero")
    assert undecided_note(Group(attrs={"verdict": "marginal", "scaled_eigen_tolerance": 1e-9})) == ""
