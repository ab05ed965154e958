"""Self-checks of the independent planar-energy referee (tests/referee/planar_energy.py).

* building blocks against their definitions (surface transform, body Jacobian,
  statics pre-compression),
* closed-form two-circle grasps (exact geometry, no referee machinery),
* the paper's Example 1 (printed magnitudes, 3 significant figures),
* symmetry, an independent envelope-theorem route, non-equilibrium detection,
* clear errors for singular / over-constrained / non-closing inputs.
"""

import copy
import math

import numpy as np
import pytest

from .planar_energy import (
    A_C,
    A_r,
    A_t,
    A_tx,
    FingerProblem,
    RefereeError,
    finger_body_jacobian,
    finger_forward,
    finger_precompression,
    referee_finger,
    referee_planar,
    referee_planar_envelope,
)

PI = math.pi


# ---------------------------------------------------------------------------
# Example 1 (Tables 1-2, conventions of shared/notes/planar-sliding-rolling.md)
# ---------------------------------------------------------------------------
L, LF, LH, LO = 0.02, 0.005, 0.025, 0.02


def _ex1_finger(side, kappa_o=100.0, kappa_f=200.0, fx=-10.0, s=10.0):
    if side == "right":
        base = A_tx(+LH)
        fixed = [A_r(PI / 6), A_tx(L) @ A_r(PI / 6), A_tx(L) @ A_r(PI / 3), A_tx(L) @ A_r(PI / 6)]
        tip = A_tx(L) @ A_r(PI / 6) @ A_tx(LF)
        A_Lf_o = A_tx(+LO) @ A_r(PI)
    else:
        base = A_tx(-LH)
        fixed = [A_r(5 * PI / 6), A_tx(L) @ A_r(-PI / 6), A_tx(L) @ A_r(-PI / 3),
                 A_tx(L) @ A_r(-PI / 6)]
        tip = A_tx(L) @ A_r(-PI / 6) @ A_tx(LF)
        A_Lf_o = A_tx(-LO) @ A_r(0.0)
    return {
        "base": base,
        "joints": [{"fixed": f, "type": "revolute", "stiffness": s, "mass": 0.0,
                    "com": (0.0, 0.0)} for f in fixed],
        "tip": tip,
        "object_frame": A_Lf_o @ A_r(PI),
        "kappa_o": kappa_o,
        "kappa_f": kappa_f,
        "force": (fx, 0.0),
    }


def example1(**kw):
    fx1 = kw.pop("fx1", -10.0)
    return {
        "object_pose": A_t(0.0, (1.0 + math.sqrt(3.0)) * L),
        "object_mass": 0.0,
        "gravity": (0.0, 0.0),
        "fingers": [_ex1_finger("right", fx=fx1, **kw), _ex1_finger("left", **kw)],
    }


# Signed values obtained by the referee; magnitudes are the paper's printed ones.
EX1 = {
    "sliding": {
        "H": [[3.10e3, 0.0, 4.33], [0.0, -1.41e3, 0.0], [4.33, 0.0, -0.341]],
        "H1": [[1.55e3, 216.0, 2.16], [216.0, -707.0, -7.07], [2.16, -7.07, -0.171]],
        "eig": [3.10e3, -0.347, -1.41e3],
    },
    "rolling": {
        "H": [[6.51e3, 0.0, -154.0], [0.0, 1.81e4, 0.0], [-154.0, 0.0, 6.98]],
        "H1": [[3.25e3, -3.86e3, -76.8], [-3.86e3, 9.06e3, 182.0], [-76.8, 182.0, 3.49]],
        "eig": [1.81e4, 6.51e3, 3.35],
    },
}
# finger 2 is the mirror image (x -> -x, zeta -> -zeta): H_xy and H_yzeta flip sign
MIRROR = np.array([[1, -1, 1], [-1, 1, -1], [1, -1, 1]], dtype=float)


def assert_printed(actual, printed, rtol=5e-3, zero_tol=1e-8):
    """3 significant figures on the printed nonzero entries; printed zeros must be
    below zero_tol of the largest entry (the referee's own accuracy is ~3e-9)."""
    actual = np.asarray(actual, dtype=float)
    printed = np.asarray(printed, dtype=float)
    scale = np.abs(actual).max()
    nz = printed != 0.0
    np.testing.assert_allclose(actual[nz], printed[nz], rtol=rtol)
    assert np.all(np.abs(actual[~nz]) <= zero_tol * scale), actual


@pytest.fixture(scope="module")
def ex1_results():
    g = example1()
    out = {}
    for contact in ("sliding", "rolling"):
        G, H = referee_planar(g, contact)
        per = [referee_finger(f, g["object_pose"], contact) for f in g["fingers"]]
        out[contact] = (G, H, per)
    return out


@pytest.mark.parametrize("contact", ["sliding", "rolling"])
def test_example1_printed_values(ex1_results, contact):
    G, H, per = ex1_results[contact]
    ref = EX1[contact]
    # wrench balance: G = 0, finger 1 pushes from the right
    np.testing.assert_allclose(G, 0.0, atol=1e-8)
    np.testing.assert_allclose(per[0][0], [10.0, 0.0, 0.0], atol=1e-8)
    np.testing.assert_allclose(per[1][0], [-10.0, 0.0, 0.0], atol=1e-8)
    assert_printed(H, ref["H"])
    assert_printed(per[0][1], ref["H1"])
    assert_printed(per[1][1], MIRROR * np.asarray(ref["H1"]))
    np.testing.assert_allclose(per[0][1] + per[1][1], H, rtol=0, atol=1e-8 * np.abs(H).max())
    eig = np.sort(np.linalg.eigvalsh(H))[::-1]
    np.testing.assert_allclose(eig, ref["eig"], rtol=5e-3)


def test_symmetry_and_independent_envelope_route(ex1_results):
    """The energy-FD Hessian is symmetric by construction of the stencil; the
    non-trivial check is the envelope route: G = -sum lambda^T dc/d eps at the
    KKT solution, differenced once (no symmetrisation) -> symmetric to ~1e-12 and
    equal to the energy-FD Hessian to ~3e-9 of the largest entry."""
    g = example1()
    for contact in ("sliding", "rolling"):
        G, H, _ = ex1_results[contact]
        scale = np.abs(H).max()
        assert np.abs(H - H.T).max() <= 1e-8 * scale
        Ge, He = referee_planar_envelope(g, contact, h_trans=1e-4, h_rot=1e-3)
        assert np.abs(He - He.T).max() <= 1e-8 * scale
        np.testing.assert_allclose(Ge, 0.0, atol=1e-10)
        assert np.abs(He - H).max() <= 1e-8 * scale


def test_nonequilibrium_detected():
    g = example1(fx1=-12.0)
    for contact in ("sliding", "rolling"):
        G, _ = referee_planar(g, contact)
        np.testing.assert_allclose(G, [2.0, 0.0, 0.0], atol=1e-7)


def test_kappa_sign_claims():
    """Notes: (kappa_o, kappa_f) = (100, 50) does not make the sliding H positive
    definite, (-100, 200) does."""
    _, H = referee_planar(example1(kappa_o=100.0, kappa_f=50.0), "sliding")
    assert np.linalg.eigvalsh(H).min() < 0
    _, H = referee_planar(example1(kappa_o=-100.0, kappa_f=200.0), "sliding")
    assert np.linalg.eigvalsh(H).min() > 0


def test_flat_fingertip_limit_is_smooth():
    f0 = _ex1_finger("right", kappa_f=0.0)
    f1 = _ex1_finger("right", kappa_f=1e-6)
    pose = example1()["object_pose"]
    for contact in ("sliding", "rolling"):
        _, H0 = referee_finger(f0, pose, contact)
        _, H1 = referee_finger(f1, pose, contact)
        assert np.abs(H0 - H1).max() <= 1e-6 * np.abs(H0).max()


# ---------------------------------------------------------------------------
# Building blocks
# ---------------------------------------------------------------------------

def test_surface_transform_matches_definition():
    for kappa in (200.0, -37.0, 1e-3):
        for alpha in (0.0, 1e-3, -4e-3, 0.02):
            ref = A_tx(-1.0 / kappa) @ A_r(kappa * alpha) @ A_tx(1.0 / kappa)
            # the definition loses ~eps/|kappa| to cancellation for small kappa
            assert np.abs(A_C(alpha, kappa) - ref).max() <= 1e-14 * max(1.0, 1.0 / abs(kappa))
    # flat limit and continuity
    np.testing.assert_allclose(A_C(0.01, 0.0), A_t(0.0, 0.01), atol=1e-16)
    np.testing.assert_allclose(A_C(0.01, 1e-9), A_t(0.0, 0.01), atol=2e-11)
    # one-parameter subgroup
    np.testing.assert_allclose(A_C(0.003, 80.0) @ A_C(-0.001, 80.0), A_C(0.002, 80.0), atol=1e-15)


def test_body_jacobian_matches_forward_fd():
    f = _ex1_finger("right")
    f["joints"][2]["type"] = "prismatic"  # mixed chain
    N = len(f["joints"])
    J = finger_body_jacobian(f)
    A0 = finger_forward(f)
    A0inv = np.linalg.inv(A0)
    h = 1e-6
    for j in range(N):
        e = np.zeros(N)
        e[j] = h
        D = A0inv @ (finger_forward(f, e) - finger_forward(f, -e)) / (2 * h)
        np.testing.assert_allclose(J[:, j], [D[0, 2], D[1, 2], D[1, 0]], atol=1e-9)
    # revolute column = (-Omega p_ij^Lf ; 1): joint 1 of Example 1, finger 1
    np.testing.assert_allclose(J[:, 0], [(1 + math.sqrt(3)) * L, LH - LO, 1.0], atol=1e-14)


def _two_circle_finger(contact_dir, obj_pose, r_o, r_f, s, s3, F, n_joints=3,
                       masses=None, com3=(0.0, 0.0)):
    """Cartesian finger (prismatic x, prismatic y [, revolute at the tip centre])
    whose circular tip (radius r_f) pushes a circular object (radius r_o, centred
    at its centre of mass) with normal force F; contact_dir is the direction of
    the contact normal in the object frame."""
    Ro = obj_pose[:2, :2]
    O = obj_pose[:2, 2]
    n_o = np.array([math.cos(contact_dir), math.sin(contact_dir)])
    n_b = Ro @ n_o
    P_f = O + (r_o + r_f) * n_b            # tip centre in base
    ang_in = math.atan2(-n_b[1], -n_b[0])  # direction of the finger's contact normal
    masses = masses or [0.0] * n_joints
    base = A_t(P_f[0] - 0.03, P_f[1] - 0.04) @ A_r(0.0)
    joints = [
        {"fixed": A_t(0.03, 0.0), "type": "prismatic", "stiffness": s,
         "mass": masses[0], "com": (0.004, -0.002)},
        {"fixed": A_t(0.0, 0.04) @ A_r(PI / 2), "type": "prismatic", "stiffness": s,
         "mass": masses[1], "com": (-0.01, 0.003)},
    ]
    if n_joints == 3:
        joints.append({"fixed": A_r(0.4), "type": "revolute", "stiffness": s3,
                       "mass": masses[2], "com": com3})
        tip = A_r(ang_in - PI / 2 - 0.4) @ A_tx(r_f)
    else:
        tip = A_r(ang_in - PI / 2) @ A_tx(r_f)
    return {
        "base": base, "joints": joints, "tip": tip,
        "object_frame": A_r(contact_dir) @ A_tx(r_o),
        "kappa_o": 1.0 / r_o, "kappa_f": 1.0 / r_f, "force": (-F, 0.0),
    }


def _two_circle_closed_form(contact, n_joints, contact_dir, r_o, r_f, s, c_rot, F):
    """Exact second-order expansion of the two-circle grasp, object frame.

    Tip centre p = d + R u(phi), R = r_o + r_f; springs U = s/2 |p - p_rest|^2,
    p_rest = (R - F/s) n.  Sliding: tip rotation free -> H = s n n^T - F/(R - F/s) t t^T.
    Rolling: tip rotation theta = (R phi - r_o zeta)/r_f with rotational stiffness
    c_rot (3 joints) or theta = 0 (2 joints)."""
    n = np.array([math.cos(contact_dir), math.sin(contact_dir)])
    t = np.array([-n[1], n[0]])
    R = r_o + r_f
    G = np.concatenate([F * n, [0.0]])
    H = np.zeros((3, 3))
    if contact == "sliding":
        H[:2, :2] = s * np.outer(n, n) - F / (R - F / s) * np.outer(t, t)
        return G, H
    if n_joints == 2:
        H[:2, :2] = s * np.eye(2)
        H[:2, 2] = H[2, :2] = s * r_o * t
        H[2, 2] = r_o ** 2 * (s - F / R)
        return G, H
    c = c_rot / r_f ** 2
    Vpp = s * R ** 2 - F * R + c * R ** 2
    b = np.concatenate([s * R * t, [-c * R * r_o]])
    H[:2, :2] = s * np.eye(2)
    H[2, 2] = c * r_o ** 2
    return G, H - np.outer(b, b) / Vpp


@pytest.mark.parametrize("contact", ["sliding", "rolling"])
@pytest.mark.parametrize("n_joints", [2, 3])
@pytest.mark.parametrize("with_gravity", [False, True])
def test_two_circle_closed_form(contact, n_joints, with_gravity):
    pose = A_t(0.1, 0.2) @ A_r(0.3)
    r_o, r_f, s, s3, F, cdir = 0.03, 0.01, 500.0, 0.2, 5.0, 0.7
    gravity = (0.0, -9.81) if with_gravity else (0.0, 0.0)
    masses = [0.1, 0.2, 0.05][:n_joints] if with_gravity else None
    com3 = (-0.005, 0.003)
    f = _two_circle_finger(cdir, pose, r_o, r_f, s, s3, F, n_joints, masses, com3)
    G, H = referee_finger(f, pose, contact, gravity=gravity)
    c_rot = s3
    if with_gravity and n_joints == 3:
        # link 3 pendulum curvature m3 g^T com^b (prismatic links: linear energy)
        R13 = A_r(PI / 2 + 0.4)[:2, :2]
        c_rot = s3 + 0.05 * float(np.asarray(gravity) @ (R13 @ np.asarray(com3)))
    G_ref, H_ref = _two_circle_closed_form(contact, n_joints, cdir, r_o, r_f, s, c_rot, F)
    scale = np.abs(H_ref).max()
    np.testing.assert_allclose(G, G_ref, atol=1e-8 * F)
    assert np.abs(H - H_ref).max() <= 1e-7 * scale, (H, H_ref)


def test_precompression_statics_with_gravity():
    """grad of the finger's joint energy at q_d = 0 equals J^T w (brute-force FD)."""
    pose = A_t(0.1, 0.2) @ A_r(0.3)
    f = _two_circle_finger(0.7, pose, 0.03, 0.01, 500.0, 0.2, 5.0, 3,
                           [0.1, 0.2, 0.05], (-0.005, 0.003))
    f["force"] = (-5.0, 0.7)  # a tangential component, too
    g = np.array([0.0, -9.81])
    p = FingerProblem(f, pose, "rolling", g)
    qc = finger_precompression(f, g)

    def energy(q):  # own brute force: springs + link gravity via forward kinematics
        Ua = 0.5 * sum(j["stiffness"] * (qc[k] + q[k]) ** 2 for k, j in enumerate(f["joints"]))
        Ug = 0.0
        for k, j in enumerate(f["joints"]):
            sub = dict(f, joints=f["joints"][:k + 1], tip=np.eye(3))
            A = finger_forward(sub, q[:k + 1])
            Ug += -j["mass"] * g @ (A @ np.array([*j["com"], 1.0]))[:2]
        return Ua + Ug

    N = len(f["joints"])
    h = 1e-6
    grad = np.array([(energy(h * np.eye(N)[k]) - energy(-h * np.eye(N)[k])) / (2 * h)
                     for k in range(N)])
    J = finger_body_jacobian(f)
    np.testing.assert_allclose(grad, J.T @ np.array([-5.0, 0.7, 0.0]), atol=1e-8)
    # the referee's analytic energy derivatives agree with the brute force
    U, dU, _ = p.energy_derivs(np.zeros(N))
    assert abs(U - energy(np.zeros(N))) < 1e-14
    np.testing.assert_allclose(dU, grad, atol=1e-8)


# ---------------------------------------------------------------------------
# Error handling
# ---------------------------------------------------------------------------

def test_singular_kkt_raises():
    """Two revolute joints on the same axis under rolling: the 3 contact
    equations cannot be satisfied independently -> singular KKT matrix."""
    pose = A_t(0.1, 0.2) @ A_r(0.3)
    f = _two_circle_finger(0.7, pose, 0.03, 0.01, 500.0, 0.2, 5.0, 3)
    f["joints"][0] = {"fixed": f["joints"][0]["fixed"] @ A_t(0.0, 0.04) @ A_r(PI / 2),
                      "type": "revolute", "stiffness": 1.0, "mass": 0.0, "com": (0.0, 0.0)}
    f["joints"][1] = {"fixed": A_r(-PI / 2) @ A_r(PI / 2), "type": "revolute",
                      "stiffness": 1.0, "mass": 0.0, "com": (0.0, 0.0)}
    np.testing.assert_allclose(finger_forward(f), pose @ f["object_frame"] @ A_r(PI), atol=1e-12)
    with pytest.raises(RefereeError, match="singular KKT"):
        referee_finger(f, pose, "rolling")


def test_overconstrained_and_bad_inputs_raise():
    pose = A_t(0.1, 0.2) @ A_r(0.3)
    f = _two_circle_finger(0.7, pose, 0.03, 0.01, 500.0, 0.2, 5.0, 2)
    one = dict(f, joints=f["joints"][:1], tip=f["joints"][1]["fixed"] @ f["tip"])
    with pytest.raises(RefereeError, match="over-constrained"):
        FingerProblem(one, pose, "rolling")
    with pytest.raises(RefereeError, match="does not close"):
        FingerProblem(f, pose @ A_t(1e-6, 0.0), "sliding")
    with pytest.raises(RefereeError, match="kappa_o \\+ kappa_f"):
        FingerProblem(dict(f, kappa_o=-200.0), pose, "sliding")
    with pytest.raises(RefereeError, match="contact must be"):
        FingerProblem(f, pose, "sticking")
