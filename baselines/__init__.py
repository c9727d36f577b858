"""Baselines for the viscogym environments: passive, heuristic steering, a sensing heuristic and PPO.

- :mod:`baselines.policies`: the policies, behind one small interface (:class:`~baselines.policies.Policy`);
- :mod:`baselines.train`: PPO training (stable-baselines3 on the native vector env) with checkpoints,
  resume, a progress bar, learning curves and version metadata;
- :mod:`baselines.compare`: every policy on the same seeded episodes, tables (CSV) and plots (PNG).

Run from the repository root: ``python -m baselines.train ...``, ``python -m baselines.compare ...``
(see ``baselines/README.md``).
"""
