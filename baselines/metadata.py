"""The schema of a trained agent's metadata (``seed<k>.json`` beside a shipped zip, ``model.json`` in a
run directory): what a file from anyone must hold before a model is built from it.

Types are strict (no "30" for 30, no 21.7 for 21), sizes are bounded before anything is allocated
(network widths and depth, frame stack, swimmers), the env id must be a registered viscogym id (no
``module:`` part: gymnasium would import the module), the algorithm one of the trainer's. Keys the
trainer adds (versions, timings) are kept as they are. Every failure is one line naming the file,
the key and the allowed range.
"""
from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from viscogym.utils.validation import first_error

from .algorithms import ALGOS, POLICIES

MAX_WIDTH = 4096
"""Widest hidden layer (units) an agent's network may have."""
MAX_LAYERS = 8
MAX_FRAMES = 64
MAX_ENVS = 4096
MAX_ROLLOUT = 1 << 22
"""Most transitions of one rollout (n_steps x n_envs) or of a replay buffer: 4,194,304."""
MAX_EPOCHS = 1000
MAX_THREADS = 64


class _Open(BaseModel):
    model_config = ConfigDict(extra="allow", strict=True)


class _PiVf(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    pi: list[int] = Field(default_factory=list, max_length=MAX_LAYERS)
    vf: list[int] = Field(default_factory=list, max_length=MAX_LAYERS)
    qf: list[int] = Field(default_factory=list, max_length=MAX_LAYERS)

    @field_validator("pi", "vf", "qf")
    @classmethod
    def _widths(cls, v):
        return _check_widths(v)


def _check_widths(v: list[int]) -> list[int]:
    bad = [w for w in v if not 1 <= w <= MAX_WIDTH]
    if bad:
        raise ValueError(f"layer width {bad[0]}; allowed: 1 to {MAX_WIDTH}")
    return v


class PolicyKwargs(_Open):
    net_arch: list[int] | _PiVf = Field(default_factory=list)
    lstm_hidden_size: int = Field(default=64, ge=1, le=MAX_WIDTH)
    n_lstm_layers: int = Field(default=1, ge=1, le=MAX_LAYERS)
    activation_fn: Literal["tanh", "relu", "elu", "Tanh", "ReLU", "ELU"] | None = None
    log_std_init: float = 0.0

    @field_validator("net_arch")
    @classmethod
    def _arch(cls, v):
        if isinstance(v, list):
            if len(v) > MAX_LAYERS:
                raise ValueError(f"{len(v)} layers; allowed: at most {MAX_LAYERS}")
            return _check_widths(v)
        return v


class AgentConfig(_Open):
    algo: Literal[ALGOS] = "ppo"
    policy: Literal[tuple(sorted(set(POLICIES.values())))] = "MlpPolicy"
    n_envs: int = Field(default=1, ge=1, le=MAX_ENVS)
    frame_stack: int = Field(default=1, ge=1, le=MAX_FRAMES)
    policy_kwargs: PolicyKwargs = Field(default_factory=PolicyKwargs)
    eta_rate: float | None = Field(default=None, ge=0.0, le=1e6, allow_inf_nan=False)
    egocentric: bool = False


class _Pretrain(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    n_timesteps: int = Field(ge=1, le=10 ** 10)
    stop: dict | None = None


class TrainingConfig(AgentConfig):
    """What ``baselines.train`` accepts beyond an agent's config: the sizes that grow its run, bounded."""
    n_timesteps: int = Field(ge=1, le=10 ** 10)
    n_steps: int | None = Field(default=None, ge=1, le=MAX_ROLLOUT)
    n_epochs: int | None = Field(default=None, ge=1, le=MAX_EPOCHS)
    batch_size: int | None = Field(default=None, ge=1, le=MAX_ROLLOUT)
    buffer_size: int | None = Field(default=None, ge=1, le=MAX_ROLLOUT)
    gradient_steps: int | None = Field(default=None, ge=-1, le=MAX_EPOCHS)
    torch_threads: int = Field(default=1, ge=1, le=MAX_THREADS)
    checkpoint_every: int = Field(default=20_000, ge=1, le=10 ** 10)
    pretrain: _Pretrain | None = None

    @model_validator(mode="after")
    def _rollout(self):
        if self.n_steps is not None and self.n_steps * self.n_envs > min(MAX_ROLLOUT, self.n_timesteps):
            raise ValueError(f"n_steps x n_envs = {self.n_steps} x {self.n_envs}; allowed: at most n_timesteps "
                             f"({self.n_timesteps:,}) and {MAX_ROLLOUT:,} transitions per rollout")
        if self.n_steps is not None and self.batch_size is not None and self.batch_size > self.n_steps * self.n_envs:
            raise ValueError(f"batch_size = {self.batch_size}: a mini-batch of one rollout; allowed: at most "
                             f"n_steps x n_envs = {self.n_steps * self.n_envs}")
        return self


class AgentMeta(_Open):
    env_id: str
    seed: int = Field(default=0, ge=0, lt=2 ** 32)
    config: AgentConfig


def check_metadata(data, source) -> dict:
    """``data`` (the parsed JSON of the file ``source``) checked against :class:`AgentMeta`, as it
    was read (a dict); a one-line ValueError naming the first bad key otherwise."""
    if not isinstance(data, dict):
        raise ValueError(f"{source}: expected a JSON object of training metadata, got {type(data).__name__}")
    try:
        AgentMeta.model_validate(data)
    except ValidationError as err:
        raise ValueError(f"{source}: {first_error(err)}") from None
    checked_env_id(data["env_id"], source)
    return data


def checked_env_id(value, source, expected: str | None = None) -> str:
    """``value`` (an env id read from the file ``source``) if it is a registered viscogym id (and
    ``expected``, when given); else a one-line ValueError."""
    from viscogym.registration import ENVIRONMENTS

    if not isinstance(value, str) or value not in ENVIRONMENTS:
        raise ValueError(f"{source}: env_id = {str(value)[:80]!r} is not a viscogym environment id; allowed: "
                         f"{', '.join(ENVIRONMENTS)}")
    if expected is not None and value != expected:
        raise ValueError(f"{source}: the agent was trained on {value}, not on {expected}")
    return value
