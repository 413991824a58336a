"""Reading a plain OBJ file (``v x y z`` and ``f i j k`` lines) with a few numpy passes.

trimesh's OBJ reader handles every corner of the format (materials, groups,
texture coordinates, polygons, negative indices) with Python work per line:
about 25 microseconds a face, half a minute for a million.  Most meshes a
student renders are plain: vertices, triangles by positive index, comments.
:func:`read_plain_obj` reads exactly those, in whole-file numpy operations, and
says ``None`` for anything else, which then goes to trimesh.  What it returns
is what trimesh's reader gives for such a file (the numbers parsed by the same
``numpy.fromstring``, only the vertices the faces use, in file order), so the
mesh made from it is the same.
"""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import NDArray

_SPACE = np.zeros(256, dtype=bool)
_SPACE[[ord(" "), ord("\t"), ord("\r"), ord("\n")]] = True
_NUMBER = _SPACE.copy()  # what a vertex line may hold after its "v"
_NUMBER[np.frombuffer(b"0123456789.eE+-", dtype=np.uint8)] = True
_INDEX = _SPACE.copy()   # what a face line may hold after its "f": positive indices only
_INDEX[np.frombuffer(b"0123456789", dtype=np.uint8)] = True

_OTHER, _VERTEX, _FACE, _SKIP = 0, 1, 2, 3


def read_plain_obj(data: bytes) -> tuple[NDArray[np.float64], NDArray[np.int64]] | None:
    """The vertices ``(n, 3)`` and 0-based triangles ``(m, 3)`` of OBJ text ``data``, or ``None``
    unless every line is ``v x y z``, ``f i j k`` (indices 1 .. n), a ``#`` comment or blank.

    The vertices are those the faces use, in file order, and the faces index them:
    what trimesh's OBJ reader gives for such a file.
    """
    if not data or data.count(b"\nf ") == 0 and not data.startswith(b"f "):
        return None
    text = np.frombuffer(data, dtype=np.uint8)
    ends = np.flatnonzero(text == ord("\n"))
    starts = np.concatenate([[0], ends + 1])
    if starts[-1] == len(text):
        starts = starts[:-1]
    lengths = np.diff(np.append(starts, len(text)))
    space = _SPACE[text]
    token = ~space
    token[1:] &= space[:-1]  # a token's first byte
    tokens = np.bincount(np.searchsorted(starts, np.flatnonzero(token), side="right") - 1,
                         minlength=len(starts))
    del space, token  # (a few bytes a byte of the file: let them go before the next)
    first = text[starts]
    second = np.where(lengths > 1, text[np.minimum(starts + 1, len(text) - 1)], ord("\n"))
    spaced = _SPACE[second]
    kind = np.full(len(starts), _OTHER, dtype=np.uint8)
    kind[(first == ord("v")) & spaced & (tokens == 4)] = _VERTEX
    kind[(first == ord("f")) & spaced & (tokens == 4)] = _FACE
    kind[(first == ord("#")) | (tokens == 0)] = _SKIP
    if np.any(kind == _OTHER):
        return None
    letters = text.copy()
    letters[starts[kind != _SKIP]] = ord(" ")  # the "v" and "f" themselves
    of_byte = np.repeat(kind, lengths)
    vertex_text, face_text = letters[of_byte == _VERTEX], letters[of_byte == _FACE]
    del letters, of_byte
    if not _NUMBER[vertex_text].all() or not _INDEX[face_text].all():
        return None
    vertex_bytes, face_bytes = vertex_text.tobytes(), face_text.tobytes()
    del vertex_text, face_text
    if b"-e" in vertex_bytes or b"+e" in vertex_bytes:
        return None  # trimesh rewrites these; leave them to it
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            vertices = np.fromstring(vertex_bytes, sep=" ", dtype=np.float64)
            faces = np.fromstring(face_bytes, sep=" ", dtype=np.int64)
        except (ValueError, DeprecationWarning):
            return None
    count = int(np.count_nonzero(kind == _VERTEX))
    if len(vertices) != 3 * count or len(faces) != 3 * np.count_nonzero(kind == _FACE):
        return None
    if faces.min() < 1 or faces.max() > count:
        return None
    faces = faces.reshape(-1, 3) - 1
    used = np.zeros(count, dtype=bool)
    used[faces] = True
    renumber = np.zeros(count, dtype=np.int64)
    renumber[used] = np.arange(int(used.sum()))
    return vertices.reshape(-1, 3)[used], renumber[faces]
