"""The type stubs of the native module match it (mypy's stubtest). Without mypy the check is
skipped on a developer's machine but fails in CI (``CI`` set in the environment), where a
missing tool must not pass for a green check."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys

import pytest


def require_tool(module: str) -> None:
    """Skips the test when ``module`` is not installed, or fails it when ``CI`` is set."""
    if importlib.util.find_spec(module) is not None:
        return
    if os.environ.get("CI"):
        pytest.fail(f"{module} is not installed, and CI is set: the check cannot be skipped")
    pytest.skip(f"{module} is not installed")


def test_stubs_match_the_native_module():
    require_tool("mypy")
    r = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "quadsmc._core"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stdout + r.stderr


def test_package_is_typed():
    import importlib.resources

    assert importlib.resources.files("quadsmc").joinpath("py.typed").is_file()
    assert importlib.resources.files("quadsmc").joinpath("_core.pyi").is_file()


def test_a_missing_tool_fails_in_ci_and_skips_elsewhere(monkeypatch):
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="CI is set"):
        require_tool("no_such_tool_quadsmc")
    monkeypatch.delenv("CI")
    with pytest.raises(pytest.skip.Exception):
        require_tool("no_such_tool_quadsmc")
    require_tool("pytest")  # an installed one passes
