# PPO hyperparameters of the viscogym baselines, one section per env id, in RL Baselines3 Zoo's
# layout (hyperparams/<algo>.yml keyed by env id). `python -m baselines.train --env ID` reads the
# section of ID (`--set key=value` overrides one key, YAML syntax; `--config FILE` reads another
# file of the same layout). The measurements behind each choice: baselines/README.md ("Choices").
#
# RL Zoo's keys, with the zoo's meaning:
#   n_envs          swimmers of the native vector env, stepped in one compiled call per beat
#   n_timesteps     beats (env steps summed over the swimmers)
#   policy          the SB3 policy class
#   frame_stack     SB3's VecFrameStack(n_stack) around the env (1: no stacking)
#   policy_kwargs   the policy's keyword arguments. The zoo writes them as a string it evaluates,
#                   "dict(net_arch=[64, 64], log_std_init=-1.0)"; it also accepts a YAML mapping
#                   as is, which is the spelling here (baselines.train reads the mapping; an
#                   activation_fn is spelled tanh / relu / elu)
#   n_steps, batch_size, n_epochs, gamma, gae_lambda, learning_rate (a number, or "lin_<x>"
#   for a linear decay from x to 0, as in the zoo), ent_coef, clip_range, vf_coef,
#   max_grad_norm   arguments of stable_baselines3.PPO
#
# viscogym's own keys (RL Zoo does not know them; they follow the zoo's keys in each section):
#   eta_rate        if set: observe the features of baselines/wrappers.py (VecSensedFeatures,
#                   between VecMonitor and VecFrameStack, the place of the zoo's vec_env_wrapper)
#                   with the rate of change of the sensed viscosity, eta_rate * (eta_t - eta_{t-1})
#   egocentric      with eta_rate: features (turn of the last beat, rate, ln eta) instead of
#                   (cos theta, sin theta, ln eta, rate)
#   action_bias     initial mean action (the bias of the policy's action layer), 0 if absent
#   torch_threads   torch threads during training (default 1)
#   checkpoint_every  timesteps between checkpoints of the run directory (default 20000)
#   env_kwargs      keyword arguments of the env (gym.make_vec), e.g. {max_beats: 20}; none here
#                   (the zoo takes them on its command line, --env-kwargs)
#   budget          a sub-section of overrides applied by `python -m baselines.train --budget` and
#                   `python -m baselines.compare --budget` (a small, fast training run)
#
# The wrapper stack built from a section (baselines.wrappers.make_vec_env, for training and for
# the evaluation of the trained agents alike):
#   SB3VecEnv(env id, n_envs) -> VecMonitor -> VecSensedFeatures (if eta_rate) -> VecFrameStack (if frame_stack > 1)
# The shipped agents baselines/trained/<env-id>/seed<k>.zip were trained with these sections;
# their seed<k>.json records the section as train.py read it (a test checks they agree).

Viscotaxis-v0:
  n_envs: 64
  n_timesteps: 300000
  policy: MlpPolicy
  frame_stack: 1
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -1.0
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
  # viscogym's own keys
  torch_threads: 1
  checkpoint_every: 20000
  budget:                  # python -m baselines.train --budget / python -m baselines.compare --budget
    n_timesteps: 60000

# The gradient direction is drawn per episode and is seen only through the viscosity sensed along
# the path, so the policy needs memory: here the last frame_stack observations (SB3's VecFrameStack
# on the adapter), with the features of baselines/wrappers.py.
ViscotaxisRandomGradient-v0:
  n_envs: 64
  n_timesteps: 600000
  policy: MlpPolicy
  frame_stack: 16          # the last 16 of the features below
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -1.0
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
  # viscogym's own keys
  eta_rate: 10.0           # observe 10 (eta_t - eta_{t-1}), the rate of change of the sensed viscosity
  egocentric: true         # (turn of the last beat, rate, ln eta) instead of (cos, sin, ln eta, rate)
  action_bias: -0.5        # initial mean action: breaks the left-right symmetry (see baselines/train.py)
  torch_threads: 1
  checkpoint_every: 20000
  budget:                  # python -m baselines.compare --budget: 8 frames learn faster, 16 end higher
    n_timesteps: 200000
    frame_stack: 8
