"""The trainer's stop rule (baselines/stopping.py): the rule on synthetic learning curves, its config
errors, and a real run that stops on it: it ends as a run given exactly that budget ends, and a
resume from the stop's checkpoint changes nothing."""
import json
import shutil

import pytest

from baselines.stopping import plateaued, stop_config, window_means

pytest.importorskip("stable_baselines3")

from baselines import train as T  # noqa: E402

from .test_reliability import ENV_ID, TINY, _curve, assert_same_weights  # noqa: E402

RULE = {"window": 0.1, "tolerance": 0.01, "min_rows": 10}


def _curve_of(returns, step=4096):
    return [{"timesteps": step * (k + 1), "mean_return": repr(r)} for k, r in enumerate(returns)]


def test_a_flat_curve_stops_and_a_rising_one_does_not():
    flat = [1.0 + 0.5 * (k % 2) for k in range(100)]          # noisy, but level: means 1.25 and 1.25
    assert plateaued(_curve_of(flat), RULE)
    rising = [1.0 + 0.01 * k for k in range(100)]              # +0.1 per 10 rows on a mean of ~1.85: 5 %
    assert not plateaued(_curve_of(rising), RULE)
    slow = [2.0 + 0.001 * k for k in range(100)]               # +0.01 per 10 rows on ~2.085: 0.5 %
    assert plateaued(_curve_of(slow), RULE)


def test_the_windows_are_fractions_of_the_timesteps_and_need_their_rows():
    curve = _curve_of([0.0] * 80 + [1.0] * 10 + [2.0] * 10)
    assert window_means(curve, 0.1) == (1.0, 2.0, 10, 10)
    assert not plateaued(_curve_of([3.0] * 19), RULE)           # 19 rows: windows of 1 and 2 rows
    assert plateaued(_curve_of([3.0] * 100), RULE)
    assert not plateaued(_curve_of([3.0] * 100), {**RULE, "min_rows": 11})
    assert not plateaued([], RULE) and not plateaued(_curve_of([3.0] * 100), None)


@pytest.mark.parametrize("raw, words", [
    ({"window": 0.9}, "stop.window = 0.9: expected a number from 0.01 to 0.5"),
    ({"tolerance": -1}, "stop.tolerance = -1"),
    ({"min_rows": 2.5}, "stop.min_rows = 2.5: expected a whole number"),
    ({"patience": 3}, "stop.patience: unknown key"),
    ("soon", "stop = 'soon': expected a mapping"),
])
def test_a_bad_stop_section_is_one_line_naming_the_key(raw, words):
    with pytest.raises(SystemExit) as exc:
        stop_config(raw, "ppo.yml [X]")
    assert words in str(exc.value) and "\n" not in str(exc.value)
    assert stop_config(True, "x") == RULE and stop_config(None, "x") is None


def test_a_run_stopped_by_the_rule_is_the_run_with_that_budget(tmp_path):
    """A loose rule (any change within 100 %) stops a tiny run early; its weights, optimizer state
    and curve are those of a run of exactly that many timesteps without the rule, and running the
    command again (a resume from the stop's checkpoint) keeps them."""
    stopped = tmp_path / "stopped"
    cfg = T.load_config(ENV_ID, overrides=TINY + ["n_timesteps=4096", "stop={window: 0.25, tolerance: 1.0, min_rows: 2}"])
    meta = T.train(ENV_ID, 3, cfg, stopped, progress=False, log=lambda *a: None)
    assert meta["stopped_by"] == "plateau"
    at = meta["timesteps"]
    assert 0 < at < 4096 and at % 16 == 0                       # a rollout boundary (16 timesteps each)
    rows = T.read_curve(stopped / "progress.csv")
    assert int(rows[-1]["timesteps"]) == at and plateaued(rows, cfg["stop"])
    assert not plateaued(rows[:-1], cfg["stop"])                # it stopped at the first row the rule held

    fixed = tmp_path / "fixed"
    T.train(ENV_ID, 3, T.load_config(ENV_ID, overrides=TINY + [f"n_timesteps={at}"]), fixed, progress=False,
            log=lambda *a: None)
    assert_same_weights(stopped / "model.zip", fixed / "model.zip")
    assert _curve(stopped) == _curve(fixed)

    resumed = tmp_path / "resumed"
    shutil.copytree(stopped, resumed)
    for name in ("model.zip", "model.json"):
        (resumed / name).unlink()
    again = T.train(ENV_ID, 3, cfg, resumed, progress=False, log=lambda *a: None)
    assert again["stopped_by"] == "plateau" and again["timesteps"] == at
    assert_same_weights(resumed / "model.zip", fixed / "model.zip")
    assert json.loads((stopped / "model.json").read_text())["config"]["stop"] == {"window": 0.25, "tolerance": 1.0,
                                                                                  "min_rows": 2}
