"""The options of ``rayviz bench`` (light: the command line builds its parser from them)."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The bench options (shared by ``rayviz bench`` and ``python -m viz.bench.report``)."""
    parser.add_argument("meshes", nargs="*", metavar="MESH", help="mesh files to add to the procedural ones")
    parser.add_argument("--json", action="store_true", help="print every figure as JSON instead of the tables")
    parser.add_argument("--plot", default="out/bench/cost_vs_n.png", help="where to write the log-log plot")
    parser.add_argument("--force", action="store_true", help="overwrite the plot if it exists")
    parser.add_argument("--size", type=int, default=256, help="image side in pixels (default 256: 65,536 rays)")
    parser.add_argument("--max-triangles", type=int, default=400_000,
                        help="largest procedural mesh (0: none, only the given meshes)")
    parser.add_argument("--others-max", type=int, default=25_000,
                        help="largest mesh to build grid, octree and k-d tree on (their pure-Python builds are slow)")
    parser.add_argument("--bsp-max", type=int, default=6_000,
                        help="largest mesh to build the BSP tree on (its autopartition is slow)")
    parser.add_argument("--trimesh-rays", type=int, default=2048, help="rays fed to trimesh (0: skip it)")
    parser.add_argument("--brute-rays", type=int, default=32, help="rays for the numpy brute force (0: skip)")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs of each traversal (the best counts)")
    parser.add_argument("--threads", type=int, default=0,
                        help="threads of the all-cores figure, timed against one thread, interleaved "
                             "(default 0: every thread numba has)")
