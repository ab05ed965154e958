"""graspcli.layout: the plain writer writes exactly what rich writes on a console without styles,
and hands what it does not lay out to rich."""

from __future__ import annotations

import io
import os
import random

import pytest
from rich.cells import cell_len as rich_cell_len
from rich.console import Console

from graspcli import layout, pipeline
from graspcli.layout import PlainConsole, Rule, Stack, Table, Text, Unsupported
from graspcli.report import render_report, render_summary
from graspcli.spec import load_spec
from tests.conftest import SPECS


def rich_output(renderables, width: int) -> str:
    out = io.StringIO()
    console = Console(file=out, width=width, highlight=False, emoji=False)
    for r in renderables:
        console.print(r)
    return out.getvalue()


def plain_console(width: int, out: io.StringIO, fallbacks: list) -> PlainConsole:
    def make_rich():
        fallbacks.append(width)
        return Console(file=out, width=width, highlight=False, emoji=False)

    return PlainConsole(False, make_rich, environ={"COLUMNS": str(width), "LINES": "25"}, file=out)


def plain_output(renderables, width: int) -> tuple[str, int]:
    """What a PlainConsole writes, and how many renderables it handed to rich."""
    out, fallbacks = io.StringIO(), []
    console = plain_console(width, out, fallbacks)
    for r in renderables:
        console.print(r)
    return out.getvalue(), len(fallbacks)


@pytest.fixture(scope="module")
def example_roots():
    roots = {}
    for path in sorted(SPECS.glob("*.yaml")):
        model = load_spec(str(path))
        root = pipeline.analyze(model)
        root.children["provenance"] = pipeline.provenance(model)
        roots[path.stem] = root
    return roots


@pytest.mark.parametrize("render, without_rich", [(render_summary, 5), (render_report, 1)], ids=["summary", "detail"])
def test_reports_of_every_example_spec_are_the_same_text_as_rich_writes_at_every_width(example_roots, render,
                                                                                        without_rich):
    plain_written = 0
    for name, root in example_roots.items():
        for width in (40, 80, 120):
            expected = io.StringIO()
            render(root, Console(file=expected, width=width, highlight=False, emoji=False))
            out, fallbacks = io.StringIO(), []
            render(root, plain_console(width, out, fallbacks))
            assert out.getvalue() == expected.getvalue(), (name, width)
            plain_written += not fallbacks
    # reports written without rich at all (the others have a table wider than the console or a combining mark)
    assert plain_written >= without_rich


def test_the_example1_summary_is_written_without_rich_at_the_usual_widths(example_roots):
    for width in (80, 100, 120):
        out, fallbacks = io.StringIO(), []
        render_summary(example_roots["example1"], plain_console(width, out, fallbacks))
        assert not fallbacks and "verdict: stable" in out.getvalue()


WORDS = ["a", "ab", "abc", "stiffness", "ζ", "λ2", "—", "N·m/rad", "x=1", "(expected),", "1.234e-3", "…",
         "0123456789abcdef", "mmmmmmmmmmmmmmmmmmmmmmmmmmmm"]


def random_text(rng: random.Random) -> str:
    parts = []
    for _ in range(rng.randint(0, 30)):
        parts.append(rng.choice(WORDS))
        parts.append(rng.choice([" ", " ", " ", "  ", "   ", "\n", ""]))
    text = "".join(parts)
    return (" " * rng.randint(0, 2)) + text if rng.random() < 0.2 else text


def random_table(rng: random.Random) -> Table:
    if rng.random() < 0.3:
        table = Table.grid(padding=rng.choice([(0, 2), (0, 1), 0, (0, 1, 0, 2)]))
    else:
        table = Table(box=None, show_edge=False, pad_edge=rng.random() < 0.3, header_style="bold",
                      **({"padding": (0, rng.randint(0, 2))} if rng.random() < 0.3 else {}))
    for _ in range(rng.randint(1, 5)):
        header = Text(rng.choice(["", "x", "value", "min_eig_U_aa", "units "]))
        table.add_column(header, justify=rng.choice(["left", "right", "center"]), style=rng.choice(["", "dim"]),
                         overflow="fold")
    for _ in range(rng.randint(0, 5)):
        cells = [Text(rng.choice(["", "0", "1.000e3", "stable  ", " x", "-347.5e-3", "ζ (N·m/rad)", "a b"]))
                 for _ in range(rng.randint(0, len(table.columns)))]
        table.add_row(*cells)
    return table


def random_renderable(rng: random.Random):
    kind = rng.random()
    if kind < 0.4:
        text = Text(random_text(rng), style=rng.choice(["", "dim"]))
        for _ in range(rng.randint(0, 3)):
            text.append(random_text(rng)[:20], style=rng.choice([None, "cyan", "bold red"]))
        return text
    if kind < 0.55:
        return Rule(Text(random_text(rng)[:70], style="bold"), style="bold") if rng.random() < 0.9 else Rule()
    if kind < 0.9:
        return random_table(rng)
    return Stack(Text(random_text(rng)), random_table(rng))


def test_constructed_text_rules_and_tables_are_the_same_text_as_rich_writes():
    rng = random.Random(12)
    written = 0
    for case in range(600):
        renderable = random_renderable(rng)
        width = rng.randint(8, 90)
        plain, fallbacks = plain_output([renderable], width)
        assert plain == rich_output([renderable], width), (case, width)
        written += not fallbacks
    assert written > 300  # most of them without rich


def test_what_the_plain_writer_does_not_lay_out_goes_to_rich():
    wide = Table(box=None, show_edge=False, pad_edge=False)
    wide.add_column(Text("x" * 50))
    wide.add_column(Text("y" * 50))
    cases = [Text("a" * 30 + " b"), Text("中文 text"), Text("c\u0303 = 1"), wide, Rule(Text("t" * 40)),
             Table(box=None, show_edge=False), Text("with\ttab")]
    for r in cases:
        with pytest.raises(Unsupported):
            layout.plain_lines(r, 20 if not isinstance(r, Table) else 80)
        plain, fallbacks = plain_output([r], 20)
        assert fallbacks == 1 and plain == rich_output([r], 20)


def test_markup_in_a_plain_string_cell_is_left_to_rich():
    table = Table(box=None, show_edge=False, pad_edge=False)
    table.add_column(Text("a"))
    table.add_row("[bold]x[/bold] :smile:")
    plain, fallbacks = plain_output([table], 40)
    assert fallbacks == 1 and plain == rich_output([table], 40) and "[bold]" not in plain


def test_every_character_taken_as_one_cell_is_one_cell_for_rich():
    pattern = layout._ONE_CELL.pattern
    ranges = [(ord(pattern[i]), ord(pattern[i + 2])) for i in range(1, len(pattern) - 3, 3)]
    assert ranges[0] == (0x20, 0x7E)
    checked = 0
    for lo, hi in ranges:
        for code in range(lo, hi + 1):
            ch = chr(code)
            if layout.one_cell_each(ch):
                assert rich_cell_len(ch) == 1, hex(code)
                checked += 1
    assert checked > 1000
    for other in ("中", "\u0303", "\u200b", "😀", "\t", "\x07", "\u2028"):
        assert not layout.one_cell_each(other)
        assert layout.cell_len(other) == rich_cell_len(other)


def test_plain_lines_as_they_are_match_richs_soft_wrapped_text():
    from rich.text import Text as RichText

    for text in ("ok         specs/example1.yaml", "  note: ζ — 3 N·m", "", "x" * 300, "a\tb", "bell\x07 \r cr",
                 "[red]not markup[/red] :100:"):
        out, fallbacks = io.StringIO(), []
        plain_console(40, out, fallbacks).print_as_is(text)
        expected = io.StringIO()
        Console(file=expected, width=40, highlight=False, emoji=False).print(RichText(text), soft_wrap=True)
        assert out.getvalue() == expected.getvalue(), text
        assert bool(fallbacks) == (not text.isprintable())


@pytest.mark.parametrize("environ", [{}, {"COLUMNS": "100"}, {"COLUMNS": "57", "LINES": "10"}, {"LINES": "30"},
                                     {"COLUMNS": "wide"}])
def test_the_width_is_richs(environ):
    file = io.StringIO()
    assert PlainConsole(False, None, environ=environ, file=file).width == Console(file=file, _environ=environ).width


def test_only_output_without_styles_gets_a_plain_console(monkeypatch):
    def make_rich():
        raise AssertionError("not needed")

    read, write = os.pipe()
    with os.fdopen(write, "w", encoding="utf-8") as pipe:
        for name in ("FORCE_COLOR", "TTY_COMPATIBLE", "TTY_INTERACTIVE"):
            monkeypatch.delenv(name, raising=False)
        monkeypatch.setattr("sys.stdout", pipe)
        console = PlainConsole.detect(False, make_rich)
        assert console is not None and Console(file=pipe).color_system is None
        for name in ("FORCE_COLOR", "TTY_COMPATIBLE"):
            monkeypatch.setenv(name, "1")
            assert PlainConsole.detect(False, make_rich) is None and Console(file=pipe).color_system is not None
            monkeypatch.delenv(name)
        latin = io.TextIOWrapper(io.BytesIO(), encoding="latin-1")
        monkeypatch.setattr("sys.stdout", latin)
        assert PlainConsole.detect(False, make_rich) is None  # rich draws ASCII rules there
    os.close(read)
    leader, follower = os.openpty()
    with os.fdopen(follower, "w", encoding="utf-8") as tty:
        monkeypatch.setattr("sys.stdout", tty)
        assert PlainConsole.detect(False, make_rich) is None
    os.close(leader)
