"""viscogym: a beating flagellum (bead-spring chain, resistive-force theory) in viscosity gradients."""

__version__ = "0.1.0"

from viscogym.envs import registration  # noqa: E402,F401  (registers the Gymnasium environments)
