"""The result of checking one scenario file, and how its values are shown in the table and the JUnit report."""

from __future__ import annotations

import dataclasses
import os
import re

__all__ = ["ScenarioResult"]


@dataclasses.dataclass
class ScenarioResult:
    """What checking one scenario file found.

    Only plain values, so that it crosses process boundaries.

    Parameters
    ----------
    file : str
        Path relative to the checked folder, ``/``-separated (the row name).
    path : str
        The path as opened.
    name : str or None
        The scenario ``name``; None when it could not be loaded.
    loaded : bool
        True when the file is a valid scenario.
    solved : bool or None
        The plan's top-level ``solved``; None without a plan.
    makespan : float or None
        Latest arrival when solved, else None.
    arrival : dict
        Arrival time per robot (None for unsolved robots), in file order.
    validator_ok : bool or None
        Validator verdict; None when there was no plan to validate.
    failures : list of str
        One line per failed check; empty when the scenario passes.
    kind : str
        ``"ok"``, ``"expect"`` (an expectation is not met), ``"validator"``
        (violations), ``"scenario"`` (unreadable or invalid file) or
        ``"crash"`` (an unexpected exception while planning).
    seconds : float
        Wall time spent on the scenario.
    summary : str
        The table's "expected vs actual" cell.
    warnings : list of str
        Warnings raised while planning (such as a rebuilt roadmap cache file).
    has_expect : bool
        Whether the file has an ``expect`` block.
    tolerance : float or None
        The file's ``expect.tolerance`` when it has an ``expect`` block.
    expected : dict or None
        The file's ``expect`` as ``{"solved", "arrival", "tolerance"}``.
    sha256 : str or None
        Digest of the file bytes that were planned.
    document : dict or None
        The plan.json mapping, when it was asked for.
    unplanned : dict
        The reason of each robot the plan could not plan, by name, in file order.
    """

    file: str
    path: str
    name: str | None = None
    loaded: bool = False
    solved: bool | None = None
    makespan: float | None = None
    arrival: dict = dataclasses.field(default_factory=dict)
    validator_ok: bool | None = None
    failures: list = dataclasses.field(default_factory=list)
    kind: str = "ok"
    seconds: float = 0.0
    summary: str = ""
    warnings: list = dataclasses.field(default_factory=list)
    has_expect: bool = False
    tolerance: float | None = None
    expected: dict | None = None
    sha256: str | None = None
    document: dict | None = None
    unplanned: dict = dataclasses.field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """True when every check passed."""
        return not self.failures


def _one_line(text: str) -> str:
    return re.sub(r"\s*[\r\n]+\s*", " ", str(text)).strip()


def _yes(value: bool | None) -> str:
    return "-" if value is None else ("yes" if value else "no")


def _num(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def _display(name: str) -> str:
    """A file name safe to print (undecodable bytes shown as escapes)."""
    return os.fsencode(name).decode("utf-8", "backslashreplace") if name else name


def _validator_cell(r: ScenarioResult) -> str:
    return "-" if r.validator_ok is None else ("OK" if r.validator_ok else "FAIL")
