"""The least-recently-used cache behind the planner's kept graphs, imprints, worlds and shapes."""

from swarmplan_cli.util import Kept


def test_limit_drops_the_least_recently_used():
    kept = Kept(limit=2)
    kept.put("a", 1)
    kept.put("b", 2)
    assert kept.get("a") == 1  # a is now the most recently used
    kept.put("c", 3)
    assert kept.get("b") is None and kept.get("a") == 1 and kept.get("c") == 3 and len(kept) == 2


def test_budget_counts_bytes_and_keeps_the_newest():
    kept = Kept(budget=10)
    kept.put("a", "x", 4)
    kept.put("b", "y", 4)
    kept.put("c", "z", 4)  # 12 bytes: a goes
    assert kept.get("a") is None and kept.get("b") == "y" and kept.get("c") == "z"
    kept.put("big", "w", 50)  # over the budget alone: it stays, the others go
    assert len(kept) == 1 and kept.get("big") == "w"
    kept.put("big", "v", 2)  # put again: its old size no longer counts
    kept.put("d", "u", 8)
    assert kept.get("big") == "v" and kept.get("d") == "u"


def test_nothing_kept_but_the_last_with_no_room():
    kept = Kept(budget=0)
    kept.put("a", 1, 5)
    kept.put("b", 2, 5)
    assert kept.get("a") is None and kept.get("b") == 2 and kept.get("x", "none") == "none"
