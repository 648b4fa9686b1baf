"""Matplotlib rendering of an env: the quadcopter, its path and the reference.

``rgb_array`` draws on an off-screen Agg canvas (no display needed); ``human`` uses pyplot and
draws only when the backend is interactive (on a headless machine it warns once and does
nothing). Needs the ``render`` extra (matplotlib); :func:`record_video` also the ``video`` extra
(moviepy).
"""

from __future__ import annotations

import math
from typing import Any, Optional, Sequence

import gymnasium as gym
import numpy as np

from quadsmc._optional import require

__all__ = ["Renderer", "agg_figure", "draw_frame", "record_video", "tile"]

WIDTH, HEIGHT, DPI = 640, 480, 100
_NON_INTERACTIVE = {"agg", "cairo", "pdf", "pgf", "ps", "svg", "template"}
HEADLESS_WARNING = "render_mode='human' needs an interactive matplotlib backend"
_warned_headless = False


def agg_figure(width: float, height: float, dpi: float = DPI, **kwargs: Any) -> Any:
    """A matplotlib ``Figure`` of ``width × height`` inches on an off-screen Agg canvas (no
    display, no pyplot state); ``kwargs`` go to ``Figure`` (e.g. ``layout="constrained"``)."""
    agg = require("matplotlib.backends.backend_agg", extra="render", purpose="figures")
    figure = require("matplotlib.figure", extra="render", purpose="figures")
    fig = figure.Figure(figsize=(width, height), dpi=dpi, **kwargs)
    agg.FigureCanvasAgg(fig)
    return fig


def draw_frame(
    ax: Any,
    path: np.ndarray,
    reference: np.ndarray,
    state: dict[str, Any],
    label: str = "",
) -> None:
    """Draws one frame on a 3-D axes: reference (dashed), flown path, the vehicle as an X with
    its body z axis, and the current reference point; ``label`` starts the title."""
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
    ax.set_title(f"{label}t = {float(state['time']):.2f} s")
    ax.legend(loc="upper left", fontsize="small")


class Renderer:
    """Keeps the flown path of a native env and draws it.

    ``env`` is anything with ``state()``, ``reference_path(n)`` and ``config`` (a native env, or
    one member of a vector env); ``label`` starts each frame's title. Raises ``ImportError``
    naming the ``render`` extra when matplotlib is missing.
    """

    def __init__(self, env: Any, human: bool = False, fps: float = 25.0, label: str = "") -> None:
        require("matplotlib", extra="render", purpose="rendering")
        self._env = env
        self._human = human
        self._label = label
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
            plt = require("matplotlib.pyplot", extra="render")
            self._fig = plt.figure(figsize=(WIDTH / DPI, HEIGHT / DPI), dpi=DPI)
        else:
            self._fig = agg_figure(WIDTH / DPI, HEIGHT / DPI)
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
        draw_frame(
            self._ax, np.asarray(self._path), self._reference, self._env.state(), self._label
        )
        self._fig.canvas.draw()

    def frame(self) -> np.ndarray:
        """The current frame, ``(HEIGHT, WIDTH, 3)`` uint8."""
        self._draw()
        rgba = np.asarray(self._fig.canvas.buffer_rgba())
        return np.ascontiguousarray(rgba[..., :3])

    def draw(self) -> None:
        """Redraws the window (human mode)."""
        matplotlib = require("matplotlib", extra="render")
        plt = require("matplotlib.pyplot", extra="render")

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
            require("matplotlib.pyplot", extra="render").close(self._fig)
        self._fig = None
        self._ax = None


def tile(frames: Sequence[np.ndarray], columns: Optional[int] = None) -> np.ndarray:
    """The frames (each ``(h, w, 3)`` uint8, all one size) side by side in a grid of
    ``columns`` (default ``ceil(sqrt(n))``), row by row; unused cells are black."""
    if not frames:
        raise ValueError("no frames to tile")
    h, w, c = frames[0].shape
    cols = columns or math.ceil(math.sqrt(len(frames)))
    rows = math.ceil(len(frames) / cols)
    grid = np.zeros((rows * h, cols * w, c), dtype=frames[0].dtype)
    for k, f in enumerate(frames):
        r, q = divmod(k, cols)
        grid[r * h : (r + 1) * h, q * w : (q + 1) * w] = f
    return grid


def record_video(env: gym.Env[Any, Any], video_folder: str, **kwargs: Any) -> gym.Env[Any, Any]:
    """``gymnasium.wrappers.RecordVideo(env, video_folder, **kwargs)`` for an env made with
    ``render_mode="rgb_array"``: MP4 files of its episodes (by default episodes 0, 1, 8, 27, …;
    ``episode_trigger=lambda e: True`` records every one).

    Raises ``ImportError`` naming the ``video`` extra when moviepy is missing (gymnasium's own
    error names its ``other`` extra).
    """
    require("moviepy", extra="video", purpose="recording video")
    from gymnasium.wrappers import RecordVideo

    return RecordVideo(env, video_folder, **kwargs)
