"""Conservative energy terms of the bead-spring flagellum and their forces (numba).

Units: positions in L, energies in xi_perp L^2 / tau. Each function works on one flagellum
``pos`` (N, 2) of the :class:`~viscogym.physics.params.Chain` ``chain``, returns its energy and
*adds* its force -dU/dr into ``f`` (N, 2).
"""
import math

from viscogym.physics.jit import kernel


@kernel(inline="always")
def bond_energy_forces(chain, pos, f):
    """U_bond = k/2 sum_i (|r_{i+1} - r_i| - b)^2."""
    k = chain.k
    b = chain.b
    u = 0.0
    for i in range(pos.shape[0] - 1):
        dx = pos[i + 1, 0] - pos[i, 0]
        dy = pos[i + 1, 1] - pos[i, 1]
        ln = math.sqrt(dx * dx + dy * dy)
        ext = ln - b
        u += 0.5 * k * ext * ext
        g = k * ext / ln
        f[i, 0] += g * dx
        f[i, 1] += g * dy
        f[i + 1, 0] -= g * dx
        f[i + 1, 1] -= g * dy
    return u


@kernel(inline="always")
def _cos_sin_small(x):
    """cos and sin to double precision; a Taylor series for |x| < 0.4, libm otherwise."""
    if abs(x) >= 0.4:
        return math.cos(x), math.sin(x)
    return cos_sin_series(x)


@kernel(inline="always")
def cos_sin_series(x):
    """cos and sin by their Taylor series, to double precision for |x| < 0.4."""
    x2 = x * x
    c = 1.0 + x2 * (-1.0 / 2 + x2 * (1.0 / 24 + x2 * (-1.0 / 720 + x2 * (1.0 / 40320 + x2 * (
        -1.0 / 3628800 + x2 * (1.0 / 479001600 + x2 * (-1.0 / 87178291200)))))))
    s = x * (1.0 + x2 * (-1.0 / 6 + x2 * (1.0 / 120 + x2 * (-1.0 / 5040 + x2 * (1.0 / 362880 + x2 * (
        -1.0 / 39916800 + x2 * (1.0 / 6227020800 + x2 * (-1.0 / 1307674368000))))))))
    return c, s


@kernel(inline="always")
def bend_rotations(chain, t, c0, rot):
    """rot[j] = (cos, sin) of b C(s_{j+1}, t), C = c0 + Ac sin(q s - omega t), s_j = j b.

    The wave phase advances by q b per bond: a complex-rotation recurrence replaces N sines.
    """
    b = chain.b
    q = chain.q
    ac = chain.ac
    ph = q * b - chain.omega * t
    sp = math.sin(ph)
    cp = math.cos(ph)
    sd = math.sin(q * b)
    cd = math.cos(q * b)
    for j in range(chain.n - 2):
        cs, sn = _cos_sin_small(b * (c0 + ac * sp))
        rot[j, 0] = cs
        rot[j, 1] = sn
        sp, cp = sp * cd + cp * sd, cp * cd - sp * sd


@kernel(inline="always")
def bend_energy_forces(chain, pos, rot, f):
    """U_bend = kappa/(2 b^3) sum_j |R_{j+1} - Rot_j R_j|^2, R_j = r_{j+1} - r_j, Rot_j = rot[j].

    The term is quadratic in the positions: e_j = r_{j+2} - (I + Q_j) r_{j+1} + Q_j r_j.
    """
    kb3 = chain.kb3
    u = 0.0
    for j in range(pos.shape[0] - 2):
        c = rot[j, 0]
        s = rot[j, 1]
        ax = pos[j + 1, 0] - pos[j, 0]
        ay = pos[j + 1, 1] - pos[j, 1]
        ex = pos[j + 2, 0] - pos[j + 1, 0] - (c * ax - s * ay)
        ey = pos[j + 2, 1] - pos[j + 1, 1] - (s * ax + c * ay)
        u += 0.5 * kb3 * (ex * ex + ey * ey)
        gx = kb3 * ex
        gy = kb3 * ey
        qtx = c * gx + s * gy       # Q^T g
        qty = -s * gx + c * gy
        f[j + 2, 0] -= gx
        f[j + 2, 1] -= gy
        f[j + 1, 0] += gx + qtx
        f[j + 1, 1] += gy + qty
        f[j, 0] -= qtx
        f[j, 1] -= qty
    return u


@kernel
def forces_with_rotations(chain, pos, rot, f):
    """Zero ``f``, add bond and bending forces with the bond rotations ``rot`` (N - 2, 2) of
    :func:`bend_rotations` given; return U_bond + U_bend."""
    f[:, :] = 0.0
    return bond_energy_forces(chain, pos, f) + bend_energy_forces(chain, pos, rot, f)


@kernel
def conservative_forces(chain, pos, t, c0, rot, f):
    """Zero ``f``, add bond and bending forces at time t (mean curvature c0); return U_bond + U_bend.
    ``rot`` (N - 2, 2) receives the bond rotations of :func:`bend_rotations`."""
    bend_rotations(chain, t, c0, rot)
    return forces_with_rotations(chain, pos, rot, f)
