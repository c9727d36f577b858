"""A hyperparameter search for one task with optuna (TPE), resumable, every trial a run of baselines.train.

    python -m baselines.tune --env ViscotaxisLandscape-v0 [--trials 20] [--timesteps 200000]
        [--set key=value ...] [--study-dir DIR]

Each trial draws the keys of :data:`SPACE` into the task's section of ``hyperparams/ppo.yml`` (after
the ``--set`` overrides, e.g. ``--set "env_kwargs={model: spp}"`` to search on the orientation model,
about 30x cheaper per beat through PPO) and trains it for at most ``--timesteps`` beats (the section's
stop rule may end it sooner) in ``DIR/trial-<hash of its values>``. Its value is the mean return of
:data:`TUNE_EPISODES` episodes from reset seed :data:`TUNE_SEED`: the training side, far below the
evaluation seeds (1,000,000 on), which the search never sees.

The search is resumable and repeatable: the study is an optuna journal (``DIR/study.jsonl``, JSON lines:
nothing in it is unpickled), the sampler of trial k is TPE seeded with ``--seed`` + k (the same history
draws the same values), and a trial cut short (Ctrl-C, SIGTERM, a kill) is run again with its values,
resuming its run directory bit for bit. Written as they come: ``DIR/trials.csv`` (every finished
trial) and ``DIR/best.yml`` (the best trial's section, as baselines.train reads it).
"""
from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import sys
from pathlib import Path

from viscogym.utils.shell import OneLineParser

SPACE = {
    "learning_rate": ("log", 1e-4, 1e-3),
    "n_steps": ("choice", (32, 64, 128)),
    "batch_size": ("choice", (256, 512, 1024)),
    "gamma": ("choice", (0.98, 0.99, 0.995)),
    "gae_lambda": ("choice", (0.9, 0.95, 0.98)),
    "ent_coef": ("log", 1e-5, 1e-2),
    "frame_stack": ("choice", (4, 8, 16)),
    "width": ("choice", (64, 128)),
}
"""The PPO keys searched and their ranges (``width``: both hidden layers of policy_kwargs.net_arch)."""
TUNE_SEED = 500_000
"""Reset seed of the first episode a trial is scored on (episode i: TUNE_SEED + i)."""
TUNE_EPISODES = 64
TRAIN_SEED = 0
"""The training seed of every trial (the search compares values, not seeds)."""


def draw(trial) -> dict:
    """The values of :data:`SPACE` for an optuna trial."""
    out = {}
    for key, (kind, *args) in SPACE.items():
        if kind == "log":
            out[key] = trial.suggest_float(key, args[0], args[1], log=True)
        else:
            out[key] = trial.suggest_categorical(key, list(args[0]))
    return out


def trial_config(base: dict, values: dict) -> dict:
    """The section ``base`` with the drawn ``values`` in place (a batch_size above one rollout,
    n_steps x n_envs, is taken as the whole rollout)."""
    cfg = {**base, **{k: v for k, v in values.items() if k != "width"}}
    cfg["batch_size"] = min(int(values["batch_size"]), int(values["n_steps"]) * int(base["n_envs"]))
    cfg["policy_kwargs"] = {**(base.get("policy_kwargs") or {}), "net_arch": [values["width"]] * 2}
    return cfg


def trial_dir(study_dir: Path, values: dict) -> Path:
    """The run directory of a trial: named by its values, so that a trial run again resumes it."""
    key = hashlib.sha256(json.dumps(values, sort_keys=True).encode()).hexdigest()[:12]
    return study_dir / f"trial-{key}"


def score(env_id: str, run_dir: Path, cfg: dict) -> float:
    """Mean return of the trained agent of ``run_dir`` on the tuning episodes, in the env it trained on."""
    import numpy as np

    from .evaluation import rollout
    from .policies import SB3Agent

    agent = SB3Agent.load(run_dir / "model.zip", env_id=env_id)
    kwargs = {k: v for k, v in (cfg.get("env_kwargs") or {}).items() if k != "max_beats"}
    return float(np.mean(rollout(agent, env_id, TUNE_EPISODES, TUNE_SEED, **kwargs).returns()))


def finished(study) -> list:
    """The study's complete trials, in their order."""
    import optuna

    return [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]


def _write_outputs(study, study_dir: Path, base: dict) -> None:
    import yaml

    from viscogym.utils import files

    done = finished(study)
    buf = io.StringIO()
    keys = list(SPACE)
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["number", "value", "timesteps", *keys])
    for t in done:
        w.writerow([t.number, t.value, t.user_attrs.get("timesteps"), *(t.params[k] for k in keys)])
    files.write_atomic(study_dir / "trials.csv", buf.getvalue(), "trials table")
    if done:
        best = max(done, key=lambda t: t.value)
        section = trial_config(base, {k: best.params[k] for k in keys})
        head = (f"# the best of {len(done)} trials of python -m baselines.tune: trial {best.number}, mean return "
                f"{best.value:.4f} on {TUNE_EPISODES} episodes from reset seed {TUNE_SEED}\n")
        files.write_atomic(study_dir / "best.yml", head + yaml.safe_dump(section, sort_keys=False), "best section")


def search(env_id: str, trials: int, timesteps: int, overrides: list[str], study_dir: Path, seed: int = 0,
           log=print) -> object:
    """Run the search until ``trials`` trials are complete (those of an earlier run count); returns the study."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend
    from optuna.trial import TrialState

    from .train import load_config, train, validate_config

    base = load_config(env_id, overrides=list(overrides) + [f"n_timesteps={timesteps}"])
    rollout = int(base["n_steps"]) * int(base["n_envs"])     # the section itself, as a trial would clamp it
    validate_config({**base, "batch_size": min(int(base["batch_size"]), rollout)}, f"python -m baselines.tune --env {env_id}")
    study_dir.mkdir(parents=True, exist_ok=True)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = JournalStorage(JournalFileBackend(str(study_dir / "study.jsonl")))
    study = optuna.create_study(study_name=env_id, storage=storage, direction="maximize", load_if_exists=True)
    for t in study.trials:                 # cut short by an earlier run: run again with its values
        if t.state == TrialState.RUNNING:  # (a killed process left it running)
            storage.set_trial_state_values(t._trial_id, TrialState.FAIL)
    settled = [t.params or t.system_attrs.get("fixed_params", {}) for t in study.trials
               if t.state in (TrialState.COMPLETE, TrialState.WAITING, TrialState.PRUNED)]
    for t in study.get_trials(deepcopy=False, states=(TrialState.FAIL,)):
        if t.params and t.params not in settled:
            study.enqueue_trial(t.params)
            settled.append(t.params)
    for _ in range(3 * trials):            # refused draws count too: the search cannot loop for ever
        if len(finished(study)) >= trials:
            break
        study.sampler = optuna.samplers.TPESampler(seed=seed + len(finished(study)))   # the same history draws the same
        trial = study.ask()
        values = draw(trial)
        cfg = trial_config(base, values)
        run_dir = trial_dir(study_dir, values)
        try:
            validate_config(cfg, f"trial {trial.number}")
            meta = train(env_id, TRAIN_SEED, cfg, run_dir, progress=False, log=lambda *a: None)
            value = score(env_id, run_dir, cfg)
        except KeyboardInterrupt:
            study.tell(trial, state=TrialState.FAIL)
            raise
        except SystemExit as exc:          # values the trainer refuses (a batch above the rollout, ...)
            study.tell(trial, state=TrialState.PRUNED)
            log(f"trial {trial.number}: refused ({exc.code})")
            continue
        trial.set_user_attr("timesteps", int(meta["timesteps"]))
        study.tell(trial, value)
        _write_outputs(study, study_dir, base)
        log(f"trial {trial.number}: {value:.4f} after {meta['timesteps']} beats ({run_dir.name}); best so far "
            f"{max(t.value for t in finished(study)):.4f}")
    _write_outputs(study, study_dir, base)
    return study


def main(argv=None) -> int:
    from viscogym.registration import ENVIRONMENTS

    ap = OneLineParser(prog="python -m baselines.tune", description=__doc__.split("\n\n")[0])
    ap.add_argument("--env", required=True, choices=sorted(ENVIRONMENTS), metavar="ID")
    ap.add_argument("--trials", type=int, default=20, help="complete trials to reach (default 20)")
    ap.add_argument("--timesteps", type=int, default=200_000, help="most beats per trial (default 200000)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a key of the section")
    ap.add_argument("--seed", type=int, default=0, help="seed of the sampler (trial k: seed + k)")
    ap.add_argument("--study-dir", type=Path, help="default runs/tune/<env-id>")
    args = ap.parse_args(argv)
    if not 1 <= args.trials <= 1000:
        ap.error(f"--trials {args.trials}: expected a whole number from 1 to 1000")
    if not 64 <= args.timesteps <= 10 ** 9:
        ap.error(f"--timesteps {args.timesteps}: expected a whole number from 64 to 1000000000")
    if not 0 <= args.seed < 2 ** 31:
        ap.error(f"--seed {args.seed}: expected a whole number from 0 to {2 ** 31 - 1}")
    study_dir = args.study_dir or Path("runs") / "tune" / args.env
    try:
        study = search(args.env, args.trials, args.timesteps, args.set, study_dir, args.seed)
    except SystemExit as exc:
        if isinstance(exc.code, str):
            print(f"{ap.prog}: error: {exc.code}", file=sys.stderr)
            return 2
        raise
    done = finished(study)
    if not done:
        print(f"{ap.prog}: error: no trial finished ({len(study.trials)} refused or cut short)", file=sys.stderr)
        return 1
    best = max(done, key=lambda t: t.value)
    print(f"{args.env}: best of {len(done)} trials: trial {best.number}, {best.value:.4f}; "
          f"{study_dir / 'best.yml'}, {study_dir / 'trials.csv'}")
    return 0 if math.isfinite(best.value) else 1


if __name__ == "__main__":
    from .cli import exit_with, run_command

    exit_with(run_command("python -m baselines.tune", main))
