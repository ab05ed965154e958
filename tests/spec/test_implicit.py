"""Implicit surface expressions S(x, y, z): parsed without eval, evaluated on stacks."""

from __future__ import annotations

import numpy as np
import pytest

from graspcli.errors import SpecError
from graspcli.spec.implicit import parse_surface


def test_expressions_evaluate_like_numpy_on_stacks_with_precedence_and_right_associative_powers():
    rng = np.random.default_rng(0)
    x, y, z = rng.normal(size=(3, 4, 5))
    S = parse_surface("-x^2 + 2^3^2 * y / (1 + z**2) - sqrt(abs(x)) + atan2(y, z) + cos(pi*x) - exp(-z) + log(2)")
    want = -x ** 2 + 2 ** 9 * y / (1 + z ** 2) - np.sqrt(np.abs(x)) + np.arctan2(y, z) + np.cos(np.pi * x) \
        - np.exp(-z) + np.log(2)
    assert S(x, y, z) == pytest.approx(want, rel=1e-14)
    assert S(x, y, z).shape == (4, 5)


@pytest.mark.parametrize("text, fragment", [
    ("", "empty"), ("x +", "unexpected"), ("(x", "expected ')'"), ("x y", "after a complete expression"),
    ("1 + 2", "does not depend on x, y or z"), ("x ; 1", "unexpected character ';'"),
    ("import(x)", "unknown name 'import'"), ("(" * 200 + "x" + ")" * 200, "nested more than"),
    ("x" + "+x" * 6000, "longer than"),
])
def test_malformed_expressions_are_input_errors_that_say_what_is_wrong(text, fragment):
    with pytest.raises(SpecError, match="surface expression") as info:
        parse_surface(text)
    assert fragment in str(info.value)
