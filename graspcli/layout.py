"""The report's building blocks — text, tables, rules, stacks — without rich, and their plain text.

A report is built of these records (:class:`Text`, :class:`Table`, :class:`Rule`, :class:`Stack`,
:class:`Padding`), each the rich renderable of the same name and arguments in waiting
(``__rich__``), so a rich console prints them as it printed rich's own. Where the output carries no
styles — not a terminal: a pipe, a file, a CI log — the common layouts are written here as plain
text, byte for byte what rich writes there, without importing rich (~30 ms of start-up) or running
its layout engine (~20 ms for a report): :class:`PlainConsole`. Whatever it does not lay out the
same way for certain (a word longer than the line, a table too wide for the console, characters
of other widths than one cell, markup in a plain string) goes to a rich console made then, as
before; a terminal gets rich's console from the start (colours). ``tests/test_layout.py`` compares the two outputs on the example specs'
reports at several widths, and on constructed cases at the edges.
"""

from __future__ import annotations

import os
import re
import sys
from typing import Any, Callable, Union

#: Characters written here as one cell each, as rich measures them (a test checks every one):
#: printable ASCII, Latin-1 to the spacing modifiers, Greek, phonetic extensions (ᵀ), Latin
#: extended additional (ẽ), general punctuation (not the zero-width ones), super- and subscripts,
#: currency, letterlike symbols, number forms, arrows and mathematical operators. Anything else
#: (combining marks, East Asian wide characters, emoji, controls) leaves the layout to rich.
_ONE_CELL = re.compile("[\u0020-\u007e\u00a0-\u02ff\u0370-\u03ff\u1d00-\u1dbf\u1e00-\u1eff\u2010-\u2027"
                       "\u2030-\u205e\u2070-\u20cf\u2100-\u22ff]*")
_WORD = re.compile(r"\s*\S+\s*")  # rich._wrap's words: a word and the whitespace around it
_TRAILING_SPACE = re.compile(r"\s+$")


def one_cell_each(text: str) -> bool:
    """Whether every character of ``text`` is printable and one cell wide (see :data:`_ONE_CELL`)."""
    return text.isprintable() and _ONE_CELL.fullmatch(text) is not None


def cell_len(text: str) -> int:
    """The width of ``text`` in terminal cells, as rich measures it."""
    if one_cell_each(text):
        return len(text)
    from rich.cells import cell_len as rich_cell_len

    return rich_cell_len(text)


class Unsupported(Exception):
    """A layout that the plain writer does not reproduce; rich renders it."""


# --- the records ---------------------------------------------------------------------------


class Text:
    """rich.text.Text's constructor, ``append`` and ``assemble``: a base text and style, then
    appended pieces with their styles (replayed in order on the rich Text)."""

    __slots__ = ("_base", "_style", "_pieces")

    def __init__(self, text: str = "", style: str = ""):
        self._base, self._style, self._pieces = text, style, []

    @classmethod
    def assemble(cls, *parts: Union[str, tuple[str, str]]) -> Text:
        text = cls()
        for part in parts:
            text.append(*((part,) if isinstance(part, str) else part))
        return text

    def append(self, text: str, style: Union[str, None] = None) -> Text:
        self._pieces.append((text, style))
        return self

    @property
    def plain(self) -> str:
        return self._base + "".join(text for text, _ in self._pieces)

    def __bool__(self) -> bool:
        return bool(self.plain)

    def __len__(self) -> int:
        return len(self.plain)

    def __rich__(self):
        from rich.text import Text as RichText

        text = RichText(self._base, style=self._style)
        for piece, style in self._pieces:
            text.append(piece, style=style)
        return text


class Rule:
    """rich.rule.Rule: a horizontal line across the console, the title centred in it."""

    __slots__ = ("title", "kwargs")

    def __init__(self, title: Union[Text, str] = "", **kwargs):
        self.title, self.kwargs = title, kwargs

    def __rich__(self):
        from rich.rule import Rule as RichRule

        return RichRule(_rich(self.title), **self.kwargs)


class Table:
    """rich.table.Table (and ``Table.grid``): columns with their options, rows of cells."""

    def __init__(self, **kwargs):
        self.kwargs, self.grid, self.columns, self.rows = kwargs, False, [], []

    @classmethod
    def grid(cls, **kwargs) -> Table:
        table = cls(**kwargs)
        table.grid = True
        return table

    def add_column(self, header: Union[Text, str] = "", **kwargs) -> None:
        self.columns.append((header, kwargs))

    def add_row(self, *cells: Union[Text, str]) -> None:
        self.rows.append(cells)

    def __rich__(self):
        from rich.table import Table as RichTable

        table = RichTable.grid(**self.kwargs) if self.grid else RichTable(**self.kwargs)
        for header, kwargs in self.columns:
            table.add_column(_rich(header), **kwargs)
        for cells in self.rows:
            table.add_row(*(_rich(c) for c in cells))
        return table


class Stack:
    """rich.console.Group: renderables one below the other."""

    __slots__ = ("renderables",)

    def __init__(self, *renderables):
        self.renderables = renderables

    def __rich__(self):
        from rich.console import Group

        return Group(*(_rich(r) for r in self.renderables))


class Padding:
    """rich.padding.Padding: a renderable with space around it."""

    __slots__ = ("renderable", "pad", "kwargs")

    def __init__(self, renderable, pad, **kwargs):
        self.renderable, self.pad, self.kwargs = renderable, pad, kwargs

    def __rich__(self):
        from rich.padding import Padding as RichPadding

        return RichPadding(_rich(self.renderable), self.pad, **self.kwargs)


Renderable = Union[Text, Rule, Table, Stack, Padding, str]


def _rich(renderable):
    return renderable.__rich__() if hasattr(renderable, "__rich__") else renderable


# --- plain text, as rich writes it without styles ------------------------------------------


def plain_lines(renderable: Renderable, width: int) -> list[str]:
    """The lines rich's ``Console.print(renderable)`` writes on a console ``width`` cells wide
    without styles; :class:`Unsupported` where this writer does not reproduce rich's layout."""
    if width < 8:
        raise Unsupported("narrow console")
    if isinstance(renderable, Text):
        return _text_lines(renderable, width)
    if isinstance(renderable, Table):
        return _table_lines(renderable, width)
    if isinstance(renderable, Rule):
        return [_rule_line(renderable, width)]
    if isinstance(renderable, Stack):
        return [line for r in renderable.renderables for line in plain_lines(r, width)]
    if isinstance(renderable, Padding):
        return _padding_lines(renderable, width)
    raise Unsupported(type(renderable).__name__)


def _padding_lines(padding: Padding, width: int) -> list[str]:
    """rich.padding.Padding without vertical padding: the renderable laid out in the width it
    measures (``expand=False``) or in the whole width, less the padding; each line filled out."""
    top, right, bottom, left = _padding(padding.pad)
    if top or bottom or set(padding.kwargs) - {"expand"}:
        raise Unsupported("padding options")
    if padding.kwargs.get("expand", True):
        outer = width
    else:
        outer = min(_measure(padding.renderable, width) + left + right, width)
    inner = outer - left - right
    return [" " * left + line.ljust(inner) + " " * right for line in plain_lines(padding.renderable, inner)]


def _measure(renderable: Renderable, width: int) -> int:
    """The maximum of rich's Measurement.get: the width the renderable takes at most, given ``width``."""
    if width < 1:
        raise Unsupported("no width")
    if isinstance(renderable, Text):
        widest = max(len(line) for line in _simple(renderable).split("\n"))
    elif isinstance(renderable, Table):
        _table_lines(renderable, width)  # a table that fits the width, or Unsupported
        widest = sum(_column_widths(renderable)[0])
    elif isinstance(renderable, Rule):
        widest = 1
    elif isinstance(renderable, Stack) and renderable.renderables:
        widest = max(_measure(r, width) for r in renderable.renderables)
    elif isinstance(renderable, Padding):
        top, right, bottom, left = _padding(renderable.pad)
        if width - left - right < 1:
            raise Unsupported("no width")
        widest = min(_measure(renderable.renderable, width - left - right) + left + right, width)
    else:
        raise Unsupported(type(renderable).__name__)
    return min(widest, width)


def _simple(text: Text) -> str:
    plain = text.plain
    if not all(one_cell_each(line) for line in plain.split("\n")):
        raise Unsupported("characters of other widths")
    return plain


def _text_lines(text: Text, width: int) -> list[str]:
    """rich.text.Text.wrap with the default justification and overflow: each line broken at
    words (rich._wrap.divide_line), whitespace past the width dropped, the rest kept."""
    lines = []
    for line in _simple(text).split("\n"):
        breaks, offset = [], 0
        for match in _WORD.finditer(line):
            start, word = match.start(), match.group(0)
            length = len(word.rstrip())
            if width - offset >= length:
                offset += len(word)
            elif length > width:
                raise Unsupported("a word longer than the line")  # rich folds it
            elif offset and start:
                breaks.append(start)
                offset = len(word)
        for a, b in zip([0, *breaks], [*breaks, len(line)]):
            piece = line[a:b]
            if len(piece) > width:  # Text.rstrip_end
                space = _TRAILING_SPACE.search(piece)
                if space is not None:
                    piece = piece[:len(piece) - min(len(space.group(0)), len(piece) - width)]
            lines.append(piece)
    return lines


def _rule_line(rule: Rule, width: int) -> str:
    """rich.rule.Rule, centred title: ``─── title ───`` filling the width."""
    if set(rule.kwargs) - {"style"}:
        raise Unsupported("rule options")
    title = rule.title
    if isinstance(title, str):
        if title:
            raise Unsupported("a markup title")
        return "─" * width
    plain = _simple(title).replace("\n", " ")
    if not plain:
        return "─" * width
    if len(plain) > width - 4:
        raise Unsupported("a title cut short")
    side = (width - len(plain)) // 2
    right = "─" * min(side + 1, width - (side - 1) - len(plain))
    return ("─" * (side - 1) + " " + plain + " " + right)[:width].ljust(width)


#: rich.table.Table's options and the values the plain writer lays out (anything else: rich)
_TABLE_DEFAULTS = {"box": "heavy_head", "show_edge": True, "pad_edge": True, "header_style": "table.header",
                   "padding": (0, 1), "collapse_padding": False, "show_header": True, "expand": False}
_GRID_DEFAULTS = {"box": None, "show_edge": False, "pad_edge": False, "padding": 0, "collapse_padding": True,
                  "show_header": False, "expand": False}
_TABLE_OPTIONS = {"box", "show_edge", "pad_edge", "header_style", "padding", "collapse_padding", "show_header",
                  "expand"}
_COLUMN_OPTIONS = {"style", "justify", "overflow", "no_wrap", "header_style"}


def _padding(pad) -> tuple[int, int, int, int]:
    """rich.padding.Padding.unpack"""
    if isinstance(pad, int):
        return pad, pad, pad, pad
    if len(pad) == 1:
        return pad[0], pad[0], pad[0], pad[0]
    if len(pad) == 2:
        return pad[0], pad[1], pad[0], pad[1]
    if len(pad) == 4:
        return tuple(pad)
    raise Unsupported("padding")


def _column_widths(table: Table) -> tuple[list[int], list[tuple[int, int]], list[list[str]]]:
    """Each column's widest cell plus its padding (rich's measure), the padding (left, right)
    and the rows' texts, the header first; :class:`Unsupported` for what rich lays out otherwise."""
    if set(table.kwargs) - _TABLE_OPTIONS:
        raise Unsupported("table options")
    options = {**(_GRID_DEFAULTS if table.grid else _TABLE_DEFAULTS), **table.kwargs}
    if options["box"] is not None or options["expand"]:
        raise Unsupported("a box or an expanding table")
    top, right, bottom, left = _padding(options["padding"])
    if top or bottom:
        raise Unsupported("vertical padding")
    n = len(table.columns)
    if n == 0 or any(len(cells) > n for cells in table.rows):
        raise Unsupported("no columns, or more cells than columns")
    for _, kwargs in table.columns:
        if set(kwargs) - _COLUMN_OPTIONS or kwargs.get("justify", "left") not in ("left", "right", "center"):
            raise Unsupported("column options")
    rows = ([[header for header, _ in table.columns]] if options["show_header"] else [])
    rows += [list(cells) + [""] * (n - len(cells)) for cells in table.rows]
    texts = []
    for row in rows:
        line = []
        for cell in row:
            if isinstance(cell, str):
                if cell:
                    raise Unsupported("a markup string")  # rich would read markup and emoji in it
                line.append("")
            elif isinstance(cell, Text):
                plain = _simple(cell)
                if "\n" in plain:
                    raise Unsupported("a cell of several lines")
                line.append(plain)
            else:
                raise Unsupported("a cell that is not text")
        texts.append(line)
    pads = []
    for j in range(n):  # Table._get_padding_width and _get_cells' get_padding, which must agree
        pad_left, pad_right = left, right
        if options["collapse_padding"]:
            measured = (0, right)
            if j:
                pad_left = max(0, left - right)
        else:
            measured = (left, right)
        if not options["pad_edge"]:
            if j == 0:
                pad_left, measured = 0, (0, measured[1])
            if j == n - 1:
                pad_right, measured = 0, (measured[0], 0)
        if pad_left + pad_right != sum(measured):
            raise Unsupported("padding that measures otherwise than it renders")
        pads.append((pad_left, pad_right))
    widths = [max(len(line[j]) + sum(pads[j]) for line in texts) for j in range(n)] if texts else [0] * n
    return widths, pads, texts


def _table_lines(table: Table, width: int) -> list[str]:
    """rich.table.Table without a box, every column as wide as its widest cell plus padding
    (rich's own widths when the table fits the console; a wider table is rich's to shrink)."""
    widths, pads, texts = _column_widths(table)
    if 0 in widths:  # rich renders such a column 1 wide but measures it 0 wide
        raise Unsupported("an empty column")
    if sum(widths) > width:
        raise Unsupported("a table wider than the console")
    out = []
    for line in texts:
        cells = []
        for j, plain in enumerate(line):
            (pad_left, pad_right), inner = pads[j], widths[j] - sum(pads[j])
            justify = table.columns[j][1].get("justify", "left")
            if justify == "left":
                body = plain.ljust(inner)
            elif justify == "right":
                body = plain.rstrip().rjust(inner)
            else:
                body = plain.rstrip()
                body = " " * ((inner - len(body)) // 2) + body
                body = body.ljust(inner)
            cells.append(" " * pad_left + body + " " * pad_right)
        out.append("".join(cells))
    return out


# --- the console ----------------------------------------------------------------------------


class PlainConsole:
    """Standard output (or error) where rich's ``Console`` would write no styles, written to
    without rich; what it does not lay out goes to the rich console ``make_rich`` returns.

    Made by :meth:`detect` only where rich would decide so: not a terminal (``isatty``), no
    FORCE_COLOR, TTY_COMPATIBLE or TTY_INTERACTIVE in the environment, no IPython or IDLE, not
    Windows, a UTF encoding; its width is rich's (``COLUMNS``, else the terminal of standard
    input, output or error, else 80), read at each print as rich reads it.
    """

    def __init__(self, stderr: bool, make_rich: Callable[[], Any], environ=None, file=None):
        self.stderr, self._file = stderr, file
        self._make_rich = make_rich
        self._environ = os.environ if environ is None else environ
        columns, lines = self._environ.get("COLUMNS"), self._environ.get("LINES")
        self._width = int(columns) if columns is not None and columns.isdigit() else None
        self._height = int(lines) if lines is not None and lines.isdigit() else None

    @classmethod
    def detect(cls, stderr: bool, make_rich: Callable[[], Any], environ=None) -> PlainConsole | None:
        """A PlainConsole for the stream, or None where rich's Console might write styles or
        lay the text out otherwise."""
        environ = os.environ if environ is None else environ
        if sys.platform == "win32" or any(k in environ for k in ("FORCE_COLOR", "TTY_COMPATIBLE", "TTY_INTERACTIVE")):
            return None
        import builtins

        if hasattr(builtins, "get_ipython") or "idlelib" in sys.modules:
            return None
        console = cls(stderr, make_rich, environ)
        file = console._raw_file()
        if file is None or getattr(file, "rich_proxied_file", None) is not None:
            return None
        isatty = getattr(file, "isatty", None)
        try:
            if isatty is not None and isatty():
                return None
        except ValueError:  # a closed file: rich says "not a terminal" as well
            pass
        if not (getattr(file, "encoding", "utf-8") or "utf-8").lower().startswith("utf"):
            return None  # rich draws rules in ASCII then
        return console

    def _raw_file(self):
        if self._file is not None:
            return self._file
        return sys.stderr if self.stderr else sys.stdout

    @property
    def file(self):
        return self._raw_file()

    @property
    def width(self) -> int:
        """rich.console.Console.size's width (never a legacy Windows console here)."""
        if self._width is not None and self._height is not None:
            return self._width
        width = None
        for fd in _STD_STREAMS:
            try:
                width, _ = os.get_terminal_size(fd)
            except (AttributeError, ValueError, OSError):
                pass
            else:
                break
        columns = self._environ.get("COLUMNS")
        if columns is not None and columns.isdigit():
            width = int(columns)
        width = width or 80
        return width if self._width is None else self._width

    def rich(self):
        """The rich console of the same stream (made on first use)."""
        return self._make_rich()

    def print(self, renderable: Renderable) -> None:
        """``Console.print(renderable)``: as plain text where this module lays it out, else by rich."""
        try:
            lines = plain_lines(renderable, self.width)
        except Unsupported:
            self.rich().print(_rich(renderable))
            return
        self.write("".join(line + "\n" for line in lines))

    def print_as_is(self, text: str) -> None:
        """``Console.print(Text(text), soft_wrap=True)``: the text as it is, one line."""
        if not text.isprintable():  # rich strips some control characters and expands tabs
            from rich.text import Text as RichText

            self.rich().print(RichText(text), soft_wrap=True)
            return
        self.write(text + "\n")

    def write(self, text: str) -> None:
        file = self.file
        try:
            file.write(text)
        except UnicodeEncodeError as error:  # worded as rich words it
            error.reason = f"{error.reason}\n*** You may need to add PYTHONIOENCODING=utf-8 to your environment ***"
            raise
        file.flush()


def _fileno(stream, default: int) -> int:
    try:
        return stream.fileno()
    except Exception:
        return default


#: rich.console's _STD_STREAMS: the descriptors whose terminal gives the width
_STD_STREAMS = (_fileno(sys.__stdin__, 0), _fileno(sys.__stdout__, 1), _fileno(sys.__stderr__, 2))
