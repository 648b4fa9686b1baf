# SAC hyperparameters for QuadSMC-v0 in rl-zoo3's format (see ppo.yml).
QuadSMC-v0:
  n_envs: 16
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 7.3e-4
  buffer_size: 1000000
  batch_size: 256
  gamma: 0.99
  tau: 0.02
  train_freq: 1
  gradient_steps: 2
  learning_starts: 10000
  ent_coef: 'auto'
  policy_kwargs: "dict(log_std_init=-3.0, net_arch=[256, 256])"
