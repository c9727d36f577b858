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
#   stop            the stop rule, {window: 0.1, tolerance: 0.01, min_rows: 10}: training ends when the
#                   mean training return of the last `window` of the timesteps is within `tolerance`
#                   of the `window` before, each holding `min_rows` curve rows (baselines/stopping.py);
#                   n_timesteps is then the budget's upper limit
#   budget          a sub-section of overrides applied by `python -m baselines.train --budget` and
#                   `python -m baselines.compare --budget` (a small, fast training run)
#   pretrain        {n_timesteps: K, stop: <rule, optional>}: first train the same network on the
#                   orientation model (env_kwargs model: spp, about 100x cheaper per beat) for at most K
#                   beats in <run-dir>/pretrain, then on the bead chain from its weights (a fresh
#                   optimizer); both phases resume, the metadata records both (none here yet)
#
# The wrapper stack built from a section (baselines.wrappers.make_vec_env, for training and for
# the evaluation of the trained agents alike):
#   SB3VecEnv(env id, n_envs) -> VecMonitor -> VecSensedFeatures (if eta_rate) -> VecFrameStack (if frame_stack > 1)
# The shipped agents baselines/trained/<env-id>/seed<k>.zip were trained with these sections;
# their seed<k>.json records the section as train.py read it (a test checks they agree).

Viscotaxis-v0:
  n_envs: 64
  n_timesteps: 4915200      # the budget's upper limit: the stop rule ends the run (at 393,216 beats for seeds 0-2)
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
  checkpoint_every: 163840
  stop: {window: 0.1, tolerance: 0.01, min_rows: 10}
  budget:                  # python -m baselines.train --budget / python -m baselines.compare --budget
    n_timesteps: 60000

# The gradient direction is drawn per episode and is seen only through the viscosity sensed along
# the path, so the policy needs memory: here the last frame_stack observations (SB3's VecFrameStack
# on the adapter), with the features of baselines/wrappers.py.
ViscotaxisRandomGradient-v0:
  n_envs: 64
  n_timesteps: 4915200      # the budget's upper limit: the stop rule ends the run (at 606,208-1,216,512 beats)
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
  checkpoint_every: 163840
  stop: {window: 0.1, tolerance: 0.01, min_rows: 10}
  budget:                  # python -m baselines.compare --budget: 8 frames learn faster, 16 end higher
    n_timesteps: 200000
    frame_stack: 8

# Viscotaxis-v0 with rotational noise (D_r = 0.00447 / tau, Pe = 2 at the start) and the same compass
# observation (cos theta, sin theta, ln eta): the task of Viscotaxis-v0 plus kicks to correct, so its
# settings unchanged (no memory needed: the heading is observed every beat). Trained to the stop rule:
# all three seeds met it at its first chance (96 rows, 393,216 beats, 99-116 s at load 2.4-2.7 with
# other work on the machine): 4.443, 4.436, 4.439 on the 100 evaluation episodes against the compass
# heuristic's 4.467 (0.994 of it; the 40,960-beat agents of the overloaded machine had 3.92-4.16).
ViscotaxisNoisy-v0:
  n_envs: 64
  n_timesteps: 4915200      # the budget's upper limit: the stop rule ends the run (at 393,216 beats for seeds 0-2)
  policy: MlpPolicy
  frame_stack: 1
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
  torch_threads: 1
  checkpoint_every: 163840
  stop: {window: 0.1, tolerance: 0.01, min_rows: 10}
  budget:
    n_timesteps: 20480

# No compass: the observation is what a cell could sense (the 4 changes of ln eta at the quarters of
# the last beat in per cent, the action applied, the body turn of the beat), the gradient direction
# random per episode. The heading relative to the gradient follows from how the climb changes while
# turning, so the policy needs memory: the last frame_stack observations (SB3's VecFrameStack),
# here of the env's own observation (no eta_rate features: they need the compass observation).
# Trained to the stop rule: rollouts of 256 beats per swimmer (16,384 beats an update) in minibatches
# of 512, 320 gradient steps an update where the 64-beat rollouts gave 40 (an outside run with SB3's
# defaults, 16 envs x 2048 steps in minibatches of 64, had beaten the 80k-beat agent of the 64-beat
# settings). All three seeds met the rule at its first chance (96 rows, 1,572,864 beats; 317-385 s
# at 4100-5000 beats/s, load 1.7-2.9 with other work on the machine): 4.452, 4.452 and 4.465 on the
# 100 evaluation episodes, 0.980 of the oracle's 4.547.
ViscotaxisEgocentric-v0:
  n_envs: 64
  n_timesteps: 4915200      # the budget's upper limit: the stop rule ends the run (at 1,572,864 beats here)
  policy: MlpPolicy
  frame_stack: 8            # 8 x 6 = 48 inputs: ViscotaxisRandomGradient-v0's 8 stacked egocentric features learned fastest
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -1.0
  n_steps: 256              # 16,384 beats per update
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  vf_coef: 0.5
  max_grad_norm: 0.5
  # viscogym's own keys
  action_bias: -0.5         # as ViscotaxisRandomGradient-v0: left and right are symmetric, the bias breaks it
  torch_threads: 1
  checkpoint_every: 163840
  stop: {window: 0.1, tolerance: 0.01, min_rows: 10}
  budget:
    n_timesteps: 40960

# A new landscape of 8 Gaussian patches of ln eta per episode (local maxima), the compass observation,
# 300 beats; reward the climb in ln eta plus 1 on reaching the top region, which ends the episode. The
# local gradient is seen only through the viscosity sensed along the path, so the policy needs memory:
# the last 8 egocentric features of baselines/wrappers.py (turn, rate, ln eta), as in the budget run of
# ViscotaxisRandomGradient-v0. Trained to the stop rule: 471,040, 532,480 and 503,808 beats (150-183 s at
# about 2900 beats/s, load 0.8-3.0): 1.420, 1.584, 1.523 on the 100 evaluation episodes (top reached
# 38-46/100), below the landscape climber's 1.861 (64/100) with overlapping intervals: converged PPO
# with an 8-beat memory does not learn the climber's escape from a circled peak (it needs 50-100 beats).
ViscotaxisLandscape-v0:
  n_envs: 64
  n_timesteps: 4915200      # the budget's upper limit: the stop rule ends the run (at 471,040-532,480 beats)
  policy: MlpPolicy
  frame_stack: 8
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
  eta_rate: 10.0            # observe 10 (eta_t - eta_{t-1})
  egocentric: true          # (turn of the last beat, rate, ln eta): the task is symmetric under rotations
  action_bias: -0.5         # as ViscotaxisRandomGradient-v0: breaks the left-right symmetry
  torch_threads: 1
  checkpoint_every: 163840
  stop: {window: 0.1, tolerance: 0.01, min_rows: 10}
  budget:
    n_timesteps: 61440
