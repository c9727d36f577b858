"""What the integrators record while they step (numba): polarity angle, centre of mass, health.

Status codes (``Record.status``): OK while running, NON_FINITE (a NaN or inf position),
BOND_STRAIN (a bond strained beyond STRAIN_LIMIT: the chain tore), NEWTON_FAILED (the implicit
step failed even in substeps), VISCOSITY_RANGE (a bead where |ln eta / eta0| > LOG_ETA_RUN_LIMIT,
which only the exponential field reaches: beyond it the overdamped step loses its accuracy, and far
beyond it eta underflows to 0), POSITION_RANGE (a bead beyond |x| or |y| = POSITION_RUN_LIMIT).
:func:`run_range_status` is the one check of both ranges, for the chain and for the orientation
model. The reasons users read are in :mod:`viscogym.simulation.errors`.
"""
import math

from viscogym.physics.fields import centre_of_mass, log_viscosity_at
from viscogym.physics.jit import kernel
from viscogym.physics.params import EXPONENTIAL, LOG_ETA_RUN_LIMIT, POSITION_RUN_LIMIT

OK, NON_FINITE, BOND_STRAIN, NEWTON_FAILED, VISCOSITY_RANGE, POSITION_RANGE = 0, 1, 2, 3, 4, 5
SKIPPED = -1
"""Status of a swimmer masked out of one kernel call (the kernels step only status OK)."""
STRAIN_LIMIT = 0.25
"""|l - b| / b beyond which the chain is considered torn."""
@kernel(inline="always")
def polarity_angle(pos, theta_prev):
    """Angle of P = r_0 - r_{N-1} from +x, unwrapped to the branch nearest theta_prev (radians)."""
    n = pos.shape[0]
    a = math.atan2(pos[0, 1] - pos[n - 1, 1], pos[0, 0] - pos[n - 1, 0])
    return a + 2.0 * math.pi * round((theta_prev - a) / (2.0 * math.pi))


@kernel
def chain_status(pos, b):
    """(OK, NON_FINITE or BOND_STRAIN, largest |l - b| / b) for one flagellum."""
    worst = 0.0
    for i in range(pos.shape[0] - 1):
        dx = pos[i + 1, 0] - pos[i, 0]
        dy = pos[i + 1, 1] - pos[i, 1]
        ln = math.sqrt(dx * dx + dy * dy)
        if not math.isfinite(ln):
            return NON_FINITE, math.inf
        worst = max(worst, abs(ln - b) / b)
    return (BOND_STRAIN if worst > STRAIN_LIMIT else OK), worst


@kernel
def viscosity_in_range(field, bi, t, pos):
    """Whether |ln eta / eta0| <= LOG_ETA_RUN_LIMIT at every bead of swimmer bi at time t (only the
    exponential field can leave that range: the linear one is floored, the comoving one bounded, a
    grid's values are checked when it is made)."""
    if field.kind != EXPONENTIAL:
        return True
    for i in range(pos.shape[0]):
        if not abs(log_viscosity_at(field, bi, t, pos[i, 0], pos[i, 1])) <= LOG_ETA_RUN_LIMIT:
            return False
    return True


@kernel
def run_range_status(field, bi, t, pos):
    """OK if every bead (rows of ``pos``, L) of swimmer bi at time t is within the position range
    (|x|, |y| <= POSITION_RUN_LIMIT) and the viscosity range (:func:`viscosity_in_range`), else
    POSITION_RANGE or VISCOSITY_RANGE."""
    for i in range(pos.shape[0]):
        if not (abs(pos[i, 0]) <= POSITION_RUN_LIMIT and abs(pos[i, 1]) <= POSITION_RUN_LIMIT):
            return POSITION_RANGE
    return OK if viscosity_in_range(field, bi, t, pos) else VISCOSITY_RANGE


@kernel
def may_advance(field, state, rec, bi):
    """Whether swimmer bi is running and starts inside the position and viscosity ranges (else its
    status says why)."""
    if rec.status[bi] != OK:
        return False
    if not positions_finite(state.pos[bi]):
        rec.status[bi] = NON_FINITE
        return False
    st = run_range_status(field, bi, state.t[bi], state.pos[bi])
    if st != OK:
        rec.status[bi] = st
        return False
    return True


@kernel
def positions_finite(pos):
    """Whether every bead position of one flagellum is finite."""
    for i in range(pos.shape[0]):
        if not (math.isfinite(pos[i, 0]) and math.isfinite(pos[i, 1])):
            return False
    return True


@kernel
def take_sample(chain, field, pos, t, state, rec, bi, si):
    """Record sample si of swimmer bi at time t (angle, centre of mass, running maximum strain) and
    keep its unwrapped angle in ``state.theta``; False (and ``rec.status`` set) if the swimmer failed."""
    st, worst = chain_status(pos, chain.b)
    rec.max_strain[bi] = max(rec.max_strain[bi], worst)
    if st == OK:
        st = run_range_status(field, bi, t, pos)
    if st != OK:
        rec.status[bi] = st
        return False
    th = polarity_angle(pos, state.theta[bi])
    xc, yc = centre_of_mass(pos)
    rec.theta[bi, si] = th
    rec.com[bi, si, 0] = xc
    rec.com[bi, si, 1] = yc
    state.theta[bi] = th
    return True


@kernel
def beat_summary(field, t, theta_s, com_s, status, idx, out):
    """The beat just sampled, per swimmer i = idx[j]: out[j] = (mean theta over the beat's samples,
    cos and sin of it, x and y of the last centre of mass, ln eta / eta0 there at the time t[i] of
    that sample, ok), ok = 1 when
    the swimmer is running and every value is finite (then the rest is meaningful)."""
    n_s = theta_s.shape[1]
    for j in range(idx.shape[0]):
        i = idx[j]
        acc = 0.0
        for k in range(n_s):
            acc += theta_s[i, k]
        th = acc / n_s
        cx = com_s[i, n_s - 1, 0]
        cy = com_s[i, n_s - 1, 1]
        ok = status[i] == OK and math.isfinite(th + cx + cy)
        out[j, 0] = th
        out[j, 1] = math.cos(th)
        out[j, 2] = math.sin(th)
        out[j, 3] = cx
        out[j, 4] = cy
        out[j, 5] = log_viscosity_at(field, i, t[i], cx, cy) if ok else 0.0
        out[j, 6] = 1.0 if ok else 0.0


SUMMARY_COLUMNS = ("theta", "cos", "sin", "x", "y", "log_eta", "ok")
"""The columns of :func:`beat_summary`'s output, in order."""
