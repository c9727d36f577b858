"""Failures are reported, never returned as NaN: the status of each swimmer, SimulationDiverged with
the beat and the reason, the SubdividedStepWarning of the implicit fallback, and exit status 2 with
one line on stderr from ``viscogym measure``. Every failure here is made to happen deterministically
(a corrupted state, a step past the stability bound, a chain whose energy minimum is torn, a Newton
first guess that cannot work), not found by chance."""
from __future__ import annotations

import math
import sys
import warnings

import numpy as np
import pytest

from viscogym.cli import main
from viscogym.physics.sampling import (BOND_STRAIN, NEWTON_FAILED, NON_FINITE, OK, POSITION_RANGE, STRAIN_LIMIT,
                                       VISCOSITY_RANGE)
from viscogym.simulation.errors import STATUS_REASONS, status_reason
from viscogym.simulation.chain import verlet_dt_bound
from viscogym.simulation.scene import load_scene
from viscogym.simulation.swimmers import SimulationDiverged, SubdividedStepWarning, Swimmers

TORN = {"flagellum.beads": 5, "flagellum.stiffness": 1.0, "flagellum.amplitude": 40.0, "run.beats": 3,
        "run.transient": 1}
"""A chain that tears whatever the step: N = 5 with soft bonds (kappa / L = k b^2) and b Ac = 10 rad
per bond. The bending term kb3 |R_{i+1} - Rot R_i|^2 weighs kb3 b^2 = 4 kappa against the bonds'
k b^2 = kappa, and for a rotation by a large angle it is smallest at R -> 0: the bonds collapse by
more than 25 % within the first sample (1/32 beat; the same strain, 0.71 .. 0.72, at 1x, 4x and 16x
the verlet default step)."""


def _scene(**over):
    base = {"flagellum.beads": 12, "integrator.kind": "implicit", "run.beats": 4, "run.transient": 1}
    return load_scene("paper-symmetric", {**base, **over})


def test_status_reasons():
    assert (OK, NON_FINITE, BOND_STRAIN, NEWTON_FAILED, VISCOSITY_RANGE) == (0, 1, 2, 3, 4) and STRAIN_LIMIT == 0.25
    assert "non-finite" in status_reason(NON_FINITE)
    assert "bond strain" in status_reason(BOND_STRAIN) and "25%" in status_reason(BOND_STRAIN)
    assert "Newton" in status_reason(NEWTON_FAILED) and "steps_per_beat" in status_reason(NEWTON_FAILED)
    assert "ln(eta/eta0)" in status_reason(VISCOSITY_RANGE) and "field.alpha" in status_reason(VISCOSITY_RANGE)
    assert "1e+07 L" in status_reason(POSITION_RANGE) and "round-off" in status_reason(POSITION_RANGE)
    assert set(STATUS_REASONS) == {OK, NON_FINITE, BOND_STRAIN, NEWTON_FAILED, VISCOSITY_RANGE, POSITION_RANGE}
    assert status_reason(7) == "status 7"
    err = SimulationDiverged(3.0, "why", [1, 4])
    assert (err.beat, err.reason, err.swimmers) == (3.0, "why", [1, 4])
    assert "beat 3" in str(err) and "why" in str(err)


@pytest.mark.parametrize("kind", ["verlet", "implicit"])
def test_nan_is_reported_not_returned(kind):
    sw = Swimmers(_scene(**{"integrator.kind": kind}), 2)
    sw.advance(1)
    sw.pos[0, 3, 0] = np.nan
    with pytest.raises(SimulationDiverged, match=r"beat 1 .*non-finite") as err, warnings.catch_warnings():
        warnings.simplefilter("error", SubdividedStepWarning)   # refused before any step: no substeps
        sw.advance(1)
    assert err.value.beat == 1 and err.value.swimmers == [0]
    assert sw.status[0] == NON_FINITE
    assert sw.status[1] == OK and np.isfinite(sw.pos[1]).all() and sw.t[1] == pytest.approx(2.0)  # the other ran on
    assert sw.failure_reason(0) == status_reason(sw.status[0])


def test_unstable_step_tears_bonds_and_is_reported():
    """A verlet step forced past its stability bound (bypassing validation) blows up the springs."""
    sw = Swimmers(_scene(**{"integrator.kind": "verlet"}))
    bound_steps = 1.0 / verlet_dt_bound(sw.chain)
    sw.steps_per_beat = 32 * math.ceil(0.4 * bound_steps / 32)
    with pytest.raises(SimulationDiverged, match=r"beat 0 .*(bond strain|non-finite)"):
        sw.advance(2)
    assert not np.isfinite(sw.pos).all() or sw.max_strain[0] > STRAIN_LIMIT


def test_torn_chain_is_reported_with_its_strain():
    sw = Swimmers(load_scene("paper-symmetric", {**TORN, "integrator.kind": "verlet"}))
    with pytest.raises(SimulationDiverged, match=r"beat 0 .*bond strain above the limit \(25% of b\)"):
        sw.advance(1)
    assert sw.status[0] == BOND_STRAIN and sw.max_strain[0] > 0.6
    assert np.isfinite(sw.pos).all()                   # stopped where it failed, not NaN


def test_failed_first_guess_is_subdivided_and_said_so():
    """Newton's first guess 3 r_n - 3 r_{n-1} + r_{n-2} is built from vel_prev alone; NaN there makes
    the next step's Newton iteration fail by construction, so exactly that step is retaken as 2
    backward-Euler substeps (vel_prev is then rebuilt from the finite history). The same run without
    the NaN takes no substeps. (BDF2's guess; BDF3's adds vel_prev2 and vel_prev3. Planted after the
    first beat: the start steps after a reset do not read vel_prev.)"""
    scene = _scene(**{"flagellum.beads": 20, "integrator.order": 2})
    control = Swimmers(scene)
    control.advance(2)
    assert control.substeps[0] == 0
    sw = Swimmers(scene)
    sw.advance(1)
    sw.vel_prev[:] = np.nan
    with pytest.warns(SubdividedStepWarning, match=r"2 backward-Euler substeps .*steps_per_beat"):
        s = sw.advance(1)
    assert sw.substeps[0] == 2 and sw.status[0] == OK
    assert np.isfinite(s.theta).all() and np.isfinite(sw.pos).all() and np.isfinite(sw.vel_prev).all()
    # the same physics: a backward-Euler step instead of BDF2 shifts the beat by O(dt) ~ 2e-3 L
    np.testing.assert_allclose(sw.pos, control.pos, rtol=0, atol=1e-2)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SubdividedStepWarning)
        sw.advance(1)                                   # and the next beat runs without substeps
    with warnings.catch_warnings():
        warnings.simplefilter("error", SubdividedStepWarning)
        sw.vel_prev[:] = np.nan
        sw.advance(1, warn_substeps=False)              # counted, not warned
    assert sw.substeps[0] == 4


# ------------------------------------------------------------------------------------- the CLI
def test_cli_errors_exit_2(capsys):
    assert main(["measure", "paper-symmetric", "--set", "flagellum.beads=2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("viscogym measure: error:") and "flagellum.beads" in err[0]
    assert main(["measure", "paper-symmetric", "--set", "integrator.steps_per_beat=10"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "stability bound" in err[0]
    assert main(["scenes"]) == 0
    assert "paper-symmetric" in capsys.readouterr().out


@pytest.mark.bad_input(
    'a simulation that diverges (NaN, torn chain, Newton failure, a bead beyond |ln eta| = 20 or '
    'beyond |x|, |y| = 1e7 L; the orientation model by the same ranges)',
    'everywhere',
    '`SimulationDiverged` naming the beat and the reason (exit 2); the environments truncate the '
    'episode with `info["reason"]`; never a NaN',
    section='runs',
    also=('tests/simulation/test_divergence.py::test_nan_is_reported_not_returned', 'tests/simulation/test_divergence.py::test_a_chain_beyond_the_position_range_is_stopped_before_any_step', 'tests/physics/test_orientation.py::test_a_swimmer_stops_at_the_first_sample_beyond_the_position_range', 'tests/envs/test_divergence.py::test_divergence_truncates_with_a_reason_and_finite_observations'))
@pytest.mark.filterwarnings("ignore::viscogym.simulation.errors.SubdividedStepWarning")   # implicit: 64 substeps
@pytest.mark.parametrize("integrator, reason", [
    ("verlet", "bond strain above the limit (25% of b)"),
    ("implicit", "the implicit step's Newton iteration did not converge to an unstretched chain"),
])
def test_cli_measure_diverged_exits_2_with_one_line(capsys, integrator, reason):
    """SimulationDiverged -> exit status 2 and one line on stderr naming the beat and the reason.
    The torn chain fails both integrators: verlet samples the strain, implicit refuses every step
    (and substep) whose answer strains a bond by more than 1 %."""
    argv = ["measure", "paper-symmetric", "--set", f"integrator.kind=\"{integrator}\""]
    for key, value in TORN.items():
        argv += ["--set", f"{key}={value}"]
    assert main(argv) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("viscogym measure: error: simulation diverged in beat 0 ")
    assert reason in lines[0]
    assert out == ""


def _show_warnings_as_python_does(message, category, filename, lineno, file=None, line=None):
    """warnings.showwarning of a plain Python process: formatwarning written to sys.stderr."""
    sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


@pytest.mark.parametrize("integrator", [
    "verlet",
    "implicit",   # its failing step took 64 substeps first: the error line alone is printed
])
def test_cli_measure_diverged_prints_one_line_as_a_user_sees_it(capsys, integrator):
    """As in a user's process: warnings displayed on stderr by Python's default filter and display,
    not recorded by pytest."""
    argv = ["measure", "paper-symmetric", "--set", f"integrator.kind=\"{integrator}\""]
    for key, value in TORN.items():
        argv += ["--set", f"{key}={value}"]
    with warnings.catch_warnings():
        warnings.resetwarnings()
        warnings.simplefilter("default")
        warnings.showwarning = _show_warnings_as_python_does
        assert main(argv) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("viscogym measure: error: simulation diverged in beat 0 ")


def test_cli_divergence_message_names_swimmers_as_plain_ints(capsys):
    argv = ["measure", "paper-symmetric"]
    for key, value in TORN.items():
        argv += ["--set", f"{key}={value}"]
    assert main(argv) == 2
    assert "(swimmers [0])" in capsys.readouterr().err


# -- the viscosity range (exponential field) -------------------------------------------------------
def test_viscosity_range_predicate_matches_ln_eta_at_every_bead():
    """viscosity_in_range is |alpha (r . e)| <= LOG_ETA_RUN_LIMIT at every bead, e the gradient's unit
    vector: checked against that formula in numpy for chains straddling both edges of the range."""
    from viscogym.physics.params import EXPONENTIAL, Field, field_params
    from viscogym.physics.sampling import LOG_ETA_RUN_LIMIT, viscosity_in_range

    rng = np.random.default_rng(7)
    for _ in range(200):
        alpha, d = rng.uniform(0.5, 50.0), rng.uniform(-math.pi, math.pi)
        field = Field(EXPONENTIAL, field_params(1, alpha, d, 0.05))
        centre = rng.choice([-1.0, 1.0]) * LOG_ETA_RUN_LIMIT / alpha * rng.uniform(0.9, 1.1)
        pos = centre * np.array([math.cos(d), math.sin(d)]) + rng.normal(0.0, 0.3, (8, 2))
        ln_eta = alpha * (pos @ np.array([math.cos(d), math.sin(d)]))
        assert viscosity_in_range(field, 0, 0.0, pos) == bool(np.all(np.abs(ln_eta) <= LOG_ETA_RUN_LIMIT))


@pytest.mark.parametrize("integrator", ["implicit", "verlet"])
def test_underflowed_viscosity_is_refused_before_any_step(integrator):
    """eta = exp(-700) (about 1e-304, friction gone): the run stops as VISCOSITY_RANGE in beat 0 and
    the chain is left exactly where it was (no step is taken), not thrown or divided by zero."""
    sw = Swimmers(_scene(**{"integrator.kind": integrator, "field.kind": "exponential", "field.alpha": 1.0}))
    d = sw.scene.field.direction
    sw.pos[0] -= 700.0 * np.array([math.cos(d), math.sin(d)])
    before = sw.pos.copy()
    with pytest.raises(SimulationDiverged) as err:
        sw.advance(1)
    assert err.value.beat == 0 and "ln(eta/eta0)" in err.value.reason
    assert sw.status[0] == VISCOSITY_RANGE
    np.testing.assert_array_equal(sw.pos, before)


def test_swimming_out_of_the_range_stops_at_the_crossing():
    """A swimmer started just inside the range, heading down the gradient, stops once a bead's
    |ln eta| (alpha r . e, evaluated here in numpy) exceeds the limit, with finite positions."""
    from viscogym.physics.sampling import LOG_ETA_RUN_LIMIT

    alpha = 2.0
    sc = _scene(**{"field.kind": "exponential", "field.alpha": alpha, "run.beats": 40})
    d = sc.field.direction
    e = np.array([math.cos(d), math.sin(d)])
    start = -(LOG_ETA_RUN_LIMIT - 1.05) / alpha         # ln eta = -18.95 at the centre, -19.95 at the end
    # (nearer the limit than needed: at |ln eta| ~ 19 the chain's path is not converged at any
    # affordable step, so a start farther in may turn around before it crosses)
    sw = Swimmers(sc)
    sw.reset(np.array([d + math.pi]), (start * e)[None, :])   # polarity down the gradient
    with pytest.raises(SimulationDiverged) as err:
        sw.advance(40)
    assert "ln(eta/eta0)" in err.value.reason and sw.status[0] == VISCOSITY_RANGE
    assert np.isfinite(sw.pos).all()
    assert np.abs(alpha * (sw.pos[0] @ e)).max() > LOG_ETA_RUN_LIMIT


def test_position_range_predicate_is_the_box_at_every_bead():
    """run_range_status is POSITION_RANGE exactly when some bead has |x| or |y| above
    POSITION_RUN_LIMIT (checked against that rule in numpy for chains straddling the box's edges),
    and OK inside it in a uniform field."""
    from viscogym.physics.params import POSITION_RUN_LIMIT, UNIFORM, Field, field_params
    from viscogym.physics.sampling import OK, POSITION_RANGE, run_range_status

    field = Field(UNIFORM, field_params(1, 0.0, 0.0, 0.05))
    rng = np.random.default_rng(3)
    for _ in range(200):
        centre = rng.choice([-1.0, 1.0], 2) * POSITION_RUN_LIMIT * rng.uniform(0.999999, 1.000001, 2)
        pos = centre + rng.normal(0.0, 5.0, (8, 2))
        outside = bool(np.any(np.abs(pos) > POSITION_RUN_LIMIT))
        assert run_range_status(field, 0, 0.0, pos) == (POSITION_RANGE if outside else OK)


@pytest.mark.parametrize("integrator", ["implicit", "verlet"])
def test_a_chain_beyond_the_position_range_is_stopped_before_any_step(integrator):
    """A chain moved beyond |x| = POSITION_RUN_LIMIT stops with POSITION_RANGE in beat 0, unmoved,
    and the reason names the limit."""
    from viscogym.physics.params import POSITION_RUN_LIMIT
    from viscogym.physics.sampling import POSITION_RANGE

    sw = Swimmers(_scene(**{"integrator.kind": integrator}))
    sw.pos[0, :, 0] += 1.5 * POSITION_RUN_LIMIT
    before = sw.pos.copy()
    with pytest.raises(SimulationDiverged) as err:
        sw.advance(1)
    assert err.value.beat == 0 and f"{POSITION_RUN_LIMIT:g} L" in err.value.reason
    assert sw.status[0] == POSITION_RANGE
    np.testing.assert_array_equal(sw.pos, before)
