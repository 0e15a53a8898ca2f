"""A cut-short HDF5 file, recognised from its superblock before the HDF5 library opens it.

The superblock (HDF5 file format specification, "Superblock") sits at byte 0 or at 512,
1024, 2048, ... after a user block, and records the end-of-file address: the length of
the file as it was written. A file shorter than that lost its tail (an interrupted copy
or download), and its metadata may point past the end. Such a file is refused here with
one plain reason, cheaply and before h5py (which then has nothing left to get stuck on).
"""

from __future__ import annotations

import os

__all__ = ["truncation"]

SIGNATURE = b"\x89HDF\r\n\x1a\n"

#: Where the end-of-file address starts, in bytes after the signature, by superblock version
#: (versions 0 and 1: base address after 16 resp. 20 bytes, then the free-space and the
#: end-of-file addresses; versions 2 and 3: base address after 4 bytes, then the superblock
#: extension and the end-of-file addresses), and where the size of offsets is.
_LAYOUT = {0: (16, 5), 1: (20, 5), 2: (4, 1), 3: (4, 1)}


def truncation(path: str | os.PathLike) -> str | None:
    """Why the HDF5 file ``path`` is cut short, or None.

    None also where this cannot tell (no HDF5 signature, an unknown superblock version,
    an undefined end-of-file address): the HDF5 library then judges the file itself.
    """
    size = os.path.getsize(path)
    with open(path, "rb") as fh:
        start = 0
        while start + len(SIGNATURE) <= size:
            fh.seek(start)
            if fh.read(len(SIGNATURE)) == SIGNATURE:
                break
            start = 512 if start == 0 else 2 * start
        else:
            return None
        head = fh.read(64)
    if not head:
        return f"truncated: {size} bytes, the superblock cut off after its signature"
    layout = _LAYOUT.get(head[0])
    if layout is None:
        return None
    at, offsets_at = layout
    if len(head) <= offsets_at:
        return f"truncated: {size} bytes, inside the superblock"
    width = head[offsets_at]
    if width not in (2, 4, 8):
        return None
    eof_at = at + 2 * width
    if len(head) < eof_at + width:
        return f"truncated: {size} bytes, inside the superblock"
    field = head[eof_at : eof_at + width]
    if field == b"\xff" * width:  # undefined address
        return None
    end = int.from_bytes(field, "little")
    if size < end:
        return f"truncated: {size} of the {end} bytes it was written with"
    return None
