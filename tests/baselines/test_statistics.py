"""baselines/statistics.py: normalised scores from a comparison table, rliable's estimates on them,
and the check of aggregate.csv that compare --shipped runs."""
import csv

import numpy as np
import pytest

rliable = pytest.importorskip("rliable")

from rliable import metrics  # noqa: E402
from scipy import stats  # noqa: E402

from baselines import statistics as S  # noqa: E402
from baselines.compare import TABLE_FIELDS, write_csv  # noqa: E402


def _table(returns: dict) -> list[dict]:
    """Comparison rows of two tasks, passive 1 and ceiling 3 (task A) and 0 and 2 (task B)."""
    rows = []
    for task, (passive, ceiling) in {"A": (1.0, 3.0), "B": (0.0, 2.0)}.items():
        rows.append({"env_id": task, "policy": "passive", "return_mean": repr(passive), "ceiling": repr(ceiling)})
        for policy, value in returns[task].items():
            rows.append({"env_id": task, "policy": policy, "return_mean": repr(value), "ceiling": repr(ceiling)})
    return rows


RETURNS = {"A": {"heuristic": 2.6, "ppo seed0": 2.0, "ppo seed1": 2.5, "ppo seed2": 3.0, "ppo_lstm seed0": 1.0},
           "B": {"klinotaxis": 1.0, "oracle": 2.0, "ppo seed0": 0.5, "ppo seed1": 1.5, "ppo seed2": 2.0}}


def test_scores_are_normalised_by_the_passive_return_and_the_ceiling():
    tasks, complete, scores = S.score_matrices(_table(RETURNS))
    assert tasks == ["A", "B"]
    np.testing.assert_allclose(complete["ppo"], [[0.5, 0.25], [0.75, 0.75], [1.0, 1.0]])
    np.testing.assert_allclose(complete[S.RULE], [[0.8, 0.5]])       # the oracle is not a rule
    assert "ppo_lstm" not in complete and scores["ppo_lstm"]["A"].tolist() == [0.0]


def test_the_probability_of_improvement_is_rliables():
    rng = np.random.default_rng(3)
    for shape_x, shape_y in (((3, 5), (3, 5)), ((5, 4), (2, 4)), ((1, 3), (3, 3))):
        x = rng.integers(0, 4, shape_x) / 4.0             # ties included
        y = rng.integers(0, 4, shape_y) / 4.0
        assert S.probability_of_improvement(x, y) == pytest.approx(metrics.probability_of_improvement(x, y), abs=1e-12)
    same = rng.random((3, 2))
    assert S.probability_of_improvement(same, same) == 0.5


def test_estimates_match_their_definitions_and_repeat_bit_for_bit():
    rows = S.estimates(_table(RETURNS), reps=500)
    again = S.estimates(_table(RETURNS), reps=500)
    assert rows == again
    by = {(r["kind"], r["algorithm"], r.get("versus"), r.get("tau")): r for r in rows}
    ppo = np.array([0.5, 0.25, 0.75, 0.75, 1.0, 1.0])
    assert by[("iqm", "ppo", None, None)]["value"] == pytest.approx(stats.trim_mean(ppo, 0.25))
    assert by[("mean", "ppo", None, None)]["value"] == pytest.approx(ppo.mean())
    assert by[("optimality_gap", "ppo", None, None)]["value"] == pytest.approx(np.mean(1 - np.minimum(ppo, 1)))
    assert by[("profile", "ppo", None, 0.7)]["value"] == pytest.approx(4 / 6)
    for r in rows:
        if "lo" in r:
            assert r["lo"] - 1e-12 <= r["value"] <= r["hi"] + 1e-12
    # task A: ppo runs 0.5, 0.75, 1.0 against the rule's 0.8 -> 1/3; task B: 0.25, 0.75, 1.0 against 0.5 -> 2/3
    assert by[("improvement", "ppo", S.RULE, None)]["value"] == pytest.approx(0.5)
    assert by[("score", "ppo_lstm", None, None)]["value"] == 0.0


def test_the_check_passes_rounding_and_names_a_moved_estimate(tmp_path):
    rows = S.estimates(_table(RETURNS), reps=300)
    ref = tmp_path / "aggregate.csv"
    S.write(rows, ref)
    assert S.check(ref, rows) == (True, [])
    nudged = [{**r, "value": r["value"] + 1e-9} for r in rows]
    assert S.check(ref, nudged)[0]
    moved = S.estimates(_table({**RETURNS, "B": {**RETURNS["B"], "ppo seed1": 1.4}}), reps=300)
    ok, lines = S.check(ref, moved)
    assert not ok and any(line.startswith("iqm ppo value") for line in lines)
    ok, lines = S.check(ref, [r for r in rows if r["kind"] != "median"])
    assert not ok and sum("missing row" in line for line in lines) == 2


def test_the_shipped_aggregate_is_the_shipped_tables(tmp_path):
    """results/aggregate.csv holds the estimates of results/comparison.csv (as compare --shipped writes them)."""
    with open(S.__file__.replace("statistics.py", "results/comparison.csv"), newline="") as fh:
        table = list(csv.DictReader(fh))
    ok, lines = S.check(S.Path(S.__file__).parent / "results" / "aggregate.csv", S.estimates(table))
    assert ok, lines[:10]


def test_the_bootstrap_leaves_numpys_global_generator_as_it_was():
    np.random.seed(5)
    expected = np.random.random(3)
    np.random.seed(5)
    S.estimates(_table(RETURNS), reps=50)
    assert np.array_equal(np.random.random(3), expected)
