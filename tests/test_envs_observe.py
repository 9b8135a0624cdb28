"""The environments' compiled observation (flexarm.envs._batch_observe) against the sensors' and the tip's own
formulas: SensorSuite.measure (ideal channels, the seeded noise of observation k, the resolution),
TipKinematics.position and deflection, and the reward of flexarm.envs.tasks, to rounding.  The vector and single
environments both use it (tests/test_envs.py proves them equal bit for bit); this is its independent check."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from flexarm.envs.arm_env import ReachEnv, SettleEnv  # noqa: E402
from flexarm.envs.tasks import TIP_SCALE, VIBRATION_SCALE  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning", "ignore::RuntimeWarning")

_NOISY = {"encoder_noise_r": 1e-4, "encoder_noise_theta": 1e-4, "strain_noise": 1e-6, "strain_resolution": 1e-7,
          "encoder_resolution_phi": 1e-5}


def _expected(env, action):
    """The step's observation, tip error, deflection speed and reward from the arm's state, by the sensors' and
    the tip's own formulas (NumPy), at observation index arm.steps."""
    arm = env.arm
    d = arm.dof
    q, qd = arm.run.x[:d], arm.run.x[d : 2 * d]
    y = arm.sensors.measure(arm.run.t, q, qd, None, arm.seed, arm.steps)
    obs = np.concatenate([y[env._select] / env._obs_scale, env.goal]).astype(np.float32)
    e = float(np.linalg.norm(arm.tip.position(q) - env.tip_goal))
    vib = math.hypot(*arm.tip.deflection(qd))
    a = np.clip(action.astype(float), -1, 1)
    w = env.weights
    reward = -env.dt * (w["tip"] * e / TIP_SCALE + w["vibration"] * vib / VIBRATION_SCALE
                        + w["effort"] * float(a @ a) / 3)
    return obs, e, vib, reward


@pytest.mark.parametrize("env_class, sensors, scale", [(ReachEnv, None, 0.3), (ReachEnv, _NOISY, 0.3),
                                                       (SettleEnv, _NOISY, 1.0)])
def test_the_compiled_observation_is_the_sensors_and_the_tips(env_class, sensors, scale):
    """Steps through the noise's first block boundary (observation 256), noisy and quantised channels among them."""
    env = env_class(horizon=0.3, sensors=sensors)
    obs, info = env.reset(seed=2)
    expected = _expected(env, np.zeros(3))
    np.testing.assert_allclose(obs, expected[0], rtol=2e-7, atol=1e-30)
    assert info["tip_error"] == pytest.approx(expected[1], rel=1e-12)
    rng = np.random.default_rng(4)
    quantised = env.arm.sensors.resolution[env._select] > 0
    moved = 0
    for _ in range(270):
        action = (rng.uniform(-1, 1, 3) * scale).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        assert not terminated
        want, e, vib, r = _expected(env, action)
        # a quantised channel may fall on the other side of a rounding boundary by its last bits: one resolution step
        steps = env.arm.sensors.resolution[env._select] / env._obs_scale
        np.testing.assert_allclose(obs[:-3][~quantised], want[:-3][~quantised], rtol=2e-7, atol=1e-30)
        off = np.abs(obs[:-3][quantised] - want[:-3][quantised])
        assert np.all(off <= steps[quantised] * 1.0001 + 1e-30)
        moved += int(np.count_nonzero(off))
        np.testing.assert_array_equal(obs[-3:], want[-3:])
        assert (info["tip_error"], info["vibration"], reward) == pytest.approx((e, vib, r), rel=1e-12, abs=1e-18)
    assert env.arm.steps > 256  # (the noise's second block read)
    assert moved <= 2, moved  # (rare: a value within its last bits of a rounding boundary)
    if sensors is not None:
        assert np.any(obs[:-3][quantised] != 0)
