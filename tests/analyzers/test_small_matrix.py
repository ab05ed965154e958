"""Closed-form inverses and condition numbers of small stacks against LAPACK."""

from __future__ import annotations

import numpy as np
import pytest

from graspcli.analyzers import small_matrix as small


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_inverse_and_determinant_equal_lapack(n):
    M = np.random.default_rng(n).normal(size=(200, n, n))
    inv, det = small.inverse(M)
    np.testing.assert_allclose(det, np.linalg.det(M), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(inv @ M, np.broadcast_to(np.eye(n), M.shape), atol=1e-9)


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_condition_number_is_the_1_norm_one_and_within_n_of_the_2_norm_one(n):
    M = np.random.default_rng(10 + n).normal(size=(200, n, n))
    c1 = small.condition_1(M)
    np.testing.assert_allclose(c1, np.linalg.cond(M, 1), rtol=1e-8)
    c2 = np.linalg.cond(M)
    assert np.all(c1 <= n * c2 * (1 + 1e-12)) and np.all(c2 <= n * c1 * (1 + 1e-12))


def test_singular_matrices_have_infinite_condition_and_nan_stays_nan():
    M = np.array([[[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]], np.zeros((3, 3)), np.eye(3)])
    c = small.condition_1(M)
    assert np.isinf(c[1]) and c[0] > 1e14 and c[2] == 1.0
    assert np.isnan(small.condition_1(np.full((1, 2, 2), np.nan))[0])


def test_a_stack_with_a_leading_shape_keeps_it():
    M = np.broadcast_to(np.diag([2.0, 4.0]), (3, 5, 2, 2))
    inv, det = small.inverse(M)
    assert inv.shape == (3, 5, 2, 2) and det.shape == (3, 5) and small.condition_1(M).shape == (3, 5)
    np.testing.assert_array_equal(small.condition_1(M), 2.0)


@pytest.mark.parametrize("exponent", [-300, -150, 0, 150, 300])
def test_the_condition_number_does_not_depend_on_the_scale(exponent):
    M = np.random.default_rng(3).normal(size=(50, 3, 3))
    np.testing.assert_allclose(small.condition_1(M * 10.0 ** exponent), np.linalg.cond(M, 1), rtol=1e-8)
