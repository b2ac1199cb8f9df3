"""Reports of a regression run: the JUnit XML file, and the table printed as the scenarios finish."""

from __future__ import annotations

import re
import textwrap
import xml.etree.ElementTree as ET
from typing import Callable

from .results import ScenarioResult, _display, _num, _validator_cell, _yes

__all__ = ["junit_xml"]

#: Width of the "expected vs actual" column; longer summaries go on over the lines below the row.
SUMMARY_WIDTH = 56
#: Unplanned robots whose reasons the table quotes under a failing row (JUnit quotes them all).
QUOTED_UNPLANNED = 3

_JUNIT_CLASS = "swarmplan.check"
# Characters XML 1.0 cannot carry.
_NOT_XML = re.compile("[^\x09\x0a\x0d\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def _xml_text(text: str) -> str:
    return _NOT_XML.sub("\ufffd", _display(text))


def junit_xml(results: list[ScenarioResult], *, suite: str = _JUNIT_CLASS) -> bytes:
    """A JUnit XML report: one test case per scenario.

    Parameters
    ----------
    results : list of ScenarioResult
        In report order.
    suite : str, optional
        Test suite name (also each test case's ``classname``).

    Returns
    -------
    bytes
        UTF-8 XML: ``<testsuites>`` holding one ``<testsuite>`` whose
        ``<testcase classname=... name="<relative path>" time=...>`` carry a
        ``<failure message=... type=...>`` (details in its text) when the
        scenario failed.
    """
    failed = sum(not r.passed for r in results)
    total = sum(r.seconds for r in results)
    counts = {"tests": str(len(results)), "failures": str(failed), "errors": "0", "time": f"{total:.3f}"}
    root = ET.Element("testsuites", {"name": suite, **counts})
    ts = ET.SubElement(root, "testsuite", {"name": suite, **counts, "skipped": "0"})
    for r in results:
        case = ET.SubElement(ts, "testcase",
                             {"classname": suite, "name": _xml_text(r.file), "time": f"{r.seconds:.3f}"})
        if not r.passed:
            failure = ET.SubElement(case, "failure", {"message": _xml_text(r.failures[0]), "type": r.kind})
            details = [f"solved: {_yes(r.solved)}", f"makespan: {_num(r.makespan)}",
                       f"expected vs actual: {r.summary}", f"validator: {_validator_cell(r)}"]
            failure.text = _xml_text("\n".join(r.failures + [""] + details + _not_planned(r)))
        if r.warnings:
            ET.SubElement(case, "system-err").text = _xml_text("\n".join(f"warning: {w}" for w in r.warnings))
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def _not_planned(r: ScenarioResult, most: int | None = None) -> list[str]:
    """``not planned: <robot>: <reason>`` for a failing result's unplanned robots (the first ``most``, then a
    count of the rest); nothing for a result that passes."""
    if r.passed or not r.unplanned:
        return []
    items = list(r.unplanned.items())
    shown = items if most is None else items[:most]
    lines = [f"not planned: {name}: {reason}" for name, reason in shown]
    if len(items) > len(shown):
        lines.append(f"not planned: {len(items) - len(shown)} more robots (plan the file with `swarmplan run`)")
    return lines


def _wrap(text: str, width: int) -> list[str]:
    """``text`` in lines of at most ``width`` characters, broken after the commas of its list where it can.

    Nothing is dropped: only spaces after commas, and those where a long item is broken, are left out (a word
    longer than ``width`` is split).
    """
    if len(text) <= width:
        return [text]
    items = text.split(", ")
    pieces = [item + ("," if k < len(items) - 1 else "") for k, item in enumerate(items)]
    lines: list[str] = []
    for piece in pieces:
        if lines and len(lines[-1]) + 1 + len(piece) <= width:
            lines[-1] += " " + piece
        elif len(piece) <= width:
            lines.append(piece)
        else:  # one item longer than the column: broken at its spaces
            lines.extend(textwrap.wrap(piece, width, break_on_hyphens=False))
    return lines


class _Table:
    def __init__(self, names: list[str], echo: Callable[[str], None]):
        self.width = max([4] + [len(n) for n in names])
        self.echo = echo

    def _row(self, file, solved, makespan, summary, validator, seconds) -> str:
        first, *more = _wrap(summary, SUMMARY_WIDTH)
        lines = [f"{file:<{self.width}}  {solved:<6}  {makespan:>8}  {first:<{SUMMARY_WIDTH}}  "
                 f"{validator:<9}  {seconds:>7}".rstrip()]
        indent = " " * (self.width + 2 + 6 + 2 + 8 + 2)
        return "\n".join(lines + [(indent + line).rstrip() for line in more])

    def header(self) -> None:
        self.echo(self._row("file", "solved", "makespan", "expected vs actual", "validator", "seconds"))

    def result(self, r: ScenarioResult) -> None:
        self.echo(self._row(_display(r.file), _yes(r.solved), _num(r.makespan), r.summary, _validator_cell(r),
                            f"{r.seconds:.2f}"))
        for failure in r.failures:
            self.echo(f"    FAIL {failure}")
        for line in _not_planned(r, QUOTED_UNPLANNED):
            self.echo(f"    {line}")
        for w in r.warnings:
            self.echo(f"    warning: {w}")
