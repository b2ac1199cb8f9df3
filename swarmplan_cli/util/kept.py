"""A small in-memory cache: values by key, the least recently used dropped first."""

from __future__ import annotations

__all__ = ["Kept"]


class Kept:
    """Values by key, at most ``limit`` of them and ``budget`` bytes (as :meth:`put` is told); the least
    recently used go first, and the one put last always stays.

    Parameters
    ----------
    limit : int, optional
        Most values kept (no bound when None).
    budget : int, optional
        Most bytes kept (no bound when None).
    """

    def __init__(self, limit: int | None = None, budget: int | None = None):
        self.limit, self.budget = limit, budget
        self._items: dict = {}  # key -> (value, bytes), the least recently used first
        self._bytes = 0

    def __len__(self) -> int:
        return len(self._items)

    def get(self, key, default=None):
        """The value kept for ``key`` (now the most recently used), or ``default``."""
        hit = self._items.pop(key, None)
        if hit is None:
            return default
        self._items[key] = hit
        return hit[0]

    def put(self, key, value, nbytes: int = 0) -> None:
        """Keep ``value`` for ``key`` (taking ``nbytes``), dropping the least recently used beyond the bounds."""
        old = self._items.pop(key, None)
        if old is not None:
            self._bytes -= old[1]
        self._items[key] = (value, nbytes)
        self._bytes += nbytes
        while len(self._items) > 1 and ((self.limit is not None and len(self._items) > self.limit)
                                        or (self.budget is not None and self._bytes > self.budget)):
            self._bytes -= self._items.pop(next(iter(self._items)))[1]
