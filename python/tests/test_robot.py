"""URDF kinematics of the Baxter model in robots/."""

import json

import numpy as np
import pytest

import spair
from conftest import BAXTER, run_cli


@pytest.fixture(scope="module")
def arm():
    return spair.Robot(BAXTER).chain("base", "right_hand")


def test_fk_matches_the_cli(arm, spair_bin):
    q = np.zeros(arm.dof)
    q[arm.joint_names.index("right_s0")] = 0.3
    q[arm.joint_names.index("right_e1")] = 1.0
    p = run_cli(spair_bin, "robot", "fk", BAXTER, "--from", "base", "--to", "right_hand",
                "--joints", "right_s0=0.3,right_e1=1.0")
    cli = json.loads(p.stdout)
    pos, quat = arm.fk(q)
    assert np.allclose(pos, cli["position"], atol=1e-12)
    assert np.allclose(quat, cli["orientation_xyzw"], atol=1e-12)
    m = arm.fk_matrix(q)
    assert np.allclose(m[:3, 3], pos) and np.allclose(m[3], [0, 0, 0, 1])


def test_jacobian_matches_finite_differences(arm):
    q = np.linspace(-0.5, 0.5, arm.dof)
    jac = arm.jacobian(q)
    assert jac.shape == (6, arm.dof)
    h = 1e-6
    for i in range(arm.dof):
        dq = np.zeros(arm.dof)
        dq[i] = h
        fd = (arm.fk(q + dq)[0] - arm.fk(q - dq)[0]) / (2 * h)
        assert np.allclose(jac[:3, i], fd, atol=1e-6)


def test_ik_reaches_a_reachable_pose(arm):
    lim = arm.limits
    q = 0.3 * lim[:, 0] + 0.7 * lim[:, 1]
    pos, quat = arm.fk(q)
    sol = arm.ik(pos, quat)
    assert sol.converged and sol.position_error < 1e-5 and sol.orientation_error < 1e-5
    assert np.all(sol.joints >= lim[:, 0] - 1e-9) and np.all(sol.joints <= lim[:, 1] + 1e-9)
    assert np.allclose(arm.fk(sol.joints)[0], pos, atol=1e-5)
    only = arm.ik(pos)
    assert only.converged and only.orientation_error is None


def test_errors_carry_the_library_messages(arm):
    with pytest.raises(spair.RobotError, match=r"^robot `baxter` has no link `nope`$"):
        spair.Robot(BAXTER).chain("base", "nope")
    with pytest.raises(spair.RobotError, match=r"has 7 moving joints, got 3 values"):
        arm.fk([0.0, 0.0, 0.0])
    with pytest.raises(spair.RobotError, match=r"missing.urdf"):
        spair.Robot("missing.urdf")
    with pytest.raises(ValueError, match=r"orientation: 4 values expected, got 3"):
        arm.ik([0.5, 0.0, 0.2], [0.0, 0.0, 1.0])
