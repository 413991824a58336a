"""rayviz's reference ray caster: the ray-primitive tests and every acceleration
structure of the lecture, in 2D and 3D, recording their traversal as events.

>>> from raycaster import Ray, Scene, Segment, build, Recorder
>>> scene = Scene([Segment((1, -1), (1, 1)), Segment((2, -1), (2, 1))])
>>> bvh = build("bvh", scene)
>>> hit = bvh.intersect(Ray((0, 0), (1, 0)))
>>> hit.label, hit.t
('A', 1.0)
"""

from raycaster.events import Counters, CountingRecorder, Event, EventKind, Recorder
from raycaster.geometry import AABB, Plane, Ray
from raycaster.hit import Hit
from raycaster.primitives import Circle, Polygon, Primitive, PrimitiveHit, Segment, Sphere, Triangle
from raycaster.scene import Scene
from raycaster import mesh_scene as _mesh_scene  # noqa: F401  (puts MeshScene behind Scene.from_trimesh)
from raycaster.structures import NodeView, Structure, build, kinds
from raycaster.trace import Trace

__all__ = [
    "AABB", "Circle", "Counters", "CountingRecorder", "Event", "EventKind", "Hit", "NodeView", "Plane", "Polygon",
    "Primitive", "PrimitiveHit", "Ray", "Recorder", "Scene", "Segment", "Sphere", "Structure",
    "Trace", "Triangle", "build", "kinds",
]
