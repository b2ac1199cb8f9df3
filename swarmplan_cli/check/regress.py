"""`swarmplan check`: plan every scenario of a folder and compare with its ``expect`` block.

Each ``*.yaml`` file under the folder (recursively, in sorted order) is
loaded, planned, run through the dense-time validator and compared with its
``expect`` block (``spec/scenario-format.md``):

- ``expect.solved``, when given, must equal the plan's ``solved`` exactly;
- each ``expect.arrival[robot]`` must be within ``expect.tolerance``
  (relative to the expected value) of the robot's arrival time;
- the plan must pass :func:`~swarmplan_cli.validate.validate_plan`: any
  violation fails the scenario whatever ``expect`` says.

A scenario without an ``expect`` block passes when its plan validates. A
file that cannot be read or is not a valid scenario is that file's failure,
with its one-line message; the other files still run.

Scenarios run in worker processes (:class:`concurrent.futures.ProcessPoolExecutor`)
and the table is printed in path order whatever finishes first. With
``update`` the ``expect`` blocks are rewritten from the results, textually:
every other byte of each file, comments included, is kept.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import difflib
import hashlib
import math
import os
import re
import signal
import time
import warnings
import xml.etree.ElementTree as ET
from decimal import Decimal
from pathlib import Path
from typing import Callable

import yaml

from ..output import plan_document, write_json
from ..util import discard_in_flight, write_bytes_atomic
from ..fleet import plan_scenario
from ..roadmap import RoadmapCache
from ..scenario import ScenarioError, load_scenario, parse_scenario
from .validate import validate_plan

__all__ = [
    "DEFAULT_TOLERANCE",
    "ScenarioResult",
    "check_folder",
    "check_scenario",
    "expect_block",
    "find_scenarios",
    "junit_xml",
    "rewrite_expect",
]

#: Tolerance written by ``--update`` when a file has none.
DEFAULT_TOLERANCE = 0.05
#: Absolute slack (s) on arrival comparisons: half the unit of the two
#: decimals ``--update`` writes, so a freshly written value always matches.
ARRIVAL_SLACK = 0.005
#: Violations quoted per failing scenario (the rest are counted).
MAX_QUOTED = 3
#: Width of the "expected vs actual" column; longer summaries are cut (details follow the row).
SUMMARY_WIDTH = 56

_JUNIT_CLASS = "swarmplan.check"
# YAML line breaks as PyYAML counts them (marks' line numbers follow these).
_LINE = re.compile(r"[^\r\n\x85\u2028\u2029]*(?:\r\n|[\r\n\x85\u2028\u2029]|$)")
# Characters XML 1.0 cannot carry.
_NOT_XML = re.compile("[^\x09\x0a\x0d\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")
# A top-level expect key at the start of a line.
_EXPECT_KEY = re.compile(r"""\ufeff?(?:expect|"expect"|'expect')[ \t]*:""")
# Plain names YAML would not read back as text.
_YAML_WORDS = {"y", "n", "yes", "no", "on", "off", "true", "false", "null"}


# --------------------------------------------------------------------------
# One scenario (runs in a worker process)
# --------------------------------------------------------------------------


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


def _arrival_ok(actual: float | None, expected: float, tolerance: float) -> bool:
    if actual is None or not math.isfinite(actual):
        return False
    return abs(actual - expected) <= tolerance * abs(expected) + ARRIVAL_SLACK


def _compare(result: ScenarioResult, expect) -> None:
    """Fill ``failures`` and ``summary`` from the expectations."""
    parts = []
    if expect is None:
        parts.append("no expect")
    else:
        if expect.solved is not None:
            parts.append(f"solved {_yes(expect.solved)} vs {_yes(result.solved)}")
            if expect.solved != result.solved:
                result.failures.append(
                    f"solved: expected {_yes(expect.solved)}, got {_yes(result.solved)}"
                )
        arrivals = list(expect.arrival.items())
        good = 0
        for robot, wanted in arrivals:
            got = result.arrival.get(robot)
            if _arrival_ok(got, wanted, expect.tolerance):
                good += 1
            else:
                shown = "not solved" if got is None else f"{got:.2f}"
                off = ""
                if got is not None and wanted:
                    off = f", {100 * (got - wanted) / wanted:+.1f}%"
                result.failures.append(
                    f"arrival {robot}: expected {wanted:.2f} ±{100 * expect.tolerance:g}%, got {shown}{off}"
                )
        if len(arrivals) <= 2:
            parts += [f"{robot} {wanted:.2f} vs {_num(result.arrival.get(robot))}" for robot, wanted in arrivals]
        elif arrivals:
            parts.append(f"{good}/{len(arrivals)} arrivals ok")
        if not parts:
            parts.append("expect: nothing")
    if result.failures:
        result.kind = "expect"
    result.summary = ", ".join(parts)


def check_scenario(path, *, root=None, cache_dir="outputs/roadmaps", keep_document=False) -> ScenarioResult:
    """Load, plan, validate and compare one scenario file; never raises.

    Parameters
    ----------
    path : str or os.PathLike
        The scenario file.
    root : str or os.PathLike, optional
        Folder the row name is relative to (default: the file's folder).
    cache_dir : str or os.PathLike or None, optional
        Roadmap cache folder; None builds roadmaps in memory.
    keep_document : bool, optional
        Keep the plan.json mapping in :attr:`ScenarioResult.document`.

    Returns
    -------
    ScenarioResult
        A failing result, with a one-line message, for any problem: an
        invalid file, violations, unmet expectations or an exception raised
        while planning.
    """
    t0 = time.perf_counter()
    path = Path(path)
    try:
        rel = path.relative_to(root).as_posix() if root is not None else path.name
    except ValueError:
        rel = path.as_posix()
    result = ScenarioResult(file=rel, path=str(path))
    try:
        _check_into(result, path, cache_dir, keep_document)
    except Exception as exc:  # one scenario must never end the run
        message = _one_line(exc) or "no message"
        result.failures.append(f"{type(exc).__name__} while checking: {message}")
        result.kind = "crash"
        result.summary = result.summary or "error"
    result.seconds = time.perf_counter() - t0
    return result


def _check_into(result: ScenarioResult, path: Path, cache_dir, keep_document: bool) -> None:
    try:
        sc = load_scenario(path)
    except ScenarioError as exc:
        result.failures.append(str(exc))
        result.kind = "scenario"
        result.summary = "error"
        return
    result.loaded = True
    result.name = sc.name
    if sc.expect is not None:
        result.has_expect = True
        result.tolerance = sc.expect.tolerance
        result.expected = {
            "solved": sc.expect.solved, "arrival": dict(sc.expect.arrival), "tolerance": sc.expect.tolerance,
        }

    cache = RoadmapCache(cache_dir) if cache_dir is not None else None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fleet = plan_scenario(sc, cache)
    result.warnings = [_one_line(w.message) for w in caught]
    doc = plan_document(sc, path, fleet)
    result.sha256 = doc["scenario"]["sha256"]
    by_name = {r.name: r for r in fleet.robots}
    result.solved = bool(doc["solved"])
    result.makespan = doc["makespan"]
    result.arrival = {
        r.name: (float(by_name[r.name].arrival) if r.name in by_name and by_name[r.name].solved else None)
        for r in sc.robots
    }
    if keep_document:
        result.document = doc

    report = validate_plan(sc, doc)
    result.validator_ok = bool(report.ok)
    _compare(result, sc.expect)
    if not report.ok:
        n = len(report.violations)
        quoted = []
        for v in report.violations[:MAX_QUOTED]:
            who = v.robot if v.other is None else f"{v.robot} x {v.other}"
            quoted.append(f"t={v.time:.3f} {who}: {v.kind}: {_one_line(v.detail)}")
        more = f"; and {n - MAX_QUOTED} more" if n > MAX_QUOTED else ""
        result.failures.append(f"validator: {n} violation{'s' if n != 1 else ''}: " + "; ".join(quoted) + more)
        result.kind = "validator"


_stopping = False


def _stop_worker(signum, frame):
    # Exit at once, without an exception the pool's worker loop could catch and carry on from;
    # writes in progress leave no temporary file behind.
    global _stopping
    _stopping = True
    discard_in_flight()
    os._exit(128 + signum)


def _init_worker() -> None:
    """Worker set-up: Ctrl-C is the parent's to handle; SIGTERM ends the worker at once and cleanly.

    The temporary files of atomic writes in progress (roadmap cache files) are
    removed before the worker exits.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _stop_worker)


def _worker(path: str, root: str, cache_dir, keep_document: bool) -> ScenarioResult:
    """Process-pool entry point (top level so that it pickles)."""
    if _stopping:
        raise SystemExit(128 + signal.SIGTERM)
    return check_scenario(path, root=root, cache_dir=cache_dir, keep_document=keep_document)


# --------------------------------------------------------------------------
# Finding the files
# --------------------------------------------------------------------------


MAP_FILE_BYTES = 64 * 1024  # a ROS map YAML is a few lines; larger files are not read to find out


def _is_map_file(path: Path) -> bool:
    """Whether a YAML file is a ROS map_server map (``image``, ``resolution``, no ``robots``), not a scenario."""
    try:
        if path.stat().st_size > MAP_FILE_BYTES:
            return False
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return False  # a scenario that cannot be read is reported as such
    return isinstance(data, dict) and "image" in data and "resolution" in data and "robots" not in data


def find_scenarios(folder) -> tuple[list[Path], list[tuple[str, str]]]:
    """Every ``*.yaml`` under a folder, recursively, in sorted path order.

    Directories are walked without following symbolic links. Names starting
    with a dot (hidden files and folders, and the temporary files of atomic
    writes) are skipped, and so are ROS map_server map files (a mapping with
    ``image`` and ``resolution`` and no ``robots``), which scenarios use as
    occupancy maps.

    Parameters
    ----------
    folder : str or os.PathLike
        The folder to search.

    Returns
    -------
    files : list of Path
        Scenario files (anything not a directory whose name ends in
        ``.yaml``, but map files), sorted by their path relative to ``folder``.
    problems : list of (str, str)
        Sub-folders that could not be listed: relative path and message.

    Raises
    ------
    OSError
        When ``folder`` itself cannot be listed.
    """
    root = Path(folder)
    files, problems = [], []
    top_error: list[OSError] = []

    def failed(exc: OSError) -> None:
        where = Path(exc.filename) if exc.filename else root
        if where == root:
            top_error.append(exc)
        else:
            rel = where.relative_to(root).as_posix() + "/"
            problems.append((rel, f"{rel}: cannot read the folder ({exc.strerror or exc})"))

    for base, dirs, names in os.walk(root, onerror=failed):
        dirs[:] = [d for d in dirs if not d.startswith(".")]
        for name in names:
            if name.endswith(".yaml") and not name.startswith(".") and not _is_map_file(Path(base) / name):
                files.append(Path(base) / name)
    if top_error:
        raise top_error[0]
    files.sort(key=lambda p: p.relative_to(root).parts)
    problems.sort()
    return files, problems


# --------------------------------------------------------------------------
# Rewriting the expect block
# --------------------------------------------------------------------------


def _yaml_float(value: float) -> str:
    """A float as YAML 1.1 reads it back exactly (always with a dot, never an exponent)."""
    text = repr(float(value))
    if "e" in text or "E" in text:
        text = format(Decimal(text), "f")
    if "." not in text:
        text += ".0"
    return text


def _yaml_key(name: str) -> str:
    if re.fullmatch(r"[a-z][a-z0-9_-]*", name) and name not in _YAML_WORDS:
        return name
    return '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'


def expect_block(solved: bool, arrival: dict, tolerance: float, *, indent: str = "  ", newline: str = "\n",
                 comments: dict | None = None) -> str:
    """The text of a top-level ``expect`` block.

    Parameters
    ----------
    solved : bool
        Value of ``expect.solved``.
    arrival : dict
        Arrival time (s) per robot name; written as given (round first).
    tolerance : float
        Value of ``expect.tolerance``.
    indent : str, optional
        Indentation of the keys under ``expect``.
    newline : str, optional
        Line ending.
    comments : dict, optional
        Trailing comments (with their leading spaces) to keep, by key:
        ``"expect"``, ``"solved"``, ``"arrival"``, ``"tolerance"``.

    Returns
    -------
    str
        The block, every line ended by ``newline``.
    """
    notes = comments or {}
    entries = [f"{_yaml_key(k)}: {_yaml_float(v)}" for k, v in arrival.items()]
    flow = "{" + ", ".join(entries) + "}"
    lines = [
        f"expect:{notes.get('expect', '')}",
        f"{indent}solved: {'true' if solved else 'false'}{notes.get('solved', '')}",
    ]
    if len(flow) + len(indent) + 9 <= 100:
        lines.append(f"{indent}arrival: {flow}{notes.get('arrival', '')}")
    else:
        lines.append(f"{indent}arrival:{notes.get('arrival', '')}")
        lines += [f"{indent}{indent}{entry}" for entry in entries]
    lines.append(f"{indent}tolerance: {_yaml_float(tolerance)}{notes.get('tolerance', '')}")
    return "".join(line + newline for line in lines)


def _lines(text: str) -> list[str]:
    """Lines with their endings, split where YAML breaks lines; they join back to ``text``."""
    out = [m.group() for m in _LINE.finditer(text)]
    if out and out[-1] == "":
        out.pop()
    return out


def _comment(line: str) -> str:
    """A trailing ``  # ...`` comment of a one-line entry without quotes, or ''."""
    body = line.rstrip("\r\n\x85\u2028\u2029")
    if "'" in body or '"' in body:
        return ""
    m = re.search(r"[ \t]+#.*$", body)
    return m.group() if m else ""


def _last_line(node) -> int:
    """0-based line of the last character of a node's content (comments excluded)."""
    if isinstance(node, yaml.ScalarNode) or getattr(node, "flow_style", False):
        mark = node.end_mark
        return mark.line if mark.column > 0 or mark.line == node.start_mark.line else mark.line - 1
    children = node.value if isinstance(node, yaml.SequenceNode) else [n for pair in node.value for n in pair]
    return max([node.start_mark.line] + [_last_line(c) for c in children])


def _top_level_keys(text: str) -> list[tuple[str, int, int]]:
    """Top-level keys of a block mapping document: name, key line and last line of the value (0-based)."""
    node = yaml.compose(text.lstrip("\ufeff"), Loader=yaml.SafeLoader)
    if not isinstance(node, yaml.MappingNode) or node.flow_style:
        raise ValueError("the top level is not a block mapping")
    return [(k.value, k.start_mark.line, _last_line(v)) for k, v in node.value if isinstance(k, yaml.ScalarNode)]


def rewrite_expect(text: str, solved: bool, arrival: dict, tolerance: float) -> str:
    """Replace (or add) the top-level ``expect`` block of a scenario's text.

    The block is the ``expect:`` key line and the lines after it that are
    indented or blank, up to the next line that starts in the first column
    (the next top-level key, or a comment there) or the end of the file;
    blank lines at its end stay where they are. Every byte outside it is
    kept. Trailing comments of the ``expect:`` line and of one-line
    ``solved``, ``arrival`` and ``tolerance`` entries are carried over, as
    are the block's indentation and the file's line endings. Without a
    block, one is appended at the end of the file.

    Parameters
    ----------
    text : str
        The scenario file's text (a block mapping at the top level).
    solved : bool
        New ``expect.solved``.
    arrival : dict
        New ``expect.arrival`` (robot name to seconds), written as given.
    tolerance : float
        New ``expect.tolerance``.

    Returns
    -------
    str
        The new text.

    Raises
    ------
    ValueError
        When the top level is not a block mapping, or its ``expect`` key
        does not start a line.
    """
    lines = _lines(text)
    first_end = re.search(r"\r\n|[\r\n\x85\u2028\u2029]", text)
    newline = first_end.group() if first_end and first_end.group() in ("\n", "\r\n", "\r") else "\n"
    keys = _top_level_keys(text)
    where = [(line, last) for key, line, last in keys if key == "expect"]
    if not where:
        tail = "" if not text or text.endswith(("\n", "\r")) else newline
        return text + tail + expect_block(solved, arrival, tolerance, newline=newline)
    start, last = where[0]
    if start >= len(lines) or not _EXPECT_KEY.match(lines[start]):
        raise ValueError(f"line {start + 1}: the expect key does not start the line")
    end = max(start, last) + 1
    while end < len(lines) and (lines[end][:1] in (" ", "\t") or not lines[end].strip()):
        end += 1
    while end > max(start, last) + 1 and not lines[end - 1].strip():
        end -= 1
    later = [line for _key, line, _last in keys if line > start]
    if later and min(later) < end:
        raise ValueError(f"line {start + 1}: cannot tell where the expect block ends")
    old = lines[start:end]
    notes = {}
    head = _EXPECT_KEY.match(old[0])
    if re.fullmatch(r"[ \t]*(#.*)?", old[0][head.end():].rstrip("\r\n\x85\u2028\u2029")):
        notes["expect"] = _comment(old[0])
    indents = [m.group(1) for m in (re.match(r"([ \t]+)\S", line) for line in old[1:]) if m]
    indent = indents[0] if indents else "  "
    for line in old[1:]:
        m = re.match(r"([ \t]+)(solved|arrival|tolerance)[ \t]*:", line)
        if m and m.group(1) == indent and _comment(line):
            notes[m.group(2)] = _comment(line)
    prefix = "\ufeff" if old[0].startswith("\ufeff") else ""
    block = prefix + expect_block(solved, arrival, tolerance, indent=indent, newline=newline, comments=notes)
    if not old[-1].endswith(("\n", "\r", "\x85", "\u2028", "\u2029")):
        block = block[: -len(newline)]  # the file ended without a line break; so does the new one
    return "".join(lines[:start]) + block + "".join(lines[end:])


def _wanted_expect(result: ScenarioResult) -> dict:
    arrival = {name: round(t, 2) for name, t in result.arrival.items() if t is not None}
    tolerance = result.tolerance if result.tolerance is not None else DEFAULT_TOLERANCE
    return {"solved": bool(result.solved), "arrival": arrival, "tolerance": float(tolerance)}


def _update_file(result: ScenarioResult, echo: Callable[[str], None]) -> str:
    """Rewrite one file's expect block; returns ``"updated"``, ``"same"`` or ``"error"``."""
    path = Path(result.path)
    shown = _display(result.file)
    wanted = _wanted_expect(result)
    if result.expected == wanted:
        return "same"
    try:
        data = path.read_bytes()
    except OSError as exc:
        echo(f"update {shown}: cannot read the file ({exc.strerror or exc}); not updated")
        return "error"
    if hashlib.sha256(data).hexdigest() != result.sha256:
        echo(f"update {shown}: the file changed during the check; not updated")
        return "error"
    text = data.decode("utf-8")
    try:
        new_text = rewrite_expect(text, wanted["solved"], wanted["arrival"], wanted["tolerance"])
    except (ValueError, yaml.YAMLError) as exc:
        echo(f"update {shown}: {_one_line(exc)}; not updated")
        return "error"

    def round_trips(sc) -> bool:
        e = sc.expect
        return e is not None and {"solved": e.solved, "arrival": dict(e.arrival), "tolerance": e.tolerance} == wanted

    try:
        ok = round_trips(parse_scenario(new_text, str(path), base_dir=Path(path).parent))
    except ScenarioError as exc:
        echo(f"update {shown}: the rewritten file would not load ({exc}); not updated")
        return "error"
    if not ok:
        echo(f"update {shown}: the rewritten expect block does not read back; not updated")
        return "error"
    diff = difflib.unified_diff(
        text.splitlines(keepends=True), new_text.splitlines(keepends=True),
        fromfile=f"a/{shown}", tofile=f"b/{shown}",
    )
    for line in diff:
        echo(line.rstrip("\r\n"))
    new_data = new_text.encode("utf-8")
    write_bytes_atomic(path, new_data)
    try:
        ok = round_trips(load_scenario(path))
    except ScenarioError:
        ok = False
    if not ok:
        write_bytes_atomic(path, data)
        echo(f"update {shown}: the rewritten file did not read back; restored")
        return "error"
    return "updated"


# --------------------------------------------------------------------------
# Reports
# --------------------------------------------------------------------------


def _display(name: str) -> str:
    """A file name safe to print (undecodable bytes shown as escapes)."""
    return os.fsencode(name).decode("utf-8", "backslashreplace") if name else name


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
            failure.text = _xml_text("\n".join(r.failures + [""] + details))
        if r.warnings:
            ET.SubElement(case, "system-err").text = _xml_text("\n".join(f"warning: {w}" for w in r.warnings))
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def _validator_cell(r: ScenarioResult) -> str:
    return "-" if r.validator_ok is None else ("OK" if r.validator_ok else "FAIL")


class _Table:
    def __init__(self, names: list[str], echo: Callable[[str], None]):
        self.width = max([4] + [len(n) for n in names])
        self.echo = echo

    def _row(self, file, solved, makespan, summary, validator, seconds) -> str:
        if len(summary) > SUMMARY_WIDTH:
            summary = summary[: SUMMARY_WIDTH - 3] + "..."
        return (f"{file:<{self.width}}  {solved:<6}  {makespan:>8}  {summary:<{SUMMARY_WIDTH}}  "
                f"{validator:<9}  {seconds:>7}").rstrip()

    def header(self) -> None:
        self.echo(self._row("file", "solved", "makespan", "expected vs actual", "validator", "seconds"))

    def result(self, r: ScenarioResult) -> None:
        self.echo(self._row(_display(r.file), _yes(r.solved), _num(r.makespan), r.summary, _validator_cell(r),
                            f"{r.seconds:.2f}"))
        for failure in r.failures:
            self.echo(f"    FAIL {failure}")
        for w in r.warnings:
            self.echo(f"    warning: {w}")


# --------------------------------------------------------------------------
# The folder
# --------------------------------------------------------------------------


def _write_plan(r: ScenarioResult, out_dir: Path, written: dict) -> None:
    doc, r.document = r.document, None
    if doc is None or r.name is None:
        return
    target = out_dir / r.name / "plan.json"
    if r.name in written:
        r.warnings.append(f"scenario name {r.name!r} is also used by {written[r.name]}; {target} not written")
        return
    try:
        write_json(target, doc)
    except (OSError, ValueError) as exc:
        r.failures.append(f"cannot write {target}: {_one_line(getattr(exc, 'strerror', None) or exc)}")
        if r.kind == "ok":
            r.kind = "crash"
        return
    written[r.name] = _display(r.file)


def check_folder(folder, *, jobs=None, update=False, junit=None, cache_dir="outputs/roadmaps", out_dir=None,
                 echo=print) -> int:
    """Plan every scenario of a folder and compare with the ``expect`` blocks (``swarmplan check``).

    Parameters
    ----------
    folder : str or os.PathLike
        Folder searched recursively for ``*.yaml`` files (see
        :func:`find_scenarios`).
    jobs : int, optional
        Worker processes; default ``os.cpu_count()``. 1 runs every scenario
        in this process.
    update : bool, optional
        Rewrite the ``expect`` block of each loadable file whose plan
        validates from its results (``solved``, arrivals rounded to 2
        decimals, the file's tolerance or :data:`DEFAULT_TOLERANCE`), after
        printing a unified diff; the rest of the file is kept byte for byte.
        The table, final line and exit code still describe the check against
        the expectations as they were.
    junit : str or os.PathLike, optional
        Write a JUnit XML report there (atomically).
    cache_dir : str or os.PathLike or None, optional
        Roadmap cache folder; None builds roadmaps in memory.
    out_dir : str or os.PathLike, optional
        Write each plan to ``out_dir/<scenario name>/plan.json``.
    echo : callable, optional
        Prints one line (default :func:`print`).

    Returns
    -------
    int
        0 when every scenario passed, 1 when any failed, 2 when the folder
        is missing, is not a folder, cannot be listed or holds no
        ``*.yaml`` file, when some scenario file is unreadable or invalid
        (reported as that file's failure; the others still run), or the
        JUnit report cannot be written. The last
        line printed before returning 0 or 1 is ``N passed, M failed``.

    Raises
    ------
    ValueError
        When ``jobs`` is less than 1.
    """
    if jobs is not None and jobs < 1:
        raise ValueError(f"jobs must be at least 1 (got {jobs})")
    root = Path(folder)
    if not root.exists():
        echo(f"error: {_display(str(root))}: no such folder")
        return 2
    if not root.is_dir():
        echo(f"error: {_display(str(root))}: not a folder")
        return 2
    try:
        files, problems = find_scenarios(root)
    except OSError as exc:
        echo(f"error: {_display(str(root))}: cannot read the folder ({exc.strerror or exc})")
        return 2
    if not files:
        echo(f"error: {_display(str(root))}: no *.yaml scenario files found")
        return 2

    keep = out_dir is not None
    out_path = Path(out_dir) if keep else None
    rels = [p.relative_to(root).as_posix() for p in files]
    failed_dirs = [ScenarioResult(file=rel, path=str(root / rel), failures=[msg], kind="scenario", summary="error")
                   for rel, msg in problems]
    table = _Table([_display(n) for n in rels + [r.file for r in failed_dirs]], echo)
    table.header()
    results: list[ScenarioResult] = []
    written: dict[str, str] = {}

    def finish(r: ScenarioResult) -> None:
        if keep:
            _write_plan(r, out_path, written)
        results.append(r)
        table.result(r)

    workers = min(jobs or os.cpu_count() or 1, len(files))
    if workers <= 1:
        for path in files:
            finish(check_scenario(path, root=root, cache_dir=cache_dir, keep_document=keep))
    else:
        pool = concurrent.futures.ProcessPoolExecutor(max_workers=workers, initializer=_init_worker)
        try:
            futures = [pool.submit(_worker, str(p), str(root), cache_dir, keep) for p in files]
            for path, rel, future in zip(files, rels, futures):
                try:
                    r = future.result()
                except Exception as exc:  # a worker that died (killed, out of memory)
                    message = f"{type(exc).__name__}: {_one_line(exc) or 'the worker process died'}"
                    r = ScenarioResult(file=rel, path=str(path), kind="crash", summary="error", failures=[message])
                finish(r)
        except BaseException:  # Ctrl-C or SIGTERM in this process: stop the workers, then go
            running = list((getattr(pool, "_processes", None) or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for process in running:
                if process.is_alive():
                    process.terminate()
            for process in running:
                process.join(timeout=10)
                if process.is_alive():  # stuck in native code: no clean way left
                    process.kill()
            raise
        pool.shutdown(wait=True)
    for r in failed_dirs:
        finish(r)

    if update:
        counts = {"updated": 0, "same": 0, "error": 0}
        for r in results:
            if r.loaded and r.validator_ok and r.kind != "crash":
                counts[_update_file(r, echo)] += 1
        skipped = sum(not (r.loaded and r.validator_ok and r.kind != "crash") for r in results)
        echo(f"update: {counts['updated']} rewritten, {counts['same']} unchanged, "
             f"{skipped + counts['error']} not updated")

    junit_error = None
    if junit is not None:
        try:
            write_bytes_atomic(junit, junit_xml(results))
        except OSError as exc:
            junit_error = f"error: {_display(str(junit))}: cannot write the JUnit report ({exc.strerror or exc})"
            echo(junit_error)

    failed = sum(not r.passed for r in results)
    echo(f"{len(results) - failed} passed, {failed} failed")
    if junit_error or any(r.kind == "scenario" for r in results):
        return 2  # unreadable input: reported as that file's failure above, the others still ran
    return 0 if failed == 0 else 1
