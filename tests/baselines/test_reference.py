"""The cross-machine check of a comparison table (baselines.reference) on tables made here: rounding
passes and is listed, a branched episode is marked, a regression fails."""
import csv

from baselines.compare import TABLE_FIELDS
from baselines.reference import MAX_BRANCHED, REL_PHYSICS, REL_TORCH, check_table

EPISODES = 20


def _write(folder, returns: dict, mean_shift=0.0):
    """comparison.csv and episodes.csv of one env, one row per policy of ``returns`` (policy -> list)."""
    folder.mkdir(parents=True, exist_ok=True)
    rows, eps = [], []
    for policy, values in returns.items():
        mean = sum(values) / len(values) + mean_shift
        row = {f: "0" for f in TABLE_FIELDS}
        row.update(env_id="E-v0", policy=policy, episodes=str(len(values)), return_mean=repr(mean),
                   return_lo=repr(mean - 0.1), return_hi=repr(mean + 0.1), climb_mean=repr(0.05))
        rows.append(row)
        eps += [{"env_id": "E-v0", "policy": policy, "episode": i, "return": repr(v)} for i, v in enumerate(values)]
    for name, data, fields in (("comparison.csv", rows, TABLE_FIELDS), ("episodes.csv", eps, ("env_id", "policy", "episode", "return"))):
        with open(folder / name, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=fields)
            w.writeheader()
            w.writerows(data)
    return folder / "comparison.csv"


def _returns():
    return {"passive": [1.0 + 0.01 * i for i in range(EPISODES)], "ppo seed0": [2.0 + 0.01 * i for i in range(EPISODES)]}


def test_the_same_table_is_bit_for_bit(tmp_path):
    ref = _write(tmp_path / "ref", _returns())
    result = check_table(ref, _write(tmp_path / "new", _returns()), TABLE_FIELDS)
    assert result.ok and result.exact and result.message(ref, 2).startswith("every number")


def test_rounding_within_the_tolerance_passes_and_is_listed(tmp_path):
    ref = _write(tmp_path / "ref", _returns())
    r = _returns()
    r["passive"] = [v * (1 + 0.3 * REL_PHYSICS) for v in r["passive"]]
    r["ppo seed0"] = [v * (1 + 0.3 * REL_TORCH) for v in r["ppo seed0"]]
    result = check_table(ref, _write(tmp_path / "new", r), TABLE_FIELDS)
    assert result.ok and not result.exact and not result.branched
    text = result.message(ref, 2)
    assert "('E-v0', 'passive') return_mean" in text and "('E-v0', 'ppo seed0') return_mean" in text


def test_a_torch_tolerance_is_too_wide_for_the_physics_rows(tmp_path):
    ref = _write(tmp_path / "ref", _returns())
    r = _returns()
    r["passive"] = [v * (1 + 0.3 * REL_TORCH) for v in r["passive"]]   # every episode off: all branched
    result = check_table(ref, _write(tmp_path / "new", r), TABLE_FIELDS)
    assert not result.ok and "episodes branched" in result.message(ref, 2)


def test_a_few_branched_episodes_are_marked_not_failed(tmp_path):
    ref = _write(tmp_path / "ref", _returns())
    r = _returns()
    r["ppo seed0"][3] += 0.5
    r["ppo seed0"][7] -= 0.4                      # the mean moves by 0.005, inside the interval of +-0.1
    result = check_table(ref, _write(tmp_path / "new", r), TABLE_FIELDS)
    assert result.ok and result.branched == {("E-v0", "ppo seed0"): 2}
    assert "BRANCHED in 2 of 20 episodes (3: 2.03 -> 2.53, 7: 2.07 -> 1.67)" in result.message(ref, 2)


def test_a_planted_regression_fails(tmp_path):
    ref = _write(tmp_path / "ref", _returns())
    r = _returns()
    r["passive"] = [v + 0.001 for v in r["passive"]]                   # every episode 0.1 % better
    result = check_table(ref, _write(tmp_path / "new", r), TABLE_FIELDS)
    assert not result.ok
    r = _returns()
    for i in range(int(MAX_BRANCHED * EPISODES) + 1):                  # too many branches
        r["ppo seed0"][i] += 0.01 * (-1) ** i
    assert not check_table(ref, _write(tmp_path / "new2", r), TABLE_FIELDS).ok
    r = _returns()
    r["ppo seed0"][0] += 3.0                                            # one branch, mean out of the interval
    result = check_table(ref, _write(tmp_path / "new3", r), TABLE_FIELDS)
    assert not result.ok and "left the reference's 95 % interval" in result.message(ref, 2)


def test_a_missing_row_fails(tmp_path):
    ref = _write(tmp_path / "ref", _returns())
    result = check_table(ref, _write(tmp_path / "new", {"passive": _returns()["passive"]}), TABLE_FIELDS)
    assert not result.ok and "missing" in result.message(ref, 2)
