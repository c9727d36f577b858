"""viscogym bench tolerance --quick: one row per point, the achieved error below the tolerance
asked, against the reference run (an independent check of the pilot)."""
import json

from viscogym.cli import main


def test_bench_tolerance_quick_meets_its_tolerance(capsys):
    assert main(["bench", "tolerance", "--quick", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert [r["point"] for r in rows] == ["Sp^4 = 100", "Sp^4 = 1e4"]
    for r in rows:
        assert r["tolerance"] == 0.01 and r["steps"] % 32 == 0
        assert 0 < r["error"] <= r["tolerance"] and r["beats_per_s"] > 0
