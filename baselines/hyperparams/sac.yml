# SAC hyperparameters of the viscogym baselines (stable-baselines3's SAC, off-policy, continuous
# actions), one section per env id, in RL Baselines3 Zoo's layout; `python -m baselines.train --algo sac
# --env ID` reads the section of ID. The keys are the zoo's (n_envs, n_timesteps, policy, frame_stack,
# policy_kwargs, and SAC's own: learning_rate, buffer_size, learning_starts, batch_size, tau, gamma,
# train_freq, gradient_steps, ent_coef) and viscogym's own, as documented at the top of ppo.yml
# (eta_rate, egocentric, action_bias is PPO's only, torch_threads, checkpoint_every, stop, budget).
#
# Each section observes what the task's PPO section observes (the same wrapper stack:
# frame_stack, eta_rate, egocentric), so the rows compare algorithms, not observations. The
# settings are a first choice, not a search: 16 swimmers per env step, 4 gradient steps of 256
# transitions per env step (one update per 4 transitions), a replay buffer of 300,000 transitions,
# 5,000 random transitions first; SB3's defaults otherwise (auto-tuned entropy coefficient).
# A learning-curve row spans 4096 beats (row_every, the trainer's default for SAC: its rollouts are one
# env step, and rows of single episodes made the stop rule fire on noise).
# Every checkpoint holds the replay buffer (about 300,000 x (2 x obs + 3) float32 values).

Viscotaxis-v0:
  n_envs: 16
  n_timesteps: 491520
  policy: MlpPolicy
  frame_stack: 1
  policy_kwargs:
    net_arch: [64, 64]
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 4
  ent_coef: auto
  torch_threads: 1
  checkpoint_every: 49152
  stop: {window: 0.1, tolerance: 0.01, min_rows: 10}
  budget: {n_timesteps: 49152}

ViscotaxisRandomGradient-v0:
  n_envs: 16
  n_timesteps: 491520
  policy: MlpPolicy
  frame_stack: 16
  policy_kwargs:
    net_arch: [64, 64]
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 4
  ent_coef: auto
  eta_rate: 10.0
  egocentric: true
  torch_threads: 1
  checkpoint_every: 49152
  stop: {window: 0.1, tolerance: 0.01, min_rows: 10}
  budget: {n_timesteps: 49152}

ViscotaxisNoisy-v0:
  n_envs: 16
  n_timesteps: 491520
  policy: MlpPolicy
  frame_stack: 1
  policy_kwargs:
    net_arch: [64, 64]
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 4
  ent_coef: auto
  torch_threads: 1
  checkpoint_every: 49152
  stop: {window: 0.1, tolerance: 0.01, min_rows: 10}
  budget: {n_timesteps: 49152}

ViscotaxisEgocentric-v0:
  n_envs: 16
  n_timesteps: 491520
  policy: MlpPolicy
  frame_stack: 8
  policy_kwargs:
    net_arch: [64, 64]
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 4
  ent_coef: auto
  torch_threads: 1
  checkpoint_every: 49152
  stop: {window: 0.1, tolerance: 0.01, min_rows: 10}
  budget: {n_timesteps: 49152}

ViscotaxisLandscape-v0:
  n_envs: 16
  n_timesteps: 491520
  policy: MlpPolicy
  frame_stack: 8
  policy_kwargs:
    net_arch: [64, 64]
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 4
  ent_coef: auto
  eta_rate: 10.0
  egocentric: true
  torch_threads: 1
  checkpoint_every: 49152
  stop: {window: 0.1, tolerance: 0.01, min_rows: 10}
  budget: {n_timesteps: 49152}
