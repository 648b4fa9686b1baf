"""The Gymnasium front end: the env ``QuadSMC-v0`` and its parts.

* :mod:`quadsmc.gym.env`: :class:`~quadsmc.gym.env.QuadSMCEnv` (also ``quadsmc.QuadSMCEnv``),
  :func:`~quadsmc.gym.env.make_config`, the spaces;
* :mod:`quadsmc.gym.vector`: the native vector env (``gymnasium.make_vec``);
* :mod:`quadsmc.gym.render`: the ``rgb_array``/``human`` renderer and ``record_video``;
* :mod:`quadsmc.gym.sb3`: the stable-baselines3 ``VecEnv`` adapter (the ``sb3`` extra).
"""
