"""The ``closure`` analyzer: force closure, frictionless form closure and the Ferrari–Canny
grasp quality of a set of contacts, and the spec's contact forces against their cones.

First-order stability beside the stiffness analyzers' second-order one: can the contacts,
with friction μ, resist any disturbance wrench, and by how much (docs/closure.md). Contacts
come from the ``contacts`` section, or from the fingers of a ``planar`` grasp (Σ_Lo: position,
inward normal −x; the spec's normal and tangential forces), or from the two contacts of a
``contact_dynamics`` grasp (inward normal −z_i; the given forces). Kernels in
:mod:`graspcli.analyzers.wrench_space`; ``analyze_stack`` analyzes a stack of specs at once (the
linear programs of all of them in a few stacked LPs), ``analyze`` is its stack of one; ``sweep``
(end of the module) is the vectorized hook of ``graspcli sweep`` for planar contact sets.

Verdict and margin: margin = ε_L1 signed (:func:`wrench_space.hull_quality`): > 0 exactly in
force closure, the radius of the largest wrench ball about the origin inside the hull of the
primitive wrenches (per unit total normal force, moments divided by L); 0 when the wrenches
span less than the whole wrench space; < 0 when the origin lies outside their hull.
"""

from __future__ import annotations

import math

import numpy as np

from graspcli.analyzers import stack_of_one, stacked_sweep
from graspcli.analyzers import wrench_space as ws
from graspcli.errors import NumericalError, SpecError
from graspcli.figures import SweepFigures
from graspcli.results import Group
from graspcli.spec.closure import (DEFAULT_OPTIONS, KEY, SOURCES, ClosureContact, ContactSet, friction_of)
from graspcli.spec.checks import NotStackable
from graspcli.spec.leaves import full, number, stack_last
from graspcli.spec.load import join_path

NAME = "closure"
SECTION = KEY
#: The sections it reads contacts from, in order of preference; any one makes it available.
SECTIONS = SOURCES

MARGIN_NAME = "ε_L1 (Ferrari–Canny, signed)"
MARGIN_UNITS = "1 (per unit normal force; moments / L)"
PLANAR_LABELS = ("f_x", "f_y", "τ/L")
SPATIAL_LABELS = ("f_x", "f_y", "f_z", "τ_x/L", "τ_y/L", "τ_z/L")


# --- contacts from the spec's sections -------------------------------------------------------


def contact_set(spec, options: dict) -> ContactSet:
    """The contacts to analyse: from ``options['source']`` or the first section in :data:`SOURCES`
    the spec has, with the options' friction for sections that carry none."""
    source = options.get("source") or next((s for s in SOURCES if s in spec.sections), None)
    opath = join_path("analyses", NAME)
    if source is None or source not in spec.sections:
        raise SpecError(f"the closure analyzer needs contacts: a {' or '.join(repr(s) for s in SOURCES)} section"
                        + (f" (source: {source})" if source else ""), path=join_path(opath, "source") if source
                        else None)
    model = spec.sections[source]
    if source == KEY:
        return model
    if source == "planar":
        contacts = [_planar_contact(f) for f in model.fingers]
        center, d = np.zeros(2), 2
    else:  # contact_dynamics
        contacts = [_dynamics_contact(c) for c in model.contacts]
        center, d = np.asarray(model.center_of_mass, float), 3
    per = options.get("per_contact") or {}
    names = [c.name for c in contacts]
    for name in per:
        if name not in names:
            raise SpecError(f"no contact named {name!r} in the {source} section (contacts: {', '.join(names)})",
                            path=join_path(join_path(opath, "per_contact"), name))
    out, mu_paths = [], []
    for c in contacts:
        entry = per.get(c.name, {})
        cmodel = entry.get("model", options.get("model", "point"))
        if cmodel == "soft" and d == 2:
            where = join_path(join_path(join_path(opath, "per_contact"), c.name), "model") if "model" in entry \
                else join_path(opath, "model")
            raise SpecError("a soft contact's torsional moment acts about the normal, which lies in the plane: "
                            "expected model point or frictionless for planar contacts", path=where)
        mu, gamma = friction_of(cmodel, number(np.asarray(entry.get("mu", options.get("mu", 0.0)), float)),
                                number(np.asarray(entry.get("gamma", options.get("gamma", 0.0)), float)))
        mu_paths.append(join_path(join_path(join_path(opath, "per_contact"), c.name), "mu") if "mu" in entry
                        else join_path(opath, "mu"))
        out.append(ClosureContact(name=c.name, position=c.position, normal=c.normal, model=cmodel, mu=mu,
                                  gamma=gamma, force=c.force, path=c.path))
    return ContactSet(contacts=tuple(out), dimension=d, center=center, source=source, path=source,
                      mu_paths=tuple(mu_paths))


def _planar_contact(finger) -> ClosureContact:
    """A planar finger's contact: Σ_Lo's origin, inward normal −x_Lo, and the finger's force on the
    object −(f_x, f_y) of w in Σ_Lf = (normal force, −tangential force) in Σ_Lf, turned to the object frame."""
    c = finger.contact
    frame = np.asarray(c.object_frame, float)
    force_lf = stack_last([c.normal_force, -c.tangential_force])  # (2,), (P, 2) in a stacked build
    force = (np.asarray(c.fingertip_frame, float)[:2, :2] @ force_lf[..., None])[..., 0]
    return ClosureContact(name=finger.name, position=frame[:2, 2].copy(), normal=-frame[:2, 0],
                          model="point", mu=0.0, force=force, path=c.path)


def _dynamics_contact(c) -> ClosureContact:
    """A contact-dynamics contact: its position, inward normal −z_i and the given force (in C_i) in the object frame."""
    frame = np.asarray(c.frame, float)
    return ClosureContact(name=c.name, position=np.asarray(c.position, float), normal=-frame[:, 2],
                          model="point", mu=0.0, force=(frame @ np.asarray(c.force, float)[..., None])[..., 0],
                          path=c.path)  # the force (3,), or (P, 3) in a stacked build


# --- verdict ---------------------------------------------------------------------------------


def closure_verdicts(margin, closure_lp=None, rtol: float = 1e-9, flat=False) -> np.ndarray:
    """Per grasp: "stable: in force closure" (ε_L1 > rtol, and the LP agrees where given),
    "unstable: not in force closure" (ε_L1 < −rtol, or a flat hull — the wrenches span less than
    R^D, ε_L1 0 by convention —, and the LP agrees), "marginal: on the boundary of force closure"
    otherwise (the origin within rtol of a facet of a solid hull, whatever the sign round-off
    gives ε_L1 there). ``margin`` (...) signed ε_L1; ``flat`` (...) bool.

    >>> closure_verdicts([0.2, -0.2, 0.0, 0.0], flat=[False, False, False, True]).tolist()
    ['stable: in force closure', 'unstable: not in force closure', 'marginal: on the boundary of force closure', \
'unstable: not in force closure']
    """
    m = np.asarray(margin, float)
    stable, unstable = m > rtol, (m < -rtol) | np.asarray(flat, bool)
    if closure_lp is not None:
        lp = np.asarray(closure_lp, bool)
        stable, unstable = stable & lp, unstable & ~lp
    return np.where(stable, "stable: in force closure",
                    np.where(unstable, "unstable: not in force closure", "marginal: on the boundary of force closure"))


#: Why the default torque length L cannot be used (at the path ``analyses.closure``).
NO_TORQUE_LENGTH = ("every contact is at the centre of mass, so the default torque length (the largest distance "
                    "from it to a contact) is 0: set analyses.closure.torque_length (m, > 0)")


def _torque_length(cs: ContactSet, options: dict) -> tuple[float, str]:
    if options.get("torque_length") is not None:
        return float(options["torque_length"]), join_path(join_path("analyses", NAME), "torque_length")
    L = float(ws.default_torque_length(cs.positions, cs.center))
    if not L > 0:
        raise SpecError(NO_TORQUE_LENGTH, path=join_path("analyses", NAME))
    return L, "default: the largest distance from the centre of mass to a contact"


# --- the analyzer ------------------------------------------------------------------------------


def stack_key(spec) -> tuple:
    """The structure of ``spec``'s contact sets: per section the closure analyzer can read, its
    contact count and dimension (with the options, which pick the section and the cone edges,
    these fix the shapes of the wrench arrays, up to soft contacts' two extra wrenches)."""
    key = []
    for source in SOURCES:
        model = spec.sections.get(source)
        if model is None:
            continue
        if source == KEY:
            key.append((source, len(model.contacts), model.dimension))
        else:
            key.append((source, len(model.fingers if source == "planar" else model.contacts)))
    return tuple(key)


def analyze(spec, options: dict) -> Group:
    """Force closure (LP), ε_L1, ε_L∞, hull volume, form closure and the cone check of the spec's
    forces: :func:`analyze_stack` of the one spec."""
    return stack_of_one(analyze_stack, spec, options)


def analyze_stack(specs, options: dict) -> list[Group | Exception]:
    """:func:`analyze` of every spec, or the exception it raises for that spec (SpecError,
    NumericalError), computed for the stack at once: the primitive and normal wrenches (eq. A33)
    of the specs with as many contacts, the linear programs of the whole stack — each spec's
    force-closure LP on its primitive wrenches and form-closure LP on its normal wrenches —
    together (:func:`wrench_space.positive_span_many`), the hulls' flatness test per shape (Qhull
    stays per spec)."""
    opts = {**DEFAULT_OPTIONS, **options}
    rtol = float(opts["closure_rtol"])
    out: list[Group | Exception | None] = [None] * len(specs)
    ready = []
    for i, spec in enumerate(specs):
        try:
            ready.append((i, _contacts(spec, opts)))
        except Exception as exc:  # this spec's own error, as analyze raises it
            out[i] = exc
    with np.errstate(all="ignore"):
        for members in _by(ready, lambda w: (len(w["cs"].contacts), w["cs"].dimension, bool(np.any(w["cs"].gamma)))):
            _stack_wrenches([w for _, w in members], int(opts["edges"]))
        for i, w in ready:
            if not np.all(np.isfinite(w["W"])):
                out[i] = NumericalError("closure: the primitive wrenches are not finite (are the spec's magnitudes "
                                        "sensible?)")
        ready = [(i, w) for i, w in ready if out[i] is None]
        spans = _positive_spans([w["flat"] for _, w in ready] + [w["N"] for _, w in ready], rtol)
        for members in _by(ready, lambda w: w["flat"].shape):
            try:
                hulls = ws.hull_quality(np.stack([w["flat"] for _, w in members]), rtol)
            except Exception:  # left to each spec's own hull, which raises for the spec that fails
                continue
            for row, (_, w) in enumerate(members):
                w["hull"] = tuple(v[row] for v in hulls)
    for (i, w), span, form_span in zip(ready, spans[:len(ready)], spans[len(ready):]):
        try:
            out[i] = _group(w, span, form_span, opts)
        except Exception as exc:
            out[i] = exc
    return out


def _by(items, key) -> list[list]:
    """``items`` [(index, wrenches dict)] grouped by ``key`` of the dict, in order of first appearance."""
    groups: dict = {}
    for item in items:
        groups.setdefault(key(item[1]), []).append(item)
    return list(groups.values())


def _positive_spans(arrays, rtol: float) -> list[tuple]:
    """:func:`wrench_space.positive_span` (closure, t*·K, rank as numpy scalars) of each (K, D)
    array, all in one :func:`wrench_space.positive_span_many` call (arrays of one shape stacked)."""
    shapes: dict[tuple, list[int]] = {}
    for j, a in enumerate(arrays):
        shapes.setdefault(a.shape, []).append(j)
    members = list(shapes.values())
    solved = ws.positive_span_many([np.stack([arrays[j] for j in js]) for js in members], rtol) if members else []
    out: list[tuple | None] = [None] * len(arrays)
    for js, (closure, t_star, rank) in zip(members, solved):
        for row, j in enumerate(js):
            out[j] = (closure[row], t_star[row], rank[row])
    return out


def _contacts(spec, opts: dict) -> dict:
    """A spec's contact set and torque length (m, and where it comes from)."""
    cs = contact_set(spec, opts)
    L, L_source = _torque_length(cs, opts)
    return {"cs": cs, "L": L, "L_source": L_source}


def _stack_wrenches(ws_: list[dict], edges: int) -> None:
    """The primitive wrenches W (n, E, D) of each contact set (all with n contacts in one
    dimension, all soft or none), W flattened (n·E, D), and the normal wrenches N (n, D) of
    eq. (A33) — computed for the stack at once, entry by entry as for one set."""
    sets = [w["cs"] for w in ws_]
    pos, nrm = np.stack([cs.positions for cs in sets]), np.stack([cs.normals for cs in sets])
    center, L = np.stack([cs.center for cs in sets]), np.array([w["L"] for w in ws_], float)
    W = ws.primitive_wrenches(pos, nrm, np.stack([cs.mu for cs in sets]), center, L, edges,
                              np.stack([cs.gamma for cs in sets]))
    N = ws.contact_wrenches(pos, nrm[:, :, None, :], center, L)[:, :, 0]  # (P, n, D): eq. (A33)
    for w, Wi, Ni in zip(ws_, W, N):
        w.update(W=Wi, flat=Wi.reshape(-1, Wi.shape[-1]), N=Ni)


def _group(w: dict, span: tuple, form_span: tuple, opts: dict) -> Group:
    """The closure group of one spec from its wrenches (:func:`_stack_wrenches`), the results of
    its two linear programs (closure, t*·K, rank) and its hull (ε_L1, worst direction, volume;
    computed here where the stack's hulls were not): verdict and the tree."""
    cs, L, L_source, W, flat, N = (w[k] for k in ("cs", "L", "L_source", "W", "flat", "N"))
    rtol, edges = float(opts["closure_rtol"]), int(opts["edges"])
    d = cs.dimension
    D = 3 if d == 2 else 6
    labels = PLANAR_LABELS if d == 2 else SPATIAL_LABELS
    n = len(cs.contacts)
    closure_lp, t_star, rank = span
    form, form_t, form_rank = form_span
    with np.errstate(all="ignore"):
        E = W.shape[-2]
        eps, direction, volume = w["hull"] if "hull" in w else ws.hull_quality(flat, rtol)
        eps, volume = float(eps), float(volume)
        linf_points, linf_cap = ws.minkowski_size(n, E), opts["linf_max_points"] or ws.LINF_MAX_POINTS[d]
        linf_done = linf_points <= int(linf_cap) and eps > rtol
        eps_inf = float(ws.hull_quality(ws.minkowski_points(W), rtol)[0]) if linf_done else math.nan
        if not linf_done and eps <= rtol:
            eps_inf = 0.0  # not in closure: the origin is on the L∞ set's boundary
    verdict = str(closure_verdicts(eps, closure_lp, rtol, flat=not np.all(np.isfinite(direction)))[()])
    stable = verdict.startswith("stable")
    fc = 1.0 if d == 2 else math.cos(math.pi / edges)

    g = Group(description="force closure and Ferrari–Canny grasp quality of the contacts (docs/closure.md)")
    g.attrs.update({
        "verdict": verdict, "stable": stable, "margin": eps, "margin_name": MARGIN_NAME, "margin_units": MARGIN_UNITS,
        "reason": _reason(verdict, eps, rank, D, closure_lp, cs, eps > rtol),
        "force_closure": bool(closure_lp), "form_closure": bool(form), "source": cs.source,
        "dimension": "planar" if d == 2 else "spatial", "contact_count": n,
        "cone_edges": 2 if d == 2 else edges,
        "cone_linearisation": "exact (two edges per planar cone)" if d == 2 else
        f"inscribed {edges}-edge pyramid: contains the cone of μ·cos(π/{edges}) = {fc:.6g} μ",
        "mu_effective_factor": fc,
        "torque_length": L, "torque_length_units": "m", "torque_length_source": L_source,
        "epsilon_l1": eps, "epsilon_linf": eps_inf,
        "epsilon_linf_note": "computed" if linf_done else (
            "0: not in force closure" if eps <= rtol else
            f"not computed: the Minkowski sum has {linf_points} points, more than linf_max_points = "
            f"{int(linf_cap)}"),
        "volume": volume, "volume_units": f"1 (per unit normal force, moments / L; {D}-D)",
        "wrench_rank": int(rank), "lp_min_weight": float(t_star) if np.isfinite(t_star) else math.nan,
        "closure_rtol": rtol,
        "summary": "quality/worst_direction, contacts/mu" + (", forces/ratio, forces/friction_margin"
                                                              if _has_forces(cs) else ""),
        "summary_attrs": "reason, epsilon_l1, epsilon_linf, form_closure, volume, torque_length, cone_linearisation"
                         + (", forces_verdict" if _has_forces(cs) else ""),
    })
    names = cs.names
    xyz = ("x", "y") if d == 2 else ("x", "y", "z")
    c = g.group("contacts", f"the {n} contacts (from the {cs.source} section), object frame")
    c.add("position", cs.positions, "m", "contact points in the object frame", labels=(names, xyz))
    c.add("normal", cs.normals, "1", "inward unit normals", labels=(names, xyz))
    c.add("mu", cs.mu, "1", "Coulomb friction coefficient (0: frictionless)", labels=(names,))
    c.add("gamma", cs.gamma, "m", "torsional friction coefficient (soft contacts; 0 otherwise)", labels=(names,))
    c.add("model", np.array([ct.model for ct in cs.contacts]), "", "contact model", labels=(names,))
    c.add("center", cs.center, "m", "centre of mass: the reference point of the moments", labels=(xyz,))
    g.group("wrenches", "primitive wrenches: cone edges per unit normal force, moments divided by L").add(
        "primitive", W, "1", "per contact, its cone's edge wrenches (contact, edge, component)",
        labels=(names, None, labels))
    q = g.group("quality", "Ferrari–Canny ε_L1: distance from the origin to the hull of the primitive wrenches")
    q.add("worst_direction", direction, "1", "outward unit normal u of the nearest hull facet: the contacts "
          "reach only ε_L1 along u, a disturbance along −u is the hardest to resist (out of closure: the facet "
          "plane the origin lies farthest beyond; NaN for a flat hull)",
          labels=(labels,))
    scale = np.r_[np.ones(d), np.full(D - d, L)]
    q.add("worst_wrench", eps * direction * scale, np.array(["N"] * d + ["N·m"] * (D - d)),
          "ε_L1 u with moments times L: the largest wrench along u per newton of total normal force (per N)",
          labels=(labels,))
    fg = g.group("form_closure", "frictionless first-order immobility (Yamada App. F, eq. A33): the normals' "
                 "wrench matrix full rank with a strictly positive combination in equilibrium",
                 form_closure=bool(form), rank=int(form_rank),
                 min_weight=float(form_t) if np.isfinite(form_t) else math.nan)
    fg.add("normal_wrenches", N, "1", "wrench of each unit inward normal force (rows), moments / L",
           labels=(names, labels))
    if _has_forces(cs):
        _forces_group(g, cs, rtol, names, xyz)
    return g


def _has_forces(cs: ContactSet) -> bool:
    return all(ct.force is not None for ct in cs.contacts)


def _forces_group(g: Group, cs: ContactSet, rtol: float, names, xyz) -> None:
    """The spec's contact forces against their friction cones: ratio and margin per contact."""
    F = np.array([ct.force for ct in cs.contacts])
    fn, ft, ratio, margin = ws.cone_ratio(F, cs.normals, cs.mu)
    verdict = forces_verdict(fn, margin, cs.mu, names, ratio, rtol)
    g.attrs["forces_verdict"] = verdict
    fg = g.group("forces", "the spec's contact forces (finger on object) against their friction cones",
                 verdict=verdict, within_cones=bool(verdict.startswith("stable")))
    fg.add("force", F, "N", "the finger's force on the object, object frame", labels=(names, xyz))
    fg.add("normal_force", fn, "N", "f_n = f·n (> 0 pushing)", labels=(names,))
    fg.add("tangential_force", ft, "N", "|f_t|", labels=(names,))
    fg.add("ratio", ratio, "1", "|f_t| / (μ f_n): < 1 inside the cone (inf: a tangential force μ f_n cannot carry)",
           labels=(names,))
    fg.add("friction_margin", margin, "N", "μ f_n − |f_t| (f_n − |f_t| when not pushing): > 0 inside the cone",
           labels=(names,))


def forces_verdict(fn, margin, mu, names, ratio, rtol: float) -> str:
    """Whether every contact force holds: pushes (f_n > tol) within its cone. A frictional contact
    with |margin| ≤ tol is on the verge of slipping (marginal); a frictionless one holds with no
    tangential force (its cone is the normal ray). tol = rtol × the largest force (N)."""
    fn, margin, mu = (np.asarray(v, float) for v in (fn, margin, mu))
    tol = rtol * max(float(np.max(np.abs(fn) + np.abs(margin))), np.finfo(float).tiny)
    slips = (margin < -tol) | (fn <= tol)
    edge = ~slips & (margin <= tol) & (mu > 0)
    if np.any(slips):
        worst = int(np.argmin(np.where(slips, margin, np.inf)))
        what = "does not push" if fn[worst] <= tol else f"|f_t|/(μ f_n) = {ratio[worst]:.4g}"
        return f"unstable: the force at contact {names[worst]!r} leaves its friction cone ({what})"
    if np.any(edge):
        return f"marginal: the force at contact {names[int(np.argmax(edge))]!r} is on its friction cone"
    return "stable: every contact force is inside its friction cone"


def _reason(verdict: str, eps: float, rank: int, D: int, closure_lp: bool, cs: ContactSet, hull_in: bool) -> str:
    mus = sorted(set(float(m) for m in cs.mu))
    mu_text = "frictionless" if mus == [0.0] else ("μ = " + ", ".join(f"{m:.4g}" for m in mus))
    n = len(cs.contacts)
    if verdict.startswith("stable"):
        return f"stable: {n} contacts ({mu_text}) are in force closure with ε_L1 = {eps:.4g}"
    if verdict.startswith("marginal"):
        why = "the LP and the hull disagree" if bool(closure_lp) != hull_in else f"ε_L1 = {eps:.3g} is within tolerance of 0"
        return f"marginal: {n} contacts ({mu_text}) are on the boundary of force closure ({why})"
    if rank < D:
        return (f"unstable: the primitive wrenches of {n} contacts ({mu_text}) span only {rank} of the {D} "
                "wrench dimensions, so some disturbance cannot be resisted")
    return (f"unstable: {n} contacts ({mu_text}) are not in force closure: no strictly positive combination of "
            f"their primitive wrenches balances (ε_L1 = {eps:.4g})")


# --- sweeps --------------------------------------------------------------------------------------



def _sweep_figures(stack, options: dict) -> SweepFigures:
    """Vectorized figures of planar contact sets over what the spec builder builds as one stack
    (:func:`graspcli.spec.stack.build_stack`): μ (``contacts.mu``, ``contacts.points[i].mu``,
    ``analyses.closure.mu``, ``analyses.closure.per_contact.NAME.mu``), the torque length, the
    contacts section's positions, and for planar fingers the fields that leave the contacts alone
    (curvatures, contact forces, joint gains: constant figures, with the planar builder's checks
    on them). A swept field the build does not stack, or a spatial set, evaluates point by point.
    The verdict is the hull test of :func:`closure_verdicts` (closed-form planar hull, no Qhull and
    no LP per point), the margin ε_L1 as in ``analyze``.
    """
    opts = {**DEFAULT_OPTIONS, **options, **stack.spec.analyses.get(NAME, {})}
    if any(np.ndim(opts.get(key)) for key in ("closure_rtol", "edges")):
        raise NotStackable("the closure tolerance is one per stack")
    try:
        cs = contact_set(stack.spec, opts)
    except SpecError as exc:
        raise NotStackable(str(exc)) from None
    if cs.dimension != 2:
        raise NotStackable("spatial contact sets go point by point (no closed-form hull)")
    P, n = stack.size, len(cs.contacts)
    pos, nrm = full(cs.positions, P, (n, 2)), full(cs.normals, P, (n, 2))
    mu, center = full(cs.mu, P, (n,)), full(cs.center, P, (2,))
    rej = stack.rejections  # the builder's rejections, then the analyzer's own check
    if opts.get("torque_length") is None:
        L = ws.default_torque_length(pos, center)
        rej.check(L > 0, join_path("analyses", NAME), NO_TORQUE_LENGTH)
    else:
        L = full(opts["torque_length"], P)
    rtol = float(opts["closure_rtol"])
    ok = rej.valid
    eps = np.full(P, np.nan)
    flat = np.zeros(P, bool)
    W = ws.primitive_wrenches(pos[ok], nrm[ok], mu[ok], center[ok], L[ok])
    eps[ok], direction = ws.planar_hull_quality(W.reshape(W.shape[0], -1, 3), rtol)[:2]
    flat[ok] = ~np.all(np.isfinite(direction), axis=-1)
    verdict = np.where(ok, closure_verdicts(eps, None, rtol, flat), "invalid").astype(str)
    return SweepFigures(verdict=verdict, stable=np.char.startswith(verdict, "stable"), margin=eps,
                        margin_name=MARGIN_NAME, margin_units=MARGIN_UNITS, messages=rej.text())


#: ``graspcli sweep``'s vectorized hook (None where the swept fields do not stack).
sweep = stacked_sweep(_sweep_figures)
