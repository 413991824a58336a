"""What the viewer's panels share: the colour of the current line and the counters' names."""

from __future__ import annotations

from imgui_bundle import imgui

#: Colour of the current pseudocode line and of the selected node's text.
CURRENT = imgui.ImVec4(1.0, 0.78, 0.2, 1.0)
COUNTER_NAMES = (("node_visits", "node visits"), ("box_tests", "box tests"), ("cell_visits", "cell visits"),
                 ("primitive_tests", "primitive tests"), ("early_exits", "early exits"))
#: Pixels around the ray's origin that grab it for dragging.
GRAB_RADIUS = 14.0
