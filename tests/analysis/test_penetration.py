"""The SPP in an absolute gradient (the paper's y*): its conserved quantity against an independent
integrator, the depth it predicts, its limit, and the reproduce result's checks."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from viscogym.analysis import theory

CASES = [(0.0345, 0.152, 2.5, math.pi / 2), (0.5, 5.0, 2.5, 1.0), (0.02, 0.3, 4.0, 2.0), (0.1, 1.0, 0.5, 0.2)]


def _solve(a, b, u0, theta0, t_end):
    """scipy's DOP853 (not the module's RK4): dtheta/dt = a + b cos(theta) / u, du/dt = sin(theta);
    events: the first top of u (sin theta turns negative), and u near the zero of eta (stop)."""
    def rhs(t, s):
        return [a + b * math.cos(s[0]) / s[1], math.sin(s[0])]

    low = lambda t, s: s[1] - 1e-3 * u0     # noqa: E731  (stop before u reaches the zero of eta)
    low.terminal = True
    top = lambda t, s: math.sin(s[0])       # noqa: E731
    top.direction = -1.0
    return solve_ivp(rhs, (0.0, t_end), [theta0, u0], method="DOP853", rtol=1e-11, atol=1e-12,
                     events=(low, top), max_step=0.5)


def _path(a, b, u0, theta0, t_end):
    return _solve(a, b, u0, theta0, t_end).y


@pytest.mark.parametrize("a, b, u0, theta0", CASES)
def test_the_invariant_is_conserved_along_an_independently_integrated_path(a, b, u0, theta0):
    theta, u = _path(a, b, u0, theta0, 3.0 * theory.penetration_depth(u0, theta0, a, b))
    c = theory.penetration_invariant(theta, u, a, b)
    assert np.max(np.abs(c - c[0])) <= 1e-7 * max(1.0, abs(c[0]))


@pytest.mark.parametrize("a, b, u0, theta0", [c for c in CASES if math.sin(c[3]) > 0])
def test_the_depth_is_the_highest_point_of_the_path(a, b, u0, theta0):
    depth = theory.penetration_depth(u0, theta0, a, b)
    sol = _solve(a, b, u0, theta0, 2.5 * depth)
    assert sol.y_events[1][0][1] == pytest.approx(depth, rel=1e-6)        # u at the first top
    assert depth > b / a                                # beyond the paper's y* = u* = b / a


@pytest.mark.parametrize("b", [0.05, 0.15, 1.0, 20.0])
def test_from_far_below_the_depth_is_one_plus_one_over_b_of_u_star(b):
    """u0 -> 0 heading up: C -> 0, so a u^(b+1) / (b + 1) = u^b at the top, u = (1 + b) / b u*."""
    a = b / 10.0
    depth = theory.penetration_depth(1e-9, math.pi / 2, a, b)
    assert depth / (b / a) == pytest.approx((1.0 + b) / b, rel=1e-6)


def test_the_local_rate_depth_with_constant_rates_is_the_invariants():
    w0, w1, v = 0.00507, 0.0224, 0.147
    a, b = theory.penetration_ab(w0, w1, v)
    for theta0 in (math.pi / 2, 0.4, 2.5):
        assert theory.penetration_depth_local(2.5, theta0, lambda u: (w0, w1, v), du=0.002) == pytest.approx(
            theory.penetration_depth(2.5, theta0, a, b), rel=1e-5)


def test_a_negative_omega0_is_the_mirror_image():
    a, b = 0.03, 0.2
    assert theory.penetration_depth(2.5, 1.0, -a, b) == theory.penetration_depth(2.5, math.pi - 1.0, a, b)


@pytest.mark.slow
def test_reproduce_penetration_writes_its_figure_and_its_checks_hold(tmp_path):
    """The orientation model's depth agrees with the chain's, the conserved quantity with local rates
    predicts it, and the paper's claim rows say what they find (the settling claim does not hold for
    this flagellum: b is about 0.15)."""
    import csv

    from viscogym.cli import main

    assert main(["reproduce", "penetration", "--out", str(tmp_path), "--no-progress"]) == 0
    assert (tmp_path / "penetration.png").stat().st_size > 0
    with open(tmp_path / "summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    by = {r["quantity"]: r["agree"] for r in rows}
    assert all(v == "yes" for q, v in by.items() if "orientation model against the bead chain" in q
               or "conserved quantity" in q or "goes deeper" in q or "b >> 1" in q)
    assert [v for q, v in by.items() if "settles at y*" in q] == ["NO", "NO"]
