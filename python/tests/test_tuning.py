"""The PSO tuner and the Table 3 reproduction from Python."""

from __future__ import annotations

import pytest

import quadsmc
from quadsmc.control import tuning

SMALL = {"particles": 6, "iterations": 3, "duration": 1.0, "warm_start": True, "progress": False}


def test_tune_is_deterministic_and_thread_independent():
    a = tuning.tune("msmc", "hover", seed=3, threads=1, **SMALL)
    b = tuning.tune("msmc", "hover", seed=3, threads=2, **SMALL)
    assert a["gains"] == b["gains"] and a["best_cost"] == b["best_cost"]
    assert a["evaluations"] == 18 and len(a["best_costs"]) == 3
    # The warm start is Table 2: the best is at least as good as the paper's gains.
    paper = quadsmc.fly("hover", "msmc", backend="analytic", duration=1.0, metrics="cheap")
    assert a["best_cost"] <= paper.cf1 + 1e-9
    # The result is a preset the controllers take directly.
    flight = quadsmc.fly("hover", "msmc", gains=a["gains"], backend="analytic", duration=1.0)
    assert flight.completed


def test_tune_reports_progress():
    events = []
    tuning.tune("smc", "hover", callback=lambda e, i: events.append((e, i)), **SMALL)
    iterations = [i for e, i in events if e == "iteration"]
    assert [int(i["iteration"]) for i in iterations] == [1, 2, 3]
    assert iterations[-1]["evaluations"] == 18


def test_callback_errors_stop_the_run():
    def boom(event, info):
        raise KeyError("stop here")

    with pytest.raises(KeyError, match="stop here"):
        tuning.tune("msmc", "hover", callback=boom, **SMALL)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"controller": "pid"}, "unknown reaching law `pid`"),
        ({"scenario": "nope"}, "unknown scenario"),
        ({"backend": "ode"}, "unknown backend"),
        ({"particles": 0}, "particles"),
        ({"cost": "cf3"}, "cf3"),
        ({"boundary": "bounce"}, "bounce"),
        ({"fix": {"lambda9": 1.0}}, "lambda9"),
        ({"threads": 0}, "threads"),
    ],
)
def test_tune_bad_input(kwargs, match):
    args = dict(SMALL, **kwargs)
    controller = args.pop("controller", "msmc")
    with pytest.raises(ValueError, match=match):
        tuning.tune(controller, **args)
