# PPO hyperparameters for Viscotaxis-v0 (RL-Zoo-style keys; python -m baselines.train reads them).
Viscotaxis-v0:
  algo: ppo
  n_envs: 64               # swimmers of the native vector env, stepped in one compiled call
  n_timesteps: 300000      # beats (env steps summed over the swimmers)
  policy: MlpPolicy
  n_steps: 64              # per swimmer and rollout: 4096 beats per update
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  vf_coef: 0.5
  max_grad_norm: 0.5
  frame_stack: 1
  torch_threads: 1
  checkpoint_every: 20000
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -1.0
  budget:                  # python -m baselines.train --budget / python -m baselines.compare --budget
    n_timesteps: 60000
