"""`rayviz bench`, in miniature: every figure is there, the batch agrees with the
reference, and the growth table shows naive linear and the BVH far below it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from viz.bench.engines import have_embreex
from viz.bench.report import growth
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
                            "cell_visits_mean", "primitive_tests_max"):
                    assert key in row, key
    torus = result["meshes"][-1]
    assert len([r for r in torus["structures"] if r["structure"] == "bvh"]) == 14   # every option on a given mesh
    assert Path(result["_plot"]).stat().st_size > 0


@pytest.mark.skipif(not have_embreex(), reason="embreex (extra 'bench') is not installed")
def test_engines_agree_with_us(result: dict) -> None:
    for mesh in result["meshes"]:
        engines = {e["engine"]: e for e in mesh["engines"]}
        assert engines["embreex"]["agree_or_tie"] >= 0.99
        assert engines["embreex"]["rays_per_s"] > 0


def test_growth_naive_linear_bvh_not(result: dict) -> None:
    rows, text = growth(result)
    assert rows and rows[0]["naive"] == rows[0]["triangles"]
    assert rows[0]["bvh"] < 0.05 * rows[0]["naive"]
    assert "log-log slope" in text


def test_bench_bad_mesh_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--max-triangles", "0", str(tmp_path / "missing.obj")]) == 1
    assert "no such mesh file" in capsys.readouterr().err
