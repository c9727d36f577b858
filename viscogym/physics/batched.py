"""The implicit integrator of :mod:`viscogym.physics.implicit`, W swimmers at a time in SIMD lanes.

Same algorithm, lane by lane: BDF2 or BDF3 with the friction at the extrapolated configuration,
each order's predictor and Newton stopping test, Newton with chord iterations (the factors reused
once the increment is below CHORD_BELOW b and shrinking), the accept test (bond strain and fold),
the backward-Euler substep fallback, the rotational-noise kick and the health sampling. Every
lane performs the same floating-point operations in the same order as
:func:`~viscogym.physics.implicit.bdf_step` does for its swimmer (no fast-math, no contraction),
so the results are bit for bit those of the per-swimmer kernel.

Layout. The runnable swimmers of a call are packed into chunks of W = LANES lanes (the parallel
loop runs over chunks). A chunk's whole working state is ONE flat float64 buffer: a header of
per-lane values, then one record per row of the banded Newton matrix (and P + 1 padding records
for its identity rows), each field of a record holding its W lane values side by side:
``buf[B0 + kk * RR + field * W + l]``. Record 2i holds band row 2i and bead i's x quantities
(position, history, force, ...), record 2i + 1 row 2i + 1 and the y quantities, so row kk + r is
always r records further on. Every innermost loop runs over the W lanes with offsets that differ
by compile-time constants, so LLVM proves the loads and stores independent and packs each lane
loop into vector instructions (SLP; numba leaves SLP off by default, so :func:`batched_advance`
turns it on while it compiles; indices are cast to unsigned so that numba emits no negative-index
wraparound). A loop over rows whose iterations are independent ends with jit.row_barrier, so that
LLVM's loop vectoriser does not pack rows instead of lanes (gathers and scatters). A select
reads both of its values first (a conditional load would be a branch).

Per-lane decisions are masks: a lane still iterating (ACT), a lane whose Jacobian is refactored
this iteration (its own chord rule; when only some lanes refactor, the others' factors are saved
in FS and put back after the factorisation), a lane whose step is committed (OK) or kicked by the
noise (KICK). Lanes that have converged, failed or hold no swimmer keep computing
harmless values that are never committed. What is rare or branchy runs per lane with the scalar
code: the substep fallback (:func:`~viscogym.physics.implicit.substep_fallback`), exp and libm
cos/sin, sampling (:func:`~viscogym.physics.sampling.take_sample`) and the noise draws. A grid
field's interpolation is split: the grid coordinates, node indices and Catmull-Rom weights of all
lanes in branch-free lane loops (when every lane's grid is clamped, the clamped rule alone;
otherwise both boundary rules computed, each lane's selected); the 16 node values of each bead's
cell, read from the grid lane by lane only when the bead has entered another cell (else kept in
the bead's record from the step before); their weighted sums in vectorised lane loops, the
operations of fields.bicubic in its order; then fields.fast_exp (branch-free, so its lane loop
vectorises) of every bead once all are interpolated, as fields.fill_viscosity
does. A chunk of at most SCALAR_BELOW swimmers runs the per-swimmer code.
"""
import math

import numba
import numpy as np
from numba import prange

from viscogym.physics.fields import _catmull_rom, _stencil, direction_at, fast_exp
from viscogym.physics.forces import cos_sin_series
from viscogym.physics.implicit import (ACCEPT_STRAIN, CHORD_BELOW, CHORD_CONTRACTION, NEWTON_MAX_ITER,
                                       NEWTON_TOL, _advance_swimmer, bdf_coefficient, new_work, newton_converged,
                                       start_step, substep_fallback)
from viscogym.physics.jit import kernel, row_barrier
from viscogym.physics.noise import next_normal
from viscogym.physics.params import COMOVING, EXPONENTIAL, GRID, UNIFORM
from viscogym.physics.sampling import NEWTON_FAILED, may_advance, take_sample

LANES = 8
"""Swimmers integrated together in one chunk (the SIMD lanes): 8 doubles = two AVX2 or one
AVX-512 register; the parallel loop runs over chunks."""
W = LANES
SCALAR_BELOW = 2
"""A chunk of at most this many swimmers runs the per-swimmer code (measured: a chunk costs about
as much as 2.5 swimmers integrated one at a time)."""

# Fields of a row record (each W lanes wide). Band row kk is record kk; bead i owns records 2i
# (its x components) and 2i + 1 (its y components), so row kk + r is always r records further on.
P = 5                  # HALF_BAND: band column P is the diagonal, 0 .. P - 1 the multipliers
RHS = 2 * P + 1        # the right-hand side, then the increment
INV = RHS + 1          # 1 / pivot
FR = INV + 1           # Newton's iterate r (x in record 2i, y in 2i + 1)
FP = FR + 1            # r_n
FV = FR + 2            # (r_n - r_{n-1}) / dt
FQ = FR + 3            # (r_{n-1} - r_{n-2}) / dt
FH = FR + 4            # the history term: BDF2 (4 r_n - r_{n-1}) / 3,
                       # BDF3 (18 r_n - 9 r_{n-1} + 2 r_{n-2}) / 11
FF = FR + 5            # conservative forces
FXI = FR + 6           # friction tensor: xx (record 2i), yy (2i + 1)
FXY = FR + 7           # friction tensor: xy (record 2i)
FETA = FR + 8          # eta / eta0 (record 2i)
FROT = FR + 9          # bond rotation j of the bending energy: cos (record 2j), sin (2j + 1)
FPH = FR + 10          # the wave phase recurrence at bond j: sin (record 2j), cos (2j + 1)
FC0 = FR + 11          # the lane's C0 (record 2j; constant through a call, copied to every bead)
FK = FR + 12           # 1.0 in the lanes whose band is restored from FS after a factorisation
FS = FR + 13           # FS .. FS + 2P: a copy of the band row (the factors of lanes on chord iterations)
FQ2 = FS + 2 * P + 1   # (r_{n-2} - r_{n-3}) / dt
FQ3 = FQ2 + 1          # (r_{n-3} - r_{n-4}) / dt
FGN = FQ3 + 1          # FGN .. FGN + 7: a grid field's 16 stencil node values of the bead's cell
                       # (rows 0, 1 in record 2i, rows 2, 3 in 2i + 1; 4 columns each), kept
                       # from step to step while the bead stays in its cell
FGK = FGN + 8          # the cell those node values belong to (record 2i; 0.0: none yet)
NR = FGK + 1           # fields of a record
RR = NR * W            # doubles of a record
BEAD = 2 * RR          # doubles of a bead (two records)
# header fields (per lane)
H_C0, H_DX, H_DY, H_ALPHA, H_FLOOR, H_XC, H_YC, H_DM, H_ACT, H_OK, H_KICK, H_COS, H_SIN, H_BAD, H_KEEP = range(15)
# a grid field's per-lane parameters, then one bead's interpolation data: its grid coordinates
# (then its cell's node indices, as floats), 4 weights along x, 4 along y, its cell, the sums
# along its stencil's rows, and whether its point is finite
H_GIDX, H_GX0, H_GY0, H_GH, H_GPER, H_GOK, H_GTX, H_GTY = range(15, 23)
H_WU = 23              # H_WU .. H_WU + 3
H_WV = H_WU + 4
H_GCELL = H_WV + 4
H_GROW = H_GCELL + 1   # H_GROW .. H_GROW + 3: the weighted sum along x of each stencil row
NH = H_GROW + 4
B0 = NH * W            # first record
PAD = P + 1            # records past the 2N rows: the band's identity padding (P) and one spare
U = np.uint64          # the index cast (an unsigned index has no negative wraparound)


@kernel
def new_buffer(n):
    return np.zeros(B0 + (2 * n + PAD) * RR)


# ----------------------------------------------------------------------------- banded algebra
@kernel
def assemble_lanes(chain, buf, c):
    """Band = c Xi + Hess(U_bond + U_bend) of every lane, the upper band only (band_factor never
    reads the lower one), each entry receiving its terms in the order of implicit.assemble_jacobian."""
    n = chain.n
    k = chain.k
    b = chain.b
    kb3 = chain.kb3
    for i in range(n):   # zero, then the friction blocks (i, i): 0.0 + c xi, as band[:] = 0; add_block
        o = B0 + i * BEAD
        for l in range(W):
            buf[U(o + P * W + l)] = 0.0 + c * buf[U(o + FXI * W + l)]
            buf[U(o + (P + 1) * W + l)] = 0.0 + c * buf[U(o + FXY * W + l)]
            buf[U(o + RR + P * W + l)] = 0.0 + c * buf[U(o + RR + FXI * W + l)]
        for cc in range(P + 2, 2 * P + 1):
            for l in range(W):
                buf[U(o + cc * W + l)] = 0.0
        for cc in range(P + 1, 2 * P + 1):
            for l in range(W):
                buf[U(o + RR + cc * W + l)] = 0.0
    for kk in range(2 * n, 2 * n + P):   # the identity padding
        o = B0 + kk * RR
        for l in range(W):
            buf[U(o + P * W + l)] = 1.0
        for cc in range(P + 1, 2 * P + 1):
            for l in range(W):
                buf[U(o + cc * W + l)] = 0.0
    for i in range(n - 1):
        o = B0 + i * BEAD
        for l in range(W):
            dx = buf[U(o + BEAD + FR * W + l)] - buf[U(o + FR * W + l)]
            dy = buf[U(o + BEAD + RR + FR * W + l)] - buf[U(o + RR + FR * W + l)]
            ln = math.sqrt(dx * dx + dy * dy)
            ux = dx / ln
            uy = dy / ln
            s = 1.0 - b / ln
            kxx = k * (ux * ux + s * (1.0 - ux * ux))
            kxy = k * (ux * uy * (1.0 - s))
            kyy = k * (uy * uy + s * (1.0 - uy * uy))
            buf[U(o + P * W + l)] += kxx                     # block (i, i)
            buf[U(o + (P + 1) * W + l)] += kxy
            buf[U(o + RR + P * W + l)] += kyy
            buf[U(o + BEAD + P * W + l)] += kxx              # block (i + 1, i + 1)
            buf[U(o + BEAD + (P + 1) * W + l)] += kxy
            buf[U(o + BEAD + RR + P * W + l)] += kyy
            buf[U(o + (P + 2) * W + l)] += -kxx              # block (i, i + 1)
            buf[U(o + (P + 3) * W + l)] += -kxy
            buf[U(o + RR + (P + 1) * W + l)] += -kxy
            buf[U(o + RR + (P + 2) * W + l)] += -kyy
    for j in range(n - 2):
        o = B0 + j * BEAD
        for l in range(W):
            cs = buf[U(o + FROT * W + l)]
            sn = buf[U(o + RR + FROT * W + l)]
            buf[U(o + P * W + l)] += kb3                     # block (j, j)
            buf[U(o + (P + 1) * W + l)] += 0.0
            buf[U(o + RR + P * W + l)] += kb3
            buf[U(o + 2 * BEAD + P * W + l)] += kb3          # block (j + 2, j + 2)
            buf[U(o + 2 * BEAD + (P + 1) * W + l)] += 0.0
            buf[U(o + 2 * BEAD + RR + P * W + l)] += kb3
            d = kb3 * (2.0 + 2.0 * cs)
            buf[U(o + BEAD + P * W + l)] += d                # block (j + 1, j + 1)
            buf[U(o + BEAD + (P + 1) * W + l)] += 0.0
            buf[U(o + BEAD + RR + P * W + l)] += d
            buf[U(o + (P + 2) * W + l)] += -kb3 * (cs + 1.0)     # block (j, j + 1): -(Q^T + I)
            buf[U(o + (P + 3) * W + l)] += -kb3 * sn
            buf[U(o + RR + (P + 1) * W + l)] += kb3 * sn
            buf[U(o + RR + (P + 2) * W + l)] += -kb3 * (cs + 1.0)
            buf[U(o + (P + 4) * W + l)] += kb3 * cs              # block (j, j + 2): Q^T
            buf[U(o + (P + 5) * W + l)] += kb3 * sn
            buf[U(o + RR + (P + 3) * W + l)] += -kb3 * sn
            buf[U(o + RR + (P + 4) * W + l)] += kb3 * cs
            buf[U(o + BEAD + (P + 2) * W + l)] += -kb3 * (1.0 + cs)   # block (j + 1, j + 2): -(I + Q^T)
            buf[U(o + BEAD + (P + 3) * W + l)] += -kb3 * sn
            buf[U(o + BEAD + RR + (P + 1) * W + l)] += kb3 * sn
            buf[U(o + BEAD + RR + (P + 2) * W + l)] += -kb3 * (1.0 + cs)


@kernel
def factor_lanes(buf, n):
    """LU-factor the 2n x 2n band of every lane in place: banded.band_factor lane by lane, its
    loops over r and cc written out so that every offset is a constant."""
    for kk in range(2 * n):
        o = B0 + kk * RR
        for l in range(W):
            buf[U(o + INV * W + l)] = 1.0 / buf[U(o + P * W + l)]
        for l in range(W):
            buf[U(o + 1 * RR + 4 * W + l)] = buf[U(o + 6 * W + l)] * buf[U(o + INV * W + l)]
        for l in range(W):
            buf[U(o + 1 * RR + 5 * W + l)] -= buf[U(o + 1 * RR + 4 * W + l)] * buf[U(o + 6 * W + l)]
        for l in range(W):
            buf[U(o + 1 * RR + 6 * W + l)] -= buf[U(o + 1 * RR + 4 * W + l)] * buf[U(o + 7 * W + l)]
        for l in range(W):
            buf[U(o + 1 * RR + 7 * W + l)] -= buf[U(o + 1 * RR + 4 * W + l)] * buf[U(o + 8 * W + l)]
        for l in range(W):
            buf[U(o + 1 * RR + 8 * W + l)] -= buf[U(o + 1 * RR + 4 * W + l)] * buf[U(o + 9 * W + l)]
        for l in range(W):
            buf[U(o + 1 * RR + 9 * W + l)] -= buf[U(o + 1 * RR + 4 * W + l)] * buf[U(o + 10 * W + l)]
        for l in range(W):
            buf[U(o + 2 * RR + 3 * W + l)] = buf[U(o + 7 * W + l)] * buf[U(o + INV * W + l)]
        for l in range(W):
            buf[U(o + 2 * RR + 5 * W + l)] -= buf[U(o + 2 * RR + 3 * W + l)] * buf[U(o + 7 * W + l)]
        for l in range(W):
            buf[U(o + 2 * RR + 6 * W + l)] -= buf[U(o + 2 * RR + 3 * W + l)] * buf[U(o + 8 * W + l)]
        for l in range(W):
            buf[U(o + 2 * RR + 7 * W + l)] -= buf[U(o + 2 * RR + 3 * W + l)] * buf[U(o + 9 * W + l)]
        for l in range(W):
            buf[U(o + 2 * RR + 8 * W + l)] -= buf[U(o + 2 * RR + 3 * W + l)] * buf[U(o + 10 * W + l)]
        for l in range(W):
            buf[U(o + 3 * RR + 2 * W + l)] = buf[U(o + 8 * W + l)] * buf[U(o + INV * W + l)]
        for l in range(W):
            buf[U(o + 3 * RR + 5 * W + l)] -= buf[U(o + 3 * RR + 2 * W + l)] * buf[U(o + 8 * W + l)]
        for l in range(W):
            buf[U(o + 3 * RR + 6 * W + l)] -= buf[U(o + 3 * RR + 2 * W + l)] * buf[U(o + 9 * W + l)]
        for l in range(W):
            buf[U(o + 3 * RR + 7 * W + l)] -= buf[U(o + 3 * RR + 2 * W + l)] * buf[U(o + 10 * W + l)]
        for l in range(W):
            buf[U(o + 4 * RR + 1 * W + l)] = buf[U(o + 9 * W + l)] * buf[U(o + INV * W + l)]
        for l in range(W):
            buf[U(o + 4 * RR + 5 * W + l)] -= buf[U(o + 4 * RR + 1 * W + l)] * buf[U(o + 9 * W + l)]
        for l in range(W):
            buf[U(o + 4 * RR + 6 * W + l)] -= buf[U(o + 4 * RR + 1 * W + l)] * buf[U(o + 10 * W + l)]
        for l in range(W):
            buf[U(o + 5 * RR + 0 * W + l)] = buf[U(o + 10 * W + l)] * buf[U(o + INV * W + l)]
        for l in range(W):
            buf[U(o + 5 * RR + 5 * W + l)] -= buf[U(o + 5 * RR + 0 * W + l)] * buf[U(o + 10 * W + l)]


@kernel
def solve_lanes(buf, n):
    """Solve with the factors of factor_lanes, the RHS column overwritten by the solution, then the
    padding rows' right-hand side zeroed (banded.band_lu_solve and implicit.newton_solve, lane by lane)."""
    for kk in range(2 * n):
        o = B0 + kk * RR
        for l in range(W):
            buf[U(o + 1 * RR + RHS * W + l)] -= buf[U(o + 1 * RR + 4 * W + l)] * buf[U(o + RHS * W + l)]
        for l in range(W):
            buf[U(o + 2 * RR + RHS * W + l)] -= buf[U(o + 2 * RR + 3 * W + l)] * buf[U(o + RHS * W + l)]
        for l in range(W):
            buf[U(o + 3 * RR + RHS * W + l)] -= buf[U(o + 3 * RR + 2 * W + l)] * buf[U(o + RHS * W + l)]
        for l in range(W):
            buf[U(o + 4 * RR + RHS * W + l)] -= buf[U(o + 4 * RR + 1 * W + l)] * buf[U(o + RHS * W + l)]
        for l in range(W):
            buf[U(o + 5 * RR + RHS * W + l)] -= buf[U(o + 5 * RR + 0 * W + l)] * buf[U(o + RHS * W + l)]
    for kk in range(2 * n - 1, -1, -1):
        o = B0 + kk * RR
        for l in range(W):
            acc = buf[U(o + RHS * W + l)]
            acc -= buf[U(o + 6 * W + l)] * buf[U(o + 1 * RR + RHS * W + l)]
            acc -= buf[U(o + 7 * W + l)] * buf[U(o + 2 * RR + RHS * W + l)]
            acc -= buf[U(o + 8 * W + l)] * buf[U(o + 3 * RR + RHS * W + l)]
            acc -= buf[U(o + 9 * W + l)] * buf[U(o + 4 * RR + RHS * W + l)]
            acc -= buf[U(o + 10 * W + l)] * buf[U(o + 5 * RR + RHS * W + l)]
            buf[U(o + RHS * W + l)] = acc / buf[U(o + P * W + l)]
    for kk in range(2 * n, 2 * n + P):
        o = B0 + kk * RR
        for l in range(W):
            buf[U(o + RHS * W + l)] = 0.0


# ----------------------------------------------------------------------------- forces, friction
@kernel
def forces_lanes(chain, buf):
    """Bond and bending forces of every lane (forces.conservative_forces with the bond rotations
    FROT given), accumulated in the same order."""
    n = chain.n
    k = chain.k
    b = chain.b
    kb3 = chain.kb3
    for kk in range(2 * n):
        o = B0 + kk * RR
        for l in range(W):
            buf[U(o + FF * W + l)] = 0.0
    for i in range(n - 1):
        o = B0 + i * BEAD
        for l in range(W):
            dx = buf[U(o + BEAD + FR * W + l)] - buf[U(o + FR * W + l)]
            dy = buf[U(o + BEAD + RR + FR * W + l)] - buf[U(o + RR + FR * W + l)]
            ln = math.sqrt(dx * dx + dy * dy)
            ext = ln - b
            g = k * ext / ln
            buf[U(o + FF * W + l)] += g * dx
            buf[U(o + RR + FF * W + l)] += g * dy
            buf[U(o + BEAD + FF * W + l)] -= g * dx
            buf[U(o + BEAD + RR + FF * W + l)] -= g * dy
    for j in range(n - 2):
        o = B0 + j * BEAD
        for l in range(W):
            c = buf[U(o + FROT * W + l)]
            s = buf[U(o + RR + FROT * W + l)]
            x0 = buf[U(o + FR * W + l)]
            y0 = buf[U(o + RR + FR * W + l)]
            x1 = buf[U(o + BEAD + FR * W + l)]
            y1 = buf[U(o + BEAD + RR + FR * W + l)]
            x2 = buf[U(o + 2 * BEAD + FR * W + l)]
            y2 = buf[U(o + 2 * BEAD + RR + FR * W + l)]
            ax = x1 - x0
            ay = y1 - y0
            ex = x2 - x1 - (c * ax - s * ay)
            ey = y2 - y1 - (s * ax + c * ay)
            gx = kb3 * ex
            gy = kb3 * ey
            qtx = c * gx + s * gy
            qty = -s * gx + c * gy
            buf[U(o + 2 * BEAD + FF * W + l)] -= gx
            buf[U(o + 2 * BEAD + RR + FF * W + l)] -= gy
            buf[U(o + BEAD + FF * W + l)] += gx + qtx
            buf[U(o + BEAD + RR + FF * W + l)] += gy + qty
            buf[U(o + FF * W + l)] -= qtx
            buf[U(o + RR + FF * W + l)] -= qty


@kernel
def residual_lanes(chain, buf, c):
    """The Newton right-hand side F - c Xi (r - hist) of every lane (implicit.newton_solve)."""
    for i in range(chain.n):
        o = B0 + i * BEAD
        for l in range(W):
            ex = buf[U(o + FR * W + l)] - buf[U(o + FH * W + l)]
            ey = buf[U(o + RR + FR * W + l)] - buf[U(o + RR + FH * W + l)]
            xi0 = buf[U(o + FXI * W + l)]
            xi1 = buf[U(o + FXY * W + l)]
            xi2 = buf[U(o + RR + FXI * W + l)]
            buf[U(o + RHS * W + l)] = buf[U(o + FF * W + l)] - c * (xi0 * ex + xi1 * ey)
            buf[U(o + RR + RHS * W + l)] = buf[U(o + RR + FF * W + l)] - c * (xi1 * ex + xi2 * ey)


@kernel(inline="always")
def _friction_bead(chain, buf, o, olo, ohi):
    """friction.friction_blocks for the bead at o, its tangent from the bead at olo to ohi."""
    xi_perp = chain.xi_perp
    d = chain.xi_par - xi_perp
    for l in range(W):
        tx = buf[U(ohi + FR * W + l)] - buf[U(olo + FR * W + l)]
        ty = buf[U(ohi + RR + FR * W + l)] - buf[U(olo + RR + FR * W + l)]
        inv = 1.0 / math.sqrt(tx * tx + ty * ty)
        tx = tx * inv
        ty = ty * inv
        eta = buf[U(o + FETA * W + l)]
        buf[U(o + FXI * W + l)] = eta * (xi_perp + d * tx * tx)
        buf[U(o + FXY * W + l)] = eta * (d * tx * ty)
        buf[U(o + RR + FXI * W + l)] = eta * (xi_perp + d * ty * ty)


@kernel
def friction_lanes(chain, buf):
    n = chain.n
    _friction_bead(chain, buf, B0, B0, B0 + BEAD)
    for i in range(1, n - 1):
        o = B0 + i * BEAD
        _friction_bead(chain, buf, o, o - BEAD, o + BEAD)
    o = B0 + (n - 1) * BEAD
    _friction_bead(chain, buf, o, o - BEAD, o)


@kernel
def rotations_lanes(chain, buf, t_new):
    """forces.bend_rotations of every lane at its time t_new[l] and C0: once per step, not per
    Newton iteration as conservative_forces recomputes them (they depend on t and C0 only)."""
    n = chain.n
    b = chain.b
    q = chain.q
    ac = chain.ac
    sd = math.sin(q * b)
    cd = math.cos(q * b)
    for l in range(W):
        ph = q * b - chain.omega * t_new[l]
        buf[U(B0 + FPH * W + l)] = math.sin(ph)
        buf[U(B0 + RR + FPH * W + l)] = math.cos(ph)
    for j in range(n - 2):
        o = B0 + j * BEAD
        for l in range(W):
            sp = buf[U(o + FPH * W + l)]
            cp = buf[U(o + RR + FPH * W + l)]
            cs, sn = cos_sin_series(b * (buf[U(o + FC0 * W + l)] + ac * sp))
            buf[U(o + FROT * W + l)] = cs
            buf[U(o + RR + FROT * W + l)] = sn
            buf[U(o + BEAD + FPH * W + l)] = sp * cd + cp * sd
            buf[U(o + BEAD + RR + FPH * W + l)] = cp * cd - sp * sd
    for j in range(n - 2):   # the large angles with libm, as _cos_sin_small does
        o = B0 + j * BEAD
        for l in range(W):
            x = b * (buf[U(o + FC0 * W + l)] + ac * buf[U(o + FPH * W + l)])
            if abs(x) >= 0.4:
                buf[U(o + FROT * W + l)] = math.cos(x)
                buf[U(o + RR + FROT * W + l)] = math.sin(x)


# ----------------------------------------------------------------------------- viscosity
@kernel(inline="always")
def _centre_lanes(buf, n, f):
    """fields.centre_of_mass of field f of every lane, into the header's XC, YC."""
    for l in range(W):
        buf[U(H_XC * W + l)] = 0.0
        buf[U(H_YC * W + l)] = 0.0
    for i in range(n):
        o = B0 + i * BEAD
        for l in range(W):
            buf[U(H_XC * W + l)] += buf[U(o + f * W + l)]
            buf[U(H_YC * W + l)] += buf[U(o + RR + f * W + l)]
    for l in range(W):
        buf[U(H_XC * W + l)] = buf[U(H_XC * W + l)] / n
        buf[U(H_YC * W + l)] = buf[U(H_YC * W + l)] / n


@kernel(inline="always")
def _catmull_rom_lanes(buf, hw):
    """_catmull_rom's weights of every lane's fraction in header field hw, into hw .. hw + 3."""
    for l in range(W):
        w0, w1, w2, w3 = _catmull_rom(buf[U(hw * W + l)])
        buf[U((hw + 0) * W + l)] = w0
        buf[U((hw + 1) * W + l)] = w1
        buf[U((hw + 2) * W + l)] = w2
        buf[U((hw + 3) * W + l)] = w3


@kernel(inline="always")
def _grid_axis_lanes(buf, n, hg, hw):
    """One axis of fields.bicubic in every lane, at the finite grid coordinate in header field hg:
    _grid_coordinate's node index (into hg, as a float; both boundary rules computed, the lane's
    selected) and _catmull_rom's weights of its fraction (into hw .. hw + 3). The same
    floating-point operations as the scalar code, in lane loops without a branch (each one is
    unrolled and packed into vector instructions)."""
    for l in range(W):
        g = buf[U(hg * W + l)]
        gp = g - n * math.floor(g / n)          # periodic
        gc = min(max(g, 0.0), n - 1.0)          # clamped
        gg = gp if buf[U(H_GPER * W + l)] != 0.0 else gc
        i = min(math.floor(gg), n - 1)
        buf[U(hg * W + l)] = float(i)
        buf[U(hw * W + l)] = gg - i             # the fraction u, for the weights below
    _catmull_rom_lanes(buf, hw)


@kernel(inline="always")
def _grid_axis_clamped_lanes(buf, n, hg, hw):
    """:func:`_grid_axis_lanes` when every lane's grid is clamped: the clamped rule alone (the same
    operations, without the periodic rule's division)."""
    for l in range(W):
        g = buf[U(hg * W + l)]
        gc = min(max(g, 0.0), n - 1.0)
        i = min(math.floor(gc), n - 1)
        buf[U(hg * W + l)] = float(i)
        buf[U(hw * W + l)] = gc - i             # the fraction u, for the weights below
    _catmull_rom_lanes(buf, hw)


@kernel(inline="always")
def _load_cell(buf, o, l, values, i, j, periodic):
    """The 16 stencil node values of lane l's cell (node indices i, j of the grid ``values``) into
    bead o's FGN fields, taken as fields.bicubic takes them (fields._stencil)."""
    ny, nx = values.shape
    rows = _stencil(j, ny, periodic)
    c0, c1, c2, c3 = _stencil(i, nx, periodic)
    for k in range(4):
        f = o + (k // 2) * RR + (FGN + 4 * (k % 2)) * W + l
        r = rows[k]
        buf[U(f)] = values[r, c0]
        buf[U(f + W)] = values[r, c1]
        buf[U(f + 2 * W)] = values[r, c2]
        buf[U(f + 3 * W)] = values[r, c3]


@kernel(inline="always")
def _row_sum_lanes(buf, hrow, a):
    """Header field hrow = the x weights' sum over the 4 node values from buffer offset a (one
    stencil row; a small lane loop, so it vectorises)."""
    for l in range(W):
        buf[U(hrow * W + l)] = (buf[U(H_WU * W + l)] * buf[U(a + l)]
                                + buf[U((H_WU + 1) * W + l)] * buf[U(a + W + l)]
                                + buf[U((H_WU + 2) * W + l)] * buf[U(a + 2 * W + l)]
                                + buf[U((H_WU + 3) * W + l)] * buf[U(a + 3 * W + l)])


@kernel
def _grid_viscosity_lanes(n, field, bis, buf):
    """fields.fast_exp(fields.grid_log_viscosity) at every bead of every lane. Per bead: the grid
    coordinates, node indices and weights of all lanes in lane loops without a branch (they
    vectorise; the same operations as fields.bicubic; the clamped rule alone when every lane is
    clamped); the 16 node values of the bead's cell, read from the grid only in the lanes where
    the bead has entered another cell since the last step (a bead crosses a cell in tens of steps),
    else kept in the bead's FGN fields; their sum in _bicubic_sum's order in a lane loop (it
    vectorises: every operand is in the buffer); then fast_exp of every bead (NaN at a non-finite
    point)."""
    grids = field.grids
    _, ny, nx = grids.shape
    clamped = True
    for l in range(W):
        fp = field.params[bis[l]]
        buf[U(H_GIDX * W + l)] = float(fp.grid)
        buf[U(H_GX0 * W + l)] = fp.x0
        buf[U(H_GY0 * W + l)] = fp.y0
        buf[U(H_GH * W + l)] = fp.h
        buf[U(H_GPER * W + l)] = 1.0 if fp.periodic != 0 else 0.0
        clamped = clamped and fp.periodic == 0
    for i in range(n):
        o = B0 + i * BEAD
        for l in range(W):
            h = buf[U(H_GH * W + l)]
            gx = (buf[U(o + FR * W + l)] - buf[U(H_GX0 * W + l)]) / h
            gy = (buf[U(o + RR + FR * W + l)] - buf[U(H_GY0 * W + l)]) / h
            ok = math.isfinite(gx) & math.isfinite(gy)   # bicubic's NaN at a non-finite point
            buf[U(H_GOK * W + l)] = 1.0 if ok else 0.0
            buf[U(H_GTX * W + l)] = gx if ok else 0.0
            buf[U(H_GTY * W + l)] = gy if ok else 0.0
        if clamped:
            _grid_axis_clamped_lanes(buf, nx, H_GTX, H_WU)
            _grid_axis_clamped_lanes(buf, ny, H_GTY, H_WV)
        else:
            _grid_axis_lanes(buf, nx, H_GTX, H_WU)
            _grid_axis_lanes(buf, ny, H_GTY, H_WV)
        moved = 0
        for l in range(W):   # the cell: 1 + (i + 1) + (nx + 1) ((j + 1) + (ny + 1) g), i and j >= -1
            cell = 1.0 + (buf[U(H_GTX * W + l)] + 1.0) + (nx + 1.0) * (
                (buf[U(H_GTY * W + l)] + 1.0) + (ny + 1.0) * buf[U(H_GIDX * W + l)])
            buf[U(H_GCELL * W + l)] = cell
            moved += cell != buf[U(o + FGK * W + l)]
        if moved:
            for l in range(W):
                if buf[U(H_GCELL * W + l)] != buf[U(o + FGK * W + l)]:
                    _load_cell(buf, o, l, grids[int(buf[U(H_GIDX * W + l)])], int(buf[U(H_GTX * W + l)]),
                               int(buf[U(H_GTY * W + l)]), buf[U(H_GPER * W + l)] != 0.0)
                    buf[U(o + FGK * W + l)] = buf[U(H_GCELL * W + l)]
        _row_sum_lanes(buf, H_GROW, o + FGN * W)   # _bicubic_sum: each stencil row's sum along x,
        _row_sum_lanes(buf, H_GROW + 1, o + (FGN + 4) * W)
        _row_sum_lanes(buf, H_GROW + 2, o + RR + FGN * W)
        _row_sum_lanes(buf, H_GROW + 3, o + RR + (FGN + 4) * W)
        for l in range(W):   # ... and the rows' sum along y
            s = (buf[U(H_WV * W + l)] * buf[U(H_GROW * W + l)]
                 + buf[U((H_WV + 1) * W + l)] * buf[U((H_GROW + 1) * W + l)]
                 + buf[U((H_WV + 2) * W + l)] * buf[U((H_GROW + 2) * W + l)]
                 + buf[U((H_WV + 3) * W + l)] * buf[U((H_GROW + 3) * W + l)])
            buf[U(o + FETA * W + l)] = s if buf[U(H_GOK * W + l)] != 0.0 else math.nan
    for i in range(n):   # ln eta -> eta
        o = B0 + i * BEAD
        for l in range(W):
            buf[U(o + FETA * W + l)] = fast_exp(buf[U(o + FETA * W + l)])
        row_barrier()


@kernel
def viscosity_lanes(chain, kind, field, bis, t_new, buf):
    """fields.fill_viscosity of every lane at Newton's iterate (here the extrapolated configuration)."""
    n = chain.n
    if kind == GRID:
        _grid_viscosity_lanes(n, field, bis, buf)
        return
    if kind == UNIFORM:
        for i in range(n):
            o = B0 + i * BEAD
            for l in range(W):
                buf[U(o + FETA * W + l)] = 1.0
            row_barrier()
        return
    for l in range(W):
        fp = field.params[bis[l]]
        dx, dy = direction_at(fp, t_new[l])
        buf[U(H_DX * W + l)] = dx
        buf[U(H_DY * W + l)] = dy
        buf[U(H_ALPHA * W + l)] = fp.alpha
        buf[U(H_FLOOR * W + l)] = fp.floor
    if kind == COMOVING:
        _centre_lanes(buf, n, FR)
    for i in range(n):
        o = B0 + i * BEAD
        for l in range(W):
            dx = buf[U(H_DX * W + l)]
            dy = buf[U(H_DY * W + l)]
            alpha = buf[U(H_ALPHA * W + l)]
            s = buf[U(o + FR * W + l)] * dx + buf[U(o + RR + FR * W + l)] * dy
            if kind == COMOVING:
                eta = 1.0 + alpha * (s - (buf[U(H_XC * W + l)] * dx + buf[U(H_YC * W + l)] * dy))
            elif kind == EXPONENTIAL:
                eta = np.exp(alpha * s)
            else:
                eta = max(buf[U(H_FLOOR * W + l)], 1.0 + alpha * s)
            buf[U(o + FETA * W + l)] = eta
        row_barrier()


# ----------------------------------------------------------------------------- Newton
@kernel
def bad_pivots_lanes(buf, n):
    """The header's BAD = 1.0 in the lanes with a zero or non-finite pivot."""
    for l in range(W):
        buf[U(H_BAD * W + l)] = 0.0
    for kk in range(2 * n):
        o = B0 + kk * RR
        for l in range(W):
            piv = buf[U(o + P * W + l)]
            was = buf[U(H_BAD * W + l)]
            buf[U(H_BAD * W + l)] = 1.0 if piv == 0.0 or abs(piv) == math.inf or piv != piv else was  # noqa: PLR0124


@kernel
def save_band_lanes(buf, n):
    """Copy every lane's band (the factors) into the FS fields of its rows, and the header's KEEP
    flags into every row's FK."""
    for kk in range(2 * n + P):
        o = B0 + kk * RR
        for l in range(W):
            buf[U(o + FK * W + l)] = buf[U(H_KEEP * W + l)]
        for cc in range(2 * P + 1):
            for l in range(W):
                buf[U(o + (FS + cc) * W + l)] = buf[U(o + cc * W + l)]
        row_barrier()


@kernel
def restore_band_lanes(buf, n):
    """Put back the saved factors of the lanes flagged in FK."""
    for kk in range(2 * n + P):
        o = B0 + kk * RR
        for cc in range(2 * P + 1):
            for l in range(W):
                x = buf[U(o + cc * W + l)]
                saved = buf[U(o + (FS + cc) * W + l)]   # both loaded first: a select, not a branch
                buf[U(o + cc * W + l)] = saved if buf[U(o + FK * W + l)] != 0.0 else x
        row_barrier()


@kernel
def newton_lanes(chain, buf, c, tol, on_estimate, live, its):
    """implicit.newton_solve in every lane with live[l] (from the guess in FR; the friction held
    fixed), each lane with its own chord decisions and stopping test (implicit.newton_converged);
    its[l] = iterations used, or -1 on failure."""
    n = chain.n
    b = chain.b
    act = np.zeros(W, dtype=np.bool_)
    refac = np.zeros(W, dtype=np.bool_)
    dmax = np.full(W, math.inf)
    dprev = np.full(W, math.inf)
    n_act = 0
    for l in range(W):
        its[l] = -1
        act[l] = live[l]
        n_act += live[l]
    for it in range(NEWTON_MAX_ITER):
        if n_act == 0:
            break
        forces_lanes(chain, buf)
        residual_lanes(chain, buf, c)
        n_ref = 0
        for l in range(W):
            refac[l] = act[l] and (dmax[l] > CHORD_BELOW * b or dmax[l] > CHORD_CONTRACTION * dprev[l])
            n_ref += refac[l]
        if n_ref > 0:
            partial = n_ref < n_act
            if partial:    # lanes on chord iterations keep their factors
                for l in range(W):
                    buf[U(H_KEEP * W + l)] = 1.0 if act[l] and not refac[l] else 0.0
                save_band_lanes(buf, n)
            assemble_lanes(chain, buf, c)
            factor_lanes(buf, n)
            bad_pivots_lanes(buf, n)
            for l in range(W):
                if refac[l] and buf[U(H_BAD * W + l)] != 0.0:   # banded.band_factor's failure
                    act[l] = False
                    n_act -= 1
            if partial:
                restore_band_lanes(buf, n)
        solve_lanes(buf, n)
        for l in range(W):
            dprev[l] = dmax[l]
            buf[U(H_DM * W + l)] = 0.0
            buf[U(H_ACT * W + l)] = 1.0 if act[l] else 0.0
        for kk in range(2 * n):
            o = B0 + kk * RR
            for l in range(W):
                d = buf[U(o + RHS * W + l)]
                x = buf[U(o + FR * W + l)]
                buf[U(o + FR * W + l)] = x + d if buf[U(H_ACT * W + l)] != 0.0 else x
            row_barrier()
        for i in range(n):
            o = B0 + i * BEAD
            for l in range(W):
                buf[U(H_DM * W + l)] = max(buf[U(H_DM * W + l)], abs(buf[U(o + RHS * W + l)]),
                                           abs(buf[U(o + RR + RHS * W + l)]))
            row_barrier()
        for l in range(W):
            if act[l]:
                dmax[l] = buf[U(H_DM * W + l)]
                if not math.isfinite(dmax[l]):
                    act[l] = False
                    n_act -= 1
                elif newton_converged(it, dmax[l], dprev[l], tol, on_estimate):
                    its[l] = it + 1
                    act[l] = False
                    n_act -= 1


@kernel
def strained_lanes(chain, buf, bad):
    """bad[l] |= a bond of lane l is strained beyond ACCEPT_STRAIN or turned from r_n by more than a
    right angle (implicit._accept; a lane's first step after a reset, where bonds may turn, is a
    start step, taken by the scalar code)."""
    b = chain.b
    for l in range(W):
        buf[U(H_BAD * W + l)] = 0.0
    for i in range(chain.n - 1):
        o = B0 + i * BEAD
        for l in range(W):
            dx = buf[U(o + BEAD + FR * W + l)] - buf[U(o + FR * W + l)]
            dy = buf[U(o + BEAD + RR + FR * W + l)] - buf[U(o + RR + FR * W + l)]
            ox = buf[U(o + BEAD + FP * W + l)] - buf[U(o + FP * W + l)]
            oy = buf[U(o + BEAD + RR + FP * W + l)] - buf[U(o + RR + FP * W + l)]
            strained = abs(math.sqrt(dx * dx + dy * dy) - b) > ACCEPT_STRAIN * b
            turned = dx * ox + dy * oy < 0.0
            was = buf[U(H_BAD * W + l)]
            buf[U(H_BAD * W + l)] = 1.0 if strained or turned else was
    for l in range(W):
        bad[l] = bad[l] or buf[U(H_BAD * W + l)] != 0.0


# ----------------------------------------------------------------------------- one step
@kernel
def step_lanes(chain, kind, field, bis, buf, live, left, t_new, dt, order, tol, its, subs, w, pl):
    """implicit.bdf_step of ``order`` in every lane with live[l], to its time t_new[l], and
    implicit.start_step, lane by lane with the scalar code, instead in the lanes with start steps
    left[l] > 0; its[l], subs[l] as they return them; a lane's state (FP, FV, FQ, FQ2, FQ3) changes
    only if its[l] >= 0."""
    n = chain.n
    newton = np.zeros(W, dtype=np.bool_)
    for l in range(W):
        newton[l] = live[l] and left[l] == 0
    for kk in range(2 * n):   # friction at the extrapolated configuration; history term
        o = B0 + kk * RR
        for l in range(W):
            p = buf[U(o + FP * W + l)]
            v = buf[U(o + FV * W + l)]
            q = buf[U(o + FQ * W + l)]
            if order == 3:   # quadratic extrapolation
                buf[U(o + FR * W + l)] = p + dt * (2.0 * v - q)
                buf[U(o + FH * W + l)] = p + dt * (7.0 * v - 2.0 * q) / 11.0
            else:            # linear extrapolation
                buf[U(o + FR * W + l)] = p + dt * v
                buf[U(o + FH * W + l)] = p + dt * v / 3.0
        row_barrier()
    viscosity_lanes(chain, kind, field, bis, t_new, buf)
    friction_lanes(chain, buf)
    if order == 3:
        for kk in range(2 * n):   # quartic predictor
            o = B0 + kk * RR
            for l in range(W):
                p = buf[U(o + FP * W + l)]
                v = buf[U(o + FV * W + l)]
                q = buf[U(o + FQ * W + l)]
                q2 = buf[U(o + FQ2 * W + l)]
                q3 = buf[U(o + FQ3 * W + l)]
                buf[U(o + FR * W + l)] = p + dt * (4.0 * v - 6.0 * q + 4.0 * q2 - q3)
            row_barrier()
    else:
        for kk in range(2 * n):   # quadratic predictor
            o = B0 + kk * RR
            for l in range(W):
                buf[U(o + FR * W + l)] += dt * (buf[U(o + FV * W + l)] - buf[U(o + FQ * W + l)])
            row_barrier()
    c = bdf_coefficient(order, dt)
    rotations_lanes(chain, buf, t_new)
    newton_lanes(chain, buf, c, tol, order == 3, newton, its)
    bad = np.zeros(W, dtype=np.bool_)
    for l in range(W):
        bad[l] = its[l] < 0
    strained_lanes(chain, buf, bad)
    for l in range(W):
        subs[l] = 0
        if newton[l] and bad[l]:   # the substep fallback, lane by lane with the scalar code
            for i in range(n):
                pl[i, 0] = buf[U(B0 + i * BEAD + FP * W + l)]
                pl[i, 1] = buf[U(B0 + i * BEAD + RR + FP * W + l)]
            fp = field.params[bis[l]]
            its[l], subs[l] = substep_fallback(chain, kind, fp, field.grids[fp.grid], pl, t_new[l],
                                               buf[U(H_C0 * W + l)], dt, tol, w, False)
            for i in range(n):
                buf[U(B0 + i * BEAD + FR * W + l)] = w.pos[i, 0]
                buf[U(B0 + i * BEAD + RR + FR * W + l)] = w.pos[i, 1]
        buf[U(H_OK * W + l)] = 1.0 if newton[l] and its[l] >= 0 else 0.0
        if live[l] and left[l] > 0:
            start_lane(chain, kind, field, bis[l], buf, l, t_new[l], dt, tol, its, subs, w, left[l])
    for kk in range(2 * n):   # commit the lanes that stepped
        o = B0 + kk * RR
        for l in range(W):
            ok = buf[U(H_OK * W + l)] != 0.0
            x = buf[U(o + FR * W + l)]
            p = buf[U(o + FP * W + l)]
            v = buf[U(o + FV * W + l)]
            q = buf[U(o + FQ * W + l)]
            q2 = buf[U(o + FQ2 * W + l)]
            q3 = buf[U(o + FQ3 * W + l)]
            buf[U(o + FQ3 * W + l)] = q2 if ok else q3
            buf[U(o + FQ2 * W + l)] = q if ok else q2
            buf[U(o + FQ * W + l)] = v if ok else q
            buf[U(o + FV * W + l)] = (x - p) / dt if ok else v
            buf[U(o + FP * W + l)] = x if ok else p
        row_barrier()


LANE_STATE = (FP, FV, FQ, FQ2, FQ3)
"""The record fields of a lane's state: r_n and its four velocity histories (implicit.State's)."""


@kernel
def start_lane(chain, kind, field, bi, buf, l, t_new, dt, tol, its, subs, w, left):
    """implicit.start_step of lane l (swimmer bi), with the scalar code on copies of its state,
    written back (its commit is the scalar one: H_OK stays 0)."""
    n = chain.n
    st = np.empty((5, n, 2))
    for m in range(5):
        for i in range(n):
            st[m, i, 0] = buf[U(B0 + i * BEAD + LANE_STATE[m] * W + l)]
            st[m, i, 1] = buf[U(B0 + i * BEAD + RR + LANE_STATE[m] * W + l)]
    fp = field.params[bi]
    c0 = buf[U(H_C0 * W + l)]
    its[l], subs[l] = start_step(chain, kind, fp, field.grids[fp.grid], st[0], st[1], st[2], st[3], st[4], t_new, c0,
                                 dt, tol, w, False, left)
    if its[l] >= 0:
        for m in range(5):
            for i in range(n):
                buf[U(B0 + i * BEAD + LANE_STATE[m] * W + l)] = st[m, i, 0]
                buf[U(B0 + i * BEAD + RR + LANE_STATE[m] * W + l)] = st[m, i, 1]


@kernel(inline="always")
def _rotate_lane(buf, f, c, s, k):
    """noise._rotate of one bead's vector at buffer offset f (x there, y one record on) in one
    lane, if k (a select: both values computed)."""
    vx = buf[U(f)]
    vy = buf[U(f + RR)]
    buf[U(f)] = c * vx - s * vy if k else vx
    buf[U(f + RR)] = s * vx + c * vy if k else vy


@kernel
def kick_lanes(chain, noise, rng, bis, kicked, dt, buf):
    """noise.rotational_kick of every lane with kicked[l] (from its stream rng[bis[l]])."""
    if not noise.rotational_diffusion > 0.0:
        return
    n = chain.n
    for l in range(W):
        if kicked[l]:
            angle = math.sqrt(2.0 * noise.rotational_diffusion * dt) * next_normal(rng, bis[l])
            buf[U(H_COS * W + l)] = math.cos(angle)
            buf[U(H_SIN * W + l)] = math.sin(angle)
            buf[U(H_KICK * W + l)] = 1.0
        else:
            buf[U(H_KICK * W + l)] = 0.0
    _centre_lanes(buf, n, FP)
    for i in range(n):
        o = B0 + i * BEAD
        for l in range(W):
            k = buf[U(H_KICK * W + l)] != 0.0
            c = buf[U(H_COS * W + l)]
            s = buf[U(H_SIN * W + l)]
            xc = buf[U(H_XC * W + l)]
            yc = buf[U(H_YC * W + l)]
            px = buf[U(o + FP * W + l)]
            py = buf[U(o + RR + FP * W + l)]
            x, y = px - xc, py - yc
            buf[U(o + FP * W + l)] = xc + c * x - s * y if k else px
            buf[U(o + RR + FP * W + l)] = yc + s * x + c * y if k else py
            _rotate_lane(buf, o + FV * W + l, c, s, k)
            _rotate_lane(buf, o + FQ * W + l, c, s, k)
            _rotate_lane(buf, o + FQ2 * W + l, c, s, k)
            _rotate_lane(buf, o + FQ3 * W + l, c, s, k)
        row_barrier()


# ----------------------------------------------------------------------------- a chunk, a call
@kernel
def _advance_chunk(chain, field, noise, steps, state, rec, idx, start):
    """Swimmers idx[start : start + W] (fewer at the end) through the whole call."""
    n = chain.n
    dt = steps.dt
    tol = NEWTON_TOL * chain.b
    count = min(W, idx.shape[0] - start)
    buf = new_buffer(n)
    w = new_work(n)
    pl = np.empty((n, 2))
    bis = np.empty(W, dtype=np.int64)
    live = np.zeros(W, dtype=np.bool_)
    left = np.zeros(W, dtype=np.int64)   # start steps each lane has left (implicit.start_step)
    k0 = np.zeros(W, dtype=np.int64)
    done = np.zeros(W, dtype=np.int64)
    t_new = np.zeros(W)
    its = np.zeros(W, dtype=np.int64)
    subs = np.zeros(W, dtype=np.int64)
    for l in range(W):   # lanes past the last swimmer repeat it (harmless values, never stored)
        bi = idx[start + min(l, count - 1)]
        bis[l] = bi
        live[l] = l < count
        k0[l] = round(state.t[bi] / dt)
        left[l] = state.start[bi]
        buf[U(H_C0 * W + l)] = state.c0[bi]
        for i in range(n):
            o = B0 + i * BEAD
            buf[U(o + FC0 * W + l)] = state.c0[bi]
            buf[U(o + FP * W + l)] = state.pos[bi, i, 0]
            buf[U(o + RR + FP * W + l)] = state.pos[bi, i, 1]
            buf[U(o + FV * W + l)] = state.vel[bi, i, 0]
            buf[U(o + RR + FV * W + l)] = state.vel[bi, i, 1]
            buf[U(o + FQ * W + l)] = state.vel_prev[bi, i, 0]
            buf[U(o + RR + FQ * W + l)] = state.vel_prev[bi, i, 1]
            buf[U(o + FQ2 * W + l)] = state.vel_prev2[bi, i, 0]
            buf[U(o + RR + FQ2 * W + l)] = state.vel_prev2[bi, i, 1]
            buf[U(o + FQ3 * W + l)] = state.vel_prev3[bi, i, 0]
            buf[U(o + RR + FQ3 * W + l)] = state.vel_prev3[bi, i, 1]
    n_live = count
    for si in range(steps.n_samples):
        for _ in range(steps.steps_per_sample):
            if n_live == 0:
                break
            for l in range(W):
                t_new[l] = (k0[l] + done[l] + 1) * dt
            step_lanes(chain, field.kind, field, bis, buf, live, left, t_new, dt, steps.order, tol, its, subs, w, pl)
            for l in range(W):
                if live[l]:
                    bi = bis[l]
                    rec.substeps[bi] += subs[l]
                    if its[l] < 0:
                        rec.status[bi] = NEWTON_FAILED
                        live[l] = False
                        n_live -= 1
                    else:
                        done[l] += 1
                        left[l] = max(left[l] - 1, 0)
                        rec.newton_iters[bi] += its[l]
            kick_lanes(chain, noise, state.rng, bis, live, dt, buf)
        for l in range(W):
            if live[l]:
                for i in range(n):
                    o = B0 + i * BEAD
                    pl[i, 0] = buf[U(o + FP * W + l)]
                    pl[i, 1] = buf[U(o + RR + FP * W + l)]
                if not take_sample(chain, field, pl, (k0[l] + done[l]) * dt, state, rec, bis[l], si):
                    live[l] = False
                    n_live -= 1
        if n_live == 0:
            break
    for l in range(count):
        bi = bis[l]
        for i in range(n):
            o = B0 + i * BEAD
            state.pos[bi, i, 0] = buf[U(o + FP * W + l)]
            state.pos[bi, i, 1] = buf[U(o + RR + FP * W + l)]
            state.vel[bi, i, 0] = buf[U(o + FV * W + l)]
            state.vel[bi, i, 1] = buf[U(o + RR + FV * W + l)]
            state.vel_prev[bi, i, 0] = buf[U(o + FQ * W + l)]
            state.vel_prev[bi, i, 1] = buf[U(o + RR + FQ * W + l)]
            state.vel_prev2[bi, i, 0] = buf[U(o + FQ2 * W + l)]
            state.vel_prev2[bi, i, 1] = buf[U(o + RR + FQ2 * W + l)]
            state.vel_prev3[bi, i, 0] = buf[U(o + FQ3 * W + l)]
            state.vel_prev3[bi, i, 1] = buf[U(o + RR + FQ3 * W + l)]
        state.t[bi] = (k0[l] + done[l]) * dt
        state.start[bi] = left[l]


@kernel
def _runnable(field, state, rec):
    """Indices of the swimmers that may advance (sampling.may_advance, which sets a status)."""
    nb = state.pos.shape[0]
    idx = np.empty(nb, dtype=np.int64)
    m = 0
    for bi in range(nb):
        if may_advance(field, state, rec, bi):
            idx[m] = bi
            m += 1
    return idx[:m]


@kernel
def _advance_part(chain, field, noise, steps, state, rec, idx, start):
    """Chunk idx[start : start + W]; one with at most SCALAR_BELOW swimmers is stepped one swimmer
    at a time by the per-swimmer code instead (the same results; empty lanes would cost more)."""
    count = min(W, idx.shape[0] - start)
    if count <= SCALAR_BELOW:
        for l in range(count):
            _advance_swimmer(chain, field, noise, steps, state, rec, idx[start + l], False)
    else:
        _advance_chunk(chain, field, noise, steps, state, rec, idx, start)


@kernel(parallel=True)
def _batched_parallel(chain, field, noise, steps, state, rec):
    idx = _runnable(field, state, rec)
    for ci in prange((idx.shape[0] + W - 1) // W):
        _advance_part(chain, field, noise, steps, state, rec, idx, ci * W)


@kernel
def _batched_serial(chain, field, noise, steps, state, rec):
    idx = _runnable(field, state, rec)
    for ci in range((idx.shape[0] + W - 1) // W):
        _advance_part(chain, field, noise, steps, state, rec, idx, ci * W)


def _with_slp(dispatcher):
    """Call ``dispatcher`` with LLVM's SLP vectoriser on for whatever it compiles (numba's
    default leaves it off; the lane loops need it). It only affects code generation, never the
    results: SLP does not reassociate floating point without fast-math."""
    def call(chain, field, noise, steps, state, rec):
        old = numba.config.SLP_VECTORIZE
        numba.config.SLP_VECTORIZE = 1
        try:
            return dispatcher(chain, field, noise, steps, state, rec)
        finally:
            numba.config.SLP_VECTORIZE = old
    call.__name__ = dispatcher.__name__.lstrip("_")
    call.dispatcher = dispatcher
    return call


batched_advance = _with_slp(_batched_parallel)
"""Same contract as implicit.implicit_advance, W swimmers per chunk, parallel over chunks."""
batched_advance_serial = _with_slp(_batched_serial)
"""implicit.implicit_advance_serial's contract: chunks one after another in this thread."""
