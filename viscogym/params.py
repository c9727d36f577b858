"""Derived physical parameters of a scene (units: L = 1, tau = 1, xi_perp = 1 per length at eta0)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .scene import Scene

FIELD_KINDS = {"uniform": 0, "comoving": 1, "linear": 2, "exponential": 3}


@dataclass(frozen=True)
class Physics:
    n: int              # beads
    b: float            # bond rest length, L = (N-1) b = 1
    omega: float        # 2 pi / tau
    q: float            # 2 pi / lambda, 1/L
    ac: float           # curvature amplitude, 1/L
    c0: float           # mean spontaneous curvature, 1/L
    kappa: float        # bending rigidity, xi_perp L^4 / tau
    k: float            # bond spring constant, xi_perp L / tau  (force / length)
    xi_perp: float      # perpendicular friction per bead at eta0, xi_perp L
    xi_par: float       # parallel friction per bead at eta0
    mass: float         # bead mass, xi_perp L tau (verlet only)
    field_kind: int     # FIELD_KINDS code
    alpha: float        # field gradient, 1/L
    direction: tuple[float, float]
    floor: float

    @classmethod
    def from_scene(cls, scene: Scene) -> "Physics":
        f, fld = scene.flagellum, scene.field
        b = 1.0 / (f.beads - 1)
        omega = 2.0 * math.pi
        kappa = omega / f.sp4                      # Sp^4 = L^4 xi_perp omega / kappa
        k = kappa / (f.stiffness * b * b)          # kappa / L = stiffness * k b^2
        xi_perp = b
        return cls(n=f.beads, b=b, omega=omega, q=2.0 * math.pi / f.wavelength, ac=f.amplitude,
                   c0=f.c0, kappa=kappa, k=k, xi_perp=xi_perp, xi_par=xi_perp / f.friction_ratio,
                   mass=f.mass * xi_perp, field_kind=FIELD_KINDS[fld.kind], alpha=fld.alpha,
                   direction=(math.cos(fld.direction), math.sin(fld.direction)), floor=fld.floor)

    def field_array(self) -> np.ndarray:
        """[alpha, dx, dy, floor] as the kernels take it."""
        return np.array([self.alpha, self.direction[0], self.direction[1], self.floor])

    def verlet_dt_bound(self, eta_max: float = 1.0) -> float:
        """Largest stable explicit step, tau: 1/omega_max of the stiffest mode (half the linear limit).

        omega_max^2 <= (4 k + 16 kappa / b^3) / m bounds the bond and bending spectrum of the chain.
        The exact friction step has no bound of its own.
        """
        return math.sqrt(self.mass / (4.0 * self.k + 16.0 * self.kappa / self.b**3))
