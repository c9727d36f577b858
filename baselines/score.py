"""Score an agent trained elsewhere on the official seeded episodes, beside the table's rows.

    python -m baselines.score --env Viscotaxis-v0 --agent model.zip [--episodes 100] [--activation tanh]

``--agent`` is a stable-baselines3 PPO zip with an ``MlpPolicy`` (a plain SB3 run: ``PPO("MlpPolicy",
env).learn(...).save(...)``), on the env's own observations or on SB3's ``VecFrameStack`` of them.
Only the zip's ``policy.pth`` is read, with torch's weights-only loader: nothing in the file is
unpickled, so a file from anyone is safe to score. The network is rebuilt from the shapes of its
weights (the hidden layers; the frame stack from the input width); its activation cannot be read
without unpickling, so it is ``--activation`` (SB3's default for PPO, tanh, unless given). Agents
with other observation wrappers (VecNormalize statistics live in a pickle) are not read.

From Python, :func:`score` takes any policy: a :class:`~baselines.steering.Policy`, a trained
:class:`~baselines.policies.SB3Agent`, or a callable from a batch of observations (n, obs_dim) to
actions (n,) or (n, 1) in [-1, 1] (a CleanRL or RLlib policy, a hand-written rule).

The episodes are those of ``python -m baselines.compare`` (reset seeds 1000000 + i). The normalised
score is (return - passive) / (ceiling - passive) with the passive return and the ceiling of the
table ``baselines/results/comparison.csv`` (0: no better than not steering; 1: the physics bound).
"""
from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

from viscogym.utils.shell import OneLineParser

from .evaluation import EVAL_SEED, mean_ci, rollout
from .policies import SB3Agent
from .steering import Policy

TABLE = Path(__file__).parent / "results" / "comparison.csv"
ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu")


class CallablePolicy(Policy):
    """A :class:`Policy` around ``act(obs) -> actions`` for a batch of observations."""

    observations = None            # its input width is checked against the env's when it is loaded

    def __init__(self, act, name: str = "agent"):
        super().__init__()
        self._fn = act
        self.name = name

    def _act(self, obs, info):
        return np.asarray(self._fn(obs), dtype=np.float64).reshape(-1)


class FrameStacked(CallablePolicy):
    """A callable policy on SB3's ``VecFrameStack(n_stack)`` of the observations: the newest frame
    last, zeros before the first observation of an episode."""

    def __init__(self, act, n_stack: int, name: str = "agent"):
        super().__init__(act, name)
        self.n_stack = int(n_stack)
        self.stack = None

    def reset(self, num_envs: int = 1) -> None:
        super().reset(num_envs)
        self.stack = None

    def _act(self, obs, info):
        d = obs.shape[1]
        if self.stack is None:
            self.stack = np.zeros((obs.shape[0], self.n_stack * d), dtype=np.float32)
        else:
            self.stack[:, :-d] = self.stack[:, d:]
        self.stack[:, -d:] = obs
        return super()._act(self.stack, info)


def _layers(weights: dict, prefix: str) -> list:
    """The (weight, bias) pairs of the Linear layers under ``prefix`` (their indices in order)."""
    idx = sorted({int(k[len(prefix):].split(".")[0]) for k in weights if k.startswith(prefix)})
    return [(weights[f"{prefix}{i}.weight"], weights[f"{prefix}{i}.bias"]) for i in idx]


def load_sb3_ppo(path: str | Path, obs_dim: int, activation: str = "tanh") -> CallablePolicy:
    """The deterministic policy of a stable-baselines3 PPO ``MlpPolicy`` zip, from its weights only
    (see the module docstring); ``obs_dim``: the env's observation width."""
    import torch

    if activation not in ACTIVATIONS:
        raise ValueError(f"activation = {activation!r}: one of {', '.join(ACTIVATIONS)}")
    path = Path(path)
    from .checkpoint import check_finite_weights, read_tensors

    weights = read_tensors(path, what="--agent")["policy"]
    if not all(isinstance(t, torch.Tensor) for t in weights.values()):
        raise ValueError(f"--agent {path}: policy.pth holds values that are not tensors")
    check_finite_weights(weights, f"--agent {path}")
    hidden = _layers(weights, "mlp_extractor.policy_net.")
    if "action_net.weight" not in weights:
        raise ValueError(f"--agent {path}: no action_net in policy.pth (not an SB3 actor-critic MlpPolicy)")
    width = (hidden[0][0] if hidden else weights["action_net.weight"]).shape[1]
    if width % obs_dim:
        raise ValueError(f"--agent {path}: input width {width} is not a multiple of the env's {obs_dim} "
                         f"observations")
    act_fn = {"tanh": torch.tanh, "relu": torch.relu, "elu": torch.nn.functional.elu,
              "leaky_relu": torch.nn.functional.leaky_relu}[activation]
    head = (weights["action_net.weight"], weights["action_net.bias"])

    @torch.no_grad()
    def act(obs):
        x = torch.as_tensor(np.asarray(obs, dtype=np.float32))
        for w, b in hidden:
            x = act_fn(torch.nn.functional.linear(x, w, b))
        return np.clip(torch.nn.functional.linear(x, *head).numpy(), -1.0, 1.0)

    n_stack = width // obs_dim
    name = path.stem
    return FrameStacked(act, n_stack, name) if n_stack > 1 else CallablePolicy(act, name)


def table_rows(env_id: str, table: Path = TABLE) -> list[dict]:
    with open(table, newline="") as fh:
        return [r for r in csv.DictReader(fh) if r["env_id"] == env_id]


def normalised(value: float, env_id: str, table: Path = TABLE, rows: list[dict] | None = None) -> float:
    """(value - passive) / (ceiling - passive), both from the table's rows of ``env_id`` (``rows``:
    those rows, already read)."""
    from .statistics import normalised as of_rows

    return of_rows(value, table_rows(env_id, table) if rows is None else rows)


def score(policy, env_id: str, episodes: int = 100, seed: int = EVAL_SEED, **env_kwargs) -> dict:
    """Return mean, its 95 % interval and the normalised score of ``policy`` (a Policy, an SB3Agent
    or a callable on a batch of observations) on the official seeded episodes of ``env_id``."""
    if not isinstance(policy, (Policy, SB3Agent)):
        policy = CallablePolicy(policy)
    ep = rollout(policy, env_id, episodes, seed, **env_kwargs)
    mean, ci = mean_ci(ep.returns())
    return {"policy": policy.name, "episodes": episodes, "return_mean": mean, "return_ci95": ci,
            "normalised": normalised(mean, env_id), "diverged": int(ep.diverged.sum())}


def main(argv=None) -> int:
    import gymnasium as gym

    from .compare import ENVS

    ap = OneLineParser(prog="python -m baselines.score", description=__doc__.split("\n\n")[0])
    ap.add_argument("--env", required=True, choices=ENVS)
    ap.add_argument("--agent", required=True, metavar="ZIP", help="a stable-baselines3 PPO MlpPolicy zip")
    ap.add_argument("--activation", default="tanh", choices=ACTIVATIONS, help="its hidden layers' activation")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--beats", type=int, help="episode length (default: the env's)")
    args = ap.parse_args(argv)
    if args.episodes < 1:
        ap.error(f"--episodes = {args.episodes}: at least 1")
    obs_dim = gym.make(args.env).observation_space.shape[0]
    try:
        policy = load_sb3_ppo(args.agent, obs_dim, args.activation)
    except ValueError as err:
        print(f"python -m baselines.score: {err}", file=sys.stderr)
        return 2
    kwargs = {} if args.beats is None else {"beats": args.beats}
    out = score(policy, args.env, args.episodes, **kwargs)
    print(f"{args.env}: {out['episodes']} episodes (reset seeds {EVAL_SEED}..{EVAL_SEED + out['episodes'] - 1})"
          + ("" if args.beats is None else f", {args.beats} beats (the table's rows: the full episodes)"))
    table = table_rows(args.env)
    rows = [(r["policy"], float(r["return_mean"]), float(r["return_ci95"])) for r in table
            if "seed" not in r["policy"] or "pooled" in r["policy"]]
    rows.append((f"{out['policy']} (scored here)", out["return_mean"], out["return_ci95"]))
    width = max(len(name) for name, _, _ in rows)
    print(f"{'policy':>{width}}  return            normalised")
    for name, mean, ci in rows:
        print(f"{name:>{width}}  {mean:6.3f} +- {ci:5.3f}    {normalised(mean, args.env, rows=table):6.3f}")
    return 0


if __name__ == "__main__":
    from .cli import exit_with, run_command

    exit_with(run_command("python -m baselines.score", main))
