"""The first slide's loop, step by step: a trace of ``RayCast`` over a small image.

::

    for( int j=0 ; j<height ; j++ ) for( int i=0 ; i<width ; i++ )
    {
        Ray< 3 > ray = ConstructRayThroughPixel( camera , i , j );
        Intersection hit = FindIntersection( ray , scene );
        image[i][j] = GetColor( hit );
    }

Each pixel takes three steps, one per line of the loop's body, in the
slide's order (rows ``j`` outer, columns ``i`` inner).  Every event carries
what its frame needs without its neighbours (``data``): the pixel
``[i, j]``, its ray (``{"origin", "direction"}``; ``None`` on the setup step,
before any ray is made), the camera and image size,
and the colours of the pixels done so far (``image``, in loop order); the
FindIntersection step also carries its hit (``best``, the shapes ``tested``
and ``hit_primitives``), and the GetColor step the pixel's colour.

The colour is :func:`raycaster.shading.shade` with ``"normals"`` shading,
exactly what :func:`raycaster.camera.ray_cast` gives the same pixel.
"""

from __future__ import annotations

import numpy as np

from raycaster.camera import Camera, construct_ray_through_pixel
from raycaster.events import Counters, CountingRecorder, Event, EventKind
from raycaster.geometry import Ray
from raycaster.hit import Hit
from raycaster.narration import fmt, labeled
from raycaster.shading import shade
from raycaster.trace import Trace

#: The slide's RayCast, verbatim, with labels on the lines the steps stand on.
LABELED_PSEUDOCODE = (
    "Image RayCast( Camera camera , Scene scene , int width , int height )",
    "{",
    ("image", "    Image image( width , height );"),
    ("loop", "    for( int j=0 ; j<height ; j++ ) for( int i=0 ; i<width ; i++ )"),
    "    {",
    ("construct", "        Ray< 3 > ray = ConstructRayThroughPixel( camera , i , j );"),
    ("find", "        Intersection hit = FindIntersection( ray , scene );"),
    ("color", "        image[i][j] = GetColor( hit );"),
    "    }",
    ("return", "    return image;"),
    "}",
)
PSEUDOCODE, LINES = labeled(LABELED_PSEUDOCODE)


def pixel_color(ray: Ray, hit: Hit | None) -> tuple[int, int, int]:
    """``GetColor( hit )``: the ``"normals"`` shading of one pixel (the background on a miss)."""
    t = np.array([[hit.t if hit is not None else np.inf]])
    normal = np.asarray(hit.normal if hit is not None else np.zeros(ray.dim), dtype=float).reshape(1, 1, -1)
    rgb = shade(t, normal, np.asarray(ray.direction, dtype=float).reshape(1, 1, -1), "normals")[0, 0]
    return int(rgb[0]), int(rgb[1]), int(rgb[2])


def trace_ray_cast(camera: Camera, structure: object, width: int, height: int) -> Trace:
    """The trace of ``RayCast( camera , scene , width , height )`` with ``structure.intersect`` as FindIntersection.

    Parameters
    ----------
    camera : Camera
        The camera the image is cast from.
    structure : Structure
        Any structure over the scene.
    width, height : int
        The image size; a lesson's image is small (three steps a pixel).

    Returns
    -------
    Trace
        Events: the setup (step 0), ``Image image( width , height )``, three per pixel,
        and ``return image``.  ``trace.ray`` is the first pixel's ray; ``trace.hit`` is None.
    """
    scene = structure.scene  # type: ignore[attr-defined]
    seen = {"camera": {"eye": camera.eye.tolist(), "target": camera.target.tolist(), "up": camera.up.tolist(),
                       "fov": camera.fov}, "size": [width, height]}
    everything = tuple(range(len(scene)))
    events: list[Event] = []
    colors: list[list[int]] = []

    def add(narration: str, line: str, data: dict, key: bool = True, **fields: object) -> None:
        events.append(Event(EventKind.PIXEL, len(events), narration, LINES[line], key=key,
                            data={**seen, "image": [list(c) for c in colors], **data}, **fields))  # type: ignore[arg-type]

    first = construct_ray_through_pixel(camera, 0, 0, width, height)
    events.append(Event(EventKind.SETUP, 0, "The scene and the camera, before any ray is cast",
                        data={**seen, "image": [], "stage": "setup", "ray": None}))
    add(f"An image of {width} x {height} pixels, nothing cast yet", "image", {"stage": "image", "ray": None})
    for j in range(height):                                   # for( int j=0 ; j<height ; j++ )
        for i in range(width):                                # for( int i=0 ; i<width ; i++ )
            ray = construct_ray_through_pixel(camera, i, j, width, height)
            at = {"pixel": [i, j], "ray": ray.to_dict()}
            add(f"Pixel ({i}, {j}): the ray from the eye through its centre", "construct",
                {**at, "stage": "construct"})
            hit: Hit | None = structure.intersect(ray, CountingRecorder())  # type: ignore[attr-defined]
            best = (hit.t, hit.primitive) if hit is not None else None
            found = f"hits {scene[hit.primitive].name()} at t = {fmt(hit.t)}" if hit is not None else "hits nothing"
            hit_data = hit.to_dict() if hit is not None else None
            add(f"Pixel ({i}, {j}): the ray {found}", "find", {**at, "stage": "find", "hit": hit_data},
                best=best, tested=everything, hit_primitives=(hit.primitive,) if hit is not None else ())
            color = pixel_color(ray, hit)
            colors.append(list(color))
            shown = "the background" if hit is None else f"the colour of {scene[hit.primitive].name()}'s normal"
            add(f"Pixel ({i}, {j}) gets {shown}", "color",
                {**at, "stage": "color", "hit": hit_data, "color": list(color),
                 "label": scene[hit.primitive].label if hit is not None else None},
                best=best, tested=everything, hit_primitives=(hit.primitive,) if hit is not None else ())
    last = construct_ray_through_pixel(camera, width - 1, height - 1, width, height)
    events.append(Event(EventKind.DONE, len(events), f"All {width * height} pixels cast: return the image",
                        LINES["return"], data={**seen, "image": [list(c) for c in colors], "stage": "return",
                                               "ray": last.to_dict(), "hit": None}))
    params = dict(getattr(structure, "params", {}))
    return Trace(str(getattr(structure, "kind", "")), params, events, None, Counters(), first, None, PSEUDOCODE)
