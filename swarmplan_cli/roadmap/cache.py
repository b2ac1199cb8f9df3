"""The roadmap cache: one file per roadmap key in a folder, and values kept in memory by a roadmap's content.

A roadmap's key (:func:`roadmap_key`) hashes everything it depends on, so a
file found under it can be used as it is; a file that cannot (another format,
a checksum mismatch, a damaged archive) is rebuilt with a warning.
"""

from __future__ import annotations

import hashlib
import json
import warnings
import zipfile
from pathlib import Path

import numpy as np

from ..util import Kept, atomic_write
from .graph import Roadmap
from .prm import _sampling

__all__ = ["CACHE_FORMAT", "roadmap_key", "RoadmapCache", "kept_for"]

CACHE_FORMAT = "swarmplan-roadmap/4"  # raised whenever stored roadmaps go stale: docs/design/roadmap.md, 'Cache format'
HELD_ROADMAPS = 8  # roadmaps a cache keeps in memory after loading them


def roadmap_key(payload: dict) -> str:
    """Hash of everything a roadmap depends on (a JSON-able mapping)."""
    blob = json.dumps({"format": CACHE_FORMAT, "sampling": _sampling(), **payload}, sort_keys=True,
                      separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def kept_for(store: Kept, key, roadmap: Roadmap, build):
    """``build()``, kept in ``store`` under ``key`` for this roadmap's content.

    A roadmap loaded again (new arrays, same content) finds what was kept; one
    whose arrays changed since, even the same ones written to, does not: the
    read-only arrays seen are trusted by identity, the others compared with
    copies taken then.
    """
    hit = store.get(key)
    if hit is not None and not all(
            (y is seen and not y.flags.writeable) or np.array_equal(x, y)
            for x, seen, y in zip(hit[0], hit[1], (roadmap.nodes, roadmap.edges))):
        hit = None
    if hit is None:
        hit = ((roadmap.nodes.copy(), roadmap.edges.copy()), (roadmap.nodes, roadmap.edges), build())
        store.put(key, hit)
    return hit[2]


class RoadmapCache:
    """Roadmaps stored one file per key in a folder; corrupt files are rebuilt with a warning."""

    def __init__(self, folder):
        self.folder = Path(folder)
        # roadmaps this cache loaded (read-only), by key, with the file's (inode, size, mtime, ctime) then: a
        # file unchanged since is not read and checked again (many scenarios on one floor, one process)
        self._held = Kept(limit=HELD_ROADMAPS)

    @staticmethod
    def _stamp(path: Path):
        st = path.stat()
        return st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns

    def path(self, key: str) -> Path:
        return self.folder / f"{key}.npz"

    @staticmethod
    def _checksum(nodes, edges) -> str:
        h = hashlib.sha256()
        h.update(np.ascontiguousarray(nodes, dtype="<f8").tobytes())
        h.update(np.ascontiguousarray(edges, dtype="<i8").tobytes())
        return h.hexdigest()

    def load(self, key: str) -> Roadmap | None:
        """The cached roadmap for ``key``, or None when absent or unusable (warned)."""
        path = self.path(key)
        if not path.exists():
            return None
        held = self._held.get(key)
        if held is not None:
            try:
                if held[0] == self._stamp(path):
                    return held[1]
            except OSError:
                pass
        try:
            with np.load(path, allow_pickle=False) as data:
                meta = json.loads(str(data["meta"]))
                nodes = np.array(data["nodes"], dtype=float)
                edges = np.array(data["edges"], dtype=np.int64)
            problem = self._problem(key, meta, nodes, edges)
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, json.JSONDecodeError) as exc:
            problem = f"unreadable ({type(exc).__name__})"
        if problem:
            warnings.warn(f"roadmap cache {path}: {problem}; rebuilding", RuntimeWarning, stacklevel=2)
            return None
        nodes.flags.writeable = edges.flags.writeable = False  # held and handed out again
        roadmap = Roadmap(nodes, edges, key, bool(meta["rotation"]), float(meta["radius"]))
        self._hold(path, roadmap)
        return roadmap

    @classmethod
    def _problem(cls, key: str, meta: dict, nodes: np.ndarray, edges: np.ndarray) -> str | None:
        """Why a file read for ``key`` cannot be used, or None when it can."""
        problem = None
        if meta.get("format") != CACHE_FORMAT:
            problem = f"format {meta.get('format')!r}, expected {CACHE_FORMAT!r}"
        elif meta.get("key") != key:
            problem = "its key does not match its name"
        elif meta.get("checksum") != cls._checksum(nodes, edges):
            problem = "checksum mismatch"
        elif nodes.ndim != 2 or nodes.shape[1] != 3 or edges.ndim != 2 or edges.shape[1] != 2:
            problem = "arrays of the wrong shape"
        elif len(edges) and (edges.min() < 0 or edges.max() >= len(nodes)):
            problem = "edges name missing nodes"
        return problem

    def _hold(self, path: Path, roadmap: Roadmap) -> None:
        try:
            stamp = self._stamp(path)
        except OSError:
            return
        self._held.put(roadmap.key, (stamp, roadmap))

    def save(self, roadmap: Roadmap) -> Path:
        """Write atomically (temporary file in the same folder, then rename)."""
        self.folder.mkdir(parents=True, exist_ok=True)
        meta = {
            "format": CACHE_FORMAT,
            "key": roadmap.key,
            "rotation": roadmap.rotation,
            "radius": roadmap.radius,
            "checksum": self._checksum(roadmap.nodes, roadmap.edges),
        }
        path = self.path(roadmap.key)

        def write(tmp: str) -> None:
            with open(tmp, "wb") as fh:
                np.savez(fh, nodes=roadmap.nodes, edges=roadmap.edges, meta=np.array(json.dumps(meta)))

        atomic_write(path, write)
        return path
