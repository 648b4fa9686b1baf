# PPO hyperparameters for QuadSMC-v0 in rl-zoo3's format (keyed by env id; `policy_kwargs` and
# `normalize` as Python literals in strings, as rl-zoo3 writes them). `quadsmc train` reads
# this file; the tasks' env arguments (rl-zoo3's --env-kwargs) are in quadsmc.rl.train.TASKS.
# Versioned with the shipped policies: a change here is a change of their training record.
# The runs behind each setting: docs/notes/2026-12-21-history.md (benchmark and RL training).
#
# 16 envs x 1024 steps per update and minibatches of 256 (640 gradient steps per 16 k samples):
# fewer, larger minibatches learn too little per sample for the 15-minute budget.
# vec_env_wrapper: the policy carries the integral of its position error as memory
# (quadsmc.rl.memory.VecErrorIntegral, bound 0.3 m*s; a static policy settles off the set-point,
# a larger bound makes it wander) and sees the integral and its observation in the heading
# frame (frame: heading, turned by the vehicle's yaw: one position law for every heading, so
# the policy learns to turn the yaw). docs/BENCHMARK.md, "Memory" and "The heading frame".
# gamma 0.995: a 2 s horizon at 100 Hz (0.99: 1 s), also in `normalize`.
# The shipped `ppo` flies the thrust_moments action mode with the yaw term of the reward at 0.5
# (--env-kwargs "reward:{'yaw': 0.5}"; quadsmc.rl.benchmark.SHIPPED_TRAINING).
# callback: the learning rate is held at 3e-4 to 3 M steps and falls geometrically to 3e-5 at
# 4 M (quadsmc.rl.callbacks.LearningRateDecay; rl-zoo3's lin_ form falls over the whole run), to
# settle the swings of the policy late in a run at the constant rate.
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
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  callback:
    - quadsmc.rl.callbacks.LearningRateDecay: {start: 3.0e6, end: 4.0e6, final_lr: 3.0e-5}
