"""The constant-beat baseline: it never steers, its sweep chooses the largest mean on the training
side, and the shipped sweep is what the code computes."""
import math

import numpy as np
import pytest

from baselines import constant
from baselines.compare import ENVS
from baselines.reference import REL_PHYSICS


def test_the_constant_beat_acts_the_same_whatever_it_senses():
    p = constant.ConstantBeat(-0.4)
    p.reset(5)
    obs = np.random.default_rng(0).normal(size=(5, 3)).astype(np.float32)
    a = p.act_batch(obs)
    assert a.shape == (5, 1) and np.all(a == np.float32(-0.4))
    with pytest.raises(ValueError, match=r"action = 1.5: expected a number in \[-1, 1\]"):
        constant.ConstantBeat(1.5)


def test_the_shipped_sweep_covers_every_task_and_chooses_its_largest_mean():
    rows = constant.read()
    for env_id in ENVS:
        mine = [r for r in rows if r["env_id"] == env_id]
        assert sorted(r["action"] for r in mine) == sorted(constant.SWEEP_ACTIONS)
        chosen = [r for r in mine if r["chosen"]]
        assert len(chosen) == 1 and chosen[0]["return_mean"] == max(r["return_mean"] for r in mine)
        assert constant.for_env(env_id).action == chosen[0]["action"]


@pytest.mark.slow
def test_a_point_of_the_shipped_sweep_is_what_the_code_computes():
    """The chosen point of Viscotaxis-v0 recomputed (32 episodes of 200 beats from the sweep's seed):
    the same mean return as the shipped file, within the hand-made rows' tolerance across machines
    (baselines.reference.REL_PHYSICS)."""
    chosen = constant.for_env("Viscotaxis-v0").action
    row = constant.sweep("Viscotaxis-v0", actions=(chosen,))[0]
    shipped = next(r for r in constant.read() if r["env_id"] == "Viscotaxis-v0" and r["action"] == chosen)
    assert math.isclose(row["return_mean"], shipped["return_mean"], rel_tol=REL_PHYSICS)


def test_a_missing_or_damaged_sweep_file_is_one_line(tmp_path):
    bad = tmp_path / "constant.csv"
    bad.write_text("env_id,action\nViscotaxis-v0,abc\n")
    with pytest.raises(ValueError, match="python -m baselines.constant") as err:
        constant.for_env("Viscotaxis-v0", bad)
    assert "\n" not in str(err.value)
    with pytest.raises(ValueError, match="cannot read the constant-beat sweep"):
        constant.read(tmp_path / "missing.csv")
