"""The algorithms the trainer knows and how a config section becomes their constructor's arguments
(RL Zoo's names: ``ppo``, ``ppo_lstm``, ``sac``; schedules ``lin_<x>``; activation names)."""
from __future__ import annotations

ALGOS = ("ppo", "ppo_lstm", "sac")
"""Algorithms, by RL Zoo's names: stable-baselines3's PPO, sb3-contrib's RecurrentPPO (``ppo_lstm``,
policy ``MlpLstmPolicy``) and stable-baselines3's SAC (off-policy, with its replay buffer in every
checkpoint); hyperparameters in ``hyperparams/<algo>.yml``."""
POLICIES = {"ppo": "MlpPolicy", "ppo_lstm": "MlpLstmPolicy", "sac": "MlpPolicy"}
"""The policy of each algorithm (the ``policy`` a section gets if it names none, and the one allowed)."""
UNSUPPORTED = ("normalize", "env_wrapper", "vec_env_wrapper", "callback", "monitor_kwargs")
"""RL Zoo keys train.py does not implement: a section that sets one (to anything but false / null) is
refused rather than trained without it. The features of baselines/wrappers.py are set by ``eta_rate``."""
META_KEYS = ("algo", "n_envs", "n_timesteps", "frame_stack", "policy", "eta_rate", "egocentric", "action_bias",
             "torch_threads", "checkpoint_every", "env_kwargs", "budget", "stop", "row_every", "pretrain") + UNSUPPORTED
"""Config keys that are not arguments of the algorithm's constructor (RL Zoo's and this project's own)."""


def _schedule(value):
    """A learning rate or clip range: a number, or ``lin_<x>`` (linear decay from x to 0, RL Zoo)."""
    if isinstance(value, str) and value.startswith("lin_"):
        start = float(value[4:])
        return lambda progress_remaining: progress_remaining * start
    return float(value)


def _policy_kwargs(raw: dict | None) -> dict:
    import torch.nn as nn

    kw = dict(raw or {})
    if not isinstance(raw or {}, dict):
        raise TypeError(f"expected a mapping, got {raw!r}")
    if "activation_fn" in kw:
        kw["activation_fn"] = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU}[str(kw["activation_fn"]).lower()]
    return kw


def algo_kwargs(cfg: dict) -> dict:
    """The constructor's keyword arguments of config ``cfg`` (schedules and activations resolved)."""
    kw = {k: v for k, v in cfg.items() if k not in META_KEYS}
    for key in ("learning_rate", "clip_range"):
        if key in kw:
            kw[key] = _schedule(kw[key])
    for key in ("n_steps", "batch_size", "n_epochs"):
        if key in kw:
            kw[key] = int(kw[key])
    if isinstance(kw.get("train_freq"), list):          # SAC: [n, "step" or "episode"], as in the zoo
        kw["train_freq"] = tuple(kw["train_freq"])
    kw["policy_kwargs"] = _policy_kwargs(kw.get("policy_kwargs"))
    return kw


def algo_class(algo: str | dict):
    """The class of ``algo`` (a name of :data:`ALGOS`, or a config with key ``algo``)."""
    name = algo.get("algo", "ppo") if isinstance(algo, dict) else algo
    if name == "ppo":
        from stable_baselines3 import PPO
        return PPO
    if name == "ppo_lstm":
        from sb3_contrib import RecurrentPPO
        return RecurrentPPO
    if name == "sac":
        from stable_baselines3 import SAC
        return SAC
    raise SystemExit(f"algo {name!r}: expected one of {', '.join(ALGOS)}")
