"""quadsmc.files writes every output atomically; quadsmc.tables formats every table and number
(one function per format the outputs use)."""

from __future__ import annotations

import json
import os
import stat

import numpy as np
import pytest

from quadsmc import files, tables


def test_writes_replace_the_file_whole_and_leave_no_temporary(tmp_path):
    p = tmp_path / "a" / "b" / "out.json"  # missing parents are made
    assert files.write_json(p, {"x": np.float32(1.5), "v": np.arange(3)}, indent=1) == p
    assert json.loads(p.read_text()) == {"x": 1.5, "v": [0, 1, 2]}
    files.write_text(p, "second")
    assert p.read_text() == "second"
    files.write_bytes(p, b"\x00third")
    assert p.read_bytes() == b"\x00third"
    assert sorted(os.listdir(p.parent)) == ["out.json"]


def test_a_failed_write_keeps_the_old_file(tmp_path):
    p = tmp_path / "out.json"
    files.write_text(p, "old")
    with pytest.raises(TypeError, match="not JSON-serialisable"):
        files.write_json(p, {"bad": object()})
    with pytest.raises(ZeroDivisionError):
        files._atomic(p, lambda f: (f.write(b"half"), 1 / 0))
    assert p.read_text() == "old" and os.listdir(tmp_path) == ["out.json"]


def test_files_get_the_mode_open_would_give(tmp_path):
    old = os.umask(0o022)
    try:
        p = files.write_text(tmp_path / "m.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(p.stat().st_mode) == 0o644


def test_figures_and_archives(tmp_path):
    pytest.importorskip("matplotlib")
    from quadsmc.gym.render import agg_figure

    fig = agg_figure(2, 2, dpi=50)
    fig.add_subplot(1, 1, 1).plot([0, 1], [1, 0])
    p = files.save_figure(fig, tmp_path / "f.png")
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    z = files.savez(tmp_path / "s.npz", compressed=True, a=np.arange(4))
    assert np.array_equal(np.load(z)["a"], np.arange(4))
    assert sorted(os.listdir(tmp_path)) == ["f.png", "s.npz"]


def test_text_keeps_newlines_as_given(tmp_path):
    p = files.write_text(tmp_path / "c.csv", "a,b\r\n1,2\r\n", newline="")
    assert p.read_bytes() == b"a,b\r\n1,2\r\n"


@pytest.mark.parametrize("fmt, value, text", [
    (tables.measured, None, "–"), (tables.measured, True, "yes"),
    (tables.measured, 0.123456, "0.1235"),
    (tables.measured, float("nan"), "nan"), (tables.measured, 3, "3"),
    (tables.metric, None, "–"), (tables.metric, float("inf"), "∞"), (tables.metric, 3, "3"),
    (tables.metric, 0.123456, "0.1235"),
    (tables.rate, None, "–"), (tables.rate, 2.5e6, "2.50 M"), (tables.rate, 45_600.0, "45.6 k"),
    (tables.rate, 1234.0, "1,234"), (tables.rate, 12.34, "12.3"),
    (tables.count, 1234567.4, "1,234,567"), (tables.significant, 2.0 / 3, "0.6667"),
    (tables.significant, "msmc", "msmc"),
])
def test_each_number_format(fmt, value, text):
    assert fmt(value) == text


def test_tables():
    assert tables.metric(0.123456, 2) == "0.12"
    assert tables.markdown_table(["a", "b"], [["x", 0.5], [None, "y"]]) == (
        "| a | b |\n|---|---|\n| x | 0.5 |\n| – | y |\n")
    assert tables.text_table([{"k": "ise", "v": 0.25}, {"k": "cf1"}], ["k", "v"]) == (
        "k    v   \n---  ----\nise  0.25\ncf1      ")
