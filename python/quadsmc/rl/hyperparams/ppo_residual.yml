# PPO hyperparameters for the residual action mode (quadsmc train --action-mode residual
# --hyperparams ppo_residual): ppo.yml's rollout and network, with what a correction to a good
# controller needs. The base (the rotor-tuned SSF-SMC by default) already holds a hover to
# 1e-13 m, so every non-zero output costs on the nominal tasks:
# * log_std_init -2.5: exploration noise of std 0.08 (0.8 % of each wrench half-range at the
#   default bound 0.1), not ppo.yml's 0.6, which disturbs the base more than it corrects it;
# * a constant learning rate of 1e-4 (ppo.yml's decay is timed for a 4 M-step run).
# The policy's memory (the integral of the position error) is ppo.yml's: the one thing the
# sliding-mode base lacks is integral action against a constant offset.
QuadSMC-v0:
  n_envs: 16
  n_timesteps: !!float 1e7
  policy: 'MlpPolicy'
  vec_env_wrapper:
    - quadsmc.rl.memory.VecErrorIntegral: {limit: 0.3, frame: heading}
  normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.995}"
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: !!float 1e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
