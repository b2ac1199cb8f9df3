"""A study's numbers: per fleet size the success rate and its Wilson interval, makespans, delays, plan times;
and the answer, the capacity.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["capacity_answer", "size_summary", "wilson_interval"]

#: z of a two-sided 95 % interval.
Z95 = 1.959963984540054


def wilson_interval(successes: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a success rate.

    Parameters
    ----------
    successes, trials : int
        Counts; ``0 <= successes <= trials``.
    z : float, optional
        Normal quantile (default the 95 % one).

    Returns
    -------
    tuple of float
        ``(low, high)`` within [0, 1]; ``(0, 1)`` for no trials.
    """
    if trials <= 0:
        return 0.0, 1.0
    p = successes / trials
    z2 = z * z
    denom = 1.0 + z2 / trials
    centre = (p + z2 / (2 * trials)) / denom
    half = z * math.sqrt(p * (1.0 - p) / trials + z2 / (4.0 * trials * trials)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def _mean(values) -> float | None:
    values = [v for v in values if v is not None]
    return float(np.mean(values)) if values else None


def size_summary(size: int, trials: list[dict]) -> dict:
    """The numbers of one fleet size from its trials (:func:`~.trial.run_trial` results).

    Makespans and delays are over the trials that succeeded; the plan time over all of them.
    """
    ok = [t for t in trials if t["success"]]
    low, high = wilson_interval(len(ok), len(trials))
    spans = [t["makespan"] for t in ok if t["makespan"] is not None]
    return {
        "size": size,
        "trials": len(trials),
        "successes": len(ok),
        "errors": sum(bool(t["error"]) for t in trials),
        "success_rate": len(ok) / len(trials) if trials else None,
        "wilson_low": low,
        "wilson_high": high,
        "makespan_mean": _mean(spans),
        "makespan_p95": float(np.percentile(spans, 95)) if spans else None,
        "delay_mean": _mean(t["mean_delay"] for t in ok),
        "plan_s_mean": _mean(t["plan_s"] for t in trials),
    }


def capacity_answer(sizes: list[dict], success: float, delay: float | None) -> dict:
    """The capacity: the largest size whose success rate is at least ``success``; and, with ``delay``, the
    first size whose mean delay exceeds it (None when none does).

    ``capacity_is_lower_bound`` is true when the capacity is the largest size tried: the floor may hold more."""
    passing = [s["size"] for s in sizes if s["trials"] and s["success_rate"] >= success]
    over = None
    if delay is not None:
        over = next((s["size"] for s in sizes if s["delay_mean"] is not None and s["delay_mean"] > delay), None)
    tried = [s["size"] for s in sizes if s["trials"]]
    capacity = max(passing) if passing else None
    return {"capacity": capacity, "capacity_is_lower_bound": capacity is not None and capacity == max(tried),
            "success_threshold": success,
            "delay_threshold": delay, "delay_exceeded_at": over}
