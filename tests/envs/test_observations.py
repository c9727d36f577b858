"""Observations, rewards, episode ends and the sensing noise."""
import math

import gymnasium as gym
import numpy as np
import pytest

from tests.envs.common import UP, ZERO, viscotaxis_log_eta
from viscogym.envs.observations import LOG_ETA_BOUND
from viscogym.physics.fields import bead_viscosity
from viscogym.physics.params import FIELD_KINDS
from viscogym.simulation.scene import load_scene
from viscogym.simulation.swimmers import Swimmers


def test_rewards_telescope_to_log_eta_and_target_terminates():
    env = gym.make("Viscotaxis-v0", target_eta=1.2).unwrapped
    _, info = env.reset(seed=0, options={"theta": math.pi / 2})      # straight up the gradient
    eta0, total = info["eta"], 0.0
    for beat in range(1, 50):
        obs, r, te, tr, info = env.step(np.zeros(1, np.float32))
        total += r
        assert info["beat"] == beat and not tr
        assert obs[2] == np.float32(math.log(info["eta"]))
        if te:
            break
    assert te and info["eta"] >= 1.2
    assert total == pytest.approx(math.log(info["eta"] / eta0), abs=1e-12)


def test_truncation_after_max_beats():
    env = gym.make("Viscotaxis-v0", max_beats=3)
    env.reset(seed=0)
    flags = [env.step(np.zeros(1, np.float32))[3] for _ in range(3)]
    assert flags == [False, False, True]


def test_paper_scene_senses_eta0_at_the_centre():
    env = gym.make("ViscotaxisPaper-v0", max_beats=2)
    obs, info = env.reset(seed=0)
    obs2, r, *_ = env.step(np.ones(1, np.float32))
    assert obs[2] == 0.0 and obs2[2] == 0.0 and r == 0.0 and info["eta"] == 1.0


def test_log_viscosity_matches_the_kernel_field():
    """Swimmers.log_viscosity (the engine's true ln eta) against the kernels' bead viscosity and
    against the fields written out, for every field kind and per-swimmer directions."""
    rng = np.random.default_rng(0)
    xy = rng.normal(scale=5.0, size=(20, 2))
    directions = rng.uniform(-math.pi, math.pi, 20)
    for name in ("uniform", "comoving", "linear", "exponential"):    # grids: tests/simulation/test_grid_fields.py
        kind = FIELD_KINDS[name]
        sw = Swimmers(load_scene("viscotaxis", {"field.kind": name}), batch=20)
        sw.set_direction(np.arange(20), directions)
        got = sw.log_viscosity(xy, np.arange(20))
        # a comoving field is eta0 at the swimmer's own centre: evaluate it there
        want = [math.log(bead_viscosity(kind, sw.field.params[i], sw.field.grids[0], float(sw.t[i]),
                                        xy[i, 0], xy[i, 1], xy[i, 0], xy[i, 1])) for i in range(20)]
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)
        s = xy[:, 0] * np.cos(directions) + xy[:, 1] * np.sin(directions)
        written = {"uniform": np.zeros(20), "comoving": np.zeros(20),
                   "linear": np.log(np.maximum(0.05, 1.0 + 0.4 * s)), "exponential": 0.4 * s}[name]
        np.testing.assert_allclose(got, written, rtol=1e-13, atol=1e-13)
        # idx picks the field of another swimmer: point j in the field of swimmer 19 - j
        np.testing.assert_array_equal(sw.log_viscosity(xy, np.arange(20)[::-1]),
                                      [sw.log_viscosity(xy[j:j + 1], [19 - j])[0] for j in range(20)])


# ------------------------------------------------------------------- sensing noise and rewards
SIGMA = 0.5
NUM, BEATS = 500, 7          # reset + 7 steps: 8 noise draws per env, 4000 in all


@pytest.fixture(scope="module")
def noisy_run():
    """One native vector env of NUM noisy Viscotaxis-v0 episodes (reset + BEATS steps, no
    autoreset), each sub-env one noise draw per beat: 8 x 500 = 4000 draws in 8 compiled calls.
    N = 6 beads and 32 steps per beat keep it cheap (a crude swimmer, but the noise and the
    reward's bookkeeping do not depend on the physics).
    The starts are spread over y0 in [-3, 3], so eta covers about [0.3, 3.3]."""
    venv = gym.make_vec("Viscotaxis-v0", num_envs=NUM, max_beats=BEATS, sensing_noise=SIGMA,
                        beads=6, steps_per_beat=32)
    rng = np.random.default_rng(1)
    start = np.stack([rng.uniform(-1, 1, NUM), rng.uniform(-3, 3, NUM)], axis=1)
    obs, info = venv.reset(seed=100, options={"position": start})
    assert np.array_equal(venv.engine.start_com, start)
    run = {"obs": [obs], "eta": [info["eta"]], "com": [info["com"]], "reward": [], "done": [], "start": start}
    for _ in range(BEATS):
        obs, r, te, tr, info = venv.step(rng.uniform(-1, 1, (NUM, 1)).astype(np.float32))
        assert not info["diverged"].any()
        for key, value in (("obs", obs), ("eta", info["eta"]), ("com", info["com"]), ("reward", r),
                           ("done", te | tr)):
            run[key].append(value)
    run = {k: np.stack(v, axis=1) if k != "start" else v for k, v in run.items()}   # (NUM, beats, ...)
    assert not run["done"][:, :-1].any() and run["done"][:, -1].all()           # no autoreset inside
    return run


def test_sensing_noise_statistics(noisy_run):
    """obs[2] - ln eta_true = sigma xi, xi standard normal: its mean and std pinned to a few per cent.

    n = 4000 draws: standard error of the mean sigma / sqrt(n) = 1.6 % of sigma (bound 5 %, 3.2
    SE); of the std sigma / sqrt(2n) = 1.1 % (bound 3.5 %, 3.1 SE); of the fraction within one
    sigma sqrt(p (1 - p) / n) = 0.74 % (bound 2.5 %, 3.4 SE); of the correlation of successive
    draws of one env 1 / sqrt(3500) = 1.7 % (bound 6 %, 3.5 SE). A noise scaled by 0.7 moves
    the std by 30 % (27 SE)."""
    residual = noisy_run["obs"][..., 2].astype(float) - np.log(noisy_run["eta"])
    assert residual.size == 4000
    assert np.all(np.abs(residual) < LOG_ETA_BOUND)          # far from the clip: the residual is the noise
    xi = residual / SIGMA
    assert abs(xi.mean()) < 0.05, xi.mean()
    assert abs(xi.std() - 1.0) < 0.035, xi.std()
    assert abs(np.mean(np.abs(xi) < 1.0) - 0.6827) < 0.025
    assert abs(np.corrcoef(xi[:, :-1].ravel(), xi[:, 1:].ravel())[0, 1]) < 0.06
    # one draw per env and beat from that env's generator (seeded 100 + i), after its start angle
    replay = np.empty_like(xi)
    for i in range(NUM):
        gen = np.random.default_rng(100 + i)
        gen.uniform(-math.pi, math.pi)
        replay[i] = gen.standard_normal(BEATS + 1)
    np.testing.assert_allclose(xi, replay, rtol=0, atol=1e-5)   # float32 observations


def test_reward_is_the_true_log_eta_difference_under_noise(noisy_run):
    """reward = ln eta_true(end) - ln eta_true(start of the beat), never the sensed (noisy) values;
    eta_true also from the centre of mass and Viscotaxis-v0's field written out."""
    eta, com, reward, obs = noisy_run["eta"], noisy_run["com"], noisy_run["reward"], noisy_run["obs"]
    log_eta = np.log(eta)
    np.testing.assert_allclose(log_eta, viscotaxis_log_eta(com[..., 1]), rtol=0, atol=1e-12)
    assert (eta.min() < 0.4) and (eta.max() > 2.5)             # both ends of the range are in
    np.testing.assert_allclose(reward, np.diff(log_eta, axis=1), rtol=0, atol=1e-12)
    np.testing.assert_allclose(reward, np.diff(viscotaxis_log_eta(com[..., 1]), axis=1), rtol=0, atol=1e-12)
    np.testing.assert_allclose(reward.sum(axis=1), np.log(eta[:, -1] / eta[:, 0]), rtol=0, atol=1e-12)
    sensed = np.diff(obs[..., 2].astype(float), axis=1)
    assert np.std(reward - sensed) > 0.5 * SIGMA                # the sensed differences are far off


def test_termination_uses_the_true_eta_under_noise():
    env = gym.make("Viscotaxis-v0", target_eta=1.2, sensing_noise=1.0).unwrapped
    _, info = env.reset(seed=0, options={"theta": UP})
    fake = 0
    for _ in range(30):
        obs, _, te, _, info = env.step(ZERO)
        assert te == (info["eta"] >= 1.2)
        fake += (not te) and np.exp(obs[2]) >= 1.2             # the noisy eta crossed the target: no end
        if te:
            break
    assert te and fake > 0


def test_every_observation_mode_of_the_scene_has_its_class():
    """A mode is a class of viscogym.envs.observations and a name in the scene's env.observation: the
    two lists are the same."""
    import typing

    from viscogym.envs.observations import OBSERVATIONS
    from viscogym.simulation.scene import Env

    assert set(typing.get_args(Env.model_fields["observation"].annotation)) == set(OBSERVATIONS)
    for name, mode in OBSERVATIONS.items():
        space = mode.space()
        assert mode.name == name and space.dtype == np.float32 and np.all(np.isfinite(space.high))
