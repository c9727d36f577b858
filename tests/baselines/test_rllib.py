"""baselines.rllib: PPO through RLlib's env runners on the native vector env, on a local Ray that
the command starts and stops; progress written per iteration; a checkpoint that restores."""
from __future__ import annotations

import csv
import math

import pytest

from baselines import rllib


def test_two_iterations_on_a_local_ray_sample_the_native_vector_env_and_save_a_checkpoint(tmp_path):
    lines = []
    args = rllib.parse_args(["--env", "Viscotaxis-v0", "--iterations", "2", "--num-envs", "8", "--rollout", "16",
                             "--max-beats", "8", "--out", str(tmp_path)])
    path = rllib.train(args, log=lines.append)
    assert lines[0] == "sampling on ViscotaxisVectorEnv of 8 swimmers (the driver)"
    rows = list(csv.DictReader(open(tmp_path / "progress.csv")))
    assert [int(r["iteration"]) for r in rows] == [1, 2]
    assert [int(r["timesteps"]) for r in rows] == [128, 256]          # 8 swimmers x 16 beats per iteration
    assert int(rows[-1]["episodes"]) >= 2 * 8 * 16 // 8 - 8            # episodes of 8 beats, one warm-up each
    returns = [float(r["return_mean"]) for r in rows]
    assert all(math.isfinite(x) and abs(x) < 2.0 for x in returns)     # 8 beats climb at most ~0.5 in ln eta
    assert lines[-1] == f"checkpoint: {path}" and (path / "rllib_checkpoint.json").exists()
    from ray.rllib.algorithms.algorithm import Algorithm
    import ray
    ray.init(include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        restored = Algorithm.from_checkpoint(str(path))
        assert restored.config.num_envs_per_env_runner == 8
        restored.stop()
    finally:
        ray.shutdown()


@pytest.mark.parametrize("argv, message", [
    (["--env", "Nope-v0"], "invalid choice"),
    (["--env", "Viscotaxis-v0", "--iterations", "0"], "--iterations '0': expected a whole number >= 1"),
    (["--env", "Viscotaxis-v0", "--env-runners", "-1"], "--env-runners '-1': expected a whole number >= 0"),
    (["--env", "Viscotaxis-v0", "--seed", "x"], "--seed 'x': expected a whole number >= 0"),
])
def test_bad_arguments_are_one_line_and_exit_2(argv, message, capsys):
    with pytest.raises(SystemExit) as err:
        rllib.parse_args(argv)
    assert err.value.code == 2
    text = capsys.readouterr().err
    assert message in text and text.count("\n") == 1
