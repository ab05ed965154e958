"""The ``contacts`` section and the closure options: invalid input is exit 2 naming the field."""

from __future__ import annotations

import io

import pytest
import yaml
from rich.console import Console

from graspcli.cli import Environment, run
from graspcli.spec import load_spec
from tests.analyzers.closure_cases import contacts_spec, disc_contacts


def _cli(args):
    out, err = io.StringIO(), io.StringIO()
    env = Environment(stdout=Console(file=out, width=100), stderr=Console(file=err, width=200))
    return run(args, env), out.getvalue(), err.getvalue()


def test_a_contact_set_is_built_with_unit_normals_defaults_and_per_contact_overrides():
    p, n = disc_contacts(3, radius=0.02)
    text = contacts_spec(p, 2.5 * n, 0.4, extra=[{"mu": 0.9, "name": "a"}, {"model": "frictionless"}])
    cs = load_spec("<t>", text).sections["contacts"]
    assert cs.dimension == 2 and cs.names == ("a", "2", "3")
    assert [c.mu for c in cs.contacts] == [0.9, 0.0, 0.4]
    assert [c.model for c in cs.contacts] == ["point", "frictionless", "point"]
    assert abs(float((cs.normals ** 2).sum(axis=1).max()) - 1) < 1e-12
    assert cs.mu_paths == ("contacts.points[0].mu", "contacts.mu", "contacts.mu")


@pytest.mark.parametrize("change, path, fragment", [
    (lambda c: c["points"][0].update(model="soft"), "contacts.points[0].model", "lies in the plane"),
    (lambda c: c["points"][1].update(position=[0, 0, 0]), "contacts.points[1].position", "expected 2 components"),
    (lambda c: c["points"][2].update(normal=[0, 0]), "contacts.points[2].normal", "must not be zero"),
    (lambda c: c["points"][1].update(name="1"), "contacts.points[1].name", "duplicate contact name"),
    (lambda c: c["points"][0].update(mu=-1), "contacts.points[0].mu", ">= 0"),
])
def test_bad_contact_sets_are_invalid_input_naming_the_field(tmp_path, change, path, fragment):
    p, nrm = disc_contacts(3, radius=0.02)
    data = yaml.safe_load(contacts_spec(p, nrm, 0.5))
    change(data["contacts"])
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(data, sort_keys=False))
    code, out, err = _cli(["analyze", str(f)])
    assert code == 2, err
    assert path in err and fragment in err and "Traceback" not in err


def test_friction_options_with_a_contacts_section_are_invalid_input(tmp_path):
    p, nrm = disc_contacts(3, radius=0.02)
    data = yaml.safe_load(contacts_spec(
        p, nrm, 0.5, options={"mu": 0.2}))
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(data, sort_keys=False))
    code, _, err = _cli(["analyze", str(f)])
    assert code == 2 and "analyses.closure.mu" in err and "contacts section sets its own friction" in err




def test_a_source_the_spec_lacks_is_invalid_input(tmp_path):
    data = yaml.safe_load((__import__("conftest").SPECS / "example1.yaml").read_text())
    data["analyses"] = {"closure": {"source": "contact_dynamics"}}
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(data, sort_keys=False))
    code, _, err = _cli(["analyze", str(f)])
    assert code == 2 and "analyses.closure.source" in err and "needs contacts" in err
