"""Shared helpers of the closure tests: contact sets as spec text, the disc closed form."""

from __future__ import annotations

import math

import numpy as np
import yaml

from graspcli.analyzers import wrench_space as ws
from graspcli.spec import load_spec


def contacts_spec(positions, normals, mu=0.0, *, dimension="planar", extra=None, options=None, **fields) -> str:
    """The text of a spec with a ``contacts`` section (and the closure analyzer)."""
    points = [{"position": [float(v) for v in p], "normal": [float(v) for v in n]}
              for p, n in zip(np.asarray(positions), np.asarray(normals))]
    for i, e in enumerate(extra or ()):
        points[i].update(e)
    data = {"format_version": 1, "name": "closure-case",
            "contacts": {"dimension": dimension, "mu": float(mu), "points": points, **fields},
            "analyses": {"closure": dict(options or {})}}
    return yaml.safe_dump(data, sort_keys=False)


def analyze_contacts(*args, **kwargs):
    from graspcli.pipeline import analyze

    return analyze(load_spec("<test>", contacts_spec(*args, **kwargs)))["closure"]


def disc_contacts(n: int, radius: float = 1.0, phase: float = 0.0, dimension: int = 2):
    """n contacts equally spaced on a circle, inward radial normals: positions, normals."""
    phi = phase + 2 * math.pi * np.arange(n) / n
    p = radius * np.stack([np.cos(phi), np.sin(phi)] + ([np.zeros(n)] if dimension == 3 else []), axis=-1)
    return p, -p / radius


def disc_epsilon(n: int, mu: float, c: float | None = None) -> float:
    """docs/closure.md, "n contacts on a disc": ε_L1 of n ≥ 3 equally spaced planar point contacts
    with friction μ on a disc of radius R, torque length L, c = μ R / L (default L = R)."""
    c = mu if c is None else c
    rho, beta = math.hypot(1.0, mu), math.atan(mu)
    x = (math.pi / n - 2 * beta) % (2 * math.pi / n)
    d = min(x, 2 * math.pi / n - x)
    h1, h2 = rho * math.cos(math.pi / n), rho * math.cos(d)
    return min(c, c * (h1 + h2) / math.sqrt((h1 - h2) ** 2 + 4 * c * c))


def epsilon(positions, normals, mu, L=None, center=None, edges=8, gamma=None) -> float:
    """ε_L1 from the kernels (Qhull)."""
    positions = np.asarray(positions, float)
    center = np.zeros(positions.shape[-1]) if center is None else center
    L = ws.default_torque_length(positions, center) if L is None else L
    mu = np.broadcast_to(np.asarray(mu, float), positions.shape[:-1])
    W = ws.primitive_wrenches(positions, normals, mu, center, L, edges, gamma)
    return float(ws.hull_quality(W.reshape(-1, W.shape[-1]))[0])


def random_unit(rng, size, d):
    v = rng.normal(size=(size, d))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)
