"""Matplotlib rendering of an env: the quadcopter, its path and the reference.

``rgb_array`` draws on an off-screen Agg canvas (no display needed); ``human`` uses pyplot and
draws only when the backend is interactive (on a headless machine it warns once and does
nothing).
"""

from __future__ import annotations

from typing import Any, Optional

import gymnasium as gym
import numpy as np

__all__ = ["Renderer", "draw_frame"]

WIDTH, HEIGHT, DPI = 640, 480, 100
_NON_INTERACTIVE = {"agg", "cairo", "pdf", "pgf", "ps", "svg", "template"}
HEADLESS_WARNING = "render_mode='human' needs an interactive matplotlib backend"
_warned_headless = False


def draw_frame(
    ax: Any,
    path: np.ndarray,
    reference: np.ndarray,
    state: dict[str, Any],
) -> None:
    """Draws one frame on a 3-D axes: reference (dashed), flown path, the vehicle as an X with
    its body z axis, and the current reference point."""
    ax.cla()
    ax.plot(reference[:, 0], reference[:, 1], reference[:, 2], "--", color="tab:gray", lw=1,
            label="reference")
    if len(path) > 1:
        ax.plot(path[:, 0], path[:, 1], path[:, 2], color="tab:blue", lw=1.5, label="path")
    p = np.asarray(state["position"])
    rot = np.asarray(state["rotation"])
    arm = 2.0 * float(state["arm_length"])  # drawn twice its size to be visible
    colors = ["tab:red", "k", "k", "k"]
    for k, (dx, dy) in enumerate(((1, 0), (0, -1), (-1, 0), (0, 1))):
        tip = p + rot @ np.array([dx * arm, dy * arm, 0.0])
        ax.plot([p[0], tip[0]], [p[1], tip[1]], [p[2], tip[2]], color=colors[k], lw=2.5)
    up = p + rot @ np.array([0.0, 0.0, 0.6 * arm])
    ax.plot([p[0], up[0]], [p[1], up[1]], [p[2], up[2]], color="tab:green", lw=1.5)
    r = np.asarray(state["ref_position"])
    ax.scatter([r[0]], [r[1]], [r[2]], color="tab:orange", s=20, label="set-point")
    pts = np.vstack([reference, path, p[None, :]]) if len(path) else np.vstack([reference, p])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = (lo + hi) / 2.0, max(float((hi - lo).max()) / 2.0, 0.5) + arm
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(max(centre[2] - half, -0.1), centre[2] + half)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"t = {float(state['time']):.2f} s")
    ax.legend(loc="upper left", fontsize="small")


class Renderer:
    """Keeps the flown path of a native env and draws it."""

    def __init__(self, env: Any, human: bool = False, fps: float = 25.0) -> None:
        self._env = env
        self._human = human
        self._path: list[np.ndarray] = []
        self._reference: Optional[np.ndarray] = None
        self._fig: Any = None
        self._ax: Any = None
        config = env.config
        self._every = max(1, round(config.control_hz / fps))
        self._count = 0

    def _ensure_figure(self) -> None:
        if self._fig is not None:
            return
        if self._human:
            import matplotlib.pyplot as plt

            self._fig = plt.figure(figsize=(WIDTH / DPI, HEIGHT / DPI), dpi=DPI)
        else:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            self._fig = Figure(figsize=(WIDTH / DPI, HEIGHT / DPI), dpi=DPI)
            FigureCanvasAgg(self._fig)
        self._ax = self._fig.add_subplot(projection="3d")

    def reset(self) -> None:
        self._path = [np.asarray(self._env.state()["position"])]
        self._reference = np.asarray(self._env.reference_path(200))
        self._count = 0

    def record(self) -> None:
        self._path.append(np.asarray(self._env.state()["position"]))
        self._count += 1

    def _draw(self) -> None:
        self._ensure_figure()
        if self._reference is None:
            self.reset()
        assert self._reference is not None
        draw_frame(self._ax, np.asarray(self._path), self._reference, self._env.state())
        self._fig.canvas.draw()

    def frame(self) -> np.ndarray:
        """The current frame, ``(HEIGHT, WIDTH, 3)`` uint8."""
        self._draw()
        rgba = np.asarray(self._fig.canvas.buffer_rgba())
        return np.ascontiguousarray(rgba[..., :3])

    def draw(self) -> None:
        """Redraws the window (human mode)."""
        import matplotlib
        import matplotlib.pyplot as plt

        global _warned_headless
        if matplotlib.get_backend().lower() in _NON_INTERACTIVE:
            if not _warned_headless:  # once per process
                gym.logger.warn(
                    f"{HEADLESS_WARNING}, got {matplotlib.get_backend()!r} (no display?); "
                    "nothing is shown. Use render_mode='rgb_array' for frames."
                )
                _warned_headless = True
            return
        self._draw()
        plt.pause(1e-3)

    def draw_if_due(self) -> None:
        if self._count % self._every == 0:
            self.draw()

    def close(self) -> None:
        if self._fig is not None and self._human:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
        self._fig = None
        self._ax = None
