"""The ``contact_dynamics`` section: a grasp by two soft fingertips (contact stability).

Schema fragment, the options of the ``contact-dynamics`` analyzer and the builder of
:class:`ContactDynamicsGrasp`, with the checks JSON Schema cannot express: exactly one way
of giving each curvature, unit normal and tangent axes that are orthogonal, a relative
curvature K_r = K_object + K_finger that is positive definite, a symmetric positive
definite inertia, pushing forces (F_z < 0) and a non-negative rolling resistance.

Conventions (docs/contact-dynamics.md): positions, normals, tangents and the inertia are in
the object frame; the contact frame C_i has z_i = the object's outward normal, x_i = the
given tangent, y_i = z_i × x_i; curvatures are 2×2 matrices on (x_i, y_i), each surface
with its own outward normal (convex > 0); the force is the finger's force on the object in
C_i.

The builder is also the stacked builder of a sweep (:mod:`graspcli.spec.stack`): every check that
depends on a value is stated once with ``b.check``, and the curvatures, forces, rolling
resistances, the inertia and the centre of mass are computed with numpy on values that may
carry a leading axis of P points (object.mass and object.inertia included, where they enter).
The contact geometry (position, normal, tangent) and the surface of the section's ``shape``
(its axes, sides and centre, which give the curvatures at the contacts) are built one spec at a
time: swept, they raise NotStackable and the sweep goes point by point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspcli.spec.checks import NotStackable, Rejections, bound_message
from graspcli.spec.fields import ANGLE, LENGTH, matrix, obj, quantity, square_or_diagonal, vector
from graspcli.spec.leaves import diagonal, stack_last
from graspcli.spec.load import join_path

KEY = "contact_dynamics"
#: The builder takes swept (P,) values (see the module docstring).
STACKABLE = True

#: |t·n| and the on-surface checks of the ellipsoid shorthand use this relative tolerance.
GEOMETRY_TOL = 1e-6
#: A symmetric matrix may differ from its transpose by this much relative to its norm.
SYMMETRY_RTOL = 1e-9

CURVATURE_FORMS = ("flat", "sphere", "cylinder", "principal", "matrix", "ellipsoid")

_CURVATURE_OBJECT = obj({
    "flat": {"const": True, "description": "A flat surface (same as the string 'flat')."},
    "sphere": quantity("Sphere of this radius, m (K = I/R); negative for a concave surface.", "m, cm, mm"),
    "cylinder": quantity("Cylinder of this radius, m: curvature 0 along its axis, 1/R across; "
                         "negative for a concave surface.", "m, cm, mm"),
    "axis": {**ANGLE, "description": "cylinder only: angle of the cylinder's axis in the tangent plane, "
             "from the contact's x axis towards its y axis, rad; default 0."},
    "principal": vector(2, "Principal curvatures [k1, k2], 1/m (> 0 convex): k1 along 'direction', "
                        "k2 across it."),
    "direction": {**ANGLE, "description": "principal only: angle of the k1 direction from the contact's x "
                  "axis towards its y axis, rad; default 0."},
    "matrix": matrix(2, 2, "The 2×2 curvature matrix on the contact's (x, y) axes, 1/m; symmetric."),
    "ellipsoid": vector(3, "object_curvature only: the surface x²/a² + y²/b² + z²/c² = 1 with semi-axes "
                        "[a, b, c] (m) along the object frame's axes; the curvature is computed at the "
                        "contact's position, which must lie on it with 'normal' its outward normal.",
                        LENGTH),
    "center": vector(3, "ellipsoid only: its centre in the object frame, m; default the origin.", LENGTH),
}, (), "")

CURVATURE = {
    "description": "Curvature of a surface at the contact, with that surface's own outward normal "
                   "(Δn = K Δs; convex > 0, flat 0), on the contact's (x, y) axes: 'flat', or a mapping "
                   "with one of sphere (radius), cylinder (radius, axis), principal ([k1, k2], "
                   "direction), matrix (2×2, 1/m), ellipsoid (semi-axes; object only).",
    "type": ["string", "object"],
    "if": {"type": "string"},
    "then": {"enum": ["flat"]},
    "else": _CURVATURE_OBJECT,
}

INERTIA = {
    "description": "Rotational inertia of the object about its centre of mass, axes of the object frame, "
                   "kg·m²: a 3×3 symmetric positive definite matrix, or a mapping with principal "
                   "([Ixx, Iyy, Izz]), ellipsoid ([a, b, c] semi-axes, m) or box ([lx, ly, lz] side "
                   "lengths, m) with mass (kg; default object.mass). Omit it to use the solid of "
                   "'shape', else object.inertia (which must then be 3×3).",
    "type": ["array", "object"],
    "if": {"type": "array"},
    "then": square_or_diagonal(3, "3×3 inertia matrix, kg·m²."),
    "else": obj({
        "principal": vector(3, "Diagonal [Ixx, Iyy, Izz] of the inertia on the object frame's axes, kg·m²."),
        "ellipsoid": vector(3, "Solid ellipsoid with semi-axes [a, b, c] along the object frame's axes, m: "
                            "I = m/5 diag(b²+c², a²+c², a²+b²).", LENGTH),
        "box": vector(3, "Solid box with side lengths [lx, ly, lz] along the object frame's axes, m: "
                      "I = m/12 diag(ly²+lz², lx²+lz², lx²+ly²).", LENGTH),
        "mass": quantity("Mass of the solid, kg (> 0); default object.mass.", exclusiveMinimum=0),
    }),
}

SHAPE = obj({
    "ellipsoid": vector(3, "Solid ellipsoid x²/a² + y²/b² + z²/c² = 1 with semi-axes [a, b, c] along the "
                        "object frame's axes, m.", LENGTH),
    "box": vector(3, "Solid box with side lengths [lx, ly, lz] along the object frame's axes, m (its faces "
                  "are flat).", LENGTH),
    "center": vector(3, "Centre of the solid in the object frame, m; default the origin.", LENGTH),
    "mass": quantity("Mass of the solid, kg (> 0); default object.mass.", exclusiveMinimum=0),
}, (), "The object's shape, given once: a contact without object_curvature takes the surface's "
       "curvature at its position (the position must lie on it, with 'normal' its outward normal), "
       "and without 'inertia' the inertia is that of the solid (uniform density) about its centre.")

CONTACT = obj({
    "name": {"type": "string", "minLength": 1, "description": "Name of the contact (default '1', '2')."},
    "position": vector(3, "Point of contact on the object, object frame, m.", LENGTH),
    "normal": vector(3, "Outward normal of the object at the contact (the z axis of the contact frame "
                     "C_i), object frame; any length > 0 (normalised)."),
    "tangent": vector(3, "x axis of the contact frame C_i: a tangent of the surface, orthogonal to "
                      "'normal', object frame (normalised); y = normal × tangent."),
    "object_curvature": CURVATURE,
    "finger_curvature": CURVATURE,
    "force": vector(3, "Force F = [F_x, F_y, F_z] of the finger on the object in the contact frame C_i, N; "
                    "F_z < 0 (the finger pushes). Give this, force_object or normal_force."),
    "force_object": vector(3, "The same force in object-frame components, N (turned into C_i: F = Rᵀ F_o "
                           "with R = [x_i y_i z_i]); its component along the outward normal must be < 0."),
    "normal_force": quantity("F_n = −F_z > 0, N: the push of the finger (with tangential_force for F_x, "
                             "F_y; default 0). Give this or force.", exclusiveMinimum=0),
    "tangential_force": vector(2, "[F_x, F_y] in C_i, N (with normal_force)."),
    "rolling_resistance": quantity("Coefficient of rolling resistance κ_f of this fingertip, m·s (>= 0): "
                                   "the dissipative torque is −κ_f F_n Δθ̇. Default: the section's.",
                                   minimum=0),
}, ("position", "normal", "tangent", "finger_curvature"),
    "One contact: its frame on the object, both curvatures (the object's from 'shape' when omitted), "
    "the force and the rolling resistance.")

SCHEMA = obj({
    "shape": SHAPE,
    "inertia": INERTIA,
    "center_of_mass": vector(3, "Centre of mass in the object frame, m; default object.com when it has "
                             "3 components, else the origin.", LENGTH),
    "rolling_resistance": quantity("Coefficient of rolling resistance κ_f, m·s (>= 0), for contacts that "
                                   "do not set their own.", minimum=0),
    "contacts": {"type": "array", "items": CONTACT, "minItems": 2, "maxItems": 2,
                 "description": "Exactly two contacts (the model is that of a two-fingered grasp)."},
}, ("contacts",), "A grasp by two soft fingertips that roll without slipping: the contact-dynamics "
   "analyzer (contact stability, linear dynamics of the points of contact).")

OPTIONS = obj({
    "stability_rtol": quantity("The verdict is borderline when the largest real part of the remaining "
                               "eigenvalues is within rtol·max|λ| of zero; default 1e-9.", exclusiveMinimum=0),
    "dissipation": {"enum": ["coupled", "local"],
                    "description": "coupled (default): the rolling-resistance torque accelerates the whole "
                                   "object, so it acts at the other contact too, like every torque; local: it "
                                   "acts only at its own contact (the variant behind the paper's printed "
                                   "λ3 = −m1 F_n κ_f, λ4 = −m2 F_n κ_f)."},
    "geometry_rtol": quantity("Tolerance deciding 'diametrically opposed' (1 − |z1·z2| <= rtol: normals "
                              "within about sqrt(2 rtol) rad, 4.5e-7 rad at the default) and, relative, membership "
                              "of the special class of Sec. 4.4; default 1e-13. Keep it at round-off level: "
                              "treating nearly opposed contacts as opposed removes two eigenvalues of size "
                              "~sqrt(rtol) as structural zeros, and they may be unstable.", exclusiveMinimum=0),
    "equilibrium_rtol": quantity("Net force must be below this times the largest contact force, and the net "
                                 "torque not taken by friction about the normals below this times the "
                                 "largest force times the largest lever arm; default 1e-6.",
                                 exclusiveMinimum=0),
    "allow_unbalanced": {"type": "boolean", "description": "Analyze even when the contact forces are not in "
                         "equilibrium (the spectrum then describes no equilibrium). Default false."},
}, (), "Options of the contact-dynamics analyzer.")

ANALYZER_OPTIONS = {"contact-dynamics": OPTIONS}


@dataclass(frozen=True)
class DynamicsContact:
    """One soft-fingertip contact, in SI units (paper Sec. 3, 4.2)."""

    name: str
    position: np.ndarray  # (3,) m, object frame
    frame: np.ndarray  # (3, 3) columns x_i, y_i, z_i (outward normal of the object), object frame
    K_object: np.ndarray  # (2, 2) 1/m on (x_i, y_i), object's outward normal
    K_finger: np.ndarray  # (2, 2) 1/m on (x_i, y_i), fingertip's outward normal
    force: np.ndarray  # (3,) N, finger on object, in C_i; force[2] < 0
    rolling_resistance: float  # κ_f, m·s
    path: str = ""

    @property
    def K_r(self) -> np.ndarray:
        """Relative curvature K_r = K_object + K_finger, 1/m."""
        return self.K_object + self.K_finger


@dataclass(frozen=True)
class ContactDynamicsGrasp:
    """Two soft fingertips holding an object (the contact-dynamics model)."""

    inertia: np.ndarray  # (3, 3) kg·m² about the centre of mass, object-frame axes
    inertia_source: str  # field path the inertia came from
    center_of_mass: np.ndarray  # (3,) m, object frame
    contacts: tuple[DynamicsContact, DynamicsContact]
    path: str = KEY


def build_options(b, name: str, opts: dict, path: str) -> dict:
    """Options of the contact-dynamics analyzer with expressions evaluated."""
    opts = dict(opts)
    for key in ("stability_rtol", "geometry_rtol", "equilibrium_rtol"):
        if key in opts:
            opts[key] = b.number(opts[key], join_path(path, key), gt=0.0)
    return opts


def build(b, data: dict, path: str, common: dict) -> ContactDynamicsGrasp:
    """The validated two-contact grasp; ``common`` holds the spec's ``gravity`` and ``object``."""
    return _Section(b, common["object"]).grasp(data, path)


# --- curvature forms ---------------------------------------------------------------------


def rotation2(angle) -> np.ndarray:
    """The 2×2 rotation by ``angle`` (rad), batched."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def principal_curvature_matrix(k1, k2, direction=0.0) -> np.ndarray:
    """K with principal curvature k1 along (cos φ, sin φ) and k2 across it, 1/m (batched)."""
    R = rotation2(np.asarray(direction, dtype=float))
    D = np.zeros(np.broadcast(np.asarray(k1), np.asarray(k2)).shape + (2, 2))
    D[..., 0, 0], D[..., 1, 1] = k1, k2
    return R @ D @ np.swapaxes(R, -1, -2)


def ellipsoid_curvature(semi_axes, center, position, frame) -> np.ndarray:
    """Curvature matrix (1/m) of the ellipsoid Σ (x_i − c_i)²/a_i² = 1 at ``position``, on the
    tangent axes frame[:, 0], frame[:, 1]: the shape operator (I − n nᵀ) D / |D q| with
    D = diag(1/a²), q = position − center (Definition 2, eq. 1). Batched over leading axes."""
    D = 1.0 / np.asarray(semi_axes, dtype=float) ** 2
    q = np.asarray(position, dtype=float) - np.asarray(center, dtype=float)
    g = np.linalg.norm(D * q, axis=-1)[..., None, None]
    T = np.asarray(frame, dtype=float)[..., :, :2]
    return np.einsum("...ki,...k,...kj->...ij", T, D, T) / g


def inertia_of_solid(kind: str, dims, mass) -> np.ndarray:
    """Inertia about the centre, kg·m², of a solid ellipsoid (semi-axes, m: I = m/5 diag(b²+c²,
    a²+c², a²+b²)) or box (side lengths, m: I = m/12 diag(…)) of mass m (kg). Batched: dims
    (..., 3), mass (...) → (..., 3, 3)."""
    a2 = np.asarray(dims, dtype=float) ** 2
    s = a2.sum(-1, keepdims=True) - a2  # b²+c², a²+c², a²+b²
    return diagonal(np.asarray(mass, dtype=float)[..., None] * s / (5.0 if kind == "ellipsoid" else 12.0))


def rows(value, core: int) -> np.ndarray:
    """``value`` with a leading stack axis: a one-spec value (``core`` dimensions) as a stack of
    one, a stacked one as it is — the shape the section's checks take."""
    value = np.asarray(value, dtype=float)
    return value[None] if value.ndim == core else value


def one_or_rows(result: np.ndarray, value, core: int) -> np.ndarray:
    """A check's result back in the shape of its input (no stack axis for a one-spec value)."""
    return result[0] if np.ndim(value) == core else result


def one_spec_only(value, core: int, path: str, what: str) -> None:
    """Raise NotStackable when ``value`` carries a stack axis: ``what`` is built point by point."""
    if np.ndim(value) > core:
        raise NotStackable(f"{path}: {what} is built one spec at a time")


class _Section:
    def __init__(self, b, body):
        self.b = b
        self.body = body
        self.error = b.error
        self.number = b.number

    def grasp(self, data: dict, path: str) -> ContactDynamicsGrasp:
        inertia, source = self.inertia(data, path)
        com = self.center_of_mass(data, path)
        cpath = join_path(path, "contacts")
        contacts, names = [], set()
        for i, c in enumerate(data["contacts"]):
            contact = self.contact(c, join_path(cpath, i), data, path, str(i + 1))
            if contact.name in names:
                raise self.error(f"duplicate contact name {contact.name!r}", join_path(join_path(cpath, i), "name"))
            names.add(contact.name)
            contacts.append(contact)
        if len(contacts) != 2:  # the schema says so too; the model is of two-fingered grasps only
            raise self.error(f"expected exactly 2 contacts, got {len(contacts)}", cpath)
        return ContactDynamicsGrasp(inertia=inertia, inertia_source=source, center_of_mass=com,
                                    contacts=tuple(contacts), path=path)

    # -- object ------------------------------------------------------------------------

    def inertia(self, data: dict, path: str) -> tuple[np.ndarray, str]:
        ipath = join_path(path, "inertia")
        if "inertia" in data:
            spec = data["inertia"]
            if isinstance(spec, list):
                M = self.b.square_or_diagonal(spec, ipath)
            else:
                M = self.solid_inertia(spec, ipath)
            return self.check_spd(M, ipath), ipath
        if "shape" in data:
            spath = join_path(path, "shape")
            return self.check_spd(self.solid_inertia(data["shape"], spath, ("ellipsoid", "box")), spath), spath
        common = self.body.inertia
        if common is None:
            raise self.error("missing the object's inertia: give contact_dynamics.inertia or object.inertia "
                             "(3×3, kg·m² about the centre of mass)", path)
        common = np.asarray(common, dtype=float)
        if common.shape[-2:] != (3, 3):
            raise self.error("the contact-dynamics model needs a 3×3 inertia, but object.inertia is a single "
                             "number (planar); give contact_dynamics.inertia", "object.inertia")
        return self.check_spd(common, "object.inertia"), "object.inertia"

    def solid_inertia(self, spec: dict, path: str, forms_allowed=("principal", "ellipsoid", "box")) -> np.ndarray:
        forms = [k for k in forms_allowed if k in spec]
        if len(forms) != 1:
            raise self.error(f"give exactly one of {', '.join(forms_allowed)}" + (
                f" (got {', '.join(forms)})" if forms else ""), path)
        form = forms[0]
        if form == "principal":
            if "mass" in spec:
                raise self.error("'mass' goes with ellipsoid or box, not with principal moments", join_path(path, "mass"))
            return diagonal(self.b.vector(spec[form], join_path(path, form)))
        dims = self.b.vector(spec[form], join_path(path, form), "length")
        positive_checks(self.b, join_path(path, form), rows(dims, 1))
        if "mass" in spec:
            mass = self.number(spec["mass"], join_path(path, "mass"), gt=0.0)
        else:  # object.mass, which a sweep may vary
            mass = self.body.mass
            self.b.check(np.asarray(mass) > 0, path,
                         f"the {form} inertia needs a mass: set {path}.mass or object.mass (kg, > 0)")
        return inertia_of_solid(form, dims, mass)

    def check_spd(self, M: np.ndarray, path: str) -> np.ndarray:
        return one_or_rows(inertia_checks(self.b, path, rows(M, 2)), M, 2)

    def center_of_mass(self, data: dict, path: str) -> np.ndarray:
        if "center_of_mass" in data:
            return self.b.vector(data["center_of_mass"], join_path(path, "center_of_mass"), "length")
        com = self.body.com
        if com is not None and np.shape(com)[-1:] == (3,):  # (3,), or (P, 3) when swept
            return np.asarray(com, dtype=float)
        return np.zeros(3)

    # -- contacts ----------------------------------------------------------------------

    def contact(self, c: dict, path: str, section: dict, spath: str, default_name: str) -> DynamicsContact:
        position = self.b.vector(c["position"], join_path(path, "position"), "length")
        # the geometry fixes the frames, R0 and the structural zeros: a swept one goes point by point
        one_spec_only(position, 1, join_path(path, "position"), "the contact's position")
        frame = self.frame(c, path)
        if "object_curvature" in c:
            K_o = self.curvature(c["object_curvature"], join_path(path, "object_curvature"), position, frame, True)
        elif "shape" in section:
            K_o = self.shape_curvature(section["shape"], join_path(spath, "shape"), position, frame, path)
        else:
            raise self.error("missing 'object_curvature' (the object's surface at the contact): give it here, or "
                             "the object's shape once as contact_dynamics.shape", path)
        K_f = self.curvature(c["finger_curvature"], join_path(path, "finger_curvature"), position, frame, False)
        K_r = K_o + K_f
        relative_curvature_check(self.b, join_path(path, "finger_curvature"), rows(K_r, 2))
        force = self.force(c, path)
        if "rolling_resistance" in c:
            kappa = self.number(c["rolling_resistance"], join_path(path, "rolling_resistance"), ge=0.0)
        elif "rolling_resistance" in section:
            kappa = self.number(section["rolling_resistance"], join_path(spath, "rolling_resistance"), ge=0.0)
        else:
            raise self.error("missing 'rolling_resistance' (κ_f, m·s, >= 0): set it for this contact or for "
                             "the whole section", path)
        return DynamicsContact(name=str(c.get("name", default_name)), position=position, frame=frame,
                               K_object=K_o, K_finger=K_f, force=force, rolling_resistance=kappa, path=path)

    def frame(self, c: dict, path: str) -> np.ndarray:
        n = self.b.vector(c["normal"], join_path(path, "normal"))
        t = self.b.vector(c["tangent"], join_path(path, "tangent"))
        one_spec_only(n, 1, join_path(path, "normal"), "the contact frame")
        one_spec_only(t, 1, join_path(path, "tangent"), "the contact frame")
        for v, key in ((n, "normal"), (t, "tangent")):
            if not np.linalg.norm(v) > 0:
                raise self.error("must be a nonzero vector", join_path(path, key))
        z = n / np.linalg.norm(n)
        x = t / np.linalg.norm(t)
        if abs(x @ z) > GEOMETRY_TOL:
            raise self.error(f"the tangent must be orthogonal to the normal: their unit vectors have dot product "
                             f"{x @ z:.3g} (tolerance {GEOMETRY_TOL:g})", join_path(path, "tangent"))
        x = x - (x @ z) * z  # remove the round-off left within tolerance
        x /= np.linalg.norm(x)
        return np.column_stack([x, np.cross(z, x), z])

    def curvature(self, spec, path: str, position: np.ndarray, frame: np.ndarray, is_object: bool,
                  contact_path: str | None = None) -> np.ndarray:
        if isinstance(spec, str):  # the schema allows only "flat"
            return np.zeros((2, 2))
        forms = [k for k in CURVATURE_FORMS if k in spec]
        if len(forms) != 1:
            raise self.error("give exactly one of " + ", ".join(CURVATURE_FORMS) + (
                f" (got {', '.join(forms)})" if forms else ""), path)
        form = forms[0]
        companions = {"axis": "cylinder", "direction": "principal", "center": "ellipsoid"}
        for key, owner in companions.items():
            if key in spec and form != owner:
                raise self.error(f"'{key}' goes with {owner}, not with {form}", join_path(path, key))
        fpath = join_path(path, form)
        if form == "flat":
            return np.zeros((2, 2))
        if form in ("sphere", "cylinder"):
            R = self.number(spec[form], fpath, "length")
            radius_check(self.b, fpath, R)
            if form == "sphere":
                return np.eye(2) / np.asarray(R)[..., None, None]
            axis = self.number(spec.get("axis", 0.0), join_path(path, "axis"), "angle")
            return principal_curvature_matrix(0.0, 1.0 / R, axis)
        if form == "principal":
            k = self.b.vector(spec[form], fpath)
            direction = self.number(spec.get("direction", 0.0), join_path(path, "direction"), "angle")
            return principal_curvature_matrix(k[..., 0], k[..., 1], direction)
        if form == "matrix":
            K = self.b.matrix(spec[form], fpath)
            return one_or_rows(curvature_symmetry_check(self.b, fpath, rows(K, 2)), K, 2)
        # ellipsoid
        if not is_object:
            raise self.error("the ellipsoid form describes the object's surface (its axes are in the object "
                             "frame); give the fingertip as sphere, cylinder, principal or matrix", fpath)
        axes = self.b.vector(spec[form], fpath, "length")
        center = (self.b.vector(spec["center"], join_path(path, "center"), "length") if "center" in spec
                  else np.zeros(3))
        if contact_path is not None:  # the section's shape: its surface is built one spec at a time
            one_spec_only(axes, 1, fpath, "the object's shape")
            one_spec_only(center, 1, join_path(path, "center"), "the object's shape")
        ellipsoid_checks(self.b, fpath, fpath if contact_path is None else join_path(contact_path, "position"),
                         join_path(contact_path or path.rsplit(".", 1)[0], "normal"), rows(axes, 1),
                         rows(center, 1), position, frame[:, 2])
        return ellipsoid_curvature(axes, center, position, frame)

    def shape_curvature(self, shape: dict, spath: str, position: np.ndarray, frame: np.ndarray,
                        cpath: str) -> np.ndarray:
        """The object's curvature at a contact from the section's ``shape``."""
        if "ellipsoid" in shape and "box" not in shape:
            spec = {"ellipsoid": shape["ellipsoid"], **({"center": shape["center"]} if "center" in shape else {})}
            # the checks (position on the surface, normal its normal) name the contact's fields
            return self.curvature(spec, spath, position, frame, True, contact_path=cpath)
        if "box" in shape and "ellipsoid" not in shape:
            sides = stack_last([self.number(v, join_path(join_path(spath, "box"), i), "length", gt=0.0)
                                for i, v in enumerate(shape["box"])])
            center = (self.b.vector(shape["center"], join_path(spath, "center"), "length") if "center" in shape
                      else np.zeros(3))
            one_spec_only(sides, 1, join_path(spath, "box"), "the object's shape")
            one_spec_only(center, 1, join_path(spath, "center"), "the object's shape")
            q = (position - center) / (sides / 2)
            face = int(np.argmax(np.abs(q)))
            normal = np.zeros(3)
            normal[face] = np.sign(q[face])
            if abs(abs(q[face]) - 1.0) > GEOMETRY_TOL or np.any(np.abs(np.delete(q, face)) > 1 + GEOMETRY_TOL):
                raise self.error("the contact position is not on the box's surface (shape.box)",
                                 join_path(cpath, "position"))
            if np.linalg.norm(normal - frame[:, 2]) > GEOMETRY_TOL:
                raise self.error("the contact's normal is not the box face's outward normal at the position: "
                                 f"expected [{', '.join(f'{v:g}' for v in normal)}]", join_path(cpath, "normal"))
            return np.zeros((2, 2))  # a face is flat
        raise self.error("give exactly one of ellipsoid, box", spath)

    def force(self, c: dict, path: str) -> np.ndarray:
        given = [k for k in ("force", "force_object", "normal_force") if k in c]
        if len(given) != 1:
            raise self.error("give exactly one of 'force' ([F_x, F_y, F_z] in the contact frame, N), "
                             "'force_object' (the same in the object frame) or 'normal_force' (F_n > 0, N)"
                             + (f", not {' and '.join(given)}" if given else ""), path)
        if given[0] in ("force", "force_object"):
            key = given[0]
            if "tangential_force" in c:
                raise self.error(f"'tangential_force' goes with normal_force; with '{key}' give all three "
                                 "components", join_path(path, "tangential_force"))
            F = self.b.vector(c[key], join_path(path, key))
            if key == "force_object":  # object-frame components onto (x_i, y_i, z_i): Rᵀ F_o
                F = self.frame(c, path).T @ F if F.ndim == 1 else F @ self.frame(c, path)
            push_check(self.b, path, key, rows(F, 1))
            return F
        Fn = self.number(c["normal_force"], join_path(path, "normal_force"))
        positive_checks(self.b, join_path(path, "normal_force"), np.asarray(Fn, float).reshape(-1, 1), False)
        Ft = (self.b.vector(c["tangential_force"], join_path(path, "tangential_force"))
              if "tangential_force" in c else np.zeros(2))
        return stack_last([Ft[..., 0], Ft[..., 1], -np.asarray(Fn)])


# --- the section's checks, stated once on stacks ------------------------------------------------
#
# Each takes ``rej`` — the Builder (one spec: it raises the first failure), a StackBuilder (a
# sweep: it records each point's first failure) or a Rejections — and the values at P points
# (leading axis P; 1 for a value no swept field moves), checks them with the builder's field
# path and words (the value included), and returns what the builder goes on with.


def positive_checks(rej: Rejections, path: str, values, indexed: bool = True) -> None:
    """Every entry of ``values`` (P, k) must be > 0: ``path[j]`` (or ``path`` itself when not
    ``indexed``), as the builder's number(gt=0) words it (semi-axes, solid dimensions, F_n)."""
    values = np.asarray(values, float)
    for j in range(values.shape[-1]):
        rej.check(values[:, j] > 0, join_path(path, j) if indexed else path, bound_message(values[:, j], gt=0))


def radius_check(rej: Rejections, path: str, R) -> None:
    """A sphere's or cylinder's radius R (P,) m must be nonzero (a plane is 'flat')."""
    rej.check(np.asarray(R, float) != 0, path, "the radius must be nonzero (use 'flat' for a plane)")


def curvature_symmetry_check(rej: Rejections, path: str, K) -> np.ndarray:
    """A curvature matrix K (P, 2, 2) 1/m is symmetric within SYMMETRY_RTOL of its largest
    entry; returns ½(K + Kᵀ)."""
    K = np.asarray(K, float)
    scale = np.maximum(np.max(np.abs(K), axis=(-2, -1)), 1e-300)
    rej.check(~(np.abs(K[:, 0, 1] - K[:, 1, 0]) > SYMMETRY_RTOL * scale), path,
              lambda i: f"a curvature matrix is symmetric: [0][1] = {K[i, 0, 1]:g} but [1][0] = {K[i, 1, 0]:g} 1/m")
    return 0.5 * (K + np.swapaxes(K, -1, -2))


def ellipsoid_checks(rej: Rejections, path: str, position_path: str, normal_path: str, axes, center, position,
                     normal) -> None:
    """The ellipsoid form at a contact: semi-axes (P, 3) m > 0, the position (3,) m on the
    surface about ``center`` (P, 3) m, and the contact's unit normal (3,) its outward normal
    (both within GEOMETRY_TOL)."""
    axes, center = np.asarray(axes, float), np.asarray(center, float)
    positive_checks(rej, path, axes)
    with np.errstate(divide="ignore", invalid="ignore"):  # at points already rejected
        q = position - center
        level = np.sqrt(np.sum((q / axes) ** 2, axis=-1))
        rej.check(~(np.abs(level - 1.0) > GEOMETRY_TOL), position_path,
                  lambda i: f"the contact position is not on the ellipsoid: Σ (x_i/a_i)² = {level[i] ** 2:.9g}, "
                            "expected 1")
        g = q / axes ** 2
        n = g / np.linalg.norm(g, axis=-1, keepdims=True)
        rej.check(~(np.linalg.norm(n - normal, axis=-1) > GEOMETRY_TOL), normal_path,
                  lambda i: "the contact's normal is not the ellipsoid's outward normal at the position: "
                            f"expected [{', '.join(f'{v:.9g}' for v in n[i])}]")


def relative_curvature_check(rej: Rejections, path: str, K_r) -> None:
    """K_r = K_object + K_finger (P, 2, 2) 1/m must be positive definite: one point of contact."""
    lam = np.linalg.eigvalsh(np.asarray(K_r, float))
    rej.check(lam[:, 0] > 0, path, lambda i: (
        "the relative curvature K_r = K_object + K_finger must be positive definite for a single point "
        f"of contact; its eigenvalues are {lam[i, 0]:.4g} and {lam[i, 1]:.4g} 1/m (the fingertip must be "
        "more curved than a concave object surface, and a flat finger cannot hold a flat face at a point)"))


def push_check(rej: Rejections, path: str, key: str, F) -> None:
    """The finger pushes: F_z < 0 of F (P, 3) N in C_i, given as ``key`` ('force' or
    'force_object') of the contact at ``path``."""
    Fz = np.asarray(F, float)[:, 2]
    if key == "force_object":
        rej.check(Fz < 0, join_path(path, key), lambda i: "the force must push: its component along the outward "
                                                          f"normal must be < 0 (got {Fz[i]:g} N; >= 0 would pull)")
    else:
        rej.check(Fz < 0, join_path(join_path(path, "force"), 2), lambda i: (
            "F_z must be < 0: the finger pushes on the object along the inward normal "
            f"(got F_z = {Fz[i]:g} N; F_z >= 0 would pull)"))


def inertia_checks(rej: Rejections, path: str, M) -> np.ndarray:
    """The inertia (P, 3, 3) kg·m² about the centre of mass: symmetric within SYMMETRY_RTOL of
    its largest entry, then positive definite; returns ½(M + Mᵀ)."""
    M = np.asarray(M, float)
    asym = np.abs(M - np.swapaxes(M, -1, -2))
    scale = np.max(np.abs(M), axis=(-2, -1))
    def unsymmetric(i):
        a, b = np.unravel_index(np.argmax(asym[i]), (3, 3))
        return (f"the inertia matrix must be symmetric: entry [{a}][{b}] = {M[i, a, b]:g} but "
                f"[{b}][{a}] = {M[i, b, a]:g} kg·m²")
    rej.check(np.all(asym <= SYMMETRY_RTOL * scale[:, None, None], axis=(-2, -1)), path, unsymmetric)
    Ms = 0.5 * (M + np.swapaxes(M, -1, -2))
    lam = np.linalg.eigvalsh(Ms)
    rej.check(lam[:, 0] > 0, path, lambda i: "the inertia matrix must be positive definite (kg·m² about the centre "
                                             f"of mass), its eigenvalues are {', '.join(f'{v:.4g}' for v in lam[i])}")
    return Ms
