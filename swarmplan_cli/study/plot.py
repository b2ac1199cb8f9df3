"""``capacity.png``: success rate (with its Wilson interval) and mean delay against fleet size, capacity marked.

Drawn headless (a Figure on the Agg canvas, never pyplot) and written atomically.
"""

from __future__ import annotations

import io
from pathlib import Path

from ..util import write_bytes_atomic

__all__ = ["plot_study"]


def plot_study(doc: dict, path, dpi: int = 100) -> Path:
    """Draw a study document (``capacity.json``) into ``path``.

    Returns
    -------
    Path
        The picture written.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = doc["sizes"]
    sizes = [r["size"] for r in rows]
    rate = [r["success_rate"] for r in rows]
    low = [r["success_rate"] - r["wilson_low"] for r in rows]
    high = [r["wilson_high"] - r["success_rate"] for r in rows]
    answer, settings = doc["summary"], doc["settings"]

    fig = Figure(figsize=(7.0, 6.0), layout="constrained")
    FigureCanvasAgg(fig)
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.errorbar(sizes, rate, yerr=[low, high], marker="o", capsize=4, color="#1f5fa8", label="success rate (95 % Wilson)")
    top.axhline(answer["success_threshold"], color="#888888", linestyle="--", linewidth=1,
                label=f"threshold {answer['success_threshold']:g}")
    top.set_ylim(-0.03, 1.05)
    top.set_ylabel("success rate")
    top.set_title(f"{doc['scenario']['name']}: {settings['trials']} trials per size, seed {settings['seed']}")
    delays = [(r["size"], r["delay_mean"]) for r in rows if r["delay_mean"] is not None]
    if delays:
        bottom.plot(*zip(*delays), marker="s", color="#b5541c", label="mean delay per robot")
    if answer.get("delay_threshold") is not None:
        bottom.axhline(answer["delay_threshold"], color="#888888", linestyle="--", linewidth=1,
                       label=f"--delay {answer['delay_threshold']:g} s")
    bottom.set_ylabel("mean delay per robot (s)")
    bottom.set_xlabel("fleet size")
    if answer["capacity"] is not None:
        for ax in (top, bottom):
            ax.axvline(answer["capacity"], color="#2a8a2a", linewidth=1.5)
        at_least = "≥ " if answer.get("capacity_is_lower_bound") else ""  # every size tried passed
        right = answer["capacity"] >= max(sizes)  # the label goes left of the line there, inside the axes
        top.annotate(f"capacity {at_least}{answer['capacity']}", (answer["capacity"], 0.05),
                     xytext=(-5 if right else 5, 0), textcoords="offset points", color="#2a8a2a",
                     ha="right" if right else "left")
    from matplotlib.ticker import MaxNLocator

    bottom.xaxis.set_major_locator(MaxNLocator(integer=True))  # fleet sizes are whole robots
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize=8)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return write_bytes_atomic(path, buf.getvalue())
