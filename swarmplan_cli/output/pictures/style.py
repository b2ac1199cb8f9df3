"""The look of every picture: colours of the scene, robot colours and markers."""

from __future__ import annotations

import matplotlib

__all__ = [
    "robot_colors",
    "STATIC_FACE",
    "DILATION_EDGE",
    "MOVING_FACE",
    "MOVING_EDGE",
    "FLOOR_EDGE",
    "ALERT",
    "ROBOT_ALPHA",
    "MARKERS",
]

STATIC_FACE = "#6e6e6e"
DILATION_EDGE = "#b8b8b8"
MOVING_FACE = "#ececec"
MOVING_EDGE = "#303030"
FLOOR_EDGE = "#202020"
#: Colour of whatever is in collision at a marked instant (``at``), and of that instant's title.
ALERT = "#e00000"
#: Opacity of a robot's fill (its outline is opaque).
ROBOT_ALPHA = 0.6
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "<", ">")


def robot_colors(n: int) -> list[tuple[tuple[float, float, float], str]]:
    """Distinct colour and centre marker of each of ``n`` robots.

    Parameters
    ----------
    n : int
        Number of robots.

    Returns
    -------
    list of (tuple, str)
        ``(rgb, marker)`` per robot: ``tab10`` colours up to 10 robots, else
        ``tab20``; beyond 20 the colours repeat and the marker changes with
        every round of 20, so no two robots look the same.
    """
    cmap = matplotlib.colormaps["tab10" if n <= 10 else "tab20"]
    size = 10 if n <= 10 else 20
    out = []
    for i in range(n):
        rgb = tuple(float(c) for c in cmap(i % size)[:3])
        out.append((rgb, MARKERS[(i // size) % len(MARKERS)]))
    return out
