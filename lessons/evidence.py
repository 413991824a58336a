"""No spoilers: a section's caption may not come before the steps it concludes from.

A section may declare its evidence, the events its caption states a
conclusion about, each as a short phrase::

    evidence = ["tested D", "missed volume 4", "pruned volume 3", "done"]

- ``tested X`` / ``hit X`` / ``missed X``: shape ``X`` is tested (and hit, or missed);
- ``tested volume N`` / ``hit volume N`` / ``missed volume N``: the box of node ``N``
  is tested (and hit, or missed); ``cell``, ``region`` and ``node`` say the same as ``volume``;
- ``entered volume N``: the node (cell, region) is entered or visited;
- ``pruned volume N``: the node is skipped by early exit;
- ``split volume N``: a build splits the node (or a traversal splits the ray there);
- ``sorted``: children are sorted by their distance; ``done``: the query is finished.

:func:`evidence_step` finds the key step at which a phrase is on the screen;
the runner rejects a section whose ``step`` comes before it.
"""

from __future__ import annotations

import re

from raycaster.events import Event, EventKind
from raycaster.structures import Structure
from raycaster.trace import Trace

#: The verbs of an evidence phrase, for the error message.
VERBS = ("tested", "hit", "missed", "entered", "pruned", "split", "sorted", "done")

_PHRASE = re.compile(r"^(tested|hit|missed|entered|pruned|split)\s+(?:(volume|cell|region|node)\s+)?(.+)$"
                     r"|^(sorted|done)$")
_NODE_KINDS = {"tested": (EventKind.BOX_TEST,), "hit": (EventKind.BOX_TEST,), "missed": (EventKind.BOX_TEST,),
               "entered": (EventKind.NODE_ENTER, EventKind.CELL_VISIT), "pruned": (EventKind.PRUNE,),
               "split": (EventKind.SPLIT,)}


class EvidenceError(ValueError):
    """A phrase that cannot be read, or evidence that never happens; ``str`` says which."""


def _matches(phrase: str, event: Event, structure: Structure) -> bool:
    """Does ``event`` show what ``phrase`` says?"""
    match = _PHRASE.match(phrase.strip())
    if match is None:
        raise EvidenceError(f"cannot read {phrase!r} (expected '<{'|'.join(VERBS[:6])}> SHAPE', "
                            f"'<verb> volume NAME', 'sorted' or 'done')")
    verb, node_word, what, alone = match.groups()
    if alone == "sorted":
        return event.kind is EventKind.SORT
    if alone == "done":
        return event.kind is EventKind.DONE
    if node_word is not None or verb in ("entered", "pruned", "split"):
        if event.kind not in _NODE_KINDS[verb] or event.node is None:
            return False
        nodes = structure.node_list
        if not 0 <= event.node < len(nodes) or nodes[event.node].name != what:
            return False
        if verb in ("hit", "missed"):
            return bool(event.data.get("hit")) == (verb == "hit")
        return True
    if event.kind is not EventKind.PRIM_TEST or event.primitive is None:
        return False
    if structure.scene[event.primitive].label != what:
        return False
    return verb == "tested" or bool(event.data.get("hit")) == (verb == "hit")


def evidence_step(phrase: str, trace: Trace, structure: Structure) -> int:
    """The key step (numbered as ``rayviz trace`` numbers them, 1 the first after
    the setup frame) at which ``phrase`` is first on the screen: the step of its
    event, or for a bookkeeping event the next key step (the one that states it).

    Raises
    ------
    EvidenceError
        If the phrase cannot be read or its event never happens.
    """
    number = 0
    for event in trace.events:
        counts = event.key and event.kind is not EventKind.SETUP
        number += counts
        if _matches(phrase, event, structure):
            total = len(trace.key_narration)
            return number if counts else min(number + 1, total)
    raise EvidenceError(f"{phrase!r} never happens in this query")
