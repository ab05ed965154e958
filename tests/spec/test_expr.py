import math

import pytest

from graspcli.spec.expr import ExpressionError, parse_quantity


@pytest.mark.parametrize("text, kind, expected", [
    ("pi/6", "angle", math.pi / 6),
    ("-5*pi/6", "angle", -5 * math.pi / 6),
    ("30 deg", "angle", math.pi / 6),
    ("0.5 rad", "angle", 0.5),
    ("(1 + sqrt(3)) * 0.02", "length", (1 + math.sqrt(3)) * 0.02),
    ("20 mm", "length", 0.02),
    ("2.5e-3", None, 2.5e-3),
    ("-(2 - 3)", None, 1.0),
    (7, None, 7.0),
])
def test_parse_quantity_evaluates_expressions_and_units_in_si(text, kind, expected):
    assert parse_quantity(text, kind) == pytest.approx(expected, rel=1e-15)


@pytest.mark.parametrize("text, kind, fragment", [
    ("__import__('os')", None, "unexpected"),
    ("2 ** 3", None, "unexpected"),
    ("1/0", None, "division by zero"),
    ("30 degrees", "angle", "unknown unit"),
    ("10 mm", None, "takes no unit"),
    ("sqrt(-1)", None, "negative"),
    ("(1 + 2", None, "expected ')'"),
    ("", None, "expected a number"),
    ("nan", None, "unknown unit"),
    (True, None, "expected a number"),
])
def test_parse_quantity_rejects_anything_but_arithmetic_with_a_reason(text, kind, fragment):
    with pytest.raises(ExpressionError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
        parse_quantity(text, kind)


def test_parse_quantity_never_evaluates_python(monkeypatch):
    import builtins

    def forbidden(*a, **k):
        raise AssertionError("eval used")

    monkeypatch.setattr(builtins, "eval", forbidden)
    assert parse_quantity("2*pi", None) == pytest.approx(2 * math.pi)
