"""Small tools every stage uses: sorted-id array helpers, a least-recently-used cache, atomic files, package faces.

Takes plain numpy arrays, values, paths and module names, with no planning meaning given to them.
Gives :func:`unique` / :func:`union` (as numpy's, without NaN, by sorting), :func:`ragged` (runs of a flat
array), :class:`Kept` (values by key within a count and a byte budget), :func:`atomic_write` and its kin,
:class:`Jobs` (a function run over many jobs through Dask distributed, or in this process), and :func:`face` (a
package's names imported on first use).
Promises: an atomic write leaves either the old file or the whole new one, never a part; it imports nothing of
the other stages.
"""

from .lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "arrays": ["ragged", "union", "unique"],
    "cluster": ["Jobs", "SchedulerUnreachable"],
    "files": ["atomic_write", "discard_in_flight", "write_bytes_atomic"],
    "kept": ["Kept"],
    "lazy": ["face"],
})
