"""A robot's conflict-based-search constraints, and what SIPP is told of them.

A constraint forbids the robot to occupy a node of its mission graph during a
closed interval, or to start a move (traversal ``2 * edge + forward``, a
dwell move included) during one. SIPP consumes them as it consumes moving
bodies: a node's safe intervals lose the forbidden times, a move's forbidden
departures gain them (see :class:`Constrained`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..safety import merge_intervals

__all__ = ["Constrained", "Constraints"]


@dataclass(frozen=True)
class Constraints:
    """The constraints of one robot: ``nodes`` and ``moves`` map a node or a traversal key to ``((lo, hi), ...)``."""

    nodes: dict = field(default_factory=dict)
    moves: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return sum(len(v) for v in self.nodes.values()) + sum(len(v) for v in self.moves.values())

    def adding(self, kind: str, where: int, lo: float, hi: float) -> "Constraints":
        """A copy with one more constraint: ``kind`` ``"node"`` (occupancy) or ``"move"`` (departure)."""
        nodes, moves = dict(self.nodes), dict(self.moves)
        table = nodes if kind == "node" else moves
        table[where] = tuple(sorted(table.get(where, ()) + ((float(lo), float(hi)),)))
        return Constraints(nodes, moves)

    def asked_for(self, known: tuple) -> tuple:
        """``SearchProblem.known_edges`` with every constrained move to be asked for (its answer gets them)."""
        key_map = np.array(known[0], dtype=np.int64, copy=True)
        keys = [k for k in self.moves if k < len(key_map)]
        key_map[keys] = -1
        return (key_map, *known[1:])

    def wrap(self, asked) -> "Constrained":
        """What the search asks of ``asked`` (``intervals``, ``unsafe_departures``), with these constraints."""
        return Constrained(asked, self)


def _subtract(lo: list, hi: list, cuts) -> tuple[list, list]:
    """Closed safe intervals ``lo[k]..hi[k]`` without the closed ``cuts`` (their end points stay safe)."""
    out_lo, out_hi = [], []
    for a, b in zip(lo, hi):
        pieces = [(a, b)]
        for c0, c1 in cuts:
            nxt = []
            for p0, p1 in pieces:
                if c1 <= p0 or c0 >= p1:
                    nxt.append((p0, p1))
                    continue
                if c0 > p0:
                    nxt.append((p0, c0))
                if c1 < p1:
                    nxt.append((c1, p1))
            pieces = nxt
        for p0, p1 in pieces:
            out_lo.append(p0)
            out_hi.append(p1)
    return out_lo, out_hi


class Constrained:
    """A mission's safety answers (``robot._MissionSafety``) with a robot's :class:`Constraints` added."""

    def __init__(self, asked, constraints: Constraints):
        self.asked, self.constraints = asked, constraints

    @property
    def lazy_s(self) -> float:
        return self.asked.lazy_s

    def intervals(self, nodes):
        """``(counts, lo, hi)`` of ``nodes``: their safe intervals less the forbidden occupancies."""
        counts, lo, hi = self.asked.intervals(nodes)
        cut = self.constraints.nodes
        nodes = np.asarray(nodes, dtype=np.int64).tolist()
        if not any(n in cut for n in nodes):
            return counts, lo, hi
        ends = np.concatenate([[0], np.cumsum(counts)]).tolist()
        lo, hi = np.asarray(lo, float).tolist(), np.asarray(hi, float).tolist()
        new_counts, new_lo, new_hi = [], [], []
        for k, n in enumerate(nodes):
            a, b = lo[ends[k]:ends[k + 1]], hi[ends[k]:ends[k + 1]]
            if n in cut:
                a, b = _subtract(a, b, cut[n])
            new_counts.append(len(a))
            new_lo += a
            new_hi += b
        dtype = np.asarray(counts).dtype
        return np.asarray(new_counts, dtype=dtype), np.asarray(new_lo, float), np.asarray(new_hi, float)

    def unsafe_departures(self, keys, t_los, t_his):
        """The forbidden departures of traversals ``keys`` (``SearchProblem.unsafe_departures``), constraints added."""
        got, ptr, lo, hi, k_lo, k_hi = self.asked.unsafe_departures(keys, t_los, t_his)
        extra = self.constraints.moves
        got_list = np.asarray(got).tolist()
        if not any(k in extra for k in got_list):
            return got, ptr, lo, hi, k_lo, k_hi
        owner, add_lo, add_hi = [np.repeat(np.arange(len(got_list)), np.diff(ptr))], [lo], [hi]
        for j, key in enumerate(got_list):
            for c0, c1 in extra.get(key, ()):
                owner.append(np.array([j]))
                add_lo.append(np.array([c0]))
                add_hi.append(np.array([c1]))
        m_ptr, m_lo, m_hi = merge_intervals(np.concatenate(owner), np.concatenate(add_lo), np.concatenate(add_hi),
                                            len(got_list))
        return got, m_ptr, m_lo, m_hi, k_lo, k_hi
