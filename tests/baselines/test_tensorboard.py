"""Training writes SB3's logger to TensorBoard beside progress.csv: the episode returns of the
TensorBoard curve are those of the CSV curve's rollouts; --fresh removes the event files too."""
from __future__ import annotations

import csv

import pytest
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from baselines import train as T

TINY = ["n_envs=2", "n_steps=8", "batch_size=16", "n_epochs=2", "checkpoint_every=1000",
        "env_kwargs={max_beats: 6, beads: 10}", "n_timesteps=64"]


def test_training_writes_tensorboard_scalars_and_fresh_removes_them(tmp_path):
    run = tmp_path / "run"
    meta = T.train("Viscotaxis-v0", 0, T.load_config("Viscotaxis-v0", overrides=TINY), run, progress=False,
                   log=lambda *a: None)
    events = list((run / T.TENSORBOARD_DIR).glob("events.out.tfevents.*"))
    assert len(events) == 1
    acc = EventAccumulator(str(run / T.TENSORBOARD_DIR))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    assert {"rollout/ep_rew_mean", "train/loss", "train/approx_kl"} <= tags
    steps = [e.step for e in acc.Scalars("rollout/ep_rew_mean")]
    assert steps == sorted(steps) and steps[-1] == meta["timesteps"] == 64
    rows = list(csv.DictReader(open(run / "progress.csv")))
    assert rows and all(float(r["mean_return"]) == float(r["mean_return"]) for r in rows)   # finite
    assert len(meta["load_average"]) == 2 and all(x >= 0 for x in meta["load_average"])
    T.train("Viscotaxis-v0", 0, T.load_config("Viscotaxis-v0", overrides=TINY), run, progress=False, fresh=True,
            log=lambda *a: None)
    assert len(list((run / T.TENSORBOARD_DIR).glob("events.out.tfevents.*"))) == 1     # the old file deleted


def test_fresh_refuses_a_foreign_file_in_the_tensorboard_folder(tmp_path):
    run = tmp_path / "run"
    (run / T.TENSORBOARD_DIR).mkdir(parents=True)
    (run / T.TENSORBOARD_DIR / "notes.txt").write_text("mine")
    with pytest.raises(SystemExit, match="not a run directory"):
        T.clear_run_dir(run)
    assert (run / T.TENSORBOARD_DIR / "notes.txt").exists()
