# PPO hyperparameters for ViscotaxisRandomGradient-v0 (RL-Zoo-style keys; python -m baselines.train).
# The gradient direction is drawn per episode and is seen only through the viscosity sensed along the
# path, so the policy needs memory: here the last frame_stack observations (SB3's VecFrameStack on
# the adapter), with the features of baselines/wrappers.py. Measurements behind each choice:
# baselines/README.md ("Choices").
ViscotaxisRandomGradient-v0:
  algo: ppo
  n_envs: 64
  n_timesteps: 600000
  policy: MlpPolicy
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  vf_coef: 0.5
  max_grad_norm: 0.5
  eta_rate: 10.0           # observe 10 (eta_t - eta_{t-1}), the rate of change of the sensed viscosity
  egocentric: true         # (turn of the last beat, rate, ln eta) instead of (cos, sin, ln eta, rate)
  frame_stack: 16          # the last 16 of those
  action_bias: -0.5        # initial mean action: breaks the left-right symmetry (see baselines/train.py)
  torch_threads: 1
  checkpoint_every: 20000
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -1.0
  budget:                  # python -m baselines.compare --budget: 8 frames learn faster, 16 end higher
    n_timesteps: 200000
    frame_stack: 8
