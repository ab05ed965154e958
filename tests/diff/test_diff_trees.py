"""graspcli.diff on result trees: tolerances as numpy.isclose, eigen-aware comparisons, structure."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from conftest import SPECS
from graspcli import pipeline
from graspcli.diff import DEFAULT_ATOL, DEFAULT_RTOL, diff_trees
from graspcli.results import Group
from graspcli.spec import load_spec


@pytest.fixture(scope="module")
def example1():
    spec = load_spec(str(SPECS / "example1.yaml"))
    root = pipeline.analyze(spec)
    root.children["provenance"] = pipeline.provenance(spec)
    return root


def paths(diffs) -> list[str]:
    return [d.path for d in diffs]


def test_two_runs_of_one_spec_are_the_same_whatever_their_provenance(example1):
    other = copy.deepcopy(example1)
    other["provenance"].attrs.update(created="1999-01-01T00:00:00+00:00", host="elsewhere", command="x")
    other["provenance"].add("anything", [1.0, 2.0], "s")
    assert diff_trees(example1, other) == []
    assert diff_trees(example1, copy.deepcopy(example1), rtol=0, atol=0) == []


def test_a_moved_number_is_reported_with_its_abs_and_rel_difference_and_where(example1):
    other = copy.deepcopy(example1)
    H = other["sliding/grasp/stiffness"].data
    old = H[0, 0]
    H[0, 0] = old * (1 + 3e-6)
    (d,) = diff_trees(example1, other)
    assert (d.path, d.kind, d.count, d.size) == ("/sliding/grasp/stiffness", "value", 1, 9)
    assert d.max_abs == pytest.approx(abs(old) * 3e-6, rel=1e-6)
    assert d.max_rel == pytest.approx(3e-6 / (1 + 3e-6), rel=1e-6)  # relative to B, the reference
    assert d.a.startswith("[0, 0] ") and d.b.startswith("[0, 0] ")
    H[0, 0] = old * (1 + 1e-9)  # rounding-level: within the default tolerances
    assert diff_trees(example1, other) == []


def test_tolerances_decide_entry_by_entry_exactly_like_numpy_isclose():
    rng = np.random.default_rng(5)
    b = rng.normal(size=400) * 10.0 ** rng.integers(-12, 4, size=400)
    b[:20] = 0.0
    a = b + rng.normal(size=400) * 10.0 ** rng.integers(-14, -6, size=400)
    for rtol, atol in [(1e-7, 1e-9), (1e-3, 0.0), (0.0, 1e-10), (DEFAULT_RTOL, DEFAULT_ATOL)]:
        ta, tb = Group(), Group()
        ta.add("x", a, "m")
        tb.add("x", b, "m")
        expected = int(np.sum(~np.isclose(a, b, rtol=rtol, atol=atol)))
        diffs = diff_trees(ta, tb, rtol=rtol, atol=atol)
        assert (diffs[0].count if diffs else 0) == expected
        if diffs:
            assert diffs[0].max_abs == pytest.approx(np.max(np.abs(a - b)), rel=1e-15)


def test_a_value_near_zero_needs_the_absolute_tolerance():
    ta, tb = Group(), Group()
    ta.add("eigenvalues", [3.0e3, 2.0e-12], "N/m")
    tb.add("eigenvalues", [3.0e3, -1.0e-12], "N/m")
    assert diff_trees(ta, tb) == []  # rounding noise around a zero eigenvalue
    (d,) = diff_trees(ta, tb, atol=0.0)  # relative-only: any noise at zero is "different"
    assert d.max_abs == pytest.approx(3e-12) and d.max_rel == pytest.approx(3.0)


def test_eigenvectors_with_flipped_signs_are_the_same_and_a_turned_one_is_not(example1):
    other = copy.deepcopy(example1)
    V = other["rolling/grasp/eigenvectors"].data
    V[:, [0, 2]] *= -1.0
    assert diff_trees(example1, other) == []
    c, s = np.cos(1e-4), np.sin(1e-4)
    V[:, [1, 2]] = V[:, [1, 2]] @ np.array([[c, s], [-s, c]])  # eigenvalues 2 and 3 are far apart
    (d,) = diff_trees(example1, other)
    assert d.path == "/rolling/grasp/eigenvectors" and d.compared == "up to sign"
    assert d.max_abs == pytest.approx(1e-4, rel=0.5)


def _eigen_group(lam, V) -> Group:
    g = Group()
    g.add("eigenvalues", lam, "N/m")
    g.add("eigenvectors", V, "1")
    return g


def test_repeated_eigenvalues_compare_by_the_subspace_their_eigenvectors_span():
    rng = np.random.default_rng(1)
    Q, _ = np.linalg.qr(rng.normal(size=(4, 4)))
    lam = np.array([7.0, 5.0, 5.0, 1.0])
    t = 0.7
    turn = np.array([[np.cos(t), np.sin(t)], [-np.sin(t), np.cos(t)]])
    Vb = Q.copy()
    Vb[:, 1:3] = Q[:, 1:3] @ turn  # another basis of the same eigenspace, as LAPACK may return
    Vb[:, 3] *= -1
    # independent check that B is an eigen-decomposition of the same matrix
    np.testing.assert_allclose(Vb @ np.diag(lam) @ Vb.T, Q @ np.diag(lam) @ Q.T, atol=1e-13)
    root_a, root_b = Group(), Group()
    root_a.children["x"], root_b.children["x"] = _eigen_group(lam, Q), _eigen_group(lam, Vb)
    assert diff_trees(root_a, root_b) == []

    # leaving the eigenspace by an angle phi (towards the eigenvector of 7) is a difference
    phi = 1e-3
    Vc = Vb.copy()
    Vc[:, 1] = np.cos(phi) * Vb[:, 1] + np.sin(phi) * Q[:, 0]
    root_b.children["x"] = _eigen_group(lam, Vc)
    (d,) = diff_trees(root_a, root_b)
    assert d.path == "/x/eigenvectors"
    Pb = np.linalg.qr(Vc[:, 1:3])[0]
    expected = np.max(np.abs(Q[:, 1:3] - Pb @ (Pb.T @ Q[:, 1:3])))  # A's vectors vs their projection
    assert d.max_abs == pytest.approx(expected, rel=1e-6) and 1e-4 < d.max_abs < 2e-3


def test_complex_eigenvalues_compare_as_sets_with_their_eigenvectors_up_to_phase():
    rng = np.random.default_rng(3)
    M = rng.normal(size=(5, 5))
    lam, V = np.linalg.eig(M)
    assert np.iscomplexobj(lam) and np.any(lam.imag != 0)
    perm = np.array([3, 0, 4, 1, 2])
    phases = np.exp(1j * rng.uniform(0, 2 * np.pi, size=5))
    root_a, root_b = Group(), Group()
    root_a.children["modal"] = _eigen_group(lam, V)
    root_b.children["modal"] = _eigen_group(lam[perm], V[:, perm] * phases)
    assert diff_trees(root_a, root_b) == []

    moved = lam[perm].copy()
    moved[2] += 1e-5j
    root_b.children["modal"] = _eigen_group(moved, V[:, perm] * phases)
    (d,) = diff_trees(root_a, root_b)
    assert d.path == "/modal/eigenvalues" and d.compared == "as a set"
    assert d.max_abs == pytest.approx(1e-5, rel=1e-6) and d.count == 1


def test_stacked_eigen_decompositions_compare_entry_by_entry_of_the_stack():
    rng = np.random.default_rng(4)
    A = rng.normal(size=(6, 3, 3))
    lam, V = np.linalg.eigh(A + np.swapaxes(A, -1, -2))
    root_a, root_b = Group(), Group()
    root_a.children["sweep"] = _eigen_group(lam, V)
    root_b.children["sweep"] = _eigen_group(lam[:, ::-1], V[:, :, ::-1] * rng.choice([-1.0, 1.0], size=(6, 1, 3)))
    assert diff_trees(root_a, root_b) == []


def test_verdicts_and_other_strings_compare_exactly(example1):
    other = copy.deepcopy(example1)
    other["rolling/grasp"].attrs["verdict"] = "stable "
    other["sliding/grasp/stiffness"].units = other["sliding/grasp/stiffness"].units.copy()
    other["sliding/grasp/stiffness"].units[0, 0] = "N/mm"
    diffs = diff_trees(example1, other)
    assert paths(diffs) == ["/sliding/grasp/stiffness@units", "/rolling/grasp@verdict"]
    assert diffs[1].a == "'stable'" and diffs[1].b == "'stable '"


def test_structure_differences_name_the_side_that_has_the_node(example1):
    other = copy.deepcopy(example1)
    del other["sliding/grasp"].children["wrench"]
    other["rolling/grasp"].attrs["extra"] = 1.5
    other["rolling"].children["fingers"] = Group()
    other["rolling/fingers"].add("left", [1.0], "m")
    other["rolling/grasp/eigenvalues"].data = np.append(other["rolling/grasp/eigenvalues"].data, 0.0)
    kinds = {(d.path, d.kind) for d in diff_trees(example1, other)}
    assert ("/sliding/grasp/wrench", "only in A") in kinds
    assert ("/rolling/grasp@extra", "only in B") in kinds
    assert ("/rolling/fingers/left", "type") in kinds
    assert ("/rolling/fingers/right", "only in A") in kinds
    assert ("/rolling/grasp/eigenvalues", "shape") in kinds


def test_nan_equals_nan_ints_equal_floats_and_nan_against_a_number_differs():
    ta, tb = Group(attrs={"n": 4}), Group(attrs={"n": 4.0})
    ta.add("x", [np.nan, 1.0, 2.0], "m")
    tb.add("x", [np.nan, 1.0, 2.0], "m")
    assert diff_trees(ta, tb) == []
    tb["x"].data[2] = np.nan
    (d,) = diff_trees(ta, tb)
    assert d.max_abs == np.inf and d.count == 1 and d.a == "[2] 2" and d.b == "[2] nan"
    tb.attrs["n"] = True  # a bool is not a number here
    assert ("@n", "type") in {(x.path, x.kind) for x in diff_trees(ta, tb)}


def test_identical_degenerate_eigenvectors_are_the_same_at_zero_tolerance():
    from graspcli.results import Group

    g = Group()
    g.add("eigenvalues", np.array([2.0, 1.0, 1.0]))
    g.add("eigenvectors", np.array([[1.0, 0, 0], [0, 0.6, 0.8], [0, -0.8, 0.6]]))
    assert diff_trees(g, g, rtol=0, atol=0) == []
