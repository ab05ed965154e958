"""Repeated roots: what depends on the modal basis only through each cluster's span is the same
whichever basis the eigen-solver returns (machines differ in that choice)."""

from __future__ import annotations

import numpy as np

from graspcli.analyzers import modal as m


def _symmetric_system():
    """Two identical decoupled blocks: every root repeated twice, semisimple."""
    I = np.eye(4)
    K = np.diag([4.0, 9.0, 4.0, 9.0])
    C = np.diag([0.4, 0.3, 0.4, 0.3])
    return I, C, K


def test_condition_of_the_modal_matrix_does_not_depend_on_the_basis_within_a_cluster():
    I, C, K = _symmetric_system()
    lam, P, Y = m.quadratic_eigen(I, C, K)
    rng = np.random.default_rng(3)
    conds = []
    for _ in range(3):
        Y2 = Y.copy()
        for i in range(lam.size):  # mix each pair of equal roots' columns by a random 2×2
            j = [k for k in range(lam.size) if k != i and abs(lam[k] - lam[i]) < 1e-12]
            if j and j[0] > i:
                mix = rng.normal(size=(2, 2)) + 1j * rng.normal(size=(2, 2))
                Y2[:, [i, j[0]]] = Y2[:, [i, j[0]]] @ mix
        Y2 = m.orthonormal_clusters(lam, Y2)
        np.testing.assert_allclose(np.abs(Y2.conj().T @ Y2)[np.abs(lam[:, None] - lam[None, :]) < 1e-12],
                                   np.eye(lam.size)[np.abs(lam[:, None] - lam[None, :]) < 1e-12], atol=1e-12)
        P2 = np.linalg.inv(np.linalg.cholesky(I)).T @ Y2
        *_, cond = m.free_response(I, C, K, np.ones(4), np.zeros(4), np.linspace(0, 1, 5), lam, P2)
        conds.append(cond)
        # still modal columns: (I λ² + C λ + K) p = 0
        for k in range(lam.size):
            assert np.linalg.norm((I * lam[k] ** 2 + C * lam[k] + K) @ P2[:, k]) < 1e-10
    np.testing.assert_allclose(conds, conds[0], rtol=1e-10)


def test_a_defective_cluster_is_left_as_it_is():
    lam = np.array([0.0, 0.0, -1.0])
    Y = np.array([[1.0, 1.0, 0.0], [0.0, 1e-12, 1.0]], dtype=complex)
    np.testing.assert_array_equal(m.orthonormal_clusters(lam, Y), Y)
