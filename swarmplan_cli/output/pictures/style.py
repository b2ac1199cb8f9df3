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
    "NAMES_UP_TO",
    "label_color",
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


#: Up to this many robots, each is labelled with its name beside its body; beyond, with its number
#: (1-based, in scenario order), and the legend pairs each number with the name.
NAMES_UP_TO = 12


def _fleet_palette() -> list:
    """54 distinct colours for fleets over 20: ``tab20``, ``tab20b``, ``tab20c`` without their greys."""
    out = []
    for name, skip in (("tab20", {14, 15}), ("tab20b", set()), ("tab20c", {16, 17, 18, 19})):
        cmap = matplotlib.colormaps[name]
        out += [tuple(float(c) for c in cmap(i)[:3]) for i in range(20) if i not in skip]
    return out


def robot_colors(n: int) -> list[tuple[tuple[float, float, float], str]]:
    """Distinct colour and centre marker of each of ``n`` robots.

    Parameters
    ----------
    n : int
        Number of robots.

    Returns
    -------
    list of (tuple, str)
        ``(rgb, marker)`` per robot: ``tab10`` colours up to 10 robots, ``tab20`` up
        to 20, beyond that the 54 colours of ``tab20``, ``tab20b`` and ``tab20c``
        without their greys (repeating only past 54). The marker changes with
        every round of 20, so no two robots look the same; pictures also label
        every robot (:data:`NAMES_UP_TO`).
    """
    if n <= 20:
        cmap = matplotlib.colormaps["tab10" if n <= 10 else "tab20"]
        colours = [tuple(float(c) for c in cmap(i)[:3]) for i in range(10 if n <= 10 else 20)]
    else:
        colours = _fleet_palette()
    return [(colours[i % len(colours)], MARKERS[(i // 20) % len(MARKERS)]) for i in range(n)]


def label_color(rgb) -> tuple[float, float, float]:
    """The colour of a robot's label: its colour darkened, readable over white and over its fill."""
    return tuple(0.55 * float(c) for c in rgb)
