"""Checks of the keyword arguments every front end passes to the Rust core, in one place.

The core's own conversions name the argument only in an exception note, give a bare
``OverflowError`` for a negative count and read ``True`` as 1. :func:`checked` runs first:

* a count (``particles``, ``num_envs``, ``record_every``, ...) or seed must be an ``int`` (a
  numpy integer is accepted) in ``[0, 2**64)`` (``ValueError`` naming it otherwise);
* a real (``control_hz``, ``duration``, ...) must be an ``int`` or ``float`` (numpy scalars
  accepted, ``bool`` and ``str`` refused with ``TypeError`` naming it);
* numpy scalars inside dicts, lists and tuples become Python numbers (so ``np.float32`` is
  accepted everywhere alike).

:func:`call` also turns an argument error the core raises into one whose message names the
argument.
"""

from __future__ import annotations

import numbers
import re
from typing import Any, Callable, TypeVar

import numpy as np

T = TypeVar("T")

COUNTS: frozenset[str] = frozenset(
    {"particles", "iterations", "num_envs", "num_threads", "threads", "record_every", "n"}
)
"""Arguments that are non-negative whole numbers (zero is refused by the core, naming it)."""

SEEDS: frozenset[str] = frozenset({"seed"})
"""Arguments that are seeds: whole numbers in ``[0, 2**64)``."""

REALS: frozenset[str] = frozenset(
    {
        "physics_hz",
        "control_hz",
        "duration",
        "episode_seconds",
        "omega_max",
        "motor_time_constant",
        "randomize",
        "max_tilt_command",
        "lower",
        "upper",
        "inertia",
        "cognitive",
        "social",
        "velocity_clamp",
        "tilt_limit",
    }
)
"""Arguments that are real numbers."""

_U64 = 2**64


def plain(value: Any) -> Any:
    """``value`` with numpy scalars (also inside dicts, lists and tuples) as Python numbers."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(plain(v) for v in value)
    return value


def count(name: str, value: Any) -> int:
    """``value`` as a count or seed named ``name``: an int in ``[0, 2**64)``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"`{name}` must be an int, got {type(value).__name__} ({value!r})")
    v = int(value)
    if not 0 <= v < _U64:
        raise ValueError(f"invalid value for `{name}`: must be in [0, 2**64), got {v}")
    return v


def real(name: str, value: Any) -> float:
    """``value`` as a real number named ``name`` (finiteness is the core's check)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"`{name}` must be a number, got {type(value).__name__} ({value!r})")
    return float(value)


def checked(kwargs: dict[str, Any]) -> dict[str, Any]:
    """``kwargs`` with counts, seeds and reals checked (see the module) and numpy scalars made
    plain; ``None`` is passed through (the core decides whether it is allowed)."""
    out = {}
    for key, value in kwargs.items():
        if value is not None and (key in COUNTS or key in SEEDS):
            value = count(key, value)
        elif value is not None and key in REALS:
            value = real(key, value)
        else:
            value = plain(value)
        out[key] = value
    return out


_NOTE = re.compile(r"while processing '([^']+)'")


def call(fn: Callable[..., T], *args: Any, **kwargs: Any) -> T:
    """``fn(*args, **checked(kwargs))``; a ``TypeError``/``OverflowError`` the core raises while
    converting an argument is re-raised as a ``TypeError``/``ValueError`` naming it."""
    try:
        return fn(*args, **checked(kwargs))
    except (TypeError, OverflowError) as e:
        notes = getattr(e, "__notes__", [])
        names = [m.group(1) for n in notes if (m := _NOTE.search(n))]
        if not names:
            raise
        kind = ValueError if isinstance(e, OverflowError) else TypeError
        raise kind(f"invalid value for `{names[0]}`: {e}") from e
