"""Reinforcement learning (the ``rl`` extra: stable-baselines3, torch, PyYAML).

* :mod:`quadsmc.rl.train`: ``quadsmc train``, SB3 PPO/SAC over the native vector env with the
  package's hyperparameters (``hyperparams/*.yml``);
* :mod:`quadsmc.rl.memory`: a policy's integral of the position error, its memory;
* :mod:`quadsmc.rl.callbacks`: the hyperparameter file's ``callback`` entries;
* :mod:`quadsmc.rl.benchmark`: ``quadsmc benchmark``, the shipped policies (``policies/``)
  against the controllers.

Importing these modules does not import torch or SB3; running them does.
"""
