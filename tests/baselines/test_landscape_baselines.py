"""ViscotaxisLandscape-v0 baselines: the observation-only climber beats passive, the per-episode
ceiling bounds every policy's return, and the comparison tabulates the env (top reached, ceiling).

Short seeded episodes (reset seeds 2000.., neither the tuning seeds 500000.. nor the evaluation seeds
1000000..), so the test is fast; the numbers of the full evaluation are in baselines/README.md.
"""
import math

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from baselines import compare
from baselines import policies as P
from baselines.evaluation import mean_ci, rollout
from baselines.landscape import LandscapeClimbing, ceiling, speed

ENV = "ViscotaxisLandscape-v0"
SEED = 2000
EPISODES, BEATS = 16, 80


@pytest.fixture(scope="module")
def episodes():
    out = {}
    for policy in (P.make("passive"), LandscapeClimbing(max_beats=BEATS)):
        out[policy.name] = rollout(policy, ENV, EPISODES, SEED, BEATS)
    return out


def test_landscape_climber_beats_passive(episodes):
    climb, passive = episodes["landscape"].returns(), episodes["passive"].returns()
    m, h = mean_ci(climb - passive)            # paired: the same 16 landscapes and starts
    assert m - h > 0.0, (climb.mean(), passive.mean())
    assert climb.mean() > 0.3                  # it climbs (passive swims straight across the landscape)
    assert not episodes["landscape"].diverged.any()


def test_ceiling_bounds_every_return(episodes):
    bound = ceiling(ENV, EPISODES, SEED, BEATS)
    assert bound.shape == (EPISODES,) and np.all(bound >= 1.0)      # the bonus, and eta_max >= eta_start
    for ep in episodes.values():
        assert np.all(ep.returns() <= bound + 1e-9), ep.policy
    # an episode that reached the top earned the bonus and ended early
    top = compare.top_reached(episodes["landscape"])
    assert np.all(episodes["landscape"].returns()[top] > 1.0)


def test_policy_interface_and_reset():
    rng = np.random.default_rng(1)
    seq = rng.normal(scale=[1, 1, 0.3], size=(20, 3, 3)).astype(np.float32)
    batch = LandscapeClimbing()
    batch.reset(3)
    singles = [LandscapeClimbing() for _ in range(3)]
    for s in singles:
        s.reset(1)
    for obs_t in seq:
        a = batch.act_batch(obs_t)
        assert a.shape == (3, 1) and np.all(np.abs(a) <= 1)
        for i, s in enumerate(singles):
            assert s.act(obs_t[i])[0] == a[i, 0]
    batch.reset_envs(np.array([True, False, False]))
    assert batch.beats[0] == 0 and batch.beats[1] == len(seq)
    assert speed(0.0) == pytest.approx(0.146, abs=0.001) and speed(1.5) < speed(0.0)


def test_compare_tabulates_the_landscape():
    rows, _, _ = compare.compare_env(ENV, [], 4, SEED, 10, log=lambda *a: None)
    assert [r["policy"] for r in rows] == ["passive", "constant", "landscape"]
    for r in rows:
        assert math.isfinite(r["ceiling"]) and math.isfinite(r["ceiling_ci95"]) and r["ceiling"] >= 1.0
        assert 0 <= r["top_reached"] <= 4 and math.isnan(r["climb_mean"])
    text = compare.format_table(rows)
    assert "top reached" in text and "ceiling (per-episode bound)" in text
