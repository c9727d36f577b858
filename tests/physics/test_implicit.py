"""The implicit BDF2 and BDF3 + Newton steps against independent references: finite-difference Jacobians of
the step's residual, scipy's nonlinear solver on the same equations, and the documented fallback
(backward-Euler substeps) driven deterministically."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import fsolve

from tests.physics.reference import make_chain, rft_tensors, rod
from tests.physics.test_banded import dense_of
from viscogym.physics.fields import fill_viscosity
from viscogym.physics.forces import bend_rotations, conservative_forces
from viscogym.physics.friction import friction_blocks
from viscogym.physics.implicit import (MAX_SUBSTEPS, NEWTON_TOL, assemble_jacobian, bdf_step, new_work,
                                       newton_solve)
from viscogym.physics.params import COMOVING, EXPONENTIAL, LINEAR, NO_GRIDS, field_params
from viscogym.simulation.scene import load_scene
from viscogym.simulation.swimmers import Swimmers


def _bent_chain(n=9, seed=3, c0=0.7, t=0.37):
    chain = make_chain(n)
    rng = np.random.default_rng(seed)
    pos = rod(n, chain.b, 0.4, 0.1, -0.2) + 0.1 * chain.b * rng.standard_normal((n, 2))
    return chain, pos, c0, t


def _forces(chain, t, c0):
    rot = np.empty((chain.n - 2, 2))
    f = np.empty((chain.n, 2))

    def forces(p):
        conservative_forces(chain, np.ascontiguousarray(p.reshape(-1, 2)), t, c0, rot, f)
        return f.ravel().copy()

    return forces, rot


def _fd_jacobian(fun, x, h):
    m = x.size
    out = np.zeros((m, m))
    for j in range(m):
        dp = np.zeros(m)
        dp[j] = h
        out[:, j] = (fun(x + dp) - fun(x - dp)) / (2 * h)
    return out


def test_jacobian_is_minus_force_derivative():
    """assemble_jacobian with c = 0 (no friction) equals -dF/dr by central differences, on a bent,
    stretched chain (the bond Hessian's (1 - b/l) term matters)."""
    chain, pos, c0, t = _bent_chain()
    forces, rot = _forces(chain, t, c0)
    fd = -_fd_jacobian(forces, pos.ravel(), 1e-7 * chain.b)
    forces(pos.ravel())  # leaves rot at this t for the assembly
    band = new_work(chain.n).band
    assemble_jacobian(chain, pos, rot, np.zeros((chain.n, 3)), 0.0, band, True)
    jac = dense_of(band, 2 * chain.n)
    assert np.allclose(jac, jac.T, atol=1e-9 * np.abs(jac).max())
    # central differences at h = 1e-7 b of forces ~ k b: error ~ 1e-16 k b / h ~ 1e-9 of max
    assert np.abs(jac - fd).max() < 1e-5 * np.abs(fd).max()


@pytest.mark.parametrize("c", [1.5 * 128, 1.5e5])
def test_jacobian_with_friction_is_the_residual_derivative(c):
    """With the friction of a non-uniform field (xi from friction_blocks, eta of a steep linear
    field), the Newton matrix is the derivative of the step's residual
    R(r) = c Xi (r - hist) - F(r), Xi held fixed (c = 3 / (2 dt) at the default 128 steps per beat,
    and a step 1000x shorter where the friction dominates the bonds). The friction part is linear
    in c and must equal c times the RFT tensors written out here to round-off."""
    chain, pos, c0, t = _bent_chain(seed=5)
    n = chain.n
    eta = np.empty(n)
    fill_viscosity(LINEAR, field_params(1, 3.0, 2.0, 0.05)[0], NO_GRIDS[0], 0.0, pos, eta)
    assert eta.max() / eta.min() > 1.5
    xi = np.empty((n, 3))
    friction_blocks(chain, pos, eta, xi)
    hist = pos + 0.05 * chain.b * np.random.default_rng(1).standard_normal((n, 2))
    xi_dense = np.zeros((2 * n, 2 * n))
    for i, blk in enumerate(rft_tensors(pos, eta, chain.b, chain.xi_par)):
        xi_dense[2 * i:2 * i + 2, 2 * i:2 * i + 2] = blk

    forces, rot = _forces(chain, t, c0)

    def residual(x):
        return c * xi_dense @ (x - hist.ravel()) - forces(x)

    fd = _fd_jacobian(residual, pos.ravel(), 1e-7 * chain.b)
    forces(pos.ravel())
    band = new_work(n).band
    assemble_jacobian(chain, pos, rot, xi, c, band, True)
    jac = dense_of(band, 2 * n)
    assert np.abs(jac - fd).max() < 1e-5 * np.abs(fd).max()
    band0 = new_work(n).band
    assemble_jacobian(chain, pos, rot, xi, 0.0, band0, True)
    np.testing.assert_allclose(jac - dense_of(band0, 2 * n), c * xi_dense, rtol=0,
                               atol=1e-12 * np.abs(jac).max())


def _solve_reference(chain, c, xi_dense, hist, t, c0, guess):
    """Solve c Xi (r - hist) = F(r, t) with scipy (MINPACK hybrd), to 1e-13."""
    forces, _ = _forces(chain, t, c0)
    sol, info, ok, msg = fsolve(lambda x: c * xi_dense @ (x - hist.ravel()) - forces(x), guess.ravel(),
                                xtol=1e-13, full_output=True)
    assert ok == 1, msg
    return sol.reshape(-1, 2)


@pytest.mark.parametrize("on_estimate", [False, True])
def test_newton_solves_the_step_equation(on_estimate):
    """newton_solve's answer to c Xi (r - hist) = F(r, t) agrees with scipy's solver within its own
    stopping tolerance NEWTON_TOL b, with either stopping test (BDF2's: no bead moved more than that
    in the last iteration; BDF3's: the remaining error estimated from the contraction is below it),
    with the bond rotations given once or recomputed at every iteration."""
    chain = make_chain(12)
    n, b = chain.n, chain.b
    rng = np.random.default_rng(2)
    hist = rod(n, b, 1.1, 0.3, 0.2) + 0.02 * b * rng.standard_normal((n, 2))
    w = new_work(n)
    eta = np.empty(n)
    fill_viscosity(COMOVING, field_params(1, 0.4, math.pi / 2, 0.05)[0], NO_GRIDS[0], 0.0, hist, eta)
    friction_blocks(chain, hist, eta, w.xi)
    w.hist[:] = hist
    w.pos[:] = hist
    c, t, c0 = 1.5 * 128, 0.3, -0.5
    if on_estimate:
        bend_rotations(chain, t, c0, w.rot)
    its = newton_solve(chain, w, c, t, c0, NEWTON_TOL * b, on_estimate, not on_estimate)
    assert (2 if on_estimate else 1) <= its < 20
    xi_dense = np.zeros((2 * n, 2 * n))
    for i in range(n):
        xi_dense[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[w.xi[i, 0], w.xi[i, 1]], [w.xi[i, 1], w.xi[i, 2]]]
    ref = _solve_reference(chain, c, xi_dense, hist, t, c0, hist)
    assert np.abs(ref - hist).max() > 100 * NEWTON_TOL * b          # the step does move the chain
    assert np.abs(w.pos - ref).max() < NEWTON_TOL * b


# ------------------------------------------------------------------- the fallback, made to happen
@pytest.fixture(scope="module")
def running_swimmer():
    """Chain, field and state of an N = 20 swimmer after one beat in the paper's comoving field."""
    scene = load_scene("paper-symmetric", {"flagellum.beads": 20, "integrator.kind": "implicit"})
    sw = Swimmers(scene)
    sw.advance(1)
    assert sw.substeps[0] == 0
    return sw.chain, sw.field, sw.pos[0].copy(), sw.vel[0].copy(), sw.vel_prev[0].copy(), float(sw.t[0]), sw.dt


def _step(chain, field, p, v, vprev, t_new, dt, kind=None, fp=None, order=2):
    p, v, vprev = p.copy(), v.copy(), vprev.copy()
    its, subs = bdf_step(chain, field.kind if kind is None else kind, field.params[0] if fp is None else fp,
                         field.grids[0], p, v, vprev, np.zeros_like(vprev), np.zeros_like(vprev), t_new, 0.0, dt, order, NEWTON_TOL * chain.b,
                         new_work(chain.n), False, False)
    return its, subs, p, v, vprev


def test_failed_first_guess_is_retaken_as_two_backward_euler_substeps(running_swimmer):
    """vprev = NaN makes Newton's quadratic first guess NaN, so the BDF2 Newton iteration must fail
    (its first pivot is not finite) whatever the physics; the step is then retaken from r_n as 2
    backward-Euler substeps (the guess is not used there). The answer must be the two BE substeps
    solved independently (scipy), each with the friction at the start of its substep."""
    chain, field, p, v, vprev, t, dt = running_swimmer
    its, subs, p_reg, _, _ = _step(chain, field, p, v, vprev, t + dt, dt)
    assert its > 0 and subs == 0
    its, subs, p_sub, v_sub, vprev_sub = _step(chain, field, p, v, np.full_like(vprev, np.nan), t + dt, dt)
    assert its > 0 and subs == 2
    assert np.isfinite(p_sub).all()
    np.testing.assert_array_equal(vprev_sub, v)                      # the history moves on by one step
    np.testing.assert_allclose(v_sub, (p_sub - p) / dt, rtol=1e-12, atol=1e-12)
    # independent: two backward-Euler substeps of h = dt / 2
    h = dt / 2
    r = p.copy()
    eta = np.empty(chain.n)
    for j in range(2):
        fill_viscosity(field.kind, field.params[0], field.grids[0], t + (j + 1) * h, r, eta)
        xi_dense = np.zeros((2 * chain.n, 2 * chain.n))
        for i, blk in enumerate(rft_tensors(r, eta, chain.xi_perp, chain.xi_par)):
            xi_dense[2 * i:2 * i + 2, 2 * i:2 * i + 2] = blk
        r = _solve_reference(chain, 1.0 / h, xi_dense, r, t + (j + 1) * h, 0.0, r)
    assert np.abs(p_sub - r).max() < 2 * NEWTON_TOL * chain.b
    # and both approximate the same step: they differ by much less than the step itself
    assert np.abs(p_sub - p_reg).max() < 0.05 * np.abs(p_reg - p).max()


def test_step_that_cannot_converge_fails_and_leaves_the_state(running_swimmer):
    """An infinite friction (exponential field, alpha r . d = 1000 > ln(max float)) makes every
    Newton matrix non-finite: the step and all its substeps fail, bdf_step returns -1 after 64
    substeps and leaves r_n, v and vprev as they were."""
    chain, field, p, v, vprev, t, dt = running_swimmer
    fp = field_params(1, 100.0, math.pi / 2, 0.05)[0]
    lifted = p + np.array([0.0, 10.0])
    its, subs, p2, v2, vprev2 = _step(chain, field, lifted, v, vprev, t + dt, dt, kind=EXPONENTIAL, fp=fp)
    assert its == -1 and subs == MAX_SUBSTEPS == 64
    np.testing.assert_array_equal(p2, lifted)
    np.testing.assert_array_equal(v2, v)
    np.testing.assert_array_equal(vprev2, vprev)


# ------------------------------------------------------------------- the BDF formulas of each order
BDF_FORMULAS = {  # order: (c dt, history weights on r_n, r_{n-1}, r_{n-2}, extrapolation weights)
    2: (3 / 2, (4 / 3, -1 / 3, 0.0), (2.0, -1.0, 0.0)),
    3: (11 / 6, (18 / 11, -9 / 11, 2 / 11), (3.0, -3.0, 1.0)),
}
"""The textbook BDF2 and BDF3 formulas, c Xi* (r - sum_j a_j r_{n-j}) = F(r), with the friction
Xi* at the extrapolation sum_j e_j r_{n-j} of matching order."""


@pytest.mark.parametrize("order", [2, 3])
def test_bdf_step_solves_its_formula(order, running_swimmer):
    """bdf_step of each order lands on the root of its BDF formula, built here from r_n, r_{n-1},
    r_{n-2} and solved by scipy, within Newton's stopping tolerance."""
    chain, field, p, v, vprev, t, dt = running_swimmer
    its, subs, p_new, v_new, vprev_new = _step(chain, field, p, v, vprev, t + dt, dt, order=order)
    assert its > 0 and subs == 0
    np.testing.assert_array_equal(vprev_new, v)
    past = (p, p - dt * v, p - dt * v - dt * vprev)                  # r_n, r_{n-1}, r_{n-2}
    c_dt, hist_w, extra_w = BDF_FORMULAS[order]
    hist = sum(a * r for a, r in zip(hist_w, past))
    extrapolated = sum(e * r for e, r in zip(extra_w, past))
    eta = np.empty(chain.n)
    fill_viscosity(field.kind, field.params[0], field.grids[0], t + dt, extrapolated, eta)
    xi_dense = np.zeros((2 * chain.n, 2 * chain.n))
    for i, blk in enumerate(rft_tensors(extrapolated, eta, chain.xi_perp, chain.xi_par)):
        xi_dense[2 * i:2 * i + 2, 2 * i:2 * i + 2] = blk
    ref = _solve_reference(chain, c_dt / dt, xi_dense, hist, t + dt, 0.0, p)
    assert np.abs(p_new - ref).max() < 2 * NEWTON_TOL * chain.b
    other = _solve_reference(chain, BDF_FORMULAS[5 - order][0] / dt, xi_dense, hist, t + dt, 0.0, p)
    assert np.abs(other - ref).max() > 10 * NEWTON_TOL * chain.b   # the formulas are told apart


def _start_turns(order, steps, batch=8):
    """Polarity (deg) of ``batch`` swimmers of the Viscotaxis-v0 flagellum (N = 30, C0 L from -0.2
    to 0.2) after their first 3 beats from the straight rod."""
    scene = load_scene("viscotaxis", {"integrator.order": order, "integrator.steps_per_beat": steps})
    sw = Swimmers(scene, batch=batch)
    sw.reset(np.linspace(0.0, 2.0, batch), np.zeros((batch, 2)))
    sw.c0[:] = np.linspace(-0.2, 0.2, batch)
    sw.advance(3, warn_substeps=False)
    return np.degrees(sw.theta)


def test_the_start_from_rest_is_resolved_to_the_formula_s_order():
    """The beat switches on at t = 0 on a rod at rest: a kink in r(t). Taken by the multistep
    formula itself (its history reaching across t = 0), it left the start turn first-order
    accurate: 0.88 deg off at BDF3 / 64 steps, 0.41 deg at BDF2 / 128. The first steps are now
    resolved by finer steps (implicit.start_step), so both orders stay within 0.15 deg of a run at
    1024 steps, and doubling BDF3's steps shrinks its error (a first-order start would halve it
    at best, and then only towards the same 0.4-deg scale)."""
    for order, steps in ((3, 64), (2, 128)):
        ref = _start_turns(order, 1024)
        err = np.abs(_start_turns(order, steps) - ref)
        assert np.median(err) < 0.15, (order, steps, err)
    ref = _start_turns(3, 1024)
    assert np.median(np.abs(_start_turns(3, 128) - ref)) < 0.5 * np.median(np.abs(_start_turns(3, 64) - ref))
