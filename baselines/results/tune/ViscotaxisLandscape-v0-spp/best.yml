# the best of 20 trials of python -m baselines.tune: trial 16, mean return 1.8124 on 64 episodes from reset seed 500000
n_envs: 64
n_timesteps: 300000
policy: MlpPolicy
frame_stack: 4
policy_kwargs:
  net_arch:
  - 128
  - 128
  log_std_init: -1.0
n_steps: 64
batch_size: 256
n_epochs: 10
gamma: 0.995
gae_lambda: 0.95
learning_rate: 0.00010087545439909905
ent_coef: 0.00014116901785622972
clip_range: 0.2
vf_coef: 0.5
max_grad_norm: 0.5
eta_rate: 10.0
egocentric: true
action_bias: -0.5
torch_threads: 1
checkpoint_every: 163840
stop:
  window: 0.1
  tolerance: 0.01
  min_rows: 10
env_kwargs:
  model: spp
algo: ppo
