# PPO on Viscotaxis-v0 at the highest training throughput on 2 cores: the calibrated orientation
# model instead of the bead chain (env_kwargs model: spp), and a PPO update that costs less per
# beat: 256 swimmers x 16 beats = 4096 beats per rollout as in ppo.yml, 5 epochs of one minibatch
# of 4096 instead of 10 epochs of four of 1024, torch on both threads. Same layout and keys as
# ppo.yml (RL Zoo's, keyed by env id):
#
#   python -m baselines.train --env Viscotaxis-v0 --config baselines/hyperparams/ppo_throughput.yml
#
# It learns less per beat than ppo.yml's section and about as much per second; the shipped agents
# were trained with ppo.yml. The measured beats/s of both: baselines/README.md ("Timings and
# throughput").
Viscotaxis-v0:
  n_envs: 256
  n_timesteps: 4915200      # the budget's upper limit, as ppo.yml's: the stop rule ends the run
  policy: MlpPolicy
  frame_stack: 1
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -1.0
  n_steps: 16              # per swimmer and rollout: 4096 beats per update
  batch_size: 4096
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  vf_coef: 0.5
  max_grad_norm: 0.5
  # viscogym's own keys
  torch_threads: 2
  checkpoint_every: 163840
  stop: {window: 0.1, tolerance: 0.01, min_rows: 10}
  env_kwargs:
    model: spp
  budget:
    n_timesteps: 60000
