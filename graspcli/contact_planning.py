"""Contact-point planning for asymptotic stability (the modal paper's Sec. 11, eqs. 59–66).

The contacts of a spatial ``modal`` grasp with D–H fingers move over the object's surface:

- **eq. (60) by construction**: each contact is a point of the surface given by two surface
  coordinates — on a cylinder about an axis through the centroid, the angle φ about the axis
  and the height h along it, P = h a + r (cos φ e₁ + sin φ e₂); on a sphere or an ellipsoid
  about the centroid (semi-axes along the object axes), azimuth and elevation; on a box's
  faces (half sides along the object axes), the two coordinates within the contact's face; on
  a plane (outward normal given, through the contacts), two coordinates in it.
  Cylinder and sphere radii are the contacts' common distance; the contacts must lie on the
  surface to begin with.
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
from graspcli.optimize import MINIMISED, Problem, Variable, check_objective, unbounded_numbers, working_document
from graspcli.spec.load import Document, join_path, parse_yaml

SURFACES = ("cylinder", "sphere", "ellipsoid", "box", "plane", "implicit")
IK_TOLERANCE = 1e-13  # m: a finger reaches its contact to this, or the point is infeasible
IK_ITERATIONS = 60
ON_SURFACE_RTOL = 1e-6  # the contacts' distances from the axis (centre) must agree to this × r
_AXES = {"x": 0, "y": 1, "z": 2}


def contact_problem(spec, objective: str, surface: str, *, axis: str | None = None, max_move="10 mm",
                    friction: float, grip="1", sense: str | None = None, extent=None, normal=None,
                    equation: str | None = None) -> Problem:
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
        if isinstance(extent, str):
            extent = [float(parse_quantity(v.strip(), "length")) for v in extent.split(",")]
        if isinstance(normal, str):
            normal = [float(parse_quantity(v.strip(), None)) for v in normal.split(",")]
    except ExpressionError as exc:
        raise SpecError(f"cannot read --max-move/--grip/--extent/--normal: {exc}") from None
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
    geometry = _Surface(surface, P0, axis, spec.source, extent, normal, equation)
    u0 = geometry.coordinates(P0)  # (k, m): m surface coordinates per contact
    lo, hi = geometry.bounds(u0, reach)
    k = len(P0)
    variables = []
    for i, name in enumerate(names):
        for j, (coord, units) in enumerate(geometry.coordinate_names):
            variables.append(Variable(f"{name}.{coord}", float(lo[i, j]), float(hi[i, j]), float(u0[i, j]), units,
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
    doc = working_document(Document(data=data, positions=doc.positions), analyzer, ())
    mass, gravity = float(spec.object.mass or 0.0), np.asarray(spec.gravity, float)
    w_ext = np.concatenate([np.zeros(3), mass * gravity]) if gravity.shape == (3,) else np.zeros(6)
    implicit = surface == "implicit"
    if implicit:  # eq. (60) as equality constraints, the friction cone (basis-free) for (65)–(66)
        cnames = tuple(f"{n}: on the surface (60)" for n in names) + tuple(
            f"{n}: {what}" for n in names for what in ("normal force pushes (64)", "no sliding, |f_t| ≤ f g_n (65–66)"))
        cunits = ("m",) * k + ("N",) * (2 * k)
    else:
        cnames = tuple(f"{n}: {what}" for n in names for what in (
            "normal force pushes (64)", "no sliding along t1 (65)", "no sliding along t2 (66)"))
        cunits = ("N",) * (3 * k)
    m = len(geometry.coordinate_names)

    def fields(X):
        X = np.asarray(X, float)
        Pn = len(X)
        coords = X.reshape(Pn, k, m)
        P, n_out, t1, t2 = geometry.points(coords)  # (Pn, k, 3) each
        overrides, ok = {}, np.ones(Pn, bool)
        why = np.full(Pn, "", dtype=object)
        for i, f in enumerate(fingers):
            q, reached = inverse_kinematics(f, P[:, i])
            for b in np.flatnonzero(~reached & ok):
                why[b] = (f"the finger of contact {names[i]} does not reach the point "
                          f"({', '.join(f'{v:.6g}' for v in P[b, i])}) m from its joint values")
            ok &= reached
            for j in range(3):
                overrides[f"modal.contacts[{i}].position[{j}]"] = P[:, i, j]
            key = np.where(f.prismatic, "d", "theta")
            for j in range(f.n_joints):
                overrides[f"modal.contacts[{i}].finger.joints[{j}].{key[j]}"] = q[:, j]
        g = contact_forces(P, -n_out, t1, t2, w_ext, squeeze)  # (Pn, k, 3): g_n, g_t1, g_t2
        if implicit:
            tangential = np.hypot(g[..., 1], g[..., 2])
            cons = np.concatenate([geometry.distance(P), np.stack([g[..., 0], friction * g[..., 0] - tangential],
                                                                  axis=-1).reshape(Pn, 2 * k)], axis=1)
        else:
            cons = np.stack([g[..., 0], friction * g[..., 0] - np.abs(g[..., 1]),
                             friction * g[..., 0] - np.abs(g[..., 2])], axis=-1).reshape(Pn, 3 * k)
        return overrides, cons, ok, why.astype(str)

    notes = {"surface": geometry.describe(), "friction": friction, "grip_N": squeeze, "max_move_m": reach,
             "forces": "f = −W⁺ w_g + grip (E − W⁺W) n_in (minimum-norm weight share plus internal squeeze)"}
    written = [f"modal.contacts[{i}].position[{j}]" for i in range(k) for j in range(3)] + [
        f"modal.contacts[{i}].finger.joints[{j}].{'d' if f.prismatic[j] else 'theta'}"
        for i, f in enumerate(fingers) for j in range(f.n_joints)]
    return Problem(spec=spec, doc=doc, analyzer=analyzer, figure=figure, variables=variables, fields=fields,
                   constraint_names=cnames, constraint_units=cunits, kind="contacts", n_equality=k if implicit else 0,
                   sense=sense or ("min" if figure in MINIMISED else "max"), notes=notes, fixed_fields=fixed,
                   validate=not unbounded_numbers(written))


class _Surface:
    """The object's surface, centred at the centroid, its axes the object frame's: a cylinder
    about a coordinate axis, a sphere, an ellipsoid (semi-axes ``extent``) or the faces of a
    box (half side lengths ``extent``). Two coordinates per contact, eq. (60) by construction."""

    def __init__(self, kind: str, P: np.ndarray, axis: str | None, source: str, extent=None, normal=None,
                 equation: str | None = None):
        self.kind, self.source = kind, source
        k = len(P)
        if kind == "implicit":
            from graspcli.spec.implicit import parse_surface

            if not equation:
                raise SpecError("--surface implicit needs --equation 'S(x, y, z)' (S = 0 on the surface, > 0 outside)")
            self.S, self.equation = parse_surface(equation), equation
            self.h = 1e-7 * max(float(np.max(np.abs(P))), 1e-3)  # central-difference step of ∇S, m
            self.radius = 1.0
            self.coordinate_names = (("x", "m"), ("y", "m"), ("z", "m"))
            gap = np.abs(self.distance(P))
            size = max(float(np.max(np.linalg.norm(P, axis=1))), 1e-300)
            self._check(bool(np.all(np.isfinite(gap)) and np.all(gap <= ON_SURFACE_RTOL * size)),
                        f"the surface {equation!r} = 0")
            return
        if kind in ("ellipsoid", "box"):
            if extent is None or len(extent) != 3 or not np.all(np.asarray(extent, float) > 0):
                raise SpecError(f"--surface {kind} needs --extent X,Y,Z > 0 (the "
                                f"{'semi-axes' if kind == 'ellipsoid' else 'half side lengths'}, m)")
            self.extent = np.asarray(extent, float)
        if kind in ("sphere", "ellipsoid"):
            if kind == "sphere":
                radii = np.linalg.norm(P, axis=1)
                self._check(np.ptp(radii) <= ON_SURFACE_RTOL * np.max(radii) and np.max(radii) > 0,
                            "one sphere about the centroid")
                self.radius = float(np.mean(radii))
                self.extent = np.full(3, self.radius)
            else:
                level = np.sum((P / self.extent) ** 2, axis=1)
                self._check(np.all(np.abs(level - 1) <= 2 * ON_SURFACE_RTOL),
                            f"the ellipsoid of semi-axes {self.extent.tolist()} m")
                self.radius = float(np.mean(self.extent))  # the angle bounds: max-move over the mean semi-axis
            # the poles (where azimuth is no coordinate) on the axis the contacts are farthest from
            a = _AXES[axis] if axis else int(np.argmin(np.max(np.abs(P) / self.extent, axis=0)))
            self.axis = "xyz"[a]
            self.frame = np.eye(3)[[(a + 1) % 3, (a + 2) % 3, a]]  # rows e1, e2, pole axis
            self.semi = self.extent[[(a + 1) % 3, (a + 2) % 3, a]]
            self.coordinate_names = (("azimuth", "rad"), ("elevation", "rad"))
        elif kind == "plane":
            if normal is None or len(normal) != 3 or not np.linalg.norm(np.asarray(normal, float)) > 0:
                raise SpecError("--surface plane needs --normal X,Y,Z (its outward normal, not zero)")
            nrm = np.asarray(normal, float) / np.linalg.norm(np.asarray(normal, float))
            d = P @ nrm
            size = max(float(np.max(np.linalg.norm(P, axis=1))), 1e-300)
            self._check(np.ptp(d) <= ON_SURFACE_RTOL * size, f"one plane of normal {nrm.round(6).tolist()}")
            e1 = np.cross(nrm, np.eye(3)[int(np.argmin(np.abs(nrm)))])
            e1 /= np.linalg.norm(e1)
            self.normal = np.tile(nrm, (k, 1))
            self.e1, self.e2 = np.tile(e1, (k, 1)), np.tile(np.cross(nrm, e1), (k, 1))
            self.origin = np.tile(float(np.mean(d)) * nrm, (k, 1))
            self.radius = 1.0
            self.coordinate_names = (("u", "m"), ("v", "m"))
        elif kind == "box":
            rel = np.abs(P) / self.extent
            inside = np.all(rel <= 1 + ON_SURFACE_RTOL, axis=1)
            face = np.argmax(rel, axis=1)
            on = np.abs(rel[np.arange(k), face] - 1) <= ON_SURFACE_RTOL
            self._check(bool(np.all(inside & on)), f"the faces of the box of half sides {self.extent.tolist()} m")
            self.face = face
            self.sign = np.sign(P[np.arange(k), face])
            eye = np.eye(3)
            self.normal = self.sign[:, None] * eye[face]
            self.e1, self.e2 = eye[(face + 1) % 3], eye[(face + 2) % 3]
            self.origin = self.normal * self.extent[face][:, None]
            self.radius = 1.0
            self.coordinate_names = (("u", "m"), ("v", "m"))
        else:
            candidates = [axis] if axis else list(_AXES)
            fits = []
            for name in candidates:
                radii = np.linalg.norm(np.delete(P, _AXES[name], axis=1), axis=1)
                if np.ptp(radii) <= ON_SURFACE_RTOL * np.max(radii) and np.max(radii) > 0:
                    fits.append(name)
            if not fits:
                self._check(False, f"one cylinder about {f'the {axis} axis' if axis else 'any coordinate axis'} "
                            "through the centroid")
            if len(fits) > 1:
                raise SpecError(f"the contacts lie on cylinders about several axes ({', '.join(fits)}): choose one "
                                "with --axis")
            self.axis = fits[0]
            a = _AXES[self.axis]
            self.a = np.eye(3)[a]
            self.e1, self.e2 = np.eye(3)[(a + 1) % 3], np.eye(3)[(a + 2) % 3]  # right-handed: e1 × e2 = a
            self.radius = float(np.mean(np.linalg.norm(np.delete(P, a, axis=1), axis=1)))
            self.coordinate_names = (("phi", "rad"), ("height", "m"))

    def _check(self, ok: bool, what: str) -> None:
        if not ok:
            raise SpecError(f"the contacts do not lie on {what} (to {ON_SURFACE_RTOL:g} of its size)",
                            file=self.source, path="modal.contacts")

    def gradient(self, P: np.ndarray) -> np.ndarray:
        """∇S at points (..., 3) by central differences (1/m·[S])."""
        g = np.empty(P.shape)
        for j in range(3):
            step = np.zeros(3)
            step[j] = self.h
            g[..., j] = (self.S(*np.moveaxis(P + step, -1, 0)) - self.S(*np.moveaxis(P - step, -1, 0))) / (2 * self.h)
        return g

    def distance(self, P: np.ndarray) -> np.ndarray:
        """S/|∇S| (m): the first-order signed distance from the surface, eq. (60)'s residual."""
        return self.S(*np.moveaxis(P, -1, 0)) / np.linalg.norm(self.gradient(P), axis=-1)

    def describe(self) -> str:
        if self.kind == "implicit":
            return f"implicit surface {self.equation} = 0 (> 0 outside)"
        if self.kind == "sphere":
            return f"sphere about the centroid, r = {self.radius:.6g} m, poles on the {self.axis} axis"
        if self.kind == "ellipsoid":
            return (f"ellipsoid about the centroid, semi-axes {', '.join(f'{v:.6g}' for v in self.extent)} m, "
                    f"poles on the {self.axis} axis")
        if self.kind == "box":
            return f"box faces, half sides {', '.join(f'{v:.6g}' for v in self.extent)} m"
        if self.kind == "plane":
            n = self.normal[0]
            return f"plane n·P = {float(self.origin[0] @ n):.6g} m, n = ({', '.join(f'{v:.6g}' for v in n)})"
        return f"cylinder about the {self.axis} axis through the centroid, r = {self.radius:.6g} m"

    def bounds(self, c0: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
        """(k, 2) lower and upper bounds of the coordinates: ``reach`` along each (an angle of
        reach / r), a box's coordinates also within their face."""
        half = np.array([reach / self.radius if units == "rad" else reach for _, units in self.coordinate_names])
        lo, hi = c0 - half, c0 + half
        if self.kind == "box":
            lim = np.stack([self.extent[(self.face + 1) % 3], self.extent[(self.face + 2) % 3]], axis=-1)
            lo, hi = np.maximum(lo, -lim), np.minimum(hi, lim)
        return lo, hi

    def coordinates(self, P: np.ndarray) -> np.ndarray:
        """(..., k, 2) surface coordinates of points (..., k, 3) on the surface."""
        if self.kind in ("sphere", "ellipsoid"):
            Q = (P @ self.frame.T) / self.semi
            return np.stack([np.arctan2(Q[..., 1], Q[..., 0]), np.arcsin(np.clip(Q[..., 2], -1, 1))], axis=-1)
        if self.kind == "implicit":
            return np.array(P, float)
        if self.kind in ("box", "plane"):
            return np.stack([np.sum(P * self.e1, -1), np.sum(P * self.e2, -1)], axis=-1)
        return np.stack([np.arctan2(P @ self.e2, P @ self.e1), P @ self.a], axis=-1)

    def points(self, c: np.ndarray):
        """Points, unit outward normals and two orthonormal tangents t₁ (along the first
        coordinate), t₂ = n × t₁ at coordinates c (..., k, 2)."""
        if self.kind == "implicit":  # the point itself; eq. (60) is a constraint here
            n = self.gradient(c)
            n = n / np.linalg.norm(n, axis=-1, keepdims=True)
            least = np.argmin(np.abs(n), axis=-1)
            t1 = np.cross(n, np.eye(3)[least])
            t1 = t1 / np.linalg.norm(t1, axis=-1, keepdims=True)
            return c, n, t1, np.cross(n, t1)
        u, v = c[..., 0], c[..., 1]
        if self.kind in ("box", "plane"):
            P = self.origin + u[..., None] * self.e1 + v[..., None] * self.e2
            shape = P.shape
            return P, np.broadcast_to(self.normal, shape), np.broadcast_to(self.e1, shape), np.broadcast_to(self.e2, shape)
        if self.kind in ("sphere", "ellipsoid"):
            ext = self.semi  # in the frame (e1, e2, pole axis)
            cu, su, cv, sv = np.cos(u), np.sin(u), np.cos(v), np.sin(v)
            Q = np.stack([ext[0] * cv * cu, ext[1] * cv * su, ext[2] * sv], axis=-1)
            n = Q / ext ** 2
            n = n / np.linalg.norm(n, axis=-1, keepdims=True)
            t1 = np.stack([-ext[0] * su, ext[1] * cu, np.zeros_like(u)], axis=-1)
            t1 = t1 / np.linalg.norm(t1, axis=-1, keepdims=True)
            R = self.frame  # rows: e1, e2, a in the object frame; x_object = Rᵀ x_local
            return Q @ R, n @ R, t1 @ R, np.cross(n, t1) @ R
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
