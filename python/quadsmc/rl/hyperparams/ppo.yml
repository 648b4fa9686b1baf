# PPO hyperparameters for QuadSMC-v0 in rl-zoo3's format (keyed by env id; `policy_kwargs` and
# `normalize` as Python literals in strings, as rl-zoo3 writes them). `quadsmc train` reads
# this file; the tasks' env arguments (rl-zoo3's --env-kwargs) are in quadsmc.rl.train.TASKS.
# Versioned with the shipped policies: a change here is a change of their training record.
# 16 envs x 1024 steps per update and minibatches of 256 (640 gradient steps per 16 k samples):
# 64 envs x 128 with minibatches of 2048 (40 per 8 k) ran faster per sample but learnt so
# little per sample that 2 M steps in 15 min never took off from the ground.
#
# The policy carries the integral of the position error as its memory (quadsmc.rl.memory, rl-zoo3's
# vec_env_wrapper key; the bound 0.3 m*s): a static policy settled at a fixed point 0.2-0.9 m
# off the set-point, a bound of 1 m*s made it wander slowly (docs/BENCHMARK.md). gamma 0.995
# (a 2 s horizon at 100 Hz, against 1 s): at 4.5 M steps the validation error was 0.30 m
# against 0.50 m with 0.99, and 0.12 m at 5 M.
# The integral and the observation are handed to the policy in the heading frame (frame:
# heading, turned by the vehicle's yaw): no inertial-frame run learnt to turn the yaw, every
# heading-frame run did.
# The shipped `ppo` flies the thrust_moments action mode with the yaw term of the reward at 0.5
# (--env-kwargs "reward:{'yaw': 0.5}"; quadsmc.rl.benchmark.SHIPPED_TRAINING).
# The learning rate is held at 3e-4 to 3 M steps and falls geometrically to 3e-5 at 4 M
# (quadsmc.rl.callbacks.LearningRateDecay; rl-zoo3's lin_ form falls over the whole run): at a
# constant rate the error swung 2-10x between updates after 3 M steps (seed 1: validation
# 0.041 m at best, 0.18 m at 4.3 M); with the decay the same run reached 0.012 m at 3.9 M.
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
