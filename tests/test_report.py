"""The text report: engineering notation, verdict colours, units placement, robustness."""

from __future__ import annotations

import io
import re

import numpy as np
import pytest
from rich.console import Console

from graspcli import FORMAT_VERSION
from graspcli.report import eng, render_report
from graspcli.results import POSE_UNITS, Group, stiffness_units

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
