"""The pre-training recipe (key ``pretrain``): the same network first on the orientation model, then
on the bead chain from its weights; both phases resume, and --fresh clears both."""
from __future__ import annotations

import pytest

pytest.importorskip("stable_baselines3")
import torch  # noqa: E402

from baselines import train as T  # noqa: E402
from baselines.checkpoint import read_tensors  # noqa: E402

ENV_ID = "Viscotaxis-v0"
TINY = ["n_envs=2", "n_steps=8", "batch_size=16", "n_epochs=2", "checkpoint_every=32",
        "env_kwargs={max_beats: 12}", "n_timesteps=32", "pretrain={n_timesteps: 48}"]


def _policy(path):
    return read_tensors(path)["policy"]


def test_the_chain_phase_starts_from_the_orientation_models_weights(tmp_path, monkeypatch):
    """Phase 1 runs on model = spp (its run.json says so) for its own budget; phase 2 is built as a
    fresh model of the same seed and then given phase 1's final weights: the weights it starts from
    are phase 1's, not its own initial ones. The metadata records both phases."""
    cfg = T.load_config(ENV_ID, overrides=TINY)
    assert cfg["pretrain"] == {"n_timesteps": 48}
    pre = T.pretrain_config(cfg)
    assert pre["env_kwargs"] == {"max_beats": 12, "model": "spp"} and pre["n_timesteps"] == 48
    assert "pretrain" not in pre

    started = {}
    from stable_baselines3 import PPO

    original = PPO.learn

    def spy(self, *args, **kwargs):
        started.setdefault(self.env.get_attr("scene")[0].model.kind,
                           {k: v.clone() for k, v in self.policy.state_dict().items()})
        return original(self, *args, **kwargs)

    monkeypatch.setattr(PPO, "learn", spy)
    run = tmp_path / "run"
    meta = T.train(ENV_ID, 4, cfg, run, progress=False, log=lambda *a: None)
    assert meta["pretrain"]["timesteps"] == 48 and meta["timesteps"] == 32
    assert T._run_record(run / "pretrain" / "run.json")["config"]["env_kwargs"]["model"] == "spp"
    final_pre = _policy(run / "pretrain" / "model.zip")
    assert set(started) == {"spp", "bead-chain"}
    for k, v in final_pre.items():
        assert torch.equal(started["bead-chain"][k], v), k          # phase 2 starts where phase 1 ended
    assert any(not torch.equal(started["spp"][k], v) for k, v in final_pre.items())   # phase 1 learned


def test_a_recipe_run_resumes_bit_for_bit_and_fresh_clears_both_phases(tmp_path):
    cfg = T.load_config(ENV_ID, overrides=TINY)
    whole = tmp_path / "whole"
    T.train(ENV_ID, 5, cfg, whole, progress=False, log=lambda *a: None)
    # the same run stopped after its pre-training: its second phase trained in a second call
    part = tmp_path / "part"
    T.train(ENV_ID, 5, T.pretrain_config(cfg), part / "pretrain", progress=False, log=lambda *a: None)
    T.train(ENV_ID, 5, cfg, part, progress=False, log=lambda *a: None)
    for a, b in ((whole / "model.zip", part / "model.zip"), (whole / "pretrain" / "model.zip",
                                                             part / "pretrain" / "model.zip")):
        wa, wb = _policy(a), _policy(b)
        assert wa.keys() == wb.keys() and all(torch.equal(wa[k], wb[k]) for k in wa)
    lines = []
    T.train(ENV_ID, 5, cfg, whole, progress=False, fresh=True, log=lines.append)     # both phases anew
    assert [line.split(": ", 1)[1].split(" for ")[0] for line in lines if ": training " in line] == \
        [f"training {ENV_ID} seed 5"] * 2
    wa, wb = _policy(whole / "model.zip"), _policy(part / "model.zip")
    assert all(torch.equal(wa[k], wb[k]) for k in wa)


@pytest.mark.parametrize("value, words", [
    ("{steps: 5}", "expected {n_timesteps: <beats>"),
    ("{n_timesteps: 0}", "pretrain.n_timesteps = 0: expected a positive whole number"),
    ("7", "expected {n_timesteps: <beats>"),
])
def test_a_bad_pretrain_section_is_one_line(value, words):
    with pytest.raises(SystemExit) as err:
        T.load_config(ENV_ID, overrides=[f"pretrain={value}"])
    assert words in str(err.value.code) and "\n" not in str(err.value.code)
