"""The validator's report: violations, notes, and their text for the terminal."""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Violation", "Note", "ValidationReport", "format_report"]


@dataclass(frozen=True)
class Violation:
    """A broken rule: contact, leaving the floor, a speed limit, a wrong pose.

    Parameters
    ----------
    time : float
        First instant (s) of the reported interval.
    robot : str
        The robot at fault (for robot pairs: the one planned later, unless
        only the earlier one was solved); ``"plan"`` for the plan's summary.
    other : str or None
        The other entity involved (obstacle or robot name), if any.
    kind : str
        One of ``floor``, ``static``, ``dynamic``, ``robot``, ``speed``,
        ``start``, ``goal``, ``release``, ``horizon``, ``stop``,
        ``footprint``, ``summary``, ``heading`` (a differential robot not
        moving along its heading), ``acceleration``.
    detail : str
        Human-readable description.
    """

    time: float
    robot: str
    other: str | None
    kind: str
    detail: str


@dataclass(frozen=True)
class Note:
    """Something worth knowing that is not a violation.

    Same fields as :class:`Violation`; ``kind`` is ``dilation`` (entering the
    dilation margin of a static obstacle), ``margin`` (coming within the
    ``margin`` clearance of a moving obstacle or robot) or ``scenario``.
    """

    time: float
    robot: str
    other: str | None
    kind: str
    detail: str


@dataclass
class ValidationReport:
    """Outcome of :func:`validate_plan`.

    Parameters
    ----------
    violations : list of Violation
        Broken rules, sorted by time.
    notes : list of Note
        Observations that do not fail the plan, sorted by time.
    checked_times : int
        Number of distinct sampled instants (every ``dt`` up to the last
        instant anything moves, and every event); each body or pair of bodies
        is tested at those of them in the windows where it can meet something.
    """

    violations: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    checked_times: int = 0

    @property
    def ok(self) -> bool:
        """True when there is no violation (notes do not count)."""
        return not self.violations


def format_report(report: ValidationReport, infos: int = 0) -> str:
    """Render a report for the terminal.

    Parameters
    ----------
    report : ValidationReport
        From :func:`validate_plan`.
    infos : int, optional
        How many ``info:`` lines the caller printed before it (robots not planned, a plan made for another
        scenario); counted in the summary when there are any.

    Returns
    -------
    str
        One line per violation (``t=3.200 amr1 x cart: dynamic: ...``), then
        one per note (prefixed ``note:``), then a summary line starting with
        ``OK`` or ``FAIL`` (``OK: no violations, 0 notes, 1 info line, 2001 instants checked``). No trailing
        newline.
    """
    lines = [_line(v) for v in report.violations]
    lines += ["note: " + _line(n) for n in report.notes]
    nv, nn = len(report.violations), len(report.notes)
    said = f", {infos} info line{'s' if infos != 1 else ''}" if infos else ""
    counts = f"{nn} note{'s' if nn != 1 else ''}{said}, {report.checked_times} instants checked"
    if report.ok:
        lines.append(f"OK: no violations, {counts}")
    else:
        lines.append(f"FAIL: {nv} violation{'s' if nv != 1 else ''}, {counts}")
    return "\n".join(lines)


def _line(item) -> str:
    """``t=3.200 amr1 x cart: dynamic: ...`` for a violation or a note."""
    who = item.robot if item.other is None else f"{item.robot} x {item.other}"
    return f"t={item.time:.3f} {who}: {item.kind}: {item.detail}"
