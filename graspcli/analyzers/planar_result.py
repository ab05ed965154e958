"""Result trees of the planar analyzers: one layout for sliding and rolling (README "Output").

Checks the planar spec suits the contact model (equilibrium, no tangential force under
sliding), runs the finger reductions and turns them into ``/sliding`` or ``/rolling`` groups
with units on every array; the numbers themselves come from :mod:`graspcli.analyzers.planar`
and :mod:`graspcli.analyzers.eigen`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from graspcli.analyzers import eigen
from graspcli.analyzers import planar as pl
from graspcli.analyzers import planar_stability as ps
from graspcli.figures import SweepFigures
from graspcli.spec.checks import Rejections
from graspcli.results import POSE_LABELS, POSE_UNITS, WRENCH_UNITS, Group, stiffness_units
from graspcli.verdict import Verdict

POSE2 = (POSE_LABELS, POSE_LABELS)
EIG_LABELS = ("λ1", "λ2", "λ3")
WRENCH_LABELS = (("f_x", "f_y", "m"),)

EIGVEC_UNITS = "1 (unit vectors over x m, y m, ζ rad)"
EIGVAL_UNITS = "mixed (N/m, N/rad, N·m/rad), as in the paper"


def joint_units(finger) -> tuple[np.ndarray, np.ndarray]:
    """Units of joint displacements and joint torques/forces for each joint."""
    q = np.array(["m" if j.kind == "prismatic" else "rad" for j in finger.joints])
    tau = np.array(["N" if j.kind == "prismatic" else "N·m" for j in finger.joints])
    return q, tau


def ratio_units(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """Units of ∂num/∂den as an array of strings (simplified where the units cancel)."""
    out = np.empty((len(num), len(den)), dtype=object)
    for i, a in enumerate(num):
        for k, b in enumerate(den):
            out[i, k] = "1" if a == b else f"{a}/{b}"
    return out.astype(str)


def add_eigen(group: Group, H: np.ndarray, rtol: float, units_h=None, units_lam: str = EIGVAL_UNITS,
              units_v: str = EIGVEC_UNITS) -> tuple[str, float]:
    """Add eigenvalues (descending), unit eigenvectors (columns) and the definiteness verdict."""
    lam, V = eigen.sorted_eigh(H)
    verdict, tol = eigen.definiteness_verdict(lam, rtol)
    group.add("stiffness", H, units_h if units_h is not None else stiffness_units(), labels=POSE2)
    group.add("eigenvalues", lam, units_lam, "descending", labels=(EIG_LABELS,))
    group.add("eigenvectors", V, units_v, "column k belongs to eigenvalue k", labels=(POSE_LABELS, EIG_LABELS))
    group.attrs.update(verdict=verdict, stable=verdict == "stable", eigen_tolerance=tol)
    return verdict, tol


def finger_group(parent: Group, finger, fi: pl.FingerInputs, red: pl.FingerReduction, contact: str,
                 parts: list[ps.Part]) -> Group:
    """``fingers/<name>``: wrench, stiffness, contact wrench, joint torque, kinematics, conditions.

    ``parts``: this finger's conditions as judged by :func:`planar_stability.grasp_stability`.
    """
    q_u, tau_u = joint_units(finger)
    g = parent.group(finger.name, f"finger {finger.name!r} ({fi.n_joints} joints)")
    joints = joint_labels(fi)
    g.attrs["joints"] = fi.n_joints
    g.add("wrench", red.G, WRENCH_UNITS, "G_i: gradient of this finger's energy over ε, object frame (eq. 39/53)",
          labels=(POSE_LABELS,))
    g.add("stiffness", red.H, stiffness_units(), "H_i (eq. 40/54)", labels=POSE2)
    g.add("contact_wrench", fi.w, WRENCH_UNITS, "w = (f_x, f_y, n) in Σ_Lf; f_x < 0 pushes (eq. 30)",
          labels=(("f_x", "f_y", "n"),))
    g.add("joint_torque", np.einsum("...ji,...j->...i", fi.J, fi.w), tau_u, "τ = Jᵀ w (eq. 36)", labels=(joints,))
    g.add("jacobian", fi.J, _jacobian_units(q_u), "J in Σ_Lf (eq. 23)", labels=(("v_x", "v_y", "ω"), joints))
    g.add("Q", red.Q, "∂t/∂ε: m/m, m/rad (contact), joint units per ε unit",
          "Q_i = [∂αᵀ/∂ε, ∂βᵀ/∂ε] (eq. 37/51)")
    if "E_q" in red.info:
        g.add("E_q", red.info["E_q"], "1", "redundant-joint basis (eq. 21): unit rows of I − Jᵀ(JJᵀ)⁻¹J")
        g.add("C", red.info["C"], "inverse Jacobian units", "C = Jᵀ(JJᵀ)⁻¹ (eq. 27)")
        g.add("D", red.info["D"], "1", "D = E_qᵀ(E_q E_qᵀ)⁻¹ (eq. 27)")
    cond = g.group("conditions", "stability of the contact position and the redundant joints "
                   + ("(eq. 34)" if contact == "sliding" else "(eq. 46)"))
    verdicts = []
    for part in parts:
        name = part.label.rsplit(".", 1)[1]
        verdict = str(part.verdict[()])
        verdicts.append(verdict)
        desc = {"U_aa": "U_αα: must be positive definite (eq. 34a / 46a)",
                "schur": "U_ββ − U_βα U_αα⁻¹ U_αβ: must be positive definite (eq. 34b / 46b); depends on E_q",
                "U_tt": "internal stiffness over the freedom left to a finger with < 3 joints"}[name]
        cond.add(name, part.matrix, part.units, desc)
        cond.add(f"{name}_eigenvalues", part.eigenvalues, part.units, "descending")
        cond.attrs[f"{name}_verdict"] = verdict
        g.attrs[f"min_eig_{name}"] = float(part.eigenvalues[..., -1])
    overall = "stable" if all(v == "stable" for v in verdicts) else (
        "unstable" if any(v == "unstable" for v in verdicts) else "not guaranteed")
    cond.attrs["verdict"] = overall
    g.attrs["conditions_verdict"] = overall
    return g


def _jacobian_units(q_u: np.ndarray) -> np.ndarray:
    rows = []
    for r in ("m", "m", "rad"):
        rows.append([("1" if r == q else f"{r}/{q}") for q in q_u])
    return np.array(rows)


def joint_labels(fi) -> tuple[str, ...]:
    return tuple(f"q{j + 1}" for j in range(fi.n_joints))


def effect_units(finger, n: int) -> np.ndarray:
    """Units of b_s,j = ∂q_j/∂ε, one row per joint."""
    q_u, _ = joint_units(finger)
    return ratio_units(q_u, POSE_UNITS)


@dataclass
class PlanarSetup:
    """What both planar analyzers (and the modal analyzer's planar source) start from."""

    inputs: list[pl.FingerInputs]
    reds: list[pl.FingerReduction]
    G_o: np.ndarray  # (..., 3) object weight's wrench (N, N, N·m)
    H_o: np.ndarray  # (..., 3, 3) object weight's stiffness (Appendix B.1)
    G: np.ndarray  # (..., 3) grasp wrench G = G_o + Σ G_i (eq. 56a)
    H: np.ndarray  # (..., 3, 3) grasp stiffness H = H_o + Σ H_i (eq. 56b)
    balanced: bool


def planar_setup(spec, options: dict, contact: str, unbalanced_option: str | None = None) -> PlanarSetup:
    """Finger inputs, reductions, the grasp wrench and stiffness; checks the spec suits ``contact``.

    Raises SpecError when :func:`contact_model_checks` fail (before the reduction) or
    :func:`equilibrium_check` fails (after it, so that a numerical breakdown is reported first);
    ``unbalanced_option`` is the spec field that allows an unbalanced grasp, named in the message
    (default ``analyses.<contact>.allow_unbalanced``). The stack of one of :func:`setup_stack`.
    """
    setup, failures = setup_stack([spec], options, contact, unbalanced_option)
    if failures[0] is not None:
        raise failures[0]
    return take_setup(setup, 0)


def stack_key(spec) -> tuple:
    """What fixes the shapes of a planar grasp's arrays, the layout of its result and the field
    paths of its checks: each finger's name, contact path and joint kinds (specs with equal keys
    are analyzed as one stack)."""
    return (spec.planar.path,) + tuple((f.name, f.contact.path, tuple(j.kind for j in f.joints))
                                       for f in spec.planar.fingers)


def setup_stack(specs, options: dict, contact: str,
                unbalanced_option: str | None = None) -> tuple[PlanarSetup | None, list | None]:
    """:class:`PlanarSetup` of P specs of one :func:`stack_key` as one stack (leading axis P),
    and each spec's failure (a SpecError or NumericalError as :func:`planar_setup` raises it
    for that spec; None where it has none).

    The checks are the single spec's, in its order: the contact model before the reduction, the
    equilibrium after it. Where a reduction breaks down (singular J or U_tt) the stack has no
    common setup: (None, [the error]) for one spec, (None, None) for several — analyze those
    spec by spec, so every spec keeps its own outcome.
    """
    from graspcli.errors import NumericalError, SpecError

    first = specs[0]
    inputs, weight = stack_inputs(specs)
    rej = Rejections(len(specs))
    try:
        setup = judge_stack(first, inputs, weight, options, contact, rej, unbalanced_option)
    except NumericalError as exc:
        if len(specs) > 1:
            return None, None
        found = rej.first()  # the contact model's complaint comes before the breakdown
        return None, [exc if found is None else SpecError(found[1], file=first.source, path=found[0])]
    failures = [None] * len(specs)
    for i in np.flatnonzero(~rej.valid):
        failures[i] = SpecError(str(rej.messages[i]), file=specs[i].source, path=str(rej.paths[i]))
    return setup, failures


def stack_inputs(specs) -> tuple[list[pl.FingerInputs], tuple]:
    """Each finger's stacked inputs and the object's weight terms (mass kg, pose, gravity m/s²,
    centre of mass m) of the planar grasps of ``specs``: specs of one :func:`stack_key`, one point
    each (a batch, leading axis P), or one stacked spec (a sweep,
    :func:`graspcli.spec.stack.build_stack`: leading axis P on what is swept, 1 elsewhere)."""
    gravity = pl.stack_leaf([s.gravity for s in specs], np.shape(specs[0].gravity)[-1:])
    inputs = [pl.finger_inputs_stack([s.planar.fingers[i] for s in specs], gravity)
              for i in range(len(specs[0].planar.fingers))]
    mass = pl.stack_leaf([s.object.mass for s in specs])
    pose = np.stack([s.planar.object_pose for s in specs])
    com = pl.stack_leaf([np.zeros(2) if s.planar.object_com is None else s.planar.object_com for s in specs], (2,))
    return inputs, (mass, pose, gravity, com)


def judge_stack(spec, inputs: list[pl.FingerInputs], weight: tuple, options: dict, contact: str,
                rej: Rejections, unbalanced_option: str | None = None, strict: bool = True) -> PlanarSetup:
    """The grasp's checks and numbers on a stack of P points — specs of a batch or points of a
    sweep alike: the contact model (no tangential force under sliding), the finger reductions
    (eqs. 37–41 / 51–54), G_o and G (eq. 56a), the equilibrium, H_o and H (eq. 56b).

    ``spec``: one spec of the stack (field paths, finger names); ``inputs``: each finger's
    stacked inputs; ``weight``: (mass kg, object pose, gravity m/s², centre of mass m), each
    stacked or shared; failures are recorded in ``rej`` (first one per point). ``strict``: a
    singular reduction raises NumericalError (analyze); else it is NaN at those points only
    (sweeps), where the equilibrium is not judged.
    """
    mass, pose, gravity, com = weight
    contact_model_checks(rej, spec, inputs, contact)
    reds = [pl.reduce_finger(fi, contact, strict=strict) for fi in inputs]
    H_o = pl.object_stiffness(mass, pose, gravity, com)
    H = pl.grasp_stiffness(H_o, reds)
    P = len(rej.messages)
    H = np.broadcast_to(H, (P, 3, 3))
    G_o = pl.object_wrench(mass, pose, gravity, com)
    G = np.broadcast_to(pl.grasp_wrench(inputs, G_o), (P, 3))
    singular = ~np.all(np.isfinite(H), axis=(-1, -2))
    balanced = equilibrium_check(rej, spec, inputs, G, options, contact, unbalanced_option,
                                 skip=rej.valid & singular if np.any(singular) else None)
    return PlanarSetup(inputs=inputs, reds=reds, G_o=np.broadcast_to(G_o, (P, 3)), H_o=np.broadcast_to(H_o, (P, 3, 3)),
                       G=G, H=H, balanced=balanced)


def take_setup(setup: PlanarSetup, p: int) -> PlanarSetup:
    """Grasp ``p`` of a stacked setup (stack shape ``()``), as a single spec's setup has it."""
    return PlanarSetup(inputs=[take_inputs(fi, p) for fi in setup.inputs], reds=[take_reduction(r, p) for r in setup.reds],
                       G_o=setup.G_o[p], H_o=setup.H_o[p], G=setup.G[p], H=setup.H[p], balanced=bool(setup.balanced[p]))


def take_inputs(fi: pl.FingerInputs, p: int) -> pl.FingerInputs:
    return dataclasses.replace(fi, **{name: getattr(fi, name)[p] for name in pl.STACKED_INPUTS})


def take_reduction(red: pl.FingerReduction, p: int) -> pl.FingerReduction:
    """Grasp ``p`` of a stacked reduction; ``dx_de`` comes along when it was computed on the stack."""
    out = dataclasses.replace(red, T=red.T[p], U=red.U[p], Q=red.Q[p], H=red.H[p], G=red.G[p],
                              info={k: v[p] for k, v in red.info.items()})
    if "dx_de" in red.__dict__:
        out.__dict__["dx_de"] = red.__dict__["dx_de"][p]
    return out


def contact_model_checks(rej: Rejections, spec, inputs: list[pl.FingerInputs], contact: str) -> None:
    """No tangential force under sliding contact (eq. 35 has none), on a stack of len(rej) points."""
    if contact != "sliding":
        return
    n = len(rej.messages)
    for f, fi in zip(spec.planar.fingers, inputs):
        rej.check(np.broadcast_to(fi.w[..., 1], (n,)) == 0.0, f"{f.contact.path}.tangential_force",
                  "frictionless sliding contact carries no tangential force (eq. 35); set it to 0 or "
                  "use rolling contact")


def equilibrium_check(rej: Rejections, spec, inputs: list[pl.FingerInputs], G: np.ndarray, options: dict,
                      contact: str, unbalanced_option: str | None = None, skip=None) -> np.ndarray:
    """Wrench equilibrium within ``equilibrium_rtol`` of the largest contact force (unless
    ``allow_unbalanced``), on a stack: ``G`` (P, 3) N, N, N·m. ``skip``: points not to judge
    (already failed). Returns whether each point is balanced."""
    unbalanced_option = unbalanced_option or f"analyses.{contact}.allow_unbalanced"
    rtol = options.get("equilibrium_rtol", 1e-6)
    balanced = np.broadcast_to(pl.balanced(G, inputs, rtol), (G.shape[0],))
    if not options.get("allow_unbalanced", False):
        rej.check(balanced if skip is None else balanced | skip, f"{spec.planar.path}.fingers",
                  lambda i: f"the grasp is not in wrench equilibrium: G = ({G[i, 0]:.4g} N, {G[i, 1]:.4g} N, "
                            f"{G[i, 2]:.4g} N·m) (tolerance {rtol:g} of the largest contact force); adjust the "
                            f"forces or set {unbalanced_option}: true")
    return balanced


def analyze_stack(specs, options: dict, contact: str, finish) -> list[Group | Exception]:
    """``/sliding`` or ``/rolling`` of P specs of one :func:`stack_key`, each spec's group or its
    failure: the setup and the stability verdict (eqs. 34/46, 56) on the stack, each spec's
    tree from its slice. ``finish(roots, specs, setup)`` adds the analyzer's own arrays from the
    stacked setup (``roots[p]`` None where spec p failed)."""
    setup, failures = setup_stack(specs, options, contact)
    if setup is None and failures is None:  # a breakdown somewhere: each spec on its own
        return [out for spec in specs for out in analyze_stack([spec], options, contact, finish)]
    if setup is None:
        return failures
    gs = ps.grasp_stability(setup.H, specs[0].planar.fingers, setup.reds, options.get("eigen_rtol", 1e-9))
    roots = [None if failures[p] is not None else
             grasp_result(spec, options, contact, take_setup(setup, p), take_stability(gs, p))
             for p, spec in enumerate(specs)]
    finish(roots, specs, setup)
    return [failures[p] if roots[p] is None else roots[p] for p in range(len(specs))]


def take_stability(gs: ps.GraspStability, p: int) -> ps.GraspStability:
    """Grasp ``p`` of a stacked verdict, with the 0-d arrays a single grasp's verdict has."""
    parts = [ps.Part(label=q.label, matrix=q.matrix[p], units=q.units, eigenvalues=q.eigenvalues[p],
                     verdict=q.verdict[p, ...], tolerance=q.tolerance[p, ...]) for q in gs.parts]
    return ps.GraspStability(verdict=gs.verdict[p, ...], stable=gs.stable[p, ...], margin=gs.margin[p, ...],
                             deciding=gs.deciding[p, ...], parts=parts)


def grasp_result(spec, options: dict, contact: str, setup: PlanarSetup,
                 gs: ps.GraspStability | None = None) -> Group:
    """The grasp-level part of ``/sliding`` or ``/rolling``: G, H, eigen-results, fingers, verdict
    (``gs``: the grasp's stability verdict when already judged on a stack)."""
    rtol = options.get("eigen_rtol", 1e-9)
    root = Group(description=("frictionless sliding contact (paper Sec. 3)" if contact == "sliding"
                              else "pure rolling contact (paper Sec. 4)"))
    root.attrs.update(contact=contact, units_displacement="x m, y m, ζ rad (object frame)")
    grasp = root.group("grasp", "the whole grasp (Sec. 5)")
    grasp.add("wrench", setup.G, WRENCH_UNITS, "G = G_o + Σ G_i (eq. 56a); zero in equilibrium", labels=(POSE_LABELS,))
    grasp.add("object_wrench", setup.G_o, WRENCH_UNITS, "G_o: weight of the object at its centre of mass (eq. 4)",
              labels=(POSE_LABELS,))
    if np.any(setup.H_o):
        grasp.add("object_stiffness", setup.H_o, stiffness_units(),
                  "H_o: the weight's moment changing with ζ, m g_oᵀ c (Appendix B.1)", labels=POSE2)
    add_eigen(grasp, setup.H, rtol)
    grasp.attrs["equilibrium"] = setup.balanced
    if "weights" in options:
        wg = grasp.group("weighted", "H_M = Mᵀ H M for ε = M ε' (eq. 69)")
        wg.add("M", np.diag(options["weights"]), "m, m, rad per unit of ε'")
        add_eigen(wg, pl.weighted_stiffness(setup.H, options["weights"]), rtol,
                  units_h="J per (unit of ε')²", units_lam="J per (unit of ε')²",
                  units_v="1 (unit vectors over ε' = M⁻¹ ε)")
    gs = gs if gs is not None else ps.grasp_stability(setup.H, spec.planar.fingers, setup.reds, rtol)
    root.attrs.update(equilibrium=setup.balanced, stiffness_verdict=grasp.attrs["verdict"],
                      stiffness_margin=float(gs.parts[0].eigenvalues[-1]),
                      eigen_tolerance=grasp.attrs["eigen_tolerance"], deciding=str(gs.deciding[()]))
    root.attrs.update(
        summary="grasp/wrench, grasp/stiffness, grasp/eigenvalues, grasp/eigenvectors"
                + (", grasp/weighted/eigenvalues" if "weights" in options else ""),
        summary_attrs="equilibrium, stiffness_verdict, eigen_tolerance",  # fingers: their table
        summary_tables="fingers")
    fingers = root.group("fingers", "per finger")
    for finger, fi, red in zip(spec.planar.fingers, setup.inputs, setup.reds):
        own = [p for p in gs.parts if p.label.rsplit(".", 1)[0] == finger.name and p.label != "H"]
        finger_group(fingers, finger, fi, red, contact, own)
    bad = [f.name for f in spec.planar.fingers if fingers[f.name].attrs["conditions_verdict"] != "stable"]
    root.attrs["fingers_conditions_verdict"] = "stable" if not bad else "violated by " + ", ".join(bad)
    Verdict(verdict=str(gs.verdict[()]), stable=bool(gs.stable[()]), margin=float(gs.margin[()]),
            margin_name=ps.MARGIN_NAME, margin_units=ps.MARGIN_UNITS,
            reason=ps.reason(gs, grasp["eigenvectors"].data, contact, rtol)).write(root)
    return root


def judge_stacked_spec(stack, options: dict, contact: str, unbalanced_option: str | None = None) -> PlanarSetup:
    """:func:`judge_stack` at the P points of a sweep's stacked spec
    (:func:`graspcli.spec.stack.build_stack`), its checks recorded in ``stack.rejections`` after
    the builder's."""
    inputs, weight = stack_inputs([stack.spec])
    # the reductions take their stack shape from J and κ: κ_o with the sweep's shape gives every
    # finger's reduction the P points, whichever leaves are swept
    inputs = [dataclasses.replace(fi, kappa_o=np.broadcast_to(fi.kappa_o, (stack.size,))) for fi in inputs]
    return judge_stack(stack.spec, inputs, weight, options, contact, stack.rejections, unbalanced_option, strict=False)


def stack_figures(stack, options: dict, contact: str) -> SweepFigures:
    """The sweep of the sliding or rolling analyzer at the P points of a stacked spec
    (:func:`graspcli.spec.stack.build_stack`; every leaf of the planar model may be swept, its
    frames are built point by point): verdict, stability, margin (eqs. 34/46, 56), deciding
    condition and the eigenvalues of H (N/m, N/rad, N·m/rad) at every point.

    The checks are the ones a single spec meets, in its order: the section builder's (already in
    ``stack.rejections``), the contact model, the reduction (a singular U_tt is "failed"), the
    equilibrium — :func:`judge_stack`, the stacked core ``analyze`` runs too.
    """
    spec, n, rej = stack.spec, stack.size, stack.rejections
    setup = judge_stacked_spec(stack, options, contact)
    H, reds = setup.H, setup.reds
    singular = ~np.all(np.isfinite(H), axis=(-1, -2))
    valid = rej.valid
    for f, red in zip(spec.planar.fingers, reds):  # the first singular finger names the failure, as analyze does
        rej.check(~(valid & ~np.all(np.isfinite(red.H), axis=(-1, -2))), "",
                  f"finger {f.name!r}: the internal {contact} stiffness U_tt (eq. 33b / 45b) is singular")
    messages = rej.text()
    ok = valid & ~singular
    lam = np.full((n, 3), np.nan)
    margin = np.full(n, np.nan)
    deciding = np.full(n, "", dtype="U32")
    verdict = np.where(valid, "failed", "invalid").astype("U14")
    if np.any(ok):
        lam[ok] = eigen.sorted_eigh(H[ok])[0]
        every = bool(ok.all())  # then the reductions are used as they are, not copied
        gs = ps.grasp_stability(H[ok], spec.planar.fingers, [r if every else _take(r, ok) for r in reds],
                                options.get("eigen_rtol", 1e-9), lam_H=lam[ok])
        verdict[ok], margin[ok], deciding[ok] = gs.verdict, gs.margin, gs.deciding
    return SweepFigures(verdict=verdict, stable=verdict == "stable", margin=margin,
                        eigenvalues=lam, margin_name=ps.MARGIN_NAME, margin_units=ps.MARGIN_UNITS,
                        eigen_units="mixed (N/m, N/rad, N·m/rad)", messages=messages, deciding=deciding)


def _take(red: pl.FingerReduction, mask: np.ndarray) -> pl.FingerReduction:
    """The reduction at the masked points (what the stability conditions read: U, n_alpha, info)."""
    return dataclasses.replace(red, U=red.U[mask])
