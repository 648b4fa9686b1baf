"""The ``quadsmc`` command: ``fly``, ``reproduce``, ``tune``, ``sweep``, ``bench``, ``train``,
``train-grid``, ``benchmark`` and ``robustness`` over the library.

Each command is a module of this package holding its parser (``add_parser``) beside its handler
(``run``); :func:`parser` assembles them and :func:`main` runs one. The argument types they
share are :mod:`quadsmc.cli.argtypes`.
"""

from __future__ import annotations

import argparse
import io
import os
import sys
from typing import Any, Optional, Sequence

from quadsmc.cli import (
    bench,
    benchmark,
    fly,
    reproduce,
    robustness,
    sweep,
    train,
    train_grid,
    tune,
)

__all__ = ["COMMANDS", "main", "parser"]

COMMANDS = (fly, reproduce, tune, bench, sweep, train, train_grid, benchmark, robustness)
"""The command modules, in the order ``quadsmc --help`` lists them."""

EXAMPLES = """\
examples:
  quadsmc fly --scenario circle --controller msmc --plot circle.png
  quadsmc reproduce --out out
  quadsmc tune --controller ssf-smc --particles 40 --iterations 20 --out ssf.json
"""


def parser() -> argparse.ArgumentParser:
    """The ``quadsmc`` argument parser, with every command's subparser."""
    import quadsmc

    p = argparse.ArgumentParser(
        prog="quadsmc",
        description="Quadcopter sliding-mode control simulator and benchmark.",
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"quadsmc {quadsmc.__version__}",
                   help="print the version and exit")
    sub = p.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(sub)
    return p


class _PipeSafeStdout(io.TextIOBase):
    """Standard output that a closed reader (``quadsmc ... | head -1``) does not stop: once a
    write meets ``BrokenPipeError`` the rest of the printing goes nowhere and the command goes
    on to write its files (a report line is not worth a lost run)."""

    def __init__(self, stream: Any) -> None:
        self.stream = stream
        self.broken = False

    def write(self, text: str) -> int:
        if not self.broken:
            try:
                return int(self.stream.write(text))
            except BrokenPipeError:
                self._closed_reader()
        return len(text)

    def flush(self) -> None:
        if not self.broken:
            try:
                self.stream.flush()
            except BrokenPipeError:
                self._closed_reader()

    def _closed_reader(self) -> None:
        self.broken = True
        # The interpreter flushes the real stdout at exit: point its descriptor at /dev/null
        # so that flush cannot fail again ("Exception ignored ... BrokenPipeError").
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, self.stream.fileno())
            os.close(devnull)
        except (OSError, ValueError, io.UnsupportedOperation):
            pass

    def isatty(self) -> bool:
        return bool(getattr(self.stream, "isatty", lambda: False)())

    def fileno(self) -> int:
        return int(self.stream.fileno())


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of the ``quadsmc`` console script."""
    stdout, sys.stdout = sys.stdout, _PipeSafeStdout(sys.stdout)
    try:
        args = parser().parse_args(argv)  # --help prints through the wrapper too
        # the command as given, for the records that keep it (train)
        args.argv = ["quadsmc", *(sys.argv[1:] if argv is None else argv)]
        return _run(args)
    finally:
        sys.stdout = stdout


def _run(args: argparse.Namespace) -> int:
    try:
        return int(args.func(args))
    except (ValueError, TypeError, ImportError) as e:
        print(f"quadsmc {args.command}: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"quadsmc {args.command}: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"quadsmc {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
