"""How a simulation reports failure: the exception, the warning, and the reason of each status."""
from __future__ import annotations

from viscogym.physics.params import POSITION_RUN_LIMIT
from viscogym.physics.sampling import (BOND_STRAIN, LOG_ETA_RUN_LIMIT, NEWTON_FAILED, NON_FINITE, OK, POSITION_RANGE,
                                       STRAIN_LIMIT, VISCOSITY_RANGE)

STATUS_REASONS = {
    OK: "running",
    NON_FINITE: "non-finite bead position (NaN or inf)",
    BOND_STRAIN: f"bond strain above the limit ({STRAIN_LIMIT:.0%} of b)",
    NEWTON_FAILED: "the implicit step's Newton iteration did not converge to an unstretched chain, "
                   "even in 64 substeps (raise integrator.steps_per_beat)",
    VISCOSITY_RANGE: f"the swimmer reached |ln(eta/eta0)| > {LOG_ETA_RUN_LIMIT:g} (exponential field), beyond "
                     "the range the integrators are accurate in (a smaller field.alpha, or a shorter run)",
    POSITION_RANGE: f"a bead left |x|, |y| <= {POSITION_RUN_LIMIT:g} L, beyond which the bead spacing nears "
                    "round-off (a start nearer the origin, or a shorter run)",
}
"""Sampling status code -> the reason users read."""


def status_reason(code: int) -> str:
    """The reason of a status code (see :data:`STATUS_REASONS`)."""
    return STATUS_REASONS.get(int(code), f"status {int(code)}")


class SubdividedStepWarning(RuntimeWarning):
    """The implicit integrator retook some steps as substeps (it says how many)."""


class SimulationDiverged(RuntimeError):
    """The integration failed; ``beat`` and ``reason`` say when and why, ``swimmers`` which ones."""

    def __init__(self, beat: float, reason: str, swimmers):
        self.beat, self.reason, self.swimmers = beat, reason, [int(i) for i in swimmers]
        super().__init__(f"simulation diverged in beat {beat:.0f} (swimmers {self.swimmers}): {reason}")
