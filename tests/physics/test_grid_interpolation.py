"""The grid field's interpolant against what a cubic-convolution (Catmull-Rom) interpolant must do:
reproduce every polynomial of degree <= 2 in each coordinate, converge as h^3 on a smooth field,
have a continuous gradient, and follow the boundary rules (periodic: the grid repeated; clamp: the
value at the nearest edge point). Also the gradient direction that turns at field.rotation_rate."""
from __future__ import annotations

import math

import numpy as np
import pytest

from viscogym.physics.fields import bead_viscosity, fill_viscosity, grid_log_viscosity, log_viscosity_at
from viscogym.physics.params import EXPONENTIAL, GRID, LINEAR, NO_GRIDS, Field, field_params


def grid_record(shape, h, periodic=False):
    fp = field_params(1, 0.0, 0.0, 0.05)
    fp["h"] = h
    fp["x0"], fp["y0"] = -(shape[1] - 1) * h / 2, -(shape[0] - 1) * h / 2
    fp["periodic"] = periodic
    return fp


def nodes(fp, shape):
    f = fp[0]
    return f["x0"] + f["h"] * np.arange(shape[1]), f["y0"] + f["h"] * np.arange(shape[0])


def sample(fn, fp, shape):
    x, y = nodes(fp, shape)
    return np.ascontiguousarray(fn(x[None, :], y[:, None]))


def interp(grid, fp, pts):
    return np.array([grid_log_viscosity(grid, fp[0], x, y) for x, y in pts])


def test_the_interpolant_reproduces_quadratics_exactly():
    """Cubic convolution with a = -1/2 is exact for 1, x, x^2 (and y alike): any product of
    them, the cross term xy included, comes out to round-off at random interior points."""
    shape, h = (24, 31), 0.37
    fp = grid_record(shape, h)
    def quad(x, y):
        return 0.3 - 0.8 * x + 0.5 * y + 0.11 * x * x - 0.07 * y * y + 0.05 * x * y + 0.01 * x * x * y * y
    grid = sample(quad, fp, shape)
    rng = np.random.default_rng(0)
    pts = rng.uniform([-4.0, -3.0], [4.0, 3.0], (200, 2))    # at least 2 nodes inside every edge
    np.testing.assert_allclose(interp(grid, fp, pts), quad(pts[:, 0], pts[:, 1]), rtol=0, atol=1e-12)
    # and at the nodes it is the node value
    x, y = nodes(fp, shape)
    assert grid_log_viscosity(grid, fp[0], x[7], y[5]) == pytest.approx(grid[5, 7], abs=1e-14)


def test_the_interpolant_converges_as_h_cubed():
    """On a Gaussian bump, halving h shrinks the largest error by about 8 (third order)."""
    def bump(x, y):
        return 1.2 * np.exp(-((x - 0.3) ** 2 + (y + 0.2) ** 2) / (2 * 1.1 ** 2))
    rng = np.random.default_rng(1)
    pts = rng.uniform(-2.5, 2.5, (400, 2))
    errors = []
    for h in (0.2, 0.1, 0.05):
        n = int(round(8.0 / h)) + 1
        fp = grid_record((n, n), h)
        grid = sample(bump, fp, (n, n))
        errors.append(np.abs(interp(grid, fp, pts) - bump(pts[:, 0], pts[:, 1])).max())
    orders = [math.log2(a / b) for a, b in zip(errors, errors[1:])]
    assert all(2.6 < p < 3.4 for p in orders), (errors, orders)


def test_the_gradient_is_continuous_across_node_lines():
    """One-sided derivatives on both sides of a node line agree (C1), though the node values are random."""
    shape, h = (12, 12), 0.5
    fp = grid_record(shape, h)
    grid = np.random.default_rng(2).normal(size=shape)
    x, y = nodes(fp, shape)
    eps = 1e-6
    for xn in x[3:8]:
        for yy in (y[4] + 0.13, y[6] + 0.41):
            f0 = grid_log_viscosity(grid, fp[0], xn, yy)
            left = (f0 - grid_log_viscosity(grid, fp[0], xn - eps, yy)) / eps
            right = (grid_log_viscosity(grid, fp[0], xn + eps, yy) - f0) / eps
            assert abs(left - right) < 1e-4 * (1 + abs(left))


def test_periodic_grids_repeat_and_clamped_grids_continue_flat():
    shape, h = (10, 14), 0.5
    grid = np.random.default_rng(3).normal(size=shape)
    rng = np.random.default_rng(4)
    pts = rng.uniform(-3.0, 3.0, (50, 2))
    per = grid_record(shape, h, periodic=True)
    lx, ly = shape[1] * h, shape[0] * h
    base = interp(grid, per, pts)
    for kx, ky in ((1, 0), (0, -1), (3, 2), (-7, 5)):
        np.testing.assert_allclose(interp(grid, per, pts + [kx * lx, ky * ly]), base, rtol=0, atol=1e-11)
    clamp = grid_record(shape, h)
    x, y = nodes(clamp, shape)
    far = np.column_stack([rng.uniform(x[-1], x[-1] + 50.0, 50), rng.uniform(y[0], y[-1], 50)])
    edge = np.column_stack([np.full(50, x[-1]), far[:, 1]])
    np.testing.assert_array_equal(interp(grid, clamp, far), interp(grid, clamp, edge))
    corner = grid_log_viscosity(grid, clamp[0], x[0] - 9.0, y[0] - 9.0)
    assert corner == pytest.approx(grid[0, 0], abs=1e-14)
    assert math.isnan(grid_log_viscosity(grid, clamp[0], math.nan, 0.0))
    assert math.isnan(grid_log_viscosity(grid, per[0], 0.0, math.inf))


def test_the_grid_field_reproduces_the_exponential_field():
    """An exponential field is linear in ln eta, so a grid of its node values gives the same eta at
    every bead (fill_viscosity), and log_viscosity_at the same ln eta, to round-off."""
    shape, h, alpha, phi = (40, 40), 0.5, 0.7, 0.9
    fp = grid_record(shape, h)
    grid = sample(lambda x, y: alpha * (x * math.cos(phi) + y * math.sin(phi)), fp, shape)
    expo = field_params(1, alpha, phi, 0.05)
    pos = np.random.default_rng(5).uniform(-6.0, 6.0, (25, 2))
    eta_grid, eta_exp = np.empty(25), np.empty(25)
    fill_viscosity(GRID, fp[0], grid, 0.0, pos, eta_grid)
    fill_viscosity(EXPONENTIAL, expo[0], NO_GRIDS[0], 0.0, pos, eta_exp)
    np.testing.assert_allclose(eta_grid, eta_exp, rtol=1e-12)
    field = Field(GRID, fp, grid[None])
    for x, y in pos[:5]:
        assert log_viscosity_at(field, 0, 3.0, x, y) == pytest.approx(alpha * (x * math.cos(phi) + y * math.sin(phi)),
                                                                        abs=1e-12)


@pytest.mark.parametrize("rate", [0.05, -0.3])
def test_a_rotating_gradient_points_along_its_turned_direction(rate):
    """field.rotation_rate: at time t the gradient points along phi0 + rate t (the formula of the
    linear field with that direction), at every bead and at any point."""
    alpha, phi0, floor = 0.4, 0.3, 0.05
    fp = field_params(1, alpha, phi0, floor, rate)
    rng = np.random.default_rng(6)
    pts = rng.uniform(-3.0, 3.0, (20, 2))
    for t in (0.0, 1.7, 40.0):
        phi = phi0 + rate * t
        want = np.maximum(floor, 1.0 + alpha * (pts[:, 0] * math.cos(phi) + pts[:, 1] * math.sin(phi)))
        got = [bead_viscosity(LINEAR, fp[0], NO_GRIDS[0], t, x, y, 0.0, 0.0) for x, y in pts]
        np.testing.assert_allclose(got, want, rtol=1e-13)
        eta = np.empty(20)
        fill_viscosity(LINEAR, fp[0], NO_GRIDS[0], t, pts, eta)
        np.testing.assert_allclose(eta, want, rtol=1e-13)
        field = Field(LINEAR, fp)
        np.testing.assert_allclose([log_viscosity_at(field, 0, t, x, y) for x, y in pts], np.log(want), rtol=1e-12,
                                   atol=1e-14)
