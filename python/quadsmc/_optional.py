"""Optional dependencies: one import helper whose error names the extra that installs them.

The package needs only numpy, gymnasium and tqdm; everything else sits behind an extra of
``python/pyproject.toml``:

===========  ===================  ==========================================================
extra        distribution         what needs it
===========  ===================  ==========================================================
``render``   matplotlib           ``render_mode="rgb_array"``/``"human"``, ``quadsmc reproduce``
                                  figures, ``quadsmc fly --plot``
``video``    moviepy              :func:`quadsmc.gym.render.record_video` (gymnasium's
                                  ``RecordVideo``)
``sb3``      stable-baselines3    :mod:`quadsmc.gym.sb3`
``rl``       stable-baselines3,   ``quadsmc train``, the learned policies of
             torch, PyYAML        ``quadsmc benchmark`` (:mod:`quadsmc.rl.train`,
                                  :mod:`quadsmc.rl.benchmark`)
``ray``      ray[tune]            the Ray executor, ``quadsmc sweep`` and ``train_grid``
                                  (:mod:`quadsmc.distributed.executor`,
                                  :mod:`quadsmc.distributed.sweep`)
===========  ===================  ==========================================================
"""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["EXTRAS", "require"]

EXTRAS: dict[str, str] = {
    "matplotlib": "render",
    "moviepy": "video",
    "stable_baselines3": "sb3",
    "torch": "rl",
    "yaml": "rl",
    "ray": "ray",
}
"""The extra that installs each optional top-level module."""


def require(module: str, extra: str, purpose: str = "") -> ModuleType:
    """Imports ``module`` (e.g. ``"matplotlib.figure"``) or raises an ``ImportError`` that says
    ``pip install "quadsmc[EXTRA]"``.

    Args:
        module: the dotted module name to import.
        extra: the package extra that installs it (``render``, ``video``, ``sb3``).
        purpose: what needs it, for the message (e.g. ``'render_mode="rgb_array"'``).

    Returns:
        The imported module.

    Raises:
        ImportError: the module (or one it imports) is missing; the original error is chained.
    """
    try:
        return importlib.import_module(module)
    except ImportError as e:
        top = module.partition(".")[0]
        need = f" for {purpose}" if purpose else ""
        raise ImportError(
            f"{top} is needed{need} but is not installed ({e}); "
            f'install it with: pip install "quadsmc[{extra}]"'
        ) from e
