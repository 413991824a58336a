"""The colour scheme and sizes every output shares (PNG, SVG, PDF, viewer).

Colours are the Okabe-Ito palette, chosen to stay distinct for colour-blind
viewers and on a washed-out projector; states are also told apart by line
style (dashed = pruned, dotted = skipped) and weight, never by colour alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from viz.drawlist import State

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
BACKGROUND = (1.0, 1.0, 1.0)
TEXT = (0.1, 0.1, 0.1)


@dataclass(frozen=True)
class Look:
    """How an element in one state is drawn."""

    color: tuple[float, float, float]
    width: float        # stroke width in points at 1080p (scaled with the frame)
    dash: str           # "solid", "dashed" or "dotted"
    fill_alpha: float   # fill opacity for boxes/shapes


LOOKS: dict[State, Look] = {
    State.UNTESTED: Look(GREY, 2.0, "solid", 0.0),
    State.TESTING: Look(ORANGE, 4.5, "solid", 0.25),
    State.MISSED: Look(SKY_BLUE, 2.5, "solid", 0.08),
    State.HIT: Look(GREEN, 3.5, "solid", 0.15),
    State.PRUNED: Look(PURPLE, 2.5, "dashed", 0.10),
    State.SKIPPED: Look(LIGHT_GREY, 2.0, "dotted", 0.0),
}

RAY_COLOR = BLACK
RAY_PART_COLOR = VERMILLION    # the part of the ray under test
HIT_COLOR = VERMILLION         # the best hit so far
PLANE_COLOR = BLUE
ARROW_COLOR = BLUE

#: Sizes in points at a 1080-pixel-high frame; scale by height / 1080.
TITLE_SIZE = 34
CAPTION_SIZE = 26
NARRATION_SIZE = 30
LABEL_SIZE = 26
LEGEND_SIZE = 20
#: Fractions of the frame: the drawing area leaves room for the text.
TOP_MARGIN = 0.10      # title
BOTTOM_MARGIN = 0.17   # narration and caption
LEGEND_WIDTH = 0.17    # legend on the right


def look(state: State) -> Look:
    """The look of ``state``."""
    return LOOKS[state]


@lru_cache(maxsize=1)
def font_path() -> str:
    """DejaVu Sans, shipped with matplotlib: the same face in every output."""
    from matplotlib import font_manager

    return font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans"), fallback_to_default=True)
