"""Scoring an agent trained outside the project (baselines.score): a tiny PPO trained with plain
stable-baselines3 (its own env wrapper and frame stack, not baselines.train) is read from its zip's
weights alone, acts as SB3's own predict does, and is scored on the official episodes."""
import zipfile

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from baselines import score as S  # noqa: E402


class Exploit:
    def __reduce__(self):
        return (print, ("UNPICKLED: this must never print",))


@pytest.fixture(scope="module")
def outside_agent(tmp_path_factory):
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecFrameStack

    import viscogym  # noqa: F401

    venv = VecFrameStack(make_vec_env("Viscotaxis-v0", n_envs=2, seed=0, env_kwargs={"max_beats": 8}), 2)
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=32, n_epochs=1, seed=0, device="cpu",
                policy_kwargs={"net_arch": [8, 8]})
    model.learn(32)
    path = tmp_path_factory.mktemp("outside") / "agent.zip"
    model.save(path)
    return model, path


def test_the_weights_alone_act_as_sb3_predicts(outside_agent):
    model, path = outside_agent
    policy = S.load_sb3_ppo(path, obs_dim=3)
    assert isinstance(policy, S.FrameStacked) and policy.n_stack == 2
    obs = np.random.default_rng(1).normal(size=(5, 6)).astype(np.float32)
    ours = np.asarray(policy._fn(obs)).reshape(-1)
    theirs, _ = model.predict(obs, deterministic=True)
    np.testing.assert_array_equal(ours, np.asarray(theirs).reshape(-1))


@pytest.mark.bad_input(
    'an outside SB3 zip to score',
    '`python -m baselines.score`',
    "only its `policy.pth` is read, by torch's weights-only loader; a zip without one, or whose input"
    ' width does not fit the env, exits 2 with one line',
    section='training')
def test_nothing_but_the_weights_is_read(outside_agent, tmp_path):
    """A zip whose other members are garbage (they would be unpickled by SB3's loader) still loads."""
    _, path = outside_agent
    bare = tmp_path / "bare.zip"
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(bare, "w") as dst:
        dst.writestr("policy.pth", src.read("policy.pth"))
        dst.writestr("data", b"\x80\x04 not a pickle to run")
    S.load_sb3_ppo(bare, obs_dim=3)
    with pytest.raises(ValueError, match="not a multiple"):
        S.load_sb3_ppo(bare, obs_dim=4)
    hostile = tmp_path / "hostile.zip"
    import pickle

    with zipfile.ZipFile(hostile, "w") as dst:     # a pickle that would call os.system if unpickled
        dst.writestr("policy.pth", pickle.dumps(Exploit()))
    with pytest.raises(ValueError, match="not a file of weights"):
        S.load_sb3_ppo(hostile, obs_dim=3)
    assert S.main(["--env", "Viscotaxis-v0", "--agent", str(hostile), "--episodes", "1"]) == 2


def test_the_entry_point_scores_it_beside_the_table(outside_agent, capsys):
    _, path = outside_agent
    assert S.main(["--env", "Viscotaxis-v0", "--agent", str(path), "--episodes", "2", "--beats", "3"]) == 0
    out = capsys.readouterr().out
    assert "agent (scored here)" in out and "passive" in out and "heuristic" in out


def test_normalised_score_is_zero_at_passive_and_one_at_the_ceiling():
    rows = S.table_rows("Viscotaxis-v0")
    passive = next(float(r["return_mean"]) for r in rows if r["policy"] == "passive")
    assert S.normalised(passive, "Viscotaxis-v0") == 0.0
    assert S.normalised(float(rows[0]["ceiling"]), "Viscotaxis-v0") == pytest.approx(1.0, abs=1e-12)


def test_a_callable_is_scored_like_the_policy_it_wraps():
    from baselines.policies import Passive

    a = S.score(lambda obs: np.zeros(len(obs)), "Viscotaxis-v0", episodes=2, beats=3)
    b = S.score(Passive(), "Viscotaxis-v0", episodes=2, beats=3)
    assert a["return_mean"] == b["return_mean"] and a["normalised"] == b["normalised"]
