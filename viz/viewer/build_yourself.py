"""The viewer's "Build it yourself" mode: the student places the splits, sees the tree and its cost.

For the 2D lessons of the k-d tree, the BSP tree and the BVH (key Y, or the
Build window's button).  The model is a :class:`~raycaster.handmade.HandTree`;
after each placement the viewer shows the hand tree as it shows any structure
(the picture, the Structure window's tree, the ray's trace), and the Build it
yourself window (:mod:`viz.viewer.panels_build_yourself`) its cost beside the
automatic builder's (:mod:`raycaster.handmade.cost`).

On the canvas: k-d, a click splits the region under the cursor through it; BSP,
a drag places a line; BVH, a dragged box groups the shapes wholly inside it.
Undo drops the last split.  Save writes the tree as a lesson file
(:mod:`lessons.save_tree`), asking before it replaces a file.  Leaving the mode
gives the lesson its own tree back.

:class:`BuildYourself` is plain data (it lives in ``state.window``); the
functions that change it and the query are :mod:`viz.viewer.actions.build_yourself`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from raycaster.handmade import HandTree, TreeCost
from raycaster.structures import Structure

#: What each kind's canvas gesture is, as the window says it.
HOW = {"kdtree": "Click in a region to split it through that point (the axis alternates, or choose one).",
       "bsp": "Drag a line across a region to split it by that line (the arrow side is on your right).",
       "bvh": "Drag a box around whole shapes to group them into a volume."}


@dataclass
class BuildYourself:
    """The mode's state.

    Attributes
    ----------
    active : bool
    hand : HandTree or None
    hand_cost, auto_cost : TreeCost or None
        The figures of the student's tree and of the automatic builder's.
    auto : Structure or None
        The automatic builder's tree over the same scene.
    lesson_structure : Structure or None
        The lesson's own tree, given back when the mode ends.
    scene_id : int
        ``id`` of the scene the mode started on (another lesson opened ends it).
    drag_from, drag_to : (float, float) or None
        The world points of a BSP or BVH drag in progress.
    save_path : str
    confirm : str or None
        The path of an existing file the student is asked to confirm replacing.
    message : str
        The last placement's, undo's or save's outcome.
    counted_ray : (origin, direction) or None
        The query's ray the costs' "lesson's ray" figures were counted for.
    """

    active: bool = False
    hand: HandTree | None = None
    hand_cost: TreeCost | None = None
    auto_cost: TreeCost | None = None
    auto: Structure | None = None
    lesson_structure: Structure | None = None
    scene_id: int = 0
    drag_from: tuple[float, float] | None = None
    drag_to: tuple[float, float] | None = None
    save_path: str = ""
    confirm: str | None = None
    message: str = ""
    counted_ray: Any = None
