"""K, C and I of the ``modal`` analyzer assembled from the spec's model: the joint, contact and
series sources over the spatial grasp (eqs. 17, 27, 28, 35–37) and the planar source through
the sliding/rolling reduction (docs/modal.md "Sources").
"""

from __future__ import annotations

import numpy as np

from graspcli import kinematics as kin
from graspcli.analyzers.planar_result import planar_setup
from graspcli.analyzers.modal_kernels import (
    assemble_contacts, congruence, grasp_map, planar_damping, planar_link_inertia,
    planar_object_inertia, series_combination, series_contact_stiffness, series_stiffness_dense,
    spatial_object_inertia,
)
from graspcli.spatial import block_diagonal, contact_jacobian, dh_frames, grasp_matrix, joint_space_inertia

SECTION = "modal"  # the spec section the models come from


def _hand_matrices(model, jacobians=None) -> dict:
    """W, J, K_θ, C_θ, M_θ, K_c, C_c (whatever the model gives) and the per-contact blocks;
    ``jacobians``: the fingers' contact Jacobians when already computed (a stack of specs)."""
    contacts = model.contacts
    out: dict = {}
    if model.grasp_matrix is not None:
        out["W"] = model.grasp_matrix
        out["P"] = None
    else:
        P = np.stack([c.position for c in contacts])
        out["P"] = P
        out["W"] = grasp_matrix(P)
    fingers = [c.finger for c in contacts] if contacts and all(c.finger is not None for c in contacts) else None
    out["fingers"] = fingers
    if model.jacobian is not None:
        out["J"] = model.jacobian
    elif fingers:
        out["J_blocks"] = list(jacobians) if jacobians is not None else [finger_jacobian(f) for f in fingers]
        out["J"] = block_diagonal(out["J_blocks"])
    for key, hand, per in (("K_theta", model.joint_stiffness, "stiffness"),
                           ("C_theta", model.joint_damping, "damping")):
        if hand is not None:
            out[key] = hand
        elif fingers and (all(getattr(f, per) is not None for f in fingers)
                          or (per == "damping" and any(getattr(f, per) is not None for f in fingers))):
            # damping left out of a finger is zero there, not for the whole hand
            out[key + "_blocks"] = [getattr(f, per) if getattr(f, per) is not None
                                    else np.zeros((f.n_joints, f.n_joints)) for f in fingers]
            out[key] = block_diagonal(out[key + "_blocks"])
    for key, hand, per in (("K_c", model.contact_stiffness, "stiffness"),
                           ("C_c", model.contact_damping, "damping")):
        if hand is not None:
            out[key] = hand
        elif contacts and (all(getattr(c, per) is not None for c in contacts)
                           or (per == "damping" and any(getattr(c, per) is not None for c in contacts))):
            out[key + "_blocks"] = [getattr(c, per) if getattr(c, per) is not None else np.zeros((3, 3))
                                    for c in contacts]
            out[key] = block_diagonal(out[key + "_blocks"])
    return out


def finger_jacobian(finger) -> np.ndarray:
    """The finger's contact Jacobian in the object frame: given, or from its D–H table."""
    if finger.jacobian is not None:
        return finger.jacobian
    return contact_jacobian(finger_frames(finger), finger.tip, finger.prismatic)


def stacked_finger_jacobians(models) -> list | None:
    """:func:`finger_jacobian` of every contact's finger of each of a stack of spatial models,
    one D–H chain (or given frames) stack per contact (eqs. 6, 8): per model the list of its
    (3, N_i) blocks. None where the models' fingers are not all alike — each given by a D–H
    table (frames given, for URDF chains), with the same joint kinds per contact."""
    per_contact = []
    for fingers in zip(*(tuple(c.finger for c in m.contacts) for m in models)):
        first = fingers[0]
        if any(f is None or f.jacobian is not None for f in fingers):
            return None
        if any(f.kinds != first.kinds or f.n_joints != first.n_joints for f in fingers):
            return None
        if all(f.frames is not None for f in fingers):
            frames = np.stack([f.frames for f in fingers])
        elif all(f.frames is None and f.dh is not None and f.base is not None for f in fingers):
            dh = np.stack([f.dh for f in fingers])  # (P, N, 4): a, α, d, θ
            frames = dh_frames(np.stack([f.base for f in fingers]), dh[..., 0], dh[..., 1], dh[..., 2], dh[..., 3])
        else:
            return None
        per_contact.append(contact_jacobian(frames, np.stack([f.tip for f in fingers]), first.prismatic))
    return [[J[b] for J in per_contact] for b in range(len(models))]


def finger_frames(finger) -> np.ndarray:
    """Frames 0…N of a D–H finger (or of a URDF chain, given) in the object frame."""
    if finger.frames is not None:
        return finger.frames
    dh = finger.dh  # (N, 4): a, α, d, θ
    return dh_frames(finger.base, dh[:, 0], dh[:, 1], dh[:, 2], dh[:, 3])


def finger_joint_inertia(finger) -> np.ndarray | None:
    """M_θ,i of one finger: given, or from its links' masses and inertia tensors (eq. 37)."""
    if finger.inertia is not None:
        return finger.inertia
    if (finger.dh is None and finger.frames is None) or finger.link_masses is None \
            or not (np.any(finger.link_masses) or np.any(finger.link_inertias)):
        return None
    return joint_space_inertia(finger_frames(finger), finger.link_masses, finger.link_coms,
                               finger.link_inertias, finger.prismatic)


def spatial_model(model, spec, jacobians=None) -> dict:
    """K, C, I and the matrices they come from, for the spatial sources (eqs. 17–37);
    ``jacobians`` as :func:`stacked_finger_jacobians` gives them for the model's fingers."""
    h = _hand_matrices(model, jacobians)
    W = h["W"]
    J = h.get("J")
    out = {"W": W, "hand": h}
    if J is not None:
        out["J"] = J
        out["G"] = grasp_map(W, J, model.grasp_map)
    src = model.source
    if src == "joints":
        G = out["G"]
        K = congruence(G, h["K_theta"])
        C = congruence(G, h["C_theta"]) if "C_theta" in h else np.zeros((6, 6))
    elif src == "contacts":
        K = congruence(W, h["K_c"])
        C = congruence(W, h["C_c"]) if "C_c" in h else np.zeros((6, 6))
    else:  # series
        if "J_blocks" in h and "K_c_blocks" in h and "K_theta_blocks" in h and h["P"] is not None:
            Jb, Kqb = _padded(h["J_blocks"], h["K_theta_blocks"])
            S = series_contact_stiffness(Jb, np.stack(np.broadcast_arrays(*h["K_c_blocks"]), axis=-3), Kqb)
            K = assemble_contacts(h["P"], S)
            out["contact_series_stiffness"] = S
        else:
            K = series_stiffness_dense(W, J, h["K_c"], h["K_theta"])
        if "C_c" in h and "C_theta" in h:
            C = congruence(W, series_combination(h["C_c"], J, h["C_theta"]))
        else:
            C = np.zeros((6, 6))
    I_o = spatial_object_inertia(spec.object.mass, spec.object.inertia)
    I_f = None
    if model.finger_inertia and J is not None:
        blocks = None
        if model.joint_inertia is not None:
            M = model.joint_inertia
        elif h["fingers"]:
            blocks = [finger_joint_inertia(f) for f in h["fingers"]]
            M = None if all(b is None for b in blocks) else block_diagonal(
                [b if b is not None else np.zeros((f.n_joints, f.n_joints)) for b, f in zip(blocks, h["fingers"])])
        else:
            M = None
        if M is not None:
            out["M_theta"] = M
            # joint rates follow the object through ω = Gᵀ V_o (eq. 19), G of eq. (17) always
            G = grasp_map(W, J, "theory")
            I_f = congruence(G, M)
    out.update(K=K, C=C, I_object=I_o, I_fingers=I_f, I=I_o + (I_f if I_f is not None else 0.0))
    return out


def stack_systems(datas, sizes=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """K, C, I of several models as (B, n, n) stacks: each model's matrices, ``sizes[i]`` of them
    (a model built with swept leaves: its matrices (P, n, n), or one (n, n) for every point when
    no swept leaf enters them), one each when ``sizes`` is None. The stacker of the analyze
    path's systems (:func:`graspcli.analyzers.modal.analyze_stack`) and of the sweep's."""
    sizes = [1] * len(datas) if sizes is None else sizes
    out = []
    for name in ("K", "C", "I"):
        parts = [np.broadcast_to(d[name], (size,) + np.shape(d[name])[-2:]) for d, size in zip(datas, sizes)]
        out.append(np.concatenate(parts))  # a fresh array, as np.stack made it
    return tuple(out)


def _padded(J_blocks, K_blocks) -> tuple[np.ndarray, np.ndarray]:
    """Per-contact Jacobians (k, 3, m) and joint stiffness (..., k, m, m), padded to a common m
    with zero Jacobian columns and unit stiffness (a padded joint then adds no compliance); the
    stiffness blocks may carry a batch shape (sweeps)."""
    m = max(b.shape[-1] for b in J_blocks)
    k = len(J_blocks)
    batch = np.broadcast_shapes(*(np.shape(Kb)[:-2] for Kb in K_blocks))
    J = np.zeros((k, 3, m))
    Kq = np.broadcast_to(np.eye(m), batch + (k, m, m)).copy()
    for i, (Jb, Kb) in enumerate(zip(J_blocks, K_blocks)):
        n = Jb.shape[-1]
        J[i, :, :n] = Jb
        Kq[..., i, :n, :n] = Kb
    J = np.broadcast_to(J, batch + J.shape)  # series_contact_stiffness tells diagonal K_q by ndim
    if all(np.allclose(Kb, Kb * np.eye(Kb.shape[-1])) for Kb in K_blocks):
        return J, np.diagonal(Kq, axis1=-2, axis2=-1).copy()
    return J, Kq


def planar_options(model) -> dict:
    """The planar setup's options of the modal section's planar source."""
    return {"equilibrium_rtol": model.equilibrium_rtol, "allow_unbalanced": model.allow_unbalanced}


#: The field that allows an unbalanced planar source, named in the equilibrium message.
PLANAR_UNBALANCED = f"{SECTION}.allow_unbalanced"


def planar_model(model, spec, setup=None) -> dict:
    """K = H of the sliding/rolling reduction, C = Σ_i (∂q_i/∂ε)ᵀ C_θ,i (∂q_i/∂ε), I on ε.

    ``setup``: the spec's planar setup when already made on a stack of specs
    (:func:`graspcli.analyzers.planar_result.setup_stack`), or the error it raises for the spec.
    """
    grasp = spec.planar
    if isinstance(setup, Exception):
        raise setup
    if setup is None:
        setup = planar_setup(spec, planar_options(model), model.contact_model, unbalanced_option=PLANAR_UNBALANCED)
    inputs, reds, Gw, balanced = setup.inputs, setup.reds, setup.G, setup.balanced
    K = setup.H
    per = []
    C = np.zeros((3, 3))
    I_f = np.zeros((3, 3))
    for f, fi, red in zip(grasp.fingers, inputs, reds):
        D = red.dx_de[..., 5:, :]
        c = np.array([j.damping for j in f.joints])
        Ci = planar_damping(D, c)
        C = C + Ci
        masses = np.array([j.mass for j in f.joints])
        Ii = None
        if model.finger_inertia and np.any(masses):
            frames = kin.chain_frames(f.base, [j.fixed for j in f.joints])
            coms = np.stack([j.com for j in f.joints])
            Ii = planar_link_inertia(frames, masses, coms, fi.prismatic, D)
            I_f = I_f + Ii
        per.append({"name": f.name, "finger": f, "H": red.H, "dq_de": D, "C": Ci, "I": Ii})
    I_o = planar_object_inertia(spec.object.mass, spec.object.inertia)
    has_f = any(p["I"] is not None for p in per)
    return {"K": K, "C": C, "I_object": I_o, "I_fingers": I_f if has_f else None, "I": I_o + I_f,
            "fingers": per, "wrench": Gw, "balanced": balanced}
