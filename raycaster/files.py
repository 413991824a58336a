"""Reading a file that someone else wrote, within limits.

A lesson or a mesh file may be hostile or careless: a FIFO that never ends,
``/dev/zero``, a 1-KB ``.bz2`` that expands to gigabytes.  :func:`read_bytes`
reads only a regular file, never more than a stated number of bytes (after
decompression), and never blocks on an open that waits for a writer.
Every refusal is one ``ValueError`` line.
"""

from __future__ import annotations

import bz2
import lzma
import os
import stat
import zlib
from pathlib import Path
from typing import BinaryIO

#: Compressed file endings read transparently, and the decompressor each needs.
COMPRESSED = (".gz", ".bz2", ".xz")
#: Bytes read from disk at a time.
_CHUNK = 1 << 20


class FileLimitError(ValueError):
    """A file over a stated limit; ``str(error)`` is the one line to show."""


def inner_suffix(path: Path) -> str:
    """The ending that says what a file holds: ``.obj`` for ``cube.obj.bz2``."""
    suffixes = [s.lower() for s in path.suffixes]
    if suffixes and suffixes[-1] in COMPRESSED:
        suffixes = suffixes[:-1]
    return suffixes[-1] if suffixes else ""


def read_bytes(path: Path, limit: int, what: str = "file", decompress: bool = True) -> bytes:
    """The bytes of the regular file ``path`` (decompressed if ``decompress``
    and it ends in ``.gz``, ``.bz2`` or ``.xz``), at most ``limit`` of them.

    Parameters
    ----------
    path : Path
        The file.
    limit : int
        The most bytes accepted (after decompression).
    what : str
        What the file is, for the messages ("lesson file", "mesh").
    decompress : bool
        Whether a compressed file ending means "decompress it".

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    ValueError
        Not a regular file, unreadable, corrupt compression, or over ``limit``.
    """
    try:
        # O_NONBLOCK: opening a FIFO without a writer must not wait for one.
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise
    except OSError as error:
        raise ValueError(f"{path}: cannot read: {error.strerror or error}") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode):
        os.close(fd)
        kind = "is a folder" if stat.S_ISDIR(info.st_mode) else "is not a regular file"
        raise ValueError(f"{path}: {kind} (a {what} must be an ordinary file)")
    with os.fdopen(fd, "rb") as handle:
        os.set_blocking(fd, True)
        ending = path.suffix.lower()
        if not decompress or ending not in COMPRESSED:
            if info.st_size > limit:
                raise _over(path, what, limit)
            data = handle.read(limit + 1)
            if len(data) > limit:  # it grew while we read
                raise _over(path, what, limit)
            return data
        return _decompress(handle, ending, path, what, limit)


def _decompress(handle: BinaryIO, ending: str, path: Path, what: str, limit: int) -> bytes:
    """Stream-decompress ``handle``, stopping as soon as the output passes ``limit``."""
    out = bytearray()
    try:
        if ending == ".gz":
            inflate = zlib.decompressobj(wbits=31)
            while not inflate.eof and (chunk := handle.read(_CHUNK)):
                while chunk:
                    out += inflate.decompress(chunk, limit + 1 - len(out))
                    _check(out, path, what, limit)
                    chunk = inflate.unconsumed_tail
            if not inflate.eof:
                raise EOFError("the data ends early")
            return bytes(out)
        unpack = bz2.BZ2Decompressor() if ending == ".bz2" else lzma.LZMADecompressor()
        while not unpack.eof:
            if unpack.needs_input:
                chunk = handle.read(_CHUNK)
                if not chunk:
                    raise EOFError("the data ends early")
            else:
                chunk = b""  # the decompressor holds input still to turn into output
            out += unpack.decompress(chunk, max_length=limit + 1 - len(out))
            _check(out, path, what, limit)
    except (OSError, EOFError, zlib.error, lzma.LZMAError) as error:
        raise ValueError(f"{path}: corrupt {ending[1:]} data: {error}") from None
    return bytes(out)


def _check(out: bytearray, path: Path, what: str, limit: int) -> None:
    if len(out) > limit:
        raise _over(path, what, limit, decompressed=True)


def _over(path: Path, what: str, limit: int, decompressed: bool = False) -> FileLimitError:
    after = " after decompression" if decompressed else ""
    return FileLimitError(f"{path}: {what} is larger than the limit of {limit:,} bytes{after}")
