"""Trees built by hand (the viewer's "Build it yourself"): the student's splits
(:mod:`~raycaster.handmade.tree`) and what a tree costs next to the automatic
builder's (:mod:`~raycaster.handmade.cost`)."""

from raycaster.handmade.cost import TreeCost, random_rays, sah_cost, tree_cost
from raycaster.handmade.tree import HAND_KINDS, HandError, HandTree

__all__ = ["HAND_KINDS", "HandError", "HandTree", "TreeCost", "random_rays", "sah_cost", "tree_cost"]
