"""Non-finite numbers never pass silently: an episode's observations and rewards stay finite
or the episode ends as ``non_finite``, metrics that overflow say why, and the tuner cannot
score a candidate by not flying."""

from __future__ import annotations

import math

import numpy as np
from conftest import FEW, refused
from hypothesis import given
from hypothesis import strategies as st

import quadsmc
from quadsmc import QuadSMCEnv
from quadsmc.control.tuning import tune


@FEW
@given(seed=st.integers(0, 2**64 - 1))
def test_episode_observations_are_finite_or_end_non_finite(seed: int) -> None:
    env = QuadSMCEnv(episode_seconds=0.3, noise={"power": 1e6, "sample_time": 0.01})
    obs, _ = env.reset(seed=seed)
    assert np.isfinite(obs).all()
    rng = np.random.default_rng(seed % 2**32)
    while True:
        obs, reward, term, trunc, info = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
        assert np.isfinite(obs).all() and math.isfinite(reward)
        if term or trunc:
            assert info["end_reason"] in {"tilt", "ground_impact", "out_of_bounds",
                                          "non_finite", "time_limit"}
            break



# 6. metrics finite or explained -------------------------------------------------------------
def test_non_finite_metrics_are_explained() -> None:
    gains = {"lambda": [1e200] * 6, "k": [1e200] * 6, "r": [1e200] * 6}
    try:
        f = quadsmc.fly(duration=0.5, gains=gains, backend="analytic")
    except ValueError as e:  # refusing absurd gains is also a documented answer
        assert "gain" in str(e) or "lambda" in str(e)
        return
    assert isinstance(f.cf1, float) and isinstance(f.cf2, float)
    s = f.summary()
    assert isinstance(s["cf1"], float)
    if not (math.isfinite(f.cf1) and math.isfinite(f.cf2)):
        assert f.metrics_issue is not None and "cf1" in f.metrics_issue


def test_tuner_cannot_beat_a_real_flight_by_not_flying() -> None:
    real = quadsmc.fly("hover", duration=2.0, backend="analytic", ground=False).cf1
    refused(lambda: tune(duration=1e-9, particles=2, iterations=1, progress=False),
            "duration")
    refused(lambda: quadsmc.fly(physics_hz=1e-3, duration=0.5), "physics_hz")
    # Gains whose first command overflows stop the flight at step 0: no metrics, not CF1 = 0.
    huge = {"lambda": [1e300] * 6, "k": [1e300] * 6, "r": [1e300] * 6}
    f = quadsmc.fly("hover", duration=2.0, backend="analytic", ground=False, gains=huge)
    if f.steps == 0:
        assert math.isnan(f.cf1) and f.metrics_issue is not None
    # ... and the tuner penalises them far above the real flight.
    r = tune(duration=2.0, particles=4, iterations=2, progress=False,
                     bound={"lambda": (1e300, 1.5e300), "k": (1e300, 1.5e300)})
    print(f"real flight CF1 {real:.6g}, tuner's best cost over stopped flights "
          f"{r['best_cost']:.6g}")
    assert r["best_cost"] > real


