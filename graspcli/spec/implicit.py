"""Implicit surfaces written as expressions of x, y, z: ``S(x, y, z) = 0`` (the modal paper's
eq. 60), read without ``eval`` and evaluated on stacks of points.

Grammar (whitespace ignored; lengths in m, angles in rad)::

    expr   := term (('+' | '-') term)*
    term   := unary (('*' | '/') unary)*
    unary  := ('+' | '-') unary | power
    power  := atom (('^' | '**') unary)?
    atom   := number | x | y | z | pi | FUNCTION '(' expr ')' | atan2 '(' expr ',' expr ')' | '(' expr ')'

with the functions of :mod:`graspcli.spec.expr` (sqrt sin cos tan asin acos atan exp log) and
``abs``. Convention: S < 0 inside the object, S > 0 outside, so ∇S is the outward normal.

>>> S = parse_surface("x^2/0.03^2 + z^2/0.02^2 - 1")
>>> float(S(np.array([0.03]), np.array([0.0]), np.array([0.0]))[0])
0.0
>>> parse_surface("x^2 + q")
Traceback (most recent call last):
...
graspcli.errors.SpecError: surface expression: unknown name 'q' (expected x, y, z, pi, sqrt, sin, cos, tan, asin, acos, atan, exp, log, abs, atan2)
"""

from __future__ import annotations

import re

import numpy as np

from graspcli.errors import SpecError
from graspcli.limits import MAX_EXPRESSION_DEPTH, MAX_EXPRESSION_LENGTH

FUNCTIONS = {"sqrt": np.sqrt, "sin": np.sin, "cos": np.cos, "tan": np.tan, "asin": np.arcsin, "acos": np.arccos,
             "atan": np.arctan, "exp": np.exp, "log": np.log, "abs": np.abs}
VARIABLES = ("x", "y", "z")
_NAMES = ", ".join([*VARIABLES, "pi", *FUNCTIONS, "atan2"])
_TOKEN = re.compile(r"\s*(?:(\d+\.?\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?)|([A-Za-z_][A-Za-z_0-9]*)|(\*\*|.))")


def _error(message: str) -> SpecError:
    return SpecError(f"surface expression: {message}")


def _tokens(text: str) -> list[tuple[str, str]]:
    out, pos = [], 0
    text = text.rstrip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:  # only trailing whitespace is left
            break
        number, name, op = m.groups()
        if number is not None:
            out.append(("num", number))
        elif name is not None:
            if name not in (*VARIABLES, "pi", *FUNCTIONS, "atan2"):
                raise _error(f"unknown name {name!r} (expected {_NAMES})")
            out.append(("name", name))
        elif op is not None and op.strip():
            if op not in ("+", "-", "*", "/", "^", "**", "(", ")", ","):
                raise _error(f"unexpected character {op!r}")
            out.append(("op", "^" if op == "**" else op))
        pos = m.end()
    return out


class _Parser:
    """Recursive descent to a tree of tuples: ("num", v), ("var", i), (op, a, b), ("neg", a), (f, a)."""

    def __init__(self, tokens):
        self.toks, self.i, self.depth = tokens, 0, 0

    def peek(self):
        return self.toks[self.i] if self.i < len(self.toks) else ("end", "")

    def take(self, value=None):
        tok = self.peek()
        if value is not None and tok[1] != value:
            raise _error(f"expected {value!r}, got {tok[1] or 'the end'}")
        self.i += 1
        return tok

    def nest(self):
        self.depth += 1
        if self.depth > MAX_EXPRESSION_DEPTH:
            raise _error(f"nested more than {MAX_EXPRESSION_DEPTH} deep (the limit)")

    def expr(self):
        node = self.term()
        while self.peek()[1] in ("+", "-"):
            op = self.take()[1]
            node = (op, node, self.term())
        return node

    def term(self):
        node = self.unary()
        while self.peek()[1] in ("*", "/"):
            op = self.take()[1]
            node = (op, node, self.unary())
        return node

    def unary(self):
        if self.peek()[1] in ("+", "-"):
            self.nest()
            sign = self.take()[1]
            inner = self.unary()
            self.depth -= 1
            return ("neg", inner) if sign == "-" else inner
        return self.power()

    def power(self):
        node = self.atom()
        if self.peek()[1] == "^":
            self.take()
            self.nest()
            node = ("^", node, self.unary())
            self.depth -= 1
        return node

    def atom(self):
        kind, val = self.take()
        if kind == "num":
            return ("num", float(val))
        if kind == "name":
            if val in VARIABLES:
                return ("var", VARIABLES.index(val))
            if val == "pi":
                return ("num", float(np.pi))
            self.nest()
            self.take("(")
            first = self.expr()
            if val == "atan2":
                self.take(",")
                node = ("atan2", first, self.expr())
            else:
                node = (val, first)
            self.take(")")
            self.depth -= 1
            return node
        if val == "(":
            self.nest()
            node = self.expr()
            self.take(")")
            self.depth -= 1
            return node
        raise _error(f"unexpected {val or 'end of the expression'!r}")


def _eval(node, xyz):
    kind = node[0]
    if kind == "num":
        return node[1]
    if kind == "var":
        return xyz[node[1]]
    if kind == "neg":
        return -_eval(node[1], xyz)
    if kind in FUNCTIONS:
        return FUNCTIONS[kind](_eval(node[1], xyz))
    a, b = _eval(node[1], xyz), _eval(node[2], xyz)
    if kind == "atan2":
        return np.arctan2(a, b)
    return {"+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide, "^": np.power}[kind](a, b)


def parse_surface(text: str):
    """``S(x, y, z)`` (arrays of one shape) of the expression ``text``; SpecError when it is not one."""
    text = str(text)
    if len(text) > MAX_EXPRESSION_LENGTH:
        raise _error(f"longer than {MAX_EXPRESSION_LENGTH} characters (the limit)")
    tokens = _tokens(text)
    if not tokens:
        raise _error("empty")
    parser = _Parser(tokens)
    tree = parser.expr()
    if parser.i != len(tokens):
        raise _error(f"unexpected {tokens[parser.i][1]!r} after a complete expression")
    if not any(v in text for v in VARIABLES) or not _uses_variables(tree):
        raise _error("it does not depend on x, y or z")

    def S(x, y, z):
        with np.errstate(all="ignore"):
            return np.broadcast_to(np.asarray(_eval(tree, (x, y, z)), float), np.broadcast(x, y, z).shape)

    return S


def _uses_variables(node) -> bool:
    if node[0] == "var":
        return True
    return any(isinstance(child, tuple) and _uses_variables(child) for child in node[1:])
