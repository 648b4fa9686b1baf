"""Output files: no data lost, nothing clobbered (quadsmc.files).

One file is written through what is at its path (a symlink's target, a device, a FIFO) with the
mode a plain ``open`` would give; one run's files (``reproduce``, ``benchmark``, ``train``)
appear together or not at all, and a run's directory holds no file of an earlier run."""

from __future__ import annotations

import errno
import json
import os
import stat
import threading
from pathlib import Path

import numpy as np
import pytest

from quadsmc import files

NOBODY = 65534


@pytest.fixture
def unprivileged(tmp_path):
    """A directory of the test's own, with the process running as a non-root user: as root it
    drops to ``nobody`` (the effective ids, restored after) in a directory ``nobody`` owns,
    since root writes into read-only directories and may create files in /dev."""
    if os.geteuid() != 0:
        yield tmp_path
        return
    import shutil
    import tempfile

    d = Path(tempfile.mkdtemp(prefix="quadsmc-nobody-"))  # /tmp: traversable by nobody
    os.chown(d, NOBODY, NOBODY)
    os.setegid(NOBODY)
    os.seteuid(NOBODY)
    try:
        yield d
    finally:
        os.seteuid(0)
        os.setegid(0)
        shutil.rmtree(d, ignore_errors=True)


def _umask(mask: int):
    class _Set:
        def __enter__(self) -> None:
            self.old = os.umask(mask)

        def __exit__(self, *exc: object) -> None:
            os.umask(self.old)

    return _Set()


def _snapshot(d: Path) -> dict[str, bytes]:
    """Every file under ``d`` (hidden ones too) and its bytes."""
    return {p.relative_to(d).as_posix(): p.read_bytes() for p in sorted(d.rglob("*"))
            if p.is_file()}


# --- one file -------------------------------------------------------------------------------


def test_a_symlink_has_its_target_written_and_stays_a_link(tmp_path):
    target = tmp_path / "real" / "out.json"
    target.parent.mkdir()
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    assert files.write_json(link, {"a": 1}) == link
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert json.loads(target.read_text()) == {"a": 1}
    files.savez(link, a=np.arange(3))  # every writer goes the same way
    assert link.is_symlink() and np.array_equal(np.load(target)["a"], np.arange(3))
    assert sorted(os.listdir(target.parent)) == ["out.json"]  # no temporary left


def test_a_dangling_symlink_creates_its_target(tmp_path):
    link = tmp_path / "link.txt"
    link.symlink_to("made.txt")  # relative, as ln -s gives it
    files.write_text(link, "new")
    assert link.is_symlink() and (tmp_path / "made.txt").read_text() == "new"


@pytest.mark.parametrize("as_user", [False, True], ids=["as-is", "non-root"])
def test_dev_null_is_written_through_and_stays_a_device(request, tmp_path, as_user):
    if as_user:
        tmp_path = request.getfixturevalue("unprivileged")
    files.write_json("/dev/null", {"a": np.arange(3)})
    files.write_bytes(os.devnull, b"x")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    link = tmp_path / "null"  # through a symlink too
    link.symlink_to("/dev/null")
    files.write_text(link, "x")
    assert link.is_symlink() and stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_a_fifo_is_written_through_not_replaced(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    files.write_json(fifo, {"a": 1})
    reader.join(10)
    assert got == [b'{"a": 1}']
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and os.listdir(tmp_path) == ["pipe"]


def test_a_directory_is_refused_by_name(tmp_path):
    with pytest.raises(IsADirectoryError) as e:
        files.write_text(tmp_path, "x")
    assert e.value.filename == str(tmp_path)


@pytest.mark.parametrize("mask, mode", [(0o022, 0o644), (0o027, 0o640), (0o002, 0o664),
                                        (0o077, 0o600)])
def test_a_new_file_gets_0666_less_the_umask(tmp_path, mask, mode):
    with _umask(mask):
        p = files.write_text(tmp_path / "m.txt", "x")
        z = files.savez(tmp_path / "m.npz", a=np.zeros(1))
    assert stat.S_IMODE(p.stat().st_mode) == mode
    assert stat.S_IMODE(z.stat().st_mode) == mode


@pytest.mark.parametrize("mode", [0o600, 0o644, 0o640, 0o755])
def test_an_existing_file_keeps_its_mode(tmp_path, mode):
    p = tmp_path / "keep.json"
    p.write_text("old")
    p.chmod(mode)
    with _umask(0o077 if mode != 0o600 else 0o000):  # a umask that would give another mode
        files.write_json(p, [1])
    assert stat.S_IMODE(p.stat().st_mode) == mode and p.read_text() == "[1]"


def test_an_unwritable_place_is_named_not_the_temporary(unprivileged):
    d = unprivileged / "ro"
    d.mkdir()
    d.chmod(0o555)
    try:
        with pytest.raises(PermissionError) as e:
            files.write_json(d / "out.json", {})
        assert e.value.filename == str(d / "out.json") and ".tmp" not in str(e.value)
        with pytest.raises(PermissionError) as e:
            files.write_json(d / "sub" / "out.json", {})  # a parent it cannot make
        assert e.value.filename == str(d / "sub" / "out.json")
    finally:
        d.chmod(0o755)


def test_a_writable_file_in_a_read_only_directory_is_written_as_open_would(unprivileged):
    d = unprivileged / "ro"
    d.mkdir()
    (d / "out.json").write_text("old")
    d.chmod(0o555)
    try:
        files.write_json(d / "out.json", {"a": 1})
        assert json.loads((d / "out.json").read_text()) == {"a": 1}
    finally:
        d.chmod(0o755)


def test_a_full_disk_is_named_by_the_target_and_keeps_the_old_file(tmp_path):
    p = files.write_text(tmp_path / "out.json", "old")

    def full(f: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError) as e:
        files._atomic(p, full)
    assert e.value.errno == errno.ENOSPC and e.value.filename == str(p)
    assert p.read_text() == "old" and os.listdir(tmp_path) == ["out.json"]


@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG"), (".pdf", b"%PDF"),
                                           (".svg", b"<?xml")])
def test_a_figure_is_written_in_the_format_its_suffix_names(tmp_path, suffix, magic):
    pytest.importorskip("matplotlib")
    from quadsmc.gym.render import agg_figure

    fig = agg_figure(2, 2, dpi=50)
    fig.add_subplot(1, 1, 1).plot([0, 1], [1, 0])
    p = files.save_figure(fig, tmp_path / f"f{suffix}")
    assert p.read_bytes().startswith(magic)
    for bad in ("f.xyz", "f"):
        with pytest.raises(ValueError, match=f"cannot write '{tmp_path / bad}'"):
            files.save_figure(fig, tmp_path / bad)
    with pytest.raises(ValueError, match="its suffix names pdf"):
        files.save_figure(fig, tmp_path / "g.pdf", format="png")
    assert os.listdir(tmp_path) == [f"f{suffix}"]


def test_fly_plots_a_pdf_and_refuses_an_unknown_suffix_before_flying(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    from quadsmc.cli import main

    pdf = tmp_path / "x.pdf"
    assert main(["fly", "--duration", "0.5", "--plot", str(pdf)]) == 0
    assert pdf.read_bytes().startswith(b"%PDF")
    capsys.readouterr()
    assert main(["fly", "--duration", "0.5", "--plot", str(tmp_path / "x.pfd")]) == 2
    out = capsys.readouterr()
    assert f"cannot write '{tmp_path / 'x.pfd'}'" in out.err and "msmc on" not in out.out


def test_fly_json_into_an_unwritable_place_names_the_target(unprivileged, capsys):
    from quadsmc.cli import main

    d = unprivileged / "ro"
    d.mkdir()
    target = d / "f.json"
    target.write_text("{}")
    target.chmod(0o444)  # the parser's check passes a writable path only; this one is not
    d.chmod(0o555)
    try:
        # As root turned nobody the parser's check (by the real id) passes and the write
        # fails; as a plain user the parser refuses it: either names the path.
        try:
            rc = main(["fly", "--duration", "0.2", "--json", str(target)])
        except SystemExit as e:
            rc = e.code
        assert rc != 0
    finally:
        d.chmod(0o755)
    err = capsys.readouterr().err
    assert str(target) in err and ".tmp" not in err


# --- one run's files ------------------------------------------------------------------------


def test_a_new_run_directory_appears_whole_with_the_umask_mode(tmp_path):
    out = tmp_path / "a" / "run"
    with _umask(0o027), files.run_directory(out, ["x.json", "sub"]) as stage:
        files.write_json(stage / "x.json", 1)
        files.write_text(stage / "sub" / "y.txt", "y")
        assert not out.exists()  # nothing is visible before the run ends
    assert _snapshot(out) == {"x.json": b"1", "sub/y.txt": b"y"}
    assert stat.S_IMODE(out.stat().st_mode) == 0o750
    assert os.listdir(tmp_path / "a") == ["run"]  # no staging directory left


def test_a_failed_first_run_leaves_no_directory(tmp_path):
    out = tmp_path / "a" / "b" / "run"
    with pytest.raises(RuntimeError), files.run_directory(out, ["x.json"]) as stage:
        files.write_json(stage / "x.json", 1)
        raise RuntimeError("the run fails after its first file")
    assert os.listdir(tmp_path) == []  # neither the run nor the parents made for it


def _previous_run(out: Path) -> dict[str, bytes]:
    with files.run_directory(out, ["a.json", "fig", "c.md"]) as stage:
        files.write_json(stage / "a.json", "old a")
        files.write_text(stage / "fig" / "one.png", "old 1")
        files.write_text(stage / "fig" / "two.png", "old 2")
        files.write_text(stage / "c.md", "old c")
    (out / "notes.txt").write_text("the user's")
    return _snapshot(out)


def test_a_run_that_fails_part_way_keeps_the_previous_one(tmp_path):
    before = _previous_run(tmp_path)
    with pytest.raises(OSError, match="No space"), \
            files.run_directory(tmp_path, ["a.json", "fig", "c.md"]) as stage:
        files.write_json(stage / "a.json", "new a")
        raise OSError(errno.ENOSPC, "No space left on device")
    assert _snapshot(tmp_path) == before


def test_a_run_replaces_the_previous_and_removes_its_stale_files(tmp_path):
    _previous_run(tmp_path)
    (tmp_path / "c.md").chmod(0o600)
    with files.run_directory(tmp_path, ["a.json", "fig", "c.md"]) as stage:
        files.write_json(stage / "a.json", "new a")
        files.write_text(stage / "fig" / "one.png", "new 1")
    # c.md was not written this run: removed; fig/ holds this run's figures only; the user's
    # file stays.
    assert _snapshot(tmp_path) == {"a.json": b'"new a"', "fig/one.png": b"new 1",
                                   "notes.txt": b"the user's"}
    with files.run_directory(tmp_path, ["c.md"]) as stage:
        files.write_text(stage / "c.md", "c")
    assert stat.S_IMODE((tmp_path / "c.md").stat().st_mode) == 0o666 & ~files._umask()
    (tmp_path / "c.md").chmod(0o600)
    with files.run_directory(tmp_path, ["c.md"]) as stage:
        files.write_text(stage / "c.md", "c2")
    assert stat.S_IMODE((tmp_path / "c.md").stat().st_mode) == 0o600  # kept


def test_a_rename_that_fails_while_committing_is_undone(tmp_path, monkeypatch):
    before = _previous_run(tmp_path)
    real = os.replace

    def replace(src, dst):  # the third entry (c.md) cannot be put in place
        if Path(dst) == tmp_path / "c.md":
            raise OSError(errno.EIO, "Input/output error")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OSError, match="Input/output"), \
            files.run_directory(tmp_path, ["a.json", "fig", "c.md"]) as stage:
        files.write_json(stage / "a.json", "new a")
        files.write_text(stage / "fig" / "one.png", "new 1")
        files.write_text(stage / "c.md", "new c")
    assert _snapshot(tmp_path) == before


def test_a_symlinked_run_entry_and_run_directory_stay_links(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    out = tmp_path / "out"
    out.symlink_to(real)
    elsewhere = tmp_path / "report.md"
    elsewhere.write_text("old")
    (real / "c.md").symlink_to(elsewhere)
    with files.run_directory(out, ["c.md"]) as stage:
        files.write_text(stage / "c.md", "new")
    assert out.is_symlink() and (real / "c.md").is_symlink() and elsewhere.read_text() == "new"


def test_reproduce_failing_part_way_keeps_the_previous_outputs(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    from quadsmc.paper import report

    kw = dict(controllers=["msmc"], variants=False, convergence=False, progress=False)
    rep = report.reproduce(tmp_path, scenarios=["hover"], **kw)
    assert all(p.is_file() and p.parent == tmp_path / "fig" for p in rep.figures)
    before = _snapshot(tmp_path)

    def full(*a: object, **k: object) -> None:  # the disk fills after results.json and series
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(report, "write_figures", full)
    with pytest.raises(OSError, match="No space"):
        report.reproduce(tmp_path, scenarios=["circle"], **kw)
    assert _snapshot(tmp_path) == before
    results = json.loads((tmp_path / "results.json").read_text())
    assert list(results["scenarios"]) == ["hover"]
    assert all(k.startswith("hover/") for k in np.load(tmp_path / "series.npz"))


def test_benchmark_outputs_are_one_run(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    from quadsmc.rl import benchmark

    kw = dict(policies=[], scenarios=["hover"], n_random=0, rates=(100.0,), metrics="cheap",
              verbose=False)
    benchmark.run(tmp_path, **kw)
    before = _snapshot(tmp_path)
    assert set(before) == {"benchmark.json", "benchmark.md", "benchmark.png"}

    def fail(doc: object) -> str:
        raise OSError(errno.ENOSPC, "No space left on device")

    with monkeypatch.context() as m:
        m.setattr(benchmark, "markdown", fail)  # after benchmark.json and the plot
        with pytest.raises(OSError, match="No space"):
            benchmark.run(tmp_path, seed=1, **kw)
    assert _snapshot(tmp_path) == before
    benchmark.run(tmp_path, seed=1, plots=False, **kw)
    assert sorted(os.listdir(tmp_path)) == ["benchmark.json", "benchmark.md"]  # no stale plot
    assert json.loads((tmp_path / "benchmark.json").read_text())["settings"]["seed"] == 1


def test_a_bad_out_is_refused_before_the_work(tmp_path):
    from quadsmc.paper import report

    (tmp_path / "file").write_text("x")
    with pytest.raises(NotADirectoryError, match="not a directory"):
        report.reproduce(tmp_path / "file" / "out", scenarios=["nope"], progress=False)


def test_retraining_removes_the_previous_runs_files_and_a_config_error_makes_no_dir(
        tmp_path, hyperparams):
    pytest.importorskip("stable_baselines3")
    from quadsmc.rl.policy import LearnedPolicy
    from quadsmc.rl.train import OUTPUTS, train

    out = tmp_path / "run"
    out.mkdir()
    for name in OUTPUTS:  # a previous, normalised run with a best and a last model
        (out / name).write_text(json.dumps({"mean": [1e6] * 24, "var": [1.0] * 24}))
    (out / "notes.txt").write_text("the user's")
    hp = hyperparams("n_envs: 2", "policy: 'MlpPolicy'", "n_steps: 64", "batch_size: 64",
                     "n_epochs: 1", "normalize: false")
    train("ppo", "hover", str(out), timesteps=128, seed=0, hyperparams=hp, keep="last",
          eval_every=10**9, max_minutes=None, verbose=False)
    assert sorted(os.listdir(out)) == sorted(
        ["model.zip", "training.json", "learning_curve.csv", "learning_curve.png", "notes.txt"])
    policy = LearnedPolicy.load(out)
    assert policy.mean is None  # the old normalize.json is not applied to the new model

    bad = hyperparams("n_envs: 2", "policy: 'MlpPolicy'", "n_stepz: 64")
    with pytest.raises((TypeError, ValueError), match="n_stepz"):
        train("ppo", "hover", str(tmp_path / "new" / "run"), timesteps=128, hyperparams=bad,
              max_minutes=None, verbose=False)
    assert not (tmp_path / "new").exists()


def test_a_directory_where_a_run_writes_a_file_is_refused_and_kept(tmp_path):
    # Someone's directory named like an output is not an earlier run's file: nothing moves.
    out = tmp_path / "run"
    (out / "x.json").mkdir(parents=True)
    (out / "x.json" / "mine.txt").write_text("keep me")
    with pytest.raises(IsADirectoryError, match="in the way"), \
            files.run_directory(out, ["x.json"]) as stage:
        (stage / "x.json").write_text("{}")
    assert (out / "x.json" / "mine.txt").read_text() == "keep me"
    assert sorted(p.name for p in out.iterdir()) == ["x.json"]  # no staging left behind
    (tmp_path / "run2").mkdir()
    (tmp_path / "run2" / "fig").write_text("a file")
    with pytest.raises(NotADirectoryError, match="in the way"), \
            files.run_directory(tmp_path / "run2", ["fig"]) as stage:
        (stage / "fig").mkdir()
    assert (tmp_path / "run2" / "fig").read_text() == "a file"
