"""The colour scheme and sizes every output shares (PNG, SVG, PDF, viewer).

Colours are the Okabe-Ito palette, chosen to stay distinct for colour-blind
viewers and on a washed-out projector; states are also told apart by line
style (dashed = pending or pruned, dotted = skipped) and weight (current 6,
path 4, under test 4.5, the rest 1.5 to 3), never by colour alone.  A box or
region the ray walks through is *visited* (blue-grey), never the hit green.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from viz.drawlist.states import State

#: RGB in 0..1.
BLACK = (0.0, 0.0, 0.0)
ORANGE = (0.902, 0.624, 0.0)        # E69F00
SKY_BLUE = (0.337, 0.706, 0.914)    # 56B4E9
GREEN = (0.0, 0.620, 0.451)         # 009E73
YELLOW = (0.941, 0.894, 0.259)      # F0E442
BLUE = (0.0, 0.447, 0.698)          # 0072B2
VERMILLION = (0.835, 0.369, 0.0)    # D55E00
PURPLE = (0.800, 0.475, 0.655)      # CC79A7
GREY = (0.45, 0.45, 0.45)
LIGHT_GREY = (0.78, 0.78, 0.78)
FAINT_GREY = (0.88, 0.88, 0.88)
BLUE_GREY = (0.40, 0.50, 0.60)     # the trail: a neutral blue-grey, never a hit colour
BACKGROUND = (1.0, 1.0, 1.0)
TEXT = (0.1, 0.1, 0.1)


@dataclass(frozen=True)
class Look:
    """How an element in one state is drawn."""

    color: tuple[float, float, float]
    width: float        # stroke width in points at 1080p (scaled with the frame)
    dash: str           # "solid", "dashed" or "dotted"
    fill_alpha: float   # fill opacity for boxes/shapes


#: One look per state.  Five fill: the box/cell/side under test (orange), the current node
#: (blue), the trail (a very light blue-grey), a pruned box (purple) and a skipped one (light
#: grey); shapes fill when tested or skipped.
#: Nesting shows by outline weight — current 6, path 4, the rest 2 to 3 — and a frame fills at
#: most one volume over any point (:mod:`viz.drawlist.fills`), so every colour is a legend swatch.
#: Dashed = waiting (pending) or cut off (pruned), dotted = never needed (skipped).
LOOKS: dict[State, Look] = {
    State.UNTESTED: Look(GREY, 1.5, "solid", 0.0),
    State.TESTING: Look(ORANGE, 4.5, "solid", 0.28),
    State.CURRENT: Look(BLUE, 6.0, "solid", 0.12),
    State.PATH: Look(BLUE, 4.0, "solid", 0.0),
    State.VISITED: Look(BLUE_GREY, 2.5, "solid", 0.16),
    State.PENDING: Look(ORANGE, 3.0, "dashed", 0.0),
    State.PRUNED: Look(PURPLE, 3.0, "dashed", 0.12),
    State.SKIPPED: Look(LIGHT_GREY, 2.0, "dotted", 0.2),
    State.MISSED: Look(SKY_BLUE, 3.0, "solid", 0.0),
    State.HIT: Look(GREEN, 3.5, "solid", 0.18),
    State.CLOSEST: Look(VERMILLION, 4.5, "solid", 0.25),
}

#: 3D: how a box off the ray's way (untested, skipped) is drawn when ``DrawList.quiet_boxes`` is "faint".
FAINT_BOX = Look(FAINT_GREY, 1.0, "solid", 0.0)
QUIET_STATES = (State.UNTESTED, State.SKIPPED)

RAY_COLOR = BLACK
RAY_PART_COLOR = VERMILLION    # the part of the ray under test
HIT_COLOR = VERMILLION         # the best hit so far
PLANE_COLOR = BLUE
ARROW_COLOR = BLUE
MESH_UNTESTED = LIGHT_GREY     # an untested triangle (3D): paler than a grey outline, so tested ones stand out
PENDING_COLOR = LOOKS[State.TESTING].color   # a node waiting on the stack: to be tested later

#: Widths and marker sizes every renderer draws the same, in pixels at 1080p (scale by height / 1080).
RAY_WIDTH = 2.0           # the whole ray, thin
RAY_PART_WIDTH = 6.0      # the part of the ray under test, thick
RAY_ORIGIN_RADIUS = 5.0   # the dot at the ray's origin
HIT_RADIUS = 9.0          # the closest hit, or the query point (2D)
MARKER_RING = 2.5         # a marker's white ring reaches this far beyond its dot...
MARKER_EDGE = 3.5         # ...and its thin dark edge this far: a marker shows on any line
PLANE_WIDTH = 2.5         # the least width of a split line
ARROW_WIDTH = 2.5         # the shaft of a split line's arrow (and of the 3D ray's head)
ARROW_HEAD = 16.0         # the length of an arrowhead (the ray's, a split line's)
LEGEND_ARROW_WIDTH = 2.0  # a split line's arrow in its legend swatch
NEST_GAP = 5.0            # a BVH box grows this much per level below it, to stay apart from its children
#: How a pending node's name is marked: a dashed box, ``PENDING_PAD`` font sizes around the name.
PENDING_WIDTH = 2.5
PENDING_DASH = "dashed"
PENDING_PAD = 0.3
#: A label stands out from the lines under it: a halo (PNG) or a faint box (SVG/PDF) of the background
#: colour, ``LABEL_HALO`` font sizes wide; the box has opacity ``LABEL_BOX_ALPHA``.
LABEL_HALO = 0.12
LABEL_BOX_ALPHA = 0.7

#: Sizes in pixels at a 1080-pixel-high frame (scale by height / 1080), chosen to read from the back
#: row of a lecture hall: the narration at least 40, shape and node labels at least 28, nothing under 24.
TITLE_SIZE = 36
CAPTION_SIZE = 28
NARRATION_SIZE = 40
LABEL_SIZE = 30           # a shape's letter, a split line's number
LEGEND_SIZE = 28          # a box's, cell's or region's name in the picture (the legend panel uses SMALL_SIZE)
SMALL_SIZE = 24           # the legend, counters, step counter, notes: the least any text may be
CODE_SIZE = 28            # pseudocode, shrunk to fit its panel down to MIN_TEXT
MIN_TEXT = 24             # no text on a 1080p slide is smaller
#: The slide's margins and gaps, pixels at 1080p.
MARGIN = 22
GAP = 18
NODE_LABEL_SIZE = 28     # a box's, cell's or tree node's name on the picture (>= 28 px at 1080p)
#: The counters the legend shows, in order: the non-zero ones, and always the shape tests.
COUNTER_NAMES = {"node_visits": "nodes visited", "box_tests": "box tests", "cell_visits": "cells visited",
                 "primitive_tests": "shape tests", "early_exits": "early exits"}


def look(state: State) -> Look:
    """The look of ``state``."""
    return LOOKS[state]


def fill_color(lk: Look, background: tuple[float, float, float] = BACKGROUND) -> tuple[float, float, float]:
    """``lk``'s fill as one opaque colour: its colour at ``fill_alpha`` over ``background``.

    A shape's fill is painted so, not translucent: over a filled box it shows
    its own legend colour rather than a blend of the two.
    """
    a = lk.fill_alpha
    return tuple(a * c + (1 - a) * b for c, b in zip(lk.color, background))  # type: ignore[return-value]


def mesh_color(state: State) -> tuple[float, float, float]:
    """The colour a triangle (3D) in ``state`` is painted: its look's, but pale when untested."""
    return MESH_UNTESTED if state is State.UNTESTED else LOOKS[state].color


@lru_cache(maxsize=1)
def font_path() -> str:
    """DejaVu Sans, shipped with matplotlib: the same face in every output."""
    from matplotlib import font_manager

    return font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans"), fallback_to_default=True)

#: A 3D frame with more boxes than this draws only those the ray touched
#: (tested, hit, missed, pruned) and the root: thousands of grey boxes read as noise.
MAX_3D_QUIET_BOXES = 256
