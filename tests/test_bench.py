"""`rayviz bench`, in miniature: every figure is there, the batch agrees with the
reference, and the growth table shows naive linear and the BVH far below it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from viz.bench.engines import have_embreex
from viz.bench.raybench import TARGET, thread_counts
from viz.bench.report import DEFAULT, growth, targets
from raycaster import meshes
from viz.cli import main

SMALL = ["--size", "16", "--max-triangles", "1300", "--others-max", "1300", "--bsp-max", "1300", "--repeats", "1",
         "--trimesh-rays", "32", "--brute-rays", "4"]


@pytest.fixture(scope="module")
def result(tmp_path_factory: pytest.TempPathFactory) -> dict:
    folder = tmp_path_factory.mktemp("bench")
    mesh = folder / "torus.ply"
    meshes.torus(1.0, 12).export(mesh)
    out = folder / "bench.json"
    import contextlib
    import io

    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        assert main(["bench", "--json", "--plot", str(folder / "plot.png"), *SMALL, str(mesh)]) == 0
    out.write_text(buffer.getvalue())
    data = json.loads(buffer.getvalue())
    data["_plot"] = str(folder / "plot.png")
    return data


def test_every_figure_is_there(result: dict) -> None:
    names = [m["mesh"] for m in result["meshes"]]
    assert names == ["soup-1000", "displaced-icosphere-1280", "torus.ply"]
    for mesh in result["meshes"]:
        assert mesh["rays"] == 256
        kinds = {row["structure"] for row in mesh["structures"]}
        assert kinds == {"bvh", "naive", "grid", "octree", "kdtree", "bsp"}
        for row in mesh["structures"]:
            if row["structure"] != "naive":
                assert row["path"] == "compiled" and row["memory_bytes"] > 0
                assert row["reference_agrees"] and row["reference_checked_rays"] > 0
                for key in ("build_s", "sah_cost", "nodes", "leaves", "depth", "empty_leaves", "references_per_primitive",
                            "memory_bytes", "rays_per_s", "node_visits_mean", "node_visits_max", "box_tests_mean",
                            "cell_visits_mean", "primitive_tests_max", "rays_per_s_1_thread", "threads",
                            "thread_scaling"):
                    assert key in row, key
                assert row["thread_scaling"] == pytest.approx(row["rays_per_s"] / row["rays_per_s_1_thread"])
    torus = result["meshes"][-1]
    assert len([r for r in torus["structures"] if r["structure"] == "bvh"]) == 14   # every option on a given mesh
    assert Path(result["_plot"]).stat().st_size > 0


@pytest.mark.skipif(not have_embreex(), reason="embreex (extra 'bench') is not installed")
def test_engines_agree_with_us(result: dict) -> None:
    for mesh in result["meshes"]:
        engines = {e["engine"]: e for e in mesh["engines"]}
        assert engines["embreex"]["agree_or_tie"] >= 0.99
        assert engines["embreex"]["rays_per_s"] > 0
    torus = result["meshes"][-1]                        # a given mesh: both trees timed in turn with embreex
    paired = {p["tree"]: p for p in torus["paired_embreex"]}
    assert set(paired) == {"default (leaf_size=1)", "stop=sah (leaf_size=8)"}
    for p in paired.values():
        assert p["ratio"] == pytest.approx(p["rays_per_s_1_thread"] / p["embreex_rays_per_s"]) and p["ratio"] > 0
    assert paired["stop=sah (leaf_size=8)"]["params"]["stop"] == "sah"


def test_growth_naive_linear_bvh_not(result: dict) -> None:
    rows, text = growth(result)
    assert rows and rows[0]["naive"] == rows[0]["triangles"]
    assert rows[0]["bvh"] < 0.05 * rows[0]["naive"]
    assert "log-log slope" in text


def test_bench_bad_mesh_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--max-triangles", "0", str(tmp_path / "missing.obj")]) == 1
    assert "no such mesh file" in capsys.readouterr().err


def test_bench_bad_threads_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--threads", "999", "--max-triangles", "1300"]) == 1
    err = capsys.readouterr().err
    assert "--threads: 999 is not between 0 and" in err and "Traceback" not in err


def test_thread_counts_one_and_the_rest() -> None:
    numba = pytest.importorskip("numba")
    most = numba.config.NUMBA_NUM_THREADS
    assert thread_counts(1) == (1,)
    assert thread_counts(0) == ((1,) if most == 1 else (1, most))


def test_targets_report_the_ratio_the_scaling_and_the_counters() -> None:
    """The traversal targets on the anchor mesh, from the figures of a (made-up) run."""
    ours = {"structure": "bvh", "params": dict(DEFAULT), "rays_per_s_1_thread": 400_000.0, "rays_per_s": 720_000.0,
            "threads": 2, "thread_scaling": 1.8, "node_visits_mean": 30.5, "primitive_tests_mean": 6.0,
            "box_tests_mean": 55.0, "early_exits_mean": 2.0, "sah_cost": 80.0, "build_s": 0.5}
    embree = {"engine": "embreex", "rays": 100, "rays_per_s": 1_000_000.0, "agree_same_triangle": 1.0,
              "agree_or_tie": 1.0}
    found = {t["target"]: t for t in targets({"meshes": [{"mesh": TARGET, "structures": [ours], "engines": [embree]}]})}
    ratio = found["batch BVH >= 0.3x embreex rays/s, one thread each"]
    assert ratio["value"] == pytest.approx(0.4) and ratio["met"] is True
    scaling = found["batch BVH scales >= 1.7x from 1 to 2 threads"]
    assert scaling["value"] == 1.8 and scaling["met"] is True
    counters = found["counters per ray next to the C++ builder's"]
    assert counters["met"] is None and "node visits 30.5 (C++ 27.6)" in counters["detail"]
    assert "triangle tests 6.0 (C++ 5.4)" in counters["detail"]
    ours.update(rays_per_s=600_000.0, thread_scaling=1.5)
    embree["rays_per_s"] = 2_000_000.0
    found = {t["target"]: t for t in targets({"meshes": [{"mesh": TARGET, "structures": [ours], "engines": [embree]}]})}
    assert found["batch BVH >= 0.3x embreex rays/s, one thread each"]["met"] is False
    assert found["batch BVH scales >= 1.7x from 1 to 2 threads"]["met"] is False
    paired = [{"tree": "default (leaf_size=1)", "params": dict(DEFAULT), "rays_per_s_1_thread": 700_000.0,
               "embreex_rays_per_s": 2_000_000.0, "ratio": 0.35}]
    found = {t["target"]: t for t in targets({"meshes": [{"mesh": TARGET, "structures": [ours], "engines": [embree],
                                                          "paired_embreex": paired}]})}
    ratio = found["batch BVH >= 0.3x embreex rays/s, one thread each"]   # the figure timed in turn counts
    assert ratio["value"] == 0.35 and ratio["met"] is True and "timed in turn" in ratio["detail"]
