"""The benchmark's tables, the issue's targets, the log-log plot, and ``main``."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from viz.bench.options import add_arguments
from viz.export.options import check_new_file
from viz.bench.raybench import TARGET, bench_mesh, cpu_info, file_mesh, procedural_meshes, thread_counts

#: The issue's reference figures, measured on the target mesh with a well-known C++ library.
REFERENCE_SAH = 77.5
#: The C++ builder's mean node visits and triangle tests per ray on the target mesh (issue 16).
REFERENCE_VISITS, REFERENCE_TRIANGLE_TESTS = 27.6, 5.4
#: The issue's traversal targets: rays/s on one thread against embreex's, and from 1 to 2 threads.
EMBREEX_RATIO, THREAD_SCALING = 0.3, 1.7
DEFAULT = {"split": "sah", "leaf_size": 1, "ordering": True, "stop": "size"}


def _fmt(x: Any, digits: int = 1) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        if x >= 1e5:
            return f"{x / 1e3:,.0f}k"
        return f"{x:,.{digits}f}"
    return f"{x:,}" if isinstance(x, int) else str(x)


def _options(params: dict[str, Any]) -> str:
    if not params:
        return "default"
    return " ".join(f"{k}={'T' if v is True else 'F' if v is False else v}" for k, v in params.items())


def table(result: dict[str, Any]) -> str:
    """One block per mesh: a row per structure and option, then the engines."""
    lines = []
    for mesh in result["meshes"]:
        hits = mesh.get("hit_fraction")
        lines.append(f"\n{mesh['mesh']}: {mesh['triangles']:,} triangles, {mesh['rays']:,} rays"
                     + (f", {100 * hits:.1f}% hit" if hits is not None else ""))
        lines.append(f"  {'structure':<10}{'options':<42}{'build s':>8}{'SAH':>8}{'nodes':>9}{'depth':>6}"
                     f"{'refs':>6}{'empty':>9}{'MB':>7}{'visits':>13}{'boxes':>13}{'cells':>11}{'prims':>15}"
                     f"{'exits':>7}{'rays/s 1T':>11}{'rays/s':>10}{'xT':>6}")
        for row in mesh["structures"]:
            pair = (lambda name: f"{_fmt(row.get(name + '_mean'))}/{_fmt(row.get(name + '_max'))}")
            memory = row.get("memory_bytes")
            lines.append(f"  {row['structure']:<9}{_options(row['params']):<43}{_fmt(row.get('build_s'), 2):>8}"
                         f"{_fmt(row.get('sah_cost')):>8}{_fmt(row.get('nodes')):>9}{_fmt(row.get('depth')):>6}"
                         f"{_fmt(row.get('references_per_primitive')):>6}{_fmt(row.get('empty_leaves')):>9}"
                         f"{_fmt(memory / 1e6 if memory else None):>7}"
                         f"{pair('node_visits'):>13}{pair('box_tests'):>13}{pair('cell_visits'):>11}"
                         f"{pair('primitive_tests'):>15}"
                         f"{_fmt(row.get('early_exits_mean')):>7}{_fmt(row.get('rays_per_s_1_thread')):>11}"
                         f"{_fmt(row.get('rays_per_s')):>10}{_fmt(row.get('thread_scaling'), 2):>6}")
        ours = _default_row(mesh)
        for engine in mesh["engines"]:
            ratio = ours["rays_per_s_1_thread"] / engine["rays_per_s"] if ours else float("nan")
            lines.append(f"  {engine['engine']:<18} {_fmt(engine['rays_per_s'])} rays/s on {engine['rays']:,} rays;"
                         f" ours (1 thread) / theirs = {ratio:,.3g}; first hits agree on "
                         f"{100 * engine['agree_same_triangle']:.3f}% ({100 * engine['agree_or_tie']:.3f}% "
                         f"counting ties)")
        for pair in mesh.get("paired_embreex", []):
            lines.append(f"  timed in turn with embreex, one thread each: {pair['tree']} BVH "
                         f"{_fmt(pair['rays_per_s_1_thread'])} rays/s, embreex {_fmt(pair['embreex_rays_per_s'])}: "
                         f"ratio {pair['ratio']:.3f}")
    return "\n".join(lines)


def _default_row(mesh: dict[str, Any]) -> dict[str, Any] | None:
    return next((r for r in mesh["structures"] if r["structure"] == "bvh" and r["params"] == DEFAULT), None)


def growth(result: dict[str, Any]) -> tuple[list[dict[str, Any]], str]:
    """Cost per ray against N on the displaced-icosphere series, and its log-log slope."""
    rows = []
    for mesh in result["meshes"]:
        if not mesh["series"]:
            continue
        row: dict[str, Any] = {"triangles": mesh["triangles"]}
        for s in mesh["structures"]:
            if s["structure"] == "bvh" and s["params"] != DEFAULT:
                continue
            name = s["structure"] + ("_sah" if s["structure"] == "kdtree" and s["params"].get("split") == "sah" else "")
            row[name] = s.get("primitive_tests_mean")
            if s["structure"] == "bvh":
                row["bvh_node_visits"] = s.get("node_visits_mean")
        rows.append(row)
    kinds = ["naive", "bvh", "bvh_node_visits", "grid", "octree", "kdtree", "kdtree_sah", "bsp"]
    lines = ["\nGrowth with N (mean primitive tests per ray; bvh node visits too), displaced icospheres:",
             "  " + f"{'N':>9}" + "".join(f"{k:>17}" for k in kinds)]
    for row in rows:
        lines.append("  " + f"{row['triangles']:>9,}" + "".join(f"{_fmt(row.get(k), 2):>17}" for k in kinds))
    slopes = []
    for k in kinds:
        pts = [(r["triangles"], r[k]) for r in rows if r.get(k)]
        if len(pts) >= 2:
            x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
            slopes.append(f"{k} {np.polyfit(x, y, 1)[0]:.2f}")
    lines.append("  log-log slope (1 = linear, 0 = constant): " + ", ".join(slopes))
    return rows, "\n".join(lines)


def targets(result: dict[str, Any]) -> list[dict[str, Any]]:
    """The issue's targets on the 81,920-triangle mesh, each with the figure measured."""
    mesh = next((m for m in result["meshes"] if m["mesh"] == TARGET), None)
    if mesh is None:
        return []
    ours = _default_row(mesh)
    engines = {e["engine"]: e for e in mesh["engines"]}
    found = []

    def add(name: str, value: float | None, ok: bool | None, detail: str) -> None:
        found.append({"target": name, "value": value, "met": ok, "detail": detail})

    if ours and "embreex" in engines:
        e = engines["embreex"]
        ratio1, ratio = ours["rays_per_s_1_thread"] / e["rays_per_s"], ours["rays_per_s"] / e["rays_per_s"]
        detail = (f"{_fmt(ours['rays_per_s_1_thread'])} rays/s on 1 thread vs embreex {_fmt(e['rays_per_s'])} "
                  f"(its one thread): ratio {ratio1:.3f}; on {ours['threads']} threads {_fmt(ours['rays_per_s'])}, "
                  f"{ratio:.3f} of embreex")
        paired = mesh.get("paired_embreex", [])
        if paired:      # the figure: the default tree and embreex timed in turn (a busy machine slows both alike)
            ratio1 = paired[0]["ratio"]
            detail = ("timed in turn: " + "; ".join(f"{p['tree']} {_fmt(p['rays_per_s_1_thread'])} vs "
                                                     f"{_fmt(p['embreex_rays_per_s'])}, ratio {p['ratio']:.3f}"
                                                     for p in paired) + f" (timed apart: {detail})")
        add(f"batch BVH >= {EMBREEX_RATIO}x embreex rays/s, one thread each", ratio1, ratio1 >= EMBREEX_RATIO, detail)
        add("first hits agree with embreex on >= 99.99%", e["agree_same_triangle"],
            e["agree_same_triangle"] >= 0.9999,
            f"{100 * e['agree_same_triangle']:.4f}% same triangle, {100 * e['agree_or_tie']:.4f}% counting ties")
    if ours:
        scaling, threads = ours.get("thread_scaling"), ours.get("threads", 1)
        add(f"batch BVH scales >= {THREAD_SCALING}x from 1 to 2 threads", scaling,
            scaling >= THREAD_SCALING if threads == 2 else None,
            f"{_fmt(ours['rays_per_s_1_thread'])} rays/s on 1 thread, {_fmt(ours['rays_per_s'])} on {threads}: "
            f"{scaling:.2f}x (timed interleaved, best of each)"
            + ("" if threads == 2 else f"; measured on {threads} threads, the target is for 2 (--threads 2)"))
        add("counters per ray next to the C++ builder's", ours["node_visits_mean"], None,
            f"node visits {ours['node_visits_mean']:.1f} (C++ {REFERENCE_VISITS}), triangle tests "
            f"{ours['primitive_tests_mean']:.1f} (C++ {REFERENCE_TRIANGLE_TESTS}), box tests "
            f"{ours['box_tests_mean']:.1f}, early exits {ours['early_exits_mean']:.1f}; "
            f"{_fmt(ours['rays_per_s_1_thread'])} rays/s on 1 thread")
    if ours and "trimesh" in engines:
        e = engines["trimesh"]
        add("batch BVH > 1,000x trimesh's engine", ours["rays_per_s_1_thread"] / e["rays_per_s"],
            ours["rays_per_s_1_thread"] / e["rays_per_s"] > 1000,
            f"trimesh {_fmt(e['rays_per_s'])} rays/s on {e['rays']} rays")
    for row in mesh["structures"]:
        if row["structure"] == "bvh" and row["params"].get("split") == "sah" and row["params"]["ordering"]:
            n, stop = row["params"]["leaf_size"], row["params"].get("stop", "size")
            add(f"SAH cost <= {REFERENCE_SAH * 1.05:.1f} (leaf_size={n}, stop={stop}, bins=16)", row["sah_cost"],
                row["sah_cost"] <= REFERENCE_SAH * 1.05, f"{row['sah_cost']:.2f} vs the C++ library's {REFERENCE_SAH}")
            add(f"binned SAH build < 10 s (leaf_size={n}, stop={stop})", row["build_s"], row["build_s"] < 10,
                f"{row['build_s']:.2f} s")
    return found


def plot(result: dict[str, Any], path: Path) -> None:
    """Cost per ray against N, log-log (matplotlib's object API)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows, _ = growth(result)
    figure = Figure(figsize=(9.5, 5), dpi=110, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    styles = {"naive": "k--", "bvh": "C0-o", "bvh_node_visits": "C0:s", "grid": "C1-^", "octree": "C2-v",
              "kdtree": "C3-d", "kdtree_sah": "C3:d", "bsp": "C4-x"}
    labels = {"bvh_node_visits": "bvh (node visits)", "kdtree": "kdtree, median (primitive tests)",
              "kdtree_sah": "kdtree, SAH (primitive tests)"}
    for key, style in styles.items():
        pts = [(r["triangles"], r[key]) for r in rows if r.get(key)]
        if pts:
            axes.loglog(*zip(*pts), style, label=labels.get(key, f"{key} (primitive tests)"))
    axes.set_xlabel("triangles N")
    axes.set_ylabel("mean per ray (256x256 primary rays)")
    axes.set_title("Cost of a ray against N: naive is linear, the structures close to logarithmic")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    path.parent.mkdir(parents=True, exist_ok=True)
    part = path.with_name(f".{path.name}.part")  # complete, then moved into place
    try:
        figure.savefig(part, format=path.suffix.lstrip(".").lower() or "png")
        part.replace(path)
    finally:
        part.unlink(missing_ok=True)


def check_plot(path: Path, force: bool) -> None:
    """Before any work: ``--plot`` is a new file (or ``--force``) in a format matplotlib writes."""
    from matplotlib.backend_bases import FigureCanvasBase

    check_new_file(path, force, "--plot")
    if path.suffix.lower().lstrip(".") not in FigureCanvasBase.get_supported_filetypes():
        raise ValueError(f"--plot: cannot write a plot named {path.name!r} (use .png, .pdf or .svg)")


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rayviz bench", description=__doc__)
    add_arguments(parser)
    return parser


def run(args: argparse.Namespace) -> int:
    """Run the benchmark and print the tables (or JSON); the plot goes to ``args.plot``."""
    if args.plot:
        check_plot(Path(args.plot), getattr(args, "force", False))
    thread_counts(args.threads)                         # a bad --threads fails before any work
    cases = [(c, False) for c in procedural_meshes(args.max_triangles)] + [(file_mesh(m), True) for m in args.meshes]
    if not cases:
        raise ValueError("nothing to benchmark: give a mesh, or raise --max-triangles")
    log = (lambda text: print(f"[bench] {text}", file=sys.stderr, flush=True))
    result: dict[str, Any] = {"machine": cpu_info(), "size": [args.size, args.size], "meshes": []}
    for case, given in cases:
        result["meshes"].append(bench_mesh(case, given, args.size, args.repeats, args.others_max, args.bsp_max,
                                           args.trimesh_rays, args.brute_rays, log, args.threads))
    result["growth"], growth_text = growth(result)
    result["targets"] = targets(result)
    if args.plot:
        plot(result, Path(args.plot))
    if args.json:
        print(json.dumps(result, indent=1, default=_json_default, allow_nan=False))
        return 0
    print(f"machine: {result['machine']}")
    print(table(result))
    print(growth_text)
    if result["targets"]:
        print("\nThe issue's targets, on the 81,920-triangle displaced icosphere:")
        for t in result["targets"]:
            verdict = "info" if t["met"] is None else "met" if t["met"] else "NOT met"
            print(f"  [{verdict}] {t['target']}: {t['detail']}")
    if args.plot:
        print(f"\nlog-log plot: {args.plot}")
    return 0


def _json_default(x: Any) -> Any:
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.floating,)):
        return None if not math.isfinite(float(x)) else float(x)
    raise TypeError(type(x).__name__)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m viz.bench.report``: the same as ``rayviz bench``."""
    return run(make_parser().parse_args(argv))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
