"""Argument types of the ``quadsmc`` command (argparse ``type=`` functions): every bad argument
is a one-line usage error before any work starts, and every output path is checked writable
before the flights run (docs/LIMITS.md). The commands write through :mod:`quadsmc.files`."""

from __future__ import annotations

import argparse
import ast
import json
import math
import os
import sys
from pathlib import Path
from typing import Any, Callable, Optional, Sequence, Union

from quadsmc import files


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


MAX_SEEDS = 100
"""Most seeds one ``--seeds`` list may name (each is a full training run)."""


def seed_list(text: str) -> list[int]:
    """Seeds as ``0-4`` (inclusive range), ``0,2,7`` or both (``0-2,9``): distinct, in order,
    each in ``[0, 2**64)``, at most :data:`MAX_SEEDS`."""
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        lo_hi = part.split("-") if "-" in part[1:] else [part]
        if len(lo_hi) > 2 or not all(x.strip() for x in lo_hi):
            raise argparse.ArgumentTypeError(f"expected seeds like 0-4 or 0,2,7, got {text!r}")
        lo, hi = (non_negative_int(x) for x in (lo_hi[0], lo_hi[-1]))
        if hi < lo:
            raise argparse.ArgumentTypeError(f"empty seed range {part!r}")
        if hi - lo + 1 + len(seeds) > MAX_SEEDS:
            raise argparse.ArgumentTypeError(f"at most {MAX_SEEDS} seeds, got more in {text!r}")
        for s in range(lo, hi + 1):
            if s in seeds:
                raise argparse.ArgumentTypeError(f"seed {s} is named twice in {text!r}")
            seeds.append(s)
    return seeds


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


def at_most(item: Callable[[str], Any], maximum: float) -> Callable[[str], Any]:
    """``item``'s value, refused above ``maximum`` (a count or a duration a typo would make
    run for days)."""
    def parse(text: str) -> Any:
        v = item(text)
        if v > maximum:
            raise argparse.ArgumentTypeError(f"must be at most {maximum:g}, got {v:g}")
        return v

    parse.__name__ = getattr(item, "__name__", "value")
    return parse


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


def _json_object(text: str, what: str) -> dict[str, Any]:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as e:
        raise argparse.ArgumentTypeError(f"{what} is not valid JSON: {e}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"{what} must be a JSON object, got {text!r}")
    return value


def _spec_file(path: Path) -> dict[str, Any]:
    """A ``.json``/``.toml`` file's table: the spec itself, or a scenario file's ``wind``."""
    try:
        text = files.read_input(path)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    if path.suffix == ".toml":
        if sys.version_info < (3, 11):
            raise argparse.ArgumentTypeError(f"{path}: TOML needs Python 3.11+; use JSON")
        import tomllib

        try:
            value: dict[str, Any] = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise argparse.ArgumentTypeError(f"{path} is not valid TOML: {e}") from None
    else:
        value = _json_object(text, str(path))
    # A scenario file holds its wind under `wind`: take that, so one file serves both.
    if "model" not in value and isinstance(value.get("wind"), dict):
        return dict(value["wind"])
    return value


def wind_spec(text: str) -> Union[str, dict[str, Any]]:
    """``--wind``: a JSON object (``'{"model": "constant", "velocity": [3, 0, 0]}'``), a
    ``.json``/``.toml`` file holding one (or a scenario file with a ``wind`` entry), or a
    name (``off``, ``none``, ``light``, ``moderate``, ``severe``). Only the syntax is read
    here; the core checks the spec (:func:`air_options`), naming ``wind.<field>``."""
    t = text.strip()
    if t.startswith("{"):
        return _json_object(t, "--wind")
    if Path(t).suffix in (".json", ".toml"):
        return _spec_file(Path(t))
    if not t:
        raise argparse.ArgumentTypeError("expected a wind name, a JSON object or a file")
    return t


def aero_spec(text: str) -> Union[str, dict[str, Any]]:
    """``--aero``: ``paper``, ``full`` or a JSON object of the aerodynamics' fields
    (``'{"model": "full", "drag_area": [0.02, 0.02, 0.04]}'``); the core checks it."""
    t = text.strip()
    if t.startswith("{"):
        return _json_object(t, "--aero")
    return t


def add_air_arguments(p: argparse.ArgumentParser, ground_hint: str = "") -> None:
    """``--vehicle``, ``--wind``, ``--aero`` and ``--ground-effect``, the same on every
    command."""
    p.add_argument("--vehicle", default=None, metavar="NAME",
                   help="the vehicle: paper (Table 1, + frame; default), crazyflie, iris, or a "
                   ".toml/.json vehicle file (docs/VEHICLES.md)")
    p.add_argument("--wind", type=wind_spec, default=None, metavar="SPEC",
                   help="wind: off, none, light, moderate, severe (Dryden turbulence), a JSON "
                   "object such as '{\"model\": \"constant\", \"velocity\": [3, 0, 0]}' or a "
                   ".json/.toml file holding one (default: the scenario's)")
    p.add_argument("--aero", type=aero_spec, default=None, metavar="MODEL",
                   help="aerodynamics: paper (Table 1's linear drag), full (plus airframe and "
                   "rotor drag on the airspeed) or a JSON object of its fields (default: the "
                   "vehicle's: paper for the paper's vehicle, full for the others)")
    p.add_argument("--ground-effect", action="store_true",
                   help=f"thrust gain near the ground (Cheeseman-Bennett){ground_hint}")


def air_options(
    args: argparse.Namespace, ground: bool, ground_flag: str = "--ground"
) -> dict[str, Any]:
    """The ``vehicle=``, ``wind=`` and ``aero=`` options of ``args`` (only those given),
    checked by the core once before any work starts (``ValueError`` naming the field, which
    :func:`quadsmc.cli.main` prints as one line). ``ground``: whether the command flies over
    the ground, which ``--ground-effect`` needs; ``ground_flag`` says how to ask for it."""
    from quadsmc import _core

    out: dict[str, Any] = {}
    if getattr(args, "vehicle", None) is not None:
        out["vehicle"] = args.vehicle
    if args.wind is not None:
        out["wind"] = args.wind
    aero = args.aero
    if args.ground_effect:
        if not ground:
            # The core refuses it too (naming `ground=True`); here in the command's own terms.
            raise ValueError(f"--ground-effect needs the ground collider ({ground_flag})")
        if isinstance(aero, dict):
            aero = {**aero, "ground_effect": True}
        else:
            aero = {"model": aero, "ground_effect": True} if aero else {"ground_effect": True}
    if aero is not None:
        out["aero"] = aero
    if out:
        # The env takes both options with the flights' meaning: the core's one validation.
        _core.EnvConfig("hover", ground=ground, **out)
    return out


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
