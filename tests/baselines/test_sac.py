"""SAC (stable-baselines3, off-policy) in the trainer: a checkpoint holds the replay buffer, the
optimizers of actor, critic and entropy coefficient and the random generators, so a run resumed from
one (during the random warm-up and after it) ends bit for bit where the uninterrupted run ends; the
trained agent loads without unpickling and acts as SAC.load's."""
import shutil

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import torch  # noqa: E402

from baselines import train as T  # noqa: E402
from baselines.checkpoint import read_tensors  # noqa: E402
from baselines.policies import SB3Agent  # noqa: E402

from .test_reliability import _curve  # noqa: E402

ENV_ID = "Viscotaxis-v0"
TINY = ["n_envs=2", "buffer_size=400", "learning_starts=40", "batch_size=16", "gradient_steps=2",
        "checkpoint_every=32", "env_kwargs={max_beats: 12, beads: 10}", "stop=null", "row_every=48"]
"""2 transitions per env step, a checkpoint every 16 env steps (32 timesteps): the first at 32, in the
middle of a learning-curve row (rows span 48 timesteps: its returns so far must be in the checkpoint),
random warm-up (40), the others after it; episodes of 12 beats, some in flight at every checkpoint."""
TOTAL = 128


def _cfg(total=TOTAL):
    return T.load_config(ENV_ID, overrides=TINY + [f"n_timesteps={total}"], algo="sac")


def _tensors(path):
    names = ("policy", "actor.optimizer", "critic.optimizer", "ent_coef_optimizer", "pytorch_variables")
    out = {}
    for name, value in read_tensors(path, names).items():
        if name.endswith("optimizer"):
            for i, state in value["state"].items():
                out.update({f"{name}.{i}.{k}": v for k, v in state.items()})
        else:
            out.update({f"{name}.{k}": v for k, v in value.items()})
    return out


def _assert_same(a, b):
    ta, tb = _tensors(a), _tensors(b)
    assert ta.keys() == tb.keys()
    for k in ta:
        assert torch.equal(ta[k], tb[k]), k


@pytest.fixture(scope="module")
def sac_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("sac") / "run"
    T.train(ENV_ID, 4, _cfg(), run, progress=False, log=lambda *a: None)
    assert [t for t, _ in T._checkpoints(run)] == [96, 128]
    return run


@pytest.mark.parametrize("at", [32, 96])
def test_sac_resumes_bit_for_bit_from_a_checkpoint(sac_run, tmp_path, at):
    """From the warm-up's checkpoint (32 timesteps: random actions of the action space's generator)
    and from a later one (96: the replay buffer and three optimizers)."""
    if at == 32:         # a run that stopped at 32 and was trained further
        run = tmp_path / "run"
        T.train(ENV_ID, 4, _cfg(32), run, progress=False, log=lambda *a: None)
        T.train(ENV_ID, 4, _cfg(), run, progress=False, log=lambda *a: None)
    else:
        run = tmp_path / "run"
        shutil.copytree(sac_run, run)
        for name in ("model.zip", "model.json"):
            (run / name).unlink()
        (run / "checkpoints" / "ckpt_128.zip").unlink()
        T.train(ENV_ID, 4, _cfg(), run, progress=False, log=lambda *a: None)
    _assert_same(run / "model.zip", sac_run / "model.zip")
    assert _curve(run) == _curve(sac_run)


def test_a_trained_sac_agent_loads_without_unpickling_and_acts_as_sac_load(sac_run):
    from stable_baselines3 import SAC

    safe = SB3Agent.load(sac_run / "model.zip", env_id=ENV_ID)
    ref = SAC.load(str(sac_run / "model.zip"), device="cpu")
    obs = np.random.default_rng(0).normal(size=(5, 3)).astype(np.float32)
    a, _ = safe.model.predict(obs, deterministic=True)
    b, _ = ref.predict(obs, deterministic=True)
    assert np.array_equal(a, b)
