"""Contact sets of every kind the closure analyzer meets, as spec texts of a few structures, for
the tests of stacked analysis (tests/analyzers/test_closure_stack.py).

Per structure (planar 3 contacts, planar 4, spatial 3, spatial 4) the cases cover: in closure;
not in closure with the origin inside the hull (too little friction, rank short); the origin
outside the hull (every normal on one side: the LP is infeasible, t* NaN); the origin on the
hull's boundary (an opposed pair and a third contact: a positive combination balances, no strictly
positive one); a rank-deficient set (collinear contacts); soft contacts, forces, object.com, the
torque length option; and specs the analyzer rejects (every contact at the centre of mass,
SpecError) or cannot compute (magnitudes whose wrenches overflow, NumericalError).
"""

from __future__ import annotations

import math

import numpy as np
import yaml

from tests.analyzers.closure_cases import contacts_spec, disc_contacts


def _ring(n, phases, radius=0.03, dimension=2, tilt=0.0):
    """n contacts at the given angles on a circle, normals towards the centre turned by ``tilt``."""
    phi = np.asarray(phases, float)[:n]
    z = [np.zeros(n)] if dimension == 3 else []
    p = radius * np.stack([np.cos(phi), np.sin(phi)] + z, axis=-1)
    a = phi + math.pi + tilt
    nrm = np.stack([np.cos(a), np.sin(a)] + z, axis=-1)
    return p, nrm


def _with(text: str, **top) -> str:
    data = yaml.safe_load(text)
    data.update(top)
    return yaml.safe_dump(data, sort_keys=False)


def planar_cases(n: int) -> list[tuple[str, str]]:
    """(label, spec text) of planar contact sets of n ≥ 3 contacts: one structure, every outcome."""
    out = []
    even = 2 * math.pi * np.arange(n) / n
    p, nrm = _ring(n, even + 0.3)
    for mu in (0.0, 0.05, 0.4, 1.7):
        out.append((f"planar{n}-disc-mu{mu}", contacts_spec(p, nrm, mu)))
    # all under the object, normals up: no wrench pulls down, the origin is outside the hull
    under = np.linspace(-0.02, 0.02, n)
    p_up = np.stack([under, np.full(n, -0.03)], axis=-1)
    out.append((f"planar{n}-one-side-frictionless", contacts_spec(p_up, np.tile([0.0, 1.0], (n, 1)), 0.0)))
    out.append((f"planar{n}-one-side-mu0.3", contacts_spec(p_up, np.tile([0.2, 1.0], (n, 1)), 0.3)))
    # an opposed pair on the x axis and the rest pushing up: the origin on the hull's boundary
    p_b = np.array([[0.03, 0.0], [-0.03, 0.0]] + [[0.01 * k, -0.03] for k in range(n - 2)])
    n_b = np.array([[-1.0, 0.0], [1.0, 0.0]] + [[0.0, 1.0]] * (n - 2))
    out.append((f"planar{n}-boundary", contacts_spec(p_b, n_b, 0.0)))
    # collinear contacts with normals along their line: rank 1 of 3
    p_c = np.stack([np.linspace(-0.03, 0.03, n), np.zeros(n)], axis=-1)
    n_c = np.array([[1.0, 0.0] if x < 0 else [-1.0, 0.0] for x in p_c[:, 0]])
    out.append((f"planar{n}-collinear", contacts_spec(p_c, n_c, 0.0)))
    # friction at the closure boundary of three contacts under a disc (μ* = tan 30°), forces given
    pu, nu = _ring(n, np.radians(np.linspace(210, 330, n)))
    forces = [{"force": [float(v) for v in 2.0 * row]} for row in nu]
    for mu in (0.3, math.tan(math.pi / 6), 0.8):
        out.append((f"planar{n}-under-mu{mu:.4f}", contacts_spec(pu, nu, mu, extra=forces)))
    tilted, tn = _ring(n, even, tilt=0.4)
    out.append((f"planar{n}-tilted-com", _with(contacts_spec(tilted, tn, 0.2), object={"com": [0.004, -0.002]})))
    out.append((f"planar{n}-torque-length", contacts_spec(p, nrm, 0.6, options={"torque_length": "80 mm"})))
    out.append((f"planar{n}-frictionless-per-point",
                contacts_spec(p, nrm, 0.5, extra=[{"model": "frictionless"}] + [{}] * (n - 1))))
    # rejected: every contact at the centre of mass (no default torque length)
    out.append((f"planar{n}-at-com", contacts_spec(np.zeros((n, 2)), nrm, 0.5)))
    # not computable: positions whose moments overflow
    out.append((f"planar{n}-overflow", contacts_spec(p * 1e305, nrm, 0.5, options={"torque_length": 1e-300})))
    return out


def spatial_cases(n: int) -> list[tuple[str, str]]:
    """(label, spec text) of spatial contact sets of n ≥ 3 contacts."""
    out = []
    p, nrm = disc_contacts(n, radius=0.02, phase=0.2, dimension=3)
    for mu in (0.0, 0.3, 1.2):
        out.append((f"spatial{n}-ring-mu{mu}", contacts_spec(p, nrm, mu, dimension="spatial")))
    out.append((f"spatial{n}-ring-soft", contacts_spec(p, nrm, 0.5, dimension="spatial", model="soft",
                                                       gamma="3 mm")))
    # a ring that is not flat: contacts on a sphere, in closure with friction
    rng = np.random.default_rng(n)
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    out.append((f"spatial{n}-sphere-mu0.6", contacts_spec(0.03 * v, -v, 0.6, dimension="spatial")))
    out.append((f"spatial{n}-sphere-mu0.6-edges5", contacts_spec(0.03 * v, -v, 0.6, dimension="spatial",
                                                                 options={"edges": 5})))
    # all below, pushing up: the origin outside the hull
    p_up = np.column_stack([np.linspace(-0.02, 0.02, n), np.linspace(0.01, -0.01, n), np.full(n, -0.03)])
    out.append((f"spatial{n}-one-side", contacts_spec(p_up, np.tile([0.0, 0.0, 1.0], (n, 1)), 0.4,
                                                      dimension="spatial")))
    # an opposed frictionless pair and contacts pushing up: on the boundary, rank short
    p_b = np.array([[0.03, 0, 0], [-0.03, 0, 0]] + [[0.01 * k, 0.005, -0.03] for k in range(n - 2)])
    n_b = np.array([[-1.0, 0, 0], [1.0, 0, 0]] + [[0, 0, 1.0]] * (n - 2))
    out.append((f"spatial{n}-boundary", contacts_spec(p_b, n_b, 0.0, dimension="spatial")))
    forces = [{"force": [float(x) for x in 1.5 * row]} for row in nrm]
    out.append((f"spatial{n}-ring-forces", contacts_spec(p, nrm, 0.4, dimension="spatial", extra=forces)))
    out.append((f"spatial{n}-at-com", contacts_spec(np.zeros((n, 3)), nrm, 0.5, dimension="spatial")))
    return out


def all_cases() -> list[tuple[str, str]]:
    """Every case above, of four structures (planar 3 and 4 contacts, spatial 3 and 4)."""
    return planar_cases(3) + planar_cases(4) + spatial_cases(3) + spatial_cases(4)
