"""One module per structure of the lecture; importing this package registers them all."""

from raycaster.structures import naive  # noqa: F401  (registers "naive")
from raycaster.structures.base import NodeView, Structure, build, kinds, structure_class

for _module in ("bvh", "grid", "octree", "kdtree", "bsp"):
    try:
        __import__(f"raycaster.structures.{_module}")
    except ModuleNotFoundError as _error:  # pragma: no cover - while a module is being written
        if _error.name != f"raycaster.structures.{_module}":
            raise

__all__ = ["NodeView", "Structure", "build", "kinds", "structure_class"]
