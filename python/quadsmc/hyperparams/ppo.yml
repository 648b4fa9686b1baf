# PPO hyperparameters for QuadSMC-v0 in rl-zoo3's format (keyed by env id; `policy_kwargs` and
# `normalize` as Python literals in strings, as rl-zoo3 writes them). `quadsmc train` reads
# this file; the tasks' env arguments (rl-zoo3's --env-kwargs) are in quadsmc.train.TASKS.
# Versioned with the shipped policies: a change here is a change of their training record.
QuadSMC-v0:
  # 64 envs: one Python step drives 64 native envs, sharing SB3's per-step overhead and the
  # net's forward pass among them.
  n_envs: 64
  n_timesteps: !!float 6e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.99}"
  n_steps: 128
  batch_size: 2048
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
