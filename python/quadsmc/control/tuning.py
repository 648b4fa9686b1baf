"""PSO gain tuning, run by the Rust core.

``tune`` wraps ``quadsmc_controllers::tuning::tune`` (the paper's Section 5 PSO by default:
``TuneOptions``' defaults, ``_core.OPTIONS["tune"]``; each evaluation is one closed-loop
flight, the swarm evaluated in parallel). It releases the GIL; ``progress=True`` shows a tqdm
bar. (The paper comparison is :mod:`quadsmc.paper.report`.)
"""

from __future__ import annotations

import numbers
from typing import Any, Callable, Optional

from quadsmc import _core

__all__ = ["tune"]


def tune(
    controller: Optional[str] = None,
    scenario: Any = "hover",
    *,
    progress: bool = True,
    callback: Optional[Callable[[str, dict[str, float]], None]] = None,
    executor: Any = "local",
    address: Optional[str] = None,
    chunk_size: Optional[int] = None,
    **options: Any,
) -> dict[str, Any]:
    """Tunes ``controller``'s gains (``smc``, ``s-smc``, ``ssf-smc``, ``msmc``; default
    ``msmc``) on ``scenario``.

    ``options`` are the keywords of the core's ``TuneOptions`` (``_core.OPTIONS["tune"]`` lists
    them with their defaults, the paper's: ``backend``, ``actuator``, ``omega_max``,
    ``motor_time_constant``, ``params``, ``extra_scenarios``, ``cascade``, ``ground``, ``cost``,
    ``particles``, ``iterations``, ``seed``, ``duration``, ``lower``, ``upper``, ``bound``,
    ``inertia``, ``cognitive``, ``social``, ``velocity_clamp``, ``boundary``, ``fix``,
    ``warm_start``, ``method``, ``threads``), checked once by the core (errors name them).

    Returns the tuner's report: ``gains`` (a preset: pass it as ``gains=`` or save it as
    ``.json``), ``best_cost``, ``best_metrics``, ``history``, ``evaluations``,
    ``wall_time_s``, ... ``cost`` is ``"cf1"``, ``"cf2"`` or a weighted sum such as
    ``"cf1 + 0.001*energy.u1"`` (default: the paper's for the scenario). ``fix`` pins gains
    or groups (``{"lambda": 10.0}``), ``bound`` narrows their ranges (``{"k": (0.0, 50.0)}``),
    both in the dict's order; ``ground`` flies with the ground collider (off, as the paper's
    model). The defaults and errors are those of ``quadsmc_controllers::tuning::TuneOptions``.
    ``method`` is the search: ``"paper"`` (the paper's PSO, default), ``"auto"`` (the best
    cold-start search, CMA-ES in a log-scaled box), ``"log-pso"``, ``"feasible-pso"``,
    ``"staged"``, ``"restarts"``, ``"cmaes"`` (docs/TUNING.md); the report's ``method`` and
    ``demand`` (peak and RMS rotor speeds, share of time at ω_max of the best gains) say what
    was run and what the gains ask of the rotors. Deterministic for a seed, whatever the
    thread count.

    For another vehicle or task: ``actuator="rotor_speeds"`` with ``omega_max`` (rad/s) and
    ``motor_time_constant`` (s, a first-order motor lag) tunes for real rotors; ``params``
    overrides Table 1 parameters by name (``{"m": 0.8, "l": 0.2}``; controller model and plant
    alike); ``extra_scenarios`` (preset names or scenario files; ``"paper"`` for all eight) are
    flown by every evaluation after ``scenario``, the cost being the mean over the set and a
    crash in any of them a failure. ``cascade`` is ``"paper"`` (``U1 = Uz``, no tilt clamp) or
    ``"rotor"`` (tilt-compensated thrust, tilt set-points clamped to 0.6 rad); by default the
    paper's for the wrench and ``"rotor"`` for rotor speeds.

    ``executor`` says where each batch of flights runs: ``"local"`` (this machine's cores,
    ``threads`` of them) or ``"ray"``: Ray tasks of ``chunk_size`` flights each on the cluster
    at ``address`` (or a local one started here; the ``ray`` extra,
    :mod:`quadsmc.distributed.executor`),
    with the same result, bit for bit; ``threads`` is the local executor's. A
    :class:`quadsmc.distributed.executor.RayExecutor` (or any callable of its shape,
    ``executor(problem_json, positions) -> [evaluations_json, ...]``) may be passed instead of
    the name. The report's ``executor`` says which ran.
    """
    runner: Any = None
    if executor == "ray":
        from quadsmc.distributed.executor import RayExecutor

        runner = RayExecutor(address, chunk_size=chunk_size)
    elif address is not None or chunk_size is not None:
        raise ValueError("`address` and `chunk_size` are for executor='ray' (an executor "
                         "object has its own)")
    elif executor == "local":
        pass
    elif callable(executor):
        runner = executor
    else:
        raise ValueError(f"invalid value for `executor`: expected 'local', 'ray' or an "
                         f"executor object, got {executor!r}")
    bar = None
    if progress:
        from tqdm import tqdm

        defaults = _core.OPTIONS["tune"]
        n, m = (options.get(k, defaults[k]) for k in ("particles", "iterations"))
        # The core checks the counts; the bar only needs a total when they are whole numbers.
        counts = all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in (n, m))
        name = defaults["controller"] if controller is None else controller
        bar = tqdm(total=int(n) * int(m) if counts else None, desc=f"tune {name}",
                   unit="flight")

    def on_event(event: str, info: dict[str, float]) -> None:
        if bar is not None:
            bar.n = int(info["evaluations"])
            if event == "iteration":
                bar.set_postfix(best=f"{info['best_cost']:.5g}", refresh=False)
            bar.refresh()
        if callback is not None:
            callback(event, info)

    try:
        extra = options.get("extra_scenarios")
        if extra is not None and not isinstance(extra, (str, list, tuple)):
            options["extra_scenarios"] = list(extra)
        report: dict[str, Any] = _core.tune(
            controller,
            scenario,
            callback=on_event if (bar is not None or callback is not None) else None,
            executor=runner,
            **options,
        )
        report["executor"] = "local" if runner is None else (
            "ray" if executor == "ray" else type(runner).__name__)
        return report
    finally:
        if bar is not None:
            bar.close()
