"""The flagellum's kernel parameters and the steps per beat of a run (units: L = 1, tau = 1,
xi_perp = 1 per length at eta0). Reads a scene's values only (no import of the schema), so that the
schema's own checks can ask for the steps per beat."""
from __future__ import annotations

import math

from viscogym.physics.params import Chain


def chain_from_scene(scene, omega: float = 2.0 * math.pi, kappa: float | None = None,
                     xi_scale: float = 1.0) -> Chain:
    """The flagellum of ``scene`` (a Scene). By default tau = 1 (omega = 2 pi) and kappa from Sp^4 =
    L^4 xi_perp omega / kappa; ``omega``, ``kappa`` and ``xi_scale`` (friction multiplier) give
    the same flagellum in other physical units (the bond spring follows kappa through
    ``flagellum.stiffness``: kappa / L = stiffness k b^2)."""
    f = scene.flagellum
    b = 1.0 / (f.beads - 1)
    if kappa is None:
        kappa = omega / f.sp4
    xi_perp = b
    return Chain(n=f.beads, b=b, omega=omega, q=2.0 * math.pi / f.wavelength, ac=f.amplitude,
                 k=kappa / (f.stiffness * b * b), kappa=kappa, kb3=kappa / b**3,
                 xi_perp=xi_perp * xi_scale, xi_par=xi_perp / f.friction_ratio * xi_scale,
                 mass=f.mass * xi_perp)


def verlet_dt_bound(chain: Chain) -> float:
    """Largest stable explicit step, tau: 1/omega_max of the stiffest mode (half the linear limit).

    omega_max^2 <= (4 k + 16 kappa / b^3) / m bounds the bond and bending spectrum of the chain.
    The exact friction step has no bound of its own.
    """
    return math.sqrt(chain.mass / (4.0 * chain.k + 16.0 * chain.kappa / chain.b**3))


IMPLICIT_DEFAULT_STEPS = {2: 128, 3: 96}
"""Steps per beat of the implicit integrator by default, per BDF order. At a constant C0, Omega1 is
within 0.5 % (BDF2 at 128) and 0.01 % (BDF3 at 96) of converged at N = 20..100. Under an agent's
random actions (C0 changed every beat), after 100 beats the centre misses a converged run by a
median 0.13 % of the distance at both defaults (BDF3 at 64: 0.30 %, at 128: 0.03 %); see
docs/numerics.md."""


def steps_per_beat(scene, chain: Chain | None = None) -> int:
    """The steps per beat a run of ``scene`` takes: ``integrator.steps_per_beat``, or the
    integrator's default (verlet: twice the stability minimum 1 / verlet_dt_bound; implicit:
    IMPLICIT_DEFAULT_STEPS of its order), rounded up to a multiple of ``run.samples_per_beat`` so that every
    recorded sample falls on a step. Not checked against the verlet bound (Swimmers does that)."""
    steps = scene.integrator.steps_per_beat
    if steps is None and scene.integrator.kind == "verlet":
        steps = 2 * math.ceil(1.0 / verlet_dt_bound(chain or chain_from_scene(scene)))
    elif steps is None:
        steps = IMPLICIT_DEFAULT_STEPS[scene.bdf_order]
    spb = scene.run.samples_per_beat
    return spb * math.ceil(steps / spb)
