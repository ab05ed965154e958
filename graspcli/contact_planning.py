"""Contact-point planning for asymptotic stability (the modal paper's Sec. 11, eqs. 59–66).

The contacts of a spatial ``modal`` grasp with D–H fingers move over the object's surface:

- **eq. (60) by construction**: each contact is a point of the surface given by two surface
  coordinates — on a cylinder about an axis through the centroid, the angle φ about the axis
  and the height h along it, P = h a + r (cos φ e₁ + sin φ e₂); on a sphere about the
  centroid, azimuth and elevation. The radius is the contacts' common distance (they must lie
  on the surface to begin with).
- **the fingers follow** by inverse kinematics of their D–H chains, the bases fixed (a base the
  spec places from its contact is made explicit as ``base_position``), Newton from the spec's
  joint values (θ revolute, d prismatic) with the pseudo-inverse step. A point a finger does
  not reach to 1e-13 m is infeasible — never clipped to the nearest reachable one.
- **contact forces** (the modal section carries none): the object's weight is carried by the
  minimum-norm forces f_w = −W⁺ w_g, and each finger adds a squeeze ``grip`` along its inward
  normal, made internal by the projection onto the null space of W (the bias force f₀ of
  eq. 63): f = f_w + grip (E − W⁺ W) n_in. Per contact, g_n = f·n_in, g_t = f·t₁, f·t₂ with t₁,
  t₂ the surface's coordinate directions.
- **constraints** (≥ 0 where they hold): g_n ≥ 0, the finger pushes (eq. 64); f g_n − |g_t,k| ≥ 0
  for both tangent directions, no sliding with static friction coefficient f (eqs. 65–66).
- **objective** F = −Σ ρ_p s_p (eq. 59) as the modal analyzer computes it; minimised by
  default: s_p is the decay rate of mode pair p, and F falls as the modes decay faster — the
  paper's "better asymptotical stability … by increasing the value of s_p".

SI units: m, rad, N.
"""

from __future__ import annotations

import numpy as np

from graspcli import spatial
from graspcli.errors import SpecError
from graspcli.optimize import MINIMISED, Problem, Variable, check_objective
from graspcli.spec.load import Document, join_path, parse_yaml

SURFACES = ("cylinder", "sphere")
IK_TOLERANCE = 1e-13  # m: a finger reaches its contact to this, or the point is infeasible
IK_ITERATIONS = 60
ON_SURFACE_RTOL = 1e-6  # the contacts' distances from the axis (centre) must agree to this × r
_AXES = {"x": 0, "y": 1, "z": 2}


def contact_problem(spec, objective: str, surface: str, *, axis: str | None = None, max_move="10 mm",
                    friction: float, grip="1", sense: str | None = None) -> Problem:
    """The planning problem of ``--move contacts --surface SURFACE`` for the spec's modal grasp."""
    from graspcli.spec.expr import ExpressionError, parse_quantity

    if surface not in SURFACES:
        raise SpecError(f"unknown surface {surface!r} (expected one of {', '.join(SURFACES)})")
    analyzer, figure = check_objective(spec, objective)
    if analyzer != "modal":
        raise SpecError(f"--move contacts plans for the modal analyzer (its F of eq. 59 and margin), not {analyzer}")
    try:
        reach = float(parse_quantity(str(max_move), "length"))
        squeeze = float(parse_quantity(str(grip), None))
    except ExpressionError as exc:
        raise SpecError(f"cannot read --max-move/--grip: {exc}") from None
    if not reach > 0 or not squeeze >= 0:
        raise SpecError(f"expected --max-move > 0 and --grip >= 0, got {max_move!r}, {grip!r}")
    model = spec.sections.get("modal")
    if model is None or model.source == "planar" or not model.contacts:
        raise SpecError("--move contacts needs a spatial modal section with contacts", file=spec.source, path="modal")
    names, positions, fingers = [], [], []
    for i, c in enumerate(model.contacts):
        f = c.finger
        if c.position is None or f is None or f.dh is None:
            raise SpecError("--move contacts needs every contact's position and a D–H finger (joints) to follow it",
                            file=spec.source, path=join_path(join_path("modal.contacts", i), "finger"))
        names.append(c.name)
        positions.append(np.asarray(c.position, float))
        fingers.append(f)
    P0 = np.array(positions)
    geometry = _Surface(surface, P0, axis, spec.source)
    u0 = geometry.coordinates(P0)  # (k, 2)
    k = len(P0)
    variables = []
    for i, name in enumerate(names):
        for j, (coord, units, scale) in enumerate(geometry.coordinate_names):
            half = reach / (geometry.radius if scale == "angle" else 1.0)
            variables.append(Variable(f"{name}.{coord}", u0[i, j] - half, u0[i, j] + half, u0[i, j], units,
                                      (f"modal.contacts[{i}].position",)))
    doc = parse_yaml(spec.text, spec.source)
    data = doc.data
    fixed = {}
    for i, f in enumerate(fingers):
        fpath = f"modal.contacts[{i}].finger"
        if "base_position" not in data["modal"]["contacts"][i]["finger"]:
            base = [float(v) for v in f.base[:3, 3]]
            data["modal"]["contacts"][i]["finger"]["base_position"] = base
            fixed[join_path(fpath, "base_position")] = base
    doc = Document(data=data, positions=doc.positions)
    mass, gravity = float(spec.object.mass or 0.0), np.asarray(spec.gravity, float)
    w_ext = np.concatenate([np.zeros(3), mass * gravity]) if gravity.shape == (3,) else np.zeros(6)
    cnames = tuple(f"{n}: {what}" for n in names for what in ("normal force pushes (64)", "no sliding along t1 (65)",
                                                               "no sliding along t2 (66)"))

    def fields(X):
        X = np.asarray(X, float)
        Pn = len(X)
        coords = X.reshape(Pn, k, 2)
        P, n_out, t1, t2 = geometry.points(coords)  # (Pn, k, 3) each
        overrides, ok = {}, np.ones(Pn, bool)
        why = np.full(Pn, "", dtype=object)
        for i, f in enumerate(fingers):
            q, reached = inverse_kinematics(f, P[:, i])
            bad = ~reached & ok
            why[bad] = f"finger of contact {names[i]} does not reach the point {np.round(P[bad][0, i], 6) if bad.any() else ''}"
            ok &= reached
            for j in range(3):
                overrides[f"modal.contacts[{i}].position[{j}]"] = P[:, i, j]
            key = np.where(f.prismatic, "d", "theta")
            for j in range(f.n_joints):
                overrides[f"modal.contacts[{i}].finger.joints[{j}].{key[j]}"] = q[:, j]
        g = contact_forces(P, -n_out, t1, t2, w_ext, squeeze)  # (Pn, k, 3): g_n, g_t1, g_t2
        cons = np.stack([g[..., 0], friction * g[..., 0] - np.abs(g[..., 1]),
                         friction * g[..., 0] - np.abs(g[..., 2])], axis=-1).reshape(Pn, 3 * k)
        return overrides, cons, ok, why.astype(str)

    notes = {"surface": geometry.describe(), "friction": friction, "grip_N": squeeze, "max_move_m": reach,
             "forces": "f = −W⁺ w_g + grip (E − W⁺W) n_in (minimum-norm weight share plus internal squeeze)"}
    return Problem(spec=spec, doc=doc, analyzer=analyzer, figure=figure, variables=variables, fields=fields,
                   constraint_names=cnames, constraint_units=tuple("N" for _ in cnames), kind="contacts",
                   sense=sense or ("min" if figure in MINIMISED else "max"), notes=notes, fixed_fields=fixed)


class _Surface:
    """A cylinder about a coordinate axis through the centroid, or a sphere about it."""

    def __init__(self, kind: str, P: np.ndarray, axis: str | None, source: str):
        self.kind = kind
        if kind == "sphere":
            radii = np.linalg.norm(P, axis=1)
            self._check(radii, "the centroid", source)
            self.coordinate_names = (("azimuth", "rad", "angle"), ("elevation", "rad", "angle"))
            return
        candidates = [axis] if axis else list(_AXES)
        fits = []
        for name in candidates:
            a = _AXES[name]
            radii = np.linalg.norm(np.delete(P, a, axis=1), axis=1)
            if np.ptp(radii) <= ON_SURFACE_RTOL * np.max(radii) and np.max(radii) > 0:
                fits.append(name)
        if not fits:
            where = f"the {axis} axis" if axis else "any coordinate axis"
            raise SpecError(f"the contacts do not lie on one cylinder about {where} through the centroid "
                            f"(their distances differ by more than {ON_SURFACE_RTOL:g} of the radius)", file=source,
                            path="modal.contacts")
        if len(fits) > 1:
            raise SpecError(f"the contacts lie on cylinders about several axes ({', '.join(fits)}): choose one with --axis")
        self.axis = fits[0]
        a = _AXES[self.axis]
        self.a = np.eye(3)[a]
        self.e1, self.e2 = np.eye(3)[(a + 1) % 3], np.eye(3)[(a + 2) % 3]  # right-handed: e1 × e2 = a
        self.radius = float(np.mean(np.linalg.norm(np.delete(P, a, axis=1), axis=1)))
        self.coordinate_names = (("phi", "rad", "angle"), ("height", "m", "length"))

    def _check(self, radii, centre, source):
        if np.ptp(radii) > ON_SURFACE_RTOL * np.max(radii) or not np.max(radii) > 0:
            raise SpecError(f"the contacts do not lie on one sphere about {centre} (their distances differ by more "
                            f"than {ON_SURFACE_RTOL:g} of the radius)", file=source, path="modal.contacts")
        self.radius = float(np.mean(radii))

    def describe(self) -> str:
        if self.kind == "sphere":
            return f"sphere about the centroid, r = {self.radius:.6g} m"
        return f"cylinder about the {self.axis} axis through the centroid, r = {self.radius:.6g} m"

    def coordinates(self, P: np.ndarray) -> np.ndarray:
        """(k, 2) surface coordinates of points on the surface."""
        if self.kind == "sphere":
            return np.stack([np.arctan2(P[:, 1], P[:, 0]),
                             np.arcsin(np.clip(P[:, 2] / self.radius, -1, 1))], axis=-1)
        return np.stack([np.arctan2(P @ self.e2, P @ self.e1), P @ self.a], axis=-1)

    def points(self, c: np.ndarray):
        """Points, outward normals and the two unit coordinate directions at coordinates c (..., 2)."""
        u, v = c[..., 0], c[..., 1]
        if self.kind == "sphere":
            cu, su, cv, sv = np.cos(u), np.sin(u), np.cos(v), np.sin(v)
            n = np.stack([cv * cu, cv * su, sv], axis=-1)
            t1 = np.stack([-su, cu, np.zeros_like(u)], axis=-1)
            t2 = np.stack([-sv * cu, -sv * su, cv], axis=-1)
            return self.radius * n, n, t1, t2
        n = np.cos(u)[..., None] * self.e1 + np.sin(u)[..., None] * self.e2
        t1 = -np.sin(u)[..., None] * self.e1 + np.cos(u)[..., None] * self.e2
        t2 = np.broadcast_to(self.a, n.shape)
        return self.radius * n + v[..., None] * self.a, n, t1, t2


def fingertip(finger, q: np.ndarray):
    """Fingertip points (P, 3) and contact Jacobians (P, 3, N) of a D–H finger at joint values q (P, N)."""
    dh = np.broadcast_to(finger.dh, q.shape[:-1] + finger.dh.shape).copy()
    prismatic = finger.prismatic
    dh[..., prismatic, 2] = q[..., prismatic]
    dh[..., ~prismatic, 3] = q[..., ~prismatic]
    frames = spatial.dh_frames(finger.base, dh[..., 0], dh[..., 1], dh[..., 2], dh[..., 3])
    last = frames[..., -1, :, :]
    tip = np.einsum("...ij,j->...i", last[..., :3, :3], finger.tip) + last[..., :3, 3]
    return tip, spatial.contact_jacobian(frames, finger.tip, prismatic)


def joint_values(finger) -> np.ndarray:
    """The finger's joint values as the spec gives them: θ (revolute), d (prismatic)."""
    return np.where(finger.prismatic, finger.dh[:, 2], finger.dh[:, 3])


def inverse_kinematics(finger, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint values (P, N) putting the fingertip at ``targets`` (P, 3), by Newton from the spec's
    joint values (pseudo-inverse steps, so a redundant finger takes the least joint motion per
    step); and whether each reached its target to :data:`IK_TOLERANCE`."""
    targets = np.asarray(targets, float)
    q = np.broadcast_to(joint_values(finger), targets.shape[:-1] + (finger.n_joints,)).copy()
    for _ in range(IK_ITERATIONS):
        tip, J = fingertip(finger, q)
        r = targets - tip
        if np.all(np.linalg.norm(r, axis=-1) <= IK_TOLERANCE):
            break
        step = np.einsum("...ij,...j->...i", np.linalg.pinv(J, rcond=1e-10), r)
        # a step longer than a radian (or a link length) is beyond the linearisation: shortened
        size = np.max(np.abs(step), axis=-1, keepdims=True)
        q = q + step * np.minimum(1.0, 0.5 / np.maximum(size, 1e-300))
    tip, _ = fingertip(finger, q)
    reached = np.linalg.norm(targets - tip, axis=-1) <= IK_TOLERANCE
    return q, reached & np.all(np.isfinite(q), axis=-1)


def contact_forces(P, n_in, t1, t2, w_ext, grip: float) -> np.ndarray:
    """(…, k, 3): per contact the inward normal force g_n and the tangential forces along t₁, t₂
    (N) of f = −W⁺ w_ext + grip (E − W⁺ W) n_in; W is eq. (3)'s grasp matrix of the points P
    (…, k, 3), w_ext the external wrench (M; F) on the object (here its weight)."""
    W = spatial.grasp_matrix(P)  # (..., 6, 3k)
    Wp = np.linalg.pinv(W)
    k = P.shape[-2]
    squeeze = grip * n_in.reshape(P.shape[:-2] + (3 * k,))
    f = -Wp @ w_ext + squeeze - np.einsum("...ij,...j->...i", Wp @ W, squeeze)
    f = f.reshape(P.shape)
    return np.stack([np.sum(f * n_in, -1), np.sum(f * t1, -1), np.sum(f * t2, -1)], axis=-1)
