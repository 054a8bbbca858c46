"""Kinematics of the simulator: FK against hand-computed poses, IK round trips (property-based)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pendant_tui.simulator.kinematics import IKError, build_kinematics, mat_to_pose, pose_to_mat


def test_home_pose_with_the_spec_dh():
    k = build_kinematics("R_GENERAL_6S")
    x, y, z, a, b, c = k.fk([0.0] * 6)
    # a1 + d4 = 50 + 299 along X; d1 + a2 + a3... : 321.5 + 270 + 70 - 78.5 (flange down) in Z
    assert (x, y, z) == pytest.approx((349.0, 0.0, 583.0))
    assert abs(math.remainder(a, 360)) == pytest.approx(180.0) and b == pytest.approx(0.0, abs=1e-9)
    # J1 turns the arm about the base Z axis
    x1, y1, z1, *_ = k.fk([90.0, 0, 0, 0, 0, 0])
    assert (x1, y1, z1) == pytest.approx((0.0, 349.0, 583.0), abs=1e-9)


def test_tool_offset_along_flange_z():
    k = build_kinematics("R_GENERAL_6S")
    assert k.fk([0.0] * 6, [0, 0, 100, 0, 0, 0])[2] == pytest.approx(483.0)


def test_dh_parameters_change_the_model():
    k = build_kinematics("R_GENERAL_6S", {"axis2": {"a": 370.0}})
    assert k.fk([0.0] * 6)[2] == pytest.approx(683.0)


def test_pose_matrix_round_trip():
    for pose in ([1, 2, 3, 10, 20, 30], [0, 0, 0, -170, 80, 45], [5, 5, 5, 0, -89, 0]):
        assert mat_to_pose(pose_to_mat(pose)) == pytest.approx(pose, abs=1e-9)


joints6 = st.tuples(
    st.floats(-150, 150), st.floats(-60, 100), st.floats(-100, 100),
    st.floats(-150, 150), st.floats(-120, -10) | st.floats(10, 120), st.floats(-300, 300),
)


@settings(max_examples=60, deadline=None)
@given(joints6, st.lists(st.floats(-4, 4), min_size=6, max_size=6))
def test_ik_recovers_a_nearby_solution(q, noise):
    k = build_kinematics("R_GENERAL_6S")
    q = list(q)
    pose = k.fk(q)
    seed = [a + b for a, b in zip(q, noise)]
    sol = k.ik(pose, seed)
    assert k.fk(sol)[:3] == pytest.approx(pose[:3], abs=1e-3)
    # same orientation (compare matrices: Euler angles may wrap)
    m1, m2 = pose_to_mat(pose), pose_to_mat(k.fk(sol))
    assert all(abs(m1[i][j] - m2[i][j]) < 1e-5 for i in range(3) for j in range(3))


@settings(max_examples=40, deadline=None)
@given(st.floats(-120, 120), st.floats(20, 140), st.floats(0, 150), st.floats(-300, 300))
def test_scara_ik_round_trip(j1, j2, j3, j4):
    k = build_kinematics("R_SCARA")
    q = [j1, j2, j3, j4]
    pose = k.fk(q)
    sol = k.ik(pose, [j1 + 2, j2 - 2, j3 + 1, j4 + 3])
    assert sol == pytest.approx(q, abs=1e-3)


def test_unreachable_target_raises():
    k = build_kinematics("R_GENERAL_6S")
    with pytest.raises(IKError):
        k.ik([2000, 0, 500, 180, 0, 0], [0.0] * 6)
    k.limits = [(-10, 10)] * 6
    with pytest.raises(IKError, match="limit"):
        k.ik(k.fk([0, 0, 0, 0, 40, 0]), [0, 0, 0, 0, 35, 0])
