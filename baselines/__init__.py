"""Baselines for the viscogym environments: passive, heuristic steering, a sensing heuristic and PPO.

- :mod:`baselines.policies`: the hand-made policies, behind one small interface
  (:class:`~baselines.steering.Policy`), and :class:`~baselines.policies.SB3Agent`, a trained model
  with the hyperparameters it was trained with;
- :mod:`baselines.wrappers`: the VecEnv wrapper stack of a hyperparameter section
  (:func:`~baselines.wrappers.make_vec_env`: SB3VecEnv -> VecMonitor -> sensed features ->
  VecFrameStack), used by training and by the evaluation of trained agents alike;
- :mod:`baselines.train`: training (stable-baselines3 PPO on the native vector env) with
  checkpoints and a bit-exact resume, a lock per run directory, a progress bar, learning curves
  and version metadata; hyperparameters in ``hyperparams/<algo>.yml``, one section per env id
  (RL Baselines3 Zoo's layout);
- :mod:`baselines.checkpoint`: trained models and checkpoints loaded without unpickling (only their
  tensors, the model rebuilt from the project's JSON config), and the state a resume needs;
- :mod:`baselines.evaluation`: seeded evaluation episodes and their metrics;
- :mod:`baselines.compare`: every policy on the same seeded episodes, tables (CSV) and plots (PNG).

Shipped with the package (found next to these modules, from any working directory):
``hyperparams/ppo.yml``, the trained agents ``trained/<env-id>/seed<k>.{zip,json,csv}`` and the
reference results ``results/`` (see ``baselines/README.md``). Run from any directory:
``python -m baselines.train ...``, ``python -m baselines.compare ...``; outputs go to ``runs/``
and ``out/`` under the current directory unless told otherwise.
"""
