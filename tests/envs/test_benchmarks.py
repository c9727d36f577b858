"""The passive benchmark through ViscotaxisPaper-v0 (`viscogym passive`) and the env benchmark."""
import csv
import math

import pytest

from viscogym.analysis.theory import PAPER_OMEGA1_TAU
from viscogym.cli import main
from viscogym.envs.passive import TOLERANCE, run_passive

SMALL = ["--angles", "4", "--alphas", "0.4", "--beats", "5"]


def test_passive_benchmark_reproduces_the_paper():
    result = run_passive(angles=4, alphas=(0.4,), beats=8)
    assert result["beads"] == 50
    assert abs(result["omega1"] / PAPER_OMEGA1_TAU - 1) < 0.03, result["omega1"]
    assert all(r["omega"] * math.cos(r["theta_mid"]) > 0 for r in result["rows"])   # positive viscotaxis
    assert result["passed"] and result["rel_error"] == pytest.approx(result["omega1"] / PAPER_OMEGA1_TAU - 1)


def test_passive_cli_exit_status_0_within_3_percent(tmp_path, capsys):
    """N = 50 (the scene), 4 angles, 5 beats: Omega1 within 3 % of the paper (+1.6 %), status 0;
    the table, the plot and the CSV are those of run_passive with the same settings."""
    assert TOLERANCE == 0.03
    assert main(["passive", *SMALL, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Omega1 tau" in out and "within 3%" in out and "OUTSIDE" not in out
    assert (tmp_path / "passive-omega.png").stat().st_size > 10_000
    with open(tmp_path / "passive.csv") as fh:
        rows = list(csv.DictReader(fh))
    result = run_passive(angles=4, alphas=(0.4,), beats=5)
    assert result["passed"] and abs(result["rel_error"]) < 0.02
    assert len(rows) == 4
    for row, want in zip(rows, result["rows"]):
        assert float(row["omega"]) == pytest.approx(want["omega"], rel=1e-12)
        assert float(row["theta0"]) == pytest.approx(want["theta0"], rel=1e-12)
    assert f"{result['omega1']:.5f}" in out


def test_passive_cli_exit_status_1_outside_3_percent(tmp_path, capsys):
    """N = 12 beads is far from converged: Omega1 about 15 % above the paper, status 1."""
    assert main(["passive", *SMALL, "--beads", "12", "--out", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "OUTSIDE 3%" in out
    result = run_passive(angles=4, alphas=(0.4,), beats=5, beads=12)
    assert not result["passed"] and result["rel_error"] > 0.1
    assert (tmp_path / "passive.csv").exists()


def test_passive_cli_bad_input_exits_with_status_2(tmp_path, capsys):
    """viscogym.cli: bad input (scenes, options) prints one line to stderr and exits with status 2."""
    assert main(["passive", *SMALL, "--beads", "1", "--out", str(tmp_path)]) == 2       # invalid scene
    assert "error" in capsys.readouterr().err
    assert main(["passive", "--angles", "4", "--alphas", "0.4", "--beats", "2", "--out", str(tmp_path)]) == 2
    assert "beats" in capsys.readouterr().err                                           # too few to fit


def test_env_bench_smoke(capsys):
    assert main(["bench", "env", "--episodes", "64", "--beats", "2", "--beads", "8"]) == 0
    out = capsys.readouterr().out
    for label in ("single env", "SyncVectorEnv x16", "native vector x16", "native vector x64", "overhead"):
        assert label in out
