"""``viscogym measure`` and viscogym.analysis.measure: the keys, when a value is undefined, the
direction of a general gradient, and the command line."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from viscogym.analysis.measure import KEYS, gradient_cosine, measure, measure_angles
from viscogym.cli import main
from viscogym.simulation.scene import load_scene


def _scene(**over):
    base = {"flagellum.beads": 20, "integrator.kind": "implicit", "run.beats": 6, "run.transient": 2}
    return load_scene("paper-symmetric", {**base, **over})


def test_gradient_cosine():
    """cos(theta - phi + pi/2): the angle from the perpendicular of the gradient (conventions.md)."""
    theta = np.array([0.0, 0.4, 2.0, -1.0])
    np.testing.assert_allclose(gradient_cosine(theta), np.cos(theta), atol=1e-15)
    np.testing.assert_allclose(gradient_cosine(theta, 0.3), np.cos(theta - 0.3 + math.pi / 2), atol=1e-15)
    assert gradient_cosine(0.0, 0.0) == pytest.approx(0.0, abs=1e-15)        # swimming along the gradient


def test_measure_keys_and_undefined_values():
    row = measure(_scene(**{"field.kind": "uniform", "field.alpha": 0.0}))
    assert tuple(row) == KEYS == ("omega_tau", "omega1_tau", "speed", "amplitude", "beats", "wall_s")
    assert row["omega1_tau"] is None                   # no gradient: Omega1 undefined
    assert row["beats"] == 6 and row["wall_s"] > 0 and row["speed"] > 0.1 and 0.1 < row["amplitude"] < 0.25
    short = measure(_scene(**{"run.beats": 3, "run.transient": 2}))   # one beat left to fit: undefined
    assert short["omega_tau"] is None and short["omega1_tau"] is None and short["speed"] is None
    assert short["amplitude"] is not None
    series = measure(_scene(**{"run.beats": 4}), series=True)
    assert len(series["theta_beats"]) == 4 and np.shape(series["com_beats"]) == (4, 2)
    assert series["theta_mid"] == pytest.approx(np.mean(series["theta_beats"][2:]), abs=1e-12)


def test_rotated_problem_measures_the_same():
    """Turning the gradient by delta and the start by delta is the same problem in rotated
    coordinates: the same Omega, Omega1 and speed, so Omega1 uses cos(theta - phi + pi/2) and the
    kernels use the gradient direction consistently. verlet (no iteration) is rotation invariant to
    round-off (3e-13 seen); the implicit integrator only to its Newton tolerance, whose max-norm over
    x and y components is not rotation invariant (1e-4 in Omega at 128 steps per beat, 4e-10 at 1024)."""
    theta0 = 0.3
    for kind, rel, over in (("verlet", 1e-9, {"flagellum.beads": 8, "run.beats": 4}), ("implicit", 1e-3, {})):
        base = measure_angles(_scene(**{"integrator.kind": kind, **over}), [theta0])[0]
        for delta in (1.0, -2.5):
            turned = _scene(**{"integrator.kind": kind, "field.direction": math.pi / 2 + delta, **over})
            row = measure_angles(turned, [theta0 + delta])[0]
            assert row["omega_tau"] == pytest.approx(base["omega_tau"], rel=rel)
            assert row["omega1_tau"] == pytest.approx(base["omega1_tau"], rel=rel)
            assert row["speed"] == pytest.approx(base["speed"], rel=rel)


def test_measure_angles_batches_starts_and_centres():
    """One batch of two starts (angle and centre each) gives each swimmer's own run, bit for bit."""
    scene = _scene(**{"field.kind": "linear", "field.alpha": 0.4})
    rows = measure_angles(scene, [0.0, math.pi], xy=[[0.0, 0.0], [3.0, -1.0]], series=True)
    for row, theta, xy in zip(rows, (0.0, math.pi), ([0.0, 0.0], [3.0, -1.0])):
        alone = measure_angles(scene, [theta], xy=[xy], series=True)[0]
        for key in ("omega_tau", "omega1_tau", "speed", "amplitude", "theta_beats", "com_beats"):
            assert row[key] == alone[key]
    assert rows[1]["com_beats"][0][0] > 2.5
    assert rows[0]["omega_tau"] > 0 > rows[1]["omega_tau"]          # towards +y from either side


def test_cli_measure_json(capsys):
    code = main(["measure", "paper-symmetric", "--set", "run.beats=4", "--set", "flagellum.beads=20", "--json"])
    assert code == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    data = json.loads(out[0])
    assert set(KEYS) == {"omega_tau", "omega1_tau", "speed", "amplitude", "beats", "wall_s"}
    assert set(data) == set(KEYS) | {"omega_tau_err", "omega1_tau_err", "speed_err"}
    assert data["beats"] == 4 and data["omega1_tau"] > 0 and data["wall_s"] > 0
    assert 0 < data["omega1_tau_err"] < 0.1 * data["omega1_tau"]


def test_cli_measure_table(capsys):
    code = main(["measure", "paper-symmetric", "--set", "run.beats=4", "--set", "flagellum.beads=20",
                 "--set", "field.kind=\"uniform\""])
    assert code == 0
    out = capsys.readouterr().out
    assert "N = 20" in out and "field uniform" in out and "integrator verlet" in out
    assert any(line.split()[:3] == ["Omega1", "tau", "-"] for line in out.splitlines())   # undefined: "-"


@pytest.mark.bad_input(
    'a grid field measured with a `field.alpha` it does not use',
    '`viscogym measure`',
    'no Omega1 (it has no gradient direction), as for a uniform field; Omega and speed as always',
    section='runs')
def test_a_grid_field_has_no_omega1_whatever_its_alpha():
    """Omega1 = Omega / (alpha cos theta_mid) needs the field's alpha and direction: a grid has neither
    (its alpha, left from the scene it was set on, is not used); the same beats in a gradient give it."""
    from viscogym.analysis.measure import summarise_beats

    beats = 8
    theta = np.array([[0.3 + 0.01 * k for k in range(beats)]])          # Omega = 0.01 rad per beat
    ends = np.stack([np.arange(beats) * 0.1, np.zeros(beats)], axis=-1)[None]
    grid = summarise_beats(_scene(**{"field.kind": "grid", "field.alpha": 0.4}), theta, ends, None, 0.0)[0]
    assert grid["omega_tau"] == pytest.approx(0.01) and grid["omega1_tau"] is None
    assert grid["speed"] == pytest.approx(0.1)
    slope = summarise_beats(_scene(**{"field.alpha": 0.4}), theta, ends, None, 0.0)[0]
    theta_mid = 0.3 + 0.01 * (2 + beats - 1) / 2
    assert slope["omega1_tau"] == pytest.approx(0.01 / (0.4 * math.cos(theta_mid)), rel=1e-9)
