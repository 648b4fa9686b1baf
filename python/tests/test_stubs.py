"""The type stubs of the native module match it (mypy's stubtest)."""

from __future__ import annotations

import subprocess
import sys

import pytest


def test_stubs_match_the_native_module():
    pytest.importorskip("mypy")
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
