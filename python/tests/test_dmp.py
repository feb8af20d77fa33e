"""DMP fit and rollout (Ijspeert et al. 2013)."""

import numpy as np
import pytest

import spair


def min_jerk(start, goal, n=200, duration=2.0):
    t = np.linspace(0.0, duration, n)
    s = t / duration
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    return t, start + np.outer(shape, goal - start)


def test_rollout_reproduces_the_demonstration():
    t, y = min_jerk(np.array([0.0, 1.0]), np.array([1.0, -0.5]))
    dmp = spair.Dmp.fit([y], times=[t])
    assert dmp.dim == 2 and dmp.tau == pytest.approx(2.0)
    assert np.allclose(dmp.start, y[0]) and np.allclose(dmp.goal, y[-1])
    assert dmp.weights.shape[0] == 2
    time, pos, vel = dmp.rollout(0.01)
    assert time[0] == 0.0 and time[-1] == pytest.approx(2.0)
    assert pos.shape == vel.shape == (len(time), 2)
    assert np.abs(pos - np.array([np.interp(time, t, y[:, d]) for d in range(2)]).T).max() < 0.02


def test_a_new_goal_is_reached():
    t, y = min_jerk(np.array([0.0, 0.0]), np.array([1.0, 1.0]))
    dmp = spair.Dmp.fit([y], period=t[1] - t[0])
    _, pos, _ = dmp.rollout(0.01, goal=[2.0, 0.5], tau=3.0)
    assert np.allclose(pos[-1], [2.0, 0.5], atol=0.02)


def test_json_round_trip():
    t, y = min_jerk(np.array([0.0]), np.array([1.0]))
    dmp = spair.Dmp.fit([y], times=[t], n_basis=20, fit="lwr")
    back = spair.Dmp.from_json(dmp.to_json())
    assert np.array_equal(back.rollout(0.05)[1], dmp.rollout(0.05)[1])


def test_errors_carry_the_library_messages():
    with pytest.raises(spair.PrimitiveError, match=r"^demonstration 0: 2 samples; at least 3 are needed"):
        spair.Dmp.fit([np.zeros((2, 1))], period=0.1)
    with pytest.raises(spair.PrimitiveError, match=r"invalid parameter `n_basis`: 1 < 2"):
        spair.Dmp.fit([np.zeros((5, 1))], period=0.1, n_basis=1)
    t, y = min_jerk(np.array([0.0]), np.array([1.0]))
    dmp = spair.Dmp.fit([y], times=[t])
    with pytest.raises(spair.PrimitiveError, match=r"rollout: goal has 2 values, the primitive has 1"):
        dmp.rollout(0.01, goal=[1.0, 2.0])
    with pytest.raises(ValueError, match=r"either `times`"):
        spair.Dmp.fit([y])
