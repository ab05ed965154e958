"""Vectorized sweeps of the planar analyzers over contact and joint parameters.

The fields that enter the finger reduction only as leaf arrays — curvatures, contact forces,
joint stiffnesses — are swept by stacking them along a leading batch axis of the kernel
(:mod:`graspcli.analyzers.planar`), one stacked evaluation for all points. A sweep over
any other field (geometry, masses) returns None and is evaluated point by point.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np

from graspcli.analyzers import eigen
from graspcli.analyzers import planar as pl
from graspcli.analyzers import planar_result as pr
from graspcli.analyzers import planar_stability as ps
from graspcli.figures import SweepFigures
from graspcli.spec import planar as planar_spec
from graspcli.spec.checks import Rejections, bound_message

_FIELD = re.compile(r"^planar\.fingers\[(\d+)\]\.(contact\.(kappa_object|kappa_finger|normal_force|tangential_force)"
                    r"|joints\[(\d+)\]\.stiffness)$")


def batched_inputs(spec, overrides: dict[str, np.ndarray]) -> list[pl.FingerInputs] | None:
    """Finger inputs with the overridden fields as (P,) arrays; None if a field is not vectorizable."""
    grasp = spec.planar
    inputs = [pl.finger_inputs(f, grasp.object_pose, spec.gravity) for f in grasp.fingers]
    changes: list[dict] = [{} for _ in inputs]
    for path, values in overrides.items():
        m = _FIELD.match(path)
        if m is None or int(m.group(1)) >= len(inputs):
            return None
        i = int(m.group(1))
        fi, ch = inputs[i], changes[i]
        values = np.asarray(values, float)
        field = m.group(3)
        if field == "kappa_object":
            ch["kappa_o"] = values
        elif field == "kappa_finger":
            ch["kappa_f"] = values
        elif field in ("normal_force", "tangential_force"):
            w = ch.get("w", np.broadcast_to(fi.w, values.shape + (3,)).copy())
            w[..., 0 if field == "normal_force" else 1] = -values if field == "normal_force" else values
            ch["w"] = w
        else:
            j = int(m.group(4))
            if j >= fi.n_joints:
                return None
            s = ch.get("stiffness", np.broadcast_to(fi.stiffness, values.shape + (fi.n_joints,)).copy())
            s[..., j] = values
            ch["stiffness"] = s
    return [dataclasses.replace(fi, **ch) if ch else fi for fi, ch in zip(inputs, changes)]


def sweep_figures(spec, options: dict, contact: str, overrides: dict[str, np.ndarray]):
    """Verdict, stability, margin, deciding condition and eigenvalues of H at every point (or
    None). The checks are the ones a single spec meets (the section's and the analyzer's, with
    the same field paths and words), in the same order: leaf values, the contact model, the
    reduction (a singular U_tt is "failed"), the equilibrium."""
    inputs = batched_inputs(spec, overrides)
    if inputs is None:
        return None
    n = len(next(iter(overrides.values())))
    rej = Rejections(n)
    grasp = spec.planar
    for f, fi in zip(grasp.fingers, inputs):
        where = f.path
        fn = np.broadcast_to(-fi.w[..., 0], (n,))
        for j in range(fi.n_joints):
            s = np.broadcast_to(fi.stiffness[..., j], (n,))
            rej.check(s > 0, f"{where}.joints[{j}].stiffness", bound_message(s, gt=0))
        planar_spec.contact_checks(rej, f.contact.path, np.broadcast_to(fi.kappa_o, (n,)),
                                   np.broadcast_to(fi.kappa_f, (n,)))
        rej.check(fn > 0, f"{f.contact.path}.normal_force", bound_message(fn, gt=0))
    inputs = [dataclasses.replace(fi, kappa_o=np.broadcast_to(fi.kappa_o, (n,))) for fi in inputs]
    com = np.zeros(2) if grasp.object_com is None else grasp.object_com
    setup = pr.judge_stack(spec, inputs, (spec.object.mass, grasp.object_pose, spec.gravity, com), options,
                           contact, rej, strict=False)
    H, reds = setup.H, setup.reds
    singular = ~np.all(np.isfinite(H), axis=(-1, -2))
    valid = rej.valid
    for f, red in zip(grasp.fingers, reds):  # the first singular finger names the failure, as analyze does
        rej.check(~(valid & ~np.all(np.isfinite(red.H), axis=(-1, -2))), "",
                  f"finger {f.name!r}: the internal {contact} stiffness U_tt (eq. 33b / 45b) is singular")
    messages = rej.text()
    ok = valid & ~singular
    lam = np.full((n, 3), np.nan)
    margin = np.full(n, np.nan)
    deciding = np.full(n, "", dtype="U32")
    verdict = np.where(valid, "failed", "invalid").astype("U14")
    if np.any(ok):
        lam[ok] = eigen.sorted_eigh(H[ok])[0]
        every = bool(ok.all())  # then the reductions are used as they are, not copied
        gs = ps.grasp_stability(H[ok], grasp.fingers, [r if every else _take(r, ok) for r in reds],
                                options.get("eigen_rtol", 1e-9), lam_H=lam[ok])
        verdict[ok], margin[ok], deciding[ok] = gs.verdict, gs.margin, gs.deciding
    return SweepFigures(verdict=verdict, stable=verdict == "stable", margin=margin,
                        eigenvalues=lam, margin_name=ps.MARGIN_NAME, margin_units=ps.MARGIN_UNITS,
                        eigen_units="mixed (N/m, N/rad, N·m/rad)", messages=messages, deciding=deciding)


def _take(red: pl.FingerReduction, mask: np.ndarray) -> pl.FingerReduction:
    """The reduction at the masked points (what the stability conditions read: U, n_alpha, info)."""
    return dataclasses.replace(red, U=red.U[mask])
