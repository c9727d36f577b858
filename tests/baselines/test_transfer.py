"""baselines.transfer: agents trained on each model, each evaluated on both models, rows written
as they come (a short run: 4096 training beats per agent, 3 evaluation episodes of 5 beats)."""
import csv

import pytest

import baselines.transfer as transfer


@pytest.mark.slow
def test_transfer_trains_on_both_models_and_evaluates_each_on_both(tmp_path, monkeypatch):
    monkeypatch.setattr(transfer, "RUNS_DIR", tmp_path / "runs")
    monkeypatch.setattr(transfer, "rollout", _short(transfer.rollout))
    rows = transfer.run("Viscotaxis-v0", [0], episodes=3, out=tmp_path, progress=False, retrain_chain=True,
                        timesteps=4096)
    assert [(r["trained_on"], r["evaluated_on"]) for r in rows] == [
        ("spp", "spp"), ("spp", "bead-chain"), ("bead-chain", "spp"), ("bead-chain", "bead-chain")]
    for r in rows:
        assert r["train_beats"] == 4096 and r["episodes"] == 3
        assert -1.0 < r["mean"] < 1.0                     # 5 beats climb at most 5 x 0.4 x 0.16 in ln eta
    with open(tmp_path / "transfer-Viscotaxis-v0.csv") as f:
        assert len(list(csv.DictReader(f))) == 4
    trained = {p.name for p in (tmp_path / "runs" / "transfer" / "Viscotaxis-v0").iterdir()}
    assert trained == {"spp_seed0_4096", "bead-chain_seed0_4096"}
    assert "| spp | bead-chain |" in transfer.table(rows)


def _short(rollout):
    def run(*args, **kwargs):
        return rollout(*args, beats=5, **kwargs)
    return run
