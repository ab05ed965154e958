"""The validated grasp model: frozen dataclasses, SI units, transforms as 3×3 arrays.

Produced by :func:`graspcli.spec.load_spec` from a spec file; consumed by the analyzers. Planar
homogeneous transforms are ``[[R, p], [0, 0, 1]]`` with ``R`` a 2×2 rotation and ``p`` in m.
Every field path noted below is where the value came from in the spec, so that an analyzer
can name it in an error.

A stacked model (:func:`graspcli.spec.stack.build_stack`, a sweep's P points) has the same
dataclasses with a leading (P,) axis on the leaves that depend on a swept field — in the planar
model the joint gains, masses and link centres, the contact curvatures and forces, the object's
mass and centre of mass; frames (transforms) are never stacked.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np


@dataclass(frozen=True)
class Joint:
    """One joint of a planar finger chain (paper eq. A4).

    The joint frame ij is ``fixed`` (relative to frame i,j−1, already holding the joint's
    initial value) followed by the joint motion: a rotation about the frame's origin
    (revolute) or a translation along its x-axis (prismatic).
    """

    kind: str  # "revolute" | "prismatic"
    fixed: np.ndarray  # (3, 3)
    stiffness: float  # N·m/rad (revolute) or N/m (prismatic)
    damping: float = 0.0  # N·m·s/rad or N·s/m
    mass: float = 0.0  # kg, the link carried by this joint
    com: np.ndarray = field(default_factory=lambda: np.zeros(2))  # m, link centre in frame ij
    path: str = ""


@dataclass(frozen=True)
class PlanarContact:
    """The contact of a fingertip with the object (paper Sec. 2.4)."""

    object_frame: np.ndarray  # (3, 3) Σ_Lo in the object frame; x = outward normal of the object
    kappa_object: float  # 1/m, >0 convex, 0 flat, <0 concave
    kappa_finger: float  # 1/m
    normal_force: float  # N, magnitude of the push of the finger on the object (> 0)
    tangential_force: float = 0.0  # N, f_y in Σ_Lf (rolling contact only)
    path: str = ""

    @property
    def fingertip_frame(self) -> np.ndarray:
        """Σ_Lf in the object frame: Σ_Lo turned by π (paper eq. 19)."""
        flip = np.diag([-1.0, -1.0, 1.0])
        return self.object_frame @ flip

    @property
    def wrench(self) -> np.ndarray:
        """w = (f_x, f_y, n) in Σ_Lf (N, N, N·m); f_x = −|f| for a pushing finger. (3,), or (P, 3)
        in a stacked model (the forces' stack axis first)."""
        fn, ft = self.normal_force, self.tangential_force
        if isinstance(fn, (float, int)) and isinstance(ft, (float, int)):  # one spec's (a batch asks for many)
            return np.array([-fn, ft, 0.0])
        fx, fy = np.broadcast_arrays(-np.asarray(fn, float), np.asarray(ft, float))
        return np.stack([fx, fy, np.zeros(fx.shape)], axis=-1)


@dataclass(frozen=True)
class PlanarFinger:
    name: str
    base: np.ndarray  # (3, 3) A_i0^b
    joints: tuple[Joint, ...]
    tip: np.ndarray  # (3, 3) A_Lf^{iN}: fingertip contact frame in the last joint frame
    contact: PlanarContact
    path: str = ""

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple(j.kind for j in self.joints)


@dataclass(frozen=True)
class PlanarGrasp:
    """A planar grasp by multi-joint fingers (the sliding/rolling model)."""

    object_pose: np.ndarray  # (3, 3) A_o^b, the object frame
    fingers: tuple[PlanarFinger, ...]
    path: str = "planar"
    object_com: np.ndarray = field(default_factory=lambda: np.zeros(2))  # m, centre of mass in the object frame


@dataclass(frozen=True)
class ObjectBody:
    mass: float = 0.0  # kg
    inertia: Any = None  # kg·m²: scalar (planar, about z) or (3, 3)
    com: Any = None  # m, where a model needs it given separately


@dataclass(frozen=True)
class GraspSpec:
    """A whole validated spec file."""

    name: str
    description: str
    source: str  # path as given, or "<stdin>"
    text: str  # the spec text as read
    sha256: str
    gravity: np.ndarray  # m/s², in the base frame
    object: ObjectBody
    analyses: Mapping[str, Mapping[str, Any]]  # analyzer name -> options
    sections: Mapping[str, Any] = field(default_factory=dict)  # section key -> its model
    positions: Mapping[str, tuple[int, int]] = field(default_factory=dict, repr=False)  # field path -> (line, col)
    #: the validated plain data the model was built from (what a sweep's stacked build starts from)
    data: Mapping[str, Any] = field(default_factory=dict, repr=False, compare=False)
    notes: tuple[str, ...] = ()  # what the reader should know that is not an error (e.g. from hand.urdf)
    #: other files the spec read: (path as shown, sha256, text), e.g. hand.urdf
    files: tuple[tuple[str, str, str], ...] = ()

    @property
    def planar(self) -> PlanarGrasp | None:
        """The planar grasp of the ``planar`` section, if the spec has one."""
        return self.sections.get("planar")
