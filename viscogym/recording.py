"""What the integrators record while they step (numba): polarity angle, centre of mass, health.

Status codes: 0 running, 1 non-finite position, 2 bond strain above the limit,
3 Newton failure of the implicit step.
"""
import math

from numba import njit

from .fields import centre_of_mass

OK, NON_FINITE, BOND_STRAIN, NEWTON_FAILED = 0, 1, 2, 3
STATUS_REASONS = {NON_FINITE: "non-finite bead position (NaN or inf)",
                  BOND_STRAIN: "bond strain above the limit",
                  NEWTON_FAILED: "the implicit step's Newton iteration did not converge to an "
                                 "unstretched chain, even in 64 substeps (raise integrator.steps_per_beat)"}
STRAIN_LIMIT = 0.25  # |l - b| / b beyond which the chain is considered torn


@njit(cache=True, inline="always")
def polarity_angle(pos, theta_prev):
    """Angle of P = r_0 - r_{N-1} from +x, unwrapped to the branch nearest theta_prev (radians)."""
    n = pos.shape[0]
    a = math.atan2(pos[0, 1] - pos[n - 1, 1], pos[0, 0] - pos[n - 1, 0])
    return a + 2.0 * math.pi * round((theta_prev - a) / (2.0 * math.pi))


@njit(cache=True)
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


@njit(cache=True)
def record(pos, b, theta, out_theta, out_com, max_strain, bi, si):
    """Store the sample si of swimmer bi and its running maximum bond strain;
    returns (status, unwrapped theta)."""
    st, worst = chain_status(pos, b)
    max_strain[bi] = max(max_strain[bi], worst)
    if st != OK:
        return st, theta[bi]
    th = polarity_angle(pos, theta[bi])
    xc, yc = centre_of_mass(pos)
    out_theta[bi, si] = th
    out_com[bi, si, 0] = xc
    out_com[bi, si, 1] = yc
    return OK, th


@njit(cache=True)
def take_sample(pos, b, theta, out_theta, out_com, max_strain, status, bi, si):
    """record() sample si of swimmer bi and keep its unwrapped theta; False (and the status set)
    if the swimmer has failed and must stop."""
    st, th = record(pos, b, theta, out_theta, out_com, max_strain, bi, si)
    if st != OK:
        status[bi] = st
        return False
    theta[bi] = th
    return True
