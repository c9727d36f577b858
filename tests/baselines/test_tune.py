"""baselines.tune: a seeded, resumable optuna search whose trials are runs of baselines.train."""
from __future__ import annotations

import csv

import pytest

pytest.importorskip("optuna")
pytest.importorskip("stable_baselines3")

from baselines import tune  # noqa: E402

ENV_ID = "Viscotaxis-v0"
TINY = ["n_envs=8", "n_epochs=1", "checkpoint_every=512", "env_kwargs={model: spp, max_beats: 20}"]


def _trials(study_dir):
    with open(study_dir / "trials.csv", newline="") as fh:
        return [{k: v for k, v in row.items() if k != "number"} for row in csv.DictReader(fh)]


def test_a_search_repeats_and_an_interrupted_one_resumes_to_the_same_trials(tmp_path, monkeypatch):
    """Two trials from seed 3, once straight and once cut after the first trial's training (Ctrl-C):
    the rerun trains the cut trial again from its run directory and then draws what the straight
    search drew; the best section is the best trial's, a section baselines.train reads."""
    from baselines import train as T

    straight = tune.search(ENV_ID, 2, 1024, TINY, tmp_path / "a", seed=3, log=lambda *a: None)
    assert len(_trials(tmp_path / "a")) == 2

    calls = {"n": 0}
    real_score = tune.score

    def interrupted_once(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 1:
            raise KeyboardInterrupt
        return real_score(*args, **kwargs)

    monkeypatch.setattr(tune, "score", interrupted_once)
    with pytest.raises(KeyboardInterrupt):
        tune.search(ENV_ID, 2, 1024, TINY, tmp_path / "b", seed=3, log=lambda *a: None)
    tune.search(ENV_ID, 2, 1024, TINY, tmp_path / "b", seed=3, log=lambda *a: None)
    assert _trials(tmp_path / "b") == _trials(tmp_path / "a")
    best = max(_trials(tmp_path / "a"), key=lambda r: float(r["value"]))
    assert float(best["value"]) == pytest.approx(straight.best_value, abs=0.0)
    section = (tmp_path / "a" / "best.yml").read_text()
    assert section.startswith("# the best of 2 trials") and f"frame_stack: {best['frame_stack']}" in section
    T.validate_config(T.safe_yaml(section, "best.yml"), "best.yml")


@pytest.mark.parametrize("argv, words", [
    (["--env", ENV_ID, "--trials", "0"], "--trials 0: expected a whole number from 1 to 1000"),
    (["--env", ENV_ID, "--timesteps", "10"], "--timesteps 10: expected a whole number from 64"),
    (["--env", "Nope-v0"], "invalid choice: 'Nope-v0'"),
])
def test_bad_arguments_are_one_line(argv, words, capsys):
    with pytest.raises(SystemExit) as err:
        tune.main(argv)
    out = capsys.readouterr().err
    assert err.value.code == 2 and out.count("\n") == 1 and words in out
