# PPO hyperparameters for RL Baselines3 Zoo, one section per viscogym id, in the zoo's own format
# (every key is one the zoo reads; policy_kwargs is the zoo's string). Train and replay with:
#
#   python -m rl_zoo3.train --algo ppo --env Viscotaxis-v0 --gym-packages viscogym \
#       --conf-file baselines/zoo/ppo.yml
#   python -m rl_zoo3.enjoy --algo ppo --env Viscotaxis-v0 --gym-packages viscogym -f logs/ --no-render
#
# The values are those of baselines/hyperparams/ppo.yml (the project's trainer, which steps the
# native vector env in one compiled call per beat); the zoo builds n_envs single envs in a
# DummyVecEnv instead, so it trains the same policy more slowly. The project's own keys of that file
# (eta_rate, egocentric, action_bias, torch_threads, checkpoint_every, budget) have no zoo equivalent
# and are left out: the zoo agents see the raw observations (frame-stacked where memory is needed).
# One step is one beat; n_timesteps counts beats over all envs.

Viscotaxis-v0: &viscotaxis
  n_envs: 16
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  n_steps: 256              # 16 x 256 = 4096 beats per update, as the project's trainer
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"

ViscotaxisNoisy-v0:
  <<: *viscotaxis

ViscotaxisPaper-v0:          # the passive benchmark: the comoving field pays no reward (a smoke target)
  <<: *viscotaxis
  n_timesteps: !!float 2e4

ViscotaxisRandomGradient-v0: &memory
  <<: *viscotaxis
  n_timesteps: !!float 6e5
  frame_stack: 16            # the gradient is seen only through the viscosity along the path

ViscotaxisEgocentric-v0:
  <<: *memory

ViscotaxisLandscape-v0:
  <<: *memory
