"""Train PPO with RLlib on Ray, its env runners stepping the native vector env.

    python -m baselines.rllib --env Viscotaxis-v0                           # a local Ray, 25 iterations
    python -m baselines.rllib --env Viscotaxis-v0 --address ray://head:10001 --env-runners 8

The path for users who outgrow one machine: each of ``--env-runners`` env runners (Ray actors,
spread over the cluster; 0: the driver samples itself) steps ``--num-envs`` swimmers of the native
vector env in one compiled call per beat (RLlib's ``gym_env_vectorize_mode="vector_entry_point"``,
so RLlib does not wrap single envs; the id is given as ``viscogym:<id>`` so that every runner
imports viscogym, which registers it). Without ``--address`` a local Ray is started (and stopped at
the end); with one, the script joins that cluster (``ray://host:10001`` for Ray Client, or
``auto``/``host:6379`` on a cluster node). Every iteration prints its mean episode return and
appends a row to ``OUT/progress.csv`` as it comes (an interruption loses no finished iteration);
the final checkpoint goes to ``OUT/checkpoint`` (``Algorithm.from_checkpoint`` restores it).
``OUT`` defaults to ``runs/rllib/<env-id>/seed<k>``. Hyperparameters: the PPO settings of the
project's ``ppo.yml`` for the env where RLlib has an equivalent (batch per iteration, minibatch,
epochs, learning rate, gamma, GAE lambda, clip, network); ``--iterations``, ``--num-envs``,
``--rollout`` change the scale. Bad arguments: one line, exit status 2; Ctrl-C: exit status 130.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path

from viscogym.utils.shell import OneLineParser

RUNS_DIR = Path("runs") / "rllib"
DEFAULTS = {"iterations": 25, "num_envs": 64, "rollout": 64, "env_runners": 0}
"""Command-line defaults: 64 swimmers x 64 beats = 4096 beats per iteration, as SB3's PPO rollout."""
PROGRESS_COLUMNS = ("iteration", "timesteps", "episodes", "return_mean", "wall_s", "beats_per_s")


def ppo_settings(env_id: str) -> dict:
    """The RLlib PPO settings equivalent to the env's section of baselines/hyperparams/ppo.yml
    (the section of Viscotaxis-v0 for an id that has none)."""
    from baselines.train import config_path, load_config, read_sections

    cfg = load_config(env_id if env_id in read_sections(config_path("ppo")) else "Viscotaxis-v0")
    return {"minibatch_size": int(cfg["batch_size"]), "num_epochs": int(cfg["n_epochs"]),
            "lr": float(str(cfg["learning_rate"]).removeprefix("lin_")), "gamma": float(cfg["gamma"]),
            "lambda_": float(cfg["gae_lambda"]), "clip_param": float(cfg["clip_range"]),
            "vf_loss_coeff": float(cfg["vf_coef"]), "grad_clip": float(cfg["max_grad_norm"]),
            "fcnet_hiddens": list(cfg.get("policy_kwargs", {}).get("net_arch", [64, 64]))}


def build_config(env_id: str, num_envs: int, rollout: int, env_runners: int, seed: int,
                 max_beats: int | None = None):
    """An RLlib PPOConfig on the native vector env of ``env_id`` (``max_beats``: its episode length)."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    s = ppo_settings(env_id)
    batch = num_envs * rollout * max(1, env_runners)
    return (PPOConfig()
            .environment(f"viscogym:{env_id}", env_config={} if max_beats is None else {"max_beats": max_beats})
            .env_runners(num_env_runners=env_runners, num_envs_per_env_runner=num_envs,
                         gym_env_vectorize_mode="vector_entry_point", rollout_fragment_length=rollout)
            .training(train_batch_size_per_learner=batch, minibatch_size=min(s["minibatch_size"], batch),
                      num_epochs=s["num_epochs"], lr=s["lr"], gamma=s["gamma"], lambda_=s["lambda_"],
                      clip_param=s["clip_param"], vf_loss_coeff=s["vf_loss_coeff"], grad_clip=s["grad_clip"])
            .rl_module(model_config=DefaultModelConfig(fcnet_hiddens=s["fcnet_hiddens"]))
            .debugging(seed=seed))


def _whole(name: str, low: int):
    """An argparse type: a whole number >= low, else one line naming --name."""
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < low:
            raise argparse.ArgumentTypeError(f"--{name} {text!r}: expected a whole number >= {low}")
        return value
    return parse


def parse_args(argv):
    from viscogym.registration import ENVIRONMENTS

    p = OneLineParser(prog="python -m baselines.rllib", description="PPO with RLlib on the native vector env")
    p.add_argument("--env", required=True, choices=sorted(ENVIRONMENTS), metavar="ID",
                   help=f"env id ({', '.join(sorted(ENVIRONMENTS))})")
    p.add_argument("--address", default=None, help="Ray cluster address (default: start a local Ray)")
    p.add_argument("--iterations", type=_whole("iterations", 1), default=DEFAULTS["iterations"])
    p.add_argument("--num-envs", type=_whole("num-envs", 1), default=DEFAULTS["num_envs"],
                   help="swimmers per env runner")
    p.add_argument("--rollout", type=_whole("rollout", 1), default=DEFAULTS["rollout"],
                   help="beats per swimmer and iteration")
    p.add_argument("--env-runners", type=_whole("env-runners", 0), default=DEFAULTS["env_runners"],
                   help="Ray actors that sample (0: the driver samples)")
    p.add_argument("--seed", type=_whole("seed", 0), default=0)
    p.add_argument("--max-beats", type=_whole("max-beats", 1), default=None,
                   help="episode length in beats (default: the env's, within its registered limit)")
    p.add_argument("--out", type=Path, default=None, help="output directory (default runs/rllib/<id>/seed<k>)")
    return p.parse_args(argv)


def _start_ray(address):
    import ray

    try:
        if address is None:
            ray.init(include_dashboard=False, log_to_driver=False, configure_logging=False)
        else:
            ray.init(address=address, log_to_driver=False)
    except (ConnectionError, ValueError, RuntimeError) as exc:
        raise SystemExit(f"baselines.rllib: --address {address!r}: cannot connect "
                         f"({' '.join(str(exc).split())[:200]})") from None


def _returns(result: dict) -> tuple[float, int, int]:
    runners = result.get("env_runners", {})
    ret = runners.get("episode_return_mean", math.nan)
    return (float(ret) if ret is not None else math.nan, int(runners.get("num_env_steps_sampled_lifetime", 0)),
            int(runners.get("num_episodes_lifetime", 0)))


def train(args, log=print) -> Path:
    """Train for args.iterations iterations; rows of OUT/progress.csv as they come; the checkpoint path."""
    import ray

    out = args.out or RUNS_DIR / args.env / f"seed{args.seed}"
    if out.exists() and not out.is_dir():
        raise SystemExit(f"baselines.rllib: --out {out}: is a file; expected a directory")
    out.mkdir(parents=True, exist_ok=True)
    config = build_config(args.env, args.num_envs, args.rollout, args.env_runners, args.seed, args.max_beats)
    (out / "config.json").write_text(json.dumps({"env": args.env, "seed": args.seed, "num_envs": args.num_envs,
                                                 "rollout": args.rollout, "env_runners": args.env_runners, "max_beats": args.max_beats,
                                                 "ppo": ppo_settings(args.env)}, indent=1))
    _start_ray(args.address)
    try:
        algo = config.build_algo()
        local = getattr(algo, "env_runner", None)
        if local is not None and getattr(local, "env", None) is not None:
            log(f"sampling on {type(local.env.unwrapped).__name__} of {local.num_envs} swimmers (the driver)")
        else:
            log(f"sampling on {args.env_runners} env runners of {args.num_envs} swimmers each")
        with open(out / "progress.csv", "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(PROGRESS_COLUMNS)
            t0 = time.perf_counter()
            for it in range(1, args.iterations + 1):
                result = algo.train()
                ret, steps, episodes = _returns(result)
                wall = time.perf_counter() - t0
                writer.writerow([it, steps, episodes, f"{ret:.6g}", f"{wall:.3f}", f"{steps / wall:.1f}"])
                fh.flush()
                mean = f"mean return {ret:.3f} over {episodes} episodes" if episodes else "no episode finished yet"
                log(f"iteration {it}: {mean}, {steps} beats, {steps / wall:.0f} beats/s")
        path = Path(algo.save_to_path(str((out / "checkpoint").resolve())))
        algo.stop()
        log(f"checkpoint: {path}")
        return path
    finally:
        ray.shutdown()


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        train(args)
    except KeyboardInterrupt:
        print("baselines.rllib: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    from .cli import exit_with, run_command

    exit_with(run_command("python -m baselines.rllib", main))
