"""The physics benchmark's pieces (the full `viscogym bench` takes minutes; these parts run in seconds)."""
import pytest

from viscogym.bench import physics as bench
from viscogym.simulation.chain import IMPLICIT_DEFAULT_STEPS


def test_headline_picks_the_fastest_implicit_within_the_budget_against_converged_verlet():
    rows = [
        {"N": 30, "integrator": "implicit", "steps_per_beat": 64, "omega1_err": 0.020, "beats_per_s": 1600.0},
        {"N": 30, "integrator": "implicit", "steps_per_beat": 96, "omega1_err": 0.009, "beats_per_s": 1300.0},
        {"N": 30, "integrator": "implicit", "steps_per_beat": 128, "omega1_err": 0.005, "beats_per_s": 1000.0},
        {"N": 30, "integrator": "verlet", "steps_per_beat": 141376, "omega1_err": 0.004, "beats_per_s": 10.0},
        {"N": 30, "integrator": "verlet", "steps_per_beat": 282752, "omega1_err": 0.004, "beats_per_s": 5.0},
    ]
    (head,) = bench.headline(rows, ns=(30,))
    # 64 steps misses the 1 % budget; 96 is the fastest within it; verlet at its stability minimum
    assert (head["implicit_steps"], head["verlet_steps"]) == (96, 141376)
    assert head["ratio"] == pytest.approx(130.0)


def test_profile_reports_every_piece_and_a_consistent_beat():
    prof = bench.profile(10)
    assert set(prof["us_per_call"]) == {"forces", "assembly", "assembly+factor", "triangular solves"}
    assert all(v > 0 for v in prof["us_per_call"].values())
    assert 1.0 <= prof["newton_per_step"] <= 20.0          # at least one iteration, at most the cap
    assert prof["beats_per_s"] == pytest.approx(1e6 / prof["us_per_beat_measured"])


def test_field_costs_compare_every_kind_and_the_grid_holding_the_linear_field_takes_its_path():
    """The grid that holds the linear field moves the swimmer as the linear field does (so the
    cost difference the bench prints is the interpolation's alone): the same Newton work per step."""
    rows = {r["field"]: r for r in bench.field_costs(10, rounds=1, beats=3)}
    assert set(rows) == set(bench.FIELD_SCENES)
    assert rows["linear"]["cost_vs_linear"] == 0.0
    assert all(r["beats_per_s"] > 0 for r in rows.values())
    assert rows["grid holding the linear field"]["newton_per_step"] == pytest.approx(rows["linear"]["newton_per_step"],
                                                                                     rel=1e-3)


def test_kernel_pair_times_every_configuration_and_counts_bdf3s_newton_work():
    """One row of the kernel comparison: every rate positive, each ratio against today's kernel,
    and BDF3's Newton iterations per step at least two (its stopping test needs two increments)."""
    row = bench._kernel_pair(10, 2, rounds=1)
    assert all(row[k] > 0 for k in ("old", "new", "bdf3", "bdf3_fewest"))
    assert row["bdf3_ratio"] == pytest.approx(row["bdf3"] / row["old"])
    assert 2.0 <= row["bdf3_newton_per_step"] <= 20.0
    assert row["bdf3_us_per_bead_iteration"] == pytest.approx(
        row["bdf3_us_per_bead_beat"] / (row["bdf3_newton_per_step"] * IMPLICIT_DEFAULT_STEPS[3]))


def test_thread_scaling_times_one_and_more_threads_of_each_kernel():
    import numba

    threads = min(2, numba.config.NUMBA_NUM_THREADS)
    out = bench.thread_scaling(10, 16, threads, rounds=1)
    assert set(out) == {"old_vs_1_thread", "new_vs_1_thread", "bdf3_vs_1_thread"}
    assert all(0.2 < v < 2.0 * threads for v in out.values())
    assert numba.get_num_threads() == 1            # left as the bench's other figures expect


def test_bead_exponent_fits_the_power_of_n():
    """A cost per bead-beat of (N / 30)^0.5, i.e. a cost per swimmer ~ N^1.5, gives p = 1.5; a flat
    cost per bead and iteration gives p = 1."""
    in_n = {n: {"per_bead_beat": (n / 30) ** 0.5, "per_bead_iteration": 1.0} for n in (10, 30, 200)}
    p = bench.bead_exponent(in_n)
    assert p["per_beat"] == pytest.approx(1.5) and p["per_iteration"] == pytest.approx(1.0)
    assert p["N"] == (10, 200)


def test_bead_scaling_is_relative_to_thirty_beads():
    out = bench.bead_scaling((10, 30), batch=2, rounds=1)
    assert out[30] == {"per_bead_beat": 1.0, "per_bead_iteration": 1.0}
    assert 0.2 < out[10]["per_bead_beat"] < 5.0 and 0.2 < out[10]["per_bead_iteration"] < 5.0
