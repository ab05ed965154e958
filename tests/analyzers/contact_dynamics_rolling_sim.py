"""Referee for the contact-dynamics tests: an ellipsoid rolling without slip on a fixed
spherical fingertip, simulated from the geometry alone (no curvature formula is used).

The fingertip (a sphere of radius ρ, centre fixed in the world, which is the finger's frame)
touches the ellipsoid x²/a² + y²/b² + z²/c² = 1 (body frame, pose (R, p) in the world). The
contact is the point of the ellipsoid nearest to the sphere's centre (Lagrange condition
x_i = q_i a_i²/(a_i² + t), solved for t to machine precision); touching is restored after each
step by moving the body along the common normal. Rolling without slip: each small step
rotates the body about an axis through the current point of contact, so the material points
in contact have zero relative velocity.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq


def rotation(phi: np.ndarray) -> np.ndarray:
    """Rotation matrix of the rotation vector ``phi`` (Rodrigues)."""
    angle = np.linalg.norm(phi)
    if angle == 0:
        return np.eye(3)
    k = phi / angle
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * Kx + (1 - np.cos(angle)) * Kx @ Kx


def nearest_point_on_ellipsoid(axes: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The point of the ellipsoid Σ x_i²/a_i² = 1 nearest to the outside point ``q`` (body frame)."""
    a2 = axes ** 2

    def level(t):
        return np.sum(a2 * q ** 2 / (a2 + t) ** 2) - 1.0

    hi = 1.0
    while level(hi) > 0:
        hi *= 2.0
    t = brentq(level, 0.0, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
    for _ in range(3):  # Newton polish: brentq stops at a bracket, this reaches round-off
        d = -2.0 * np.sum(a2 * q ** 2 / (a2 + t) ** 3)
        t -= level(t) / d
    return a2 * q / (a2 + t)


def outward_normal(axes: np.ndarray, x: np.ndarray) -> np.ndarray:
    g = x / axes ** 2
    return g / np.linalg.norm(g)


class RollingEllipsoid:
    """An ellipsoid on a fixed spherical fingertip that touches it at body point ``x0``."""

    def __init__(self, axes, x0, radius: float):
        self.axes = np.asarray(axes, float)
        self.x0 = np.asarray(x0, float)
        self.radius = float(radius)
        self.R = np.eye(3)
        self.p = np.zeros(3)
        self.center = self.x0 + self.radius * outward_normal(self.axes, self.x0)  # sphere centre, world
        self.contact_body = self.x0.copy()

    def _touch(self) -> None:
        q = self.R.T @ (self.center - self.p)
        x = nearest_point_on_ellipsoid(self.axes, q)
        gap = np.linalg.norm(q - x) - self.radius
        world_dir = self.R @ ((q - x) / np.linalg.norm(q - x))
        self.p = self.p + gap * world_dir  # along the common normal: the nearest point stays x
        self.contact_body = x

    @property
    def contact_world(self) -> np.ndarray:
        return self.R @ self.contact_body + self.p

    def roll(self, phi: np.ndarray, steps: int = 16) -> None:
        """Roll by the world rotation vector ``phi`` in ``steps`` pivots about the moving contact."""
        dR = rotation(np.asarray(phi, float) / steps)
        for _ in range(steps):
            c = self.contact_world
            self.R = dR @ self.R
            self.p = dR @ (self.p - c) + c
            self._touch()

    def finger_contact(self) -> np.ndarray:
        """Point of contact on the sphere, world (= finger) frame."""
        c = self.contact_world
        return self.center + self.radius * (c - self.center) / np.linalg.norm(c - self.center)

    def torque_about(self, com: np.ndarray, force_world: np.ndarray) -> np.ndarray:
        """Torque of the finger's force (constant in the finger's frame) about the centre of mass,
        in body coordinates, applied at the current point of contact."""
        return np.cross(self.contact_body - com, self.R.T @ force_world)
