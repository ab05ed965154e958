"""Numbers written as simple expressions with an optional unit, read without ``eval``.

Grammar (whitespace ignored)::

    quantity := expr [unit]
    expr     := term (('+' | '-') term)*
    term     := factor (('*' | '/') factor)*
    factor   := ('+' | '-') factor | number | 'pi' | '(' expr ')'
              | FUNCTION '(' expr ')' | 'atan2' '(' expr ',' expr ')'
    FUNCTION := sqrt | sin | cos | tan | asin | acos | atan | exp | log

Functions work in radians (``sin(pi/6)``, ``acos(0.5)`` is an angle in rad); ``log`` is the
natural logarithm; a value outside a function's domain (``sqrt(-1)``, ``asin(2)``,
``log(0)``) is an error naming the function.

Units are converted to SI: angles ``rad``, ``deg``; lengths ``m``, ``cm``, ``mm``. A field
that expects neither accepts no unit. A unit applies to the whole expression and is written
once, at its end (``(1+sqrt(3))*20 mm``); a unit inside the expression (``1/(30 mm)``) is an
error saying so — a field's unit is fixed (a curvature is 1/m), so write such a value in SI
(``1/0.03``), where the expression cannot get the unit wrong.

>>> parse_quantity("-5*pi/6", "angle") == -5 * 3.141592653589793 / 6
True
>>> parse_quantity("30 deg", "angle")
0.5235987755982988
>>> round(parse_quantity("(1+sqrt(3))*20 mm", "length"), 12)
0.054641016151
>>> parse_quantity("atan2(1, 1)", "angle") == math.pi / 4
True
"""

from __future__ import annotations

import functools

import math
import re

from graspcli.limits import MAX_EXPRESSION_DEPTH, MAX_EXPRESSION_LENGTH

UNITS = {
    "angle": {"rad": 1.0, "deg": math.pi / 180.0},
    "length": {"m": 1.0, "cm": 0.01, "mm": 0.001},
}

#: One-argument functions: (function, domain check, what lies outside the domain).
FUNCTIONS = {
    "sqrt": (math.sqrt, lambda v: v >= 0, "a negative number"),
    "sin": (math.sin, None, ""), "cos": (math.cos, None, ""), "tan": (math.tan, None, ""),
    "asin": (math.asin, lambda v: -1 <= v <= 1, "a number outside [-1, 1]"),
    "acos": (math.acos, lambda v: -1 <= v <= 1, "a number outside [-1, 1]"),
    "atan": (math.atan, None, ""),
    "exp": (math.exp, None, ""),
    "log": (math.log, lambda v: v > 0, "a number <= 0"),
}
_ALL_UNITS = {u for table in UNITS.values() for u in table}
_ALLOWED = "numbers, + - * / ( ), pi, " + ", ".join(list(FUNCTIONS) + ["atan2"])

_TOKEN = re.compile(r"\s*(?:(\d+\.?\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?)|([A-Za-z_][A-Za-z_0-9]*)|(.))")


MAX_DEPTH = MAX_EXPRESSION_DEPTH  # nesting of parentheses and signs; deeper is not a number anyone writes


class ExpressionError(ValueError):
    """A string that is not a valid quantity; the message says what was expected."""


def _tokens(text: str) -> list[tuple[str, str]]:
    out = []
    pos = 0
    text = text.strip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:  # only trailing whitespace is left
            break
        num, name, op = m.groups()
        if num is not None:
            out.append(("num", num))
        elif name is not None:
            out.append(("name", name))
        elif op is not None:
            if op not in "+-*/(),":
                raise ExpressionError(f"unexpected character {op!r} in {text!r}")
            out.append(("op", op))
        pos = m.end()
    return out


class _Parser:
    def __init__(self, tokens: list[tuple[str, str]], text: str):
        self.toks = tokens
        self.i = 0
        self.text = text
        self.depth = 0

    def peek(self):
        return self.toks[self.i] if self.i < len(self.toks) else (None, None)

    def take(self):
        tok = self.peek()
        self.i += 1
        return tok

    def expect(self, value: str) -> None:
        kind, val = self.take()
        if val != value:
            self.misplaced_unit(kind, val)
            raise ExpressionError(f"expected {value!r} in {self.text!r}")

    def misplaced_unit(self, kind, val) -> None:
        """A unit where the grammar wants an operator: say that, not "expected ')'"."""
        if kind == "name" and val in _ALL_UNITS:
            raise ExpressionError(
                f"unit {val!r} inside the expression {self.text!r}: a unit may only end the whole "
                f"expression (e.g. '(1+sqrt(3))*20 mm'); write this value in SI without a unit instead")

    def expr(self) -> float:
        v = self.term()
        while self.peek() in (("op", "+"), ("op", "-")):
            _, op = self.take()
            v = v + self.term() if op == "+" else v - self.term()
        return v

    def term(self) -> float:
        v = self.factor()
        while self.peek() in (("op", "*"), ("op", "/")):
            _, op = self.take()
            rhs = self.factor()
            if op == "/" and rhs == 0:
                raise ExpressionError(f"division by zero in {self.text!r}")
            v = v * rhs if op == "*" else v / rhs
        return v

    def factor(self) -> float:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise ExpressionError(f"expression nested too deeply: {self.text[:40]!r}…")
        try:
            return self._factor()
        finally:
            self.depth -= 1

    def _factor(self) -> float:
        kind, val = self.take()
        if kind == "op" and val in "+-":
            f = self.factor()
            return f if val == "+" else -f
        if kind == "num":
            return float(val)
        if kind == "name" and val == "pi":
            return math.pi
        if kind == "name" and val in FUNCTIONS:
            function, domain, outside = FUNCTIONS[val]
            self.expect("(")
            v = self.expr()
            self.expect(")")
            if domain is not None and not domain(v):
                raise ExpressionError(f"{val} of {outside} ({v:g}) in {self.text!r}")
            return function(v)
        if kind == "name" and val == "atan2":
            self.expect("(")
            y = self.expr()
            self.expect(",")
            x = self.expr()
            self.expect(")")
            return math.atan2(y, x)
        if kind == "op" and val == "(":
            v = self.expr()
            self.expect(")")
            return v
        if kind is None:
            raise ExpressionError(f"incomplete expression {self.text!r}")
        self.misplaced_unit(kind, val)
        raise ExpressionError(f"unexpected {val!r} in {self.text!r} (allowed: {_ALLOWED})")


def parse_quantity(value, kind: str | None = None) -> float:
    """A number, or a string expression with an optional unit of ``kind``, in SI units.

    ``kind`` is "angle", "length" or None (no unit allowed). Raises ExpressionError.
    """
    if isinstance(value, bool):
        raise ExpressionError(f"expected a number, got {value!r}")
    if isinstance(value, (int, float)):
        try:
            v = float(value)
        except OverflowError:
            raise ExpressionError(f"number too large: {str(value)[:20]}…") from None
    elif isinstance(value, str):
        v = _expression(value, kind)
    else:
        raise ExpressionError(f"expected a number or an expression string, got {type(value).__name__}")
    if not math.isfinite(v):
        raise ExpressionError(f"expected a finite number, got {value!r}")
    return v


@functools.lru_cache(maxsize=4096)
def _expression(value: str, kind: str | None) -> float:
    """The value of one expression string in SI units (a batch of specs repeats the same few
    texts — "pi/6", "20 mm" — so each is parsed once per process; errors are not kept)."""
    if len(value) > MAX_EXPRESSION_LENGTH:
        raise ExpressionError(f"expression longer than {MAX_EXPRESSION_LENGTH:,} characters (the limit): "
                              f"{value[:40]!r}…")
    toks = _tokens(value)
    factor = 1.0
    allowed = UNITS.get(kind or "", {})
    if toks and toks[-1][0] == "name" and toks[-1][1] not in ("pi", "atan2", *FUNCTIONS):
        unit = toks[-1][1]
        if unit not in allowed:
            hint = f" (allowed units: {', '.join(allowed)})" if allowed else " (this field takes no unit: SI)"
            raise ExpressionError(f"unknown unit {unit!r} in {value!r}{hint}")
        factor = allowed[unit]
        toks = toks[:-1]
    if not toks:
        raise ExpressionError(f"expected a number or expression, got {value!r}")
    p = _Parser(toks, value)
    try:
        v = p.expr()
    except (OverflowError, ValueError) as exc:
        if isinstance(exc, ExpressionError):
            raise
        raise ExpressionError(f"number too large in {value[:40]!r}") from None
    if p.i != len(toks):
        p.misplaced_unit(*toks[p.i])
        raise ExpressionError(f"unexpected {toks[p.i][1]!r} in {value!r}")
    v *= factor
    return v
