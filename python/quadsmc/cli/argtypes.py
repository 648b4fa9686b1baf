"""Argument types of the ``quadsmc`` command (argparse ``type=`` functions): every bad argument
is a one-line usage error before any work starts, and every output path is checked writable
before the flights run (docs/LIMITS.md). The commands write through :mod:`quadsmc.files`."""

from __future__ import annotations

import argparse
import ast
import math
import os
from pathlib import Path
from typing import Any, Callable, Optional, Sequence, Union


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def non_negative_int(text: str) -> int:
    """An integer in ``[0, 2**64)`` (seeds)."""
    v = _int(text)
    if not 0 <= v < 2**64:
        raise argparse.ArgumentTypeError(f"must be in [0, 2**64), got {v}")
    return v


def positive_int(text: str) -> int:
    """An integer >= 1 (counts)."""
    v = _int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def finite_float(text: str) -> float:
    """A finite real number."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return v


def positive_float(text: str) -> float:
    """A finite real number > 0."""
    v = finite_float(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return v


def list_of(item: Callable[[str], int]) -> Callable[[str], list[int]]:
    """A comma-separated list of ``item``s."""

    def parse(text: str) -> list[int]:
        parts = [p.strip() for p in text.split(",")]
        if not all(parts):
            raise argparse.ArgumentTypeError(f"expected a comma-separated list, got {text!r}")
        return [item(p) for p in parts]

    return parse


def env_kwarg(text: str) -> tuple[str, Any]:
    """rl-zoo3's ``--env-kwargs`` item ``KEY:VALUE``: VALUE a Python literal
    (``"reward:{'yaw': 0.5}"``, ``episode_seconds:10.0``), or a bare word as a string."""
    key, sep, value = (part.strip() for part in text.partition(":"))
    if not sep or not key.isidentifier():
        raise argparse.ArgumentTypeError(f"expected KEY:VALUE with KEY a name, got {text!r}")
    try:
        return key, ast.literal_eval(value)
    except (ValueError, SyntaxError):
        if value.isidentifier():
            return key, value
        raise argparse.ArgumentTypeError(f"{key}: {value!r} is not a Python literal") from None


class MergeDict(argparse.Action):
    """Collects :func:`env_kwarg` pairs into one dict (a key given twice is refused)."""

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Union[str, Sequence[Any], None],
        option_string: Optional[str] = None,
    ) -> None:
        merged = dict(getattr(namespace, self.dest) or {})
        pairs: Sequence[tuple[str, Any]] = values if isinstance(values, list) else []
        for key, value in pairs:
            if key in merged:
                parser.error(f"{option_string}: {key} given twice")
            merged[key] = value
        setattr(namespace, self.dest, merged)


def _writable_parent(p: Path) -> None:
    ancestor = p.parent.absolute()
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise argparse.ArgumentTypeError(f"cannot write {str(p)!r}: {str(ancestor)!r} is a file")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"cannot write {str(p)!r}: {str(ancestor)!r} is read-only")


def writable_file(text: str) -> str:
    """A file path that can be written (not a directory, not under a file, in a writable
    directory; missing directories are created when it is written)."""
    p = Path(text)
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"cannot write {text!r}: it is a directory")
    if p.exists() and not os.access(p, os.W_OK):
        raise argparse.ArgumentTypeError(f"cannot write {text!r}: it is read-only")
    _writable_parent(p)
    return text


def writable_dir(text: str) -> str:
    """A directory that exists and is writable, or can be created."""
    p = Path(text)
    if p.exists():
        if not p.is_dir():
            raise argparse.ArgumentTypeError(f"cannot write into {text!r}: it is a file")
        if not os.access(p, os.W_OK | os.X_OK):
            raise argparse.ArgumentTypeError(f"cannot write into {text!r}: it is read-only")
    else:
        _writable_parent(p)
    return text
