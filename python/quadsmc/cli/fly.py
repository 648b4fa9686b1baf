"""``quadsmc fly``: one controller on one scenario, the closed loop in Rust; its metrics as a
table, the flight as JSON and a plot."""

from __future__ import annotations

import argparse
import json
from typing import Any

import quadsmc
from quadsmc import files, tables
from quadsmc._optional import require
from quadsmc.cli.argtypes import (
    add_air_arguments,
    air_options,
    non_negative_int,
    positive_float,
    writable_file,
)

__all__ = ["add_parser", "run"]


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Adds ``quadsmc fly`` to the subcommands ``sub``."""
    f = sub.add_parser("fly", help="fly one controller on one scenario (Rust, 1 kHz)")
    f.add_argument("--scenario", default="hover", help="preset name or .json/.toml file")
    f.add_argument("--controller", default="msmc",
                   help="smc, s-smc, ssf-smc, msmc, pid, se3 or an SMC gains .json")
    f.add_argument("--gains", default=None, help="gains .json file (sliding-mode controllers)")
    f.add_argument("--backend", default="rapier", choices=quadsmc.BACKENDS,
                   help="plant: the rapier rigid body or the analytic RK4 integrator")
    f.add_argument("--actuator", default="wrench", choices=["wrench", "rotor_speeds"],
                   help="wrench: ideal U1..U4; rotor_speeds: clamped rotor speeds")
    f.add_argument("--physics-hz", type=positive_float, default=1000.0,
                   help="physics (and control) rate, Hz (default: 1000)")
    f.add_argument("--duration", type=positive_float, default=None,
                   help="flight length, s (default: the scenario's)")
    f.add_argument("--seed", type=non_negative_int, default=0,
                   help="measurement-noise and turbulence seed (default: 0)")
    add_air_arguments(f)
    f.add_argument("--json", type=writable_file, default=None,
                   help="write the flight (signals, metrics) here")
    f.add_argument("--plot", type=writable_file, default=None,
                   help="write a plot of the path and errors here, in the format its suffix "
                   "names (.png, .pdf, .svg, ...)")
    f.set_defaults(func=run)

    return f


#: Most physics steps of a flight written as JSON: its Python lists and text take about 2 kB a
#: step at the peak (docs/LIMITS.md, Memory), 4 GB here.
MAX_JSON_STEPS = 2_000_000


def run(args: argparse.Namespace) -> int:
    from quadsmc.control.flight import CHANNELS, fly

    air = air_options(args, ground=True)
    if args.json:
        seconds = args.duration
        if seconds is None:
            seconds = json.loads(quadsmc.scenario_json(args.scenario))["duration"]
        steps = seconds * args.physics_hz
        if steps > MAX_JSON_STEPS:
            raise ValueError(
                f"--json: a flight of {steps:.3g} physics steps is more than the "
                f"{MAX_JSON_STEPS:.0e} written as JSON (about 2 kB a step in memory); fly "
                "shorter, or use quadsmc.fly and save the arrays with numpy"
            )
    if args.plot:
        # Before the flight: a plot the suffix names no format for is refused, not flown for.
        require("matplotlib", extra="render", purpose="--plot")
        files.figure_format(args.plot)
    flight = fly(
        args.scenario,
        args.controller,
        gains=args.gains,
        backend=args.backend,
        physics_hz=args.physics_hz,
        actuator=args.actuator,
        duration=args.duration,
        seed=args.seed,
        record_every=10 if args.plot else None,
        **air,
    )
    status = "completed" if flight.completed else f"stopped early: {flight.stop}"
    print(
        f"{flight.controller} on {flight.scenario} ({flight.backend}, {flight.actuator}): "
        f"{flight.time_flown:.2f} s of {flight.duration:.2f} s, {status}"
    )
    print(describe_air(args.scenario, air))
    if flight.metrics:
        m = flight.metrics
        rows = [
            {"channel": name, "ise": ch["ise"], "mse": ch["mse"], "iae": ch["iae"],
             "max_abs": ch["max_abs"], "final_abs": ch["final_abs"]}
            for name, ch in zip(CHANNELS, m["channels"])
        ]
        print(tables.text_table(rows, ["channel", "ise", "mse", "iae", "max_abs", "final_abs"]))
        print(f"CF1 {m['cf1']:.6g}  CF2 {m['cf2']:.6g}  chattering index "
              f"{m.get('chattering_index', float('nan')):.4g}")
        if flight.metrics_issue:
            print(f"metrics {flight.metrics_issue}")
    if args.json:
        p = files.write_json(args.json, flight.__dict__, indent=2)
        print(f"wrote {p}")
    if args.plot:
        _plot_flight(flight, args.plot)
    return 0


def describe_air(scenario: Any, air: dict[str, Any]) -> str:
    """One line naming the flight's wind (the option's, else the scenario's) and aerodynamics:
    ``wind: dryden (light intensity, mean [0, 0, 0] m/s), aero: paper``."""
    wind = air.get("wind")
    if wind is None:
        wind = json.loads(quadsmc.scenario_json(scenario)).get("wind")
    # Unset, the model is the vehicle's: the paper vehicle's is `paper`, the presets' `full`.
    vehicle = air.get("vehicle")
    default = {None: "paper", "paper": "paper", "crazyflie": "full", "iris": "full"}.get(
        vehicle, "the vehicle's")
    aero = air.get("aero", default)
    if isinstance(aero, dict):
        model = aero.get("model") or default
        aero = model + (" + ground effect" if aero.get("ground_effect") else "")
    return f"wind: {_describe_wind(wind)}, aero: {aero}"


def _vector(v: Any) -> str:
    return "[" + ", ".join(f"{float(x):g}" for x in v) + "] m/s"


def _describe_wind(wind: Any) -> str:
    if wind is None or wind is False or wind in ("off", "none"):
        return "none"
    if isinstance(wind, str):
        return f"dryden ({wind} intensity)"
    model = str(wind.get("model"))
    if model == "constant":
        return f"constant {_vector(wind['velocity'])}"
    if model == "dryden":
        what = f"{wind['intensity']} intensity" if wind.get("intensity") else "sigma " + \
            _vector(wind.get("sigma") or [])
        return f"dryden ({what}, mean {_vector(wind.get('mean') or [0, 0, 0])})"
    if model == "gust":
        return (f"gust {_vector(wind['amplitude'])} at {float(wind['start']):g} s for "
                f"{float(wind['duration']):g} s")
    if model == "sine":
        return f"sine, amplitude {_vector(wind['amplitude'])}"
    return model


def _plot_flight(flight: Any, path: str) -> None:
    from quadsmc.control.flight import CHANNELS
    from quadsmc.gym.render import agg_figure

    fig = agg_figure(10, 6, dpi=100)
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    s = flight.samples
    ax3.plot(*s["ref_position"].T, "--", color="tab:gray", label="reference")
    ax3.plot(*s["position"].T, color="tab:blue", label="flown")
    ax3.set_title(f"{flight.controller} on {flight.scenario}")
    ax3.legend()
    ax = fig.add_subplot(1, 2, 2)
    for i, name in enumerate(CHANNELS[2:], start=2):
        ax.plot(flight.time, flight.errors[:, i], label=f"e_{name}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("error")
    ax.legend()
    fig.tight_layout()
    files.save_figure(fig, path)  # in the format the suffix names (x.pdf: a PDF)
    print(f"wrote {path}")
