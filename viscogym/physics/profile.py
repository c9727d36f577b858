"""Timing loops over the pieces of one Newton iteration of the implicit integrator (numba).

Each function repeats one piece ``reps`` times on a given configuration, so that ``viscogym bench``
can time it from Python: the conservative forces (the bond rotations given: they are computed once
per step), the Jacobian assembly (its upper band), assembly plus banded factorisation, and the
triangular solves. They compute nothing the simulation uses.
"""
import numpy as np

from viscogym.physics.banded import band_factor, band_lu_solve, band_storage
from viscogym.physics.forces import bend_rotations, forces_with_rotations
from viscogym.physics.friction import friction_blocks
from viscogym.physics.implicit import assemble_jacobian
from viscogym.physics.jit import kernel


@kernel
def newton_inputs(chain, pos, t, c0):
    """The bond rotations and the friction blocks (eta = eta0) of one configuration at time t."""
    n = chain.n
    rot = np.empty((n - 2, 2))
    bend_rotations(chain, t, c0, rot)
    xi = np.empty((n, 3))
    friction_blocks(chain, pos, np.ones(n), xi)
    return rot, xi


@kernel
def repeat_forces(chain, pos, rot, xi, c, reps):
    f = np.empty((chain.n, 2))
    acc = 0.0
    for _ in range(reps):
        acc += forces_with_rotations(chain, pos, rot, f)
    return acc


@kernel
def repeat_assembly(chain, pos, rot, xi, c, reps):
    band, rhs = band_storage(chain.n)
    for _ in range(reps):
        assemble_jacobian(chain, pos, rot, xi, c, band, False)
    return band[0, 0]


@kernel
def repeat_factor(chain, pos, rot, xi, c, reps):
    band, rhs = band_storage(chain.n)
    ok = True
    for _ in range(reps):
        assemble_jacobian(chain, pos, rot, xi, c, band, False)
        ok &= band_factor(band, 2 * chain.n)
    return ok


@kernel
def repeat_solve(chain, pos, rot, xi, c, reps):
    n = chain.n
    band, rhs = band_storage(n)
    assemble_jacobian(chain, pos, rot, xi, c, band, False)
    band_factor(band, 2 * n)
    for _ in range(reps):
        rhs[: 2 * n] = 1.0
        band_lu_solve(band, rhs, 2 * n)
    return rhs[0]


PIECES = (("forces", repeat_forces), ("assembly", repeat_assembly), ("assembly+factor", repeat_factor),
          ("triangular solves", repeat_solve))
"""(name, timing loop) of each piece, in the order ``viscogym bench`` prints them."""
