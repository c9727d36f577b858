"""baselines.noise_sweep: rows written as they come, a rerun keeps them, bad input is one line."""
from __future__ import annotations

import csv
import math

from baselines import noise_sweep


def test_pe_sets_the_rotational_diffusion():
    assert noise_sweep.rotational_diffusion(2.0) == noise_sweep.OMEGA1_ALPHA / 2.0
    assert noise_sweep.rotational_diffusion(math.inf) == 0.0


def test_a_rerun_keeps_the_rows_already_written_and_draws_them(tmp_path, capsys):
    row = {"pe": math.inf, "rotational_diffusion": 0.0}
    row.update({f"{p}_{k}": 1.0 + i for i, p in enumerate(noise_sweep.POLICIES) for k in ("mean", "ci95")})
    with open(tmp_path / "noise-sweep.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=noise_sweep.COLUMNS)
        writer.writeheader()
        writer.writerow(row)
    assert noise_sweep.main(["--pe", "inf", "--out", str(tmp_path)]) == 0
    lines = (tmp_path / "noise-sweep.csv").read_text().splitlines()
    assert len(lines) == 2                                  # nothing recomputed, nothing appended
    assert (tmp_path / "noise-sweep.png").stat().st_size > 1000


def test_bad_pe_is_one_line(capsys):
    assert noise_sweep.main(["--pe", "-1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--pe" in err[0]
