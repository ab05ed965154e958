"""The ``contact_dynamics`` spec section: curvature and inertia forms against independent
computations, frames, the common ``object.inertia``, and bad input as one-line errors naming
the field path with exit status 2 (through ``graspcli.cli.run``)."""

from __future__ import annotations

import copy
import io

import numpy as np
import pytest
import yaml
from rich.console import Console

from graspcli.cli import Environment, run
from graspcli.errors import SpecError
from graspcli.spec import load_spec
from graspcli.spec.contact_dynamics import ellipsoid_curvature
from conftest import SPECS

CUBE = SPECS / "contact_dynamics_example6_cube.yaml"
ELLIPSOID = SPECS / "contact_dynamics_example5_ellipsoid.yaml"


def base(path=CUBE) -> dict:
    return yaml.safe_load(path.read_text())


def build(data: dict):
    return load_spec("<test>", text=yaml.safe_dump(data, sort_keys=False)).sections["contact_dynamics"]


def with_curvature(object_curvature, finger_curvature="flat", tangent=(0, 1, 0)) -> dict:
    data = base()
    c = data["contact_dynamics"]["contacts"][0]
    c["object_curvature"], c["finger_curvature"], c["tangent"] = object_curvature, finger_curvature, list(tangent)
    return data


# --- curvature forms ----------------------------------------------------------------------


def test_sphere_cylinder_principal_matrix_and_flat_forms():
    K = lambda form: build(with_curvature(form, {"sphere": 0.01})).contacts[0].K_object
    np.testing.assert_allclose(K({"sphere": "20 mm"}), np.eye(2) * 50, rtol=1e-15)
    np.testing.assert_allclose(K({"sphere": -0.05}), -np.eye(2) * 20, rtol=1e-15)
    np.testing.assert_array_equal(K("flat"), np.zeros((2, 2)))
    np.testing.assert_array_equal(K({"flat": True}), np.zeros((2, 2)))
    np.testing.assert_allclose(K({"matrix": [[30, 4], [4, 10]]}), [[30, 4], [4, 10]])
    phi = 0.6
    axis = np.array([np.cos(phi), np.sin(phi)])
    across = np.array([-np.sin(phi), np.cos(phi)])
    cyl = K({"cylinder": 0.04, "axis": phi})
    assert abs(axis @ cyl @ axis) < 1e-14 and across @ cyl @ across == pytest.approx(25.0, rel=1e-14)
    pr = K({"principal": [40, -5], "direction": "30 deg"})
    d = np.array([np.cos(np.pi / 6), np.sin(np.pi / 6)])
    np.testing.assert_allclose(pr @ d, 40 * d, atol=1e-13)
    np.testing.assert_allclose(np.linalg.eigvalsh(pr), [-5, 40], rtol=1e-14)


def test_ellipsoid_curvature_equals_the_finite_difference_of_the_normal():
    """Δn = K Δs (eq. 1) along two surface curves of a parametrised ellipsoid, central differences."""
    axes = np.array([0.03, 0.04, 0.05])
    point = lambda u, v: axes * np.array([np.cos(u) * np.cos(v), np.sin(u) * np.cos(v), np.sin(v)])

    def normal(u, v):
        g = point(u, v) / axes ** 2
        return g / np.linalg.norm(g)

    for u, v in ((0.4, 0.3), (2.0, -1.0), (-2.8, 0.7)):
        n = normal(u, v)
        t = np.cross(n, [0.2, 0.9, -0.4])
        t /= np.linalg.norm(t)
        C = np.column_stack([t, np.cross(n, t), n])
        h = 1e-5
        ds = np.column_stack([(point(u + h, v) - point(u - h, v)), (point(u, v + h) - point(u, v - h))])
        dn = np.column_stack([(normal(u + h, v) - normal(u - h, v)), (normal(u, v + h) - normal(u, v - h))])
        K_fd = (C[:, :2].T @ dn) @ np.linalg.inv(C[:, :2].T @ ds)
        K = ellipsoid_curvature(axes, np.zeros(3), point(u, v), C)
        np.testing.assert_allclose(K, K_fd, rtol=1e-7, atol=1e-7 * np.max(np.abs(K)))


def test_ellipsoid_form_at_the_vertex_gives_a_over_b_squared_not_one_over_b():
    """Erratum of Example 5: the principal curvatures at (a, 0, 0) are a/b² and a/c²."""
    sec = build(base(ELLIPSOID))
    np.testing.assert_allclose(sec.contacts[0].K_object, np.diag([0.03 / 0.04 ** 2, 0.03 / 0.05 ** 2]), rtol=1e-14)


def test_ellipsoid_form_with_a_center():
    data = with_curvature({"ellipsoid": [0.02, 0.03, 0.04], "center": [0.005, 0, 0]})
    data["contact_dynamics"]["contacts"][0]["position"] = [0.025, 0, 0]
    np.testing.assert_allclose(build(data).contacts[0].K_object, np.diag([0.02 / 0.03 ** 2, 0.02 / 0.04 ** 2]))


def test_contact_frame_is_normal_tangent_and_their_cross_product_normalised():
    data = base()
    c = data["contact_dynamics"]["contacts"][1]
    c["normal"], c["tangent"] = [-3, 0, 0], [0, 0, 2]
    frame = build(data).contacts[1].frame
    np.testing.assert_allclose(frame, [[0, 0, -1], [0, 1, 0], [1, 0, 0]], atol=1e-15)


def test_force_forms():
    data = base()
    c = data["contact_dynamics"]["contacts"][0]
    c["tangential_force"] = [0.5, -0.25]
    np.testing.assert_array_equal(build(data).contacts[0].force, [0.5, -0.25, -4.0])
    del c["normal_force"], c["tangential_force"]
    c["force"] = [0.1, 0.2, -3]
    np.testing.assert_array_equal(build(data).contacts[0].force, [0.1, 0.2, -3])


# --- inertia --------------------------------------------------------------------------------


def quadrature_inertia_of_ellipsoid(axes, mass, n=8):
    """∫ ρ (|x|² I − x xᵀ) dV by Gauss–Legendre in r, cos θ and the trapezoid rule in φ."""
    x, w = np.polynomial.legendre.leggauss(n)
    r, wr = 0.5 * (x + 1), 0.5 * w
    phi = np.linspace(0, 2 * np.pi, 2 * n, endpoint=False)
    R, Ct, P = np.meshgrid(r, x, phi, indexing="ij")
    W = (wr[:, None, None] * w[None, :, None] * np.full(phi.shape, 2 * np.pi / phi.size)) * R ** 2
    St = np.sqrt(1 - Ct ** 2)
    pts = np.stack([axes[0] * R * St * np.cos(P), axes[1] * R * St * np.sin(P), axes[2] * R * Ct], -1)
    volume = 4 / 3 * np.pi * np.prod(axes)
    rho = mass / volume
    jac = np.prod(axes)
    pts, W = pts.reshape(-1, 3), W.ravel()
    second = np.einsum("ni,nj,n->ij", pts, pts, W) * jac * rho
    return np.trace(second) * np.eye(3) - second


def test_solid_inertia_forms_against_quadrature_and_the_box_formula():
    data = base()
    data["contact_dynamics"]["inertia"] = {"ellipsoid": [0.03, 0.04, 0.05], "mass": 0.2}
    np.testing.assert_allclose(build(data).inertia, quadrature_inertia_of_ellipsoid(np.array([0.03, 0.04, 0.05]), 0.2),
                               rtol=1e-12, atol=1e-18)
    data["contact_dynamics"]["inertia"] = {"box": [0.01, 0.02, 0.03], "mass": 1.2}
    n = 40  # midpoint rule is exact for the quadratic integrand up to O(h²): use the closed sum
    g = [(np.arange(n) + 0.5) / n * L - L / 2 for L in (0.01, 0.02, 0.03)]
    X, Y, Z = np.meshgrid(*g, indexing="ij")
    Ixx = 1.2 * np.mean(Y ** 2 + Z ** 2)
    assert build(data).inertia[0, 0] == pytest.approx(Ixx, rel=1e-3)
    data["contact_dynamics"]["inertia"] = {"principal": [1e-4, 2e-4, 3e-4]}
    np.testing.assert_array_equal(build(data).inertia, np.diag([1e-4, 2e-4, 3e-4]))


def test_common_object_inertia_is_used_when_the_section_gives_none():
    data = base()
    del data["contact_dynamics"]["inertia"]
    data["object"] = {"mass": 0.1, "inertia": [[4e-5, 0, 0], [0, 5e-5, 0], [0, 0, 6e-5]], "com": [0.001, 0, 0]}
    sec = build(data)
    assert sec.inertia_source == "object.inertia"
    np.testing.assert_array_equal(sec.inertia, np.diag([4e-5, 5e-5, 6e-5]))
    np.testing.assert_array_equal(sec.center_of_mass, [0.001, 0, 0])
    data["object"]["mass"] = 0.3
    data["contact_dynamics"]["inertia"] = {"box": [0.05, 0.05, 0.05]}  # mass from object.mass
    assert build(data).inertia[0, 0] == pytest.approx(0.3 * 2 * 0.05 ** 2 / 12, rel=1e-14)
    assert build(data).inertia_source == "contact_dynamics.inertia"


# --- bad input through the CLI --------------------------------------------------------------


def call(tmp_path, data) -> tuple[int, str]:
    spec = tmp_path / "spec.yaml"
    spec.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    env = Environment(stdout=Console(file=io.StringIO(), width=200, color_system=None),
                      stderr=Console(file=io.StringIO(), width=200, color_system=None))
    code = run(["analyze", str(spec), "-o", str(tmp_path / "out.h5")], env)
    stderr = env.stderr.file.getvalue()
    assert stderr.startswith(f"error: {spec}") and "Traceback" not in stderr and len(stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out.h5").exists()
    return code, stderr


def mutate(fn, path=CUBE):
    data = base(path)
    fn(data["contact_dynamics"], data)
    return data


def _set(d, key, value):
    d[key] = value


C0 = "contact_dynamics.contacts[0]"
BAD = {
    "one contact": (lambda s, d: s["contacts"].pop(), "contact_dynamics.contacts", "exactly 2"),
    "three contacts": (lambda s, d: s["contacts"].append(copy.deepcopy(s["contacts"][0])),
                       "contact_dynamics.contacts", "exactly 2"),
    "K_r not positive definite (concave object)": (
        lambda s, d: _set(s["contacts"][0], "object_curvature", {"sphere": -0.02}),
        f"{C0}.finger_curvature", "positive definite"),
    "K_r singular (flat on flat)": (lambda s, d: _set(s["contacts"][0], "finger_curvature", "flat"),
                                    f"{C0}.finger_curvature", "positive definite"),
    "K_r indefinite (matrix)": (lambda s, d: _set(s["contacts"][0], "object_curvature", {"matrix": [[10, 0], [0, -50]]}),
                                f"{C0}.finger_curvature", "positive definite"),
    "inertia not positive definite": (lambda s, d: _set(s, "inertia", [[1e-4, 0, 0], [0, -1e-4, 0], [0, 0, 1e-4]]),
                                      "contact_dynamics.inertia", "positive definite"),
    "inertia not symmetric": (lambda s, d: _set(s, "inertia", [[1e-4, 2e-5, 0], [0, 1e-4, 0], [0, 0, 1e-4]]),
                              "contact_dynamics.inertia", "symmetric"),
    "principal moments not positive": (lambda s, d: _set(s, "inertia", {"principal": [1e-4, 0, 1e-4]}),
                                       "contact_dynamics.inertia", "positive definite"),
    "object.inertia not positive definite": (
        lambda s, d: (s.pop("inertia"), _set(d, "object", {"inertia": [[1, 2, 0], [2, 1, 0], [0, 0, 1]]})),
        "object.inertia", "positive definite"),
    "object.inertia planar": (lambda s, d: (s.pop("inertia"), _set(d, "object", {"inertia": 0.1})),
                              "object.inertia", "3×3"),
    "no inertia": (lambda s, d: s.pop("inertia"), "contact_dynamics", "inertia"),
    "pulling force": (lambda s, d: (s["contacts"][0].pop("normal_force"), _set(s["contacts"][0], "force", [0, 0, 4])),
                      f"{C0}.force[2]", "F_z must be < 0"),
    "zero normal force component": (
        lambda s, d: (s["contacts"][0].pop("normal_force"), _set(s["contacts"][0], "force", [0.5, 0, 0])),
        f"{C0}.force[2]", "F_z must be < 0"),
    "negative normal_force": (lambda s, d: _set(s["contacts"][0], "normal_force", -4), f"{C0}.normal_force", "> 0"),
    "negative normal_force expression": (lambda s, d: _set(s["contacts"][0], "normal_force", "-2*2"),
                                         f"{C0}.normal_force", "> 0"),
    "negative rolling resistance": (lambda s, d: _set(s, "rolling_resistance", -0.001),
                                    "contact_dynamics.rolling_resistance", ">= 0"),
    "negative rolling resistance expression": (lambda s, d: _set(s["contacts"][1], "rolling_resistance", "-1/1000"),
                                               "contact_dynamics.contacts[1].rolling_resistance", ">= 0"),
    "missing rolling resistance": (lambda s, d: s.pop("rolling_resistance"), C0, "rolling_resistance"),
    "tangent not orthogonal": (lambda s, d: _set(s["contacts"][0], "tangent", [0.1, 1, 0]), f"{C0}.tangent",
                               "orthogonal"),
    "zero normal": (lambda s, d: _set(s["contacts"][0], "normal", [0, 0, 0]), f"{C0}.normal", "nonzero"),
    "two curvature forms": (lambda s, d: _set(s["contacts"][0], "finger_curvature", {"sphere": 0.03, "matrix": [[1, 0], [0, 1]]}),
                            f"{C0}.finger_curvature", "exactly one"),
    "misspelt form": (lambda s, d: _set(s["contacts"][0], "finger_curvature", {"spere": 0.03}),
                      f"{C0}.finger_curvature.spere", "did you mean 'sphere'"),
    "misspelt flat": (lambda s, d: _set(s["contacts"][0], "object_curvature", "flatt"), f"{C0}.object_curvature", "flat"),
    "axis without cylinder": (lambda s, d: _set(s["contacts"][0], "finger_curvature", {"sphere": 0.03, "axis": 1}),
                              f"{C0}.finger_curvature.axis", "cylinder"),
    "ellipsoid fingertip": (lambda s, d: _set(s["contacts"][0], "finger_curvature", {"ellipsoid": [0.01, 0.01, 0.01]}),
                            f"{C0}.finger_curvature.ellipsoid", "object"),
    "off the ellipsoid": (lambda s, d: _set(s["contacts"][0], "object_curvature", {"ellipsoid": [0.03, 0.04, 0.05]}),
                          f"{C0}.object_curvature.ellipsoid", "not on the ellipsoid"),
    "unbalanced": (lambda s, d: _set(s["contacts"][0], "normal_force", 5), "contact_dynamics.contacts",
                   "not in equilibrium"),
    "force and normal_force": (lambda s, d: _set(s["contacts"][0], "force", [0, 0, -4]), C0, "exactly one"),
    "duplicate names": (lambda s, d: _set(s["contacts"][1], "name", "right"), "contact_dynamics.contacts[1].name",
                        "duplicate"),
}


@pytest.mark.parametrize("kind", list(BAD))
def test_bad_input_is_a_one_line_error_naming_the_field_with_exit_2(tmp_path, kind):
    fn, path, fragment = BAD[kind]
    code, stderr = call(tmp_path, mutate(fn))
    assert code == 2, stderr
    assert f": {path}: " in stderr, stderr
    assert fragment in stderr, stderr


def test_wrong_ellipsoid_normal_names_the_normal_and_the_expected_one(tmp_path):
    def fn(s, d):
        s["contacts"][0]["normal"] = [1, 0.01, 0]
        s["contacts"][0]["tangent"] = [-0.01, 1, 0]
    code, stderr = call(tmp_path, mutate(fn, ELLIPSOID))
    assert code == 2 and f": {C0}.normal: " in stderr and "expected [1, 0, 0]" in stderr


def test_unbalanced_grasp_runs_when_allowed(tmp_path):
    data = mutate(lambda s, d: _set(s["contacts"][0], "normal_force", 5))
    data["analyses"] = {"contact-dynamics": {"allow_unbalanced": True}}
    spec = tmp_path / "u.yaml"
    spec.write_text(yaml.safe_dump(data))
    env = Environment(stdout=Console(file=io.StringIO(), width=200, color_system=None),
                      stderr=Console(file=io.StringIO(), width=200, color_system=None))
    assert run(["analyze", str(spec)], env) == 0
    assert "equilibrium" in env.stdout.file.getvalue()


def test_inertia_may_be_written_as_its_diagonal():
    import numpy as np

    from graspcli.spec import load_spec

    path = SPECS / "contact_dynamics_example5_ellipsoid.yaml"
    data = yaml.safe_load(path.read_text())
    m, (a, b, c) = 0.2, (0.03, 0.04, 0.05)
    data["contact_dynamics"]["inertia"] = [m / 5 * (b**2 + c**2), m / 5 * (a**2 + c**2), m / 5 * (a**2 + b**2)]
    diagonal = load_spec("variant.yaml", text=yaml.safe_dump(data, sort_keys=False)).sections["contact_dynamics"]
    solid = load_spec(str(path)).sections["contact_dynamics"]
    np.testing.assert_allclose(diagonal.inertia, solid.inertia, rtol=1e-15)
    assert diagonal.inertia_source == "contact_dynamics.inertia"


# --- the object's shape given once, forces in object-frame components ---------------------

def _shape_variant(name: str, shape: dict) -> dict:
    data = yaml.safe_load((SPECS / name).read_text())
    section = data["contact_dynamics"]
    del section["inertia"]
    section["shape"] = shape
    for c in section["contacts"]:
        del c["object_curvature"]
    return data


def _load(data: dict):
    return load_spec("variant.yaml", text=yaml.safe_dump(data, sort_keys=False, allow_unicode=True))


@pytest.mark.parametrize("name, shape", [
    ("contact_dynamics_example5_ellipsoid.yaml", {"ellipsoid": ["30 mm", "40 mm", "50 mm"], "mass": 0.2}),
    ("contact_dynamics_example6_cube.yaml", {"box": ["50 mm", "50 mm", "50 mm"], "mass": 0.1}),
])
def test_a_shape_given_once_gives_the_contacts_curvature_and_the_inertia(name, shape):
    import numpy as np

    from graspcli.pipeline import analyze

    given = load_spec(str(SPECS / name))
    once = _load(_shape_variant(name, shape))
    a, b = given.sections["contact_dynamics"], once.sections["contact_dynamics"]
    np.testing.assert_allclose(b.inertia, a.inertia, rtol=1e-15)
    for ca, cb in zip(a.contacts, b.contacts):
        np.testing.assert_allclose(cb.K_object, ca.K_object, rtol=1e-15, atol=1e-15)
    assert b.inertia_source == "contact_dynamics.shape"
    ra, rb = analyze(given)["contact-dynamics"], analyze(once)["contact-dynamics"]
    assert rb.attrs["margin"] == pytest.approx(ra.attrs["margin"], rel=1e-12)
    assert rb.attrs["verdict"] == ra.attrs["verdict"]


def test_a_contact_off_the_shape_is_an_error_naming_its_position():
    data = _shape_variant("contact_dynamics_example5_ellipsoid.yaml", {"ellipsoid": ["30 mm", "40 mm", "50 mm"]})
    data["object"] = {"mass": 0.2}
    data["contact_dynamics"]["contacts"][0]["position"] = ["31 mm", 0, 0]
    with pytest.raises(SpecError, match="not on the ellipsoid") as exc:
        _load(data)
    assert exc.value.path == "contact_dynamics.contacts[0].position"


def test_without_shape_or_object_curvature_the_error_says_to_give_either():
    data = yaml.safe_load((SPECS / "contact_dynamics_example5_ellipsoid.yaml").read_text())
    del data["contact_dynamics"]["contacts"][1]["object_curvature"]
    with pytest.raises(SpecError, match="missing 'object_curvature'.*contact_dynamics.shape") as exc:
        _load(data)
    assert exc.value.path == "contact_dynamics.contacts[1]"


def test_force_in_object_frame_components_is_turned_into_the_contact_frame():
    import numpy as np

    data = yaml.safe_load((SPECS / "contact_dynamics_example5_ellipsoid.yaml").read_text())
    right, left = data["contact_dynamics"]["contacts"]
    del right["normal_force"], left["normal_force"]
    right["force_object"] = [-5, "0.5", "0.25"]   # pushes along −x, with a tangential part
    left["force_object"] = [5, "-0.5", "-0.25"]
    model = _load(data).sections["contact_dynamics"]
    for c, Fo in zip(model.contacts, ([-5, 0.5, 0.25], [5, -0.5, -0.25])):
        np.testing.assert_allclose(c.frame @ c.force, Fo, rtol=1e-15)  # back in object components
        assert c.force[2] == pytest.approx(-5.0)
    np.testing.assert_allclose(model.contacts[0].force, [0.5, 0.25, -5.0])  # C_1: x = +y, y = +z, z = +x


def test_force_object_that_pulls_or_comes_with_normal_force_is_an_error():
    data = yaml.safe_load((SPECS / "contact_dynamics_example5_ellipsoid.yaml").read_text())
    right = data["contact_dynamics"]["contacts"][0]
    right["force_object"] = [5, 0, 0]
    with pytest.raises(SpecError, match="not normal_force and force_object|not force_object and normal_force"):
        _load(data)
    del right["normal_force"]
    with pytest.raises(SpecError, match="must push") as exc:
        _load(data)
    assert exc.value.path == "contact_dynamics.contacts[0].force_object"
