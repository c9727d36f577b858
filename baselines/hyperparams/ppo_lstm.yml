# RecurrentPPO (sb3-contrib; RL Zoo calls it ppo_lstm) hyperparameters of the viscogym baselines, one
# section per env id, in RL Baselines3 Zoo's layout: `python -m baselines.train --algo ppo_lstm --env ID`.
# The keys are those of hyperparams/ppo.yml (documented at its top), with the policy MlpLstmPolicy
# and its policy_kwargs (lstm_hidden_size, n_lstm_layers, shared_lstm, enable_critic_lstm, net_arch:
# the layers after the LSTM). In RecurrentPPO n_steps is also the longest stretch of an episode that
# one gradient step backpropagates through (the rollout's sequences, cut at episode starts); the LSTM
# state itself runs on across rollouts, and a checkpoint saves it with the episode-start flags of the
# rollout in flight (bit-exact resume). Evaluation carries the state beat to beat and restarts it per
# swimmer at its episode start (baselines.policies.SB3Agent), deterministic actions.

# No compass (see the section of hyperparams/ppo.yml): the LSTM is the memory, on the raw egocentric
# observation (6 values). No action_bias: on ViscotaxisRandomGradient-v0 RecurrentPPO learned from
# the raw observation without it (1.770 +- 0.151 at 300k beats, baselines/README.md) and did worse
# with it (1.291 +- 0.332, with other features too).
# Trained to the stop rule, every seed at its first chance (96 rows, 393,216 beats, 334-357 s at about
# 1100-1200 beats/s, load 1.1-1.4): the 20,480-beat agents of the overloaded machine were at passive level.
ViscotaxisEgocentric-v0:
  n_envs: 64
  n_timesteps: 1966080      # the upper limit (28 min at 1176 beats/s: above the 20 min aimed at; no seed came near it)
  policy: MlpLstmPolicy
  frame_stack: 1
  policy_kwargs:
    lstm_hidden_size: 64
    n_lstm_layers: 1
    enable_critic_lstm: true
    shared_lstm: false
    net_arch: [64]
    log_std_init: -1.0
  n_steps: 64               # per swimmer and rollout: 4096 beats per update, sequences of up to 64 beats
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
    n_timesteps: 8192
