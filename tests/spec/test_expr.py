import math
import re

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


@pytest.mark.parametrize("text, kind, expected", [
    ("sin(pi/6)", None, 0.5),
    ("cos(pi/3)", None, 0.5),
    ("tan(pi/4)", None, 1.0),
    ("asin(0.5)", "angle", math.pi / 6),
    ("acos(-1)", "angle", math.pi),
    ("atan(1)", "angle", math.pi / 4),
    ("atan2(1, -1)", "angle", 3 * math.pi / 4),
    ("atan2(-(2), 0)", "angle", -math.pi / 2),
    ("exp(1)", None, math.e),
    ("log(exp(2.5))", None, 2.5),
    ("0.02*cos(30 * pi/180) + sqrt(2)", "length", 0.02 * math.cos(math.pi / 6) + math.sqrt(2)),
    ("2*asin(0.5) deg", "angle", 2 * (math.pi / 6) * math.pi / 180),
])
def test_parse_quantity_knows_the_elementary_functions_in_radians(text, kind, expected):
    assert parse_quantity(text, kind) == pytest.approx(expected, rel=1e-14, abs=1e-15)


@pytest.mark.parametrize("text, fragment", [
    ("asin(2)", "asin of a number outside [-1, 1]"),
    ("acos(-1.5)", "acos of a number outside [-1, 1]"),
    ("log(0)", "log of a number <= 0"),
    ("log(-1)", "log of a number <= 0"),
    ("exp(1000)", "number too large"),
    ("atan2(1)", "expected ','"),
    ("sin 1", "expected '('"),
    ("cosh(1)", "unexpected 'cosh'"),
])
def test_function_domain_and_call_errors_name_the_function(text, fragment):
    with pytest.raises(ExpressionError, match=re.escape(fragment)):
        parse_quantity(text)


@pytest.mark.parametrize("text, kind", [("1/(30 mm)", None), ("1/(30 mm)", "length"), ("30 mm * 2", "length"),
                                        ("2*sin(30 deg)", "angle")])
def test_a_unit_inside_an_expression_is_an_error_about_the_unit(text, kind):
    unit = "mm" if "mm" in text else "deg"
    with pytest.raises(ExpressionError, match=rf"unit '{unit}' inside the expression .*may only end the whole"):
        parse_quantity(text, kind)
