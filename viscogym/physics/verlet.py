"""The paper's integrator: inertial beads, velocity-Verlet for the conservative forces and an
exact anisotropic friction step (Strang splitting O(dt/2) B A B O(dt/2)), stable for any m/xi.

The friction step (:func:`~viscogym.physics.friction.exact_friction_step`) multiplies each bead
velocity's tangential and normal components by exp(-eta xi dt / m): the conservative part stays
symplectic, the dissipative part exact. Units: L, tau; masses in xi_perp L tau.
"""
import numpy as np
from numba import prange

from viscogym.physics.fields import fill_viscosity
from viscogym.physics.forces import conservative_forces
from viscogym.physics.friction import exact_friction_step, friction_decays
from viscogym.physics.jit import kernel
from viscogym.physics.noise import rotational_kick
from viscogym.physics.params import UNIFORM
from viscogym.physics.sampling import may_advance, take_sample


@kernel
def _advance_swimmer(chain, field, noise, steps, state, rec, bi):
    """Swimmer bi's share of :func:`verlet_advance` (serial: keeps parallel lowering out of the
    hot loop)."""
    n = chain.n
    dt = steps.dt
    hm = dt / chain.mass
    kind = field.kind
    fp = field.params[bi]
    grid = field.grids[fp.grid]
    p = state.pos[bi]
    v = state.vel[bi]
    c0 = state.c0[bi]
    f = np.empty((n, 2))
    rot = np.empty((max(n - 2, 1), 2))
    eta = np.empty(n)
    dec = np.empty((n, 2))
    k0 = round(state.t[bi] / dt)   # steps since reset: times are whole steps, however a run is split
    conservative_forces(chain, p, k0 * dt, c0, rot, f)
    fill_viscosity(kind, fp, grid, k0 * dt, p, eta)
    friction_decays(chain, eta, 0.5 * dt, dec)
    exact_friction_step(p, v, dec)
    friction_decays(chain, eta, dt, dec)  # a uniform field keeps these for the whole call
    step = 0
    total = steps.n_samples * steps.steps_per_sample
    for si in range(steps.n_samples):
        for _ in range(steps.steps_per_sample):
            step += 1
            for i in range(n):
                v[i, 0] += 0.5 * hm * f[i, 0]
                v[i, 1] += 0.5 * hm * f[i, 1]
                p[i, 0] += dt * v[i, 0]
                p[i, 1] += dt * v[i, 1]
            conservative_forces(chain, p, (k0 + step) * dt, c0, rot, f)
            for i in range(n):
                v[i, 0] += 0.5 * hm * f[i, 0]
                v[i, 1] += 0.5 * hm * f[i, 1]
            last = step == total
            if kind != UNIFORM or last:
                fill_viscosity(kind, fp, grid, (k0 + step) * dt, p, eta)
                friction_decays(chain, eta, (0.5 if last else 1.0) * dt, dec)
            exact_friction_step(p, v, dec)
            rotational_kick(noise, state.rng, bi, dt, p, (v, f))   # f rotates with the chain
        if not take_sample(chain, field, p, (k0 + step) * dt, state, rec, bi, si):
            break
    state.t[bi] = (k0 + step) * dt


@kernel(parallel=True)
def verlet_advance(chain, field, noise, steps, state, rec):
    """Advance every swimmer whose ``rec.status`` is OK by steps.n_samples * steps.steps_per_sample
    steps of steps.dt, in place, recording a sample after every steps_per_sample steps. A swimmer
    that fails is left where it stopped, its status set. Parallel over the batch."""
    for bi in prange(state.pos.shape[0]):
        if may_advance(field, state, rec, bi):
            _advance_swimmer(chain, field, noise, steps, state, rec, bi)


@kernel
def verlet_advance_serial(chain, field, noise, steps, state, rec):
    """:func:`verlet_advance` one swimmer after another in this thread: no threading layer is started
    (the kernel for one swimmer, and for processes forked after the parent started OpenMP)."""
    for bi in range(state.pos.shape[0]):
        if may_advance(field, state, rec, bi):
            _advance_swimmer(chain, field, noise, steps, state, rec, bi)
