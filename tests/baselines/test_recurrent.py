"""RecurrentPPO (sb3-contrib, algorithm ``ppo_lstm``) in the baselines: evaluation carries the LSTM
state beat to beat and restarts it per swimmer at its episode start; the safe loader (no unpickling)
acts as sb3-contrib's own ``RecurrentPPO.load``; a checkpoint holds the LSTM states and episode-start
flags of the rollout in flight, so a resumed run ends bit for bit where an uninterrupted one ends."""
import io
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("sb3_contrib")

import torch  # noqa: E402

from baselines import compare  # noqa: E402
from baselines import train as T  # noqa: E402
from baselines.checkpoint import STATE_ARRAYS, read_tensors  # noqa: E402
from baselines.evaluation import rollout  # noqa: E402
from baselines.policies import SB3Agent  # noqa: E402

ENV_ID = "ViscotaxisEgocentric-v0"
TINY = ["n_envs=4", "n_steps=16", "batch_size=32", "n_epochs=2", "checkpoint_every=256",
        "env_kwargs={max_beats: 10, beads: 10}"]
"""64 timesteps per rollout, a checkpoint every 4 rollouts; episodes of 10 beats, so at every
checkpoint (64, 128, ... beats per swimmer) the swimmers are in the middle of an episode and the
LSTM state of the rollout in flight matters."""
TOTAL = 1024


def _cfg():
    return T.load_config(ENV_ID, overrides=TINY + [f"n_timesteps={TOTAL}"], algo="ppo_lstm")


def _tensors(path):
    t = read_tensors(path, ("policy", "policy.optimizer"))
    out = {f"policy.{k}": v for k, v in t["policy"].items()}
    for i, state in t["policy.optimizer"]["state"].items():
        out.update({f"adam.{i}.{k}": v for k, v in state.items()})
    return out


def _same_weights(a, b) -> bool:
    wa, wb = _tensors(a), _tensors(b)
    return wa.keys() == wb.keys() and all(torch.equal(wa[k], wb[k]) for k in wa)


def _curve(run_dir):
    return [",".join(line.split(",")[:4]) for line in (Path(run_dir) / "progress.csv").read_text().splitlines()]


@pytest.fixture(scope="module")
def lstm_run(tmp_path_factory):
    """An uninterrupted short ppo_lstm run (1024 beats; checkpoints at 768 and 1024 kept)."""
    run_dir = tmp_path_factory.mktemp("lstm") / "run"
    T.train(ENV_ID, 3, _cfg(), run_dir, progress=False, log=lambda *a: None)
    assert [t for t, _ in T._checkpoints(run_dir)] == [768, 1024]
    return run_dir


def test_ppo_lstm_is_rl_zoos_name_for_recurrent_ppo():
    from sb3_contrib import RecurrentPPO

    assert "ppo_lstm" in T.ALGOS and T.algo_class("ppo_lstm") is RecurrentPPO
    assert T.config_path("ppo_lstm") == T.HYPERPARAMS_DIR / "ppo_lstm.yml"
    cfg = T.load_config(ENV_ID, algo="ppo_lstm")
    assert cfg["algo"] == "ppo_lstm" and cfg["policy"] == "MlpLstmPolicy"
    assert T.agent_stem("ppo_lstm", 2) == "ppo_lstm_seed2" and T.agent_stem("ppo", 2) == "seed2"


# ------------------------------------------------------------------------------------ resume
def _rewrite_arrays(path: Path, change) -> None:
    """Replace the checkpoint's resume arrays by ``change(arrays)`` (the rest of the zip unchanged)."""
    with zipfile.ZipFile(path) as zf:
        entries = {i.filename: zf.read(i.filename) for i in zf.infolist()}
    with np.load(io.BytesIO(entries[STATE_ARRAYS]), allow_pickle=False) as npz:
        arrays = change({k: npz[k] for k in npz.files})
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    entries[STATE_ARRAYS] = buf.getvalue()
    with zipfile.ZipFile(path, "w") as zf:
        for name, content in entries.items():
            zf.writestr(name, content)


def test_ppo_lstm_resume_is_bit_exact_with_the_lstm_state_of_the_rollout_in_flight(lstm_run, tmp_path):
    """Resumed from the checkpoint at 768 timesteps, the run ends with the weights, optimizer state and
    learning curve of the uninterrupted one. The checkpoint holds the LSTM states (non-zero: the
    swimmers are mid-episode) and the episode-start flags; resumed from a copy whose LSTM states are
    zeroed, the run ends elsewhere, so the saved states are what makes the resume exact."""
    def interrupted(dest):
        shutil.copytree(lstm_run, dest)
        for name in ("model.zip", "model.json"):
            (dest / name).unlink()
        (dest / "checkpoints" / "ckpt_1024.zip").unlink()
        return dest / "checkpoints" / "ckpt_768.zip"

    run = tmp_path / "resumed"
    ckpt = interrupted(run)
    with zipfile.ZipFile(ckpt) as zf, np.load(io.BytesIO(zf.read(STATE_ARRAYS)), allow_pickle=False) as npz:
        lstm = [npz[k] for k in npz.files if k.startswith("lstm.")]
        starts = npz["last_episode_starts"]
    assert len(lstm) == 4 and all(a.shape == (1, 4, 64) and np.abs(a).max() > 0 for a in lstm)  # (h, c) of pi and vf
    assert starts.shape == (4,) and not starts.any()                  # mid-episode
    T.train(ENV_ID, 3, _cfg(), run, progress=False, log=lambda *a: None)
    assert _same_weights(run / "model.zip", lstm_run / "model.zip")
    assert _curve(run) == _curve(lstm_run)

    zeroed = tmp_path / "zeroed"
    _rewrite_arrays(interrupted(zeroed),
                    lambda a: {k: (np.zeros_like(v) if k.startswith("lstm.") else v) for k, v in a.items()})
    T.train(ENV_ID, 3, _cfg(), zeroed, progress=False, log=lambda *a: None)
    assert not _same_weights(zeroed / "model.zip", lstm_run / "model.zip")


# ------------------------------------------------------------------------------------ loading
def _sequence_actions(model, obs_seq, starts):
    """Deterministic actions of a recurrent model over a sequence of batches, state carried."""
    state, out = None, []
    for obs, start in zip(obs_seq, starts):
        action, state = model.predict(obs, state=state, episode_start=start, deterministic=True)
        out.append(action)
    return np.array(out)


def _lstm_models():
    shipped = sorted((compare.SHIPPED_DIR / ENV_ID).glob("ppo_lstm_seed*.zip"))
    return shipped[:1]


@pytest.mark.parametrize("which", ["tiny run"] + [p.stem for p in _lstm_models()])
def test_the_safe_loader_acts_as_recurrent_ppo_load(lstm_run, which):
    """SB3Agent.load (the model rebuilt from its JSON, only policy.pth read with weights_only=True) has
    the weights of sb3-contrib's RecurrentPPO.load and the same deterministic actions over 300
    observations (3 swimmers x 100 beats, LSTM state carried, episode starts here and there)."""
    from sb3_contrib import RecurrentPPO

    path = lstm_run / "model.zip" if which == "tiny run" else compare.SHIPPED_DIR / ENV_ID / f"{which}.zip"
    safe = SB3Agent.load(path)
    ref = RecurrentPPO.load(str(path), device="cpu")
    assert safe.recurrent and type(safe.model) is RecurrentPPO and type(safe.model.policy) is type(ref.policy)
    ps, pr = safe.model.policy.state_dict(), ref.policy.state_dict()
    assert ps.keys() == pr.keys() and all(torch.equal(ps[k], pr[k]) for k in ps)
    space = ref.observation_space
    rng = np.random.default_rng(7)
    obs = np.clip(rng.normal(0.0, 2.0, (100, 3, *space.shape)), space.low, space.high).astype(np.float32)
    starts = rng.random((100, 3)) < 0.05
    starts[0] = True
    a_safe, a_ref = _sequence_actions(safe.model, obs, starts), _sequence_actions(ref, obs, starts)
    np.testing.assert_array_equal(a_safe, a_ref)
    assert np.unique(a_ref).size > 100                 # the actions vary: the comparison says something


# --------------------------------------------------------------------------------- evaluation
def test_evaluation_restarts_the_lstm_state_of_each_swimmer_at_its_episode_start(lstm_run):
    """The second episode of each swimmer gets the actions it would get with nothing before it: fed
    alone to a fresh agent (episode_start at its first beat), its observations give the same actions.
    Fed with the state the first episode left (no restart), they give others: the state matters, so
    the restart is what makes them equal. Per swimmer: a swimmer that starts an episode while another
    goes on mid-episode restarts alone."""
    agent = SB3Agent.load(lstm_run / "model.zip")
    beats = 6
    venv = agent.make_env(ENV_ID, 2, seed=123, max_beats=beats)
    obs = venv.reset()
    agent.reset()
    start = np.ones(2, dtype=bool)
    seen, acts, starts = [], [], []
    for _ in range(2 * beats):
        a = agent.predict(obs, start)
        seen.append(obs.copy())
        acts.append(np.asarray(a).copy())
        starts.append(start.copy())
        obs, _, start, _ = venv.step(np.clip(a, -1, 1))
    venv.close()
    seen, acts, starts = np.array(seen), np.array(acts), np.array(starts)
    assert starts[beats].all() and not starts[1:beats].any()     # the second episodes start at beat 6
    second = slice(beats, 2 * beats)

    fresh = SB3Agent(agent.model, agent.config)
    fresh.reset()
    replay = [fresh.predict(o, s) for o, s in zip(seen[second], starts[second])]
    np.testing.assert_array_equal(np.array(replay), acts[second])

    carried = SB3Agent(agent.model, agent.config)
    carried.reset()
    for o, s in zip(seen[:beats], starts[:beats]):
        carried.predict(o, s)
    no_restart = [carried.predict(o, np.zeros(2, dtype=bool)) for o in seen[second]]
    assert not np.array_equal(np.array(no_restart), acts[second])

    # per swimmer: swimmer 0 restarts at beat 3 while swimmer 1 goes on (batches of 2 throughout:
    # torch's products may round differently for another batch size)
    rng = np.random.default_rng(3)
    space = agent.model.observation_space
    o = np.clip(rng.normal(0.0, 2.0, (8, 2, *space.shape)), space.low, space.high).astype(np.float32)

    def play(obs, starts):
        player = SB3Agent(agent.model, agent.config)
        player.reset()
        return np.array([player.predict(x, s) for x, s in zip(obs, starts)])

    s = np.zeros((8, 2), dtype=bool)
    s[0] = True
    uninterrupted = play(o, s)
    s[3, 0] = True
    got = play(o, s)
    restarted = play(o[3:], s[3:] | np.array([[True, True]] + [[False, False]] * 4))
    np.testing.assert_array_equal(got[:, 1], uninterrupted[:, 1])      # swimmer 1 goes on undisturbed
    np.testing.assert_array_equal(got[3:, 0], restarted[:, 0])         # swimmer 0 as if its episode came first
    assert not np.array_equal(got[3:, 0], uninterrupted[3:, 0])


def test_a_recurrent_agents_rollout_does_not_depend_on_what_it_played_before(lstm_run):
    """rollout() starts every evaluation from a fresh LSTM state: the same seeded episodes give the same
    actions and returns after the agent has played other episodes."""
    agent = SB3Agent.load(lstm_run / "model.zip", name="ppo_lstm seed3")
    first = rollout(agent, ENV_ID, episodes=2, seed=77, beats=8)
    rollout(agent, ENV_ID, episodes=2, seed=5, beats=5)              # leaves a state behind
    assert agent.state is not None
    again = rollout(agent, ENV_ID, episodes=2, seed=77, beats=8)
    np.testing.assert_array_equal(first.action, again.action)
    np.testing.assert_array_equal(first.returns(), again.returns())
