"""Properties of the planar sliding/rolling results that need no referee.

* G, H and the b vectors do not depend on the redundant-joint basis E_q (only the Schur
  complement condition does, by a congruence that keeps its signs);
* ∂H/∂κ_o, ∂H/∂κ_f and ∂H/∂s_j (the paper's f_x b bᵀ and b_s bᵀ_s) equal central finite
  differences of the package's H over the spec value;
* rolling minus sliding: H^fd = c_fd b_fd b_fdᵀ = H^fr − H^fs, positive semi-definite where the
  sliding finger's internal stiffness is positive definite;
* H is symmetric, its eigenvalues descend, its eigenvectors are unit and H V = V Λ.
"""

from __future__ import annotations

import copy
import functools

import numpy as np
import pytest

import planar_cases as pc
from graspcli.analyzers import planar as pl
from graspcli.analyzers import rolling, sliding
from graspcli.results import Array

ANALYZE = {"sliding": sliding.analyze, "rolling": rolling.analyze}
CASE_CONTACTS = pc.case_contacts()
rel_dev, package = pc.rel_dev, pc.package


def analyze_data(d: dict, contact: str):
    spec = pc.load_data(d)
    return spec, ANALYZE[contact](spec, pc.options_of(spec, contact))


def finger_index(d: dict, name: str) -> int:
    for k, f in enumerate(d["planar"]["fingers"]):
        if str(f.get("name", k + 1)) == name:
            return k
    raise KeyError(name)


def _cc_params(pred=lambda case, contact: True):
    return [pytest.param(c, k, id=f"{c}-{k}") for c, k in CASE_CONTACTS if pred(c, k)]


def _finger_params(pred=lambda case, contact, f: True):
    out = []
    for case, contact in CASE_CONTACTS:
        for f in pc.load_case(case).planar.fingers:
            if pred(case, contact, f):
                out.append(pytest.param(case, contact, f.name, id=f"{case}-{contact}-{f.name}"))
    return out


# --------------------------------------------------------------------------------------------
# Independence of the redundant-joint basis E_q

_rng = np.random.default_rng(20240611)


def _mixing(m: int) -> np.ndarray:
    """A well-conditioned, non-orthogonal invertible m × m matrix (fixed per m)."""
    if m == 1:
        return np.array([[-2.3]])
    A = _rng.normal(size=(m, m))
    U, _, Vt = np.linalg.svd(A)
    return U @ np.diag(np.linspace(2.5, 0.4, m)) @ Vt


MIX = {m: _mixing(m) for m in range(1, 6)}


def mixed_basis(orig):
    """redundancy_basis returning E_q' = R E_q, D' = E_q'ᵀ(E_q' E_q'ᵀ)⁻¹, C unchanged."""
    def fake(J):
        Eq, C, D = orig(J)
        m = Eq.shape[-2]
        if m == 0:
            return Eq, C, D
        Eq2 = MIX[m] @ Eq
        Eq2t = np.swapaxes(Eq2, -1, -2)
        D2 = Eq2t @ np.linalg.inv(Eq2 @ Eq2t)
        return Eq2, C, D2
    return fake


BASIS_DEPENDENT = ("E_q", "D", "Q", "conditions/schur", "conditions/schur_eigenvalues")


def _redundant(case, contact):
    return any(len(f.joints) > 3 for f in pc.load_case(case).planar.fingers)


@pytest.mark.parametrize("case,contact", _cc_params(_redundant))
def test_results_independent_of_redundancy_basis(case, contact, monkeypatch):
    spec, base = package(case, contact)
    monkeypatch.setattr(pl, "redundancy_basis", mixed_basis(pl.redundancy_basis))
    mixed = ANALYZE[contact](spec, pc.options_of(spec, contact))
    force = max(np.hypot(f.contact.normal_force, f.contact.tangential_force) for f in spec.planar.fingers)

    # the patch took effect: E_q' = R E_q for every redundant finger
    n_redundant = 0
    for f in spec.planar.fingers:
        m = len(f.joints) - 3
        if m > 0:
            n_redundant += 1
            np.testing.assert_allclose(mixed[f"fingers/{f.name}/E_q"].data,
                                       MIX[m] @ base[f"fingers/{f.name}/E_q"].data, rtol=0, atol=1e-12)
    assert n_redundant

    # G, H and the b vectors explicitly ...
    must = ["grasp/wrench", "grasp/stiffness"]
    for f in spec.planar.fingers:
        p = f"fingers/{f.name}"
        must += [f"{p}/wrench", f"{p}/stiffness", f"{p}/effects/b_stiffness"]
        must += ([f"{p}/effects/b_kappa_object", f"{p}/effects/b_kappa_finger"] if contact == "sliding"
                 else [f"{p}/effects/b_kappa"])
    # ... and every other array of the result that does not name the basis
    compared = []
    for path, node in base.walk():
        if not isinstance(node, Array) or any(path.endswith("/" + k) for k in BASIS_DEPENDENT):
            continue
        a, b = mixed[path].data, node.data
        scale = force if path.endswith("wrench") else max(np.abs(b).max(), 1e-300)
        assert rel_dev(a, b, scale) <= 1e-9, (path, a, b)
        compared.append(path.lstrip("/"))
    assert set(must) <= set(compared), set(must) - set(compared)
    for path, node in base.walk():
        if isinstance(node, Array):
            continue
        other = mixed if path == "/" else mixed[path]
        assert set(other.attrs) == set(node.attrs), path
        for key, v in node.attrs.items():
            if "schur" in key and not key.endswith("verdict"):
                continue  # a value of the Schur complement condition: depends on E_q
            if isinstance(v, float):
                assert abs(other.attrs[key] - v) <= 1e-9 * abs(v), (path, key)
            else:
                assert other.attrs[key] == v, (path, key)

    # the Schur complement changes by the congruence R⁻ᵀ S R⁻¹: other values, same signs
    for f in spec.planar.fingers:
        m = len(f.joints) - 3
        if m <= 0:
            continue
        p = f"fingers/{f.name}/conditions"
        S, S2 = base[f"{p}/schur"].data, mixed[f"{p}/schur"].data
        Ri = np.linalg.inv(MIX[m])
        assert rel_dev(S2, Ri.T @ S @ Ri) <= 1e-9
        assert rel_dev(S2, S) > 1e-3, "the Schur complement should depend on E_q"
        np.testing.assert_array_equal(np.sign(mixed[f"{p}/schur_eigenvalues"].data),
                                      np.sign(base[f"{p}/schur_eigenvalues"].data))
        assert rel_dev(mixed[f"{p}/U_aa"].data, base[f"{p}/U_aa"].data) <= 1e-9
        assert mixed[p].attrs["schur_verdict"] == base[p].attrs["schur_verdict"]


# --------------------------------------------------------------------------------------------
# Parameter effects against finite differences of H over the spec value

def richardson(fun, x0: float, h: float) -> np.ndarray:
    """Central difference with steps h and h/2, Richardson-combined (error O(h⁴))."""
    d1 = (fun(x0 + h) - fun(x0 - h)) / (2 * h)
    d2 = (fun(x0 + h / 2) - fun(x0 - h / 2)) / h
    return (4 * d2 - d1) / 3


FD_RTOL = 1e-6


@pytest.mark.parametrize("case,contact,finger", _finger_params())
def test_dH_dkappa_matches_finite_differences(case, contact, finger):
    spec, res = package(case, contact)
    d0 = pc.case_data(case)
    k = finger_index(d0, finger)
    f = spec.planar.fingers[k]
    fx = -f.contact.normal_force
    eff = res[f"fingers/{finger}/effects"]
    if contact == "sliding":
        b_o, b_f = eff["b_kappa_object"].data, eff["b_kappa_finger"].data
        expected = {"kappa_object": fx * np.outer(b_o, b_o), "kappa_finger": fx * np.outer(b_f, b_f)}
        np.testing.assert_allclose(eff["dH_dkappa_object"].data, expected["kappa_object"], rtol=1e-12, atol=0)
        np.testing.assert_allclose(eff["dH_dkappa_finger"].data, expected["kappa_finger"], rtol=1e-12, atol=0)
    else:
        b = eff["b_kappa"].data
        expected = {"kappa_object": fx * np.outer(b, b), "kappa_finger": fx * np.outer(b, b)}
        np.testing.assert_allclose(eff["dH_dkappa"].data, expected["kappa_object"], rtol=1e-12, atol=0)

    for key, dH in expected.items():
        def H_at(value, key=key):
            d = copy.deepcopy(d0)
            d["planar"]["fingers"][k]["contact"][key] = float(value)
            return analyze_data(d, contact)[1][f"fingers/{finger}/stiffness"].data

        x0 = float(d0["planar"]["fingers"][k]["contact"][key])
        fd = richardson(H_at, x0, 0.5)
        assert rel_dev(fd, dH) <= FD_RTOL, (key, fd, dH)
        # f_x < 0: the derivative is negative semi-definite
        assert np.linalg.eigvalsh(dH).max() <= 1e-9 * np.abs(dH).max()


@pytest.mark.parametrize("case,contact,finger", _finger_params())
def test_dH_dstiffness_matches_finite_differences(case, contact, finger):
    spec, res = package(case, contact)
    d0 = pc.case_data(case)
    k = finger_index(d0, finger)
    f = spec.planar.fingers[k]
    b_s = res[f"fingers/{finger}/effects/b_stiffness"].data
    assert b_s.shape == (len(f.joints), 3)
    for j, joint in enumerate(f.joints):
        dH = np.outer(b_s[j], b_s[j])

        def H_at(value, j=j):
            d = copy.deepcopy(d0)
            d["planar"]["fingers"][k]["joints"][j]["stiffness"] = float(value)
            return analyze_data(d, contact)[1][f"fingers/{finger}/stiffness"].data

        fd = richardson(H_at, joint.stiffness, 1e-2 * joint.stiffness)
        assert rel_dev(fd, dH) <= FD_RTOL, (j, fd, dH)


# --------------------------------------------------------------------------------------------
# Rolling minus sliding

def _difference_params():
    out = []
    for case, contact in CASE_CONTACTS:
        if contact != "rolling":
            continue
        for f in pc.load_case(case).planar.fingers:
            if len(f.joints) >= 3:
                out.append(pytest.param(case, f.name, id=f"{case}-{f.name}"))
    return out


@functools.lru_cache(maxsize=None)
def without_tangential(case: str):
    """Sliding and rolling results of the case with every f_y set to 0 (eq. 63's condition)."""
    d = pc.case_data(case)
    changed = False
    for f in d["planar"]["fingers"]:
        if float(f["contact"].get("tangential_force", 0.0) or 0.0) != 0.0:
            f["contact"]["tangential_force"] = 0.0
            changed = True
    d["analyses"] = {c: {"allow_unbalanced": True} if changed else dict((d.get("analyses") or {}).get(c) or {})
                     for c in ("sliding", "rolling")}
    return analyze_data(d, "sliding")[1], analyze_data(d, "rolling")[1]


@pytest.mark.parametrize("case,finger", _difference_params())
def test_rolling_minus_sliding(case, finger):
    spec, res = package(case, "rolling")
    dg = res[f"fingers/{finger}/difference"]
    H_fd, c_fd, b_fd = dg["stiffness"].data, float(dg["c_fd"].data), dg["b_fd"].data
    scale = np.abs(H_fd).max()
    assert rel_dev(H_fd, c_fd * np.outer(b_fd, b_fd), scale) <= 1e-9

    rs, rr = without_tangential(case)
    Hs, Hr = rs[f"fingers/{finger}/stiffness"].data, rr[f"fingers/{finger}/stiffness"].data
    assert rel_dev(H_fd, Hr - Hs, scale) <= 1e-9
    eff = rs[f"fingers/{finger}/effects"]
    assert rel_dev(b_fd, eff["b_kappa_object"].data + eff["b_kappa_finger"].data) <= 1e-9

    # positive semi-definite where the sliding finger's internal stiffness U_tt is positive
    # definite (U_aa and the Schur complement: the paper's sliding conditions (34))
    cond = rs[f"fingers/{finger}/conditions"].attrs
    lam = np.linalg.eigvalsh(H_fd)
    if cond["verdict"] == "stable":
        assert c_fd > 0
        assert lam.min() >= -1e-9 * scale, lam
    # rank one in every case
    assert np.sort(np.abs(lam))[:2].max() <= 1e-9 * scale

    # G^fd = f_y W u2: the tangential part of the push, −(F_t, c × F_t) with F_t = f_y t_o
    f = next(f for f in spec.planar.fingers if f.name == finger)
    R, c = f.contact.object_frame[:2, :2], f.contact.object_frame[:2, 2]
    Ft = f.contact.tangential_force * R[:, 1]
    expected = -np.array([Ft[0], Ft[1], c[0] * Ft[1] - c[1] * Ft[0]])
    np.testing.assert_allclose(dg["wrench"].data, expected, rtol=0, atol=1e-12 * max(1.0, f.contact.normal_force))


@pytest.mark.parametrize("case", sorted({c for c, k in CASE_CONTACTS if k == "rolling"}))
def test_grasp_difference_is_sum_over_fingers(case):
    spec, res = package(case, "rolling")
    parts = [res[f"fingers/{f.name}/difference/stiffness"].data for f in spec.planar.fingers
             if f"fingers/{f.name}/difference" in res]
    assert parts
    assert rel_dev(res["grasp/difference"].data, sum(parts)) <= 1e-12


@pytest.mark.parametrize("case", sorted({c for c, k in CASE_CONTACTS if k == "rolling"}))
def test_grasp_difference_equals_rolling_minus_sliding(case):
    """grasp/difference ("Σ_i H_i^fd: rolling minus sliding stiffness") must be the grasp's
    H^r − H^s (at f_y = 0).  Fingers with fewer than 3 joints have a well-defined, non-zero
    H^fr − H^fs too (both analyzers handle them), so they must not be left out of the sum."""
    _, res = package(case, "rolling")
    rs, rr = without_tangential(case)
    expected = rr["grasp/stiffness"].data - rs["grasp/stiffness"].data
    assert rel_dev(res["grasp/difference"].data, expected) <= 1e-9, (res["grasp/difference"].data, expected)


def test_rolling_difference_sign_follows_sliding_conditions():
    """Documented behaviour: the right finger of ``rolling_tangential`` is unstable under
    sliding (U_αα indefinite at f_y = 0) and its H^fd is then negative semi-definite, not ⪰ 0."""
    _, res = package("rolling_tangential", "rolling")
    rs, _ = without_tangential("rolling_tangential")
    assert rs["fingers/right/conditions"].attrs["U_aa_verdict"] == "unstable"
    assert float(res["fingers/right/difference/c_fd"].data) < 0


# --------------------------------------------------------------------------------------------
# Eigen-decomposition

@pytest.mark.parametrize("case,contact", _cc_params())
def test_eigen_decomposition(case, contact):
    _, res = package(case, contact)
    groups = ["grasp"] + (["grasp/weighted"] if "grasp/weighted" in res else [])
    for gp in groups:
        g = res[gp]
        H, lam, V = g["stiffness"].data, g["eigenvalues"].data, g["eigenvectors"].data
        scale = np.abs(H).max()
        assert np.abs(H - H.T).max() <= 1e-12 * scale
        assert np.all(np.diff(lam) <= 0), lam
        np.testing.assert_allclose(np.linalg.norm(V, axis=0), 1.0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(V.T @ V, np.eye(3), rtol=0, atol=1e-12)
        assert np.abs(H @ V - V * lam).max() <= 1e-9 * np.abs(lam).max()
        np.testing.assert_allclose(np.sort(lam), np.linalg.eigvalsh(H), rtol=0, atol=1e-9 * np.abs(lam).max())
        tol = g.attrs["eigen_tolerance"]
        verdict = "stable" if np.all(lam > tol) else ("unstable" if np.any(lam < -tol) else "not guaranteed")
        assert g.attrs["verdict"] == verdict
    for f in pc.load_case(case).planar.fingers:
        Hi = res[f"fingers/{f.name}/stiffness"].data
        assert np.abs(Hi - Hi.T).max() <= 1e-12 * np.abs(Hi).max()
    if "grasp/weighted" in res:
        M = res["grasp/weighted/M"].data
        assert rel_dev(res["grasp/weighted/stiffness"].data, M.T @ res["grasp/stiffness"].data @ M) <= 1e-12


# --------------------------------------------------------------------------------------------
# The default redundant-joint basis and the fingers with too few joints

@pytest.mark.parametrize("case,finger,rows", [
    pytest.param("example1", "right", [0], id="example1-right"),
    pytest.param("gravity_concave_redundant", "five", [0, 4], id="gravity_concave_redundant-five"),
    pytest.param("prismatic_mixed_gravity", "pp", [0, 4], id="prismatic_mixed_gravity-pp"),
    # rows 1 and N of I − J⁺J vanish (parallel slides): the next row in the order 1, N, 2, … is used
    pytest.param("prismatic_mixed_gravity", "parallel", [1], id="prismatic_mixed_gravity-parallel"),
])
def test_default_redundancy_basis(case, finger, rows):
    """E_n = unit rows of P = I − Jᵀ(JJᵀ)⁻¹J (rows 1 and N when two are needed),
    E_q = (E_n E_nᵀ)⁻¹ E_n, D = E_nᵀ, C = Jᵀ(JJᵀ)⁻¹ (notes, "Redundant-joint basis")."""
    spec = pc.load_case(case)
    f = next(f for f in spec.planar.fingers if f.name == finger)
    J = pl.finger_inputs(f, spec.planar.object_pose, spec.gravity).J
    Eq, C, D = pl.redundancy_basis(J)
    C_exp = J.T @ np.linalg.inv(J @ J.T)
    P = np.eye(J.shape[1]) - C_exp @ J
    En = P[rows] / np.linalg.norm(P[rows], axis=1, keepdims=True)
    np.testing.assert_allclose(D, En.T, rtol=0, atol=1e-12)
    np.testing.assert_allclose(Eq, np.linalg.solve(En @ En.T, En), rtol=0, atol=1e-9)
    np.testing.assert_allclose(C, C_exp, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(Eq @ D, np.eye(len(rows)), rtol=0, atol=1e-9)
    np.testing.assert_allclose(J @ D, 0.0, rtol=0, atol=1e-12)


def test_one_joint_finger_under_rolling_is_a_clear_error():
    """N_j = 1 under rolling is over-constrained: a NumericalError that names the finger."""
    from graspcli.errors import NumericalError

    d = pc.case_data("one_joint_sliding")
    d["analyses"] = {"rolling": {}}
    spec = pc.load_data(d)
    with pytest.raises(NumericalError, match="'one'"):
        rolling.analyze(spec, {})


@pytest.mark.parametrize("case,contact", _cc_params())
def test_eigenvector_sign_convention(case, contact):
    """Each eigenvector's largest-magnitude component is positive (deterministic output)."""
    _, res = package(case, contact)
    V = res["grasp/eigenvectors"].data
    for k in range(V.shape[1]):
        assert V[np.argmax(np.abs(V[:, k])), k] > 0
