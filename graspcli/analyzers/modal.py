"""The ``modal`` analyzer: I q̈ + C q̇ + K q = 0 — modes, damping, time constants, stability.

Paper: Zhen Lu, "The analysis of asymptotical stability of robotic hand grasping", Mech. Mach.
Theory 29(5), 1994 (docs/modal.md; shared/notes/modal.md for the reconstructed formulas).

Conventions (docs/modal.md "Conventions"):

- Spatial: q = (φ_x, φ_y, φ_z, x, y, z) (rad, rad, rad, m, m, m), the small rotation first as in
  the paper's wrench order (M; F), in the object frame with its origin at the centroid.
  W = [[P_1×] … [P_k×]; E_3 … E_3] (eq. 3), [P×] the cross-product matrix; Wᵀ q are the
  contact displacements φ × P_i + x.
- J = blockdiag(A_i0 J_i) (3k × n): contact-point velocities in the object frame from joint
  rates; G = W J⁺ᵀ (eq. 17) with J⁺ᵀ = (J Jᵀ)⁻¹ J the left inverse of Jᵀ (the Moore–Penrose
  pseudo-inverse when J loses rank). The "printed" variant G = W J⁺ reproduces Sec. 12 only.
- Planar: q = ε = (x, y, ζ) (m, m, rad) of the sliding/rolling analyzers.
- Roots λ of det(I λ² + C λ + K) = 0 (eq. 49); per root s = −Re λ (1/s), ω_d = |Im λ| (rad/s),
  ω_n = |λ| (rad/s), ζ = −Re λ / |λ|, τ = 1/s (s; negative: e-folding time of a growing root).

Modules: :mod:`graspcli.spatial` (grasp matrix, D–H kinematics), :mod:`.modal_kernels` (roots,
pairing, classification, free response, on one system and on stacks), :mod:`.modal_models`
(K, C, I from each source), :mod:`.modal_sweep` (the sweep hook), and this one: the analyzer
and its result group. The kernels' names are re-exported here for callers of ``modal.<name>``.
"""

from __future__ import annotations

import numpy as np

from graspcli.errors import NumericalError
from graspcli.results import POSE_LABELS, POSE_UNITS, Group, stiffness_units
from graspcli.verdict import Verdict, signed_margin
from graspcli.analyzers.modal_kernels import (  # noqa: F401 (re-exported)
    DEFAULT_EIGEN_RTOL, DEFAULT_ROOT_RTOL, MARGIN_NAME, MODAL_COND_LIMIT, assemble_contacts, classify,
    classify_batched, companion, congruence, definiteness, energy_check, energy_check_batched,
    equilibrate, free_response, grasp_map, headline, mass_normalised, numerical_rank, objective, orthonormal_clusters,
    pair_parameters, pair_roots, pair_roots_batched, planar_damping, planar_link_inertia,
    planar_object_inertia, positive_definite, quadratic_eigen, root_parameters, series_combination,
    series_contact_stiffness, series_stiffness, series_stiffness_dense, spatial_object_inertia,
    stiffness_sign, sweep_figures,
)
from graspcli.analyzers.modal_models import (  # noqa: F401 (re-exported)
    _padded, finger_frames, finger_jacobian, finger_joint_inertia, planar_model, spatial_model,
)
from graspcli.analyzers.modal_sweep import sweep  # noqa: F401 (the sweep hook)
from graspcli.spatial import (  # noqa: F401 (re-exported)
    block_diagonal, contact_blocks, contact_jacobian, cross_matrix, dh_frames, dh_transform,
    grasp_matrix, joint_space_inertia, point_jacobian,
)


NAME = "modal"
SECTION = "modal"  # the spec section it reads

SPATIAL_LABELS = ("φx", "φy", "φz", "x", "y", "z")
SPATIAL_UNITS = np.array(["rad", "rad", "rad", "m", "m", "m"])

# --------------------------------------------------------------------------------------------
# The analyzer

def _units_q(planar: bool) -> np.ndarray:
    return POSE_UNITS if planar else SPATIAL_UNITS


def _pair_units(units_q: np.ndarray, kind: str) -> np.ndarray:
    """Units of K, C or I entries over coordinates with the given units (rad or m)."""
    if kind == "K":
        return stiffness_units(units_q, units_q)
    table = {"C": {("m", "m"): "N·s/m", ("m", "rad"): "N·s/rad", ("rad", "rad"): "N·m·s/rad"},
             "I": {("m", "m"): "kg", ("m", "rad"): "kg·m/rad", ("rad", "rad"): "kg·m²/rad²"}}[kind]
    return np.array([[table[tuple(sorted((a, b)))] for b in units_q] for a in units_q])


def _joint_units(n: int, kinds, kind: str) -> np.ndarray:
    per = {"K": {"revolute": "N·m/rad", "prismatic": "N/m"},
           "C": {"revolute": "N·m·s/rad", "prismatic": "N·s/m"},
           "M": {"revolute": "kg·m²/rad²", "prismatic": "kg"}}[kind]
    if kinds is None or len(kinds) != n:
        return np.full((n, n), f"{per['revolute']} (revolute joints; {per['prismatic']} prismatic)")
    out = np.empty((n, n), dtype=object)
    for a in range(n):
        for b in range(n):
            if kinds[a] == kinds[b]:
                out[a, b] = per[kinds[a]]
            else:
                out[a, b] = {"K": "N/rad", "C": "N·s/rad", "M": "kg·m/rad"}[kind]
    return out.astype(str)


def _add_definite(group: Group, name: str, M: np.ndarray, units, description: str, labels, rtol: float) -> str:
    kind, rank = definiteness(M, rtol)
    group.add(name, M, units, f"{description}; {kind}", labels=labels)
    group.attrs[f"{name}_definiteness"] = kind
    group.attrs[f"{name}_rank"] = rank
    return kind


def analyze(spec, options: dict) -> Group:
    """Assemble I q̈ + C q̇ + K q = 0 from ``spec.sections["modal"]`` and solve it; returns ``/modal``."""
    model = spec.sections["modal"]
    eig_rtol = options.get("eigen_rtol", DEFAULT_EIGEN_RTOL)
    root_rtol = options.get("root_rtol", DEFAULT_ROOT_RTOL)
    planar = model.source == "planar"
    data = planar_model(model, spec) if planar else spatial_model(model, spec)
    K, C, I = data["K"], data["C"], data["I"]
    n = K.shape[-1]
    labels_q = POSE_LABELS if planar else SPATIAL_LABELS
    units_q = _units_q(planar)
    lab2 = (labels_q, labels_q)

    root = Group(description={
        "joints": "spatial grasp, joint stiffness and damping: K = G K_θ Gᵀ, C = G C_θ Gᵀ (eqs. 28, 36)",
        "contacts": "spatial grasp, contact stiffness and damping: K = W K_c Wᵀ, C = W C_c Wᵀ (eqs. 27, 35)",
        "series": "spatial grasp, series compliance: K = W (K_c⁻¹ + J K_q⁻¹ Jᵀ)⁻¹ Wᵀ, damping likewise",
        "planar": f"planar grasp, K = H of the {model.contact_model} analysis, C = joint damping through the "
                  "same reduction",
    }[model.source])
    root.attrs.update(source=model.source, degrees_of_freedom=n,
                      units_displacement=("x m, y m, ζ rad (object frame)" if planar else
                                          "φx, φy, φz rad; x, y, z m (object frame, origin at the centroid)"))
    if planar:
        root.attrs["contact_model"] = model.contact_model
        root.attrs["equilibrium"] = data["balanced"]
    mats = root.group("matrices", "the disturbance equation I q̈ + C q̇ + K q = 0 (eq. 45)")
    k_def = _add_definite(mats, "K", K, _pair_units(units_q, "K"), "stiffness", lab2, eig_rtol)
    c_def = _add_definite(mats, "C", C, _pair_units(units_q, "C"), "damping", lab2, eig_rtol)
    i_def = _add_definite(mats, "I", I, _pair_units(units_q, "I"), "inertia (eq. 37)", lab2, eig_rtol)
    mats.add("I_object", data["I_object"], _pair_units(units_q, "I"), "the object's inertia", labels=lab2)
    if data["I_fingers"] is not None:
        mats.add("I_fingers", data["I_fingers"], _pair_units(units_q, "I"),
                 "the finger links' inertia moving with the object (eq. 37)", labels=lab2)
    if i_def != "positive definite":
        raise NumericalError(f"the inertia matrix I is {i_def}: a modal analysis needs I positive definite "
                             "(give object.mass and object.inertia)", path="object")
    messages = []
    if not planar:
        _spatial_groups(root, model, data, messages, eig_rtol)
    else:
        _planar_groups(root, data)

    lam, P, Y = quadratic_eigen(I, C, K)
    pairs = pair_roots(lam, Y)
    order = pairs.reshape(-1)
    lam, Y = lam[order], orthonormal_clusters(lam[order], Y[:, order])
    P = _fix_phase(np.swapaxes(mass_normalised(I, C, K)[0], -1, -2) @ Y)
    root_labels = tuple(f"λ{i + 1}" for i in range(2 * n))
    eig = root.group("roots", "the 2n roots of det(I λ² + C λ + K) = 0 (eq. 49), in pairs (eq. 56)")
    eig.add("eigenvalues", lam, "1/s", "λ; pair p is roots 2p−1, 2p", labels=(root_labels,))
    shape_units = np.where(units_q == "m", "1/√kg", "rad/(m·√kg)")
    eig.add("mode_shapes", P, np.repeat(shape_units[:, None], 2 * n, axis=1),
            "column i: the modal column p_i of root i (eq. 48), scaled to pᴴ I p = 1 (a displacement "
            "is p times an amplitude in √kg·m), largest entry real > 0",
            labels=(labels_q, root_labels))
    rp = root_parameters(lam)
    eig.add("s", rp["s"], "1/s", "decay rate −Re λ", labels=(root_labels,))
    eig.add("omega_d", rp["omega_d"], "rad/s", "damped frequency |Im λ|", labels=(root_labels,))
    eig.add("omega_n", rp["omega_n"], "rad/s", "natural frequency |λ|", labels=(root_labels,))
    eig.add("zeta", rp["zeta"], "1", "damping ratio −Re λ/|λ| (nan for λ = 0)", labels=(root_labels,))
    eig.add("tau", rp["tau"], "s", "time constant 1/s (eq. 57 per root; inf for s = 0, < 0 growing)",
            labels=(root_labels,))

    lp = lam.reshape(n, 2)
    pp = pair_parameters(lp)
    weights = model.weights
    pair_labels = tuple(f"p{i + 1}" for i in range(n))
    pg = root.group("pairs", "eq. (56)–(59): λ_2p−1,2p = −s_p ± ω_p i; for a real (overdamped) pair s_p "
                    "is the mean and hides the slower root — see roots/s")
    pg.add("eigenvalues", lp, "1/s", "the two roots of each pair", labels=(pair_labels, ("a", "b")))
    pg.add("s", pp["s"], "1/s", "s_p = −(λ_2p−1 + λ_2p)/2 (eq. 58)", labels=(pair_labels,))
    pg.add("omega", pp["omega"], "rad/s", "ω_p (eq. 56)", labels=(pair_labels,))
    pg.add("tau", pp["tau"], "s", "τ_p = 1/s_p (eq. 57)", labels=(pair_labels,))
    pg.add("omega_n", pp["omega_n"], "rad/s", "√|λ_2p−1 λ_2p|", labels=(pair_labels,))
    pg.add("zeta", pp["zeta"], "1", "s_p / ω_n,p", labels=(pair_labels,))
    pg.add("weights", weights, "1", "ρ_p of eq. (59)", labels=(pair_labels,))
    F = float(objective(pp["s"], weights))
    pg.add("F", np.array(F), "1/s", "F = −Σ ρ_p s_p (eq. 59)")
    root.attrs["F"] = F

    classification, reason = energy_check(*classify(lam, I, C, K, root_rtol), stiffness_sign(K, eig_rtol))
    dissipation = "complete" if c_def == "positive definite" else "incomplete"
    root.attrs.update(
        classification=classification, asymptotically_stable=classification == "asymptotically stable",
        stiffness=k_def, dissipation=dissipation,
        dissipation_note=("C ≻ 0: complete dissipation; with K ≻ 0 the grasp is asymptotically stable (Sec. 4)"
                          if dissipation == "complete" else
                          f"C is {c_def}: incomplete dissipation alone does not decide asymptotic stability — "
                          "a mode decays unless its shape lies in the null space of C; the roots decide"),
        slowest_decay_rate=float(np.min(rp["s"])), root_tolerance=root_rtol)
    if messages:
        root.attrs["warnings"] = "; ".join(messages)

    if model.response is not None:
        r = model.response
        t = np.linspace(0.0, r.duration, r.samples)
        q, qd, method, cond = free_response(I, C, K, r.displacement, r.velocity, t, lam, P)
        rg = root.group("response", "free response from the initial conditions (eqs. 50–55)",
                        method=method, modal_condition=cond)
        rg.add("t", t, "s", "time axis")
        rg.add("q", q, np.broadcast_to(units_q, q.shape), "q(t): row i at t[i]", labels=(None, labels_q))
        rg.add("qdot", qd, np.broadcast_to(np.char.add(units_q, "/s"), qd.shape), "q̇(t)", labels=(None, labels_q))
        rg.add("q0", r.displacement, units_q, "q(0)", labels=(labels_q,))
        rg.add("qdot0", r.velocity, np.char.add(units_q, "/s"), "q̇(0)", labels=(labels_q,))
    summary_attrs = "stiffness, dissipation, dissipation_note, slowest_decay_rate, F"
    if not planar:
        summary_attrs += ", rank_W, rank_J, rank_G"
    if messages:
        summary_attrs += ", warnings"
    if model.extra.get("hand"):  # where a URDF hand's chains and gains came from
        root.attrs["hand"] = model.extra["hand"]
        summary_attrs += ", hand"
    root.attrs.update(
        summary="matrices/K, matrices/C, roots/eigenvalues, pairs/s, pairs/tau, pairs/omega_n, pairs/zeta",
        summary_attrs=summary_attrs)
    Verdict(verdict=headline(classification, reason), stable=classification == "asymptotically stable",
            margin=float(signed_margin(root.attrs["slowest_decay_rate"], classification == "asymptotically stable")),
            margin_name=MARGIN_NAME, margin_units="1/s",
            reason=f"{headline(classification, '')}{reason}" if classification != "asymptotically stable"
            else f"asymptotically stable: every root decays, the slowest at s_min = "
                 f"{root.attrs['slowest_decay_rate']:.3g} 1/s (τ = {1 / root.attrs['slowest_decay_rate']:.3g} s)"
            ).write(root)
    return root



def _fix_phase(P: np.ndarray) -> np.ndarray:
    """Each column scaled by a unit complex number so that its largest-magnitude entry is real
    and positive (deterministic mode shapes)."""
    idx = np.argmax(np.abs(P), axis=0)
    pivot = P[idx, np.arange(P.shape[1])]
    return P * (np.abs(pivot) / np.where(pivot == 0, 1.0, pivot))


def _spatial_groups(root: Group, model, data: dict, messages: list, rtol: float) -> None:
    h = data["hand"]
    W = data["W"]
    k = W.shape[-1] // 3
    g = root.group("grasp", "grasp matrix, hand Jacobian and grasp map (eqs. 3, 6, 17)")
    contact_labels = tuple(f"{c}{ax}" for c in _contact_names(model, k) for ax in "xyz")
    W_units = np.array([["m"] * (3 * k)] * 3 + [["1"] * (3 * k)] * 3)
    g.add("W", W, W_units, "grasp matrix [[P_i×]; E_3] (eq. 3)", labels=(SPATIAL_LABELS, contact_labels))
    rank_W = numerical_rank(W)
    root.attrs["rank_W"] = rank_W
    if rank_W < 6:
        messages.append(f"W has rank {rank_W} < 6: the contacts cannot resist every wrench "
                        "(contact points on one line?), K = W K_c Wᵀ is singular")
    kinds = _joint_kinds(model)
    if "J" in data:
        J = data["J"]
        nj = J.shape[-1]
        joint_labels = tuple(f"θ{j + 1}" for j in range(nj))
        ju = np.array([["m/rad" if (kinds is None or kinds[j] == "revolute") else "1" for j in range(nj)]] * (3 * k))
        g.add("J", J, ju, "hand Jacobian: contact velocities (object frame) from joint rates (eqs. 6, 8)",
              labels=(contact_labels, joint_labels))
        G = data["G"]
        gu = np.array([["rad" if (kinds is None or kinds[j] == "revolute") else "m" for j in range(nj)]] * 3
                      + [["rad/m" if (kinds is None or kinds[j] == "revolute") else "1" for j in range(nj)]] * 3)
        variant = ("W J⁺ᵀ (eq. 17)" if model.grasp_map == "theory" else
                   "W J⁺ — the PRINTED variant of Sec. 12 (a reproduction aid; contradicts eq. 17)")
        g.add("G", G, gu, f"grasp map G = {variant}", labels=(SPATIAL_LABELS, joint_labels))
        g.attrs["grasp_map"] = model.grasp_map
        rank_J, rank_G = numerical_rank(J), numerical_rank(G)
        root.attrs.update(rank_J=rank_J, rank_G=rank_G)
        if rank_J < min(J.shape):
            messages.append(f"J has rank {rank_J} < {min(J.shape)} (a singular finger configuration or too few "
                            "joints): J⁺ is the pseudo-inverse")
        elif J.shape[0] > J.shape[1]:
            messages.append(f"J has fewer columns ({J.shape[1]}) than contact coordinates ({J.shape[0]}): "
                            "the joints cannot move every contact freely, J⁺ is the pseudo-inverse")
        if rank_G < 6:
            messages.append(f"G has rank {rank_G} < 6: the joints cannot resist every object displacement — "
                            f"{6 - rank_G} direction(s) of q in the null space of Gᵀ meet no joint stiffness"
                            + (", so K = G K_θ Gᵀ is singular" if model.source == "joints" else ""))
            g.attrs["rank_deficiency"] = messages[-1]
    if "M_theta" in data:
        g.add("M_theta", data["M_theta"], _joint_units(data["M_theta"].shape[-1], kinds, "M"),
              "joint-space inertia of the finger links (eq. 37); I_fingers = G M_θ Gᵀ")
    src = root.group("sources", "the joint- and contact-space matrices used")
    for key, desc, kind in (("K_theta", "joint stiffness K_θ (eq. 26)", "K"),
                            ("C_theta", "joint damping C_θ (eq. 34)", "C")):
        if key in h:
            src.add(key, h[key], _joint_units(h[key].shape[-1], kinds, kind), desc)
    for key, desc, unit in (("K_c", "contact stiffness K_c (eq. 25)", "N/m"),
                            ("C_c", "contact damping C_c (eq. 33)", "N·s/m")):
        if key in h:
            src.add(key, h[key], unit, desc, labels=(contact_labels, contact_labels))
    if "contact_series_stiffness" in data:
        src.add("contact_series_stiffness", data["contact_series_stiffness"], "N/m",
                "per contact (K_c,i⁻¹ + J_i K_q,i⁻¹ J_iᵀ)⁻¹ in the object frame")


def _planar_groups(root: Group, data: dict) -> None:
    root.group("grasp", "planar grasp wrench").add("wrench", data["wrench"], np.array(["N", "N", "N·m"]),
                                                  "G = G_o + Σ G_i (eq. 56a)", labels=(POSE_LABELS,))
    fingers = root.group("fingers", "per finger")
    for p in data["fingers"]:
        f = p["finger"]
        g = fingers.group(p["name"], f"finger {p['name']!r}")
        joint_labels = tuple(f"q{j + 1}" for j in range(len(f.joints)))
        q_u = ["m" if j.kind == "prismatic" else "rad" for j in f.joints]
        g.add("stiffness", p["H"], stiffness_units(), "H_i (the sliding/rolling finger stiffness)",
              labels=(POSE_LABELS, POSE_LABELS))
        g.add("dq_de", p["dq_de"], np.array([[("1" if a == b else f"{a}/{b}") for b in POSE_UNITS] for a in q_u]),
              "∂q/∂ε along the reduced motion (the b_s,j rows)", labels=(joint_labels, POSE_LABELS))
        g.add("joint_damping", np.array([j.damping for j in f.joints]),
              np.array(["N·s/m" if j.kind == "prismatic" else "N·m·s/rad" for j in f.joints]),
              "joint damping gains", labels=(joint_labels,))
        g.add("damping", p["C"], _pair_units(POSE_UNITS, "C"), "C_i = (∂q/∂ε)ᵀ C_θ (∂q/∂ε)",
              labels=(POSE_LABELS, POSE_LABELS))
        if p["I"] is not None:
            g.add("inertia", p["I"], _pair_units(POSE_UNITS, "I"), "link point masses moving with ε (eq. 37)",
                  labels=(POSE_LABELS, POSE_LABELS))


def _contact_names(model, k: int) -> list[str]:
    if model.contacts and len(model.contacts) == k:
        return [c.name for c in model.contacts]
    return [str(i + 1) for i in range(k)]


def _joint_kinds(model) -> tuple[str, ...] | None:
    if model.jacobian is None and model.contacts and all(c.finger is not None for c in model.contacts):
        return tuple(kd for c in model.contacts for kd in c.finger.kinds)
    return model.joint_kinds
