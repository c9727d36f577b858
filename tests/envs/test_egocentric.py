"""ViscotaxisEgocentric-v0: observations a cell could make, and the klinotaxis rule that uses them."""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import viscogym  # noqa: F401  (registers the ids)
from baselines.policies import Klinotaxis

ACTIONS = [0.0, 1.0, -0.5, 0.3, -1.0, 0.0]


def _episode(env_id, theta, direction, actions=ACTIONS):
    env = gym.make(env_id)
    obs, info = env.reset(seed=0, options={"theta": theta, "direction": direction})
    rows, infos, rewards = [obs], [info], []
    for a in actions:
        obs, r, _, _, info = env.step(np.array([a], np.float32))
        rows.append(obs)
        infos.append(info)
        rewards.append(r)
    return np.array(rows), infos, np.array(rewards)


def test_observations_hold_no_absolute_angle():
    """Turning the start heading and the gradient by the same angle leaves every egocentric
    observation unchanged (the physics is rotation-invariant), while the compass observation of the
    same rotated episode changes."""
    phi = 2.1
    ego, _, _ = _episode("ViscotaxisEgocentric-v0", 0.3, 1.0)
    ego_turned, _, _ = _episode("ViscotaxisEgocentric-v0", 0.3 + phi, 1.0 + phi)
    np.testing.assert_allclose(ego_turned, ego, rtol=1e-4, atol=1e-5)
    compass, _, _ = _episode("ViscotaxisRandomGradient-v0", 0.3, 1.0)
    compass_turned, _, _ = _episode("ViscotaxisRandomGradient-v0", 0.3 + phi, 1.0 + phi)
    assert np.abs(compass_turned[:, :2] - compass[:, :2]).max() > 0.5


def test_observation_parts_are_the_climb_the_action_and_the_turn():
    """obs[3] (the climb at the end of the beat, per cent) is 100 x the reward; obs[:4] rise with
    the quarters of a beat swum up the gradient; obs[4] is the action applied, clipped; obs[5] is the
    change of the beat-averaged angle that info reports."""
    obs, infos, rewards = _episode("ViscotaxisEgocentric-v0", math.pi / 2, math.pi / 2, [0.0, 2.0, -0.4])
    np.testing.assert_allclose(obs[1:, 3], 100.0 * rewards, rtol=1e-5)
    assert np.all(np.diff(obs[1, :4]) > 0.0)                          # heading up: climbing all along
    np.testing.assert_array_equal(obs[1:, 4], np.float32([0.0, 1.0, -0.4]))
    theta = np.array([i["theta"] for i in infos])
    np.testing.assert_allclose(obs[1:, 5], np.diff(theta), rtol=1e-5, atol=1e-7)


def test_klinotaxis_goes_straight_while_climbing_and_reverses_a_turn_that_makes_it_worse():
    pol = Klinotaxis(keep=0.9, fade=1.0)
    pol.reset(1)
    obs = lambda climb: np.array([[0.0, 0.0, 0.0, climb, 0.0, 0.0]], np.float32)
    assert pol.act_batch(obs(2.0))[0, 0] == 0.0        # climbing, the best so far: straight
    assert pol.act_batch(obs(1.9))[0, 0] == 0.0        # within keep of the best
    first = pol.act_batch(obs(1.0))[0, 0]              # fell below 0.9 x 2: turn
    assert first == -1.0
    assert pol.act_batch(obs(0.8))[0, 0] == 1.0        # the turn made it worse: reverse
    assert pol.act_batch(obs(1.2))[0, 0] == 1.0        # better: keep turning that way
    assert pol.act_batch(obs(1.95))[0, 0] == 0.0       # back near the best: straight


@pytest.mark.slow
def test_klinotaxis_climbs_more_than_the_passive_swimmer():
    """30 seeded episodes of 120 beats: the klinotaxis rule's whole 95 % interval lies above the
    passive swimmer's mean climb (at 50 episodes of 200 beats: 1.631 +- 0.053 against 0.940 +- 0.594)."""
    from baselines.evaluation import mean_ci, rollout
    from baselines.policies import Passive

    k = mean_ci(rollout(Klinotaxis(), "ViscotaxisEgocentric-v0", episodes=30, beats=120).returns())
    p = mean_ci(rollout(Passive(), "ViscotaxisEgocentric-v0", episodes=30, beats=120).returns())
    assert k[0] - k[1] > p[0]
