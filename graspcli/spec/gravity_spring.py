"""The ``gravity_spring`` section: an object held in a horizontal plane by 3D virtual-spring
fingers under gravity (the ``gravity-spring`` analyzer; docs/gravity-spring.md).

Schema fragment, the analyzer's options and the builder of :class:`GravitySpringGrasp`, with
the checks JSON Schema cannot express: n ≥ 3 fingers whose contacts are not collinear, one way
of giving each contact, each initial state (displacement or force) and the centre of gravity,
a positive object mass and a vertical gravity.

Conventions (SI): contact i at p_ci = r_i [cos α_i, sin α_i, 0] in the base frame Σ_P, whose
origin is the common point C of the radial springs; spring frame g_i = R_z(α_i) (x radial,
y tangential, z vertical); δ̄_i > 0 is compression; f_i = −R_gi K_i δ̄_i is the force of the
finger on the object in Σ_P. COG p_g = r_g [sin β_g cos α_g, sin β_g sin α_g, cos β_g],
β_g the polar angle from the upward vertical +z.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from graspcli.limits import MAX_FINGERS
from graspcli.spec.fields import ANGLE, LENGTH, obj, quantity, vector
from graspcli.spec.load import join_path
from graspcli.spec.leaves import number as _number, stack_last

KEY = "gravity_spring"
#: The builder states its checks with ``b.check`` and computes on leaves that may be (P,) arrays
#: (:mod:`graspcli.spec.stack`): a sweep builds the section once for all its points.
STACKABLE = True
ANALYZER = "gravity-spring"
#: g (m/s²) when the spec gives no ``gravity``: the paper's value.
DEFAULT_G = 9.8
#: Contacts whose spread across their best-fit line is below this fraction of their extent
#: along it count as collinear.
COLLINEAR_RTOL = 1e-9

_POSITIVE_LENGTH = quantity("Length in m; > 0.", "m, cm, mm", exclusiveMinimum=0)

CONTACT = obj({
    "r": {**_POSITIVE_LENGTH, "description": "r_i: distance of the contact from the common point C of the "
          "radial springs (the origin of Σ_P), m; > 0. Give r and alpha, or point."},
    "alpha": {**ANGLE, "description": "α_i: angle of the contact from the x-axis of Σ_P, rad; also the "
              "direction of the radial spring k_x."},
    "point": vector(2, "The contact as a point [x, y] in the plane S (m), instead of r and alpha.",
                    LENGTH),
}, (), "Contact point C_i in the plane S: (r, alpha) or point, not both.")

COG = obj({
    "r": {**_POSITIVE_LENGTH, "description": "r_g: distance of the centre of gravity from C, m; > 0."},
    "alpha": {**ANGLE, "description": "α_g: azimuth of the COG from the x-axis, rad; default 0."},
    "beta": {**ANGLE, "description": "β_g: polar angle of the COG from the upward vertical +z, rad, in [0, π] "
             "(0: straight above C, π: straight below)."},
    "point": vector(3, "The COG as a point [x, y, z] in Σ_P (m), instead of r, alpha, beta.", LENGTH),
}, (), "Centre of gravity of the object: (r, alpha, beta) or point, not both.")

FINGER = obj({
    "name": {"type": "string", "minLength": 1},
    "stiffness": vector(3, "(k_x, k_y, k_z): stiffness of the radial, tangential and vertical virtual springs, "
                        "N/m; each > 0.", quantity("N/m; > 0.", exclusiveMinimum=0)),
    "contact": CONTACT,
    "displacement": {**vector(3, "δ̄_i = (δ_x, δ_y, δ_z): initial spring displacements in the spring frame, m; "
                              "> 0 is compression. [δ_x, δ_y] alone when gravity_spring.solve_delta_z is set.",
                              LENGTH), "minItems": 2},
    "force": {**vector(3, "f_i: grasping force of the finger on the object, N (in Σ_P, or in the spring "
                       "frame with force_frame: spring); δ̄_i = −K_i⁻¹ R_giᵀ f_i. [f_x, f_y] alone when "
                       "gravity_spring.solve_delta_z is set."), "minItems": 2},
    "force_frame": {"enum": ["base", "spring"], "description": "Frame of 'force': base (Σ_P, default) or "
                    "spring (x radial outward, y tangential, z up; a squeeze is [-N, 0, f_z])."},
}, ("stiffness", "contact"), "A finger: a 3D virtual linear spring at a contact point; give displacement or "
   "force, not both.")

SCHEMA = obj({
    "fingers": {"type": "array", "items": FINGER, "minItems": 3, "maxItems": MAX_FINGERS,
                "description": "n ≥ 3 fingers whose contacts are not collinear."},
    "cog": COG,
    "solve_delta_z": {"type": "boolean", "description": "Solve the vertical displacements δ_z (the least change "
                      "to the given ones, m) so that the grasp is in equilibrium at the given COG (eqs. 5–6), and "
                      "again at every β_g of the sweep. Default false: the given state must be in equilibrium."},
}, ("fingers", "cog"), "An object held in the horizontal plane S by n ≥ 3 virtual-spring fingers under gravity: "
   "the gravity-spring analyzer. The object mass m is object.mass (> 0, required); g is taken from the top-level "
   "gravity when it is given as [0, 0, -g] (g > 0; any other direction is an error), and is 9.8 m/s² when "
   "gravity is omitted.")

OPTIONS = obj({
    "sweep_points": {"type": "integer", "minimum": 2, "description": "Points of the β_g ∈ [0, π] sweep of the "
                     "smallest Hessian eigenvalue; default 181 (1° apart)."},
    "equilibrium_rtol": quantity("The force residual must be below this times the force scale (max of m g and the "
                                 "largest |f_i|, N), the moment residual below it times that scale times the "
                                 "largest of r_i, r_g; default 1e-6.", exclusiveMinimum=0),
    "eigen_rtol": quantity("A margin (Hessian eigenvalue, c̃, ẽ2 − cos β_g) within rtol of its scale counts as "
                           "zero: verdict marginal; default 1e-9.", exclusiveMinimum=0),
    "allow_unbalanced": {"type": "boolean", "description": "Analyze even when the given state is not in "
                         "equilibrium (eqs. 5–6); the Hessian (eqs. 7–10) is still that of U at u = 0. "
                         "Default false."},
}, (), "Options of the gravity-spring analyzer.")

ANALYZER_OPTIONS = {ANALYZER: OPTIONS}
DEFAULT_OPTIONS = {"sweep_points": 181, "equilibrium_rtol": 1e-6, "eigen_rtol": 1e-9, "allow_unbalanced": False}


@dataclass(frozen=True)
class SpringFinger:
    """One virtual-spring finger (paper Sec. II, Assumption 2)."""

    name: str
    r: float  # m, distance of the contact from C
    alpha: float  # rad, angle of the contact (and of the radial spring) from the x-axis
    stiffness: np.ndarray  # (3,) N/m: k_x (radial), k_y (tangential), k_z (vertical)
    displacement: np.ndarray  # (3,) m: δ̄ in the spring frame, > 0 compression (δ_z 0 when to be solved)
    # (in a stacked model, :mod:`graspcli.spec.stack`, a swept leaf carries a leading axis of P)
    given: str  # "displacement" or "force": how the spec gave the initial state
    path: str = ""


@dataclass(frozen=True)
class GravitySpringGrasp:
    """The grasp of the ``gravity_spring`` section, SI units (in a stacked model the numbers that
    depend on a swept field are (P,) arrays, the vectors (P, 3))."""

    fingers: tuple[SpringFinger, ...]
    mass: float  # kg, > 0
    g: float  # m/s², > 0; gravity is [0, 0, −g]
    cog_r: float  # m, r_g > 0
    cog_alpha: float  # rad, α_g
    cog_beta: float  # rad, β_g ∈ [0, π] from the upward vertical
    solve_delta_z: bool = False
    g_source: str = "default"  # "gravity" (from the spec) or "default" (9.8 m/s²)
    path: str = KEY

    @property
    def r(self) -> np.ndarray:
        return np.array([f.r for f in self.fingers])

    @property
    def alpha(self) -> np.ndarray:
        return np.array([f.alpha for f in self.fingers])

    @property
    def stiffness(self) -> np.ndarray:
        return np.array([f.stiffness for f in self.fingers])

    @property
    def displacement(self) -> np.ndarray:
        return np.array([f.displacement for f in self.fingers])


def build_options(b, name: str, opts: dict, path: str) -> dict:
    """Options of the gravity-spring analyzer with expressions evaluated and defaults filled in."""
    out = dict(DEFAULT_OPTIONS)
    out.update(opts)
    for key in ("equilibrium_rtol", "eigen_rtol"):
        if key in opts:
            out[key] = b.number(opts[key], join_path(path, key), gt=0.0)
    return out


def build(b, p: dict, path: str, common: dict) -> GravitySpringGrasp:
    """The validated grasp; ``common`` holds the spec's ``gravity`` and ``object``."""
    raw = b.doc.data if isinstance(b.doc.data, dict) else {}
    mass = _mass(b, raw, common["object"])
    g, g_source = _gravity(b, raw, common["gravity"])
    if common["object"].com is not None:
        raise b.error("the gravity-spring model takes the centre of gravity from gravity_spring.cog; remove "
                      "object.com", "object.com")
    solve = bool(p.get("solve_delta_z", False))
    fpath = join_path(path, "fingers")
    fingers, names = [], set()
    for i, f in enumerate(p["fingers"]):
        finger = _finger(b, f, join_path(fpath, i), str(i + 1), solve)
        if finger.name in names:
            raise b.error(f"duplicate finger name {finger.name!r}", join_path(join_path(fpath, i), "name"))
        names.add(finger.name)
        fingers.append(finger)
    _check_not_collinear(b, fingers, fpath)
    r_g, a_g, b_g = _cog(b, p["cog"], join_path(path, "cog"))
    return GravitySpringGrasp(fingers=tuple(fingers), mass=mass, g=g, cog_r=r_g, cog_alpha=a_g, cog_beta=b_g,
                              solve_delta_z=solve, g_source=g_source, path=path)


def _mass(b, raw: dict, body) -> float:
    given = isinstance(raw.get("object"), dict) and "mass" in raw["object"]
    if not given:
        raise b.error("the gravity-spring model needs the object's mass: set object.mass (kg, > 0)",
                      "object" if "object" in raw else "gravity_spring")
    mass_check(b, body.mass)
    return body.mass if np.ndim(body.mass) else float(body.mass)


def _gravity(b, raw: dict, gravity: np.ndarray) -> tuple[float, str]:
    if "gravity" not in raw:
        return DEFAULT_G, "default"
    gv = np.asarray(gravity, float)
    expected = "expected [0, 0, -g] with g > 0 (gravity perpendicular to the grasp plane S), or omit gravity for " \
               f"g = {DEFAULT_G:g} m/s²"
    if gv.shape[-1:] != (3,):
        raise b.error(f"the gravity-spring model needs a 3-component gravity: {expected}; got {gv.tolist()}",
                      "gravity")
    g = -gv[..., 2]
    b.check((g > 0) & ~(np.abs(gv[..., 0]) > 1e-12 * g) & ~(np.abs(gv[..., 1]) > 1e-12 * g), "gravity",
            lambda i: f"{expected}; got {np.reshape(gv, (-1, 3))[i].tolist()}")
    return (g if g.ndim else float(g)), "gravity"


def _finger(b, f: dict, path: str, default_name: str, solve: bool) -> SpringFinger:
    k = stack_last([b.number(v, join_path(join_path(path, "stiffness"), j), gt=0.0)
                    for j, v in enumerate(f["stiffness"])])
    r, alpha = _contact(b, f["contact"], join_path(path, "contact"))
    has_d, has_f = "displacement" in f, "force" in f
    if has_d and has_f:
        raise b.error("give the initial state as 'displacement' (δ̄_i, m) or as 'force' (f_i, N), not both", path)
    if not (has_d or has_f):
        raise b.error("missing the initial state: give 'displacement' (δ̄_i, m) or 'force' (f_i, N)", path)
    if "force_frame" in f and not has_f:
        raise b.error("'force_frame' applies to 'force' only", join_path(path, "force_frame"))
    key = "displacement" if has_d else "force"
    kpath = join_path(path, key)
    values = f[key]
    if len(values) == 2 and not solve:
        raise b.error(f"expected [{'δ_x, δ_y, δ_z' if has_d else 'f_x, f_y, f_z'}] (3 items), got 2; or set "
                      "gravity_spring.solve_delta_z: true to solve the vertical part for equilibrium", kpath)
    v = stack_last([b.number(item, join_path(kpath, j), "length" if has_d else None)
                    for j, item in enumerate(values)] + [0.0] * (3 - len(values)))
    if has_d:
        delta = v
    else:
        local = v if f.get("force_frame", "base") == "spring" else np.einsum("...ji,...j->...i", rz(alpha), v)
        delta = -local / k  # f = −R_g K δ̄  ⇒  δ̄ = −K⁻¹ R_gᵀ f
        if len(values) == 2:
            delta[..., 2] = 0.0  # solved later
    return SpringFinger(name=str(f.get("name", default_name)), r=r, alpha=alpha, stiffness=k,
                        displacement=delta, given=key, path=path)


def _contact(b, c: dict, path: str) -> tuple[float, float]:
    polar = [key for key in ("r", "alpha") if key in c]
    if "point" in c:
        if polar:
            raise b.error("give the contact as r and alpha or as point, not both", path)
        x, y = (b.number(v, join_path(join_path(path, "point"), j), "length") for j, v in enumerate(c["point"]))
        r = np.hypot(x, y)
        b.check(r > 0, join_path(path, "point"),
                "the contact must not be at the common point C of the radial springs (r_i > 0)")
        return _number(r), _number(np.arctan2(y, x))
    if len(polar) != 2:
        missing = "alpha" if "r" in c else "r"
        raise b.error(f"missing {missing!r}: give the contact as r and alpha, or as point [x, y]", path)
    return (b.number(c["r"], join_path(path, "r"), "length", gt=0.0),
            b.number(c["alpha"], join_path(path, "alpha"), "angle"))


def _cog(b, c: dict, path: str) -> tuple[float, float, float]:
    polar = [key for key in ("r", "alpha", "beta") if key in c]
    if "point" in c:
        if polar:
            raise b.error("give the centre of gravity as (r, alpha, beta) or as point, not both", path)
        p = b.vector(c["point"], join_path(path, "point"), "length")
        r = np.linalg.norm(p, axis=-1)
        b.check(r > 0, join_path(path, "point"), "the centre of gravity must not be at C (r_g > 0)")
        rho = np.hypot(p[..., 0], p[..., 1])
        alpha = np.where(rho > 0, np.arctan2(p[..., 1], p[..., 0]), 0.0)
        return _number(r), _number(alpha), _number(np.arctan2(rho, p[..., 2]))
    for key in ("r", "beta"):
        if key not in c:
            raise b.error(f"missing {key!r}: give the centre of gravity as r, beta (and alpha) or as point [x, y, z]",
                          path)
    r = b.number(c["r"], join_path(path, "r"), "length", gt=0.0)
    beta = b.number(c["beta"], join_path(path, "beta"), "angle")
    beta_check(b, join_path(path, "beta"), beta)
    alpha = b.number(c.get("alpha", 0.0), join_path(path, "alpha"), "angle")
    return r, alpha, _number(np.clip(beta, 0.0, math.pi))


def _check_not_collinear(b, fingers: list[SpringFinger], path: str) -> None:
    r, alpha = stack_last([f.r for f in fingers]), stack_last([f.alpha for f in fingers])
    if r.ndim > 1 or alpha.ndim > 1:  # swept contacts: judged on the points the earlier checks accept
        collinear_check(b, path, r, alpha, where=b.valid)
    else:
        collinear_check(b, path, r, alpha)


# --- the section's checks on stacks (the builder is a stack of one; sweeps use them as masks) ---

#: The builder's slack on 0 ≤ β_g ≤ π.
BETA_SLACK = 1e-12


def mass_check(rej, mass):
    """The object's mass (kg) must be > 0: M = r_g m g normalises the Hessian."""
    m = np.atleast_1d(np.asarray(mass, float))
    rej.check(m > 0, "object.mass", lambda i: f"must be > 0 for the gravity-spring model (M = r_g m g normalises "
                                               f"the Hessian), got {m[i if m.size > 1 else 0]:g} kg")
    return rej


def beta_check(rej, path: str, beta):
    """0 ≤ β_g ≤ π (rad) within BETA_SLACK: the polar angle from the upward vertical."""
    v = np.atleast_1d(np.asarray(beta, float))
    rej.check((v >= -BETA_SLACK) & (v <= math.pi + BETA_SLACK), path,
              lambda i: f"β_g is the polar angle from the upward vertical: expected 0 ≤ β_g ≤ π, got "
                        f"{v[i if v.size > 1 else 0]:g} rad")
    return rej


def collinear_check(rej, path: str, r, alpha, where=None):
    """The n ≥ 3 contacts (polar r (P, n) m, α (P, n) rad) must not lie on one line: the vertical
    forces could not balance a moment about it. ``where``: the points to judge (default all)."""
    r, alpha = np.broadcast_arrays(np.atleast_2d(r), np.atleast_2d(alpha))
    sel = np.arange(r.shape[0]) if where is None else np.flatnonzero(where)
    ok = np.ones(r.shape[0], dtype=bool)
    if sel.size:
        xy = np.stack([r[sel] * np.cos(alpha[sel]), r[sel] * np.sin(alpha[sel])], axis=-1)
        s = np.linalg.svd(xy - xy.mean(axis=-2, keepdims=True), compute_uv=False)
        ok[sel] = s[:, -1] > COLLINEAR_RTOL * s[:, 0]
    rej.check(ok, path, "the contacts are collinear: the vertical forces cannot balance a moment about their "
                        "line (expected n ≥ 3 contacts not on one line)")
    return rej


def rz(alpha) -> np.ndarray:
    """R_z(α): the spring frame g_i in Σ_P, (..., 3, 3) for α (...,) rad.

    >>> np.round(rz(np.pi / 2), 12).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    c, s = np.cos(alpha), np.sin(alpha)
    zero, one = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, -s, zero], -1), np.stack([s, c, zero], -1), np.stack([zero, zero, one], -1)], -2)
