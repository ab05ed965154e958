"""The series-compliance model K = W (K_c⁻¹ + J K_q⁻¹ Jᵀ)⁻¹ Wᵀ through specs: a hand-computed
case, per-contact blocks against hand-level matrices, and the rigid-contact limit."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from graspcli.analyzers import modal as m
from graspcli.spec import load_spec
from modal_cases import cylinder_data

L = 0.05


def two_contacts(**over) -> dict:
    """Two contacts at (±L, 0, 0), each made by a finger whose Jacobian is the identity."""
    finger = {"jacobian": np.eye(3).tolist(), "joint_stiffness": 10}
    d = {
        "format_version": 1, "name": "series-two-contacts",
        "object": {"mass": 0.1, "inertia": [[1e-4, 0, 0], [0, 1e-4, 0], [0, 0, 1e-4]]},
        "modal": {"source": "series", "contacts": [
            {"name": "right", "position": [L, 0, 0], "stiffness": 100, "finger": dict(finger)},
            {"name": "left", "position": [-L, 0, 0], "stiffness": 100, "finger": dict(finger)}]},
    }
    d["modal"].update(over)
    return d


def analyze(d):
    return m.analyze(load_spec("series.yaml", text=yaml.safe_dump(d, sort_keys=False)), {})


def test_two_contacts_with_K_q_10_and_K_c_100_give_18_18_along_each_contact_direction():
    res = analyze(two_contacts())
    K = res["matrices/K"].data
    per_contact = 1 / (1 / 100 + 1 / 10)  # 9.0909 N/m: the spring pair in series
    np.testing.assert_allclose(np.diag(K)[3:], [2 * per_contact] * 3, rtol=1e-13)
    assert K[3, 3] == pytest.approx(18.1818, abs=1e-4)
    # rotation: Σ per_contact [P×][P×]ᵀ = per_contact · 2 · diag(0, L², L²); no coupling (Σ [P×] = 0)
    expected = np.zeros((6, 6))
    expected[:3, :3] = np.diag([0, 2 * L * L, 2 * L * L]) * per_contact
    expected[3:, 3:] = 2 * per_contact * np.eye(3)
    np.testing.assert_allclose(K, expected, rtol=1e-13, atol=1e-15)
    # two contacts cannot resist a turn about the line through them
    assert res.attrs["rank_W"] == 5 and "W has rank 5" in res.attrs["warnings"]
    np.testing.assert_allclose(res["sources/contact_series_stiffness"].data, [per_contact * np.eye(3)] * 2)


def test_series_damping_is_combined_the_same_way():
    d = two_contacts()
    for c in d["modal"]["contacts"]:
        c["damping"] = 4
        c["finger"]["joint_damping"] = [1, 1, 1]
    C = analyze(d)["matrices/C"].data
    np.testing.assert_allclose(np.diag(C)[3:], [2 / (1 / 4 + 1 / 1)] * 3, rtol=1e-13)


def test_hand_level_matrices_give_the_same_K_as_per_contact_blocks():
    blocks = analyze(two_contacts())
    d = two_contacts()
    for c in d["modal"]["contacts"]:
        c.pop("finger")
        c.pop("stiffness")
    d["modal"].update(jacobian=np.eye(6).tolist(), joint_stiffness=10, contact_stiffness=[100] * 6)
    dense = analyze(d)
    np.testing.assert_allclose(dense["matrices/K"].data, blocks["matrices/K"].data, rtol=1e-13, atol=1e-15)


def test_stiff_contacts_turn_the_series_model_into_G_K_theta_G_transpose():
    joints = cylinder_data()
    series = copy.deepcopy(joints)
    series["modal"]["source"] = "series"
    for c in series["modal"]["contacts"]:
        c["stiffness"] = 1e12
        for j in c["finger"]["joints"]:
            j.pop("damping")
    K_j = analyze(joints)["matrices/K"].data
    K_s = analyze(series)["matrices/K"].data
    np.testing.assert_allclose(K_s, K_j, rtol=1e-7, atol=1e-7 * np.abs(K_j).max())
    # softer contacts: strictly softer grasp (K_j − K_s ⪰ 0, not zero)
    for c in series["modal"]["contacts"]:
        c["stiffness"] = 2e3
    diff = K_j - analyze(series)["matrices/K"].data
    assert np.linalg.eigvalsh(m.equilibrate(diff)).min() > -1e-9
    assert np.abs(diff).max() > 1e-3 * np.abs(K_j).max()


def test_series_with_a_redundant_finger_is_the_energy_minimising_stiffness():
    # a finger with 4 joints on one contact: J_i K_q⁻¹ J_iᵀ is the joint compliance seen at the tip
    g = np.random.default_rng(3)
    J4 = g.normal(size=(3, 4)) * 0.05
    kq = [3.0, 5.0, 2.0, 7.0]
    d = two_contacts()
    d["modal"]["contacts"][0]["finger"] = {"jacobian": J4.tolist(), "joint_stiffness": kq}
    K = analyze(d)["matrices/K"].data
    S1 = np.linalg.inv(np.eye(3) / 100 + J4 @ np.diag(1 / np.array(kq)) @ J4.T)
    S2 = np.linalg.inv(np.eye(3) / 100 + np.eye(3) / 10)
    np.testing.assert_allclose(K[3:, 3:], S1 + S2, rtol=1e-12)
