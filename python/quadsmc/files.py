"""Every output file the package writes goes through here, atomically.

Each writer puts the data in a temporary file in the destination's directory, flushes it to
disk (``fsync``), gives it the mode a plain ``open(path, "w")`` would (``0o666`` less the
umask) and renames it over ``path`` (``os.replace``): a reader never sees half a file, and a
write that fails leaves the old file as it was. Missing parent directories are created.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any, Callable, Optional, Union

import numpy as np

__all__ = ["json_default", "save_figure", "savez", "write_bytes", "write_json", "write_text"]

PathLike = Union[str, "os.PathLike[str]"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _atomic(path: PathLike, write: Callable[[Any], None]) -> Path:
    """Runs ``write(file)`` on a temporary binary file beside ``path``, then renames it there."""
    p = Path(path)
    if p.parent != Path():
        p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p


def write_bytes(path: PathLike, data: bytes) -> Path:
    """Writes ``data`` to ``path`` atomically; returns the path."""
    return _atomic(path, lambda f: f.write(data))


def write_text(path: PathLike, text: str, newline: Optional[str] = None) -> Path:
    """Writes ``text`` (UTF-8) to ``path`` atomically; returns the path. ``newline`` is
    :func:`open`'s: ``None`` writes ``"\\n"`` as the platform's line separator, ``""`` as is."""
    sep = os.linesep if newline is None else newline
    if sep not in ("", "\n"):
        text = text.replace("\n", sep)
    return write_bytes(path, text.encode())


def json_default(o: Any) -> Any:
    """``json.dumps``' ``default`` for numpy values: arrays as lists, scalars as numbers."""
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    raise TypeError(f"not JSON-serialisable: {type(o).__name__}")


def write_json(path: PathLike, data: Any, **dumps: Any) -> Path:
    """Writes ``json.dumps(data, **dumps)`` to ``path`` atomically (no trailing newline, as
    ``json.dumps`` gives it; numpy values through :func:`json_default` unless ``default=`` is
    given); returns the path."""
    dumps.setdefault("default", json_default)
    return write_text(path, json.dumps(data, **dumps))


def save_figure(fig: Any, path: PathLike, **savefig: Any) -> Path:
    """Saves the matplotlib figure ``fig`` to ``path`` atomically (``fig.savefig`` into the
    temporary file; the format from ``path``'s suffix unless ``format=`` is given)."""
    savefig.setdefault("format", Path(path).suffix.lstrip(".") or None)
    return _atomic(path, lambda f: fig.savefig(f, **savefig))


def savez(path: PathLike, compressed: bool = False, **arrays: Any) -> Path:
    """Saves ``arrays`` as a ``.npz`` archive (``numpy.savez`` or ``savez_compressed``) at
    ``path`` atomically; returns the path."""
    save = np.savez_compressed if compressed else np.savez
    return _atomic(path, lambda f: save(f, **arrays))
