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

Stacks of specs (graspcli/analyzers/__init__.py): :func:`analyze_stack` assembles each spec's
K, C, I with the model code of its source (the fingers' contact Jacobians of a stack as one
chain stack per contact) and solves the systems of one shape together — the roots and pairs
through :func:`~.modal_kernels.ordered_roots`, the sweep hook's core too; :func:`analyze` is its
stack of one. Every spec's group is bit for bit what it gets alone (numpy's eig gives real
arrays for a stack only when every root of every system is real, so all-real systems are
solved apart).
"""

from __future__ import annotations

import functools

import numpy as np

from graspcli.analyzers import stack_of_one
from graspcli.errors import NumericalError
from graspcli.results import POSE_LABELS, POSE_UNITS, Group, stiffness_units
from graspcli.verdict import Verdict, signed_margin
from graspcli.analyzers.modal_kernels import (  # noqa: F401 (re-exported)
    DEFAULT_EIGEN_RTOL, DEFAULT_ROOT_RTOL, MARGIN_NAME, MODAL_COND_LIMIT, assemble_contacts, classify,
    classify_batched, companion, congruence, definiteness, definiteness_batched, energy_check,
    energy_check_batched, free_response_batched, numerical_rank_batched, ordered_roots,
    equilibrate, free_response, grasp_map, headline, mass_normalised, numerical_rank, objective, orthonormal_clusters,
    orthonormal_clusters_batched, pair_parameters, pair_roots, pair_roots_batched, planar_damping, planar_link_inertia,
    planar_object_inertia, positive_definite, quadratic_eigen, root_parameters, series_combination,
    series_contact_stiffness, series_stiffness, series_stiffness_dense, spatial_object_inertia,
    stiffness_sign, sweep_figures,
)
from graspcli.analyzers.modal_models import (  # noqa: F401 (re-exported)
    PLANAR_UNBALANCED, _padded, finger_frames, finger_jacobian, finger_joint_inertia, planar_model, planar_options,
    spatial_model, stack_systems, stacked_finger_jacobians,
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


def _pair_units(planar: bool, kind: str) -> np.ndarray:
    """Units of K, C or I entries over the coordinates (rad or m) of the planar or spatial q."""
    return _pair_units_table(planar, kind).copy()  # each result tree its own array


@functools.lru_cache(maxsize=None)
def _pair_units_table(planar: bool, kind: str) -> np.ndarray:
    units_q = _units_q(planar)
    if kind == "K":
        return stiffness_units(units_q, units_q)
    table = {"C": {("m", "m"): "N·s/m", ("m", "rad"): "N·s/rad", ("rad", "rad"): "N·m·s/rad"},
             "I": {("m", "m"): "kg", ("m", "rad"): "kg·m/rad", ("rad", "rad"): "kg·m²/rad²"}}[kind]
    return np.array([[table[tuple(sorted((a, b)))] for b in units_q] for a in units_q])


def _joint_units(n: int, kinds, kind: str) -> np.ndarray:
    """Units of K_θ, C_θ or M_θ entries over joints of the given kinds (revolute, prismatic)."""
    return _joint_units_table(n, None if kinds is None else tuple(kinds), kind).copy()


@functools.lru_cache(maxsize=256)
def _joint_units_table(n: int, kinds, kind: str) -> np.ndarray:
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


def _add_definite(group: Group, name: str, M: np.ndarray, units, description: str, labels, kind_rank) -> str:
    kind, rank = kind_rank
    group.add(name, M, units, f"{description}; {kind}", labels=labels)
    group.attrs[f"{name}_definiteness"] = kind
    group.attrs[f"{name}_rank"] = rank
    return kind


def stack_key(spec) -> tuple:
    """What fixes the shapes of the arrays ``analyze_stack`` stacks and the layout of the result
    group: the source (and planar contact model), the contacts, fingers and joints, and the
    free response's samples. Specs of one key and one set of options are analyzed together."""
    model = spec.sections[SECTION]
    samples = None if model.response is None else int(model.response.samples)
    if model.source == "planar":
        return ("planar", model.contact_model, tuple(len(f.joints) for f in spec.planar.fingers), samples)
    contacts = tuple(model.contacts or ())
    return (model.source, np.shape(model.grasp_matrix) if model.grasp_matrix is not None else None,
            np.shape(model.jacobian) if model.jacobian is not None else None,
            tuple(None if c.finger is None else c.finger.n_joints for c in contacts), samples)


def analyze(spec, options: dict) -> Group:
    """Assemble I q̈ + C q̇ + K q = 0 from ``spec.sections["modal"]`` and solve it; returns ``/modal``.
    The stack of one of :func:`analyze_stack` (raises the spec's error)."""
    return stack_of_one(analyze_stack, spec, options)


def analyze_stack(specs, options: dict) -> list:
    """``/modal`` of each spec, or the exception analyzing it raises (SpecError with its field
    path from assembling the model, NumericalError), returned in its place.

    Each spec's K, C and I (eqs. 27–37) are assembled by the model code of its source; the
    systems of one shape are then solved as one stack (B, n, n): definiteness, ranks of W, J,
    G, the roots of eq. (49), their pairs (eq. 56), classification and energy check, and the
    free response (eqs. 50–55), each spec's group built from its slices. A stack that breaks
    down as a whole (an eigen solver that does not converge on one system) is solved again
    system by system, so that each spec keeps its own outcome.
    """
    out: list = [None] * len(specs)
    stacks: dict = {}
    jacobians = _stacked_jacobians(specs)
    setups = _stacked_planar_setups(specs)
    for i, spec in enumerate(specs):
        try:
            system = _System(spec, jacobians[i], setups[i])
        except Exception as exc:  # the spec's own error (a SpecError with its field path)
            out[i] = exc
            continue
        stacks.setdefault(system.signature, []).append((i, system))
    for members in stacks.values():
        systems = [s for _, s in members]
        try:
            got = _solve(systems, options)
        except Exception as exc:
            if len(systems) == 1:
                got = [exc]
            else:  # isolate: whatever broke the stack is found (and kept) system by system
                got = [_solve_one(s, options) for s in systems]
        for (i, _), g in zip(members, got):
            out[i] = g
    return out


def _stacked_jacobians(specs) -> list:
    """Per spec its fingers' contact Jacobians computed as stacks (the spatial specs whose
    fingers are alike: one D–H chain stack per contact), or None (computed spec by spec)."""
    def key(model, spec):
        if model.source == "planar" or model.jacobian is not None or not model.contacts:
            return None
        return tuple(None if c.finger is None else (c.finger.kinds, c.finger.frames is None) for c in model.contacts)

    out: list = [None] * len(specs)
    for members in _alike(specs, key):
        try:
            got = stacked_finger_jacobians([specs[i].sections[SECTION] for i in members])
        except Exception:  # noqa: BLE001 (a spec the stack cannot take: spec by spec)
            got = None
        for i, J in zip(members, got or ()):
            out[i] = J
    return out


def _stacked_planar_setups(specs) -> list:
    """Per spec of a planar source its planar setup (or the error it raises) made as one stack
    with the specs alike (:func:`graspcli.analyzers.planar_result.setup_stack`: the reduction,
    G and H of eqs. 37–56 on the stack), or None (made spec by spec)."""
    from graspcli.analyzers import planar_result as pr

    def key(model, spec):
        if model.source != "planar":
            return None
        return pr.stack_key(spec), model.contact_model, model.equilibrium_rtol, model.allow_unbalanced

    out: list = [None] * len(specs)
    for members in _alike(specs, key):
        model = specs[members[0]].sections[SECTION]
        try:
            setup, failures = pr.setup_stack([specs[i] for i in members], planar_options(model), model.contact_model,
                                             PLANAR_UNBALANCED)
        except Exception:  # noqa: BLE001 (a stack that cannot be made: spec by spec)
            continue
        if setup is None:  # a breakdown at some spec: spec by spec, each its own outcome
            continue
        for k, i in enumerate(members):
            out[i] = failures[k] if failures[k] is not None else pr.take_setup(setup, k)
    return out


def _alike(specs, key) -> list[list[int]]:
    """The indices of the specs with equal ``key(modal section, spec)``, groups of two or more in
    order of first appearance; a key of None, or one that raises, leaves the spec to be made on
    its own (where its error is raised)."""
    alike: dict = {}
    for i, spec in enumerate(specs):
        try:
            model = spec.sections[SECTION]
            k = key(model, spec)
        except Exception:  # noqa: BLE001 (made spec by spec, where its error is raised)
            continue
        if k is not None:
            alike.setdefault(k, []).append(i)
    return [members for members in alike.values() if len(members) > 1]


class _System:
    """One spec's K, C, I and the matrices they come from (the model code of its source)."""

    def __init__(self, spec, jacobians=None, planar_setup=None):
        self.spec = spec
        self.model = model = spec.sections[SECTION]
        self.planar = model.source == "planar"
        self.data = data = (planar_model(model, spec, planar_setup) if self.planar
                            else spatial_model(model, spec, jacobians))
        r = model.response
        self.signature = (self.planar, data["K"].shape, np.shape(data.get("W")), np.shape(data.get("J")),
                          None if r is None else int(r.samples))


def _solve_one(system: "_System", options: dict):
    try:
        return _solve([system], options)[0]
    except Exception as exc:
        return exc


def _solve(systems: list, options: dict) -> list:
    """The result groups (or NumericalErrors) of systems of one signature, solved as a stack."""
    eig_rtol = options.get("eigen_rtol", DEFAULT_EIGEN_RTOL)
    root_rtol = options.get("root_rtol", DEFAULT_ROOT_RTOL)
    B = len(systems)
    planar = systems[0].planar
    K, C, I = stack_systems([s.data for s in systems])
    n = K.shape[-1]
    lam_K = np.linalg.eigvalsh(equilibrate(K))
    defs = {"K": definiteness_batched(K, eig_rtol, lam_K), "C": definiteness_batched(C, eig_rtol),
            "I": definiteness_batched(I, eig_rtol)}
    sign = stiffness_sign(K, eig_rtol, lam_K)
    ranks = [{} for _ in systems]
    if not planar:
        for name in ("W", "J", "G"):
            if name in systems[0].data:
                for rk, r in zip(ranks, numerical_rank_batched(np.stack([s.data[name] for s in systems]))):
                    rk[name] = int(r)
    out: list = [None] * B
    heads = [_head(s, {k: (str(v[0][b]), int(v[1][b])) for k, v in defs.items()}, ranks[b])
             for b, s in enumerate(systems)]
    for b, (root, messages) in enumerate(heads):
        i_def = defs["I"][0][b]
        if i_def != "positive definite":
            out[b] = NumericalError(f"the inertia matrix I is {i_def}: a modal analysis needs I positive "
                                    "definite (give object.mass and object.inertia)", path="object")
    idx = np.array([b for b in range(B) if out[b] is None], int)
    if idx.size == 0:
        return out
    Iv, Cv, Kv = I[idx], C[idx], K[idx]
    normalised = mass_normalised(Iv, Cv, Kv, per_matrix=True)
    lam, Y, paired = ordered_roots(Iv, Cv, Kv, normalised)
    real = np.all(lam.imag == 0, axis=-1) if np.iscomplexobj(lam) else np.ones(idx.size, bool)
    if np.any(real) and not np.all(real):
        # numpy's eig gives a system whose roots are all real real arrays, but only when the
        # whole stack's are: solved apart, each system's figures are those it has alone
        for part in (idx[real], idx[~real]):
            for b, g in zip(part, _solve([systems[b] for b in part], options)):
                out[b] = g
        return out
    for b in idx[~paired]:
        out[b] = NumericalError("the roots of eq. (49) do not pair up (an odd number of real roots)")
    keep = np.flatnonzero(paired)
    idx, lam, Y = idx[keep], lam[keep], Y[keep]
    if idx.size == 0:
        return out
    Iv, Cv, Kv = Iv[keep], Cv[keep], Kv[keep]
    normalised = tuple(M[keep] for M in normalised)
    Y = orthonormal_clusters_batched(lam, Y)
    P = _fix_phase(np.swapaxes(normalised[0], -1, -2) @ Y)
    rp = root_parameters(lam)
    lp = lam.reshape(lam.shape[:-1] + (n, 2))
    pp = pair_parameters(lp)
    kind0, said0 = classify_batched(lam, Iv, Cv, Kv, root_rtol)
    kind, said = energy_check_batched(kind0, said0, sign[idx])
    response = None
    if systems[idx[0]].model.response is not None:
        rs = [systems[b].model.response for b in idx]
        t = np.stack([np.linspace(0.0, r.duration, r.samples) for r in rs])
        response = (t,) + free_response_batched(Iv, Cv, Kv, np.stack([r.displacement for r in rs]),
                                                np.stack([r.velocity for r in rs]), t, lam, P, normalised)
    for j, b in enumerate(idx):
        if kind0[j] == "asymptotically stable":
            slow = lam[j][np.argmax(lam[j].real)]
            reason = (f"every root has Re λ < 0; slowest decay rate s = {-slow.real:.4g} 1/s "
                      f"(τ = {-1.0 / slow.real:.4g} s)")
        else:
            reason = said0[j][len(kind0[j]) + 2:]
        if kind[j] != kind0[j]:
            reason = said[j][len(kind[j]) + 2:]
        root, messages = heads[b]
        fields = {"lam": lam[j], "P": P[j], "rp": {k: v[j] for k, v in rp.items()}, "lp": lp[j],
                  "pp": {k: v[j] for k, v in pp.items()}, "classification": str(kind[j]), "reason": reason}
        if response is not None:
            fields["response"] = tuple(v[j] for v in response)
        out[b] = _tail(systems[b], root, messages, str(defs["C"][0][b]), str(defs["K"][0][b]), fields, root_rtol)
    return out


def _head(system: "_System", defs: dict, ranks: dict) -> tuple[Group, list]:
    """The group's attributes, matrices and (spatial) grasp and sources or (planar) fingers."""
    model, data, planar = system.model, system.data, system.planar
    K, C, I = data["K"], data["C"], data["I"]
    n = K.shape[-1]
    labels_q = POSE_LABELS if planar else SPATIAL_LABELS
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
    _add_definite(mats, "K", K, _pair_units(planar, "K"), "stiffness", lab2, defs["K"])
    _add_definite(mats, "C", C, _pair_units(planar, "C"), "damping", lab2, defs["C"])
    _add_definite(mats, "I", I, _pair_units(planar, "I"), "inertia (eq. 37)", lab2, defs["I"])
    mats.add("I_object", data["I_object"], _pair_units(planar, "I"), "the object's inertia", labels=lab2)
    if data["I_fingers"] is not None:
        mats.add("I_fingers", data["I_fingers"], _pair_units(planar, "I"),
                 "the finger links' inertia moving with the object (eq. 37)", labels=lab2)
    messages: list = []
    if defs["I"][0] != "positive definite":
        return root, messages  # a NumericalError: the rest is not built
    if not planar:
        _spatial_groups(root, model, data, messages, ranks)
    else:
        _planar_groups(root, data)
    return root, messages


def _tail(system: "_System", root: Group, messages: list, c_def: str, k_def: str, f: dict,
          root_rtol: float) -> Group:
    """The roots, pairs, verdict and free response of one system into its group."""
    model, planar = system.model, system.planar
    lam, P, rp, lp, pp = f["lam"], f["P"], f["rp"], f["lp"], f["pp"]
    n = lp.shape[0]
    labels_q = POSE_LABELS if planar else SPATIAL_LABELS
    units_q = _units_q(planar)
    root_labels = tuple(f"λ{i + 1}" for i in range(2 * n))
    eig = root.group("roots", "the 2n roots of det(I λ² + C λ + K) = 0 (eq. 49), in pairs (eq. 56)")
    eig.add("eigenvalues", lam, "1/s", "λ; pair p is roots 2p−1, 2p", labels=(root_labels,))
    shape_units = np.where(units_q == "m", "1/√kg", "rad/(m·√kg)")
    eig.add("mode_shapes", P, np.repeat(shape_units[:, None], 2 * n, axis=1),
            "column i: the modal column p_i of root i (eq. 48), scaled to pᴴ I p = 1 (a displacement "
            "is p times an amplitude in √kg·m), largest entry real > 0",
            labels=(labels_q, root_labels))
    eig.add("s", rp["s"], "1/s", "decay rate −Re λ", labels=(root_labels,))
    eig.add("omega_d", rp["omega_d"], "rad/s", "damped frequency |Im λ|", labels=(root_labels,))
    eig.add("omega_n", rp["omega_n"], "rad/s", "natural frequency |λ|", labels=(root_labels,))
    eig.add("zeta", rp["zeta"], "1", "damping ratio −Re λ/|λ| (nan for λ = 0)", labels=(root_labels,))
    eig.add("tau", rp["tau"], "s", "time constant 1/s (eq. 57 per root; inf for s = 0, < 0 growing)",
            labels=(root_labels,))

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

    classification, reason = f["classification"], f["reason"]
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
        t, q, qd, method, cond = f["response"]
        rg = root.group("response", "free response from the initial conditions (eqs. 50–55)",
                        method=str(method), modal_condition=float(cond))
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
    """Each column (of each matrix of a stack) scaled by a unit complex number so that its
    largest-magnitude entry is real and positive (deterministic mode shapes)."""
    idx = np.argmax(np.abs(P), axis=-2)
    pivot = np.take_along_axis(P, idx[..., None, :], axis=-2)[..., 0, :]
    return P * (np.abs(pivot) / np.where(pivot == 0, 1.0, pivot))[..., None, :]


def _spatial_groups(root: Group, model, data: dict, messages: list, ranks: dict) -> None:
    h = data["hand"]
    W = data["W"]
    k = W.shape[-1] // 3
    g = root.group("grasp", "grasp matrix, hand Jacobian and grasp map (eqs. 3, 6, 17)")
    kinds = _joint_kinds(model)
    contact_labels = tuple(f"{c}{ax}" for c in _contact_names(model, k) for ax in "xyz")
    W_units, ju, gu = (u.copy() for u in _grasp_units(k, None if "J" not in data else data["J"].shape[-1],
                                                      None if kinds is None else tuple(kinds)))
    g.add("W", W, W_units, "grasp matrix [[P_i×]; E_3] (eq. 3)", labels=(SPATIAL_LABELS, contact_labels))
    rank_W = ranks["W"]
    root.attrs["rank_W"] = rank_W
    if rank_W < 6:
        messages.append(f"W has rank {rank_W} < 6: the contacts cannot resist every wrench "
                        "(contact points on one line?), K = W K_c Wᵀ is singular")
    if "J" in data:
        J = data["J"]
        nj = J.shape[-1]
        joint_labels = tuple(f"θ{j + 1}" for j in range(nj))
        g.add("J", J, ju, "hand Jacobian: contact velocities (object frame) from joint rates (eqs. 6, 8)",
              labels=(contact_labels, joint_labels))
        G = data["G"]
        variant = ("W J⁺ᵀ (eq. 17)" if model.grasp_map == "theory" else
                   "W J⁺ — the PRINTED variant of Sec. 12 (a reproduction aid; contradicts eq. 17)")
        g.add("G", G, gu, f"grasp map G = {variant}", labels=(SPATIAL_LABELS, joint_labels))
        g.attrs["grasp_map"] = model.grasp_map
        rank_J, rank_G = ranks["J"], ranks["G"]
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


@functools.lru_cache(maxsize=256)
def _grasp_units(k: int, nj: int | None, kinds) -> tuple:
    """Units of W (6 × 3k), and of J (3k × nj) and G (6 × nj) over joints of the given kinds."""
    W_units = np.array([["m"] * (3 * k)] * 3 + [["1"] * (3 * k)] * 3)
    if nj is None:
        return W_units, np.array([]), np.array([])
    revolute = [kinds is None or kinds[j] == "revolute" for j in range(nj)]
    ju = np.array([["m/rad" if r else "1" for r in revolute]] * (3 * k))
    gu = np.array([["rad" if r else "m" for r in revolute]] * 3 + [["rad/m" if r else "1" for r in revolute]] * 3)
    return W_units, ju, gu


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
        g.add("damping", p["C"], _pair_units(True, "C"), "C_i = (∂q/∂ε)ᵀ C_θ (∂q/∂ε)",
              labels=(POSE_LABELS, POSE_LABELS))
        if p["I"] is not None:
            g.add("inertia", p["I"], _pair_units(True, "I"), "link point masses moving with ε (eq. 37)",
                  labels=(POSE_LABELS, POSE_LABELS))


def _contact_names(model, k: int) -> list[str]:
    if model.contacts and len(model.contacts) == k:
        return [c.name for c in model.contacts]
    return [str(i + 1) for i in range(k)]


def _joint_kinds(model) -> tuple[str, ...] | None:
    if model.jacobian is None and model.contacts and all(c.finger is not None for c in model.contacts):
        return tuple(kd for c in model.contacts for kd in c.finger.kinds)
    return model.joint_kinds
