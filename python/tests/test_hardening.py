"""Hostile input, generated (hypothesis): no abort, no hang, Ctrl-C at once, no silent NaN, no
free lunch for the tuner. One property per class of the hardening issue; each call is bounded
in time and ends in an exception naming the argument, or in a documented result
(docs/LIMITS.md)."""

from __future__ import annotations

import math
import signal
import textwrap
import time
from typing import Any, Callable

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import quadsmc
from quadsmc import QuadSMCEnv, QuadSMCVectorEnv
from quadsmc.cli import main
from quadsmc.control.tuning import tune

# Few examples, each call bounded: the whole file adds well under a minute to the suite.
FEW = settings(
    max_examples=15,
    deadline=5000,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


def refused(call: Callable[[], Any], field: str, kinds: tuple = (ValueError, TypeError)) -> None:
    """``call`` raises one of ``kinds`` whose message names ``field``, within 2 s."""
    t = time.perf_counter()
    with pytest.raises(kinds) as e:
        call()
    assert field in str(e.value), f"{field!r} not in {e.value!r}"
    assert time.perf_counter() - t < 2.0


huge_ints = st.integers(min_value=2**40, max_value=2**63)
negative_ints = st.integers(max_value=-1, min_value=-(2**70))


# 1. sizes that allocate are bounded ---------------------------------------------------------
@FEW
@given(n=huge_ints)
def test_sizes_are_bounded(n: int) -> None:
    refused(lambda: tune(particles=n, iterations=1, progress=False), "particles")
    refused(lambda: tune(particles=2, iterations=n, progress=False), "iterations")
    refused(lambda: QuadSMCVectorEnv(num_envs=n), "num_envs")
    env = QuadSMCEnv()
    env.reset(seed=0)
    refused(lambda: env.native.reference_path(n), "n")
    refused(lambda: quadsmc.fly(duration=float(n)), "duration")
    refused(lambda: quadsmc.fly(duration=10.0, record_every=1, physics_hz=1e6), "record_every")
    refused(lambda: QuadSMCVectorEnv(num_envs=2**70), "num_envs")
    refused(lambda: tune(particles=2**70, progress=False), "particles")


# 2. rates and substeps: bounded in every constructor ----------------------------------------
@FEW
@given(
    physics=st.floats(min_value=1e-300, max_value=1e300),
    control=st.floats(min_value=1e-300, max_value=1e300),
)
def test_rates_are_bounded(physics: float, control: float) -> None:
    t = time.perf_counter()
    try:
        env = QuadSMCEnv(physics_hz=physics, control_hz=control, episode_seconds=0.01)
    except ValueError as e:
        assert "physics_hz" in str(e) or "control_hz" in str(e) or "episode_seconds" in str(e)
    else:
        assert env.config.substeps <= quadsmc_limits()["MAX_SUBSTEPS"]
        env.reset(seed=0)
        env.step(env.hover_action)
    assert time.perf_counter() - t < 5.0


def quadsmc_limits() -> dict[str, float]:
    from quadsmc import _core

    return dict(_core.LIMITS)


def test_json_config_with_huge_substeps_is_refused() -> None:
    from quadsmc import _core

    text = QuadSMCEnv().config.to_json()
    bad = text.replace('"substeps":10', '"substeps":18446744073709551615')
    assert bad != text
    refused(lambda: _core.EnvConfig.from_json(bad), "substeps")


# 3. Ctrl-C: a plain KeyboardInterrupt within a second ----------------------------------------
LONG_CALLS = {
    "fly_batch": "quadsmc.fly_batch([dict(scenario='hover', duration=2000.0, backend='analytic')"
    " for _ in range(64)], metrics='cheap')",
    "fly": "quadsmc.fly('hover', duration=20000.0, backend='analytic', metrics='none')",
    "tune": "from quadsmc.control.tuning import tune; tune(particles=200, iterations=1000,"
    " progress=False)",
    "vector_step": "v = quadsmc.QuadSMCVectorEnv(num_envs=256, physics_hz=100000.0,"
    " control_hz=10.0, backend='analytic'); v.reset(seed=0);"
    " [v.step(np.zeros((256, 4), np.float32)) for _ in range(100)]",
}


@pytest.mark.parametrize("name", sorted(LONG_CALLS))
def test_sigint_stops_long_calls_at_once(name: str, python_child) -> None:
    script = textwrap.dedent(
        f"""
        import sys, time
        import numpy as np
        import quadsmc
        print("ready", flush=True)
        try:
            {LONG_CALLS[name]}
        except KeyboardInterrupt:
            print("interrupted", time.perf_counter(), flush=True)
            sys.exit(3)
        print("finished", flush=True)
        """
    )
    p = python_child(script)
    try:
        assert p.stdout is not None
        assert p.stdout.readline().strip() == "ready"
        time.sleep(1.0)  # well inside the call
        assert p.poll() is None, "the call ended before the signal"
        sent = time.perf_counter()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=10)
        latency = time.perf_counter() - sent
    finally:
        if p.poll() is None:
            p.kill()
    print(f"{name}: KeyboardInterrupt {latency * 1000:.0f} ms after SIGINT")
    assert p.returncode == 3, (out, err)
    assert "interrupted" in out
    assert "PanicException" not in err and "panicked" not in err, err
    assert latency < 1.0, f"{name}: {latency:.3f} s"


# 4. non-finite reference / measurement ------------------------------------------------------
@FEW
@given(period=st.floats(min_value=1e-320, max_value=1e-6), power=st.floats(1e11, 1e300))
def test_non_finite_references_and_noise_are_refused(period: float, power: float) -> None:
    sine = {"type": "sine", "offset": 1.0, "amplitude": 1.0, "period": period, "phase": 0.0}
    still = {"type": "constant", "value": 0.0}
    scen = {"name": "s", "duration": 1.0,
            "reference": {"x": sine, "y": still, "z": still, "yaw": still}}
    refused(lambda: QuadSMCEnv(scen), "period")
    refused(lambda: QuadSMCEnv(noise={"power": power, "sample_time": 0.01}), "noise.power")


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


# 5. physical ranges, named as passed ---------------------------------------------------------
@FEW
@given(
    name=st.sampled_from(["omega_max", "motor_time_constant"]),
    value=st.floats(min_value=1e6, max_value=1e300),
)
def test_physical_ranges(name: str, value: float) -> None:
    refused(lambda: QuadSMCEnv(**{name: value}), name)
    refused(lambda: quadsmc.fly(duration=0.01, **{name: value}), name)


@FEW
@given(param=st.sampled_from(["m", "ix", "l", "b"]), value=st.floats(1e5, 1e300))
def test_params_have_maxima(param: str, value: float) -> None:
    refused(lambda: QuadSMCEnv(params={param: value}), param)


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


# 7. empty flights never score -----------------------------------------------------------------
@FEW
@given(duration=st.floats(min_value=1e-12, max_value=4e-4))
def test_empty_flights_are_refused(duration: float) -> None:
    refused(lambda: quadsmc.fly(duration=duration), "duration")
    refused(lambda: tune(duration=duration, particles=2, iterations=1,
                                 progress=False), "duration")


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


# 8. CLI: one line, non-zero, before the work ------------------------------------------------
@pytest.mark.parametrize(
    "argv",
    [
        ["fly", "--seed", "-1"],
        ["fly", "--duration", "nan"],
        ["fly", "--physics-hz", "0"],
        ["tune", "--particles", "-3"],
        ["tune", "--iterations", "0"],
        ["bench", "--substeps", "0"],
        ["bench", "--seconds", "nan"],
        ["bench", "--num-envs", "1,,2"],
    ],
)
def test_cli_bad_arguments(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code != 0
    err = capsys.readouterr().err
    assert "Traceback" not in err and argv[1] in err, err


def test_cli_checks_outputs_before_flying(tmp_path: Any, capsys: Any) -> None:
    a_file = tmp_path / "f"
    a_file.write_text("x")
    t = time.perf_counter()
    for argv in (
        ["fly", "--duration", "0.1", "--json", str(a_file / "out.json")],
        ["fly", "--duration", "0.1", "--json", str(tmp_path)],
        ["reproduce", "--out", str(a_file)],
        ["tune", "--report", str(a_file / "r.json")],
    ):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code != 0
        err = capsys.readouterr().err
        assert "cannot write" in err and "Traceback" not in err, err
    assert time.perf_counter() - t < 2.0  # refused before any flight


def test_cli_writes_atomically(tmp_path: Any) -> None:
    out = tmp_path / "sub" / "flight.json"
    assert main(["fly", "--duration", "0.05", "--json", str(out)]) == 0
    assert out.exists() and not list(out.parent.glob(".*.tmp"))


# 9. errors name the field --------------------------------------------------------------------
@FEW
@given(n=negative_ints)
def test_negative_counts_name_the_field(n: int) -> None:
    refused(lambda: QuadSMCVectorEnv(num_envs=n), "num_envs")
    refused(lambda: quadsmc.fly(duration=0.01, seed=n), "seed")
    refused(lambda: quadsmc.fly(duration=0.01, record_every=n), "record_every")
    refused(lambda: tune(particles=n, progress=False), "particles")


@FEW
@given(bad=st.one_of(st.text(max_size=5), st.booleans(), st.lists(st.floats(), max_size=2)))
def test_wrong_types_name_the_field(bad: Any) -> None:
    refused(lambda: QuadSMCEnv(control_hz=bad), "control_hz", (TypeError,))
    refused(lambda: quadsmc.fly(duration=bad), "duration", (TypeError,))


def test_wrong_length_arrays_name_the_field() -> None:
    refused(lambda: QuadSMCEnv(termination={"altitude": [0.0, 1.0, 2.0]}), "altitude")


# 10. no silent changes ------------------------------------------------------------------------
def test_rounded_episodes_warn() -> None:
    with pytest.warns(UserWarning, match="whole number of control steps"):
        QuadSMCEnv(episode_seconds=1.004)


def test_unknown_reset_options_are_refused() -> None:
    env = QuadSMCEnv()
    refused(lambda: env.reset(seed=0, options={"x0": 1}), "x0")
    venv = QuadSMCVectorEnv(num_envs=2)
    refused(lambda: venv.reset(seed=0, options={"x0": 1}), "x0")


@FEW
@given(seed=st.integers(2**64 - 7, 2**64 - 1))
def test_vector_seeds_do_not_wrap(seed: int) -> None:
    venv = QuadSMCVectorEnv(num_envs=8)
    refused(lambda: venv.reset(seed=seed), "seed")


@FEW
@given(bound=st.floats(max_value=0.0, allow_infinity=False, allow_nan=False))
def test_negative_stop_bounds_are_refused(bound: float) -> None:
    refused(lambda: quadsmc.fly(duration=0.01, stop={"max_tilt": bound}), "max_tilt")


@FEW
@given(x=st.floats(0.1, 10.0))
def test_numpy_scalars_are_accepted_everywhere(x: float) -> None:
    a = QuadSMCEnv(params={"m": np.float32(0.5 + x / 100)}, omega_max=np.float32(700.0))
    b = QuadSMCEnv(params={"m": float(np.float32(0.5 + x / 100))}, omega_max=700.0)
    assert a.config.params == b.config.params


def test_bool_is_not_a_number() -> None:
    refused(lambda: QuadSMCEnv(control_hz=True), "control_hz", (TypeError,))
    refused(lambda: quadsmc.fly(physics_hz=True), "physics_hz", (TypeError,))
    refused(lambda: tune(particles=True, progress=False), "particles", (TypeError,))
