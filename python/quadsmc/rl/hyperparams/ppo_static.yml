# The shipped `ppo_rotors` and `ppo_attitude` policies' hyperparameters: ppo.yml as it was
# before the policy's memory (a static MLP policy of the observation). Kept so those policies'
# records stay reproducible (`quadsmc train --hyperparams ppo_static`).
#
# PPO hyperparameters for QuadSMC-v0 in rl-zoo3's format (keyed by env id; `policy_kwargs` and
# `normalize` as Python literals in strings, as rl-zoo3 writes them). `quadsmc train` reads
# this file; the tasks' env arguments (rl-zoo3's --env-kwargs) are in quadsmc.rl.train.TASKS.
# Versioned with the shipped policies: a change here is a change of their training record.
# 16 envs x 1024 steps per update and minibatches of 256 (640 gradient steps per 16 k samples):
# 64 envs x 128 with minibatches of 2048 (40 per 8 k) ran faster per sample but learnt so
# little per sample that 2 M steps in 15 min never took off from the ground.
QuadSMC-v0:
  n_envs: 16
  n_timesteps: !!float 1e7
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.99}"
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
