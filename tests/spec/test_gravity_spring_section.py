"""The ``gravity_spring`` spec section: values and conversions, the g and mass rules, and one
clear error with its field path per kind of mistake."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml

from graspcli.errors import SpecError
from graspcli.spec import load_spec
from conftest import mutate


def base() -> dict:
    """Three fingers at 0°, 120°, 240°, equal radial squeeze; δ_z solved for equilibrium."""
    return {
        "format_version": 1, "name": "gs",
        "object": {"mass": 2.0},
        "gravity_spring": {
            "solve_delta_z": True,
            "cog": {"r": 0.04, "alpha": 0, "beta": "150 deg"},
            "fingers": [
                {"name": f"f{i}", "stiffness": [800, 400, 1000], "contact": {"r": 0.05, "alpha": f"{120 * i} deg"},
                 "displacement": ["5 mm", 0]} for i in range(3)],
        },
    }


def load(data: dict):
    return load_spec("gs.yaml", text=yaml.safe_dump(data, sort_keys=False, allow_unicode=True))


def model(data: dict):
    return load(data).sections["gravity_spring"]


def test_section_values_are_converted_to_si():
    g = model(base())
    assert [f.name for f in g.fingers] == ["f0", "f1", "f2"]
    np.testing.assert_allclose(g.alpha, np.radians([0, 120, 240]), rtol=1e-15)
    np.testing.assert_allclose(g.displacement, [[0.005, 0, 0]] * 3, rtol=1e-15)
    assert (g.cog_r, g.cog_alpha) == (0.04, 0.0) and g.cog_beta == pytest.approx(5 * math.pi / 6, rel=1e-15)
    assert g.mass == 2.0 and g.solve_delta_z is True


def test_g_is_9_8_when_gravity_is_omitted_and_taken_from_a_vertical_gravity_vector():
    assert (model(base()).g, model(base()).g_source) == (9.8, "default")
    data = base()
    data["gravity"] = [0, 0, -9.81]
    assert (model(data).g, model(data).g_source) == (9.81, "gravity")


def test_contact_and_cog_points_convert_to_polar_form():
    data = base()
    data["gravity_spring"]["fingers"][1]["contact"] = {"point": [-0.03, "40 mm"]}
    data["gravity_spring"]["cog"] = {"point": [0.01, -0.01, -0.02]}
    g = model(data)
    assert g.fingers[1].r == pytest.approx(0.05, rel=1e-15)
    assert g.fingers[1].alpha == pytest.approx(math.atan2(0.04, -0.03), rel=1e-15)
    p = g.cog_r * np.array([math.sin(g.cog_beta) * math.cos(g.cog_alpha),
                            math.sin(g.cog_beta) * math.sin(g.cog_alpha), math.cos(g.cog_beta)])
    np.testing.assert_allclose(p, [0.01, -0.01, -0.02], rtol=1e-14, atol=1e-17)
    data["gravity_spring"]["cog"] = {"point": [0, 0, -0.02]}  # on the axis: α_g = 0, β_g = π
    g = model(data)
    assert (g.cog_r, g.cog_alpha, g.cog_beta) == (0.02, 0.0, math.pi)


def test_forces_become_displacements_in_either_frame():
    data = base()
    f = data["gravity_spring"]["fingers"]
    f[1] = {**f[1], "force": [1.0, 2.0, 3.0]}
    del f[1]["displacement"]
    f[2] = {**f[2], "force": [-4.0, 0.5, 1.0], "force_frame": "spring"}
    del f[2]["displacement"]
    data["gravity_spring"]["solve_delta_z"] = False
    f[0]["displacement"] = [0.005, 0, 0]
    g = model(data)
    a = 2 * math.pi / 3
    R = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    k = np.array([800.0, 400.0, 1000.0])
    np.testing.assert_allclose(g.fingers[1].displacement, -(R.T @ [1.0, 2.0, 3.0]) / k, rtol=1e-13)
    np.testing.assert_allclose(g.fingers[2].displacement, -np.array([-4.0, 0.5, 1.0]) / k, rtol=1e-15)
    assert [fi.given for fi in g.fingers] == ["displacement", "force", "force"]


GS = ["gravity_spring"]
F = GS + ["fingers"]
COLLINEAR = [{"name": f"f{i}", "stiffness": [800, 400, 1000], "contact": {"point": [0.05 * (i - 1), 0.02]},
              "displacement": [0.001, 0]} for i in range(3)]
CASES = [
    # (what, path in data, new value, expected field path, fragment of the message)
    ("n < 3", F, None, "gravity_spring.fingers", "at least 3"),
    ("collinear contacts", F, COLLINEAR, "gravity_spring.fingers", "collinear"),
    ("zero stiffness", F + [1, "stiffness", 2], 0, "gravity_spring.fingers[1].stiffness[2]", "must be > 0"),
    ("negative stiffness expression", F + [1, "stiffness", 0], "-2*400", "gravity_spring.fingers[1].stiffness[0]",
     "must be > 0"),
    ("r_g = 0", GS + ["cog", "r"], 0, "gravity_spring.cog.r", "must be > 0"),
    ("r_g < 0 expression", GS + ["cog", "r"], "-3 cm", "gravity_spring.cog.r", "must be > 0"),
    ("COG at C", GS + ["cog"], {"point": [0, 0, 0]}, "gravity_spring.cog.point", "r_g > 0"),
    ("COG both ways", GS + ["cog", "point"], [0, 0, -0.02], "gravity_spring.cog", "not both"),
    ("β_g out of range", GS + ["cog", "beta"], "200 deg", "gravity_spring.cog.beta", "0 ≤ β_g ≤ π"),
    ("COG without beta", GS + ["cog", "beta"], KeyError, "gravity_spring.cog", "missing 'beta'"),
    ("force and displacement", F + [0, "force"], [1, 0, 0], "gravity_spring.fingers[0]", "not both"),
    ("neither force nor displacement", F + [2, "displacement"], KeyError, "gravity_spring.fingers[2]",
     "give 'displacement'"),
    ("contact both ways", F + [0, "contact", "point"], [0.05, 0], "gravity_spring.fingers[0].contact", "not both"),
    ("contact r = 0", F + [0, "contact", "r"], 0, "gravity_spring.fingers[0].contact.r", "must be > 0"),
    ("contact at C", F + [0, "contact"], {"point": [0, 0]}, "gravity_spring.fingers[0].contact.point", "r_i > 0"),
    ("contact without alpha", F + [0, "contact", "alpha"], KeyError, "gravity_spring.fingers[0].contact",
     "missing 'alpha'"),
    ("2-component state without solve", GS + ["solve_delta_z"], False, "gravity_spring.fingers[0].displacement",
     "solve_delta_z"),
    ("unknown key", F + [1, "stifness"], [1, 2, 3], "gravity_spring.fingers[1].stifness", "did you mean 'stiffness'"),
    ("force_frame without force", F + [1, "force_frame"], "spring", "gravity_spring.fingers[1].force_frame",
     "applies to 'force' only"),
    ("duplicate names", F + [2, "name"], "f0", "gravity_spring.fingers[2].name", "duplicate"),
    ("mass missing", ["object", "mass"], KeyError, "object", "object.mass"),
    ("mass zero", ["object", "mass"], 0, "object.mass", "must be > 0"),
    ("planar gravity", ["gravity"], [0, -9.81], "gravity", "3-component"),
    ("tilted gravity", ["gravity"], [1, 0, -9.81], "gravity", "[0, 0, -g]"),
    ("upward gravity", ["gravity"], [0, 0, 9.81], "gravity", "g > 0"),
    ("object.com given", ["object", "com"], [0, 0, 0.01], "object.com", "gravity_spring.cog"),
    ("sweep_points < 2", ["analyses"], {"gravity-spring": {"sweep_points": 1}},
     "analyses.gravity-spring.sweep_points", "must be >= 2"),
    ("bad eigen_rtol", ["analyses"], {"gravity-spring": {"eigen_rtol": "-1"}}, "analyses.gravity-spring.eigen_rtol",
     "must be > 0"),
]


@pytest.mark.parametrize("what, path, value, field, fragment", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_one_spec_error_naming_the_field(what, path, value, field, fragment):
    data = copy.deepcopy(base())
    if what == "n < 3":
        value = data["gravity_spring"]["fingers"][:2]
    mutate(data, path, value)
    with pytest.raises(SpecError) as exc:
        load(data)
    assert exc.value.path == field, str(exc.value)
    assert fragment in exc.value.message, str(exc.value)
