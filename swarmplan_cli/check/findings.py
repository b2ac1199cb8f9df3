"""Findings of the validator's checks, collected per sample and collapsed into reported intervals."""

from __future__ import annotations

import functools

import numpy as np
import shapely

from .report import Note, Violation

#: intervals reported per (robot, other, kind) before the rest is summarised
MAX_RUNS = 3


def _first_per_sample(parts):
    """Concatenate ``(sample indices, values, order)`` parts; sorted indices, the first value found for each, and
    their order numbers (see :meth:`_Findings.collision`)."""
    idx = np.concatenate([p[0] for p in parts])
    val = np.concatenate([p[1] for p in parts])
    seq = _seqs(parts, 2)
    order = np.argsort(idx, kind="stable")
    idx, first = np.unique(idx[order], return_index=True)
    return idx, val[order][first], seq[order][first]


def _seqs(parts, at: int) -> np.ndarray:
    """The order numbers of the parts' hits (item ``at`` of each part; the sample indices when None), those of
    different parts never consecutive."""
    out, base = [], 0
    for p in parts:
        seq = p[0] if p[at] is None else p[at]
        if len(parts) > 1 and p[at] is not None:
            seq = seq + base
            base = int(seq.max()) + 2
        out.append(np.asarray(seq, dtype=np.int64))
    return np.concatenate(out)


class _Findings:
    """Hits keyed by (kind, robot, other, label), collapsed into intervals at the end."""

    def __init__(self, times: np.ndarray, rest: bool = False):
        self.times = times
        self.rest = rest  # everything is at rest from the last instant on (until the horizon)
        self.collisions: dict = {}  # key -> list of (idx, geoms_a, index_a, geoms_b, index_b)
        self.valued: dict = {}  # key -> list of (idx, value), value to maximise
        self.closeness: dict = {}  # key (its last item the limit) -> list of (idx, distance)
        self.violations: list[Violation] = []
        self.notes: list[Note] = []

    def collision(self, kind, robot, other, idx, a, ia, b, ib, seq=None):
        """Contact at samples ``idx``; the polygons are ``a[ia]`` and ``b[ib]`` (gathered lazily).

        ``seq`` numbers the hits among the instants checked for them (consecutive numbers: consecutive checked
        instants, so one reported interval); without it the sample indices are (every instant checked).
        """
        if len(idx):
            self.collisions.setdefault((kind, robot, other), []).append((idx, a, ia, b, ib, seq))

    def valued_hit(self, kind, robot, other, idx, value, what, seq=None):
        if len(idx):
            self.valued.setdefault((kind, robot, other, what), []).append((idx, value, seq))

    def close(self, kind, robot, other, idx, dist, limit, seq=None):
        if len(idx):
            self.closeness.setdefault((kind, robot, other, limit), []).append((idx, dist, seq))

    # ---- collapsing

    @staticmethod
    def _runs(idx: np.ndarray, seq: np.ndarray | None = None):
        breaks = np.flatnonzero(np.diff(idx) > 1) if seq is None else np.flatnonzero(np.diff(seq) != 1)
        starts = np.concatenate([[0], breaks + 1])
        ends = np.concatenate([breaks, [len(idx) - 1]])
        return list(zip(starts.tolist(), ends.tolist()))

    def _span(self, idx, lo, hi) -> str:
        t0, t1 = self.times[idx[lo]], self.times[idx[hi]]
        n = hi - lo + 1
        later = ""
        if self.rest and idx[hi] == len(self.times) - 1:
            later = f" (and on: everything is at rest from t={t1:.3f})"
        if n == 1:
            return f"at t={t0:.3f}{later}"
        return f"from t={t0:.3f} to {t1:.3f}, {n} samples{later}"

    def _emit_runs(self, kind, robot, other, idx, describe, seq=None):
        runs = self._runs(idx, seq)
        for r, (lo, hi) in enumerate(runs[:MAX_RUNS]):
            detail = describe(lo, hi) + " " + self._span(idx, lo, hi)
            if r == MAX_RUNS - 1 and len(runs) > MAX_RUNS:
                rest = runs[MAX_RUNS:]
                n_rest = sum(h - l + 1 for l, h in rest)
                detail += (
                    f"; {len(rest)} more interval(s), {n_rest} samples,"
                    f" until t={self.times[idx[rest[-1][1]]]:.3f}"
                )
            self.violations.append(Violation(float(self.times[idx[lo]]), robot, other, kind, detail))

    def finish(self):
        """Collapse the hits into violations and notes, each list sorted by time."""
        self._finish_collisions()
        self._finish_valued()
        self._finish_closeness()
        self.violations.sort(key=lambda v: (v.time, v.robot, v.kind, v.other or ""))
        self.notes.sort(key=lambda v: (v.time, v.robot, v.kind, v.other or ""))

    def _finish_collisions(self):
        for (kind, robot, other), parts in self.collisions.items():
            idx = np.concatenate([p[0] for p in parts])
            a = np.concatenate([p[1][p[2]] if len(parts) > 1 else p[2] for p in parts])
            b = np.concatenate([p[3][p[4]] if len(parts) > 1 else p[4] for p in parts])
            src_a, src_b = (parts[0][1], parts[0][3]) if len(parts) == 1 else (None, None)
            seq = _seqs(parts, 5)
            idx, first = np.unique(idx, return_index=True)
            a, b, seq = a[first], b[first], seq[first]
            self._emit_runs(kind, robot, other, idx, functools.partial(_overlap_words, a, b, src_a, src_b), seq)

    def _finish_valued(self):
        for (kind, robot, other, what), parts in self.valued.items():
            idx, val, seq = _first_per_sample(parts)
            self._emit_runs(kind, robot, other, idx, functools.partial(_largest_words, val, what), seq)

    def _finish_closeness(self):
        for (kind, robot, other, limit), parts in self.closeness.items():
            idx, dist, seq = _first_per_sample(parts)
            k = int(np.argmin(dist))
            runs = self._runs(idx, seq)
            lo, hi = runs[0]
            t_deep = float(self.times[idx[k]])
            what = "dilation margin" if kind == "dilation" else "margin"
            where = (
                self._span(idx, lo, hi)
                if len(runs) == 1
                else f"{len(runs)} intervals, {len(idx)} samples, first {self._span(idx, lo, hi)}"
            )
            detail = (
                f"enters the {limit:.3f} m {what}: deepest intrusion {limit - dist[k]:.4f} m"
                f" at t={t_deep:.3f} (clearance {dist[k]:.4f} m); {where}"
            )
            self.notes.append(Note(t_deep, robot, other, kind, detail))


def _overlap_words(a, b, src_a, src_b, lo, hi) -> str:
    """A contact run ``lo..hi``: ``a[sel]`` and ``b[sel]`` are its polygons (or their indices into ``src_a`` and
    ``src_b`` when those are given)."""
    # overlap area at up to 16 spread instants of the run, each distinct pair once
    sel = np.unique(np.linspace(lo, hi, min(hi - lo + 1, 16)).round().astype(int))
    ga = a[sel] if src_a is None else src_a[a[sel]]
    gb = b[sel] if src_b is None else src_b[b[sel]]
    ids = np.array([(id(x), id(y)) for x, y in zip(ga, gb)])
    keep = np.unique(ids, axis=0, return_index=True)[1]
    area = float(np.max(shapely.area(shapely.intersection(ga[keep], gb[keep]))))
    if area > 1e-12:
        return f"overlaps (sampled overlap area up to {area:.4g} m²)"
    return "touches"


def _largest_words(val, what, lo, hi) -> str:
    """A valued run ``lo..hi``: ``what`` with the largest of its values."""
    return what.format(float(np.max(val[lo : hi + 1])))


def _blamed(plans, i: int, j: int) -> tuple[int, int]:
    """``(culprit, victim)`` of robots ``i`` and ``j > i`` that touch: the later-planned robot (it had to avoid
    the earlier one), unless only the earlier one was solved (an unsolved robot just sits at its start)."""
    return (j, i) if plans[j].solved or not plans[i].solved else (i, j)
