"""Random SIGINT and SIGKILL of a training run, resumed until it finishes (finding 5 of the
reliability review): the final weights and the learning curve are exactly those of an uninterrupted
run, nothing lost, repeated or changed; Ctrl-C stops within about a second with status 130 and one line.

The run is tiny (2 swimmers of 10 beads, episodes of 12 beats, 16 timesteps per rollout and a
checkpoint after every rollout, 640 timesteps), so that kills land in rollouts, updates and
checkpoint writes alike. The killed runs are subprocesses of ``python -m baselines.train``; the
uninterrupted reference runs in-process (the same code and config).
"""
import csv
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from baselines import train as T  # noqa: E402
from tests.baselines.test_reliability import _curve, assert_same_weights  # noqa: E402

ENV_ID, SEED, TOTAL = "Viscotaxis-v0", 5, 640
SETTINGS = ["n_envs=2", "n_steps=8", "batch_size=16", "n_epochs=2", "checkpoint_every=16",
            "env_kwargs={max_beats: 12, beads: 10}"]
KILLS = 3


def _command(run_dir):
    sets = [a for kv in SETTINGS for a in ("--set", kv)]
    return [sys.executable, "-m", "baselines.train", "--env", ENV_ID, "--seed", str(SEED), "--no-progress",
            "--timesteps", str(TOTAL), "--run-dir", str(run_dir), *sets]


def _done_steps(run_dir) -> int:
    ck = T._checkpoints(run_dir)
    return ck[-1][0] if ck else 0


def _wait_for_checkpoint(proc, run_dir, steps, timeout=300.0) -> None:
    """Until ``run_dir`` has a checkpoint at ``steps`` timesteps or more, or ``proc`` has ended."""
    deadline = time.monotonic() + timeout
    while proc.poll() is None and _done_steps(run_dir) < steps and time.monotonic() < deadline:
        time.sleep(0.005)


@pytest.mark.bad_input(
    'Ctrl-C or SIGKILL during training',
    '`python -m baselines.train`',
    'Ctrl-C: one line, exit 130 within about 0.3 s; a rerun resumes from the last checkpoint and ends'
    ' with the same weights and curve as an uninterrupted run',
    section='training',
    also=('tests/reliability/test_train_faults.py::test_ctrl_c_during_a_checkpoint_write_is_raised_after_it',))
@pytest.mark.slow
def test_random_kills_and_resumes_end_exactly_where_an_uninterrupted_run_ends(tmp_path):
    reference = tmp_path / "uninterrupted"
    cfg = T.load_config(ENV_ID, overrides=SETTINGS + [f"n_timesteps={TOTAL}"])
    T.train(ENV_ID, SEED, cfg, reference, progress=False, log=lambda line: None)

    rng = np.random.default_rng(20240611)
    kinds = [signal.SIGINT, signal.SIGKILL, [signal.SIGINT, signal.SIGKILL][rng.integers(2)]]
    kinds = [kinds[i] for i in rng.permutation(KILLS)]
    run = tmp_path / "killed"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"} | {"PYTHONUNBUFFERED": "1"}
    delivered, firsts = [], []
    for attempt in range(KILLS + 3):
        done = _done_steps(run)
        proc = subprocess.Popen(_command(run), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        firsts.append(proc.stdout.readline())       # "training ..." or "resuming ...": about to learn
        kind = kinds[attempt] if attempt < KILLS else None
        if kind is not None:
            # a random point: past a random checkpoint of what is left, then up to about a rollout more
            _wait_for_checkpoint(proc, run, done + rng.uniform(0.0, 0.8) * (TOTAL - done))
            time.sleep(rng.uniform(0.0, 0.2))
            if proc.poll() is None:
                proc.send_signal(kind)
        sent = time.monotonic()
        out, err = proc.communicate(timeout=600)
        stopped = time.monotonic() - sent
        if proc.returncode == 0:                    # finished (maybe just before the signal)
            assert err == "", err
            break
        delivered.append(kind)
        if kind == signal.SIGINT:
            assert proc.returncode == 130, err
            assert err.count("\n") == 1 and err.startswith("interrupted"), err
            assert stopped < 2.0, stopped
            assert not (run / "train.lock").exists()
        else:
            assert kind == signal.SIGKILL and proc.returncode == -signal.SIGKILL, out + err
            owner = json.loads((run / "train.lock").read_text())     # left behind, taken over next
            assert owner["pid"] == proc.pid
    else:
        pytest.fail(f"not finished after {KILLS + 3} runs")

    assert set(delivered) == {signal.SIGINT, signal.SIGKILL}, (delivered, firsts)
    assert any(line.startswith(f"{run}: resuming from ckpt_") for line in firsts), firsts
    meta = json.loads((run / "model.json").read_text())
    assert meta["timesteps"] == TOTAL and meta["seed"] == SEED and meta["config"] == cfg
    assert {"python", "numpy", "torch", "stable_baselines3", "gymnasium", "viscogym", "numba"} <= set(meta["versions"])
    assert_same_weights(run / "model.zip", reference / "model.zip")
    assert _curve(run) == _curve(reference)           # timesteps, episodes, mean and std of the returns
    with open(run / "progress.csv", newline="") as fh:
        wall = [float(r["wall_s"]) for r in csv.DictReader(fh)]
    assert len(wall) > 10 and wall == sorted(wall)    # the training time adds up over the segments


def test_ctrl_c_during_a_checkpoint_write_is_raised_after_it():
    """SIGINT while a checkpoint is written waits for the write (torch's zip writer, interrupted,
    raised RuntimeError instead of KeyboardInterrupt): the block finishes, then KeyboardInterrupt."""
    from baselines.checkpoint import interrupt_deferred

    finished = []
    with pytest.raises(KeyboardInterrupt):
        with interrupt_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            finished.append(True)
    assert finished == [True]
    with interrupt_deferred():                      # no signal: nothing raised
        pass
