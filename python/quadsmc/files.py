"""Every output file the package writes goes through here: one file atomically, or one run's
files all together.

**One file** (:func:`write_bytes`, :func:`write_text`, :func:`write_json`, :func:`save_figure`,
:func:`savez`). The data goes to a temporary file in the destination's directory, is flushed to
disk (``fsync``) and renamed over the path (``os.replace``): a reader never sees half a file,
and a write that fails (a full disk) leaves the old file as it was. The file gets the mode a
plain ``open(path, "w")`` would give: ``0o666`` less the umask when it is new, its own mode (and,
where allowed, owner) when it exists. What is at the path is written *through*, not replaced:

* a symlink: its target is written (atomically, as above) and the link stays;
* anything not a regular file (``/dev/null``, a FIFO, ``/dev/stdout``): the data is written
  into it as ``open`` would, never replacing the node;
* a regular file in a directory the process cannot write into but that is itself writable:
  written in place, as ``open`` would (the one case that is not atomic: no temporary can be
  made beside it).

Missing parent directories are created. Errors name the destination, not the temporary file.

**One run's files** (:func:`run_directory`): a command that writes several files
(``reproduce``, ``benchmark``, ``train``) writes them into a staging directory, and only once
all are written do they replace the previous run's (the names the command owns; other files in
the directory are left alone). A failure part-way leaves the previous run's files as they were;
a file the new run does not write (``normalize.json`` of an earlier, normalised training) is
removed, so the directory never mixes two runs.
"""

from __future__ import annotations

import errno
import io
import json
import os
import shutil
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Optional, Union

import numpy as np

__all__ = [
    "MAX_INPUT_BYTES",
    "check_writable_dir",
    "figure_format",
    "json_default",
    "read_input",
    "run_directory",
    "save_figure",
    "savez",
    "write_bytes",
    "write_json",
    "write_text",
]

PathLike = Union[str, "os.PathLike[str]"]


#: Largest input file read (a spec, a wind file), bytes: the core's limit for scenario files.
MAX_INPUT_BYTES = 16 << 20


def read_input(path: PathLike) -> str:
    """The text of the small input file at ``path`` (symlinks followed), by the core's rules
    for scenario files: a regular file (a FIFO, device or directory is refused before it is
    opened: opening a FIFO waits for a writer), at most :data:`MAX_INPUT_BYTES`, UTF-8 with
    or without a byte order mark. Errors are ``ValueError`` naming the file."""
    p = Path(path)
    try:
        st = os.stat(p)
    except OSError as e:
        raise ValueError(f"{p}: {e.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        kind = ("a directory" if stat.S_ISDIR(st.st_mode)
                else "not a regular file (a FIFO, device or socket)")
        raise ValueError(f"{p} is {kind}, not a file to read")
    if st.st_size > MAX_INPUT_BYTES:
        raise ValueError(f"{p} is {st.st_size} bytes, more than the {MAX_INPUT_BYTES} an input "
                         "file may have")
    try:
        return p.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as e:
        raise ValueError(f"{p}: not UTF-8 text: {e}") from None
    except OSError as e:
        raise ValueError(f"{p}: {e.strerror}") from None


def _access(p: PathLike, mode: int) -> bool:
    # By the effective ids where the platform can: those are what a write is checked against
    # (a set-uid process, or root acting as another user).
    return os.access(p, mode, effective_ids=os.access in os.supports_effective_ids)


def _umask() -> int:
    # Read from /proc where it is there: setting it to learn it (os.umask) would, for that
    # instant, give another thread's new files the wrong mode.
    try:
        with open("/proc/self/status", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o077)  # the strictest value for the instant it is set
    os.umask(mask)
    return mask


def _named(e: OSError, path: Path) -> OSError:
    """``e`` naming ``path`` (the destination) instead of a temporary file or nothing."""
    if e.errno is None:
        return e
    named = OSError(e.errno, e.strerror, str(path))  # OSError picks the subclass by errno
    named.__cause__ = e
    return named


def _fsync_dir(d: Path) -> None:
    """Makes a rename in ``d`` durable; best effort (not every platform opens directories)."""
    try:
        fd = os.open(d, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _stat(p: Path) -> Optional[os.stat_result]:
    """``os.stat`` (through symlinks), ``None`` when nothing is there (or a dangling link)."""
    try:
        return os.stat(p)
    except FileNotFoundError:
        return None
    except OSError as e:
        raise _named(e, p) from None


def _buffered(write: Callable[[Any], None]) -> bytes:
    buf = io.BytesIO()
    write(buf)
    return buf.getvalue()


def _write_through(p: Path, write: Callable[[Any], None]) -> Path:
    """Writes into what is at ``p`` as ``open(p, "wb")`` would (not atomic). The data is made
    first, so a writer that fails writes nothing; a FIFO's reader gets it in one piece."""
    data = _buffered(write)
    try:
        with open(p, "wb") as f:
            f.write(data)
    except OSError as e:
        raise _named(e, p) from None
    return p


def _names_a_descriptor(p: Path) -> bool:
    """Whether ``p``'s chain of links passes through ``/proc/*/fd`` or ``/dev/fd``
    (``/dev/stdout``): a descriptor's file is written through it, as ``open`` would, not
    replaced under the process holding it."""
    q = Path(os.path.abspath(p))
    for _ in range(40):  # the kernel's limit on a chain of links
        s = q.as_posix()
        if s.startswith("/dev/fd/") or (s.startswith("/proc/") and "/fd/" in s):
            return True
        if not q.is_symlink():
            return False
        q = Path(os.path.normpath(q.parent / os.readlink(q)))
    return False


def _regular_target(p: Path, st: Optional[os.stat_result]) -> Optional[Path]:
    """The path to replace for ``p``: itself, or a symlink's target; ``None`` when the link
    does not name its target as a path (``/proc/self/fd/1`` of a pipe or a deleted file)."""
    if not p.is_symlink():
        return p
    if _names_a_descriptor(p):
        return None
    target = Path(os.path.realpath(p))
    if st is None:
        return target  # a dangling link: open() would create its target, so do we
    t = _stat(target)
    if t is None or (t.st_dev, t.st_ino) != (st.st_dev, st.st_ino):
        return None
    return target


def _atomic(path: PathLike, write: Callable[[Any], None]) -> Path:
    """Runs ``write(file)`` on a temporary binary file beside ``path`` (a symlink's target),
    then renames it there; writes through into anything not a regular file. Returns ``path``."""
    p = Path(path)
    st = _stat(p)
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise IsADirectoryError(errno.EISDIR, "cannot write a file: it is a directory", str(p))
    if st is not None and not stat.S_ISREG(st.st_mode):
        # A device, FIFO or socket: replacing it would turn /dev/null into a regular file.
        return _write_through(p, write)
    target = _regular_target(p, st)
    if target is None:
        return _write_through(p, write)
    try:
        if st is None and target.parent != Path():
            target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    except PermissionError as e:
        if st is not None and _access(target, os.W_OK):
            # The directory is read-only but the file is not: open() would write it in place.
            return _write_through(target, write)
        raise _named(e, target) from None
    except OSError as e:
        raise _named(e, target) from None
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        if st is None:
            os.chmod(tmp, 0o666 & ~_umask())
        else:
            if (st.st_uid, st.st_gid) != (os.geteuid(), os.getegid()):
                try:  # only root may give a file away; anyone else gets the file as their own
                    os.chown(tmp, st.st_uid, st.st_gid)
                except OSError:
                    pass
            os.chmod(tmp, stat.S_IMODE(st.st_mode))  # after chown, which clears set-id bits
        os.replace(tmp, target)
    except BaseException as e:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(e, OSError):
            raise _named(e, target) from None
        raise
    _fsync_dir(target.parent)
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


def figure_format(path: PathLike) -> str:
    """The matplotlib format ``path``'s suffix names (``x.pdf``: ``pdf``); a ``ValueError``
    naming the path for a missing or unknown suffix. Check it before the work that makes the
    figure: a flight should not fly for a plot that cannot be written."""
    from quadsmc._optional import require

    canvas = require("matplotlib.backend_bases", "render", "figures").FigureCanvasBase
    supported = canvas.get_supported_filetypes()
    fmt = Path(path).suffix.lstrip(".").lower()
    if fmt not in supported:
        what = f"unknown figure suffix {Path(path).suffix!r}" if fmt else "no figure suffix"
        raise ValueError(f"cannot write {os.fspath(path)!r}: {what} (one of: "
                         f"{', '.join('.' + k for k in sorted(supported))})")
    return fmt


def save_figure(fig: Any, path: PathLike, **savefig: Any) -> Path:
    """Saves the matplotlib figure ``fig`` to ``path`` atomically in the format ``path``'s
    suffix names (:func:`figure_format`: an unknown suffix is refused, not written as PNG)."""
    fmt = figure_format(path)
    if savefig.setdefault("format", fmt) != fmt:
        raise ValueError(f"cannot write {os.fspath(path)!r} as {savefig['format']}: its suffix "
                         f"names {fmt}")
    return _atomic(path, lambda f: fig.savefig(f, **savefig))


def savez(path: PathLike, compressed: bool = False, **arrays: Any) -> Path:
    """Saves ``arrays`` as a ``.npz`` archive (``numpy.savez`` or ``savez_compressed``) at
    ``path`` atomically; returns the path."""
    save = np.savez_compressed if compressed else np.savez
    return _atomic(path, lambda f: save(f, **arrays))


def check_writable_dir(path: PathLike) -> None:
    """Raises an ``OSError`` naming ``path`` unless it is a directory the process can write
    into, or one it could create (its nearest existing ancestor is a writable directory).
    Creates nothing: commands call it before their work, so a bad ``--out`` is refused at once
    and a refused run leaves no empty directory."""
    p = Path(path)
    q = Path(os.path.realpath(p))  # a dangling link's directory would be made at its target
    while not q.exists() and q.parent != q:
        q = q.parent
    if q.exists() and not q.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, f"cannot write into it: {q} is not a directory",
                                 str(p))
    if not _access(q, os.W_OK | os.X_OK):
        why = "it is read-only" if q == Path(os.path.realpath(p)) else f"{q} is read-only"
        raise PermissionError(errno.EACCES, f"cannot write into it: {why}", str(p))


_STAGE = ".quadsmc-run-"


@contextmanager
def run_directory(out: PathLike, names: Iterable[str]) -> Iterator[Path]:
    """One run's outputs, all or none: yields a staging directory to write the run's files
    into (``names``: the top-level files and directories the run owns in ``out``, in the order
    they are put in place: the one that refers to the others last).

    When the block ends without an exception the staged entries take the place of ``out``'s
    (a new ``out`` is the staging directory renamed: it appears whole); an entry of ``names``
    the run did not write is removed from ``out`` (a stale file of an earlier run); other
    files in ``out`` are left alone. An exception in the block removes the staging directory
    (and any directory made for it) and leaves ``out`` as it was.

    Putting the files in place is renames only (no data is written then, so a full disk cannot
    stop it half-way); a file is replaced by ``os.replace`` (a reader sees the old one or the
    new one), a directory (``fig/``) by two renames. If a rename fails, the ones done are
    undone. Only a crash of the machine within those renames can leave a mix. A replaced entry
    keeps its mode; a symlinked file is written through to its target."""
    names = tuple(names)
    for n in names:
        if not n or n in (".", "..") or "/" in n or os.sep in n:
            raise ValueError(f"not a name in a directory: {n!r}")
    check_writable_dir(out)
    real = Path(os.path.realpath(out))  # a symlinked out stays a symlink to the new run
    made: list[Path] = []
    try:
        if real.is_dir():
            fresh = False
            stage = Path(tempfile.mkdtemp(dir=real, prefix=_STAGE))
        else:
            fresh = True
            for d in reversed([real.parent, *real.parent.parents]):
                if not d.exists():
                    d.mkdir()
                    made.append(d)
            stage = Path(tempfile.mkdtemp(dir=real.parent, prefix=f".{real.name}{_STAGE}"))
    except OSError as e:
        _remove_made(made)
        raise _named(e, Path(out)) from None
    try:
        yield stage
        if fresh and not os.path.lexists(real):
            os.chmod(stage, 0o777 & ~_umask())  # mkdtemp's is 0o700
            os.rename(stage, real)
            _fsync_dir(real.parent)
            return
        _commit(stage, real, names)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        _remove_made(made)
        raise
    shutil.rmtree(stage, ignore_errors=True)


def _remove_made(made: list[Path]) -> None:
    for d in reversed(made):
        try:
            d.rmdir()
        except OSError:
            return


def _commit(stage: Path, out: Path, names: tuple[str, ...]) -> None:
    """Puts ``stage``'s entries of ``names`` in ``out`` (the old ones, and those of ``names``
    the run did not write, go to ``stage/.previous``); undoes it if a rename fails."""
    # A directory where the run writes a file (or a file where it writes a directory) is
    # someone's data, not an earlier run's output: refused before anything moves.
    for name in names:
        new, old = stage / name, out / name
        if os.path.lexists(new) and os.path.lexists(old):
            old_dir = stat.S_ISDIR(os.lstat(old).st_mode)
            if old_dir != new.is_dir():
                what = "a directory" if old_dir else "a file"
                raise OSError(
                    errno.EISDIR if old_dir else errno.ENOTDIR,
                    f"{what} is in the way of the run's {'file' if old_dir else 'directory'} "
                    "(move it away)", str(old))
    previous = Path(tempfile.mkdtemp(dir=stage, prefix=".previous-"))
    done: list[tuple[str, bool, bool]] = []  # (name, old kept in previous, new moved in)
    try:
        for name in names:
            new, old = stage / name, out / name
            has_new, has_old = os.path.lexists(new), os.path.lexists(old)
            if has_new and has_old and old.is_symlink() and new.is_file() and old.is_file():
                # A symlinked output: its target is written, the link stays (no undo).
                with open(new, "rb") as src:
                    _atomic(old, lambda f: shutil.copyfileobj(src, f))
                continue
            kept = False
            if has_old:
                st = os.lstat(old)
                if has_new and not stat.S_ISLNK(st.st_mode):
                    os.chmod(new, stat.S_IMODE(st.st_mode))
                if has_new and stat.S_ISREG(st.st_mode):
                    try:  # a hard link keeps the old file for an undo; os.replace swaps it
                        os.link(old, previous / name, follow_symlinks=False)
                        kept = True
                    except OSError:
                        pass
                if not kept:
                    os.rename(old, previous / name)
                    kept = True
            if has_new:
                os.replace(new, old)
            done.append((name, kept, has_new))
    except BaseException as e:
        for name, kept, moved in reversed(done):
            try:
                if moved:
                    os.replace(out / name, stage / name)
                if kept:
                    os.replace(previous / name, out / name)
            except OSError:
                pass
        if isinstance(e, OSError):
            raise _named(e, out) from None
        raise
    _fsync_dir(out)
