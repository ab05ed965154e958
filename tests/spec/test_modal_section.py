"""The ``modal`` spec section: what the model holds, and one clear error (exit 2 through the CLI,
the field path named, no traceback) per kind of bad input."""

from __future__ import annotations

import copy
import io
import math

import numpy as np
import pytest
import yaml
from rich.console import Console

from graspcli.cli import Environment, run
from graspcli.spec import load_spec
from conftest import SPECS, mutate

CYLINDER = SPECS / "modal_three_finger_cylinder.yaml"
PLANAR = SPECS / "modal_planar_example1.yaml"


def data(path=CYLINDER) -> dict:
    return yaml.safe_load(path.read_text())


def load(d: dict):
    return load_spec("variant.yaml", text=yaml.safe_dump(d, sort_keys=False))


def cli(d: dict, tmp_path) -> tuple[int, str, str]:
    spec = tmp_path / "variant.yaml"
    spec.write_text(yaml.safe_dump(d, sort_keys=False))
    env = Environment(stdout=Console(file=io.StringIO(), width=300, color_system=None),
                      stderr=Console(file=io.StringIO(), width=300, color_system=None))
    code = run(["analyze", str(spec)], env)
    return code, env.stdout.file.getvalue(), env.stderr.file.getvalue()


# --------------------------------------------------------------------------------------------
# the model

def test_dh_fingers_are_placed_so_the_fingertip_meets_the_contact():
    spec = load_spec(str(CYLINDER))
    model = spec.sections["modal"]
    assert model.source == "joints" and len(model.contacts) == 3
    from graspcli.analyzers.modal import finger_frames
    for c in model.contacts:
        np.testing.assert_allclose(finger_frames(c.finger)[-1, :3, 3], c.position, atol=1e-15)
        np.testing.assert_array_equal(c.finger.stiffness, 10 * np.eye(3))
        np.testing.assert_array_equal(c.finger.damping, 0.02 * np.eye(3))
    b = model.contacts[1]
    np.testing.assert_allclose(b.position, [-0.03 * math.cos(math.pi / 6), 0, 0.015], atol=1e-16)
    t = math.radians(120)
    Ry = np.array([[math.cos(t), 0, math.sin(t)], [0, 1, 0], [-math.sin(t), 0, math.cos(t)]])
    Rz = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])
    np.testing.assert_allclose(b.finger.base[:3, :3], Ry @ Rz, atol=1e-15)
    np.testing.assert_allclose(b.finger.dh[:, 1], [math.pi / 2, 0, 0])
    assert model.response.samples == 501 and model.response.displacement[3] == pytest.approx(1e-3)
    np.testing.assert_array_equal(model.response.velocity, np.zeros(6))


def test_matrices_may_be_given_as_a_number_a_diagonal_or_full_rows():
    d = data()
    fingers = [c["finger"] for c in d["modal"]["contacts"]]
    for f in fingers:
        f.pop("joint_defaults")
    fingers[0]["joint_stiffness"] = 7
    fingers[1]["joint_stiffness"] = [1, 2, 3]
    fingers[2]["joint_stiffness"] = [[2, 1, 0], [1, 2, 0], [0, 0, "2*pi"]]
    model = load(d).sections["modal"]
    Ks = [c.finger.stiffness for c in model.contacts]
    np.testing.assert_array_equal(Ks[0], 7 * np.eye(3))
    np.testing.assert_array_equal(Ks[1], np.diag([1.0, 2, 3]))
    np.testing.assert_allclose(Ks[2], [[2, 1, 0], [1, 2, 0], [0, 0, 2 * math.pi]])
    assert all(c.finger.damping is None for c in model.contacts)


def test_weights_default_to_one_and_options_are_read():
    d = data()
    d["modal"].pop("weights")
    d["analyses"] = {"modal": {"root_rtol": "1e-6", "eigen_rtol": 1e-8}}
    spec = load(d)
    np.testing.assert_array_equal(spec.sections["modal"].weights, np.ones(6))
    assert spec.analyses["modal"] == {"root_rtol": 1e-6, "eigen_rtol": 1e-8}


def test_planar_source_reads_the_planar_section_and_the_object_inertia():
    spec = load_spec(str(PLANAR))
    model = spec.sections["modal"]
    assert model.source == "planar" and model.contact_model == "rolling"
    assert spec.planar.fingers[0].joints[2].damping == 0.01
    np.testing.assert_array_equal(model.weights, np.ones(3))


# --------------------------------------------------------------------------------------------
# bad input: exit 2 with the field path

C0 = ["modal", "contacts", 0]
F0 = C0 + ["finger"]
CASES = [
    # (what, changes [(path, value)], field path in the message, message fragment)
    ("singular inertia", [(["object", "inertia"], [[2e-4, 0, 0], [0, 0, 0], [0, 0, 2e-4]])],
     "object.inertia", "singular or not positive definite"),
    ("massless object", [(["object", "mass"], 0)], "object.mass", "mass > 0"),
    ("scalar inertia for a spatial grasp", [(["object", "inertia"], 1e-4)], "object.inertia", "3 × 3 inertia tensor"),
    ("negative joint damping", [(F0 + ["joints", 1, "damping"], -0.1)],
     "modal.contacts[0].finger.joints[1].damping", "must be >= 0"),
    ("negative damping in a full matrix", [(F0 + ["joint_defaults"], {"stiffness": 10}),
                                           (F0 + ["joint_damping"], [[1, 2, 0], [2, 1, 0], [0, 0, 1]])],
     "modal.contacts[0].finger.joint_damping", "negative damping"),
    ("negative hand-level damping", [(F0 + ["joint_defaults"], {"stiffness": 10}),
                                     (["modal", "contacts", 1, "finger", "joint_defaults"], {"stiffness": 10}),
                                     (["modal", "contacts", 2, "finger", "joint_defaults"], {"stiffness": 10}),
                                     (["modal", "joint_damping"], [0.1] * 8 + [-0.1])],
     "modal.joint_damping[8]", "must be >= 0"),
    ("hand Jacobian with the wrong rows", [(C0 + ["finger"], KeyError), (["modal", "contacts", 1, "finger"], KeyError),
                                           (["modal", "contacts", 2, "finger"], KeyError),
                                           (["modal", "jacobian"], np.eye(8, 9).tolist()),
                                           (["modal", "joint_stiffness"], 10)],
     "modal.jacobian", "3k = 9 rows"),
    ("finger Jacobian with 2 rows", [(F0, {"jacobian": [[1, 0, 0], [0, 1, 0]], "joint_stiffness": 10})],
     "modal.contacts[0].finger.jacobian", "3 rows"),
    ("joint stiffness not matching the Jacobian columns",
     [(F0, {"jacobian": np.eye(3, 4).tolist(), "joint_stiffness": [1, 2, 3]})],
     "modal.contacts[0].finger.joint_stiffness", "4 diagonal entries or an 4 × 4 matrix"),
    ("a finger missing", [(F0, KeyError)], "modal.contacts[0]", "every contact needs its finger"),
    ("asymmetric matrix", [(F0 + ["joint_defaults"], {"damping": 0.1}),
                           (F0 + ["joint_stiffness"], [[1, 2, 0], [0, 1, 0], [0, 0, 1]])],
     "modal.contacts[0].finger.joint_stiffness", "must be symmetric"),
    ("contact stiffness under source joints", [(C0 + ["stiffness"], 100)], "modal.contacts[0].stiffness",
     "not used by source 'joints'"),
    ("joint stiffness under source contacts", [(["modal", "source"], "contacts")] + [
        (["modal", "contacts", i, "stiffness"], 100) for i in range(3)],
     "modal.contacts[0].finger.joint_defaults.stiffness", "not used by source 'contacts'"),
    ("fingertip short of its contact", [(F0 + ["base_position"], [0, 0, 0])], "modal.contacts[0].finger.base_position",
     "does not reach its contact"),
    ("D–H and Jacobian together", [(F0 + ["jacobian"], np.eye(3).tolist())], "modal.contacts[0].finger", "not both"),
    ("duplicate contact names", [(["modal", "contacts", 1, "name"], "A")], "modal.contacts[1].name", "duplicate"),
    ("unknown key", [(C0 + ["stifness"], 3)], "modal.contacts[0].stifness", "did you mean 'stiffness'"),
    ("planar source without the planar section", [(["modal"], {"source": "planar", "contact_model": "rolling"})],
     "modal.source", "needs the spec's planar section"),
    ("planar keys under a spatial source", [(["modal", "contact_model"], "rolling")], "modal.contact_model",
     "not used by source 'joints'"),
    ("series damping on one side only", [(["modal", "source"], "series")] + [
        (["modal", "contacts", i, "stiffness"], 1000) for i in range(3)],
     "modal.contact_damping", "give both"),
    ("response of the wrong length", [(["modal", "response", "displacement"], [0, 0, 1e-3])],
     "modal.response.displacement", "expected 6 values"),
    ("weights of the wrong length", [(["modal", "weights"], [1, 1, 1])], "modal.weights", "expected 6 values"),
]


@pytest.mark.parametrize("what,changes,field,fragment", CASES, ids=[c[0] for c in CASES])
def test_bad_input_exits_2_naming_the_field(what, changes, field, fragment, tmp_path):
    d = data()
    for path, value in changes:
        mutate(d, path, copy.deepcopy(value))
    code, out, err = cli(d, tmp_path)
    assert code == 2, (what, out, err)
    assert f": {field}: " in err, err
    assert fragment in err, err
    assert "Traceback" not in err and err.count("\n") == 1


def test_planar_bad_input_exits_2(tmp_path):
    d = data(PLANAR)
    d["object"]["inertia"] = 0
    code, _, err = cli(d, tmp_path)
    assert code == 2 and ": object.inertia: " in err and "inertia must be > 0" in err
    d = data(PLANAR)
    d["analyses"] = {"modal": {}}
    d["planar"]["fingers"][0]["contact"]["normal_force"] = 12
    code, _, err = cli(d, tmp_path)
    assert code == 2 and ": planar.fingers: " in err and "not in wrench equilibrium" in err
    d["modal"]["allow_unbalanced"] = True
    assert cli(d, tmp_path)[0] == 0
    d = data(PLANAR)
    d["planar"]["fingers"][0]["joints"][0]["damping"] = -1
    code, _, err = cli(d, tmp_path)
    assert code == 2 and "planar.fingers[0].joints[0].damping" in err


def test_the_example_specs_run_through_the_cli(tmp_path):
    for path in (CYLINDER, PLANAR):
        env = Environment(stdout=Console(file=io.StringIO(), width=120, color_system=None),
                          stderr=Console(file=io.StringIO(), width=120, color_system=None))
        out = tmp_path / (path.stem + ".h5")
        assert run(["analyze", str(path), "--analyzer", "modal", "-o", str(out)], env) == 0, env.stderr.file.getvalue()
        text = env.stdout.file.getvalue()
        assert "asymptotically stable" in text and "complete" in text
        import h5py
        with h5py.File(out) as f:
            assert f["modal/roots/eigenvalues"].dtype.kind == "V" or f["modal/roots/eigenvalues"].dtype.kind == "c"
            assert f["modal/response/t"].attrs["units"] == "s"
            assert f["modal"].attrs["classification"] == "asymptotically stable"
