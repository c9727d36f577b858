"""Resistive-force-theory friction of the beads (numba): the one place the drag law is written.

f_i = -eta_i (xi_perp n n^T + xi_par t t^T) v_i, with the unit tangent t_i along r_{i+1} - r_{i-1}
(the one-sided bond at the two ends), eta_i = eta(r_i) / eta0, per-bead coefficients of the
:class:`~viscogym.physics.params.Chain` at eta0. Three forms of it, one per user:

- :func:`drag_forces`: the force for given velocities (measurements: rotational friction);
- :func:`friction_blocks`: the 2x2 friction tensors, for the implicit integrator's Newton matrix;
- :func:`friction_decays` + :func:`exact_friction_step`: the exact solution of m dv/dt = -Xi v
  over a step, for the inertial integrator.
"""
import math

from viscogym.physics.jit import kernel


@kernel(inline="always")
def unit_tangent(pos, i):
    """Unit vector along r_{i+1} - r_{i-1} (r_1 - r_0 and r_{N-1} - r_{N-2} at the ends)."""
    n = pos.shape[0]
    lo = i - 1 if i > 0 else 0
    hi = i + 1 if i < n - 1 else n - 1
    tx = pos[hi, 0] - pos[lo, 0]
    ty = pos[hi, 1] - pos[lo, 1]
    inv = 1.0 / math.sqrt(tx * tx + ty * ty)
    return tx * inv, ty * inv


@kernel
def drag_forces(chain, pos, vel, eta, f):
    """f = RFT drag of every bead, f (N, 2) overwritten; eta (N,) in eta0."""
    for i in range(pos.shape[0]):
        tx, ty = unit_tangent(pos, i)
        vt = vel[i, 0] * tx + vel[i, 1] * ty
        vn = -vel[i, 0] * ty + vel[i, 1] * tx
        f[i, 0] = -eta[i] * (chain.xi_par * vt * tx - chain.xi_perp * vn * ty)
        f[i, 1] = -eta[i] * (chain.xi_par * vt * ty + chain.xi_perp * vn * tx)


@kernel
def friction_blocks(chain, pos, eta, xi):
    """xi[i] = (xx, xy, yy) of eta_i (xi_perp I + (xi_par - xi_perp) t t^T): f_i = -xi_i v_i."""
    xi_perp = chain.xi_perp
    d = chain.xi_par - xi_perp
    for i in range(pos.shape[0]):
        tx, ty = unit_tangent(pos, i)
        xi[i, 0] = eta[i] * (xi_perp + d * tx * tx)
        xi[i, 1] = eta[i] * (d * tx * ty)
        xi[i, 2] = eta[i] * (xi_perp + d * ty * ty)


@kernel(inline="always")
def _decay(a):
    """exp(-a) for a >= 0; a short series where a is small (the usual case)."""
    if a < 0.02:
        return 1.0 - a * (1.0 - a * (0.5 - a * (1.0 / 6 - a * (1.0 / 24 - a * (1.0 / 120)))))
    return math.exp(-a)


@kernel(inline="always")
def friction_decays(chain, eta, h, dec):
    """dec[i] = (exp(-eta_i xi_par h / m), exp(-eta_i xi_perp h / m)) for a friction step of h (tau)."""
    h_over_m = h / chain.mass
    for i in range(eta.shape[0]):
        dec[i, 0] = _decay(eta[i] * chain.xi_par * h_over_m)
        dec[i, 1] = _decay(eta[i] * chain.xi_perp * h_over_m)


@kernel(inline="always")
def exact_friction_step(pos, vel, dec):
    """v <- d_n v + (d_t - d_n) (v.t) t with the decays ``dec`` of :func:`friction_decays`:
    the tangential and normal velocity components decay exactly. (v.t) t = (v.T) T / |T|^2 for
    the unnormalised tangent T = r_{i+1} - r_{i-1}, so no square root is needed."""
    n = pos.shape[0]
    for i in range(n):
        lo = i - 1 if i > 0 else 0
        hi = i + 1 if i < n - 1 else n - 1
        tx = pos[hi, 0] - pos[lo, 0]
        ty = pos[hi, 1] - pos[lo, 1]
        proj = (dec[i, 0] - dec[i, 1]) * (vel[i, 0] * tx + vel[i, 1] * ty) / (tx * tx + ty * ty)
        vel[i, 0] = dec[i, 1] * vel[i, 0] + proj * tx
        vel[i, 1] = dec[i, 1] * vel[i, 1] + proj * ty
