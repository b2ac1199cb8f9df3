"""Small tools every stage uses: sorted-id array helpers, a least-recently-used cache, atomic files.

Takes plain numpy arrays, values and paths; gives no planning meaning to them.
Promises: an atomic write leaves either the old file or the whole new one, never a part.
"""

from .lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "arrays": ["ragged", "union", "unique"],
    "files": ["atomic_write", "discard_in_flight", "write_bytes_atomic"],
    "kept": ["Kept"],
})
