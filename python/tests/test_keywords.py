"""The env's keyword arguments are one list (``_core.ENV_KEYWORDS``): the stub, the native
``EnvConfig`` and the Python front ends agree with it."""

from __future__ import annotations

import ast
import importlib.resources
from typing import Any

import pytest

import quadsmc
from quadsmc import _core
from quadsmc.gym.env import ENV_KEYWORDS, QuadSMCEnv, make_config
from quadsmc.gym.vector import QuadSMCVectorEnv


def _stub_env_config_new() -> ast.FunctionDef:
    text = importlib.resources.files("quadsmc").joinpath("_core.pyi").read_text()
    tree = ast.parse(text)
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "EnvConfig")
    return next(f for f in cls.body if isinstance(f, ast.FunctionDef) and f.name == "__new__")


def _stub_defaults() -> dict[str, Any]:
    new = _stub_env_config_new()
    return {
        a.arg: ast.literal_eval(d)
        for a, d in zip(new.args.kwonlyargs, new.args.kw_defaults)
        if d is not None
    }


def test_the_stub_lists_the_native_keywords_in_order():
    new = _stub_env_config_new()
    assert [a.arg for a in new.args.kwonlyargs] == list(_core.ENV_KEYWORDS)
    assert tuple(_core.ENV_KEYWORDS) == ENV_KEYWORDS


def test_every_keyword_is_accepted_with_its_stub_default():
    defaults = _stub_defaults()
    assert set(defaults) == set(ENV_KEYWORDS)
    reference = _core.EnvConfig("hover")
    for key, value in defaults.items():
        # Each keyword exists natively, and the stub's default is the native one.
        assert _core.EnvConfig("hover", **{key: value}) == reference, key
        assert make_config("hover", **{key: value}) == reference, key


def test_the_stub_defaults_are_the_structs():
    """The stub's defaults are ``_core.OPTIONS`` (the option structs' ``Default``); ``None``
    in the stub stands for a default that is ``None`` or a dict/list (its empty form)."""
    assert list(_core.OPTIONS["env"]) == list(_core.ENV_KEYWORDS)
    for key, value in _stub_defaults().items():
        core = _core.OPTIONS["env"][key]
        if value is None:
            assert core is None or isinstance(core, (dict, list)), key
        else:
            assert value == core, key


def test_the_front_ends_take_exactly_these_keywords():
    kwargs = {"episode_seconds": 0.05, "ground": False}
    assert QuadSMCEnv(**kwargs).config == make_config(**kwargs)
    assert QuadSMCVectorEnv(num_envs=2, **kwargs).config == make_config(**kwargs)
    with pytest.raises(TypeError, match=r"unexpected keyword argument\(s\) \['controlhz'\]"):
        make_config(controlhz=100.0)
    with pytest.raises(TypeError, match=r"known: .*'control_hz'"):
        _core.EnvConfig("hover", controlhz=100.0)


def test_channels_are_one_vocabulary():
    assert quadsmc.CHANNELS == ["phi", "theta", "psi", "x", "y", "z"]
    assert quadsmc.ENV_CHANNELS == ["x", "y", "z", "psi"]
    assert set(quadsmc.ENV_CHANNELS) <= set(quadsmc.CHANNELS)


def test_import_quadsmc_imports_every_public_module():
    for name in quadsmc.__all__:
        assert hasattr(quadsmc, name), name
