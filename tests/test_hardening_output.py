"""Issue 15, family 3: a command writes everything it was asked to, or nothing,
whatever stops it (a bad option found late, a target that is a folder, SIGTERM)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hardening import ROOT, assert_one_line_error, rayviz, snapshot
from viz.export import atomic


def test_render_with_a_bad_heatmap_name_writes_nothing(tmp_path: Path) -> None:
    result = rayviz(["render", "bvh-3d", "--out", tmp_path / "a.png", "--heatmap", tmp_path / "BAD",
                     "--size", "8x8"])
    assert_one_line_error(result, "--heatmap")
    assert snapshot(tmp_path) == {}


@pytest.mark.parametrize("heatmap", ["h.fits", "h.xyz", "nofolder/h.png"])
def test_render_heatmap_refused_before_any_work_leaves_the_old_image(tmp_path: Path, heatmap: str) -> None:
    (tmp_path / "a.png").write_bytes(b"old image")
    before = snapshot(tmp_path)
    result = rayviz(["render", "bvh-3d", "--out", tmp_path / "a.png", "--heatmap", tmp_path / heatmap,
                     "--size", "8x8", "--force"])
    assert_one_line_error(result, "--heatmap")
    assert snapshot(tmp_path) == before


def test_render_out_that_is_a_folder(tmp_path: Path) -> None:
    (tmp_path / "a.png").mkdir()
    before = snapshot(tmp_path)
    assert_one_line_error(rayviz(["render", "bvh-3d", "--out", tmp_path / "a.png", "--force", "--size", "8x8"]),
                          "--out", "not a regular file")
    assert snapshot(tmp_path) == before


def test_render_writes_both_files_or_neither(tmp_path: Path) -> None:
    result = rayviz(["render", "bvh-3d", "--out", tmp_path / "a.png", "--heatmap", tmp_path / "h.png",
                     "--size", "8x8"])
    assert result.returncode == 0, result.stderr
    assert sorted(snapshot(tmp_path)) == ["a.png", "h.png"]       # no staged .part files left


def test_export_force_with_one_target_a_folder_changes_nothing(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert rayviz(["export", "bsp-example-1", "--out", out, "--size", "64x64"]).returncode == 0
    frames = sorted(p.name for p in out.iterdir())
    assert len(frames) >= 2
    (out / frames[-1]).unlink()
    (out / frames[-1]).mkdir()                          # the last target is now a folder
    before = snapshot(out)
    result = rayviz(["export", "bsp-example-1", "--out", out, "--size", "96x96", "--force"])
    assert_one_line_error(result, "--out", frames[-1], "not a regular file")
    assert snapshot(out) == before


def test_export_into_a_new_folder_that_fails_leaves_no_folder(tmp_path: Path) -> None:
    out = tmp_path / "new" / "deeper"
    assert_one_line_error(rayviz(["export", "bvh-3d", "--out", out, "--format", "svg"]), "--format")
    assert snapshot(tmp_path) == {}


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_a_stopped_export_leaves_nothing_behind(tmp_path: Path, signum: int) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("the teacher's own file")
    before = snapshot(out)
    child = subprocess.Popen([sys.executable, "-m", "viz.cli", "export", "bsp-example-3", "--out", str(out),
                              "--all", "--size", "640x360"], cwd=ROOT, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, env={**os.environ, "PYTHONPATH": str(ROOT)})
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and child.poll() is None:   # wait for the first staged frame
            if any(p.is_file() for p in out.glob(".rayviz-export-*/*")):
                break
            time.sleep(0.02)
        assert child.poll() is None, "the export ended before it could be stopped"
        child.send_signal(signum)
        _, err = child.communicate(timeout=60)
    finally:
        child.kill()
    assert child.returncode == 128 + signum if signum != signal.SIGINT else child.returncode == 130
    assert b"Traceback" not in err, err
    assert snapshot(out) == before


def test_commit_puts_back_what_it_replaced_when_a_move_fails(tmp_path: Path,
                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    targets = [tmp_path / f"{k}.png" for k in range(3)]
    for k, target in enumerate(targets):
        target.write_text(f"old {k}")
        atomic.staged_name(target).write_text(f"new {k}")
    real = Path.replace
    calls = []

    def flaky(self: Path, target: Path) -> Path:
        calls.append(self)
        if self == atomic.staged_name(targets[2]):
            raise OSError("disk full")
        return real(self, target)

    monkeypatch.setattr(Path, "replace", flaky)
    with pytest.raises(OSError, match="disk full"):
        atomic.commit([(atomic.staged_name(t), t) for t in targets])
    monkeypatch.undo()
    assert [t.read_text() for t in targets] == ["old 0", "old 1", "old 2"]
    assert not list(tmp_path.glob("*.old"))


def test_bench_plot_is_not_overwritten_without_force(tmp_path: Path) -> None:
    plot = tmp_path / "plot.png"
    plot.write_bytes(b"an earlier plot")
    result = rayviz(["bench", "--plot", plot, "--max-triangles", "0", "nothing.obj"])
    assert_one_line_error(result, "--plot", "exists", "--force")
    assert plot.read_bytes() == b"an earlier plot"


@pytest.mark.parametrize("name", ["plot.fits", "plot"])
def test_bench_plot_format_checked_before_the_work(tmp_path: Path, name: str) -> None:
    assert_one_line_error(rayviz(["bench", "--plot", tmp_path / name, "--max-triangles", "0", "nothing.obj"]),
                          "--plot")
    assert snapshot(tmp_path) == {}
