"""Spec builders shared by the contact-dynamics tests: run a spec dict, load the examples,
and describe a general (not diametrically opposed) grasp from object-frame data so that a
test can re-express it in other tangent axes or another contact order."""

from __future__ import annotations

import copy

import numpy as np
import yaml

from graspcli.pipeline import analyze
from graspcli.spec import load_spec
from conftest import SPECS

EXAMPLE5 = SPECS / "contact_dynamics_example5_ellipsoid.yaml"
EXAMPLE6 = SPECS / "contact_dynamics_example6_cube.yaml"


def load_example(path) -> dict:
    return yaml.safe_load(path.read_text())


def run(data: dict, **options):
    """The ``/contact-dynamics`` group of the spec ``data`` (options merged into its analyses)."""
    data = copy.deepcopy(data)
    data.setdefault("format_version", 1)
    data.setdefault("name", "test")
    data["analyses"] = {"contact-dynamics": {**(data.get("analyses") or {}).get("contact-dynamics", {}), **options}}
    spec = load_spec("<test>", text=yaml.safe_dump(data, sort_keys=False))
    return analyze(spec)["contact-dynamics"]


def floats(v) -> list:
    return [float(x) for x in np.asarray(v).ravel()]


def ellipsoid_point(axes, u: float, v: float) -> tuple[np.ndarray, np.ndarray]:
    """Point and outward unit normal of the ellipsoid with semi-axes ``axes`` at angles u, v."""
    axes = np.asarray(axes, float)
    x = axes * np.array([np.cos(u) * np.cos(v), np.sin(u) * np.cos(v), np.sin(v)])
    g = x / axes ** 2
    return x, g / np.linalg.norm(g)


def tangent_basis(normal: np.ndarray, alpha: float) -> np.ndarray:
    """A unit tangent at angle ``alpha`` from a fixed reference tangent of ``normal``."""
    ref = np.cross(normal, [0.3, -0.5, 0.8])
    ref /= np.linalg.norm(ref)
    other = np.cross(normal, ref)
    return np.cos(alpha) * ref + np.sin(alpha) * other


class GeneralGrasp:
    """Two contacts on an ellipsoid, not diametrically opposed, forces along the chord (so in
    equilibrium for any centre of mass), anisotropic fingertips; physical data in the object
    frame, re-expressed in the contact frames by :meth:`spec`."""

    axes = np.array([0.03, 0.04, 0.05])
    angles = ((0.3, 0.2), (2.9, -0.5))
    # fingertip cylinder radius and the object-frame direction of its axis (projected on the plane)
    fingertips = ((0.012, np.array([0.2, 1.0, 0.4])), (0.02, np.array([1.0, 0.1, -0.3])))
    com = np.array([0.003, -0.002, 0.004])
    inertia = [[2.0e-4, 1.0e-5, -2.0e-5], [1.0e-5, 1.6e-4, 3.0e-6], [-2.0e-5, 3.0e-6, 1.2e-4]]
    push = 6.0
    kappa = (0.002, 0.0007)

    def spec(self, alphas=(0.0, 0.0), order=(0, 1), dissipation=None) -> dict:
        points = [ellipsoid_point(self.axes, *a) for a in self.angles]
        chord = points[1][0] - points[0][0]
        chord /= np.linalg.norm(chord)
        forces = [self.push * chord, -self.push * chord]  # contact 1 pushed towards 2 and back
        contacts = []
        for i in order:
            x, n = points[i]
            t = tangent_basis(n, alphas[i])
            C = np.column_stack([t, np.cross(n, t), n])
            radius, axis = self.fingertips[i]
            axis_t = C[:, :2].T @ axis  # the cylinder axis in this contact's tangent axes
            contacts.append({
                "name": f"c{i + 1}",
                "position": floats(x), "normal": floats(n), "tangent": floats(t),
                "object_curvature": {"ellipsoid": floats(self.axes)},
                "finger_curvature": {"cylinder": radius, "axis": float(np.arctan2(axis_t[1], axis_t[0]))},
                "force": floats(C.T @ forces[i]),
                "rolling_resistance": self.kappa[i],
            })
        data = {"contact_dynamics": {"inertia": [floats(row) for row in self.inertia],
                                     "center_of_mass": floats(self.com), "contacts": contacts}}
        if dissipation:
            data["analyses"] = {"contact-dynamics": {"dissipation": dissipation}}
        return data
