"""Rotational noise: a rigid rotation of the chain about its centre of mass after every step.

The angle of each kick is Gaussian with variance 2 D_r dt (D_r the rotational diffusion constant,
1 / tau), so with no deterministic turning the polarity angle diffuses, Var(theta) = 2 D_r t. The
kick rotates the positions and the velocity history alike, so the integrators' extrapolations stay
those of a rotated chain. The deterministic step and the kick are split (Lie): first order in dt for
the noise, exact for a swimmer whose turning does not depend on its angle.

Random numbers come from one splitmix64 stream per swimmer (its 64-bit state in ``State.rng``),
so a run gives the same numbers whatever the threads, the batch or how it is split into calls.
"""
import math

import numpy as np

from viscogym.physics.fields import centre_of_mass
from viscogym.physics.jit import kernel

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_TO_UNIT = 1.0 / 9007199254740992.0      # 2^-53


@kernel(inline="always")
def next_uniform(rng, bi):
    """A uniform number in (0, 1] from swimmer bi's splitmix64 stream (advances rng[bi])."""
    z = rng[bi] + _GOLDEN
    rng[bi] = z
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    z = z ^ (z >> _S31)
    return (float(z >> _S11) + 1.0) * _TO_UNIT


@kernel(inline="always")
def next_normal(rng, bi):
    """A standard normal number (Box-Muller, the cosine branch) from swimmer bi's stream."""
    u1 = next_uniform(rng, bi)
    u2 = next_uniform(rng, bi)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@kernel(inline="always")
def _rotate(v, c, s):
    """Rotate the per-bead vectors v (N, 2) in place by the angle of cosine c and sine s."""
    for i in range(v.shape[0]):
        vx, vy = v[i, 0], v[i, 1]
        v[i, 0] = c * vx - s * vy
        v[i, 1] = s * vx + c * vy


@kernel
def rotate_about_centre(pos, vectors, angle):
    """Rotate the chain pos (N, 2) about its centre of mass by ``angle`` (rad, anticlockwise), and
    the per-bead vectors of the tuple ``vectors`` (each (N, 2)) with it."""
    c, s = math.cos(angle), math.sin(angle)
    xc, yc = centre_of_mass(pos)
    for i in range(pos.shape[0]):
        x, y = pos[i, 0] - xc, pos[i, 1] - yc
        pos[i, 0] = xc + c * x - s * y
        pos[i, 1] = yc + s * x + c * y
    for v in vectors:
        _rotate(v, c, s)


@kernel
def rotational_kick(noise, rng, bi, dt, pos, vectors):
    """After a step of dt: rotate swimmer bi (pos, and the per-bead vectors of the tuple
    ``vectors``) by a N(0, 2 D_r dt) angle drawn from its stream rng[bi]; nothing if D_r = 0."""
    if noise.rotational_diffusion > 0.0:
        angle = math.sqrt(2.0 * noise.rotational_diffusion * dt) * next_normal(rng, bi)
        rotate_about_centre(pos, vectors, angle)
