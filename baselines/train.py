"""Train PPO (stable-baselines3, or sb3-contrib's RecurrentPPO) on the native vector env.

    python -m baselines.train --env Viscotaxis-v0 --seed 0                 # full budget of the section
    python -m baselines.train --env Viscotaxis-v0 --seed 0 --budget        # the section's small budget
    python -m baselines.train --env Viscotaxis-v0 --seed 0 --ship baselines/trained
    python -m baselines.train --algo ppo_lstm --env ViscotaxisEgocentric-v0 --seed 0   # RecurrentPPO

The hyperparameters come from the section ``<env-id>`` of ``baselines/hyperparams/<algo>.yml``
(``--algo ppo``, the default, or ``--algo ppo_lstm``, RL Zoo's name for sb3-contrib's RecurrentPPO,
``hyperparams/ppo_lstm.yml``; RL Zoo's layout and keys, plus a few of this project's own that the
file documents at its top; ``--set key=value`` overrides one, YAML syntax; ``--config FILE`` reads
another file). The file is found next to this module, so the installed package trains from any
directory. The env is the wrapper stack of :func:`baselines.wrappers.make_vec_env` (the one the
evaluation of the trained agents uses). The run directory (``runs/<env-id>/seed<k>`` under the
current directory unless ``--run-dir``; ``runs/<env-id>/ppo_lstm_seed<k>`` for ppo_lstm) holds:

- ``train.lock``: the lock of the process training there (:class:`viscogym.utils.locks.FolderLock`);
- ``run.json``: env id, seed, config and command of the run;
- ``checkpoints/ckpt_<timesteps>.zip``, saved every ``checkpoint_every`` timesteps at a rollout
  boundary, after the update (the last 2 kept): the model with everything a resume needs
  (:mod:`baselines.checkpoint`: optimizer, counters, random generators, the env's episodes in flight,
  and for ppo_lstm the LSTM states and episode-start flags of the rollout in flight);
- ``progress.csv``: the learning curve, one row per rollout in which episodes finished (for SAC, whose
  rollouts are one env step, per ``row_every`` timesteps, 4096 by default; a checkpoint keeps the
  returns of a row in progress):
  timesteps, episodes, mean and std of the training episode returns of that rollout (stochastic
  policy), wall_s (training wall time, summed over resumed segments), beats_per_s;
- ``tensorboard/``: SB3's logger as TensorBoard event files (``tensorboard --logdir runs``): the
  rollout and train scalars of every update (episode return and length, losses, KL, clip fraction);
- ``model.zip`` and ``model.json`` (seed, config, versions, timings, the load average at the start
  and the end) at the end.

Running the same command again after an interruption (Ctrl-C, kill, a tool timeout) resumes from
the newest checkpoint that loads (a damaged one is skipped with a warning), bit for bit: the final
weights and the learning curve (but its timings) are those of an uninterrupted run. Checkpoints
and models are loaded without unpickling. A finished run is not retrained; ``--fresh`` deletes the
run's files and starts over (a directory holding other files is refused). ``--ship DIR`` copies
the result to ``DIR/<env-id>/seed<k>.{zip,csv,json}`` (``ppo_lstm_seed<k>.*`` for ppo_lstm; the
shipped agents are in ``baselines/trained``). A second process started on a run directory that a live process is training
in refuses to start, naming that process; so does a bad argument, before anything is written (one
line, exit status 2). Ctrl-C (or SIGTERM) stops within about a second: exit status 130 (143).
"""
from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import platform
import shlex
import shutil
import signal
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from viscogym.utils.shell import INTERRUPTED, TERMINATED, Terminated, stop_on_sigterm

from .algorithms import ALGOS, META_KEYS, POLICIES, UNSUPPORTED, _policy_kwargs, algo_class, algo_kwargs
from .cli import OneLineParser
from .stopping import plateaued, stop_config

CURVE_LIMIT = 64 << 20
"""Bytes of a learning curve read at most (a row is about 60 bytes: a million rows)."""
HYPERPARAMS_DIR = Path(__file__).parent / "hyperparams"
"""``<algo>.yml`` per algorithm, one section per env id (RL Zoo's layout); shipped with the package."""
HYPERPARAMS_LIMIT = 1 << 20
"""Largest hyperparameter file read (bytes)."""
RUNS_DIR = Path("runs")
"""Default parent of the run directories, relative to the current directory (outputs only)."""
CSV_FIELDS = ("timesteps", "episodes", "mean_return", "std_return", "wall_s", "beats_per_s")
KEEP_CHECKPOINTS = 2
ROW_EVERY_SAC = 4096
"""Default fewest timesteps a learning-curve row of SAC spans (config key ``row_every``; PPO: one row per
rollout): SAC's rollouts are one env step, and rows of single episodes made the stop rule fire on noise
(a Viscotaxis-v0 seed stopped at 23,312 beats, returning 3.57 where the others reached 4.30-4.33)."""
LOCK_NAME = "train.lock"
RUN_FILES = ("model.zip", "model.json", "run.json", "progress.csv", LOCK_NAME)
"""What a trainer writes in a run directory (besides ``checkpoints/`` and ``tensorboard/``); ``--fresh``
deletes only these (and their temporary files, ``<name>.tmp``, ``model.saving.zip``)."""
PRETRAIN_DIR = "pretrain"
"""The sub-directory of a run that holds its pre-training on the orientation model (key ``pretrain``)."""
TENSORBOARD_DIR = "tensorboard"
"""Subfolder of a run directory with SB3's TensorBoard event files (``tensorboard --logdir runs``)."""
POSITIVE_INTS = ("n_timesteps", "n_envs", "n_steps", "batch_size", "n_epochs", "checkpoint_every", "frame_stack",
                 "row_every",
                 "torch_threads")
"""Config keys that must be positive whole numbers."""
REQUIRED = ("n_envs", "n_timesteps")
"""Config keys every section must set."""
EXTENSIBLE = ("n_timesteps", "checkpoint_every")
"""Config keys a resumed or finished run may change (training longer, checkpointing more often)."""


# ------------------------------------------------------------------------------------------ config
def config_path(algo: str = "ppo") -> Path:
    """The hyperparameter file of ``algo``: ``baselines/hyperparams/<algo>.yml`` in the package."""
    return HYPERPARAMS_DIR / f"{algo}.yml"


def load_config(env_id: str, path: str | Path | None = None, budget: bool = False,
                overrides: list[str] | None = None, algo: str = "ppo") -> dict:
    """The hyperparameters of ``env_id``: its section in ``path`` (default: the file of ``algo``,
    :func:`config_path`), with the ``budget`` sub-section applied when ``budget`` and then the
    ``key=value`` overrides; ``algo`` is recorded in the result (key ``algo``)."""
    path = Path(path) if path else config_path(algo)
    data = read_sections(path)
    if env_id not in data:
        raise SystemExit(f"{path}: no section {env_id!r} (sections: {', '.join(map(str, data)) or 'none'})")
    if not isinstance(data[env_id], dict):
        raise SystemExit(f"{path} [{env_id}]: expected a mapping of hyperparameters, got {type(data[env_id]).__name__}")
    cfg = dict(data[env_id])
    missing = [k for k in REQUIRED if k not in cfg]
    if missing:
        raise SystemExit(f"{path} [{env_id}]: {', '.join(missing)} missing; every section sets {', '.join(REQUIRED)}")
    small = cfg.pop("budget", None) or {}
    if not isinstance(small, dict):
        raise SystemExit(f"{path} [{env_id}] budget: expected a mapping of hyperparameters, got {type(small).__name__}")
    if budget:
        cfg.update(small)
    from viscogym.utils.validation import split_override

    for item in overrides or []:
        split = split_override(item)
        if isinstance(split, str):
            raise SystemExit(split)
        key, value = split
        cfg[key] = safe_yaml(value, f"--set {key}")
    unsupported = [k for k in UNSUPPORTED if cfg.get(k)]
    if unsupported:
        raise SystemExit(f"{path} [{env_id}]: {', '.join(unsupported)}: not supported by baselines.train")
    cfg.setdefault("algo", algo)
    cfg.setdefault("frame_stack", 1)
    cfg.setdefault("torch_threads", 1)
    cfg.setdefault("checkpoint_every", 20_000)
    cfg.setdefault("policy", POLICIES.get(cfg["algo"], "MlpPolicy"))
    for key in POSITIVE_INTS:
        if key in cfg:
            cfg[key] = _positive_int(cfg[key], f"{path} [{env_id}] {key}")
    if "stop" in cfg:
        cfg["stop"] = stop_config(cfg["stop"], f"{path} [{env_id}]")
    if cfg.get("pretrain") is not None:
        cfg["pretrain"] = pretrain_section(cfg["pretrain"], f"{path} [{env_id}] pretrain")
    return cfg


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing a key given twice in one mapping (the last would win silently)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                mark = key_node.start_mark
                raise yaml.constructor.ConstructorError(None, None, f"the key {key!r} is given twice", mark)
            seen.add(key)
        return super().construct_mapping(node, deep)


def safe_yaml(text: str, where: str):
    """``yaml.safe_load(text)``, refusing aliases (``*name``: a few lines of them expand to billions
    of values, which a config is then copied, compared and written with) and keys given twice in one
    mapping; SystemExit with one line."""
    for event in yaml.parse(text, Loader=yaml.SafeLoader):
        if isinstance(event, yaml.AliasEvent):
            raise SystemExit(f"{where}: uses a YAML alias (*{event.anchor}); allowed: plain values, each written out")
    return yaml.load(text, Loader=_UniqueKeyLoader)


def yaml_problem(exc: Exception) -> str:
    """One line of a YAML error: PyYAML's problem and where it is (line, column), not only its context."""
    if isinstance(exc, yaml.MarkedYAMLError) and exc.problem:
        mark = exc.problem_mark
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        return " ".join(f"{exc.problem}{where}".split())
    return (str(exc).splitlines() or [type(exc).__name__])[0]


def read_sections(path: Path) -> dict:
    """The sections of a hyperparameter file (a mapping); SystemExit with one line if it cannot be read."""
    from viscogym.utils import files

    try:
        data = safe_yaml(files.read_text(path, "hyperparameter file", HYPERPARAMS_LIMIT), str(path)) or {}
    except files.UserFileError as exc:
        raise SystemExit(str(exc)) from None
    except (yaml.YAMLError, RecursionError, ValueError) as exc:
        raise SystemExit(f"{path}: cannot read it ({type(exc).__name__}: {yaml_problem(exc)})") from None
    if not isinstance(data, dict):
        raise SystemExit(f"{path}: expected a mapping of env ids to sections")
    return data


def pretrain_section(raw, where: str) -> dict:
    """The ``pretrain`` section, checked: ``n_timesteps`` (beats on the orientation model) and an
    optional ``stop`` rule of its own; SystemExit with one line otherwise."""
    if not isinstance(raw, dict) or "n_timesteps" not in raw or set(raw) - {"n_timesteps", "stop"}:
        raise SystemExit(f"{where} = {str(raw)[:80]!r}: expected {{n_timesteps: <beats>, stop: <rule, optional>}}")
    out = {"n_timesteps": _positive_int(raw["n_timesteps"], f"{where}.n_timesteps")}
    if raw.get("stop") is not None:
        out["stop"] = stop_config(raw["stop"], where)
    return out


def pretrain_config(cfg: dict) -> dict:
    """The first phase of a config with a ``pretrain`` section: the same algorithm, network and
    wrappers on the orientation model (``env_kwargs`` model = spp) for ``pretrain.n_timesteps`` beats,
    with the pre-training's own stop rule (else the config's)."""
    pre = {k: v for k, v in cfg.items() if k != "pretrain"}
    pre["env_kwargs"] = {**(cfg.get("env_kwargs") or {}), "model": "spp"}
    pre["n_timesteps"] = cfg["pretrain"]["n_timesteps"]
    if "stop" in cfg["pretrain"]:
        pre["stop"] = cfg["pretrain"]["stop"]
    return pre


def _positive_int(value, what: str) -> int:
    """``value`` as a positive whole number (6e4 and "6e4" included); SystemExit naming ``what`` if not."""
    try:
        number = float(value)
        ok = not isinstance(value, bool) and math.isfinite(number) and number >= 1 and number == int(number)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise SystemExit(f"{what} = {value!r}: expected a positive whole number")
    return int(number)


RANGES = {"learning_rate": (0.0, 1.0, False), "gamma": (0.0, 1.0, False), "gae_lambda": (0.0, 1.0, True),
          "clip_range": (0.0, 10.0, False), "vf_coef": (0.0, 100.0, True), "max_grad_norm": (0.0, 1e6, False),
          "tau": (0.0, 1.0, False), "eta_rate": (0.0, 1e6, False), "action_bias": (-1.0, 1.0, True),
          "ent_coef": (0.0, 10.0, True)}
"""(low, high, low included) of the config's numbers; schedules (lin_<x>) are checked at their start value."""


def validate_config(cfg: dict, where: str) -> None:
    """The whole config checked before anything is written: every key a known one (the
    algorithm's constructor's or :data:`META_KEYS`), every number finite and within :data:`RANGES`,
    schedules and activations that parse, a policy of the algorithm, the sizes of
    :class:`~baselines.metadata.TrainingConfig`; SystemExit with one line."""
    import inspect

    from pydantic import ValidationError

    from viscogym.utils.validation import first_error

    from .metadata import TrainingConfig

    Algo = algo_class(cfg)
    known = {k for k in inspect.signature(Algo.__init__).parameters if not k.startswith("_")} - {
        "self", "env", "policy", "device", "seed", "verbose", "tensorboard_log"}     # the last four are the trainer's
    unknown = sorted(k for k in cfg if k not in known and k not in META_KEYS)
    if unknown:
        raise SystemExit(f"{where} {unknown[0]}: not a key of {Algo.__name__} or of baselines.train; allowed: "
                         f"{', '.join(sorted(known))} and the project's own, {', '.join(META_KEYS[:-len(UNSUPPORTED)])}")
    policy = POLICIES[cfg.get("algo", "ppo")]
    if cfg.get("policy") != policy:
        raise SystemExit(f"{where} policy = {cfg.get('policy')!r}: allowed for {Algo.__name__}: {policy}")
    for key, (lo, hi, closed) in RANGES.items():
        if key not in cfg or (key == "ent_coef" and isinstance(cfg[key], str) and cfg[key].startswith("auto")):
            continue
        value = cfg[key]
        try:
            number = float(value[4:]) if isinstance(value, str) and value.startswith("lin_") else float(value)
        except (TypeError, ValueError):
            raise SystemExit(f"{where} {key} = {value!r}: expected a number or lin_<number>") from None
        if isinstance(value, bool) or not math.isfinite(number) or not (lo <= number if closed else lo < number) \
                or number > hi:
            raise SystemExit(f"{where} {key} = {value!r}: expected a number in {'[' if closed else '('}{lo:g}, {hi:g}]")
    try:
        _policy_kwargs(cfg.get("policy_kwargs"))
    except KeyError as exc:
        raise SystemExit(f"{where} policy_kwargs.activation_fn = {exc.args[0]!r}: allowed: tanh, relu, elu") from None
    except (TypeError, ValueError) as exc:
        raise SystemExit(f"{where} policy_kwargs: {exc}") from None
    try:                                 # the sizes that grow a run (network, frames, rollouts, threads)
        TrainingConfig.model_validate(cfg)
    except ValidationError as exc:
        raise SystemExit(f"{where} {first_error(exc)}") from None


def check_buildable(env_id: str, cfg: dict, where: str) -> None:
    """:func:`validate_config`, then the env and the model built once and dropped: what the env or
    the algorithm itself refuses shows before anything is written; SystemExit with one line."""
    validate_config(cfg, where)
    try:
        venv = make_env(env_id, cfg, None)
    except (TypeError, ValueError) as exc:
        raise SystemExit(f"python -m baselines.train: env_kwargs {cfg.get('env_kwargs')!r} (--set or the config): "
                         f"{(str(exc).splitlines() or [''])[0]}") from None
    try:
        from .checkpoint import build_model

        build_model(cfg, venv)
    except Exception as exc:
        raise SystemExit(f"python -m baselines.train: {where}: {type(exc).__name__}: "
                         f"{(str(exc).splitlines() or [''])[0]}") from None
    finally:
        venv.close()


# ----------------------------------------------------------------------------------------- versions
def versions() -> dict:
    import gymnasium
    import numba
    import stable_baselines3
    import torch

    import viscogym

    out = {"python": platform.python_version(), "numpy": np.__version__, "torch": torch.__version__,
           "stable_baselines3": stable_baselines3.__version__, "gymnasium": gymnasium.__version__,
           "viscogym": getattr(viscogym, "__version__", None), "numba": numba.__version__,
           "platform": platform.platform(), "cpu_count": os.cpu_count()}
    if out["viscogym"] is None:
        from importlib.metadata import version
        out["viscogym"] = version("viscogym")
    try:
        import sb3_contrib
        out["sb3_contrib"] = sb3_contrib.__version__
    except ImportError:
        pass
    return out


# -------------------------------------------------------------------------------------------- env
def make_env(env_id: str, cfg: dict, seed: int):
    """The training VecEnv: :func:`baselines.wrappers.make_vec_env` of the config with its
    ``n_envs`` (the native vector env through the SB3 adapter, VecMonitor, the features of
    :mod:`baselines.wrappers` when ``eta_rate`` is set, VecFrameStack when ``frame_stack`` > 1).
    Sub-environment i is seeded with ``seed + i``."""
    from .wrappers import make_vec_env

    return make_vec_env(env_id, cfg, seed=seed)


def agent_stem(algo: str, seed: int) -> str:
    """The name of a trained agent of ``algo`` and ``seed``: ``seed<k>`` for ``ppo`` (the shipped
    ``trained/<env-id>/seed<k>.zip`` and run directory ``runs/<env-id>/seed<k>``), ``<algo>_seed<k>``
    otherwise (``trained/<env-id>/ppo_lstm_seed<k>.zip``, ``runs/<env-id>/ppo_lstm_seed<k>``): one
    folder per env id, files of every algorithm side by side (the package data is ``trained/*/*``)."""
    return f"seed{seed}" if algo == "ppo" else f"{algo}_seed{seed}"


def env_seed(seed: int) -> int:
    """Reset seed of the training envs (sub-environment i: ``env_seed + i``; distinct per training seed)."""
    return 1000 * seed


# ------------------------------------------------------------------------------------ checkpoints
def _checkpoints(run_dir: Path) -> list[tuple[int, Path]]:
    out = []
    for p in (run_dir / "checkpoints").glob("ckpt_*.zip"):
        try:
            out.append((int(p.stem.split("_")[1]), p))
        except ValueError:
            continue
    return sorted(out)


def _newest_checkpoint(run_dir: Path, warn, restore_into=None) -> tuple[int, Path, dict, object] | None:
    """(timesteps, path, contents, restored) of the newest checkpoint that loads and, with
    ``restore_into`` (contents -> the restored model), restores: a checkpoint whose state does not
    fit the model, names an unknown generator or holds non-finite weights counts as damaged; a
    damaged newer one is skipped with a one-line warning. None if there is none; SystemExit if none
    of them loads."""
    from .checkpoint import read_checkpoint

    found = _checkpoints(run_dir)
    for steps, path in reversed(found):
        try:
            ckpt = read_checkpoint(path)
            return steps, path, ckpt, None if restore_into is None else restore_into(ckpt)
        except Exception as exc:     # a torn or foreign file: any failure to read or restore it
            why = (str(exc).splitlines() or [""])[0]
            warn(f"warning: {path}: damaged checkpoint, skipped ({type(exc).__name__}: {why})")
    if found:
        raise SystemExit(f"{run_dir}: none of its {len(found)} checkpoints loads; --fresh to start over")
    return None


def _atomic_json(path: Path, data: dict) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")
    os.replace(tmp, path)


def read_curve(path: Path, upto: int | None = None) -> list[dict]:
    """The rows of a learning curve ``progress.csv`` (none if it is missing), up to ``upto``
    timesteps; ValueError with one line if the file is damaged (not UTF-8, other columns, a row
    whose timesteps is not a whole number)."""
    from viscogym.utils import files

    if not path.exists():
        return []
    try:
        rows = list(csv.DictReader(io.StringIO(files.read_text(path, "learning curve", CURVE_LIMIT), newline="")))
        if rows and set(rows[0]) != set(CSV_FIELDS):
            raise ValueError(f"columns {sorted(map(str, rows[0]))}, expected {', '.join(CSV_FIELDS)}")
        steps = [int(r["timesteps"]) for r in rows]
    except files.UserFileError as exc:
        raise ValueError(str(exc)) from None
    except (ValueError, TypeError, csv.Error) as exc:
        raise ValueError(f"{path}: a damaged learning curve ({(str(exc).splitlines() or [''])[0]})") from None
    return [r for r, t in zip(rows, steps) if upto is None or t <= upto]


def _run_record(path: Path) -> dict:
    """A run's ``run.json`` or ``model.json`` (env id, seed, config); SystemExit with one line if damaged."""
    from viscogym.utils import files

    try:
        data = files.read_json(path, "run record")
    except files.UserFileError as exc:
        raise SystemExit(f"{exc}; --fresh to start over") from None
    if not (isinstance(data, dict) and isinstance(data.get("config"), dict) and isinstance(data.get("seed"), int)
            and isinstance(data.get("env_id"), str)):
        raise SystemExit(f"{path}: a damaged run record (expected an object with env_id, seed and config); "
                         "--fresh to start over")
    return data


def _write_curve(path: Path, rows: list[dict]) -> None:
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_FIELDS)
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def make_callback(run_dir: Path, total: int, cfg: dict, wall0: float, episodes0: int, curve: list[dict],
                  progress: bool, pending: list[float] | None = None):
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    from .checkpoint import save_checkpoint

    row_every = int(cfg.get("row_every") or (ROW_EVERY_SAC if cfg.get("algo") == "sac" else 1))

    class TrainingLog(BaseCallback):
        """Progress bar, learning curve rows and checkpoints at rollout boundaries."""

        def _on_training_start(self) -> None:
            self.stopped_at = None        # timesteps at which the stop rule held (after that update)
            self.abort = False
            self.t_start = time.perf_counter()
            self.start_steps = self.num_timesteps
            self.episodes = episodes0
            self.returns: list[float] = list(pending or [])   # finished episodes not yet in a row
            self.last_ckpt = self.num_timesteps
            self.bar = tqdm(total=total, initial=self.num_timesteps, unit="beat", unit_scale=True,
                            desc=f"{run_dir.parent.name}/{run_dir.name}", disable=not progress,
                            mininterval=1.0 if sys.stderr.isatty() else 30.0, dynamic_ncols=True)

        def wall(self) -> float:
            return wall0 + time.perf_counter() - self.t_start

        def _on_step(self) -> bool:
            if self.abort:                # the first step after the stop: the algorithm ends here
                return False
            for info in self.locals["infos"]:
                ep = info.get("episode")
                if ep is not None:
                    self.returns.append(float(ep["r"]))
            self.bar.update(self.training_env.num_envs)
            return True

        def _on_rollout_start(self) -> None:
            # after the update of the previous rollout: a consistent point to checkpoint
            if self.stopped_at is not None:
                self.checkpoint()         # the model as it stops, then end at the next step
                self.abort = True
            elif self.num_timesteps - self.last_ckpt >= int(cfg["checkpoint_every"]):
                self.checkpoint()

        def _on_rollout_end(self) -> None:
            last = int(curve[-1]["timesteps"]) if curve else 0
            if not self.returns or self.num_timesteps - last < row_every:
                return                    # a row spans row_every timesteps at least (SAC's rollouts are one env step)
            self.episodes += len(self.returns)
            wall = self.wall()
            row = {"timesteps": self.num_timesteps, "episodes": self.episodes,
                   "mean_return": repr(float(np.mean(self.returns))),
                   "std_return": repr(float(np.std(self.returns))), "wall_s": f"{wall:.3f}",
                   "beats_per_s": f"{(self.num_timesteps - self.start_steps) / (wall - wall0):.1f}"}
            curve.append(row)
            _write_curve(run_dir / "progress.csv", curve)
            self.bar.set_postfix(ret=f"{np.mean(self.returns):.3f}", refresh=False)
            self.returns = []
            if plateaued(curve, cfg.get("stop")):
                self.stopped_at = self.num_timesteps

        def checkpoint(self) -> None:
            steps = self.num_timesteps
            ckdir = run_dir / "checkpoints"
            ckdir.mkdir(parents=True, exist_ok=True)
            save_checkpoint(self.model, ckdir / f"ckpt_{steps}.zip",
                            {"timesteps": steps, "wall_s": self.wall(), "episodes": self.episodes,
                             "pending_returns": [float(r) for r in self.returns]})
            # keep the newest KEEP_CHECKPOINTS up to now; newer ones are damaged leftovers of a resume
            found = _checkpoints(run_dir)
            keep = [p for t, p in found if t <= steps][-KEEP_CHECKPOINTS:]
            for _, old in found:
                if old not in keep:
                    old.unlink(missing_ok=True)
            self.last_ckpt = steps

        def _on_training_end(self) -> None:
            self.bar.close()

    return TrainingLog()


# --------------------------------------------------------------------------------- run directory
def _trainer_file(rel: Path) -> bool:
    """Whether ``rel`` (relative to a run directory) is a file baselines.train writes."""
    parts = rel.parts
    name = parts[-1]
    if len(parts) == 1:
        return name in RUN_FILES or name == "model.saving.zip" or (name.endswith(".tmp") and name[:-4] in RUN_FILES)
    if len(parts) == 2 and parts[0] == TENSORBOARD_DIR:
        return name.startswith("events.out.tfevents.")
    if len(parts) == 2 and parts[0] == "checkpoints":
        stem = name.split(".")[0]
        return (name == "saving.zip" or (stem.startswith("ckpt_") and stem[5:].isdigit()
                                          and name[len(stem):] in (".zip", ".json", ".json.tmp")))
    return False


def clear_run_dir(run_dir: Path) -> None:
    """``--fresh``: delete what a trainer wrote in ``run_dir`` (its lock excepted); a directory that
    holds anything else is not a run directory and is refused (SystemExit), nothing deleted."""
    ours, other, nested = [], [], None
    for p in sorted(run_dir.iterdir()):
        if p.name == PRETRAIN_DIR and p.is_dir() and not p.is_symlink():
            nested = p                   # the pre-training's own run directory
        elif p.name in ("checkpoints", TENSORBOARD_DIR) and p.is_dir() and not p.is_symlink():
            entries = sorted(p.iterdir())
            for q in entries:
                rel = q.relative_to(run_dir)
                (ours if q.is_file() and not q.is_symlink() and _trainer_file(rel) else other).append(rel)
        else:
            rel = p.relative_to(run_dir)
            (ours if p.is_file() and not p.is_symlink() and _trainer_file(rel) else other).append(rel)
    if other:
        more = f" and {len(other) - 1} more" if len(other) > 1 else ""
        raise SystemExit(f"{run_dir}: not a run directory of baselines.train (it holds {other[0]}{more}); "
                         f"--fresh deletes only a run's own files: give another --run-dir")
    if nested is not None:
        clear_run_dir(nested)            # refuses (deleting nothing) if it holds a file of someone else
        nested.rmdir()
    for rel in ours:
        if rel != Path(LOCK_NAME):
            (run_dir / rel).unlink()
    for sub in ("checkpoints", TENSORBOARD_DIR):
        if (run_dir / sub).is_dir():
            (run_dir / sub).rmdir()


# ------------------------------------------------------------------------------------------- train
def train(env_id: str, seed: int, cfg: dict, run_dir: Path, progress: bool = True, fresh: bool = False,
          command: str | None = None, log=print, warn=None) -> dict:
    """Train (or resume, or return the finished run in) ``run_dir``, holding its lock
    (:data:`LOCK_NAME`; SystemExit naming the owner if a live process holds it); with ``fresh``, the
    run's files are deleted first (:func:`clear_run_dir`). Returns the model metadata."""
    from viscogym.utils.locks import FolderLock, LockHeld

    run_dir = Path(run_dir)
    try:
        lock = FolderLock(run_dir, LOCK_NAME, what="training").acquire()
    except LockHeld as exc:
        raise SystemExit(str(exc)) from None
    except OSError as exc:          # a folder that cannot be made, a lock that is a directory, ...
        raise SystemExit(f"{run_dir}: cannot take its training lock {LOCK_NAME} ({exc.strerror or exc}); "
                         "allowed: a writable folder (or one to make) whose lock is a file") from None
    warn = warn or (lambda line: print(line, file=sys.stderr))
    with lock:
        if fresh:
            clear_run_dir(run_dir)
        pretrained = None
        if cfg.get("pretrain"):          # the recipe: the orientation model first, then the chain from its weights
            pretrained = _train(env_id, seed, pretrain_config(cfg), run_dir / PRETRAIN_DIR, progress, command, log, warn)
        return _train(env_id, seed, cfg, run_dir, progress, command, log, warn, pretrained=pretrained)


def _train(env_id, seed, cfg, run_dir, progress, command, log, warn, pretrained: dict | None = None) -> dict:
    """One phase of training in ``run_dir``; ``pretrained``: the metadata of a finished pre-training in
    ``run_dir/pretrain``, whose weights a fresh model starts from (a resumed one has its own)."""
    import torch

    from .checkpoint import build_model, read_tensors, restore

    run_dir.mkdir(parents=True, exist_ok=True)    # the top run's folder exists (its lock), a phase's maybe not
    final_meta = run_dir / "model.json"
    if final_meta.exists() and (run_dir / "model.zip").exists():
        meta = _run_record(final_meta)
        if meta["config"] == cfg and meta["seed"] == seed:
            log(f"{run_dir}: already trained ({meta['timesteps']} timesteps); --fresh to retrain")
            return meta
        if not (_same(meta["config"], cfg) and meta["seed"] == seed):
            raise SystemExit(
                f"{run_dir}: holds a finished run with another config or seed; use --fresh or --run-dir")
        final_meta.unlink()              # the same run, trained further (a larger n_timesteps)

    run_meta_path = run_dir / "run.json"
    if run_meta_path.exists():
        old = _run_record(run_meta_path)
        if not _same(old["config"], cfg) or old["seed"] != seed or old["env_id"] != env_id:
            raise SystemExit(f"{run_dir}: its checkpoints belong to another config, seed or env "
                             f"(see {run_meta_path}); use --fresh or another --run-dir")
    else:
        _atomic_json(run_meta_path, {"env_id": env_id, "seed": seed, "config": cfg, "command": command})

    set_torch_threads(int(cfg["torch_threads"]))
    Algo = algo_class(cfg)
    total = int(cfg["n_timesteps"])
    venv = make_env(env_id, cfg, env_seed(seed))

    def restore_into(ckpt):              # a fresh model for each try: a failed restore may leave it half set
        model = build_model(cfg, venv, seed=seed)
        restore(model, ckpt)             # weights, optimizer, counters, the env's episodes, generators
        return model

    found = _newest_checkpoint(run_dir, warn, restore_into)
    if found:
        steps, path, ckpt, model = found
        info = ckpt["state"]["info"]
        wall0, episodes0 = float(info["wall_s"]), int(info["episodes"])
        pending = [float(r) for r in info.get("pending_returns", [])]
        try:
            curve = read_curve(run_dir / "progress.csv", steps)
        except ValueError as exc:
            raise SystemExit(f"{exc}; --fresh to start over") from None
        _write_curve(run_dir / "progress.csv", curve)
        log(f"{run_dir}: resuming from {path.name} at {model.num_timesteps} timesteps "
            f"({wall0:.0f} s of training so far)")
    else:
        model = build_model(cfg, venv, seed=seed)
        if pretrained is not None:       # the pre-trained weights (weights only: its optimizer starts afresh)
            model.policy.load_state_dict(read_tensors(run_dir / PRETRAIN_DIR / "model.zip")["policy"])
        elif cfg.get("action_bias"):
            init_action_bias(model, float(cfg["action_bias"]))
        venv.seed(env_seed(seed))        # the constructor seeded the envs with `seed`; distinct per seed
        wall0, episodes0, curve, pending = 0.0, 0, [], []
        _write_curve(run_dir / "progress.csv", curve)
        log(f"{run_dir}: training {env_id} seed {seed} for {total} timesteps")
    model.set_logger(training_logger(run_dir))
    load_start = os.getloadavg()[0]
    remaining = total - model.num_timesteps
    freq = cfg.get("train_freq", 1)
    per_rollout = int(cfg["n_envs"]) * int(cfg.get("n_steps", freq[0] if isinstance(freq, list) else freq
                                                   if cfg["algo"] == "sac" else 2048))
    bar_total = model.num_timesteps + per_rollout * math.ceil(max(remaining, 0) / per_rollout)
    callback = make_callback(run_dir, bar_total, cfg, wall0, episodes0, curve, progress, pending)
    stopped_at = None
    if remaining > 0 and not plateaued(curve, cfg.get("stop")):
        model.learn(remaining, callback=callback, reset_num_timesteps=False)
        stopped_at = callback.stopped_at
        if stopped_at is None:
            callback.checkpoint()
        else:                            # the step taken after the stop changed no weights
            model.num_timesteps = stopped_at
    elif remaining > 0:                  # resumed from the checkpoint the stop rule wrote
        stopped_at = model.num_timesteps
    wall = callback.wall() if hasattr(callback, "t_start") else wall0     # t_start: learn() ran
    tmp = run_dir / "model.saving.zip"
    model.save(str(tmp))
    os.replace(tmp, run_dir / "model.zip")
    meta = {"env_id": env_id, "seed": seed, "config": cfg, "timesteps": int(model.num_timesteps),
            "wall_s": wall, "beats_per_s": model.num_timesteps / wall if wall > 0 else None,
            "command": command, "versions": versions(), "torch_threads_after": torch.get_num_threads(),
            "numba_threads": _numba_threads(), "algo_class": f"{Algo.__module__}.{Algo.__name__}",
            "load_average": [round(load_start, 2), round(os.getloadavg()[0], 2)],
            "stopped_by": "plateau" if stopped_at is not None else "n_timesteps"}
    if pretrained is not None:
        meta["pretrain"] = {k: pretrained[k] for k in ("timesteps", "wall_s", "beats_per_s", "stopped_by")}
    _atomic_json(final_meta, meta)
    venv.close()
    log(f"{run_dir}: {meta['timesteps']} timesteps in {wall:.0f} s ({meta['beats_per_s'] or 0:.0f} beats/s)")
    return meta


def training_logger(run_dir: Path):
    """SB3's logger, writing its rollout and train scalars (episode return, losses, KL, ...) to
    TensorBoard event files in ``run_dir/tensorboard`` at every update, beside ``progress.csv``;
    silent when the tensorboard package is not installed."""
    import importlib.util

    from stable_baselines3.common.logger import configure

    formats = ["tensorboard"] if importlib.util.find_spec("tensorboard") is not None else []
    return configure(str(run_dir / TENSORBOARD_DIR), formats)


def init_action_bias(model, bias: float) -> None:
    """Start the policy's mean action at ``bias`` (the bias of its action layer) instead of 0.

    In ViscotaxisRandomGradient-v0 left and right are symmetric: averaged over the gradient
    directions, turning either way is worth the same, so at a policy whose mean action is 0 the
    policy gradient of the mean vanishes and PPO stays near passive for a long time (measured: no
    progress in 300k beats). A policy that already turns one way gets a first-order signal for *when*
    to turn (while the viscosity is not rising fast) and when to stop.
    """
    import torch

    with torch.no_grad():
        model.policy.action_net.bias.fill_(bias)


def set_torch_threads(n: int) -> None:
    """torch.set_num_threads(n) that lasts: numba's OpenMP threading layer, started by the first
    parallel kernel (the env's first beat), resets the OpenMP thread count that torch shares to
    numba's own (2 on 2 cores), undoing an earlier torch.set_num_threads. Start it first."""
    import torch

    try:
        from numba.np.ufunc.parallel import _launch_threads
        _launch_threads()
    except ImportError:     # pragma: no cover - numba internals moved; the check below still reports it
        pass
    torch.set_num_threads(n)


def _same(a: dict, b: dict) -> bool:
    """Configs equal but for the keys of :data:`EXTENSIBLE`."""
    strip = lambda c: {k: v for k, v in c.items() if k not in EXTENSIBLE}
    return strip(a) == strip(b)


def _numba_threads() -> int:
    import numba
    return numba.get_num_threads()


def ship(run_dir: Path, dest_dir: Path, seed: int, algo: str = "ppo") -> Path:
    """Copy a finished run to ``dest_dir/<stem>.{zip,csv,json}``, stem :func:`agent_stem` (``seed<k>``
    for ppo)."""
    dest_dir.mkdir(parents=True, exist_ok=True)
    stem = dest_dir / agent_stem(algo, seed)
    shutil.copyfile(run_dir / "model.zip", stem.with_suffix(".zip"))
    shutil.copyfile(run_dir / "progress.csv", stem.with_suffix(".csv"))
    shutil.copyfile(run_dir / "model.json", stem.with_suffix(".json"))
    return stem


_Parser = OneLineParser


def _check_args(ap: _Parser, args) -> None:
    """Refuse bad arguments (one line naming the parameter, exit status 2) before anything is written."""
    import importlib.util

    if args.algo == "ppo_lstm" and importlib.util.find_spec("sb3_contrib") is None:
        ap.error("--algo ppo_lstm: needs sb3-contrib, which is not installed (pip install \"sb3-contrib>=2.3\")")
    path = Path(args.config) if args.config else config_path(args.algo)
    if not path.is_file():
        what = f"--config {args.config}" if args.config else f"--algo {args.algo}"
        ap.error(f"{what}: no hyperparameter file {path}" + ("" if args.config else "; give one with --config FILE"))
    try:
        sections = read_sections(path)
    except SystemExit as exc:
        ap.error(f"--config: {exc.code}")
    import gymnasium

    import viscogym  # noqa: F401  (registers the environments)

    allowed = [k for k in sections if k in gymnasium.registry]
    if args.env not in allowed:
        ap.error(f"--env {args.env}: not an environment of {path.name}; allowed: {', '.join(allowed) or 'none'}")
    if args.timesteps is not None:
        try:
            _positive_int(args.timesteps, "--timesteps")
        except SystemExit:
            ap.error(f"--timesteps {args.timesteps:g}: expected a positive whole number of timesteps "
                     f"(e.g. 60000 or 6e4)")
    bad = [s for s in args.seed if not 0 <= s < 2 ** 32]
    if bad:
        ap.error(f"--seed {bad[0]}: expected whole numbers from 0 to {2 ** 32 - 1}")
    if args.run_dir and Path(args.run_dir).exists() and not Path(args.run_dir).is_dir():
        ap.error(f"--run-dir {args.run_dir}: is a file, expected a directory")
    if args.ship:                      # where the agents go, checked before hours of training
        from viscogym.utils import files

        for seed in args.seed:
            stem = Path(args.ship) / args.env / agent_stem(args.algo, seed)
            for suffix in (".zip", ".csv", ".json"):
                try:
                    files.output_file(stem.with_suffix(suffix), "--ship")
                except files.OutputError as exc:
                    ap.error(str(exc))


def _interrupted(run_dir: Path | None) -> str:
    """The one line printed on Ctrl-C."""
    if run_dir is None:
        return "interrupted before training started"
    ck = _checkpoints(run_dir)
    where = f"the last checkpoint is at {ck[-1][0]} timesteps" if ck else "no checkpoint yet"
    return f"interrupted: {where}; run the same command again to resume"


def main(argv=None) -> int:
    stop_on_sigterm()                  # SIGTERM stops as Ctrl-C does: at the next beat, resumable
    signal.signal(signal.SIGINT, signal.default_int_handler)   # also when started in the background
    ap = _Parser(prog="python -m baselines.train", description=__doc__.split("\n\n")[0])
    ap.add_argument("--algo", default="ppo", choices=ALGOS, help="algorithm (default ppo): its hyperparameters "
                                                                  "are baselines/hyperparams/<algo>.yml")
    ap.add_argument("--env", default="Viscotaxis-v0", help="environment id (default Viscotaxis-v0)")
    ap.add_argument("--seed", type=int, nargs="+", default=[0], help="training seed(s), run one after another")
    ap.add_argument("--config", help="YAML file with a section per env id (default: "
                                     "baselines/hyperparams/<algo>.yml of the package)")
    ap.add_argument("--budget", action="store_true", help="apply the section's budget sub-section (small, fast)")
    ap.add_argument("--timesteps", type=float, help="override n_timesteps")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key")
    ap.add_argument("--run-dir", help="run directory (default runs/<env-id>/seed<k>, runs/<env-id>/ppo_lstm_seed<k> "
                                      "for ppo_lstm; with several seeds: <run-dir>/seed<k>)")
    ap.add_argument("--ship", metavar="DIR", help="copy the trained agent to DIR/<env-id>/seed<k>.* "
                                                  "(ppo_lstm: DIR/<env-id>/ppo_lstm_seed<k>.*; the shipped "
                                                  "ones: baselines/trained)")
    ap.add_argument("--fresh", action="store_true", help="delete the run's files and start over (a directory "
                                                         "holding other files is refused)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    run_dir = None
    try:
        args = ap.parse_args(argv)
        _check_args(ap, args)
        overrides = list(args.set)
        if args.timesteps is not None:
            overrides.append(f"n_timesteps={int(args.timesteps)}")
        cfg = load_config(args.env, args.config, args.budget, overrides, algo=args.algo)
        where = f"{Path(args.config) if args.config else config_path(args.algo)} [{args.env}] (or --set)"
        check_buildable(args.env, cfg, where)
        command = "python -m baselines.train " + " ".join(
            shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:]))
        for seed in args.seed:
            if args.run_dir:
                run_dir = Path(args.run_dir) / f"seed{seed}" if len(args.seed) > 1 else Path(args.run_dir)
            else:
                run_dir = RUNS_DIR / args.env / agent_stem(args.algo, seed)
            train(args.env, seed, cfg, run_dir, progress=not args.no_progress, fresh=args.fresh, command=command)
            if args.ship:
                stem = ship(run_dir, Path(args.ship) / args.env, seed, args.algo)
                print(f"shipped {stem}.zip")
    except KeyboardInterrupt as exc:       # Ctrl-C, or SIGTERM (Terminated): resumable either way
        print(_interrupted(run_dir), file=sys.stderr)
        return TERMINATED if isinstance(exc, Terminated) else INTERRUPTED
    except SystemExit as exc:
        if isinstance(exc.code, str):      # a refusal: a bad argument or run directory, a busy lock
            print(exc.code, file=sys.stderr)
            return 2
        return exc.code or 0               # argparse's own exit (--help, a bad option)
    return 0


if __name__ == "__main__":
    from .cli import exit_with, run_command

    exit_with(run_command("python -m baselines.train", main))
